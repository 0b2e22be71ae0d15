//! Records held-out scenes of a taught block: seeded layouts (the same as `sim_shuffle`'s),
//! each seen from the demonstration's hover pose, with the simulator's ground truth
//! (graspnet::scene::Scene).

use crate::layout::{self, Shuffle};
use anyhow::Context;
use cell_client::Cell;
use cell_config::CellConfig;
use cell_protocol::{ObjectTruth, Pose};
use graspnet::demo::Demo;
use graspnet::scene::Scene;
use std::path::Path;
use std::time::Duration;

const T: Duration = Duration::from_secs(30);

fn truth_of(c: &Cell, id: &str) -> anyhow::Result<ObjectTruth> {
    c.sim_truth(T)?
        .objects
        .into_iter()
        .find(|o| o.id == id)
        .with_context(|| format!("the simulator has no {id}"))
}

/// Places the table for each seed of `seeds` (the layout an episode of the same seed gets,
/// super::split::layout_seed) and writes `scene-<seed>.png` and `scenes.yaml`
/// into `out`. The demonstration must have been taught by the simulator's operator (it holds
/// the block's taught place); the block's image place then is measured, not assumed.
pub fn record(
    c: &Cell,
    cell: &CellConfig,
    demo: &Demo,
    shuffle: Shuffle,
    seeds: std::ops::Range<u64>,
    out: &Path,
) -> anyhow::Result<Vec<Scene>> {
    let object = demo.name();
    let block = cell
        .block(object)
        .with_context(|| format!("the cell has no block {object}"))?;
    let taught = demo.record.object_truth.with_context(|| {
        format!("{object}'s demonstration has no ground truth (taught by the simulator's operator?)")
    })?;
    let hover = Pose(demo.record.hover_pose);
    // The block's place in the demonstration frame: put it back and look.
    let layout = layout::shuffle(
        cell,
        block,
        taught,
        Shuffle {
            offset_m: 0.0,
            turn_deg: 0.0,
            ..shuffle
        },
    )?;
    c.sim_place(layout.placements, T)?;
    let done = c.move_to(hover, None, T)?;
    c.frame_after_move(done.stamp_ns, T)?;
    let there = truth_of(c, &block.id)?;
    let k = &cell.camera;
    let demo_offset = [k.cx - there.image.pixel[0], k.cy - there.image.pixel[1]];

    std::fs::create_dir_all(out).with_context(|| format!("{}: cannot create", out.display()))?;
    let mut scenes = Vec::new();
    let index = cell.blocks.iter().position(|b| b.id == block.id).unwrap_or(0);
    for seed in seeds {
        let layout_seed = super::split::layout_seed(index, seed);
        let layout = layout::shuffle(
            cell,
            block,
            taught,
            Shuffle {
                seed: layout_seed,
                ..shuffle
            },
        )?;
        let truth = c.sim_place(layout.placements.clone(), T)?;
        let done = c.move_to(hover, None, T)?;
        let frame = c.frame_after_move(done.stamp_ns, T)?;
        let seen = truth_of(c, &block.id)?;
        let turned = graspnet::symmetry::wrap((seen.image.yaw_deg - there.image.yaw_deg) as f32) as f64;
        let file = format!("scene-{seed}.png");
        crate::report::save_png(&out.join(&file), &frame.to_image())?;
        scenes.push(Scene {
            seed: Some(seed),
            layout_seed: Some(layout_seed),
            frame: file,
            aim: graspnet::scene::aim(seen.image.pixel, demo_offset, turned),
            block_pixel: seen.image.pixel,
            turned_deg: turned,
            moved_m: layout.moved_m,
            turned_on_table_deg: layout.turned_deg,
            others: truth
                .objects
                .iter()
                .filter(|o| !o.parked && o.id != block.id)
                .map(|o| o.id.clone())
                .collect(),
        });
    }
    let path = out.join("scenes.yaml");
    graspnet::atomic::write(&path, serde_yaml::to_string(&scenes)?.as_bytes())?;
    Ok(scenes)
}
