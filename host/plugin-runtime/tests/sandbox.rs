//! Misbehaving plugins, built in the suite (plugins/testing): each is stopped within its
//! budget and reported with its name and the reason; the host carries on.

mod common;

use common::*;
use plugin_runtime::{Frame, PluginError};
use std::time::{Duration, Instant};

fn frame() -> Frame {
    Frame {
        width: 640,
        height: 480,
        rgb: vec![128; 640 * 480 * 3],
        stamp_ns: 1,
    }
}

/// One runtime and one compiled component for the whole file: the tests run in parallel, and
/// compiling per test would load the machine the budgets are measured on.
fn misbehave() -> &'static (plugin_runtime::Runtime, plugin_runtime::Loaded) {
    static SHARED: std::sync::OnceLock<(plugin_runtime::Runtime, plugin_runtime::Loaded)> =
        std::sync::OnceLock::new();
    SHARED.get_or_init(|| {
        let rt = runtime();
        let loaded = rt.load(&wasm("misbehave")).unwrap();
        (rt, loaded)
    })
}

fn step_with(mode: &str) -> (Result<plugin_runtime::Action, PluginError>, Duration) {
    let (rt, loaded) = misbehave();
    let mut p = rt.instantiate(loaded, limits(), &[5], mode).unwrap();
    let t = Instant::now();
    let r = p.step(&frame());
    let took = t.elapsed();
    if r.is_err() && !matches!(r, Err(PluginError::Failed { .. })) {
        // A failed instance stays failed.
        assert!(matches!(p.step(&frame()), Err(PluginError::Spent { .. })));
    }
    (r, took)
}

#[test]
fn a_well_behaved_plugin_answers() {
    let (r, _) = step_with("ok");
    let a = r.unwrap();
    assert!(a.seen && a.score == 0.5);
}

/// misbehave is built against the contract's previous version (plugins/wit-0.2.0): it loads
/// as that, and its answer arrives in the current contract, its candidate list as the
/// rotation search.
#[test]
fn a_plugin_of_the_previous_contract_loads_and_its_answer_is_adapted() {
    let (_, loaded) = misbehave();
    assert_eq!(loaded.world, "cellhost:vision/vision-plugin@0.2.0");
    assert_eq!(plugin_runtime::WORLDS[1], loaded.world);
    let a = step_with("ok").0.unwrap();
    let search = a.search.expect("0.2.0's candidate list, as the search");
    assert_eq!((search.rotations_deg, search.winner), (vec![0.0], 0));
    // Its heatmap and its log lines cross the adapter too (the log test below, the maps here).
    let (rt, loaded) = misbehave();
    let mut p = rt.instantiate(loaded, limits(), &[5], "ok").unwrap();
    let map = p.activation(&frame()).unwrap();
    assert_eq!(map.values.len(), (map.width * map.height) as usize);
}

#[test]
fn an_endless_loop_is_cut_off_within_the_budget() {
    let (r, took) = step_with("loop");
    let e = r.unwrap_err();
    assert!(matches!(e, PluginError::OverBudget { .. }), "{e}");
    assert!(
        e.to_string().contains("misbehave") && e.to_string().contains("budget"),
        "{e}"
    );
    assert!(
        took < limits().call_budget + Duration::from_millis(100),
        "cut off after {took:?}"
    );
}

#[test]
fn a_memory_bomb_hits_the_cap() {
    let (r, _) = step_with("bomb");
    let e = r.unwrap_err();
    assert!(matches!(e, PluginError::OutOfMemory { .. }), "{e}");
    assert!(e.to_string().contains("memory limit"), "{e}");
}

#[test]
fn a_trap_is_reported_with_the_plugin_and_the_call() {
    let (r, _) = step_with("trap");
    let e = r.unwrap_err();
    assert!(matches!(e, PluginError::Trap { call: "step", .. }), "{e}");
    assert!(e.to_string().contains("misbehave"), "{e}");
}

#[test]
fn nan_is_refused_before_the_host_acts_on_it() {
    let (r, _) = step_with("nan");
    let e = r.unwrap_err();
    assert!(matches!(e, PluginError::Garbage { .. }), "{e}");
    assert!(e.to_string().contains("du is NaN"), "{e}");
}

