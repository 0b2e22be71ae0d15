//! The template-match baseline inside the sandbox, on the simulator's demonstration frames.

mod common;

use common::*;

#[test]
fn finds_a_moved_and_turned_block_and_the_rotation() {
    let rt = runtime();
    let loaded = rt.load(&wasm("template-match")).unwrap();
    assert_eq!(
        loaded.world,
        plugin_runtime::WORLD,
        "built against the current contract"
    );
    for (object, du, dv, deg) in [
        ("red_cube", 0.0, 0.0, 0.0),
        ("purple_l", 60.0, -35.0, 0.0),
        ("purple_l", -40.0, 30.0, 30.0),
        ("yellow_half_cylinder", 25.0, 40.0, -20.0),
    ] {
        let mut p = rt.instantiate(&loaded, limits(), &demo_png(object), "").unwrap();
        let img = moved(&demo_image(object), du, dv, deg);
        let a = p.step(&frame_from(&img, 0)).unwrap();
        println!("{object} moved ({du}, {dv}) turned {deg}: {a:?}");
        assert!(a.seen, "{object}: not seen");
        assert!(
            (a.du - du).abs() < 3.0 && (a.dv - dv).abs() < 3.0,
            "{object}: direction ({}, {}) for ({du}, {dv})",
            a.du,
            a.dv
        );
        assert_eq!(a.yaw_deg, deg, "{object}: rotation");
        let search = a.search.as_ref().expect("a rotation search");
        assert_eq!(search.rotations_deg[search.winner as usize], deg);
        assert_eq!(
            a.aligned,
            du == 0.0 && dv == 0.0 && deg == 0.0,
            "{object}: aligned"
        );
        let map = p.activation(&frame_from(&img, 0)).unwrap();
        assert_eq!(map.values.len(), (map.width * map.height) as usize);
    }
}

#[test]
fn bad_configuration_is_refused_with_the_reason() {
    let rt = runtime();
    let loaded = rt.load(&wasm("template-match")).unwrap();
    let e = rt.instantiate(&loaded, limits(), b"not a png", "").err().unwrap();
    assert!(e.to_string().contains("not a PNG"), "{e}");
    let e = rt
        .instantiate(&loaded, limits(), &demo_png("red_cube"), "tolerance_pixels: 3")
        .err()
        .unwrap();
    assert!(e.to_string().contains("tolerance_pixels"), "{e}");
}
