#![allow(dead_code)]

use plugin_runtime::{Frame, Limits, Runtime};
use std::path::{Path, PathBuf};
use std::time::Duration;

pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A plugin component built by `cargo xtask setup`.
pub fn wasm(name: &str) -> PathBuf {
    let p = root().join(format!(
        "target/wasm32-wasip2/release/{}.wasm",
        name.replace('-', "_")
    ));
    assert!(
        p.exists(),
        "{} is missing: run `cargo xtask setup` (it builds the plugins)",
        p.display()
    );
    p
}

pub fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("plugin-runtime-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

pub fn runtime() -> Runtime {
    Runtime::new(None).unwrap()
}

pub fn limits() -> Limits {
    Limits {
        memory_bytes: 64 << 20,
        call_budget: Duration::from_millis(200),
        configure_budget: Duration::from_secs(5),
    }
}

pub fn demo_png(object: &str) -> Vec<u8> {
    std::fs::read(root().join(format!("graspnet/tests/fixtures/demos/{object}/frame.png"))).unwrap()
}

pub fn frame_from(img: &image::RgbImage, stamp_ns: u64) -> Frame {
    Frame {
        width: img.width(),
        height: img.height(),
        rgb: img.as_raw().clone(),
        stamp_ns,
    }
}

pub fn demo_image(object: &str) -> image::RgbImage {
    image::load_from_memory(&demo_png(object)).unwrap().to_rgb8()
}

/// The demonstration with its content moved by (du, dv) px and turned `deg` counter-clockwise
/// (as the image is seen) about the moved centre. What comes from outside the frame is plain
/// table (the frame's mean colour): repeated edge pixels would paint long stripes that no
/// camera sees, and GraspNet, never shown such a thing, may answer anything there.
pub fn moved(img: &image::RgbImage, du: f32, dv: f32, deg: f32) -> image::RgbImage {
    let (w, h) = (img.width() as f32, img.height() as f32);
    let (cu, cv) = ((w - 1.0) / 2.0, (h - 1.0) / 2.0);
    let (s, c) = deg.to_radians().sin_cos();
    let n = (img.width() * img.height()) as u64;
    let mut sum = [0u64; 3];
    for p in img.pixels() {
        for k in 0..3 {
            sum[k] += p[k] as u64;
        }
    }
    let table = image::Rgb(sum.map(|v| (v / n) as u8));
    image::RgbImage::from_fn(img.width(), img.height(), |x, y| {
        let (ox, oy) = (x as f32 - cu - du, y as f32 - cv - dv);
        // Inverse of a counter-clockwise turn (v down): where this pixel came from.
        let (u, v) = ((cu + c * ox - s * oy).round(), (cv + s * ox + c * oy).round());
        if u < 0.0 || v < 0.0 || u > w - 1.0 || v > h - 1.0 {
            table
        } else {
            *img.get_pixel(u as u32, v as u32)
        }
    })
}
