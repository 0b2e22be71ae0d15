//! `cargo xtask bench perception`'s Rust side: tract native on the nine-plane batch, one
//! `step` of each plugin inside wasmtime on a 640x480 frame, and a hot swap of vision-grasp's
//! model during a 30 Hz loop of steps. One JSON line per measurement: its median and fastest
//! sample, and with a reference, the same of ONNX Runtime's batches timed one beside each
//! sample (`reference`).
//!
//!     perception-bench MODEL.onnx DEMO_FRAME.png TARGET_DIR [PYTHON ORT_SCRIPT]

mod reference;

use plugin_runtime::{Frame, HotPlugin, Limits, Runtime, Source, SwapEvent};
use reference::Reference;
use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, Instant};
use tract_onnx::prelude::*;

fn median(mut t: Vec<f64>) -> f64 {
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

/// A measurement's median and fastest sample (ms); with a reference, the same of its samples.
#[derive(Clone, Copy)]
struct Figure {
    median: f64,
    fastest: f64,
    reference: Option<(f64, f64)>,
}

impl Figure {
    fn of(ms: Vec<f64>, reference: Vec<f64>) -> Self {
        let fastest = |t: &[f64]| t.iter().copied().fold(f64::INFINITY, f64::min);
        Self {
            fastest: fastest(&ms),
            median: median(ms),
            reference: (!reference.is_empty()).then(|| (median(reference.clone()), fastest(&reference))),
        }
    }

    /// One figure with no reference: a measurement of its own kind (a swap, a slowest tick).
    fn alone(ms: f64) -> Self {
        Self::of(vec![ms], vec![])
    }
}

/// Samples of a measurement (ms), each taken right after one of the reference's.
struct Timing {
    reference: Option<Reference>,
}

impl Timing {
    /// `sample` timed `runs` times, each right after an untimed one: both sides are timed on
    /// their second run in a row, with their caches as a loop of them leaves them.
    fn repeated(&mut self, runs: usize, mut sample: impl FnMut()) -> anyhow::Result<Figure> {
        self.samples(runs, || {
            sample();
            let t = Instant::now();
            sample();
            Ok(t.elapsed().as_secs_f64() * 1e3)
        })
    }

    /// `runs` samples that time themselves, each after one of the reference's.
    fn samples(
        &mut self,
        runs: usize,
        mut sample: impl FnMut() -> anyhow::Result<f64>,
    ) -> anyhow::Result<Figure> {
        let (mut ms, mut reference) = (vec![], vec![]);
        for _ in 0..runs {
            if let Some(r) = &mut self.reference {
                std::thread::sleep(SETTLE);
                reference.push(r.sample()?);
                std::thread::sleep(SETTLE);
            }
            ms.push(sample()?);
        }
        Ok(Figure::of(ms, reference))
    }
}

const RUNS: usize = 10;

/// A pause between the two sides: ONNX Runtime's threads spin on after a batch, as rayon's do
/// after a map, and either would take a core from the other's next sample (measured: the whole
/// search 22-24 ms right after a batch, 15.5-16.3 ms with ONNX Runtime's spinning off).
const SETTLE: Duration = Duration::from_millis(20);

/// New instances whose first step is timed: a first step has no untimed run before it, so it
/// is noisier than the others, and a new instance costs only ~20 ms to make.
const FIRSTS: usize = 20;

fn report(what: &str, f: Figure) {
    let (reference, reference_fastest) = f.reference.unzip();
    println!(
        "{}",
        serde_json::json!({
            "what": what,
            "median_ms": f.median,
            "fastest_ms": f.fastest,
            "reference_ms": reference,
            "reference_fastest_ms": reference_fastest,
        })
    );
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    anyhow::ensure!(
        args.len() == 4 || args.len() == 6,
        "usage: perception-bench MODEL.onnx DEMO_FRAME.png TARGET_DIR [PYTHON ORT_SCRIPT]"
    );
    let (model, demo, target) = (Path::new(&args[1]), Path::new(&args[2]), Path::new(&args[3]));
    let reference = match &args[4..] {
        [python, script] => Some(Reference::start(Path::new(python), Path::new(script), model)?),
        _ => None,
    };
    let mut timing = Timing { reference };
    let onnx = std::fs::read(model)?;

    // As a batch (the reference's shape) and one plane at a time: tract 0.23 runs a batch of n
    // several times slower than n single runs.
    let planned = |n: usize| {
        tract_onnx::onnx()
            .model_for_read(&mut &onnx[..])?
            .with_input_fact(0, f32::fact([n, 3, 480, 640]).into())?
            .into_optimized()?
            .into_runnable()
    };
    let (batch, single) = (planned(9)?, planned(1)?);
    let plane = |n: usize| Tensor::from_shape(&[n, 3, 480, 640], &vec![0.1f32; n * 3 * 480 * 640]);
    let (x9, x1) = (plane(9)?, plane(1)?);
    report(
        "tract native, 9 planes as a batch",
        timing.repeated(RUNS, || {
            batch.run(tvec!(x9.clone().into())).unwrap();
        })?,
    );
    report(
        "tract native, 9 planes one by one",
        timing.repeated(RUNS, || {
            for _ in 0..9 {
                single.run(tvec!(x1.clone().into())).unwrap();
            }
        })?,
    );

    let img = image::open(demo)?.to_rgb8();
    let frame = Frame {
        width: img.width(),
        height: img.height(),
        rgb: img.into_raw(),
        stamp_ns: 0,
    };
    let runtime = Runtime::new(None)?;
    let limits = Limits {
        memory_bytes: 1 << 30,
        call_budget: Duration::from_secs(30),
        configure_budget: Duration::from_secs(120),
    };
    // The untrained model's scores hover near 0.5: a floor of 0 makes it "see" the target, so
    // that the tracking steps are what is timed. vision_grasp runs its GraspNet both ways: by
    // tract inside the component, and by the host through the `inference` import.
    let whole = "track_radius_px: 0\nconfidence_floor: 0";
    let host = format!("host inference on {}", graspnet::isa::Isa::chosen());
    let runs_of: [(&str, Vec<u8>, String, &str); 5] = [
        (
            "vision_grasp",
            onnx.clone(),
            format!("{whole}\ninference: wasm"),
            "whole frame, in wasm",
        ),
        (
            "vision_grasp",
            onnx.clone(),
            "confidence_floor: 0\ninference: wasm".into(),
            "tracking, in wasm",
        ),
        (
            "vision_grasp",
            onnx.clone(),
            format!("{whole}\ninference: host"),
            &format!("whole frame, {host}"),
        ),
        (
            "vision_grasp",
            onnx.clone(),
            "confidence_floor: 0\ninference: host".into(),
            &format!("tracking, {host}"),
        ),
        (
            "template_match",
            std::fs::read(demo)?,
            "confidence_floor: 0".into(),
            "whole frame",
        ),
    ];
    for (name, model, config, how) in runs_of {
        let loaded = runtime.load(&target.join(format!("wasm32-wasip2/release/{name}.wasm")))?;
        if let Some(inference) = how.strip_prefix("tracking, ") {
            // Each a new instance's first step, as a pick's is: configured, never stepped.
            let firsts = timing.samples(FIRSTS, || {
                let mut p = runtime.instantiate(&loaded, limits, &model, &config)?;
                let first = Instant::now();
                p.step(&frame)?;
                Ok(first.elapsed().as_secs_f64() * 1e3)
            })?;
            report(
                &format!("{name} first step of a new instance, {inference} (whole search, then a window)"),
                firsts,
            );
        }
        let mut p = runtime.instantiate(&loaded, limits, &model, &config)?;
        let a = p.step(&frame)?;
        report(
            &format!(
                "{name} step in wasmtime, {how} ({} rotations)",
                a.search.map_or(1, |s| s.rotations_deg.len())
            ),
            timing.repeated(RUNS, || {
                p.step(&frame).unwrap();
            })?,
        );
    }
    hot_swap(limits, &onnx, &frame, target)
}

/// Tracking steps at 30 Hz while a new model file is written beside them: how long until the
/// new version takes over between two ticks, and the slowest tick meanwhile.
fn hot_swap(limits: Limits, onnx: &[u8], frame: &Frame, target: &Path) -> anyhow::Result<()> {
    let dir = std::env::temp_dir().join(format!("perception-bench-swap-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    // As the host runs it: compiled components cached on disk, so a new model is not a new
    // compilation of the component.
    let runtime = Arc::new(Runtime::new(Some(dir.join("cache")))?);
    let (wasm, model) = (dir.join("vision_grasp.wasm"), dir.join("model.onnx"));
    std::fs::copy(target.join("wasm32-wasip2/release/vision_grasp.wasm"), &wasm)?;
    std::fs::write(&model, onnx)?;
    let source = Source {
        wasm,
        model: Some(model.clone()),
        config: "confidence_floor: 0".into(),
    };
    let mut hot = HotPlugin::start(runtime, source, limits)?;
    // Ticks (ms) before the write, while the new version was built, and its first.
    let (mut before, mut building, mut first) = (vec![], vec![], None);
    let mut written: Option<Instant> = None;
    let mut swap_ms = None;
    for _ in 0..1800 {
        let t = Instant::now();
        let swapped = matches!(hot.poll(), Some(SwapEvent::Swapped { .. }));
        if swapped {
            swap_ms = written.map(|w| w.elapsed().as_secs_f64() * 1e3);
        }
        hot.step(frame)?;
        let ms = t.elapsed().as_secs_f64() * 1e3;
        match (written, swapped) {
            (None, _) => before.push(ms),
            (Some(_), false) => building.push(ms),
            (Some(_), true) => {
                first = Some(ms);
                break;
            }
        }
        if before.len() == 30 && written.is_none() {
            let tmp = model.with_extension("tmp");
            std::fs::write(&tmp, onnx)?;
            std::fs::rename(&tmp, &model)?;
            written = Some(Instant::now());
        }
        std::thread::sleep(Duration::from_secs_f64(1.0 / 30.0).saturating_sub(t.elapsed()));
    }
    let _ = std::fs::remove_dir_all(&dir);
    let (swap_ms, first) = swap_ms
        .zip(first)
        .ok_or_else(|| anyhow::anyhow!("the new model never took over"))?;
    report(
        "hot swap: a new model on disk until it takes over (30 Hz loop)",
        Figure::alone(swap_ms),
    );
    report(
        "hot swap: median tick before (poll + tracking step)",
        Figure::alone(median(before)),
    );
    report(
        "hot swap: slowest tick while the new version was built",
        Figure::alone(building.iter().copied().fold(0.0, f64::max)),
    );
    report(
        "hot swap: the new version's first tick (tracking from its warm-up step)",
        Figure::alone(first),
    );
    Ok(())
}
