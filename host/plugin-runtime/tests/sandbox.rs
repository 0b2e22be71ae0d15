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
