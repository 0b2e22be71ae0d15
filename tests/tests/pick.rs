//! Teach -> train -> pick in the simulated cell, in lockstep, judged by the simulator's ground
//! truth: every block taught (as a cell is set up: each model learns the others as
//! negatives), three trained and picked, two of them a look-alike pair placed next to each
//! other; the plugin installed anew during the last pick's servo phase, which takes it over. Then one block trained
//! and picked in the realtime clock, where perception's latency counts: every camera frame is
//! used once the target is tracked.

use e2e::{Sim, Workspace, cellhost_run, root, run, watch};

const BLOCKS: [&str; 3] = ["red_cube", "red_cuboid", "purple_l"];

/// How far above the table a picked block's bottom must be.
const LIFTED_M: f64 = 0.05;

#[test]
fn taught_blocks_are_picked_wherever_they_lie_even_next_to_their_look_alike() {
    let sim = Sim::start("lockstep");
    let c = sim.client();
    let ws = Workspace::new();
    // The plugins come from a folder of their own, so that this test can install a new
    // version of one while it runs.
    let plugins = plugin_folder::Folder::new(ws.path().join("plugins"));
    let manifest = root().join("plugins/vision-grasp/plugin.yaml");
    let wasm = root().join("target/wasm32-wasip2/release/vision_grasp.wasm");
    plugins
        .install(&manifest, &wasm)
        .expect("the vision-grasp plugin is built (cargo xtask setup)");
    let plugins_arg = plugins.dir.display().to_string();

    let mut steps = String::new();
    for b in &sim.cell.blocks {
        let b = &b.name;
        steps += &format!("  - {{call: teach, with: {{object: {b}, by: sim_operator}}}}\n");
    }
    for b in BLOCKS {
        steps += &format!("  - {{call: train, with: {{object: {b}, recipe: multi}}}}\n");
    }
    let teach = ws.program("teach-and-train", &steps);
    let done = run(cellhost_run(&teach, &sim, &["--train-iterations", "200"]));
    assert!(
        done.status.success(),
        "teaching and training failed:\n{}",
        done.log
    );
    for b in BLOCKS {
        assert!(ws.path().join(format!("demos/{b}/frame.png")).exists());
        assert!(ws.path().join(format!("models/{b}.onnx")).exists());
    }
    // Every block taught at the turn nearer home's of the two that grasp the same, so that the
    // wrist has room for the servo's turns either way.
    for demo in graspnet::demo::load_all(&ws.path().join("demos")).unwrap() {
        let yaw = cell_protocol::Pose(demo.record.grasp_pose).yaw().to_degrees();
        assert!(yaw.abs() <= 90.01, "{} taught at yaw {yaw:.1}", demo.name());
    }

    for (i, b) in BLOCKS.iter().enumerate() {
        let program = ws.program(
            &format!("pick-{b}"),
            &format!(
                "  - {{call: sim_shuffle, with: {{object: {b}, offset_m: 0.08, turn_deg: 45, others: 3, seed: {}}}}}\n  - {{call: move_to, with: {{pose: home}}}}\n  - {{call: pick, with: {{object: {b}}}}}\n",
                i + 7
            ),
        );
        let hot_swap = i == BLOCKS.len() - 1;
        let cmd = cellhost_run(&program, &sim, &["--plugins", &plugins_arg]);
        let done = watch(cmd, |line| {
            // The plugin is loaded and the loop starts: install a new version over it.
            if hot_swap && line.contains("ready in") {
                plugins.install(&manifest, &wasm).unwrap();
            }
        });
        assert!(done.status.success(), "picking {b} failed:\n{}", done.log);

        let truth = sim.truth(&c, b);
        let size = sim.cell.block(b).unwrap().size_mm;
        let bottom = truth.top_z - size[2] / 1000.0;
        assert!(truth.grasped, "{b} is not between the fingers: {truth:?}");
        assert!(bottom >= LIFTED_M, "{b} is only {bottom:.3} m above the table");

        // Its look-alike was on the table with it.
        let twin = sim.cell.block(b).unwrap().lookalike.clone();
        if let Some(twin) = twin {
            let t = sim.truth(&c, &twin);
            assert!(
                !t.parked && !t.grasped,
                "{b}'s look-alike {twin} was not on the table"
            );
        }
        let report = ws.last_report();
        let overlays = std::fs::read_dir(report.join("overlays")).unwrap().count();
        assert!(overlays >= 1, "no activation overlay in {}", report.display());
        let outcome = std::fs::read_to_string(report.join("outcome.json")).unwrap();
        assert!(outcome.contains("\"ok\": true"), "{outcome}");
        if hot_swap {
            assert!(
                done.log.contains("plugin swapped: version 2"),
                "the plugin was not swapped during the servo:\n{}",
                done.log
            );
        }
    }
    drop(sim);
    realtime_pick_uses_every_frame(&ws);
}

/// The red cube trained again and picked in a realtime cell. The simulator's camera is off
/// while it trains and on again for the pick. Only a step that leaves less than half a frame
/// period to spare (the first, whole-frame search; a slow moment of a loaded machine) may let
/// frames go unused.
fn realtime_pick_uses_every_frame(ws: &Workspace) {
    let sim = Sim::start("realtime");
    let program = ws.program(
        "pick-realtime",
        "  - {call: train, with: {object: red_cube, recipe: multi}}\n  - {call: sim_shuffle, with: {object: red_cube, offset_m: 0.08, turn_deg: 45, others: 3, seed: 7}}\n  - {call: move_to, with: {pose: home}}\n  - {call: pick, with: {object: red_cube}}\n",
    );
    let done = run(cellhost_run(&program, &sim, &["--train-iterations", "200"]));
    assert!(done.status.success(), "the realtime pick failed:\n{}", done.log);
    assert!(
        done.log.contains("the simulator's camera is off while training"),
        "{}",
        done.log
    );
    assert!(sim.truth(&sim.client(), "red_cube").grasped, "{}", done.log);
    let report = ws.last_report();
    let servo = std::fs::read_dir(&report)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.file_name().unwrap().to_string_lossy().starts_with("servo-"))
        .expect("a servo summary in the report");
    let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(servo).unwrap()).unwrap();
    eprintln!("realtime servo: {s}");
    assert!(s["steps"].as_u64().unwrap() >= 10, "{s}");
    assert_eq!(
        s["frames_skipped_by_fast_steps"], 0,
        "frames went unused while the plugin kept up: {s}"
    );
    // The trace a failed pick is diagnosed from: a row per step, in time, ending aligned.
    let trace = s["trace"].as_array().expect("a step trace");
    assert_eq!(trace.len() as u64, s["steps"].as_u64().unwrap());
    let t: Vec<f64> = trace.iter().map(|r| r["t_s"].as_f64().unwrap()).collect();
    assert!(t.windows(2).all(|w| w[0] <= w[1]), "{t:?}");
    assert_eq!(trace.last().unwrap()["aligned"], true);
    assert_eq!(trace[0]["tool"].as_array().unwrap().len(), 3);
}
