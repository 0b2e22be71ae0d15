//! The MJCF's forward kinematics equals the Panda's published DH kinematics.

mod common;

use panda_sim::fk::Kinematics;
use panda_sim::ik::Joints;
use panda_sim::kinematics::dh_tcp;
use panda_sim::scene::Scene;
use rand::{Rng, SeedableRng};

#[test]
fn mjcf_matches_published_dh_at_random_configurations() {
    let scene = Scene::load(&common::cell()).unwrap();
    let mut kin = Kinematics::new(&scene, 0.0);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(42);
    let mut worst = (0.0f64, 0.0f64);
    for _ in 0..500 {
        let q: [f64; 7] = std::array::from_fn(|i| {
            let [lo, hi] = scene.joint_range[i];
            rng.random_range(lo..hi)
        });
        let mj = kin.tcp(&Joints::from(q));
        let dh = dh_tcp(&q);
        let dp = (mj.translation.vector - dh.translation.vector).norm();
        let da = mj.rotation.angle_to(&dh.rotation);
        worst = (worst.0.max(dp), worst.1.max(da));
        assert!(
            dp < 1e-3,
            "tool position differs by {:.2} mm at q = {q:?}",
            dp * 1e3
        );
        assert!(
            da < 1e-3,
            "tool orientation differs by {:.3} deg at q = {q:?}",
            da.to_degrees()
        );
    }
    println!("worst difference: {:.2e} m, {:.2e} rad", worst.0, worst.1);
}

#[test]
fn zero_configuration_is_the_arm_standing_up() {
    // Straight up: the flange is at (0.088, 0, 0.926) pointing down, from the DH table.
    let tcp = dh_tcp(&[0.0; 7]);
    let p = tcp.translation.vector;
    assert!((p.x - 0.088).abs() < 1e-9 && p.y.abs() < 1e-9);
    assert!((p.z - (0.333 + 0.316 + 0.384 - 0.107 - 0.1034)).abs() < 1e-9);
}

#[test]
fn joint_ranges_are_franka_s() {
    let scene = Scene::load(&common::cell()).unwrap();
    let expected = [
        [-2.8973, 2.8973],
        [-1.7628, 1.7628],
        [-2.8973, 2.8973],
        [-3.0718, -0.0698],
        [-2.8973, 2.8973],
        [-0.0175, 3.7525],
        [-2.8973, 2.8973],
    ];
    assert_eq!(scene.joint_range, expected);
}
