//! A program started from the page runs on a thread of its own exactly as `cellhost run` runs
//! it (checked first, a report folder, a recording), one at a time; Stop interrupts it.

use super::Hub;
use crate::live::Event;
use crate::run::{Ended, RunArgs, run};
use cell_protocol::Twist;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

struct Running {
    program: String,
    stop: Arc<AtomicBool>,
    thread: std::thread::JoinHandle<()>,
}

#[derive(Default)]
pub(crate) struct Runs {
    current: Mutex<Option<Running>>,
}

impl Runs {
    /// The program running now, if any.
    pub fn running(&self) -> Option<String> {
        let c = self.current.lock().unwrap_or_else(|e| e.into_inner());
        c.as_ref()
            .filter(|r| !r.thread.is_finished())
            .map(|r| r.program.clone())
    }

    /// Starts `program` unless one runs. The page hears of it as the run goes (live events).
    pub fn start(&self, hub: &Arc<Hub>, program: PathBuf) -> Result<(), String> {
        // A run the page just saw end sent its last event a moment before its thread ends.
        // Waited for without the lock: Stop takes it, and Stop never waits.
        let wait = std::time::Instant::now();
        let mut c = loop {
            let c = self.current.lock().unwrap_or_else(|e| e.into_inner());
            let busy = c.as_ref().is_some_and(|r| !r.thread.is_finished());
            if !busy || wait.elapsed() > Duration::from_millis(500) {
                break c;
            }
            drop(c);
            std::thread::sleep(Duration::from_millis(5));
        };
        if let Some(r) = c.as_ref().filter(|r| !r.thread.is_finished()) {
            return Err(format!("{} is running; stop it first", r.program));
        }
        let stop = Arc::new(AtomicBool::new(false));
        let name = program
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let args = RunArgs {
            program,
            skills: hub.args.skills.clone(),
            connect: hub.args.connect.clone(),
            via_router: false,
            keep_reports: None,
            workspace: Some(hub.workspace.clone()),
            plugins: hub.args.plugins.clone(),
            record: true,
            record_to: None,
            record_cap_mb: crate::record::CAP_MB,
            options: hub.args.options.clone(),
            stop: Some(stop.clone()),
            live: Some(hub.live.clone()),
        };
        let live = hub.live.clone();
        let thread = std::thread::spawn(move || {
            // A run that could not start says why here: it sent no RunEnded of its own.
            let why = match run(args) {
                Ok(Ended::Invalid) => {
                    Some("the program has problems; nothing was sent to the cell".to_string())
                }
                Ok(_) => None,
                Err(e) => Some(format!("{e:#}")),
            };
            if let Some(error) = why {
                live.send(Event::RunEnded {
                    ok: false,
                    error: Some(error),
                    report: String::new(),
                });
            }
        });
        *c = Some(Running {
            program: name,
            stop,
            thread,
        });
        Ok(())
    }

    /// A program the teach wizard writes: `<workspace>/hmi/<name>.yaml` with these steps.
    pub fn start_steps(&self, hub: &Arc<Hub>, name: &str, steps: &str) -> Result<(), String> {
        let dir = hub.workspace.join("hmi");
        let path = dir.join(format!("{name}.yaml"));
        let text = format!(
            "program: {name}\ndoc: written by the operator's page's teach wizard\ncell: {}\nworkspace: {}\nsteps:\n{steps}",
            quoted(&crate::run::tidy(&hub.args.cell)),
            quoted(&hub.workspace),
        );
        std::fs::create_dir_all(&dir)
            .and_then(|()| std::fs::write(&path, text))
            .map_err(|e| format!("{}: cannot write: {e}", path.display()))?;
        self.start(hub, path)
    }

    /// Stops the arm now (zero twists from the server's own client: they also cut a move short)
    /// and the run at its next check. Whatever the run sends meanwhile, the zero twists that
    /// follow for a tenth of a second and the run's own stop win.
    pub fn stop(&self, hub: &Hub) -> bool {
        let c = self.current.lock().unwrap_or_else(|e| e.into_inner());
        let running = c.as_ref().is_some_and(|r| !r.thread.is_finished());
        if let Some(r) = c.as_ref() {
            r.stop.store(true, Ordering::SeqCst);
        }
        drop(c);
        for _ in 0..3 {
            let _ = hub.cell.twist(&Twist::zero());
            std::thread::sleep(Duration::from_millis(40));
        }
        running
    }

    /// Waits for the run to end (the server is going down).
    pub fn wait(&self) {
        let r = self.current.lock().unwrap_or_else(|e| e.into_inner()).take();
        if let Some(r) = r {
            let _ = r.thread.join();
        }
    }
}

/// A path as a YAML string.
fn quoted(p: &Path) -> String {
    serde_json::to_string(&p.display().to_string()).expect("a string")
}
