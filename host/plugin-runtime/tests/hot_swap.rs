//! Hot swap during a running loop of steps: no missed tick, the new version's actions appear,
//! and a broken new version leaves the old one running.

mod common;

use common::*;
use plugin_runtime::{Frame, HotPlugin, Runtime, Source, SwapEvent};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

fn write_atomically(path: &Path, bytes: &[u8]) {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, bytes).unwrap();
    std::fs::rename(&tmp, path).unwrap();
}

/// A misbehave plugin (model byte 3, so score 0.3) in a scratch folder, running as `mode`.
struct Swapping {
    hot: HotPlugin,
    wasm: PathBuf,
    model: PathBuf,
    frame: Frame,
}

fn swapping(name: &str, mode: &str) -> Swapping {
    let d = scratch(name);
    let (wasm, model) = (d.join("misbehave.wasm"), d.join("model.bin"));
    std::fs::copy(wasm_path(), &wasm).unwrap();
    std::fs::write(&model, [3]).unwrap();
    let runtime = Arc::new(Runtime::new(None).unwrap());
    let source = Source {
        wasm: wasm.clone(),
        model: Some(model.clone()),
        config: mode.into(),
    };
    let hot = HotPlugin::start(runtime, source, limits()).unwrap();
    let frame = Frame {
        width: 64,
        height: 48,
        rgb: vec![0; 64 * 48 * 3],
        stamp_ns: 0,
    };
    Swapping {
        hot,
        wasm,
        model,
        frame,
    }
}

#[test]
fn a_new_model_takes_over_between_ticks_and_a_broken_plugin_does_not() {
    let Swapping {
        mut hot,
        wasm,
        model,
        frame,
    } = swapping("swap", "ok");

    let mut scores = Vec::new();
    let mut refused = None;
    let mut slowest = Duration::ZERO;
    let start = Instant::now();
    let mut tick = 0;
    let mut broken = false;
    while start.elapsed() < Duration::from_secs(20) {
        let t = Instant::now();
        match hot.poll() {
            Some(SwapEvent::Swapped { version }) => println!("tick {tick}: version {version} took over"),
            Some(SwapEvent::Refused(e)) => {
                println!("tick {tick}: refused: {e}");
                refused = Some(e.to_string());
            }
            None => {}
        }
        // Every tick gets an answer: a swap never leaves a tick without a plugin.
        let a = hot.step(&frame).expect("a tick without an answer");
        slowest = slowest.max(t.elapsed());
        scores.push(a.score);
        if tick == 10 {
            write_atomically(&model, &[7]);
        }
        if a.score == 0.7 && !broken {
            write_atomically(&wasm, b"junk, not a component");
            broken = true;
        }
        if refused.is_some() && scores.len() > 2 {
            break;
        }
        tick += 1;
        std::thread::sleep(Duration::from_millis(10));
    }
    let first_new = scores
        .iter()
        .position(|s| *s == 0.7)
        .expect("the new model never took over");
    assert!(scores[..first_new].iter().all(|s| *s == 0.3), "{scores:?}");
    assert!(
        scores[first_new..].iter().all(|s| *s == 0.7),
        "went back or mixed: {scores:?}"
    );
    let refused = refused.expect("the broken component was not reported");
    assert!(refused.contains("misbehave.wasm"), "{refused}");
    assert_eq!(hot.version(), 2, "the broken component must not take over");
    println!("slowest tick (poll + step) while rebuilding: {slowest:?}");
    assert!(
        slowest < Duration::from_millis(100),
        "a tick waited for a rebuild: {slowest:?}"
    );
}

fn wasm_path() -> std::path::PathBuf {
    wasm("misbehave")
}

#[test]
fn a_new_version_has_stepped_once_on_the_newest_frame_before_it_takes_over() {
    let Swapping {
        mut hot,
        model,
        frame,
        ..
    } = swapping("warm", "count");
    let start = Instant::now();
    for tick in 1.. {
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "the new model never took over"
        );
        let swapped = matches!(hot.poll(), Some(SwapEvent::Swapped { .. }));
        let a = hot.step(&frame).unwrap();
        if swapped {
            // Its warm-up step (the whole-frame search of a real plugin) came before this one.
            assert_eq!(a.score, 0.7);
            assert_eq!(a.du, 2.0, "the new version's first tick is not its second step");
            return;
        }
        assert_eq!(a.du, tick as f32);
        if tick == 5 {
            write_atomically(&model, &[7]);
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}
