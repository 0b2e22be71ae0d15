//! The whole search's maps, natively: eleven 640x480 views (turned -50..50 degrees) of the red
//! cube's demonstration frame (on every core), and one view alone; then one view's sampling
//! alone (into conv1's phases, one thread), unturned and turned; the median of 40 and, for a
//! machine shared with others, the fastest; in milliseconds.
//! The harness behind the native-inference figures in docs/benchmarks.md:
//!
//!     cargo run --release -p native-graspnet --example search

use graspnet::{hand_conv::Conv, hand_net::CONVS};
use native_graspnet::{Model, View, views};
use std::time::Instant;

/// The median and the fastest of 40 runs.
fn median(mut f: impl FnMut()) -> (f64, f64) {
    f();
    let mut t: Vec<f64> = (0..40)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    t.sort_by(f64::total_cmp);
    (t[t.len() / 2], t[0])
}

fn main() -> anyhow::Result<()> {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    let img = image::open(format!("{root}/graspnet/tests/fixtures/demos/red_cube/frame.png"))?.to_rgb8();
    let (w, h) = (img.width() as usize, img.height() as usize);
    let device = burn::prelude::Device::flex();
    device.seed(0);
    let mut meta = graspnet::export::geometry_metadata();
    meta.push(("object".into(), "untrained".into()));
    let onnx = graspnet::export::to_onnx(&graspnet::model::GraspNet::new(&device), &meta);
    let model = Model::load(&onnx).map_err(anyhow::Error::msg)?;
    let centre = ((w as f32 - 1.0) / 2.0, (h as f32 - 1.0) / 2.0);
    let views: Vec<View> = (-5..=5)
        .map(|k| View {
            size: (w, h),
            reference: centre,
            at: centre,
            deg: k as f32 * 10.0,
        })
        .collect();
    let rgb = img.as_raw();
    let all = median(|| drop(model.maps(w, h, rgb, &views).unwrap()));
    let unturned = median(|| drop(model.maps(w, h, rgb, &views[5..6]).unwrap()));
    let turned = median(|| drop(model.maps(w, h, rgb, &views[6..7]).unwrap()));
    println!(
        "11 views: {:.1} ms (fastest {:.1}); one view alone: unturned {:.2} ms ({:.2}), turned 10 degrees {:.2} ms ({:.2})",
        all.0, all.1, unturned.0, unturned.1, turned.0, turned.1
    );
    let frame = views::Packed::new(w, h, rgb);
    let conv1 = Conv {
        height: h,
        width: w,
        ..CONVS[0]
    };
    let mut scratch = conv1.scratch();
    let phased = conv1.phased_mut(&mut scratch);
    let sampled: Vec<String> = [0, 10, 30, 50]
        .map(|deg| {
            let view = View {
                deg: deg as f32,
                ..views[5]
            };
            let (m, f) = median(|| views::phases_into(&frame, &view, (0.5, -1.0), &conv1, 0..h, phased));
            format!("{deg} degrees {m:.2} ms ({f:.2})")
        })
        .into();
    println!("one view's sampling alone: {}", sampled.join(", "));
    Ok(())
}
