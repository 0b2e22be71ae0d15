//! `cargo xtask bench live-view`: what the operator's page costs the servo. A realtime cell and
//! `cellhost serve`; every block taught and the red cube trained once (not timed); then picks
//! on layouts nobody tuned on, each watched by a headless Chromium showing the page (the live
//! camera and the servo's answers, decoded and drawn on this machine too), by a client that
//! takes the frames and drops them (the server's own cost: each frame encoded and sent, the
//! live heatmaps), or by nothing, in the order page, client, none, none, client, page, ... so
//! that a drift of the machine falls on each alike. Compared, from each pick's servo-*.json:
//! the servo's step time (median) and the camera frames it did not use (a frame left unused
//! while a step ran past the next one is a control tick dropped).

use super::first_pick::{servo_summary, write_program};
use crate::cell::{Killed, start_sim_at, start_until};
use crate::util::{output, sh};
use anyhow::Context;
use serde_json::Value;
use std::path::Path;
use std::process::{Command, Stdio};

/// The goal: the page adds at most this to the servo's step time.
const GOAL: f64 = 1.05;
/// Layout seeds for the cube's shuffles: neither the development split's nor the report's.
const LAYOUTS: std::ops::Range<u64> = 900..912;

pub fn run(root: &Path) -> anyhow::Result<()> {
    crate::util::build_suite()?;
    let bin = |n: &str| root.join("target/debug").join(n);
    let ws = root.join("runs/bench-live-view");
    let (_sim, endpoint) = start_sim_at(&bin("panda-sim"), "realtime", None, None)?;
    if !ws.join("models/red_cube.onnx").exists() {
        println!("live-view: teaching every block and training the red cube (once, not timed)");
        let teach_all = root.join("cells/panda-blocks/programs/teach-all.yaml");
        let train = write_program(
            &ws,
            "live-view-train",
            "  - {call: train, with: {object: red_cube}}\n",
        )?;
        for program in [teach_all.as_path(), train.as_path()] {
            sh(Command::new(bin("cellhost"))
                .arg("run")
                .arg(program)
                .arg("--workspace")
                .arg(&ws)
                .args(["--connect", &endpoint]))?;
        }
    }
    let mut plan = vec![];
    for (i, layout) in LAYOUTS.enumerate() {
        let name = format!("live-view-{layout}");
        write_program(
            &ws,
            &name,
            &format!(
                "  - {{call: gripper, with: {{action: open}}}}\n  - {{call: move_to, with: {{pose: home}}}}\n  - {{call: sim_shuffle, with: {{object: red_cube, offset_m: 0.08, turn_deg: 45, others: 3, seed: {layout}}}}}\n  - {{call: pick, with: {{object: red_cube}}}}\n"
            ),
        )?;
        // page, client, none, none, client, page, ...: a drift falls on each alike.
        let how = ["page", "client", "none", "none", "client", "page"][i % 6];
        plan.push(format!("{name}.yaml:{how}"));
    }
    let (_serve, url) = serve(&bin("cellhost"), &endpoint, &ws)?;
    println!(
        "live-view: {} picks at {url}, a page watching every other pair",
        plan.len()
    );
    let python = root.join(".venv/bin/python");
    let lines = output(
        Command::new(&python)
            .arg(root.join("host/benches/live_view.py"))
            .args(["--url", &url])
            .args(&plan),
    )?;
    let mut rows = vec![];
    for line in lines.lines() {
        let r: Value = serde_json::from_str(line).with_context(|| format!("the driver said {line:?}"))?;
        let report = ws.join("reports").join(r["report"].as_str().unwrap_or(""));
        let servo = servo_summary(&report)?;
        let n = |k: &str| servo[k].as_f64().unwrap_or(f64::NAN);
        rows.push(Row {
            program: r["program"].as_str().unwrap_or("").to_string(),
            watcher: r["watcher"].as_str().unwrap_or("").to_string(),
            ok: r["ok"].as_bool().unwrap_or(false),
            fps: r["fps"].as_f64(),
            steps: n("steps"),
            median_ms: n("step_ms_median"),
            rate_hz: n("loop_rate_hz"),
            skipped: n("frames_skipped"),
            skipped_slow: n("frames_skipped") - n("frames_skipped_by_fast_steps"),
        });
    }
    print_table(&rows);
    Ok(())
}

struct Row {
    program: String,
    /// What watched: "page" (a browser), "client" (frames taken and dropped), "none".
    watcher: String,
    ok: bool,
    fps: Option<f64>,
    steps: f64,
    median_ms: f64,
    rate_hz: f64,
    skipped: f64,
    /// Frames left unused while a step longer than half a frame ran: ticks the loop dropped.
    skipped_slow: f64,
}

fn print_table(rows: &[Row]) {
    println!(
        "\n| pick | watching | held | frames/s to it | servo steps | step median ms | loop Hz | frames unused | of them while a step ran long |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    for r in rows {
        println!(
            "| {} | {} | {} | {} | {:.0} | {:.2} | {:.1} | {:.0} | {:.0} |",
            r.program,
            r.watcher,
            if r.ok { "yes" } else { "NO" },
            r.fps.map_or("-".into(), |f| format!("{f:.1}")),
            r.steps,
            r.median_ms,
            r.rate_hz,
            r.skipped,
            r.skipped_slow
        );
    }
    // The median over the picks of each pick's median step.
    let median = |w: &str| {
        let mut v: Vec<f64> = rows
            .iter()
            .filter(|r| r.watcher == w && r.median_ms.is_finite())
            .map(|r| r.median_ms)
            .collect();
        v.sort_by(f64::total_cmp);
        match v.len() {
            0 => f64::NAN,
            n if n % 2 == 1 => v[n / 2],
            n => (v[n / 2 - 1] + v[n / 2]) / 2.0,
        }
    };
    let dropped = |w: &str| {
        rows.iter()
            .filter(|r| r.watcher == w)
            .map(|r| r.skipped_slow)
            .sum::<f64>()
    };
    let none = median("none");
    for (w, what) in [
        ("client", "a client taking the frames (the server's own cost)"),
        ("page", "a browser on this machine"),
    ] {
        println!(
            "**{what}: servo step median {:.2} ms against {none:.2} ms with nothing watching, {:.3}x** (goal <= {GOAL:.2}x); ticks dropped while a step ran long: {:.0} (nothing watching: {:.0})",
            median(w),
            median(w) / none,
            dropped(w),
            dropped("none")
        );
    }
}

/// `cellhost serve` on a free port, once it says it serves; its URL.
fn serve(cellhost: &Path, endpoint: &str, ws: &Path) -> anyhow::Result<(Killed, String)> {
    let port = std::net::TcpListener::bind("127.0.0.1:0")?.local_addr()?.port();
    let serve = start_until(
        Command::new(cellhost)
            .arg("serve")
            .args(["--connect", endpoint, "--listen", &format!("127.0.0.1:{port}")])
            .arg("--programs")
            .arg(ws.join("programs"))
            .arg("--workspace")
            .arg(ws)
            .stderr(Stdio::null()),
        "serving",
    )
    .context("starting cellhost serve")?;
    Ok((serve, format!("http://127.0.0.1:{port}/")))
}
