//! A whole search that saw nothing is followed by one half a step off the candidates, then
//! the candidates again: a block turned midway between two candidates gets a second look.

use burn::prelude::Device;
use graspnet::export::{geometry_metadata, to_onnx};
use graspnet::model::GraspNet;
use vision_grasp::grasp::Grasp;
use vision_grasp::maps::Maps;
use vision_servo::ServoConfig;

/// A network that sees nothing anywhere: zero weights, a strongly negative last bias.
fn blind_model() -> Vec<u8> {
    let device = Device::flex();
    let net = GraspNet::new(&device);
    let mut flat = vec![0.0; net.flat().len()];
    *flat.last_mut().unwrap() = -8.0;
    let mut meta = geometry_metadata();
    meta.push(("object".into(), "nothing".into()));
    to_onnx(&net.with_flat(&flat), &meta)
}

#[test]
fn searches_alternate_between_the_candidates_and_the_half_steps_while_nothing_is_seen() {
    let no_host = |_: &[u8]| -> Result<Box<dyn Maps>, String> { Err("no host here".into()) };
    let mut grasp = Grasp::new(&blind_model(), "", &no_host).unwrap();
    assert_eq!(grasp.inference.0, "wasm");
    let (w, h) = (320, 240);
    let frame = vec![128u8; 3 * w * h];
    let cfg = ServoConfig::default();
    let mut seen = vec![];
    for _ in 0..4 {
        let o = grasp.step(w, h, &frame).unwrap();
        assert!(!o.decision.seen);
        seen.push(o.rotations);
    }
    assert_eq!(seen[0], cfg.rotations());
    assert_eq!(seen[1], cfg.half_step_rotations());
    assert_eq!(seen[2], cfg.rotations());
    assert_eq!(seen[3], cfg.half_step_rotations());
}
