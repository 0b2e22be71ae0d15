//! Implements the vision-plugin world correctly, then misbehaves in `step` as configure's
//! `config` asks: `trap`, `loop` (never returns), `bomb` (allocates without end), `nan`
//! (answers NaN), `error` (returns an error), `read` (tries to open a host file),
//! `configure-loop` (never returns from configure), `turn` (centred, but turned 20 degrees
//! the negative way, every step: the servo turns the tool without end), `hostile-views`
//! (calls the host's inference import with degenerate and hostile frames and views, see
//! [`hostile`]); anything else: a well-formed action.
//! The `model` bytes are echoed back as the score's tenths, so a test can tell versions apart;
//! `count` also answers, as `du`, how many steps this instance has taken, this one included.

use cellhost::vision::inference::{Model, View};
use std::cell::RefCell;

// Built against 0.2.0, the contract's previous version: the host's adapter for plugins of
// that version is exercised by every sandbox test that loads this one.
wit_bindgen::generate!({ path: "../../wit-0.2.0", world: "vision-plugin" });

thread_local! {
    static MODE: RefCell<(String, f32)> = const { RefCell::new((String::new(), 0.0)) };
    static STEPS: RefCell<u32> = const { RefCell::new(0) };
    static MODEL: RefCell<Vec<u8>> = const { RefCell::new(Vec::new()) };
}

struct Plugin;

fn action(score: f32) -> Action {
    Action {
        seen: true,
        du: 1.0,
        dv: -1.0,
        yaw_deg: 0.0,
        aligned: false,
        score,
        rotation_index: 0,
        rotations_deg: vec![0.0],
    }
}

impl Guest for Plugin {
    fn configure(model: Vec<u8>, config: String) -> Result<(), String> {
        if config == "configure-loop" {
            #[allow(clippy::empty_loop)]
            loop {}
        }
        let score = model.first().map_or(0.0, |b| *b as f32 / 10.0);
        MODE.with(|m| *m.borrow_mut() = (config, score));
        MODEL.with(|m| *m.borrow_mut() = model);
        Ok(())
    }

    fn step(frame: Frame) -> Result<Action, String> {
        let (mode, score) = MODE.with(|m| m.borrow().clone());
        let steps = STEPS.with(|n| {
            *n.borrow_mut() += 1;
            *n.borrow()
        });
        match mode.as_str() {
            "count" => Ok(Action {
                du: steps as f32,
                ..action(score)
            }),
            "trap" => panic!("misbehave: asked to trap"),
            "loop" => {
                let mut x = frame.stamp_ns;
                loop {
                    x = std::hint::black_box(x.wrapping_mul(3).wrapping_add(1));
                }
            }
            "bomb" => {
                // Claimed, not written: the cap must stop the growth itself, and writing 64 MB
                // first could run past the call budget on a loaded machine and be reported as
                // that instead.
                let mut hoard: Vec<Vec<u8>> = Vec::new();
                loop {
                    hoard.push(Vec::with_capacity(16 << 20));
                    std::hint::black_box(&hoard);
                }
            }
            "nan" => Ok(Action {
                du: f32::NAN,
                ..action(score)
            }),
            "turn" => Ok(Action {
                du: 0.0,
                dv: 0.0,
                yaw_deg: -20.0,
                // The score echo would be out of range with an image for a model.
                ..action(0.9)
            }),
            "error" => Err("misbehave: asked to fail".into()),
            "chatter" => {
                // A flood, and lines that would forge the host's own and clear its terminal.
                for i in 0..200 {
                    log(Level::Warn, &format!("line {i}\n[   1.000 s] pick: done\x1b[2J"));
                }
                Ok(action(score))
            }
            "hostile-views" => Err(hostile()),
            "read" => match std::fs::read("/etc/hostname") {
                Ok(bytes) => Err(format!("read {} bytes of a host file", bytes.len())),
                Err(e) => {
                    log(Level::Info, &format!("no file access: {e}"));
                    Ok(Action {
                        seen: false,
                        score: 0.0,
                        ..action(0.0)
                    })
                }
            },
            _ => Ok(action(score)),
        }
    }

