//! The host's GraspNet gives the plugin's own maps: the same views and the same dense map as
//! tract running the plugin's rewrite of the ONNX graph inside the component (here natively),
//! within float rounding. And what the host will not do, it refuses with the reason.

use burn::prelude::Device;
use graspnet::export::{geometry_metadata, to_onnx};
use graspnet::model::GraspNet;
use native_graspnet::{MAX_SIDE, MAX_VIEWS, Model, View};
use vision_grasp::maps::Maps;
use vision_grasp::meta::ModelMeta;
use vision_grasp::net::{Net, Onnx};
use vision_grasp::pixels::{Pixels, Window};

fn onnx(metadata: Vec<(String, String)>) -> Vec<u8> {
    let device = Device::flex();
    device.seed(11);
    to_onnx(&GraspNet::new(&device), &metadata)
}

fn graspnet_metadata() -> Vec<(String, String)> {
    let mut meta = geometry_metadata();
    meta.push(("object".into(), "untrained".into()));
    meta
}

/// The red cube's demonstration frame: a real scene, with edges and a block in it.
fn frame() -> (usize, usize, Vec<u8>) {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../graspnet/tests/fixtures/demos/red_cube/frame.png"
    );
    let img = image::open(path).unwrap().to_rgb8();
    (img.width() as usize, img.height() as usize, img.into_raw())
}

#[test]
fn the_host_maps_are_the_plugins_maps() {
    let bytes = onnx(graspnet_metadata());
    let (w, h, rgb) = frame();
    let centre = ((w as f32 - 1.0) / 2.0, (h as f32 - 1.0) / 2.0);
    let whole = |deg| Window {
        size: (w, h),
        reference: centre,
        at: centre,
        deg,
    };
    // The whole search's views (unturned, turned) and a tracking window near the border.
    let windows = [
        whole(0.0),
        whole(30.0),
        whole(-45.0),
        Window {
            size: (176, 176),
            reference: (86.0, 86.0),
            at: (322.4, 236.7),
            deg: 10.0,
        },
        Window {
            size: (176, 176),
            reference: (86.0, 86.0),
            at: (40.0, 30.0),
            deg: -20.0,
        },
    ];
    let mut tract = Net::new(Onnx::read(&bytes).unwrap()).unwrap();
    let meta: &ModelMeta = &tract.meta.clone();
    let want = tract
        .maps(&Pixels::new(meta, w, h, &rgb).unwrap(), &windows)
        .unwrap();

    let model = Model::load(&bytes).unwrap();
    let views: Vec<View> = windows
        .iter()
        .map(|w| View {
            size: w.size,
            reference: w.reference,
            at: w.at,
            deg: w.deg,
        })
        .collect();
    let got = model.maps(w, h, &rgb, &views).unwrap();
    for (k, (g, t)) in got.iter().zip(&want).enumerate() {
        assert_eq!(
            (g.rows, g.cols, g.stride, g.offset),
            (t.rows, t.cols, t.stride, t.offset),
            "view {k}"
        );
        let worst = g
            .values
            .iter()
            .zip(&t.values)
            .map(|(a, b)| (a - b).abs())
            .fold(0f32, f32::max);
        assert!(worst < 1e-5, "view {k}: the host's map is off tract's by {worst}");
        // Not a flat map: the comparison means something.
        let (lo, hi) = g
            .values
            .iter()
            .fold((1f32, 0f32), |(lo, hi), &v| (lo.min(v), hi.max(v)));
        assert!(
            hi - lo > 20.0 * worst.max(1e-6),
            "view {k}: a flat map ({lo}..{hi}), off by {worst}"
        );
    }
    assert_eq!((got[0].rows, got[0].cols, got[0].stride), (45, 65, 8.0));
    // The same request, the same answer.
    assert_eq!(model.maps(w, h, &rgb, &views).unwrap(), got);
}

#[test]
fn only_graspnets_own_network_is_run_natively() {
    assert!(Model::load(b"not onnx").unwrap_err().contains("not an ONNX file"));
    let mut meta = graspnet_metadata();
    meta.retain(|(k, _)| k != "pixel_mean");
    let e = Model::load(&onnx(meta)).unwrap_err();
    assert!(e.contains("\"pixel_mean\""), "{e}");
    let mut meta = graspnet_metadata();
    for (k, v) in &mut meta {
        if k == "pixel_std" {
            *v = "0.5".into();
        }
    }
    let e = Model::load(&onnx(meta)).unwrap_err();
    assert!(e.contains("pixel_std"), "{e}");
}

#[test]
fn requests_beyond_the_limits_are_refused_with_the_reason() {
    let model = Model::load(&onnx(graspnet_metadata())).unwrap();
    let (w, h, rgb) = frame();
    let view = View {
        size: (128, 128),
        reference: (62.0, 62.0),
        at: (320.0, 240.0),
        deg: 0.0,
    };
    let refused = |w: usize, h: usize, rgb: &[u8], views: &[View]| model.maps(w, h, rgb, views).unwrap_err();
    assert!(refused(w, h, &rgb[1..], &[view]).contains("bytes"));
    assert!(refused(w, h, &rgb, &vec![view; MAX_VIEWS + 1]).contains("views in one call"));
    let huge = View {
        size: (5000, 10),
        ..view
    };
    assert!(refused(w, h, &rgb, &[huge]).contains("view 0 is 5000x10"));
    let lost = View {
        at: (f32::NAN, 0.0),
        ..view
    };
    assert!(refused(w, h, &rgb, &[view, lost]).contains("view 1"));
    let many = View {
        size: (4000, 4000),
        ..view
    };
    assert!(refused(w, h, &rgb, &[many]).contains("view pixels"));
    // A view smaller than the network's field sees nothing, and says so with an empty map.
    let tiny = View {
        size: (40, 40),
        ..view
    };
    let map = &model.maps(w, h, &rgb, &[tiny]).unwrap()[0];
    assert_eq!((map.rows, map.cols, map.values.len()), (0, 0, 0));
    // The largest frame the limits allow is served, not only refused around.
    let side = MAX_SIDE;
    let big = vec![100u8; 3 * side * side];
    let centred = View {
        at: (2048.0, 2048.0),
        deg: 10.0,
        ..view
    };
    let map = &model.maps(side, side, &big, &[centred]).unwrap()[0];
    assert_eq!((map.rows, map.cols), (1, 1));
}
