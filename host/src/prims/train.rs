//! Training GraspNet for a taught object, with progress bars; the model goes to models/.

use crate::ctx::Ctx;
use crate::value::{Args, Value, record};
use anyhow::Context;
use graspnet::demo::Demo;
use graspnet::recipe::{Job, Recipe};

pub fn train_model(ctx: &mut Ctx, args: &Args) -> anyhow::Result<Option<Value>> {
    let object = args.str("object");
    let recipe = match args.str("recipe") {
        "single" => Recipe::Single,
        "multi" => Recipe::Multi,
        _ => Recipe::Reptile,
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
    let others = if recipe == Recipe::Single { vec![] } else { others };
    ctx.report.log(format!(
        "  training {object}: {} recipe, {} other demonstrations",
        recipe.name(),
        others.len()
    ));
    let device = burn::prelude::Device::flex().autodiff();
    let mut bars = graspnet::progress::Bars::new(job.meta.outer_iterations);
    let out = ctx.models_dir();
    let written = graspnet::pipeline::train_and_export(
        &job,
        &target,
        &others,
        graspnet::pipeline::Output {
            dir: &out,
            test_accuracy: false,
        },
        &device,
        &ctx.stop,
        &mut |p| bars.observe(p),
    )?;
    bars.finish();
    let c = &written.card;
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
