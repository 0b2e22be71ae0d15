//! The report folder every run writes: the program, the log, captured frames, activation
//! overlays, step timings and the outcome. Each line of the log and each timing is on disk
//! when it happens, so a crash or a Ctrl-C loses nothing that came before it. Every other file
//! is written whole or not at all, and `outcome.json` says "unfinished" from the start: a run
//! killed outright (SIGKILL, power) leaves a folder that says so, not one that looks fine.

use anyhow::Context;
use serde::Serialize;
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Instant, SystemTime};

/// What `outcome.json` says until the run ends.
pub const UNFINISHED: &str = "unfinished: the host ended before writing how the run ended (killed, or the machine stopped); the log says how far it got";

/// A run keeps the overlays of its last this many servo phases (a program of hundreds of
/// picks would otherwise add ~0.4 MB a pick); their `servo-*.json` records are all kept.
pub const OVERLAYS_KEPT: usize = 20;

pub struct Report {
    pub dir: PathBuf,
    log: Mutex<File>,
    /// Servo phases so far, and the overlay name prefixes of the ones whose pictures are kept.
    servos: Mutex<(usize, std::collections::VecDeque<String>)>,
    start: Instant,
    timings: Mutex<Vec<Timing>>,
    /// The run's MCAP recording (`cellhost run --record`), when it makes one.
    recorder: Option<Arc<recording::Recorder>>,
    /// The operator's page (`cellhost serve`), when the run was started from it.
    live: Option<Arc<crate::live::Live>>,
}

#[derive(Debug, Clone, Serialize)]
pub struct Timing {
    /// The step, as `skill > primitive`.
    pub step: String,
    pub start_s: f64,
    pub duration_s: f64,
    pub ok: bool,
}

#[derive(Debug, Serialize)]
pub struct Outcome<'a> {
    pub program: &'a str,
    /// False until the run wrote how it ended.
    pub finished: bool,
    pub ok: bool,
    pub error: Option<String>,
    pub wall_s: f64,
}

impl Report {
    /// The oldest report folders of `<workspace>/reports` go until `keep` are left (before a
    /// new one is made: a cell run from a cron job or a PLC fills no disk). Their names start
    /// with the UTC time, so the oldest sort first.
    pub fn rotate(workspace: &Path, keep: usize) -> anyhow::Result<Vec<PathBuf>> {
        let reports = workspace.join("reports");
        let Ok(entries) = std::fs::read_dir(&reports) else {
            return Ok(vec![]);
        };
        let mut dirs: Vec<PathBuf> = entries
            .flatten()
            .map(|e| e.path())
            .filter(|p| p.is_dir())
            .collect();
        dirs.sort();
        let old = dirs.len().saturating_sub(keep);
        let gone: Vec<PathBuf> = dirs.into_iter().take(old).collect();
        for d in &gone {
            std::fs::remove_dir_all(d).with_context(|| format!("{}: cannot remove", d.display()))?;
        }
        Ok(gone)
    }

    /// A new folder `<workspace>/reports/<UTC time>-<program>/` with a copy of the program.
    pub fn create(workspace: &Path, program_name: &str, program_file: &Path) -> anyhow::Result<Self> {
        let stamp = humantime::format_rfc3339_seconds(SystemTime::now())
            .to_string()
            .replace(':', "");
        let base = workspace.join("reports").join(format!("{stamp}-{program_name}"));
        // Two runs in the same second get their own folders.
        let mut dir = base.clone();
        let mut n = 1;
        while dir.exists() {
            n += 1;
            dir = PathBuf::from(format!("{}-{n}", base.display()));
        }
        for sub in ["frames", "overlays"] {
            let path = dir.join(sub);
            std::fs::create_dir_all(&path).with_context(|| format!("{}: cannot create", path.display()))?;
        }
        let copy = dir.join("program.yaml");
        std::fs::copy(program_file, &copy).with_context(|| format!("{}: cannot write", copy.display()))?;
        let log_path = dir.join("log.txt");
        let log = OpenOptions::new()
            .create(true)
            .append(true)
            .open(&log_path)
            .with_context(|| format!("{}: cannot write", log_path.display()))?;
        let report = Self {
            dir,
            log: Mutex::new(log),
            servos: Mutex::new((0, Default::default())),
            start: Instant::now(),
            timings: Mutex::new(vec![]),
            recorder: None,
            live: None,
        };
        write_json(
            &report.dir.join("outcome.json"),
            &Outcome {
                program: program_name,
                finished: false,
                ok: false,
                error: Some(UNFINISHED.into()),
                wall_s: 0.0,
            },
        )?;
        Ok(report)
    }

