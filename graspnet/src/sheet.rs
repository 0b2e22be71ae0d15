//! A contact sheet of training samples: what the network is shown, to look at by eye.

use crate::model::{CROP, PIXEL_MEAN, PIXEL_STD};
use crate::sampler::{Kind, Sampler, Stream};
use image::{Rgb, RgbImage};

const COLUMNS: usize = 8;
const BORDER: usize = 3;

/// The first `count` training samples, positives framed green and negatives red, in rows of
/// eight (a positive and a negative side by side, as batches draw them).
pub fn samples(sampler: &Sampler, count: usize) -> RgbImage {
    let cell = CROP + 2 * BORDER;
    let rows = count.div_ceil(COLUMNS);
    let mut sheet = RgbImage::from_pixel((COLUMNS * cell) as u32, (rows * cell) as u32, Rgb([255; 3]));
    let mut pixels = vec![0.0; 3 * CROP * CROP];
    for index in 0..count {
        let spec = sampler.spec(Stream::Train, index as u64);
        sampler.render(&spec, &mut pixels);
        let (x0, y0) = ((index % COLUMNS) * cell, (index / COLUMNS) * cell);
        let frame = match spec.kind {
            Kind::Positive => Rgb([0, 170, 0]),
            _ => Rgb([200, 0, 0]),
        };
        for y in 0..cell {
            for x in 0..cell {
                let inner = (BORDER..BORDER + CROP).contains(&x) && (BORDER..BORDER + CROP).contains(&y);
                let p = if inner {
                    let k = (y - BORDER) * CROP + (x - BORDER);
                    Rgb(std::array::from_fn(|c| {
                        let v = pixels[c * CROP * CROP + k] * PIXEL_STD + PIXEL_MEAN;
                        (v.clamp(0.0, 1.0) * 255.0).round() as u8
                    }))
                } else {
                    frame
                };
                sheet.put_pixel((x0 + x) as u32, (y0 + y) as u32, p);
            }
        }
    }
    sheet
}
