//! `soak`: hundreds of picks in a row on the simulated cell, with what a cell left alone for
//! a shift would run out of measured after each one, from outside the processes (/proc):
//! resident memory, threads, open files and sockets of host and simulator, and the disk the
//! reports take. One host process runs the picks (a program of N shuffle-pick-place rounds);
//! a failed pick ends that run with its report, and the next run goes on from the next pick.
//! The last picks run on a realtime clock. Writes `soak.jsonl` (a line per pick, as it
//! happens), `summary.json` and pictures of memory and handles over the picks.
//!
//!     soak --picks 500 --out runs/soak/500        (cargo xtask soak --picks 500)

use anyhow::Context;
use cell_protocol::{ClockMode, ClockRequest, VERSION};
use clap::Parser;
use e2e::soak::{Pick, Usage};
use e2e::{Sim, T, bin, cell_path};
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

#[derive(Parser)]
struct Args {
    #[arg(long, default_value_t = 500)]
    picks: usize,
    /// How many of the picks (the last ones) run on a realtime clock.
    #[arg(long)]
    realtime: Option<usize>,
    #[arg(long, default_value = "green_triangle")]
    object: String,
    /// vision-grasp (trained first) or template-match (needs no training).
    #[arg(long, default_value = "vision-grasp")]
    plugin: String,
    /// Layout seeds from here on: far from the ones development and the evaluation use.
    #[arg(long, default_value_t = 700_000)]
    seed: u64,
    #[arg(long)]
    out: PathBuf,
    /// The cap of each host run's recording (`cellhost run --record-cap-mb`).
    #[arg(long, default_value_t = 512)]
    record_cap_mb: u64,
    /// Only recompute summary.json and the pictures from the record (`<out>/soak.jsonl`).
    #[arg(long)]
    summarize: bool,
}

/// The bytes under `dir` that are not recordings, and the largest recording (`*.mcap`): the
/// report folder grows with the picks, a recording up to its cap.
fn disk_bytes(dir: &Path) -> (u64, u64) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return (0, 0);
    };
    entries
        .flatten()
        .fold((0, 0), |(other, mcap), e| match e.metadata() {
            Ok(m) if m.is_dir() => {
                let (o, r) = disk_bytes(&e.path());
                (other + o, mcap.max(r))
            }
            Ok(m) if e.path().extension().is_some_and(|x| x == "mcap") => (other, mcap.max(m.len())),
            Ok(m) => (other + m.len(), mcap),
            Err(_) => (other, mcap),
        })
}

fn program(ws: &Path, name: &str, steps: &str) -> anyhow::Result<PathBuf> {
    let path = ws.join("programs").join(format!("{name}.yaml"));
    std::fs::create_dir_all(path.parent().context("a parent")?)?;
    let text = format!(
        "program: {name}\ncell: {}\nworkspace: ..\nsteps:\n{steps}",
        cell_path().display()
    );
    std::fs::write(&path, text)?;
    Ok(path)
}

fn cellhost(program: &Path, sim: &Sim, record_cap_mb: u64) -> Command {
    let mut c = Command::new(bin("cellhost"));
    c.arg("run")
        .arg(program)
        .args(["--connect", &sim.endpoint])
        .args(["--record-cap-mb", &record_cap_mb.to_string()]);
    c
}

/// Runs a set-up program (teach, train) to its end, or fails the soak.
fn set_up(ws: &Path, sim: &Sim, name: &str, steps: &str) -> anyhow::Result<()> {
    let status = cellhost(&program(ws, name, steps)?, sim, 512).status()?;
    anyhow::ensure!(status.success(), "{name} failed: nothing to soak");
    Ok(())
}

struct Soak {
    args: Args,
    ws: PathBuf,
    sim: Sim,
    log: std::fs::File,
    picks: Vec<Pick>,
}

impl Soak {
    /// Runs picks `from..to` in one host process, recording each; returns where it stopped.
    fn run(&mut self, from: usize, to: usize, clock: &'static str) -> anyhow::Result<usize> {
        let a = &self.args;
        let mut steps = String::new();
        for i in from..to {
            steps += &format!(
                "  - {{call: sim_shuffle, with: {{object: {o}, seed: {s}}}}}\n  - {{call: pick, with: {{object: {o}, plugin: {p}}}}}\n  - {{call: place, with: {{at: bin_left}}}}\n",
                o = a.object,
                s = a.seed + i as u64,
                p = a.plugin
            );
        }
        let path = program(&self.ws, &format!("soak-{from}"), &steps)?;
        let mut child = cellhost(&path, &self.sim, a.record_cap_mb)
            .stderr(Stdio::piped())
            .spawn()?;
        let pid = child.id();
        let err = child.stderr.take().context("piped")?;
        let (mut at, mut started, mut host, mut error) = (from, None::<Instant>, None, None);
        for line in BufReader::new(err).lines().map_while(Result::ok) {
            if line.contains("] sim_shuffle (") {
                if let Some(t) = started {
                    self.record(at, clock, "held", None, t, host)?;
                    at += 1;
                }
                started = Some(Instant::now());
            }
            if line.contains("] FAILED: ") {
                error = Some(line.split("] FAILED: ").nth(1).unwrap_or("").to_string());
            }
            // Sampled while the process lives: its last picks' usage.
            host = Usage::of(pid).ok();
        }
        let status = child.wait()?;
        if let Some(t) = started {
            let outcome = match (status.code(), &error) {
                (Some(0), _) => "held",
                (Some(3), Some(_)) => "failed",
                _ => "lost",
            };
            self.record(at, clock, outcome, error, t, host)?;
            at += 1;
        }
        Ok(at)
    }

