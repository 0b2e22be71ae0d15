//! Simulator-only set-ups: the shuffled table a pick starts from.

use crate::ctx::{Ctx, T};
use crate::layout::{self, Shuffle};
use crate::value::{Args, Value};
use anyhow::Context;
use graspnet::demo::Demo;

/// The target up to `offset_m` from where it was taught, turned up to `turn_deg` from its
/// taught turn; `others` blocks around it (its look-alike first); the rest parked.
pub fn shuffle(ctx: &mut Ctx, args: &Args) -> anyhow::Result<Option<Value>> {
    ctx.require_sim("sim_shuffle")?;
    let object = args.str("object");
    let block = ctx.config.block(object).context("no such block")?.clone();
    let demo = Demo::load(&ctx.demo_dir(object)).with_context(|| {
        format!("{object} must be taught first: the shuffle is relative to its demonstration")
    })?;
    let taught = demo.record.object_truth.with_context(|| {
        format!(
            "{object}'s demonstration has no ground truth (it was not taught by the simulator's operator)"
        )
    })?;
    let shuffle = Shuffle {
        offset_m: args.num("offset_m"),
        turn_deg: args.num("turn_deg"),
        others: args.int("others").max(0) as usize,
        seed: args.int("seed") as u64,
    };
    let layout = layout::shuffle(&ctx.config, &block, taught, shuffle)?;
    let truth = ctx.cell.sim_place(layout.placements, T)?;
    let moved = layout.moved_m[0].hypot(layout.moved_m[1]);
    let around: Vec<&str> = truth
        .objects
        .iter()
        .filter(|o| !o.parked && o.id != block.id)
        .map(|o| o.name.as_str())
        .collect();
    ctx.report.log(format!(
        "  {object} moved {:.1} cm from where it was taught and turned {:+.1} deg; around it: {}",
        moved * 100.0,
        layout.turned_deg,
        around.join(", ")
    ));
    Ok(None)
}
