//! Likeness: look-alikes get more of the other-object negatives (the red cuboid for the red
//! cube), and an outline compared beside its object (on it, or just off it) says where the
//! grasp point is.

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

/// A view turned and looked at beside the object: the outline says where the demonstration's
/// grasp point lies from there, whichever the turn. The purple L's centroid is off its grasp
/// point, so a wrong turn of that difference shows.
#[test]
fn the_outline_beside_the_object_points_at_the_grasp() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/demos");
    let demos = load_all(&root).unwrap();
    // Places on each block in its demonstration (the compared segment is the one under the
    // place, or nearest it within 8 px): along the L's arms, the cross's arms (where the servo
    // aligned on it) and the gap between two of them (5 px off both), the cube's corners.
    let places: [(&str, &[(f32, f32)]); 3] = [
        ("purple_l", &[(0.0, 0.0), (8.0, -6.0), (-9.0, 7.0)]),
        (
            "orange_cross",
            &[(0.0, -28.0), (26.0, 0.0), (-10.0, 8.0), (22.0, 22.0)],
        ),
        ("red_cube", &[(20.0, -15.0), (-18.0, 16.0)]),
    ];
    for (name, places) in places {
        let demo = demos.iter().find(|d| d.name() == name).unwrap();
        for turn in [0.0f32, 25.0, -40.0] {
            // Frame::turned(a) shows the block as a crop turned -a shows it.
            let view = demo.frame.turned(turn);
            let (cu, cv) = view.centre();
            for &(x, y) in places {
                // The place on the block as the turned view shows it: M(-turn) of the
                // demonstration's offset (frame::crop_into's M).
                let (s, c) = turn.to_radians().sin_cos();
                let (du, dv) = (c * x - s * y, s * x + c * y);
                let l = graspnet::outline::compare(&demo.frame, &view, (cu + du, cv + dv), -turn, 6.0)
                    .unwrap_or_else(|| panic!("{name} turned {turn}: nothing at +({du}, {dv})"));
                let [su, sv] = l.grasp_shift_px;
                println!(
                    "{name} turned {turn} at +({du:.1}, {dv:.1}): grasp at {su:+.1}, {sv:+.1}; outline {:.2}",
                    l.iou
                );
                // A block wider than the crop's disc (the cross) is cut off at its far side,
                // which pulls the centroid in: a third left at most, so that each move of
                // `centre_on` at least thirds the distance.
                let residual = (su + du).hypot(sv + dv);
                assert!(
                    residual <= 1.0 + 0.3 * du.hypot(dv),
                    "{name} turned {turn}, looked at +({du}, {dv}) from its grasp point: the outline puts it at ({su:.1}, {sv:.1})"
                );
            }
        }
    }
}