#[test]
fn a_plugin_error_is_passed_on_and_the_instance_lives() {
    let (r, _) = step_with("error");
    let e = r.unwrap_err();
    assert!(e.to_string().contains("asked to fail"), "{e}");
}

#[test]
fn a_plugin_cannot_read_host_files() {
    let (r, _) = step_with("read");
    let a = r.unwrap();
    assert!(!a.seen, "the plugin read a host file");
}

#[test]
fn a_configure_that_never_returns_is_cut_off() {
    let (rt, loaded) = misbehave();
    let mut l = limits();
    l.configure_budget = Duration::from_millis(300);
    let t = Instant::now();
    let e = rt.instantiate(loaded, l, &[], "configure-loop").err().unwrap();
    assert!(
        matches!(
            e,
            PluginError::OverBudget {
                call: "configure",
                ..
            }
        ),
        "{e}"
    );
    assert!(t.elapsed() < Duration::from_secs(2));
}

#[test]
fn the_wrong_world_is_refused_at_load() {
    let e = runtime().load(&wasm("wrong-world")).err().unwrap();
    assert!(matches!(e, PluginError::WrongWorld { .. }), "{e}");
    assert!(e.to_string().contains("wrong_world"), "{e}");
}

#[test]
fn not_a_component_is_refused_at_load() {
    let d = scratch("garbage");
    let p = d.join("junk.wasm");
    std::fs::write(&p, b"\0asm but not really").unwrap();
    let e = runtime().load(&p).err().unwrap();
    assert!(matches!(e, PluginError::Compile { .. }), "{e}");
    assert!(e.to_string().contains("junk.wasm"), "{e}");
}

#[test]
fn compiled_components_are_cached_on_disk() {
    let d = scratch("cache");
    let first = plugin_runtime::Runtime::new(Some(d.clone())).unwrap();
    assert!(!first.load(&wasm("template-match")).unwrap().from_cache);
    drop(first);
    let again = plugin_runtime::Runtime::new(Some(d.clone())).unwrap();
    let t = Instant::now();
    let loaded = again.load(&wasm("template-match")).unwrap();
    assert!(loaded.from_cache, "a restart recompiled");
    println!("load from cache: {:?}", t.elapsed());
    // A damaged cache file is recompiled, not trusted.
    for f in std::fs::read_dir(&d).unwrap() {
        std::fs::write(f.unwrap().path(), b"damaged").unwrap();
    }
    let third = plugin_runtime::Runtime::new(Some(d)).unwrap();
    assert!(!third.load(&wasm("template-match")).unwrap().from_cache);
}

#[test]
fn a_runtime_compiles_a_component_once_and_again_only_when_its_bytes_change() {
    let d = scratch("memo");
    let p = d.join("plugin.wasm");
    std::fs::copy(wasm("template-match"), &p).unwrap();
    let rt = runtime();
    assert!(!rt.load(&p).unwrap().from_cache);
    // Every pick starts its plugin: the second start takes the first one's code.
    assert!(rt.load(&p).unwrap().from_cache, "compiled twice");
    // A new version under the same name (a hot swap) is compiled, not the old code reused.
    std::fs::copy(wasm("misbehave"), &p).unwrap();
    assert!(
        !rt.load(&p).unwrap().from_cache,
        "a changed component was not recompiled"
    );
}

#[test]
fn a_compiler_program_is_called_with_the_cache_and_the_component_and_its_failure_is_survived() {
    let d = scratch("elsewhere");
    let seen = d.join("args");
    let cache = d.join("cache");
    let rt = plugin_runtime::Runtime::new(Some(cache.clone()))
        .unwrap()
        .compile_elsewhere(
            "sh".into(),
            vec![
                "-c".into(),
                format!("echo \"$@\" > {}; exit 1", seen.display()).into(),
                "compiler".into(),
            ],
        );
    let w = wasm("template-match");
    let loaded = rt.load(&w).unwrap();
    assert!(!loaded.from_cache);
    let args = std::fs::read_to_string(&seen).unwrap();
    assert_eq!(
        args.trim(),
        format!("--cache {} {}", cache.display(), w.display())
    );
    // Compiled here instead, and cached for the next start.
    assert_eq!(std::fs::read_dir(&cache).unwrap().count(), 1);
}

