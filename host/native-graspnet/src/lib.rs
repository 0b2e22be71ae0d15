//! GraspNet run natively for a vision plugin: the host side of the `inference` import of
//! plugins/wit/vision.wit.
//!
//! Why: inside the sandbox tract runs a 640x480 plane in ~26 ms (simd128's four lanes, one
//! thread), so the whole search's eleven turned frames take ~290 ms, where ONNX Runtime runs
//! the paper's nine in ~18 ms (docs/benchmarks.md). Here the host runs the same network with
//! graspnet's hand-written kernels (AVX-512 or AVX2) on every core. Only graspnet's own
//! exports are accepted, node for node ([`graspnet_net::onnx::read_onnx`]), because that is the
//! network the kernels are written for; any other model stays inside its plugin.
//!
//! A plugin asks for views of a frame (its windows: a size, a reference pixel on a frame point,
//! a turn) and the host samples them from the frame's bytes: neither eleven 3.7 MB planes nor
//! their sampling cross the sandbox's boundary. The views and their maps are exactly the
//! plugin's own (its windows, and its dense map at 8 px: plugins/vision-grasp/src/dense.rs).

/// Public for the search example, which times the sampling apart from the network.
pub mod views;

use graspnet_net::geometry::{OFFSET, PIXEL_MEAN, PIXEL_STD, STRIDE};
use rayon::prelude::*;

/// A loaded GraspNet: its parameters, in graspnet's flat order.
#[derive(Debug, Clone)]
pub struct Model {
    flat: Vec<f32>,
}

/// A `size` (width, height) view of the frame whose pixel `reference` lies on frame point
/// `at`, turned `deg` counter-clockwise as the image is seen; the frame is mirrored outside.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    pub size: (usize, usize),
    pub reference: (f32, f32),
    pub at: (f32, f32),
    pub deg: f32,
}

/// A view's activation map (sigmoid applied), row-major: cell (i, j) is centred on view pixel
/// (offset + stride * j, offset + stride * i).
#[derive(Debug, Clone, PartialEq)]
pub struct Map {
    pub rows: usize,
    pub cols: usize,
    pub values: Vec<f32>,
    pub stride: f32,
    pub offset: f32,
}

/// The most one call may ask for, so that a plugin's request cannot become the host's memory
/// or time problem: a call is not interruptible once it is in the host.
pub const MAX_VIEWS: usize = 32;
pub const MAX_SIDE: usize = 4096;
/// Pixels of all of a call's views together: sixteen 640x480 frames.
pub const MAX_PIXELS: usize = 16 * 640 * 480;

/// The map twice as dense as the network's stride, as the plugin's graph rewrite makes it.
const DENSER: usize = 2;

impl Model {
    pub fn load(onnx: &[u8]) -> Result<Self, String> {
        let export = graspnet_net::onnx::read_onnx(onnx)
            .map_err(|e| format!("the host cannot run this model natively: {e:#}"))?;
        Ok(Self { flat: export.flat })
    }

    /// The map of each view of the `width` x `height` RGB8 frame `rgb`, in order; the views
    /// run in parallel.
    pub fn maps(&self, width: usize, height: usize, rgb: &[u8], views: &[View]) -> Result<Vec<Map>, String> {
        check(width, height, rgb, views)?;
        let frame = views::Packed::new(width, height, rgb);
        let norm = (1.0 / 255.0 / PIXEL_STD, -PIXEL_MEAN / PIXEL_STD);
        let maps = views.par_iter().map(|v| {
            let (w, h) = v.size;
            let fill =
                |conv: &_, rows, phased: &mut _| views::phases_into(&frame, v, norm, conv, rows, phased);
            let (rows, cols, logits) = graspnet_net::hand_net::map_of(&self.flat, h, w, DENSER, fill);
            Map {
                rows,
                cols,
                values: logits.into_iter().map(|z| 1.0 / (1.0 + (-z).exp())).collect(),
                stride: (STRIDE / DENSER) as f32,
                offset: OFFSET,
            }
        });
        Ok(pool().install(|| maps.collect()))
    }
}

/// The threads the maps run on, apart from rayon's global pool: wasmtime compiles a component
/// there (a hot swap's new plugin, for seconds), and a control tick must not wait behind that.
fn pool() -> &'static rayon::ThreadPool {
    static POOL: std::sync::OnceLock<rayon::ThreadPool> = std::sync::OnceLock::new();
    POOL.get_or_init(|| {
        rayon::ThreadPoolBuilder::new()
            .thread_name(|i| format!("graspnet-maps-{i}"))
            .build()
            .expect("threads for the native maps")
    })
}

fn check(width: usize, height: usize, rgb: &[u8], views: &[View]) -> Result<(), String> {
    if width == 0 || height == 0 || width > MAX_SIDE || height > MAX_SIDE {
        return Err(format!(
            "a {width}x{height} frame: each side must be 1..={MAX_SIDE}"
        ));
    }
    if rgb.len() != 3 * width * height {
        return Err(format!(
            "a {width}x{height} RGB8 frame has {} bytes, found {}",
            3 * width * height,
            rgb.len()
        ));
    }
    if views.len() > MAX_VIEWS {
        return Err(format!("{} views in one call, at most {MAX_VIEWS}", views.len()));
    }
    let mut pixels = 0;
    for (i, v) in views.iter().enumerate() {
        let (w, h) = v.size;
        if w == 0 || h == 0 || w > MAX_SIDE || h > MAX_SIDE {
            return Err(format!("view {i} is {w}x{h}: each side must be 1..={MAX_SIDE}"));
        }
        let numbers = [v.reference.0, v.reference.1, v.at.0, v.at.1, v.deg];
        if numbers.iter().any(|x| !x.is_finite() || x.abs() > 1e6) {
            return Err(format!("view {i} has a non-finite or absurd coordinate: {v:?}"));
        }
        pixels += w * h;
    }
    if pixels > MAX_PIXELS {
        return Err(format!("{pixels} view pixels in one call, at most {MAX_PIXELS}"));
    }
    Ok(())
}
