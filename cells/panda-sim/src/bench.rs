//! `panda-sim bench`: what the simulated cell costs in wall time (docs/benchmarks.md).
//!
//! Every figure is a ratio to a reference measured in the same run: simulated seconds per wall
//! second (1.0 = real time), and each rendering variant's frame time against the cell as
//! modelled. Rendering variants change one thing of a copy of the model, to show what costs.

use crate::camera::Renderers;
use crate::sim::Sim;
use cell_config::CellConfig;
use cell_protocol::Twist;
use mujoco_rs::prelude::*;
use std::sync::Arc;
use std::time::Instant;

struct Stats {
    mean_ms: f64,
    p50_ms: f64,
    p95_ms: f64,
}

fn stats(mut ms: Vec<f64>) -> Stats {
    ms.sort_by(f64::total_cmp);
    let pick = |q: f64| ms[((ms.len() - 1) as f64 * q).round() as usize];
    Stats {
        mean_ms: ms.iter().sum::<f64>() / ms.len() as f64,
        p50_ms: pick(0.5),
        p95_ms: pick(0.95),
    }
}

/// Keeps the arm moving in a slow circle so frames and contacts change.
fn keep_moving(sim: &mut Sim) {
    let t = sim.time();
    let w = 2.0 * std::f64::consts::PI / 4.0;
    let _ = sim.twist(&Twist::new(
        0.05 * (w * t).cos(),
        0.05 * (w * t).sin(),
        0.0,
        0.2 * (w * t).sin(),
    ));
}

fn run_sim(
    sim: &mut Sim,
    seconds: f64,
    frames: bool,
    steps_per_frame: u64,
) -> anyhow::Result<(f64, Vec<f64>)> {
    let start = Instant::now();
    let t0 = sim.time();
    let mut events = Vec::new();
    let mut render_ms = Vec::new();
    while sim.time() - t0 < seconds {
        keep_moving(sim);
        if frames {
            let r = Instant::now();
            sim.wrist_frame()?;
            render_ms.push(r.elapsed().as_secs_f64() * 1e3);
        }
        for _ in 0..steps_per_frame {
            sim.step(&mut events);
        }
        events.clear();
    }
    Ok(((sim.time() - t0) / start.elapsed().as_secs_f64(), render_ms))
}

/// Renders `n` wrist frames of `sim`'s current state with a modified copy of the model.
fn render_variant(
    sim: &mut Sim,
    n: usize,
    edit: impl Fn(&mut MjModel),
    fresh_context: bool,
) -> anyhow::Result<Stats> {
    let mut model = sim.scene.model.as_ref().clone();
    edit(&mut model);
    let model = Arc::new(model);
    let mut data = MjData::new(model.clone());
    let k = sim.scene.cell.camera.clone();
    let cam = sim.scene.wrist_cam;
    let mut renderers = Renderers::default();
    let mut ms = Vec::new();
    let mut events = Vec::new();
    for i in 0..n + 3 {
        keep_moving(sim);
        for _ in 0..20 {
            sim.step(&mut events);
        }
        events.clear();
        data.qpos_mut().copy_from_slice(sim.qpos());
        data.forward();
        if fresh_context {
            renderers = Renderers::default();
        }
        let t = Instant::now();
        renderers.render(&model, &mut data, cam, k.width, k.height)?;
        if i >= 3 {
            ms.push(t.elapsed().as_secs_f64() * 1e3);
        }
    }
    Ok(stats(ms))
}