#[test]
fn a_plugins_log_reaches_the_sink_under_its_name_as_single_lines_at_a_bounded_rate() {
    let lines = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
    let seen = lines.clone();
    let rt = runtime().log_to(std::sync::Arc::new(move |plugin, level, message| {
        let line = format!("{plugin} {}: {message}", plugin_runtime::level_name(level));
        seen.lock().unwrap().push(line);
    }));
    let loaded = rt.load(&wasm("misbehave")).unwrap();
    let mut p = rt.instantiate(&loaded, limits(), &[5], "chatter").unwrap();
    p.step(&frame()).unwrap();
    let got = lines.lock().unwrap().clone();
    // 200 lines asked for in one tick; ten a second get through.
    assert_eq!(got.len(), 10, "{got:#?}");
    for l in &got {
        assert!(l.starts_with("misbehave warn: line "), "{l}");
        assert!(!l.chars().any(char::is_control), "{l:?}");
    }
    std::thread::sleep(Duration::from_millis(1100));
    p.step(&frame()).unwrap();
    let next = lines.lock().unwrap()[10].clone();
    assert!(next.contains("(190 earlier lines not shown"), "{next}");
}

#[test]
fn hostile_frames_and_views_at_the_inference_import_get_answers_or_reasons_and_the_host_lives() {
    // A network the host runs natively (graspnet's export, untrained), asked by a plugin for
    // maps of 1-px frames, views far outside, frames whose bytes do not match their size...
    let mut meta = graspnet::export::geometry_metadata();
    meta.push(("object".into(), "untrained".into()));
    let device = burn::prelude::Device::flex();
    let onnx = graspnet::export::to_onnx(&graspnet::model::GraspNet::new(&device), &meta);
    let (rt, loaded) = misbehave();
    let mut l = limits();
    // The cases run in one call: time is not what this test is about.
    l.call_budget = Duration::from_secs(20);
    let mut p = rt.instantiate(loaded, l, &onnx, "hostile-views").unwrap();
    let report = match p.step(&frame()) {
        Err(PluginError::Failed { message, .. }) => message,
        other => panic!("the plugin's report, not {other:?}"),
    };
    let answer = |case: &str| -> &str {
        let prefix = format!("{case}: ");
        report
            .lines()
            .find_map(|l| l.strip_prefix(prefix.as_str()))
            .unwrap_or_else(|| panic!("no answer for {case} in:\n{report}"))
    };
    // Degenerate but valid: the frame mirrored, every value a sigmoid's.
    for case in [
        "1x1",
        "1x480 far",
        "480x1 edge",
        "2x3 turned",
        "4096x2 straddling",
    ] {
        let a = answer(case);
        let (cells, range) = a
            .strip_prefix("ok 1 maps of ")
            .and_then(|r| r.split_once(" cells "))
            .unwrap_or_else(|| panic!("{case}: {a}"));
        assert!(cells.parse::<usize>().unwrap() > 0, "{case}: {a}");
        let (low, high) = range.split_once("..").unwrap();
        let (low, high): (f32, f32) = (low.parse().unwrap(), high.parse().unwrap());
        assert!(
            (0.0..=1.0).contains(&low) && (0.0..=1.0).contains(&high) && low <= high,
            "{case}: {a}"
        );
    }
    // Refused, saying why.
    for (case, why) in [
        ("short bytes", "has 48 bytes, found 47"),
        ("long bytes", "has 48 bytes, found 49"),
        ("zero side", "each side must be"),
        ("side past the limit", "each side must be"),
        ("empty view", "each side must be"),
        ("not a number", "non-finite or absurd"),
        ("infinite turn", "non-finite or absurd"),
        ("absurd place", "non-finite or absurd"),
        ("too many views", "at most 32"),
        ("too many pixels", "view pixels in one call"),
    ] {
        let a = answer(case);
        assert!(a.starts_with("error ") && a.contains(why), "{case}: {a}");
    }
    // And the host goes on serving plugins.
    let (r, _) = step_with("ok");
    assert!(r.unwrap().seen);
}