    /// Records the run as MCAP at `path` (`None`: `run.mcap` in the report folder), capped at
    /// about `cap_bytes`. Before the run starts: every line and step from here on is in it.
    pub fn record(&mut self, path: Option<&Path>, cap_bytes: u64) -> anyhow::Result<PathBuf> {
        let path = path.map_or_else(|| self.dir.join("run.mcap"), Path::to_path_buf);
        let recorder = recording::Recorder::create(&path, cap_bytes)
            .with_context(|| format!("{}: cannot record the run there", path.display()))?;
        self.recorder = Some(Arc::new(recorder));
        Ok(path)
    }

    pub fn recorder(&self) -> Option<&Arc<recording::Recorder>> {
        self.recorder.as_ref()
    }

    /// Shows the run on the operator's page as it goes.
    pub fn watch(&mut self, live: Arc<crate::live::Live>) {
        self.live = Some(live);
    }

    pub fn live(&self) -> Option<&Arc<crate::live::Live>> {
        self.live.as_ref()
    }

    pub fn elapsed_s(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }

    /// A line for the operator (stderr) and the log, stamped with the run's time.
    pub fn log(&self, line: impl AsRef<str>) {
        let line = format!("[{:8.3} s] {}", self.elapsed_s(), line.as_ref());
        eprintln!("{line}");
        let mut f = self.log.lock().unwrap_or_else(|e| e.into_inner());
        // One write per line: a process killed between two writes leaves whole lines.
        let _ = f.write_all(format!("{line}\n").as_bytes());
        drop(f);
        if let Some(l) = &self.live {
            l.send(crate::live::Event::Log { line: line.clone() });
        }
        if let Some(r) = &self.recorder {
            let level = match line.contains("FAILED") {
                true => recording::Level::Error,
                false => recording::Level::Info,
            };
            r.log(level, line);
        }
    }

    pub fn frame_path(&self, name: &str) -> PathBuf {
        self.dir.join("frames").join(format!("{name}.png"))
    }

    pub fn overlay_path(&self, name: &str) -> PathBuf {
        self.dir.join("overlays").join(format!("{name}.png"))
    }

    /// The number of this run's next servo phase (1, 2, ...).
    pub fn next_servo(&self) -> usize {
        let mut s = self.servos.lock().unwrap_or_else(|e| e.into_inner());
        s.0 += 1;
        s.0
    }

    /// The overlays named `<servo>-*` are in; the oldest servo phase's go once more than
    /// [`OVERLAYS_KEPT`] phases have pictures.
    pub fn cap_overlays(&self, servo: &str) {
        let mut s = self.servos.lock().unwrap_or_else(|e| e.into_inner());
        s.1.push_back(format!("{servo}-"));
        while s.1.len() > OVERLAYS_KEPT {
            let Some(old) = s.1.pop_front() else { break };
            let Ok(entries) = std::fs::read_dir(self.dir.join("overlays")) else {
                return;
            };
            for e in entries.flatten() {
                if e.file_name().to_string_lossy().starts_with(&old) {
                    let _ = std::fs::remove_file(e.path());
                }
            }
        }
    }

    /// Saves a picture of the run under `frames/` (whole or not at all); its path.
    pub fn save_frame(&self, name: &str, image: &image::RgbImage) -> anyhow::Result<PathBuf> {
        let path = self.frame_path(name);
        save_png(&path, image)?;
        Ok(path)
    }

