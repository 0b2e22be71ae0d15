//! Offscreen rendering (EGL, headless) and the pinhole projection that ground truth uses.

use anyhow::Context;
use cell_config::CameraConfig;
use mujoco_rs::prelude::*;
use mujoco_rs::renderer::MjRenderer;
use nalgebra::{Isometry3, Point3};
use std::collections::HashMap;
use std::sync::Arc;

/// Renderers by image size, each an EGL context with its own MuJoCo render context. All GL
/// work stays on the thread that created them.
#[derive(Default)]
pub struct Renderers {
    by_size: HashMap<(u32, u32), MjRenderer>,
}

impl Renderers {
    /// Renders camera `cam` at `width` x `height`; returns row-major RGB8, top row first.
    pub fn render(
        &mut self,
        model: &MjModel,
        data: &mut MjData<Arc<MjModel>>,
        cam: usize,
        width: u32,
        height: u32,
    ) -> anyhow::Result<Vec<u8>> {
        let r = match self.by_size.entry((width, height)) {
            std::collections::hash_map::Entry::Occupied(e) => e.into_mut(),
            std::collections::hash_map::Entry::Vacant(e) => e.insert(
                MjRenderer::builder()
                    .width(width)
                    .height(height)
                    .camera(MjvCamera::new_fixed(cam))
                    .build(model)
                    .map_err(|e| anyhow::anyhow!("cannot open an offscreen EGL renderer: {e} ({e:?})"))
                    .context("rendering needs EGL (Mesa's llvmpipe works headless)")?,
            ),
        };
        r.set_camera(MjvCamera::new_fixed(cam));
        r.sync_data(data)
            .map_err(|e| anyhow::anyhow!("render sync: {e}"))?;
        r.render().map_err(|e| anyhow::anyhow!("render: {e}"))?;
        Ok(r.rgb_flat().context("RGB rendering is off")?.to_vec())
    }
}

/// A point of the world as the camera sees it: pixel (u right, v down), depth along the axis.
/// `camera` is MuJoCo's camera frame: it looks along its -z with +y up in the image.
pub fn project(camera: &Isometry3<f64>, k: &CameraConfig, world: &Point3<f64>) -> ([f64; 2], f64) {
    let c = camera.inverse_transform_point(world);
    let depth = -c.z;
    let u = k.cx + k.fx * c.x / depth;
    let v = k.cy - k.fy * c.y / depth;
    ([u, v], depth)
}

pub fn in_view(k: &CameraConfig, pixel: [f64; 2], depth: f64) -> bool {
    depth > 0.0
        && (-0.5..k.width as f64 - 0.5).contains(&pixel[0])
        && (-0.5..k.height as f64 - 0.5).contains(&pixel[1])
}

pub fn encode_png(rgb: &[u8], width: u32, height: u32) -> anyhow::Result<Vec<u8>> {
    let mut png = Vec::new();
    image::codecs::png::PngEncoder::new(&mut png)
        .write_image(rgb, width, height, image::ExtendedColorType::Rgb8)
        .context("PNG encoding")?;
    Ok(png)
}

use image::ImageEncoder as _;