pub fn run(cell: &CellConfig, seconds: f64) -> anyhow::Result<()> {
    let mut sim = Sim::new(cell)?;
    sim.reset(Some(1)).map_err(|e| anyhow::anyhow!("{e}"))?;
    let dt = sim.dt();
    let steps_per_frame = (1.0 / cell.camera.rate_hz / dt).round() as u64;
    let k = &cell.camera;
    println!(
        "panda-sim bench: cell {}, {}x{} wrist camera at {} Hz, physics step {:.4} ms",
        cell.id,
        k.width,
        k.height,
        k.rate_hz,
        dt * 1e3
    );
    println!(
        "machine: {} CPUs; renderer: MuJoCo classic OpenGL on EGL",
        std::thread::available_parallelism().map_or(0, |n| n.get())
    );
    println!();

    // Medians of three runs: this machine's neighbours make single runs vary by 30%.
    let mut physics = Vec::new();
    let mut lockstep = Vec::new();
    let mut render_ms = Vec::new();
    for _ in 0..3 {
        physics.push(run_sim(&mut sim, seconds, false, steps_per_frame)?.0);
        let (ratio, ms) = run_sim(&mut sim, seconds, true, steps_per_frame)?;
        lockstep.push(ratio);
        render_ms.extend(ms);
    }
    let (physics, lockstep) = (stats(physics).p50_ms, stats(lockstep).p50_ms);
    let r = stats(render_ms);
    println!("| measurement (median of 3 runs of {seconds} simulated s) | result | goal |");
    println!("|---|---|---|");
    println!("| physics alone (arm + gripper control, contacts) | {physics:.1}x real time | >= 100x |");
    println!(
        "| lockstep with the {} Hz camera (physics + render, no zenoh) | {lockstep:.2}x real time | >= 2x |",
        k.rate_hz
    );
    println!(
        "| wrist frame render, mean / p50 / p95 | {:.1} / {:.1} / {:.1} ms | <= 15 ms |",
        r.mean_ms, r.p50_ms, r.p95_ms
    );
    println!();

    let n = 60;
    let q = |m: &mut MjModel| m.vis_mut().quality.clone();
    let base = q(&mut sim.scene.model.as_ref().clone());
    let variants: Vec<(String, Stats)> = vec![
        (
            "as modelled (reference)".into(),
            render_variant(&mut sim, n, |_| {}, false)?,
        ),
        (
            "no shadows".into(),
            render_variant(&mut sim, n, no_shadows, false)?,
        ),
        (
            format!(
                "shadow map {} instead of {}",
                base.shadowsize / 2,
                base.shadowsize
            ),
            render_variant(&mut sim, n, |m| m.vis_mut().quality.shadowsize /= 2, false)?,
        ),
        (
            format!(
                "shadow map {} instead of {}",
                base.shadowsize * 2,
                base.shadowsize
            ),
            render_variant(&mut sim, n, |m| m.vis_mut().quality.shadowsize *= 2, false)?,
        ),
        (
            "a second shadow-casting light (the fill), for softer shadows".into(),
            render_variant(&mut sim, n, |m| m.light_castshadow_mut().fill(true as _), false)?,
        ),
        (
            "4x multisampling".into(),
            render_variant(&mut sim, n, |m| m.vis_mut().quality.offsamples = 4, false)?,
        ),
        (
            "no headlight".into(),
            render_variant(&mut sim, n, |m| m.vis_mut().headlight.active = 0, false)?,
        ),
        (
            "untextured table".into(),
            render_variant(&mut sim, n, untextured_table, false)?,
        ),
        (
            "coarse curved geometry (numslices 12)".into(),
            render_variant(&mut sim, n, |m| m.vis_mut().quality.numslices = 12, false)?,
        ),
        (
            "new GL context every frame".into(),
            render_variant(&mut sim, 8, |_| {}, true)?,
        ),
    ];
    let reference = variants[0].1.mean_ms;
    println!("| wrist render variant | mean ms | p95 ms | vs reference |");
    println!("|---|---|---|---|");
    for (name, s) in &variants {
        println!(
            "| {name} | {:.1} | {:.1} | {:.2} |",
            s.mean_ms,
            s.p95_ms,
            s.mean_ms / reference
        );
    }
    Ok(())
}

fn no_shadows(m: &mut MjModel) {
    m.light_castshadow_mut().fill(false as _);
}

fn untextured_table(m: &mut MjModel) {
    if let Some(g) = m.name_to_id(MjtObjBase::mjOBJ_GEOM, "table_top") {
        // SAFETY: -1 ("no material") is a valid material id for any geom.
        unsafe { m.geom_matid_mut()[g] = -1 };
    }
}