    fn record(
        &mut self,
        pick: usize,
        clock: &'static str,
        outcome: &str,
        error: Option<String>,
        started: Instant,
        host: Option<Usage>,
    ) -> anyhow::Result<()> {
        let (reports, recording) = disk_bytes(&self.ws.join("reports"));
        let p = Pick {
            pick,
            clock: clock.into(),
            outcome: outcome.into(),
            error,
            wall_s: started.elapsed().as_secs_f64(),
            host,
            sim: Usage::of(self.sim.pid())?,
            reports_mb: reports as f64 / 1e6,
            recording_mb: recording as f64 / 1e6,
        };
        println!(
            "soak: pick {}/{} {} {}: {:.1} s, host {:.0} MB, sim {:.0} MB, reports {:.1} MB",
            pick + 1,
            self.args.picks,
            clock,
            p.outcome,
            p.wall_s,
            p.host.map_or(0.0, |h| h.rss_mb),
            p.sim.rss_mb,
            p.reports_mb
        );
        writeln!(self.log, "{}", serde_json::to_string(&p)?)?;
        self.picks.push(p);
        Ok(())
    }
}

/// summary.json and the pictures, from the picks.
fn conclude(picks: &[Pick], out: &Path, wall_s: f64) -> anyhow::Result<()> {
    let summary = e2e::soak::summary(picks, wall_s);
    std::fs::write(out.join("summary.json"), serde_json::to_string_pretty(&summary)?)?;
    e2e::soak::plots(picks, out)?;
    println!("{}", serde_json::to_string_pretty(&summary)?);
    Ok(())
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    if args.summarize {
        let text = std::fs::read_to_string(args.out.join("soak.jsonl")).context("the soak's record")?;
        let picks: Vec<Pick> = text.lines().map(serde_json::from_str).collect::<Result<_, _>>()?;
        let wall: f64 = picks.iter().map(|p| p.wall_s).sum();
        return conclude(&picks, &args.out, wall);
    }
    let realtime = args.realtime.unwrap_or(args.picks / 10).min(args.picks);
    let ws = std::path::absolute(args.out.join("workspace"))?;
    std::fs::create_dir_all(&ws)?;
    let sim = Sim::start("lockstep");
    let o = args.object.clone();
    // The network learns the object against the others (the multi recipe): every block is
    // taught for it, as the demo does; the classical plugin needs its own demonstration only.
    let taught: Vec<String> = match args.plugin.as_str() {
        "vision-grasp" => sim.cell.blocks.iter().map(|b| b.name.clone()).collect(),
        _ => vec![o.clone()],
    };
    let teach: String = taught
        .iter()
        .map(|b| format!("  - {{call: teach, with: {{object: {b}, by: sim_operator}}}}\n"))
        .collect();
    set_up(&ws, &sim, "teach", &teach)?;
    if args.plugin == "vision-grasp" {
        set_up(
            &ws,
            &sim,
            "train",
            &format!("  - {{call: train, with: {{object: {o}}}}}\n"),
        )?;
    }
    let log = std::fs::File::create(args.out.join("soak.jsonl"))?;
    let mut soak = Soak {
        args,
        ws,
        sim,
        log,
        picks: vec![],
    };
    let n = soak.args.picks;
    let started = Instant::now();
    let (mut at, mut clock) = (0, "lockstep");
    while at < n {
        if at == n - realtime && clock == "lockstep" {
            clock = "realtime";
            let c = soak.sim.client();
            c.sim_clock(
                ClockRequest {
                    v: VERSION,
                    mode: Some(ClockMode::Realtime),
                    lockstep_timeout_ms: None,
                    camera: None,
                },
                T,
            )?;
        }
        let to = if clock == "lockstep" { n - realtime } else { n };
        at = soak.run(at, to, clock)?.max(at + 1);
    }
    conclude(&soak.picks, &soak.args.out, started.elapsed().as_secs_f64())
}
