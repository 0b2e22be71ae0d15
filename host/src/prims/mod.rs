//! The host's native primitives (their signatures are in skill-lang's `primitives`; what each
//! does is in docs/skills.md). Each returns its result record, if it has one.

mod centre;
mod confirm;
mod motion;
mod servo;
mod sim;
mod teach;
mod train;
mod wrist;

use crate::ctx::{Ctx, T};
use crate::value::{Args, Value, record};
use std::time::Duration;

pub use servo::control_twist;

pub fn call(ctx: &mut Ctx, name: &str, args: &Args) -> anyhow::Result<Option<Value>> {
    ctx.cell.check()?;
    match name {
        "move_to" => motion::move_to(ctx, args),
        "move_by" => motion::move_by(ctx, args),
        "descend" => motion::descend(ctx, args),
        "lift" => motion::lift(ctx, args),
        "gripper" => motion::gripper(ctx, args),
        "check_holding" => confirm::check_holding(ctx, args),
        "check_target" => confirm::check_target(ctx, args),
        "centre_on" => centre::centre_on(ctx, args),
        "guide" => teach::guide(ctx, args),
        "record_demo" => teach::record_demo(ctx, args),
        "load_demo" => teach::load_demo(ctx, args),
        "train_model" => train::train_model(ctx, args),
        "servo" => servo::servo(ctx, args),
        "sim_shuffle" => sim::shuffle(ctx, args),
        "capture" => capture(ctx, args),
        "wait" => wait(ctx, args),
        "log" => {
            ctx.report.log(args.str("message"));
            Ok(None)
        }
        other => anyhow::bail!("the host has no primitive `{other}` (a checker bug)"),
    }
}

fn capture(ctx: &mut Ctx, args: &Args) -> anyhow::Result<Option<Value>> {
    let frame = ctx.frame_now(T)?;
    let path = ctx.report.save_frame(args.str("name"), &frame.to_image())?;
    Ok(Some(record([("path", Value::Str(path.display().to_string()))])))
}

/// Waits in the cell's time (a simulator in lockstep gets the commands it waits for).
fn wait(ctx: &mut Ctx, args: &Args) -> anyhow::Result<Option<Value>> {
    let until = ctx.state_now()?.stamp_ns + (args.num("seconds").max(0.0) * 1e9) as u64;
    loop {
        ctx.halt();
        let s = ctx.state_now()?;
        if s.stamp_ns >= until {
            return Ok(None);
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}
