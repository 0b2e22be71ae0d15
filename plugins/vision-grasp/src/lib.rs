//! The vision-grasp plugin: GraspNet (an ONNX export of the graspnet crate, run by tract inside
//! the component) and the paper's servo controller (vision-servo).
//!
//! configure: `model` is the ONNX file (its metadata gives crop size, map stride and offset,
//! pixel normalisation, the object); `config` is YAML or JSON with the servo settings
//! (`vision_servo::ServoConfig`), empty for the defaults.

pub mod dense;
pub mod follow;
pub mod grasp;
pub mod maps;
pub mod meta;
pub mod net;
pub mod pixels;

use cellhost::vision::inference::{Model, View};
use cellhost::vision::types::RotationSearch;
use grasp::Grasp;
use maps::{Map, Maps};
use pixels::{Pixels, Window};
use std::cell::RefCell;

wit_bindgen::generate!({
    path: "../wit",
    world: "vision-plugin",
    ownership: Borrowing { duplicate_if_necessary: true },
});

thread_local! {
    static STATE: RefCell<Option<Grasp>> = const { RefCell::new(None) };
}

fn with<R>(f: impl FnOnce(&mut Grasp) -> Result<R, String>) -> Result<R, String> {
    STATE.with(|s| f(s.borrow_mut().as_mut().ok_or("called before configure")?))
}

struct Plugin;

impl Guest for Plugin {
    fn configure(model: Vec<u8>, config: String) -> Result<(), String> {
        let g = Grasp::new(&model, &config, &|onnx| {
            Ok(Box::new(HostMaps(Model::load(onnx)?)) as Box<dyn Maps>)
        })?;
        let (inference, why) = &g.inference;
        let why = why.as_ref().map(|w| format!(" ({w})")).unwrap_or_default();
        let object = &g.meta().object;
        log(
            Level::Info,
            &format!("vision-grasp: GraspNet for {object}, inference: {inference}{why}"),
        );
        STATE.with(|s| *s.borrow_mut() = Some(g));
        Ok(())
    }

    fn step(frame: FrameResult) -> Result<Action, String> {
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
                search: Some(RotationSearch {
                    rotations_deg: o.rotations,
                    winner: o.winner as u32,
                }),
            })
        })
    }

    fn activation(frame: FrameResult) -> Result<Heatmap, String> {
        with(|g| {
            let m = g.map(frame.width as usize, frame.height as usize, &frame.rgb)?;
            Ok(Heatmap {
                width: m.cols as u32,
                height: m.rows as u32,
                values: m.values,
                stride: m.stride,
                offset: m.offset,
            })
        })
    }
}

/// The host's GraspNet, through the `inference` import.
struct HostMaps(Model);

impl Maps for HostMaps {
    fn maps(&mut self, frame: &Pixels, windows: &[Window]) -> Result<Vec<Map>, String> {
        // Borrowed: the frame goes to the host straight from the plugin's memory, not first
        // copied within it.
        let frame = FrameParam {
            width: frame.width as u32,
            height: frame.height as u32,
            rgb: frame.rgb(),
            stamp_ns: 0,
        };
        let views: Vec<View> = windows
            .iter()
            .map(|w| View {
                width: w.size.0 as u32,
                height: w.size.1 as u32,
                reference_u: w.reference.0,
                reference_v: w.reference.1,
                at_u: w.at.0,
                at_v: w.at.1,
                deg: w.deg,
            })
            .collect();
        let maps = self.0.maps(frame, &views)?;
        Ok(maps
            .into_iter()
            .map(|m| Map {
                values: m.values,
                rows: m.height as usize,
                cols: m.width as usize,
                stride: m.stride,
                offset: m.offset,
            })
            .collect())
    }
}

export!(Plugin);
