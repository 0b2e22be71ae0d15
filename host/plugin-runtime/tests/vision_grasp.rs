//! The GraspNet plugin inside the sandbox, with a model trained by the graspnet crate on the
//! simulator's demonstration frame: it points at the block and finds how it is turned, in
//! frames made from the demonstration and in scenes the simulator rendered (moved, turned,
//! other blocks around; tests/fixtures/scenes, recorded by `cargo xtask fixtures`). Both ways
//! the plugin can run its network: by the host's native inference (its import) and by tract
//! inside the component.

mod common;

use burn::prelude::Device;
use common::*;
use graspnet::demo::load_all;
use graspnet::pipeline::{Check, Output, train_and_export};
use graspnet::recipe::{Job, Recipe};
use plugin_runtime::Limits;
use std::sync::OnceLock;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

const OBJECT: &str = "purple_l";
/// The plugin's two inference paths.
const BOTH: [&str; 2] = ["inference: host", "inference: wasm"];

/// Trained once for all tests of this file.
fn trained_model() -> Vec<u8> {
    static MODEL: OnceLock<Vec<u8>> = OnceLock::new();
    MODEL.get_or_init(train).clone()
}

// Generous budgets: these tests are about answers; speed is `cargo xtask bench perception`.
const LIMITS: Limits = Limits {
    memory_bytes: 512 << 20,
    call_budget: Duration::from_secs(20),
    configure_budget: Duration::from_secs(60),
};

