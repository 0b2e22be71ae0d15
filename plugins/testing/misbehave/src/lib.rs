//! Implements the vision-plugin world correctly, then misbehaves in `step` as configure's
//! `config` asks: `trap`, `loop` (never returns), `bomb` (allocates without end), `nan`
//! (answers NaN), `error` (returns an error), `read` (tries to open a host file),
//! `configure-loop` (never returns from configure), `turn` (centred, but turned 20 degrees
//! the negative way, every step: the servo turns the tool without end); anything else: a
//! well-formed action.
//! The `model` bytes are echoed back as the score's tenths, so a test can tell versions apart;
//! `count` also answers, as `du`, how many steps this instance has taken, this one included.

use std::cell::RefCell;

wit_bindgen::generate!({ path: "../../wit", world: "vision-plugin" });

thread_local! {
    static MODE: RefCell<(String, f32)> = const { RefCell::new((String::new(), 0.0)) };
    static STEPS: RefCell<u32> = const { RefCell::new(0) };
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

export!(Plugin);
