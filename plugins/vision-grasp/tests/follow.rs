//! A tracked target that creeps across the image stays seen, and where it is, even when the
//! network answers only within a couple of pixels of it (as some trainings do, while the map
//! has a cell every 16 px): the tracking window follows the image's own motion.

use burn::prelude::Device;
use graspnet::export::{geometry_metadata, to_onnx};
use graspnet::model::GraspNet;
use std::cell::Cell;
use std::rc::Rc;
use vision_grasp::grasp::Grasp;
use vision_grasp::maps::{Map, Maps};
use vision_grasp::meta::ModelMeta;
use vision_grasp::net::Onnx;
use vision_grasp::pixels::{Pixels, Window};

/// How far from the target the answer falls to 0.37 of its peak, pixels.
const SHARPNESS_PX: f32 = 1.5;

/// Answers like a sharply trained GraspNet, from where the target truly is: 0.9 on a cell
/// whose point of the frame is the target, unturned, fading within a couple of pixels. (A
/// stand-in for the network: what is tested is what the plugin does with such answers.)
struct Sharp {
    target: Rc<Cell<(f32, f32)>>,
    /// The map's geometry as the plugin reads the model.
    meta: ModelMeta,
}

impl Maps for Sharp {
    fn maps(&mut self, _frame: &Pixels, windows: &[Window]) -> Result<Vec<Map>, String> {
        let (tu, tv) = self.target.get();
        let m = &self.meta;
        Ok(windows
            .iter()
            .map(|w| {
                let cells = |side: usize| (side - m.crop_size) / m.stride as usize + 1;
                let (rows, cols) = (cells(w.size.1), cells(w.size.0));
                let mut values = vec![0.0; rows * cols];
                for i in 0..rows {
                    for j in 0..cols {
                        let (u, v) =
                            w.frame_point(m.offset + m.stride * j as f32, m.offset + m.stride * i as f32);
                        let d2 = (u - tu).powi(2) + (v - tv).powi(2);
                        let turned = if w.deg == 0.0 { 1.0 } else { 0.1 };
                        values[i * cols + j] = 0.9 * turned * (-d2 / (2.0 * SHARPNESS_PX.powi(2))).exp();
                    }
                }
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

/// What the camera sees with a block (a square with a darker cross in it) at `at` on a
/// grained table: the whole view moves with the camera.
fn frame(width: usize, height: usize, at: (f32, f32)) -> Vec<u8> {
    let mut rgb = vec![0u8; 3 * width * height];
    for y in 0..height {
        for x in 0..width {
            let (dx, dy) = (x as f32 - at.0, y as f32 - at.1);
            let grain = 150.0 + 20.0 * (dy * 0.21).sin() + 10.0 * (dx * 0.05 + dy * 0.02).cos();
            let p = 3 * (y * width + x);
            let v = if dx.abs() < 20.0 && dy.abs() < 20.0 {
                if dx.abs() < 5.0 || dy.abs() < 5.0 {
                    60.0
                } else {
                    230.0
                }
            } else {
                grain
            };
            rgb[p..p + 3].copy_from_slice(&[v as u8, (v * 0.7) as u8, (v * 0.3) as u8]);
        }
    }
    rgb
}

fn model() -> Vec<u8> {
    let mut meta = geometry_metadata();
    meta.push(("object".into(), "block".into()));
    to_onnx(&GraspNet::new(&Device::flex()), &meta)
}

#[test]
fn a_target_creeping_across_the_image_stays_tracked_where_it_is() {
    let target = Rc::new(Cell::new((0.0, 0.0)));
    let shared = target.clone();
    let host = move |model: &[u8]| -> Result<Box<dyn Maps>, String> {
        Ok(Box::new(Sharp {
            target: shared.clone(),
            meta: Onnx::read(model)?.meta,
        }))
    };
    // Found where a whole-frame cell lies on it, then moving 1.3 px and 0.9 px a frame, as the
    // image does while the servo approaches.
    let (w, h) = (640, 480);
    let mut grasp = Grasp::new(&model(), "frame_size: null", &host).unwrap();
    assert_eq!(grasp.inference.0, "host");
    let m = grasp.meta();
    let start = (m.offset + m.stride * 32.0, m.offset + m.stride * 20.0);
    for k in 0..25 {
        let at = (start.0 + 1.3 * k as f32, start.1 - 0.9 * k as f32);
        target.set(at);
        let o = grasp.step(w, h, &frame(w, h, at)).unwrap();
        let d = o.decision;
        let (u, v) = ((w as f32 - 1.0) / 2.0 + d.du, (h as f32 - 1.0) / 2.0 + d.dv);
        assert!(
            d.seen && d.score > 0.6,
            "frame {k}: the target at {at:?} was lost (score {:.2})",
            d.score
        );
        assert!(
            (u - at.0).hypot(v - at.1) < 1.5,
            "frame {k}: the target is at {at:?}, the answer at ({u:.1}, {v:.1})"
        );
    }
}