fn train() -> Vec<u8> {
    let demos = load_all(&root().join("graspnet/tests/fixtures/demos")).unwrap();
    let (mut target, others): (Vec<_>, Vec<_>) = demos.into_iter().partition(|d| d.name() == OBJECT);
    let target = target.pop().unwrap();
    // As the train skill trains (multi, its iterations, the check after training): these
    // answers are the ones a user's model gives.
    let job = Job::new(Recipe::Multi, 0);
    let out = scratch("vision-grasp-model");
    let device = Device::flex().autodiff();
    let output = Output {
        dir: &out,
        test_accuracy: false,
        check: Check::DEFAULT,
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
    let limits = LIMITS;
    let demo = demo_image(OBJECT);
    // Each from a fresh instance: a whole-frame search, then its refinement. Moved off the map's
    // grid and turned at once: the dense map (8 px) and the refining window find it.
    for (m, config) in [
        (0.0, 0.0, 0.0),
        (64.0, -40.0, 0.0),
        (-48.0, 32.0, 0.0),
        (0.0, 0.0, 30.0),
        (0.0, 0.0, -40.0),
        (37.0, -23.0, 20.0),
        (-29.0, 41.0, -30.0),
        (13.0, 9.0, 10.0),
        // Between two candidate rotations: the nearer one wins.
        (0.0, 0.0, 15.0),
        (20.0, -12.0, 25.0),
    ]
    .into_iter()
    .flat_map(|m| BOTH.map(|config| (m, config)))
    {
        let (du, dv, deg) = m;
        let mut p = rt.instantiate(&loaded, limits, &model, config).unwrap();
        let t = Instant::now();
        let a = p.step(&frame_from(&moved(&demo, du, dv, deg), 0)).unwrap();
        println!(
            "{config}: moved ({du}, {dv}) turned {deg}: {a:?} in {:?}",
            t.elapsed()
        );
        assert!(a.seen, "not seen");
        assert!(
            (a.du - du).hypot(a.dv - dv) < 6.0,
            "direction ({}, {}) for a block at ({du}, {dv})",
            a.du,
            a.dv
        );
        assert!((a.yaw_deg - deg).abs() <= 5.0, "rotation {} for {deg}", a.yaw_deg);
        assert_eq!(a.aligned, du == 0.0 && dv == 0.0 && deg == 0.0);
    }
    for deg in [15.0, 25.0, 35.0] {
        let mut p = rt.instantiate(&loaded, limits, &model, "").unwrap();
        let a = p.step(&frame_from(&moved(&demo, 0.0, 0.0, deg), 0)).unwrap();
        println!("between steps: turned {deg}: {a:?}");
    }
    let mut p = rt.instantiate(&loaded, limits, &model, "").unwrap();
    let map = p.activation(&frame_from(&demo, 0)).unwrap();
    // The dense map (vision-grasp's exact rewrite): every 8 px instead of 16.
    assert_eq!((map.width, map.height), (65, 45));
    assert_eq!((map.stride, map.offset), (8.0, 62.0));

    // Tracking, as under the servo: the block drifts to the centre and turns back, a few
    // pixels and degrees a frame. After the first step only a window and the rotations next to
    // the last winner are scored, and every step still points at the block.
    let path: Vec<(f32, f32, f32)> = (0..=12)
        .map(|k| {
            let f = 1.0 - k as f32 / 12.0;
            (40.0 * f, -30.0 * f, 30.0 * f)
        })
        .collect();
    let run = |config| {
        let mut p = rt.instantiate(&loaded, limits, &model, config).unwrap();
        path.iter()
            .map(|&(du, dv, deg)| p.step(&frame_from(&moved(&demo, du, dv, deg), 0)).unwrap())
            .collect::<Vec<_>>()
    };
    for config in BOTH {
        let actions = run(config);
        for (k, (a, &(du, dv, deg))) in actions.iter().zip(&path).enumerate() {
            println!("{config}: tracking ({du:.1}, {dv:.1}) turned {deg:.1}: {a:?}");
            assert!(a.seen, "lost at step {k}");
            assert!((a.du - du).hypot(a.dv - dv) < 6.0, "step {k}: {a:?}");
            assert!((a.yaw_deg - deg).abs() < 10.0, "step {k}: {a:?}");
            if k > 0 {
                let searched = a.search.as_ref().map_or(0, |s| s.rotations_deg.len());
                assert!(searched <= 4, "step {k} searched everything: {a:?}");
            }
        }
        assert!(actions.last().unwrap().aligned);
        // Deterministic: the same frames in the same order, the same actions.
        assert_eq!(format!("{:?}", run(config)), format!("{actions:?}"));
    }
}

/// The scenes the simulator rendered, then the demonstration moved and turned.
fn scene_frames() -> Vec<plugin_runtime::Frame> {
    let dir = root()
        .join("host/plugin-runtime/tests/fixtures/scenes")
        .join(OBJECT);
    let scenes = graspnet::scene::load(&dir).unwrap();
    let mut frames: Vec<_> = scenes
        .iter()
        .map(|s| frame_from(&image::open(dir.join(&s.frame)).unwrap().to_rgb8(), 0))
        .collect();
    frames.push(frame_from(&moved(&demo_image(OBJECT), 21.0, -13.0, -25.0), 0));
    frames
}

#[test]
fn the_hosts_inference_and_the_plugins_own_give_the_same_actions() {
    let model = trained_model();
    let rt = runtime();
    let loaded = rt.load(&wasm("vision-grasp")).unwrap();
    for frame in &scene_frames() {
        let [host, own] = BOTH.map(|config| {
            let mut p = rt.instantiate(&loaded, LIMITS, &model, config).unwrap();
            let first = p.step(frame).unwrap();
            (first, p.step(frame).unwrap(), p.activation(frame).unwrap())
        });
        println!("host {:?}\nwasm {:?}", host.0, own.0);
        for (h, w) in [(&host.0, &own.0), (&host.1, &own.1)] {
            assert_eq!(
                (h.seen, h.aligned, h.search.as_ref().map(|s| s.winner)),
                (w.seen, w.aligned, w.search.as_ref().map(|s| s.winner))
            );
            assert_eq!(
                h.search.as_ref().map(|s| &s.rotations_deg),
                w.search.as_ref().map(|s| &s.rotations_deg)
            );
            assert!(
                (h.du - w.du).abs() < 0.01 && (h.dv - w.dv).abs() < 0.01,
                "{h:?} / {w:?}"
            );
            assert!((h.score - w.score).abs() < 1e-5, "{h:?} / {w:?}");
        }
        let (h, w) = (&host.2, &own.2);
        assert_eq!(
            (h.width, h.height, h.stride, h.offset),
            (w.width, w.height, w.stride, w.offset)
        );
        let worst = h
            .values
            .iter()
            .zip(&w.values)
            .map(|(a, b)| (a - b).abs())
            .fold(0f32, f32::max);
        assert!(worst < 1e-5, "the maps differ by {worst}");
    }
}

#[test]
fn preparing_for_frames_at_configure_changes_no_action() {
    // Configure prepares the inference on a blank frame (`frame_size`, 640x480 by default):
    // nothing a step remembers may come of it. Steps through moved and rendered frames, so
    // that whole searches, tracking and a lost target all follow it.
    let frames = scene_frames();
    let model = trained_model();
    let rt = runtime();
    let loaded = rt.load(&wasm("vision-grasp")).unwrap();
    for inference in BOTH {
        let [none, default, other] = ["frame_size: null", "", "frame_size: [320, 240]"].map(|size| {
            let config = format!("{inference}\n{size}");
            let mut p = rt.instantiate(&loaded, LIMITS, &model, &config).unwrap();
            let actions: Vec<String> = frames
                .iter()
                .flat_map(|f| [f, f])
                .map(|f| format!("{:?}", p.step(f).unwrap()))
                .collect();
            actions
        });
        assert_eq!(none, default, "{inference}");
        assert_eq!(none, other, "{inference}");
    }
    for (size, says) in [
        ("[0, 480]", "each side must be 1..=4096"),
        ("[640, 5000]", "each side must be 1..=4096"),
        ("640", "give [width, height], or null"),
    ] {
        let config = format!("frame_size: {size}");
        let e = rt.instantiate(&loaded, LIMITS, &model, &config).err().unwrap();
        let e = format!("{e:#}");
        assert!(e.contains("frame_size") && e.contains(says), "{config}: {e}");
    }
}

#[test]
fn a_model_the_host_cannot_run_stays_in_the_plugin_or_is_refused() {
    // A graspnet network whose metadata says nothing of its pixels' layout: the plugin does
    // not need that key, the host's check of graspnet's geometry does.
    let device = Device::flex();
    let mut meta = graspnet::export::geometry_metadata();
    meta.retain(|(k, _)| k != "pixel_layout");
    meta.push(("object".into(), "untrained".into()));
    let onnx = graspnet::export::to_onnx(&graspnet::model::GraspNet::new(&device), &meta);
    let rt = runtime();
    let loaded = rt.load(&wasm("vision-grasp")).unwrap();
    let e = rt
        .instantiate(&loaded, LIMITS, &onnx, "inference: host")
        .err()
        .unwrap();
    assert!(
        e.to_string().contains("the host cannot run this model natively"),
        "{e}"
    );
    assert!(e.to_string().contains("pixel_layout"), "{e}");
    let frame = frame_from(&demo_image(OBJECT), 0);
    for config in ["", "inference: auto", "inference: wasm"] {
        let mut p = rt.instantiate(&loaded, LIMITS, &onnx, config).unwrap();
        p.step(&frame).unwrap();
    }
    let e = rt
        .instantiate(&loaded, LIMITS, &onnx, "inference: gpu")
        .err()
        .unwrap();
    assert!(e.to_string().contains("inference"), "{e}");
}

#[test]
fn a_file_that_is_not_a_graspnet_model_is_refused_with_the_reason() {
    let rt = runtime();
    let loaded = rt.load(&wasm("vision-grasp")).unwrap();
    let e = rt.instantiate(&loaded, limits(), b"not onnx", "").err().unwrap();
    assert!(e.to_string().contains("not an ONNX file"), "{e}");
}

#[test]
fn finds_the_block_in_scenes_the_simulator_rendered() {
    let dir = root()
        .join("host/plugin-runtime/tests/fixtures/scenes")
        .join(OBJECT);
    let scenes = graspnet::scene::load(&dir).unwrap();
    assert!(scenes.len() >= 5);
    let model = trained_model();
    let rt = runtime();
    let loaded = rt.load(&wasm("vision-grasp")).unwrap();
    for (s, config) in scenes.iter().flat_map(|s| BOTH.map(|c| (s, c))) {
        let img = image::open(dir.join(&s.frame)).unwrap().to_rgb8();
        let mut p = rt.instantiate(&loaded, LIMITS, &model, config).unwrap();
        let a = p.step(&frame_from(&img, 0)).unwrap();
        let (du, dv) = ((s.aim[0] - 319.5) as f32, (s.aim[1] - 239.5) as f32);
        println!(
            "{config}, {}: moved {:?} m, turned {} on the table, {} in the image, block at {:?}, among {:?}: {a:?}",
            s.frame, s.moved_m, s.turned_on_table_deg, s.turned_deg, s.block_pixel, s.others
        );
        assert!(a.seen, "{}: not seen", s.frame);
        let off = (a.du - du).hypot(a.dv - dv);
        assert!(
            off < 6.0,
            "{}: {off:.1} px from the block at ({du:.1}, {dv:.1})",
            s.frame
        );
        assert!(
            (a.yaw_deg as f64 - s.turned_deg).abs() <= 6.0,
            "{}: rotation {} for {}",
            s.frame,
            a.yaw_deg,
            s.turned_deg
        );
    }
}
