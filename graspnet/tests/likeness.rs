//! Look-alikes get more of the other-object negatives: the red cuboid for the red cube.

use graspnet::demo::load_all;
use graspnet::likeness::draw_weights;
use std::path::Path;

#[test]
fn the_look_alike_is_drawn_most_and_no_object_is_left_out() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/demos");
    let demos = load_all(&root).unwrap();
    let cube = demos.iter().find(|d| d.name() == "red_cube").unwrap();
    let others: Vec<_> = demos.iter().filter(|d| d.name() != "red_cube").collect();
    let frames: Vec<_> = others.iter().map(|d| &d.frame).collect();
    let w = draw_weights(&cube.frame, &frames);
    for (d, w) in others.iter().zip(&w) {
        println!("{}: {w:.3}", d.name());
    }
    assert!((w.iter().sum::<f32>() - 1.0).abs() < 1e-5);
    let (best, _) = w.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)).unwrap();
    assert_eq!(others[best].name(), "red_cuboid");
    let even = 1.0 / others.len() as f32;
    assert!(w[best] > 3.0 * even, "{w:?}");
    assert!(w.iter().all(|&x| x >= 0.5 * even), "{w:?}");
}
