//! GraspNet's four convolutions on one 128x128 crop, one thread: the best of 7 runs of 500
//! of the forward pass, the weight gradient and the input gradient, in microseconds. The
//! harness behind the kernel figures in docs/benchmarks.md:
//!
//!     cargo run --release -p graspnet --example conv_layers

use std::time::Instant;
fn best(reps: usize, mut f: impl FnMut()) -> f64 {
    let mut best = f64::MAX;
    for _ in 0..7 {
        let t = Instant::now();
        for _ in 0..reps {
            f();
        }
        best = best.min(t.elapsed().as_secs_f64() / reps as f64 * 1e6);
    }
    best
}
fn main() {
    let (mut tf, mut tw, mut ti) = (0.0, 0.0, 0.0);
    for c in graspnet::hand_net::CONVS {
        let x: Vec<f32> = (0..c.input_len()).map(|i| (i % 13) as f32 * 0.1).collect();
        let w: Vec<f32> = (0..c.weight_len()).map(|i| (i % 7) as f32 * 0.1).collect();
        let wt = c.weights(&w);
        let b = vec![0.1f32; c.c_out];
        let mut y = vec![0f32; c.output_len()];
        let mut s = c.scratch();
        let (mut dw, mut db, mut dx) = (
            vec![0f32; c.weight_len()],
            vec![0f32; c.c_out],
            vec![0f32; c.input_len()],
        );
        let f = best(500, || c.forward(&x, &wt, &b, &mut s, &mut y));
        let wg = best(500, || c.weight_gradient(&mut s, &y, &mut dw, &mut db));
        let ig = best(500, || c.input_gradient(&wt, &y, &mut s, &mut dx));
        println!(
            "{:?}: forward {f:.1} weight grad {wg:.1} input grad {ig:.1} us",
            (c.c_in, c.c_out, c.height)
        );
        tf += f;
        tw += wg;
        if c.c_in > 3 {
            ti += ig;
        }
    }
    // Training takes no input gradient of conv1: the crop needs none.
    println!("total forward {tf:.1} weight grad {tw:.1} input grad (conv2-4) {ti:.1} us");
}
