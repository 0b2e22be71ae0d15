//! A turned window reaches past the frame's edges, where it shows the frame mirrored: a peak
//! there is no place on the table, and the answer must stay on the frame (the host refuses a
//! direction outside it and stops the arm).

use burn::prelude::Device;
use graspnet::export::{geometry_metadata, to_onnx};
use graspnet::model::GraspNet;
use vision_grasp::grasp::Grasp;
use vision_grasp::maps::{Map, Maps};
use vision_grasp::meta::ModelMeta;
use vision_grasp::net::Onnx;
use vision_grasp::pixels::{Pixels, Window};

/// Off the top edge of a 640x480 frame, where only turned windows have cells.
const BEYOND: (f32, f32) = (400.0, -60.0);
/// On the frame.
const ON: (f32, f32) = (200.0, 300.0);

/// Answers 0.99 near `BEYOND` and 0.6 near `ON`, by where each cell's point of the frame is
/// (a stand-in for the network: what is tested is what the plugin does with its maps).
struct Margin {
    meta: ModelMeta,
}

impl Maps for Margin {
    fn maps(&mut self, _frame: &Pixels, windows: &[Window]) -> Result<Vec<Map>, String> {
        let m = &self.meta;
        let near = |(u, v): (f32, f32), (pu, pv): (f32, f32)| {
            (-((u - pu).powi(2) + (v - pv).powi(2)) / (2.0 * 12f32.powi(2))).exp()
        };
        Ok(windows
            .iter()
            .map(|w| {
                let cells = |side: usize| (side - m.crop_size) / m.stride as usize + 1;
                let (rows, cols) = (cells(w.size.1), cells(w.size.0));
                let values = (0..rows * cols)
                    .map(|k| {
                        let p = w.frame_point(
                            m.offset + m.stride * (k % cols) as f32,
                            m.offset + m.stride * (k / cols) as f32,
                        );
                        (0.99 * near(p, BEYOND)).max(0.6 * near(p, ON))
                    })
                    .collect();
                Map {
                    values,
                    rows,
                    cols,
                    stride: m.stride,
                    offset: m.offset,
                }
            })
            .collect())
    }
}

#[test]
fn a_peak_in_a_turned_windows_margin_past_the_frame_is_no_answer() {
    let mut meta = geometry_metadata();
    meta.push(("object".into(), "block".into()));
    let model = to_onnx(&GraspNet::new(&Device::flex()), &meta);
    let host = |model: &[u8]| -> Result<Box<dyn Maps>, String> {
        Ok(Box::new(Margin {
            meta: Onnx::read(model)?.meta,
        }))
    };
    let mut grasp = Grasp::new(&model, "frame_size: null", &host).unwrap();
    let (w, h) = (640, 480);
    let o = grasp.step(w, h, &vec![128u8; 3 * w * h]).unwrap();
    let d = o.decision;
    let (u, v) = ((w as f32 - 1.0) / 2.0 + d.du, (h as f32 - 1.0) / 2.0 + d.dv);
    assert!(d.seen, "{d:?}");
    assert!(
        (0.0..=w as f32 - 1.0).contains(&u) && (0.0..=h as f32 - 1.0).contains(&v),
        "the answer ({u:.1}, {v:.1}) is off the {w}x{h} frame"
    );
    assert!(
        (u - ON.0).hypot(v - ON.1) < 12.0,
        "the answer ({u:.1}, {v:.1}), not at {ON:?}"
    );
}