    /// Records a finished step and rewrites `timings.json`.
    pub fn timing(&self, t: Timing) {
        if let Some(l) = &self.live {
            l.send(crate::live::Event::Step {
                step: t.step.clone(),
                duration_s: t.duration_s,
                ok: t.ok,
            });
        }
        if let Some(r) = &self.recorder {
            r.json(recording::Topic::Step, &t);
            // A step's end is on disk as the step is: a host killed later loses none of it.
            r.flush();
        }
        let mut all = self.timings.lock().unwrap_or_else(|e| e.into_inner());
        all.push(t);
        let _ = write_json(&self.dir.join("timings.json"), &*all);
    }

    /// `outcome.json`: how the run ended.
    pub fn finish(&self, outcome: &Outcome) {
        if let Err(e) = write_json(&self.dir.join("outcome.json"), outcome) {
            self.log(format!("could not write outcome.json: {e}"));
        }
        if let Some(r) = &self.recorder {
            match r.finish() {
                Ok(s) => self.log(format!(
                    "recording: {} ({:.1} MB, {} messages, {} frames; {} frames dropped while it was behind, {} messages past its cap)",
                    s.path.display(),
                    s.bytes as f64 / 1e6,
                    s.messages,
                    s.frames,
                    s.frames_dropped_busy,
                    s.dropped_past_cap
                )),
                Err(e) => self.log(format!("recording: {e}")),
            }
        }
    }

    /// Any JSON file of the report (a servo phase's numbers).
    pub fn json(&self, name: &str, value: &impl Serialize) {
        if let Err(e) = write_json(&self.dir.join(name), value) {
            self.log(format!("could not write {name}: {e}"));
        }
    }
}

/// Written whole or not at all (temp file + rename).
fn write_json(path: &Path, value: &impl Serialize) -> anyhow::Result<()> {
    graspnet::atomic::write(path, &serde_json::to_vec_pretty(value)?)
}

/// A PNG written whole or not at all.
pub fn save_png(path: &Path, image: &image::RgbImage) -> anyhow::Result<()> {
    let mut png = std::io::Cursor::new(Vec::new());
    image.write_to(&mut png, image::ImageFormat::Png)?;
    graspnet::atomic::write(path, png.get_ref())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn report(ws: &Path) -> Report {
        let program = ws.join("p.yaml");
        std::fs::write(&program, "program: p\n").unwrap();
        Report::create(ws, "p", &program).unwrap()
    }

    #[test]
    fn a_run_keeps_the_overlays_of_its_last_servo_phases_only() {
        let ws = tempfile::tempdir().unwrap();
        let r = report(ws.path());
        let extra = 5;
        for _ in 0..OVERLAYS_KEPT + extra {
            let servo = format!("red_cube-{}", r.next_servo());
            for phase in ["step0001-searching", "step0009-aligned"] {
                std::fs::write(r.overlay_path(&format!("{servo}-{phase}")), b"png").unwrap();
            }
            r.cap_overlays(&servo);
        }
        let mut left: Vec<String> = std::fs::read_dir(r.dir.join("overlays"))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
            .collect();
        left.sort();
        assert_eq!(left.len(), 2 * OVERLAYS_KEPT, "{left:?}");
        for n in 1..=extra {
            assert!(
                !left.iter().any(|f| f.starts_with(&format!("red_cube-{n}-"))),
                "{left:?}"
            );
        }
        assert!(
            left.iter()
                .any(|f| f.starts_with(&format!("red_cube-{}-", extra + 1)))
        );
    }

    #[test]
    fn rotation_removes_the_oldest_report_folders() {
        let ws = tempfile::tempdir().unwrap();
        let reports = ws.path().join("reports");
        for t in [
            "2026-12-20T100000Z-a",
            "2026-12-21T100000Z-b",
            "2026-12-22T100000Z-c",
        ] {
            std::fs::create_dir_all(reports.join(t).join("frames")).unwrap();
        }
        let gone = Report::rotate(ws.path(), 2).unwrap();
        assert_eq!(gone, vec![reports.join("2026-12-20T100000Z-a")]);
        assert!(!gone[0].exists() && reports.join("2026-12-21T100000Z-b").exists());
        // A new run's folder says it is unfinished until it ends.
        let r = report(ws.path());
        let outcome = std::fs::read_to_string(r.dir.join("outcome.json")).unwrap();
        assert!(
            outcome.contains("\"finished\": false") && outcome.contains(UNFINISHED),
            "{outcome}"
        );
    }
}
