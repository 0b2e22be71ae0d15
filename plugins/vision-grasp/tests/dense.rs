//! The dense rewrite is exact: its even cells are the exported model's map, as tract computes
//! it from the unmodified file, and its stride is half.

use burn::prelude::Device;
use graspnet::export::{geometry_metadata, run_tract, to_onnx};
use graspnet::model::GraspNet;
use vision_grasp::net::Net;

#[test]
fn the_dense_map_holds_the_original_map_at_its_even_cells() {
    let device = Device::flex();
    device.seed(3);
    let mut meta = geometry_metadata();
    meta.push(("object".into(), "untrained".into()));
    let onnx = to_onnx(&GraspNet::new(&device), &meta);
    let (h, w) = (240, 320);
    let input: Vec<f32> = (0..3 * h * w)
        .map(|i| ((i * 7919) % 997) as f32 / 498.0 - 1.0)
        .collect();

    let original = run_tract(&onnx, &input, h, w).unwrap();
    let (rows, cols) = (graspnet::model::map_size(h), graspnet::model::map_size(w));
    assert_eq!(original.len(), rows * cols);

    let mut net = Net::from_onnx(&onnx).unwrap();
    assert_eq!(net.meta.stride, 8.0);
    assert_eq!(net.meta.offset, 62.0);
    let (dense, drows, dcols) = net.run(&input, [1, 3, h, w]).unwrap();
    assert_eq!((drows, dcols), (2 * rows - 1, 2 * cols - 1));
    let mut worst = 0.0f32;
    for i in 0..rows {
        for j in 0..cols {
            worst = worst.max((dense[2 * i * dcols + 2 * j] - original[i * cols + j]).abs());
        }
    }
    assert!(worst < 1e-5, "dense map differs from the original by {worst}");
    // The odd cells are new evaluations, not copies of a neighbour.
    assert_ne!(dense[1], dense[0]);
}
