//! Contact sheets of crops as the network sees them, to look at by eye: training samples, and
//! the places a trained model answers wrongly (crate::verify).

use crate::frame::{Frame, crop_into};
use crate::model::{CROP, PIXEL_MEAN, PIXEL_STD};
use crate::sampler::{Kind, Sampler, Stream};
use image::{Rgb, RgbImage};

const COLUMNS: usize = 8;
const BORDER: usize = 3;

/// The first `count` training samples, positives framed green and negatives red, in rows of
/// eight (a positive and a negative side by side, as batches draw them).
pub fn samples(sampler: &Sampler, count: usize) -> RgbImage {
    let mut pixels = vec![0.0; 3 * CROP * CROP];
    let cells = (0..count).map(|index| {
        let spec = sampler.spec(Stream::Train, index as u64);
        sampler.render(&spec, &mut pixels);
        let unnormalised = pixels.iter().map(|v| v * PIXEL_STD + PIXEL_MEAN).collect();
        let frame = match spec.kind {
            Kind::Positive => Rgb([0, 170, 0]),
            _ => Rgb([200, 0, 0]),
        };
        (unnormalised, frame)
    });
    sheet(count, cells)
}

/// The crops at `places` (a frame, the crop's centre, its turn), framed red: what a model
/// took for its target where it is not.
pub fn crops(places: &[(&Frame, (f32, f32), f32)]) -> RgbImage {
    let cells = places.iter().map(|(frame, (u, v), angle)| {
        let mut pixels = vec![0.0; 3 * CROP * CROP];
        crop_into(frame, *u, *v, *angle, &mut pixels);
        (pixels, Rgb([200, 0, 0]))
    });
    sheet(places.len(), cells)
}

/// `count` crops (planar RGB in [0, 1]) with their frame colours, in rows of eight.
fn sheet(count: usize, cells: impl Iterator<Item = (Vec<f32>, Rgb<u8>)>) -> RgbImage {
    let cell = CROP + 2 * BORDER;
    let rows = count.div_ceil(COLUMNS).max(1);
    let mut sheet = RgbImage::from_pixel((COLUMNS * cell) as u32, (rows * cell) as u32, Rgb([255; 3]));
    for (index, (pixels, frame)) in cells.enumerate() {
        let (x0, y0) = ((index % COLUMNS) * cell, (index / COLUMNS) * cell);
        for y in 0..cell {
            for x in 0..cell {
                let inner = (BORDER..BORDER + CROP).contains(&x) && (BORDER..BORDER + CROP).contains(&y);
                let p = if inner {
                    let k = (y - BORDER) * CROP + (x - BORDER);
                    Rgb(std::array::from_fn(|c| {
                        (pixels[c * CROP * CROP + k].clamp(0.0, 1.0) * 255.0).round() as u8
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
