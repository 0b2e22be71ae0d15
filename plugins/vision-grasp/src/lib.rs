//! The vision-grasp plugin: GraspNet (an ONNX export of the graspnet crate, run by tract inside
//! the component) and the paper's servo controller (vision-servo).
//!
//! configure: `model` is the ONNX file (its metadata gives crop size, map stride and offset,
//! pixel normalisation, the object); `config` is YAML or JSON with the servo settings
//! (`vision_servo::ServoConfig`), empty for the defaults.

pub mod dense;
pub mod grasp;
pub mod meta;
pub mod net;
pub mod pixels;

use grasp::Grasp;
use std::cell::RefCell;

wit_bindgen::generate!({ path: "../wit", world: "vision-plugin" });

thread_local! {
    static STATE: RefCell<Option<Grasp>> = const { RefCell::new(None) };
}

fn with<R>(f: impl FnOnce(&mut Grasp) -> Result<R, String>) -> Result<R, String> {
    STATE.with(|s| f(s.borrow_mut().as_mut().ok_or("called before configure")?))
}

struct Plugin;

impl Guest for Plugin {
    fn configure(model: Vec<u8>, config: String) -> Result<(), String> {
        let g = Grasp::new(&model, &config)?;
        log(
            Level::Info,
            &format!("vision-grasp: GraspNet for {}", g.meta().object),
        );
        STATE.with(|s| *s.borrow_mut() = Some(g));
        Ok(())
    }

    fn step(frame: Frame) -> Result<Action, String> {
        with(|g| {
            let o = g.step(frame.width as usize, frame.height as usize, &frame.rgb)?;
            let d = o.decision;
            Ok(Action {
                seen: d.seen,
                du: d.du,
                dv: d.dv,
                yaw_deg: d.yaw_deg,
                aligned: d.aligned,
                score: d.score,
                rotation_index: o.winner as u32,
                rotations_deg: o.rotations,
            })
        })
    }

    fn activation(frame: Frame) -> Result<Heatmap, String> {
        with(|g| {
            let (values, rows, cols) = g.map(frame.width as usize, frame.height as usize, &frame.rgb)?;
            let m = g.meta();
            Ok(Heatmap {
                width: cols as u32,
                height: rows as u32,
                values,
                stride: m.stride,
                offset: m.offset,
            })
        })
    }
}

export!(Plugin);
