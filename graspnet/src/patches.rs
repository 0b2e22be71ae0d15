//! The first convolution of a batch of training crops, as one matrix product.
//!
//! burn-flex runs GraspNet's first layer (3 input channels, 5x5, stride 2, on 128x128 crops)
//! through a direct path that takes about 45 ms forward and 60 ms more for its weight gradient
//! at batch 64: two thirds of a training step (docs/benchmarks.md). Training crops never need
//! a gradient, so their 5x5 patches can be laid out once, on the thread that draws the samples,
//! and the layer becomes the product of its `[8, 75]` weights with each crop's `[75, 62 * 62]`
//! patch matrix, which flex's matrix product runs forward and backward in about 13 ms. The sums
//! are the convolution's own, in another order. Frames (maps, export) keep the convolution.

use crate::model::CROP;
use rayon::prelude::*;

/// Rows of a crop's patch matrix: one per weight of a first-layer filter.
pub const ROWS: usize = 3 * KERNEL * KERNEL;
/// Side of the first layer's output for a crop.
pub const SIDE: usize = (CROP - KERNEL) / 2 + 1;
/// Columns of a crop's patch matrix: one per first-layer output cell.
pub const COLUMNS: usize = SIDE * SIDE;

const KERNEL: usize = 5;
const HALF: usize = CROP / 2;

/// The patch matrices of crops `[n, 3, CROP, CROP]` (normalised, as the sampler gives them):
/// `[n, ROWS, COLUMNS]`, row `c * 25 + ky * 5 + kx` (the layout of the first layer's weights),
/// column `oy * SIDE + ox`, holding crop pixel `(c, 2 oy + ky, 2 ox + kx)`.
pub fn of_crops(crops: &[f32]) -> Vec<f32> {
    let size = 3 * CROP * CROP;
    assert_eq!(crops.len() % size, 0, "crops of 3 x {CROP} x {CROP}");
    let mut out = vec![0.0; crops.len() / size * ROWS * COLUMNS];
    crops
        .par_chunks_exact(size)
        .zip(out.par_chunks_exact_mut(ROWS * COLUMNS))
        .for_each(|(crop, matrix)| of_crop(crop, matrix));
    out
}

fn of_crop(crop: &[f32], matrix: &mut [f32]) {
    let plane = CROP * CROP;
    // Each row split into its even and odd pixels first: a stride-2 tap is then a contiguous
    // run of one half, copied whole instead of gathered pixel by pixel.
    let mut halves = vec![0.0; 2 * plane];
    for (c, channel) in crop.chunks_exact(plane).enumerate() {
        for (y, row) in channel.chunks_exact(CROP).enumerate() {
            for (x, &v) in row.iter().enumerate() {
                halves[(x % 2) * plane + y * HALF + x / 2] = v;
            }
        }
        for ky in 0..KERNEL {
            for kx in 0..KERNEL {
                let half = &halves[(kx % 2) * plane..];
                let first = (c * KERNEL + ky) * KERNEL + kx;
                let rows = &mut matrix[first * COLUMNS..(first + 1) * COLUMNS];
                for (oy, cells) in rows.chunks_exact_mut(SIDE).enumerate() {
                    let at = (2 * oy + ky) * HALF + kx / 2;
                    cells.copy_from_slice(&half[at..at + SIDE]);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_entry_is_the_pixel_its_tap_reads() {
        let crops: Vec<f32> = (0..2 * 3 * CROP * CROP).map(|i| i as f32).collect();
        let p = of_crops(&crops);
        assert_eq!(p.len(), 2 * ROWS * COLUMNS);
        for (b, c, ky, kx, oy, ox) in [(0, 0, 0, 0, 0, 0), (1, 2, 4, 3, 61, 60), (1, 1, 2, 1, 7, 61)] {
            let got = p[(b * ROWS + (c * 5 + ky) * 5 + kx) * COLUMNS + oy * SIDE + ox];
            let pixel = ((b * 3 + c) * CROP + 2 * oy + ky) * CROP + 2 * ox + kx;
            assert_eq!(got, pixel as f32, "b {b} c {c} k ({ky}, {kx}) o ({oy}, {ox})");
        }
    }
}
