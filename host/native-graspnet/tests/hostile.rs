//! `Model::maps` is what a sandboxed plugin reaches: whatever frame and views it hands over,
//! the host answers with maps of the right shape and values in [0, 1], or refuses with a
//! reason; it never panics or reads outside the frame. Run on every kernel path this CPU has
//! (the test runs itself once per path, `GRASPNET_KERNELS` fixing the path for that process).

use graspnet_net::isa::{Isa, VAR};
use native_graspnet::{MAX_SIDE, Model, View};
use proptest::prelude::*;
use std::process::Command;

fn model() -> &'static Model {
    static MODEL: std::sync::OnceLock<Model> = std::sync::OnceLock::new();
    MODEL.get_or_init(|| {
        let mut meta = graspnet::export::geometry_metadata();
        meta.push(("object".into(), "untrained".into()));
        let device = burn::prelude::Device::flex();
        device.seed(5);
        let onnx = graspnet::export::to_onnx(&graspnet::model::GraspNet::new(&device), &meta);
        Model::load(&onnx).unwrap()
    })
}

/// Mostly sane numbers, sometimes far off, sometimes what no caller should send.
fn coordinate() -> impl Strategy<Value = f32> {
    prop_oneof![
        8 => -80f32..200.0,
        2 => -2e4f32..2e4,
        1 => prop::sample::select(vec![f32::NAN, f32::INFINITY, -f32::INFINITY, 2e6, -0.0]),
    ]
}

fn side() -> impl Strategy<Value = usize> {
    prop_oneof![8 => 1usize..90, 1 => Just(0usize), 1 => Just(MAX_SIDE + 1)]
}

fn view() -> impl Strategy<Value = View> {
    (
        side(),
        side(),
        coordinate(),
        coordinate(),
        coordinate(),
        coordinate(),
        -720f32..720.0,
    )
        .prop_map(|(w, h, rx, ry, ax, ay, deg)| View {
            size: (w, h),
            reference: (rx, ry),
            at: (ax, ay),
            deg,
        })
}

fn frame() -> impl Strategy<Value = (usize, usize, Vec<u8>)> {
    let sides = prop_oneof![6 => 1usize..70, 1 => Just(0usize), 1 => Just(480usize)];
    (
        sides.clone(),
        sides,
        prop::sample::select(vec![0i64, 0, 0, 0, -1, 1, -3]),
    )
        .prop_flat_map(|(w, h, wrong)| {
            let len = (3 * w * h) as i64 + wrong;
            (
                Just(w),
                Just(h),
                prop::collection::vec(any::<u8>(), len.max(0) as usize),
            )
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]
    #[test]
    fn any_frame_and_views_get_maps_or_a_reason(
        (w, h, rgb) in frame(),
        views in prop::collection::vec(view(), 0..4),
    ) {
        match model().maps(w, h, &rgb, &views) {
            Ok(maps) => {
                prop_assert_eq!(maps.len(), views.len());
                for m in &maps {
                    prop_assert_eq!(m.values.len(), m.rows * m.cols);
                    prop_assert!(m.values.iter().all(|v| (0.0..=1.0).contains(v)), "{:?}", m.values);
                }
            }
            Err(reason) => prop_assert!(!reason.is_empty()),
        }
    }
}

#[test]
fn every_kernel_path_of_this_cpu_survives_hostile_calls() {
    if std::env::var_os(VAR).is_some() {
        return; // a child of this test: the proptest above is its work
    }
    let exe = std::env::current_exe().unwrap();
    for isa in Isa::runnable() {
        let out = Command::new(&exe)
            .env(VAR, isa.name())
            .args([
                "--exact",
                "any_frame_and_views_get_maps_or_a_reason",
                "--nocapture",
            ])
            .output()
            .unwrap();
        let text = format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(out.status.success(), "{}: {text}", isa.name());
        assert!(text.contains("1 passed"), "{}: {text}", isa.name());
    }
}
