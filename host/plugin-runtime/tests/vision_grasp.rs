//! The GraspNet plugin inside the sandbox, with a model trained by the graspnet crate on the
//! simulator's demonstration frame: it points at the block and finds how it is turned.

mod common;

use burn::prelude::Device;
use common::*;
use graspnet::demo::load_all;
use graspnet::pipeline::{Output, train_and_export};
use graspnet::recipe::{Job, Recipe};
use plugin_runtime::Limits;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

const OBJECT: &str = "purple_l";

fn trained_model() -> Vec<u8> {
    let demos = load_all(&root().join("graspnet/tests/fixtures/demos")).unwrap();
    let (mut target, others): (Vec<_>, Vec<_>) = demos.into_iter().partition(|d| d.name() == OBJECT);
    let target = target.pop().unwrap();
    let mut job = Job::new(Recipe::Multi, 0);
    job.iterations = Some(256);
    let out = scratch("vision-grasp-model");
    let device = Device::flex().autodiff();
    let output = Output {
        dir: &out,
        test_accuracy: false,
    };
    let written = train_and_export(
        &job,
        &target,
        &others,
        output,
        &device,
        &AtomicBool::new(false),
        &mut |_| {},
    )
    .unwrap();
    println!(
        "trained {OBJECT}: validation accuracy {:.3}",
        written.card.validation_accuracy
    );
    std::fs::read(out.join(format!("{OBJECT}.onnx"))).unwrap()
}

#[test]
fn points_at_the_block_and_finds_its_rotation_within_one_step() {
    let model = trained_model();
    let rt = runtime();
    let loaded = rt.load(&wasm("vision-grasp")).unwrap();
    // Generous budgets: this test is about answers; speed is `cargo xtask bench perception`.
    let limits = Limits {
        memory_bytes: 512 << 20,
        call_budget: Duration::from_secs(20),
        configure_budget: Duration::from_secs(60),
    };
    let mut p = rt.instantiate(&loaded, limits, &model, "").unwrap();
    let demo = demo_image(OBJECT);
    // Turned about the image centre, or moved: GraspNet's map has a 16 px stride and the
    // network answers only for an object within a few pixels of a cell's centre (positives
    // are exact centre crops), so a block turned *and* moved can fall between cells; the
    // servo's tracking windows are what will close that gap (see docs/plugins.md).
    for (du, dv, deg) in [
        (0.0, 0.0, 0.0),
        (64.0, -40.0, 0.0),
        (-48.0, 32.0, 0.0),
        (0.0, 0.0, 30.0),
        (0.0, 0.0, -40.0),
    ] {
        let t = Instant::now();
        let a = p.step(&frame_from(&moved(&demo, du, dv, deg), 0)).unwrap();
        println!("moved ({du}, {dv}) turned {deg}: {a:?} in {:?}", t.elapsed());
        assert!(a.seen, "not seen");
        assert!(
            (a.du - du).hypot(a.dv - dv) < 10.0,
            "direction ({}, {}) for a block at ({du}, {dv})",
            a.du,
            a.dv
        );
        assert!(
            (a.yaw_deg - deg).abs() <= 10.0,
            "rotation {} for {deg}",
            a.yaw_deg
        );
        assert_eq!(a.aligned, du == 0.0 && dv == 0.0 && deg == 0.0);
    }
    let map = p.activation(&frame_from(&demo, 0)).unwrap();
    assert_eq!((map.width, map.height), (33, 23));
    assert_eq!((map.stride, map.offset), (16.0, 62.0));
}

#[test]
fn a_file_that_is_not_a_graspnet_model_is_refused_with_the_reason() {
    let rt = runtime();
    let loaded = rt.load(&wasm("vision-grasp")).unwrap();
    let e = rt.instantiate(&loaded, limits(), b"not onnx", "").err().unwrap();
    assert!(e.to_string().contains("not an ONNX file"), "{e}");
}