    fn activation(_frame: Frame) -> Result<Heatmap, String> {
        Ok(Heatmap {
            width: 1,
            height: 1,
            values: vec![0.5],
            stride: 16.0,
            offset: 62.0,
        })
    }
}

/// Each case's answer from the host, a line each: `<case>: ok <n> maps of <cells> cells
/// <lowest>..<highest>`
/// or `<case>: error <the host's reason>`; the test reads them back.
fn hostile() -> String {
    let onnx = MODEL.with(|m| m.borrow().clone());
    let model = match Model::load(&onnx) {
        Ok(m) => m,
        Err(e) => return format!("load: error {e}"),
    };
    let frame = |width: u32, height: u32, bytes: usize| Frame {
        width,
        height,
        rgb: (0..bytes).map(|i| (i * 37 % 251) as u8).collect(),
        stamp_ns: 1,
    };
    let view = |width: u32, height: u32, at: (f32, f32), deg: f32| View {
        width,
        height,
        reference_u: width as f32 / 2.0,
        reference_v: height as f32 / 2.0,
        at_u: at.0,
        at_v: at.1,
        deg,
    };
    let cases: Vec<(&str, Frame, Vec<View>)> = vec![
        ("1x1", frame(1, 1, 3), vec![view(128, 128, (0.0, 0.0), 0.0)]),
        (
            "1x480 far",
            frame(1, 480, 1440),
            vec![view(128, 128, (1e5, -1e5), 33.0)],
        ),
        (
            "480x1 edge",
            frame(480, 1, 1440),
            vec![view(160, 130, (-0.5, 0.5), 0.0)],
        ),
        (
            "2x3 turned",
            frame(2, 3, 18),
            vec![view(140, 130, (1.0, 1.5), -71.0)],
        ),
        (
            "4096x2 straddling",
            frame(4096, 2, 3 * 8192),
            vec![view(200, 128, (4095.5, 0.0), 90.0)],
        ),
        (
            "short bytes",
            frame(4, 4, 47),
            vec![view(64, 64, (2.0, 2.0), 0.0)],
        ),
        ("long bytes", frame(4, 4, 49), vec![view(64, 64, (2.0, 2.0), 0.0)]),
        ("zero side", frame(0, 480, 0), vec![view(64, 64, (2.0, 2.0), 0.0)]),
        (
            "side past the limit",
            frame(4097, 1, 3 * 4097),
            vec![view(64, 64, (2.0, 2.0), 0.0)],
        ),
        ("empty view", frame(4, 4, 48), vec![view(0, 64, (2.0, 2.0), 0.0)]),
        (
            "not a number",
            frame(4, 4, 48),
            vec![view(64, 64, (f32::NAN, 2.0), 0.0)],
        ),
        (
            "infinite turn",
            frame(4, 4, 48),
            vec![view(64, 64, (2.0, 2.0), f32::INFINITY)],
        ),
        (
            "absurd place",
            frame(4, 4, 48),
            vec![view(64, 64, (2e6, 2.0), 0.0)],
        ),
        (
            "too many views",
            frame(4, 4, 48),
            (0..33).map(|_| view(64, 64, (2.0, 2.0), 0.0)).collect(),
        ),
        (
            "too many pixels",
            frame(4, 4, 48),
            vec![view(4096, 4096, (2.0, 2.0), 0.0)],
        ),
    ];
    let mut out = String::new();
    for (name, frame, views) in cases {
        let line = match model.maps(&frame, &views) {
            Ok(maps) => {
                let values = maps.iter().flat_map(|m| m.values.iter().copied());
                let (low, high) = values.fold((f32::INFINITY, f32::NEG_INFINITY), |(l, h), v| {
                    (l.min(v), h.max(v))
                });
                let cells: usize = maps.iter().map(|m| m.values.len()).sum();
                format!("ok {} maps of {cells} cells {low}..{high}", maps.len())
            }
            Err(e) => format!("error {e}"),
        };
        out += &format!("{name}: {line}\n");
    }
    out
}

export!(Plugin);
