//! Training GraspNet for a taught object, with progress bars; the model goes to models/.

use crate::ctx::{Ctx, T};
use crate::value::{Args, Value, record};
use anyhow::Context;
use cell_protocol::{ClockMode, ClockRequest};
use graspnet::demo::Demo;
use graspnet::recipe::{Job, JobProgress, Recipe};

pub fn train_model(ctx: &mut Ctx, args: &Args) -> anyhow::Result<Option<Value>> {
    let object = args.str("object");
    let recipe = match args.str("recipe") {
        "single" => Recipe::Single,
        "reptile" => Recipe::Reptile,
        _ => Recipe::Multi,
    };
    let demos = ctx.workspace.join("demos");
    let all = graspnet::demo::load_all(&demos)?;
    let (mut target, others): (Vec<Demo>, Vec<Demo>) = all.into_iter().partition(|d| d.name() == object);
    let target = target.pop().with_context(|| {
        format!(
            "{object} has not been taught ({} has no {object}/)",
            demos.display()
        )
    })?;
    let mut job = Job::new(recipe, args.int("seed") as u64);
    job.iterations = args
        .opt_int("iterations")
        .map(|n| n.max(1) as usize)
        .or(ctx.options.train_iterations);
    job.cache_dir = Some(ctx.workspace.join("cache").join("reptile"));
    ctx.report.log(format!(
        "  training {object}: {} recipe, {} other demonstrations{}",
        recipe.name(),
        others.len(),
        match recipe {
            Recipe::Single => " (for validation and the check only)",
            _ => "",
        }
    ));
    let device = burn::prelude::Device::flex().autodiff();
    let mut bars = graspnet::progress::Bars::new(job.meta.outer_iterations);
    let out = ctx.models_dir();
    let (live, mut of) = (ctx.report.live().cloned(), 0);
    // A real cell's camera renders on its own hardware; a realtime simulator's renders on the
    // cores that train (its 30 Hz took 50 s where the same fine-tune alone took 39 s). Nothing
    // looks at frames while a model trains, so a realtime simulator stops rendering meanwhile.
    // (Not a lockstep one: it waits for the host's next command, rendering only for a watcher.)
    let pause_camera = match ctx.config.sim {
        Some(_) => {
            let clock = ctx.cell.sim_clock(ClockRequest::query(), T)?;
            clock.camera && clock.mode == ClockMode::Realtime
        }
        None => false,
    };
    if pause_camera {
        ctx.cell.sim_clock(ClockRequest::camera(false), T)?;
        ctx.report.log("  the simulator's camera is off while training");
    }
    let written = graspnet::pipeline::train_and_export(
        &job,
        &target,
        &others,
        graspnet::pipeline::Output {
            dir: &out,
            test_accuracy: false,
            check: graspnet::pipeline::Check::DEFAULT,
        },
        &device,
        &ctx.stop,
        &mut |p| {
            if let Some(l) = &live {
                show_progress(l, &p, &mut of);
            }
            bars.observe(p)
        },
    );
    let camera = match pause_camera {
        true => ctx.cell.sim_clock(ClockRequest::camera(true), T).map(drop),
        false => Ok(()),
    };
    let written = written?;
    camera?;
    bars.finish();
    let c = &written.card;
    for a in c.check.iter().flat_map(|c| &c.attempts) {
        let views = if a.parallax { "" } else { ", from straight above" };
        ctx.report
            .log(format!("  checked, seed {}{views}: {}", a.seed, a.summary));
    }
    let (onnx, _) = graspnet::card::paths(&out, object);
    ctx.report.log(format!(
        "  {object}: {} iterations in {:.1} s, validation accuracy {:.3}{}",
        c.iterations,
        c.wall_time_s,
        c.validation_accuracy,
        match c.meta_cached {
            Some(true) => " (meta-weights from the cache)",
            _ => "",
        }
    ));
    Ok(Some(record([
        ("model", Value::Str(onnx.display().to_string())),
        ("validation_accuracy", Value::Num(c.validation_accuracy)),
    ])))
}

/// Training on the operator's page: every iteration and validation (`of`: the iterations of
/// the fine-tune, as its last step said).
fn show_progress(l: &crate::live::Live, p: &JobProgress, of: &mut usize) {
    use graspnet::train::Progress;
    let event = match p {
        JobProgress::Train(Progress::Step {
            iteration,
            of: n,
            loss,
        }) => {
            *of = *n;
            crate::live::Event::Train {
                iteration: *iteration,
                of: *n,
                loss: Some(*loss),
                accuracy: None,
            }
        }
        JobProgress::Train(Progress::Validated { iteration, accuracy }) => crate::live::Event::Train {
            iteration: *iteration,
            of: *of,
            loss: None,
            accuracy: Some(*accuracy),
        },
        _ => return,
    };
    l.send(event);
}
