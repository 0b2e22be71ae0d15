//! Hot swap during a running loop of steps: no missed tick, the new version's actions appear,
//! and a broken new version leaves the old one running.

mod common;

use common::*;
use plugin_runtime::{Frame, HotPlugin, Runtime, Source, SwapEvent};
use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, Instant};

fn write_atomically(path: &Path, bytes: &[u8]) {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, bytes).unwrap();
    std::fs::rename(&tmp, path).unwrap();
}

#[test]
fn a_new_model_takes_over_between_ticks_and_a_broken_plugin_does_not() {
    let d = scratch("swap");
    let (wasm, model) = (d.join("misbehave.wasm"), d.join("model.bin"));
    std::fs::copy(wasm_path(), &wasm).unwrap();
    std::fs::write(&model, [3]).unwrap();
    let runtime = Arc::new(Runtime::new(None).unwrap());
    let source = Source {
        wasm: wasm.clone(),
        model: model.clone(),
        config: "ok".into(),
    };
    let mut hot = HotPlugin::start(runtime, source, limits()).unwrap();
    let frame = Frame {
        width: 64,
        height: 48,
        rgb: vec![0; 64 * 48 * 3],
        stamp_ns: 0,
    };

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
