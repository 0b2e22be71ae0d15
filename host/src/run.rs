//! `cellhost run`: check the program (an invalid one moves nothing), connect to the cell, run
//! the steps with a report folder, and stop the arm however the run ends.

use crate::ctx::{Ctx, RunOptions};
use crate::exec::Runner;
use crate::report::{Outcome, Report};
use anyhow::Context;
use cell_client::Cell;
use cell_config::ZenohMode;
use cell_protocol::Endpoints;
use std::collections::BTreeSet;
use std::path::{Component, Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

pub struct RunArgs {
    pub program: PathBuf,
    pub skills: Vec<PathBuf>,
    /// Where the cell is (default: where cell.yaml says it listens).
    pub connect: Vec<String>,
    /// Reach the cell through a router (client mode), whatever cell.yaml says.
    pub via_router: bool,
    /// Keep at most this many report folders, this run's included (None: all).
    pub keep_reports: Option<usize>,
    pub workspace: Option<PathBuf>,
    /// The plugin folder given on the command line; None: the cell's (`plugins.dir`), else
    /// `options.plugins_dir`.
    pub plugins: Option<PathBuf>,
    /// The run's MCAP recording: where (None: `run.mcap` in the report folder) and its cap in
    /// MB; no recording when `record` is false.
    pub record: bool,
    pub record_to: Option<PathBuf>,
    pub record_cap_mb: u64,
    pub options: RunOptions,
    /// Stops the run when set; None: Ctrl-C does (a handler is installed).
    pub stop: Option<Arc<AtomicBool>>,
    /// The operator's page, when it started the run: it sees the run as it goes.
    pub live: Option<Arc<crate::live::Live>>,
}

/// How a run ended, as the exit code says it.
#[derive(Debug, PartialEq, Eq)]
pub enum Ended {
    Done,
    /// The program did not check: nothing was sent to the cell.
    Invalid,
    /// A step failed (the arm was stopped).
    Failed,
    /// Ctrl-C (the arm was stopped).
    Interrupted,
}

/// How the host reaches the cell, as cell.yaml says: directly (the cell a peer or a router,
/// at its listen endpoints) or through a router both connect to as clients (`zenoh.connect`).
/// `connect` (the command line) overrides where, `via_router` how.
pub fn endpoints(cell: &cell_config::CellConfig, connect: &[String], via_router: bool) -> Endpoints {
    let (mode, at) = match (cell.zenoh.mode, via_router) {
        (ZenohMode::Client, _) | (_, true) => (ZenohMode::Client, &cell.zenoh.connect),
        (ZenohMode::Peer | ZenohMode::Router, false) => (ZenohMode::Peer, &cell.zenoh.listen),
    };
    Endpoints {
        mode,
        listen: vec![],
        connect: if connect.is_empty() {
            at.clone()
        } else {
            connect.to_vec()
        },
        multicast_scouting: cell.zenoh.multicast_scouting,
    }
}

/// A Ctrl-C flag; the second Ctrl-C exits at once (the cell's deadman stops the arm).
pub fn interrupt_flag() -> anyhow::Result<Arc<AtomicBool>> {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    ctrlc::set_handler(move || {
        if flag.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
    })
    .context("installing the Ctrl-C handler")?;
    Ok(stop)
}

/// The path absolute and without `.` or `..` (for the log and the report: where things went).
pub(crate) fn tidy(p: &Path) -> PathBuf {
    let abs = std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    let mut out = PathBuf::new();
    for c in abs.components() {
        match c {
            Component::ParentDir => {
                out.pop();
            }
            Component::CurDir => {}
            c => out.push(c),
        }
    }
    out
}

/// The plugins the program's servo steps use, as far as they are known before it runs.
fn servo_plugins(
    program: &skill_lang::program::ProgramDef,
    skills: &[skill_lang::skill::SkillDef],
) -> BTreeSet<String> {
    skill_lang::artifacts::primitive_calls(&program.steps, skills)
        .into_iter()
        .filter(|c| c.primitive == "servo")
        .filter_map(|c| c.args.get("plugin").cloned())
        .collect()
}

pub fn run(mut args: RunArgs) -> anyhow::Result<Ended> {
    use skill_lang::load::PluginsAt;
    let plugins = match &args.plugins {
        Some(dir) => PluginsAt::Given(dir),
        None => PluginsAt::CellOr(&args.options.plugins_dir),
    };
    let checked =
        skill_lang::load::check_program_with(&args.program, &args.skills, args.workspace.as_deref(), plugins);
    if let Some(folder) = &checked.plugins {
        args.options.plugins_dir = folder.dir.clone();
    }
    for d in &checked.report.problems {
        eprintln!("{d}");
    }
    let (Some(program), Some(config), true) =
        (&checked.program, checked.cell.clone(), checked.report.is_ok())
    else {
        eprintln!(
            "{}: {} problem(s); nothing was sent to the cell",
            args.program.display(),
            checked.report.problems.len()
        );
        return Ok(Ended::Invalid);
    };
    let base = args.program.parent().unwrap_or(Path::new("."));
    let workspace = tidy(
        &args
            .workspace
            .clone()
            .unwrap_or_else(|| base.join(skill_lang::load::workspace_of(program))),
    );
    if let Some(keep) = args.keep_reports {
        let gone = Report::rotate(&workspace, keep.saturating_sub(1))?;
        if !gone.is_empty() {
            eprintln!(
                "reports: removed the {} oldest (--keep-reports {keep})",
                gone.len()
            );
        }
    }
    let mut report = Report::create(&workspace, program.name.as_str(), &args.program)
        .context("the run's report folder cannot be written; nothing was sent to the cell")?;
    eprintln!("report: {}", report.dir.display());
    let report_name = report
        .dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    if let Some(live) = &args.live {
        report.watch(live.clone());
        live.send(crate::live::Event::RunStarted {
            program: program.name.as_str().into(),
            report: report_name.clone(),
        });
    }
    if args.record {
        let at = report
            .record(args.record_to.as_deref(), args.record_cap_mb << 20)
            .context("nothing was sent to the cell")?;
        eprintln!("recording: {}", at.display());
    }
    let stop = match &args.stop {
        Some(s) => s.clone(),
        None => interrupt_flag()?,
    };
    let endpoints = endpoints(&config, &args.connect, args.via_router);
    let mut cell = Cell::connect(&config, &endpoints)?;
    cell.interrupt_on(stop.clone());
    if let Some(r) = report.recorder() {
        cell.tap(crate::record::tap(r.clone()))?;
    }
    cell.wait_alive(Duration::from_secs(10))
        .with_context(|| format!("no cell {} at {:?}", config.id, endpoints.connect))?;
    report.log(format!(
        "program {} on cell {} ({}), workspace {}",
        program.name.as_str(),
        config.id,
        endpoints.connect.join(", "),
        workspace.display()
    ));
    let mut ctx = Ctx::new(cell, config, workspace, report, args.options, stop.clone());
    ctx.warm_plugins(servo_plugins(program, &checked.skills))?;
    let result = Runner::new(&mut ctx, &checked.report, &checked.skills).run(&program.steps);
    ctx.halt();
    let interrupted = stop.load(Ordering::SeqCst);
    let by = match args.stop {
        Some(_) => "Stop on the operator's page",
        None => "Ctrl-C",
    };
    let error = result.as_ref().err().map(|e| {
        if interrupted {
            format!("interrupted ({by}) at {}: the arm was stopped", e.place)
        } else {
            format!("{e}; the arm was stopped")
        }
    });
    match &error {
        Some(e) => ctx.report.log(format!("FAILED: {e}")),
        None => ctx.report.log("done"),
    }
    ctx.report.finish(&Outcome {
        program: program.name.as_str(),
        finished: true,
        ok: error.is_none(),
        error: error.clone(),
        wall_s: ctx.report.elapsed_s(),
    });
    eprintln!("report: {}", ctx.report.dir.display());
    if let Some(live) = &args.live {
        live.send(crate::live::Event::RunEnded {
            ok: error.is_none(),
            error: error.clone(),
            report: report_name,
        });
    }
    Ok(match (error, interrupted) {
        (None, _) => Ended::Done,
        (Some(_), true) => Ended::Interrupted,
        (Some(_), false) => Ended::Failed,
    })
}
