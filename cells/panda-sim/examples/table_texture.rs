//! Writes cells/panda-blocks/assets/table_wood.png, the table's wood texture.
//!
//! The table must not be one flat colour, or the grasp CNN could learn "object = not the
//! background colour". This draws a deterministic beech-plywood pattern: long grain along x
//! bent by low-frequency noise, growth rings, fine fibres and blotches.
//!
//!     cargo run -p panda-sim --example table_texture

use image::{Rgb, RgbImage};

const SIZE: u32 = 1024;

/// Smooth value noise on a lattice, from a hash: deterministic on every machine.
fn lattice(ix: i64, iy: i64, seed: u64) -> f64 {
    let mut h = (ix as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (iy as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
        ^ seed.wrapping_mul(0x1656_67B1_9E37_79F9);
    h ^= h >> 29;
    h = h.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    h ^= h >> 32;
    (h >> 11) as f64 / (1u64 << 53) as f64
}

fn noise(x: f64, y: f64, seed: u64) -> f64 {
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let s = |t: f64| t * t * (3.0 - 2.0 * t);
    let (ix, iy) = (x0 as i64, y0 as i64);
    let a = lattice(ix, iy, seed);
    let b = lattice(ix + 1, iy, seed);
    let c = lattice(ix, iy + 1, seed);
    let d = lattice(ix + 1, iy + 1, seed);
    let top = a + (b - a) * s(fx);
    let bottom = c + (d - c) * s(fx);
    top + (bottom - top) * s(fy)
}

fn fbm(x: f64, y: f64, seed: u64) -> f64 {
    (0..5)
        .map(|o| {
            let f = (1u32 << o) as f64;
            noise(x * f, y * f, seed + o as u64) / f
        })
        .sum::<f64>()
        / 1.94
}

fn main() {
    let img = RgbImage::from_fn(SIZE, SIZE, |px, py| {
        let (u, v) = (px as f64 / SIZE as f64, py as f64 / SIZE as f64);
        // grain runs along x; its lines wander with low-frequency noise and drift slowly
        let bend = 0.05 * fbm(u * 2.0, v * 1.0, 1);
        let rings = ((v + bend) * 36.0 * std::f64::consts::PI).sin() * 0.5 + 0.5;
        let rings = rings.powf(4.0);
        let fibres = noise(u * 900.0, v * 40.0, 7) - 0.5;
        let blotch = fbm(u * 6.0, v * 6.0, 3) - 0.5;
        let shade = (0.88 - 0.10 * rings + 0.06 * fibres + 0.08 * blotch).clamp(0.0, 1.0);
        let base = [0.80, 0.63, 0.44];
        Rgb(base.map(|c| ((c * shade).powf(0.95) * 255.0).round() as u8))
    });
    let out = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../panda-blocks/assets/table_wood.png"
    );
    img.save(out).expect("write the texture");
    println!("wrote {out}");
}
