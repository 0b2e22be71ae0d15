//! The Panda's published kinematics, independent of MuJoCo: the reference the MJCF is tested
//! against, and the TCP convention every other module uses.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use std::f64::consts::FRAC_PI_2;

/// Franka's modified-DH (Craig) parameters (a, d, alpha) of joints 1..7.
pub const DH: [(f64, f64, f64); 7] = [
    (0.0, 0.333, 0.0),
    (0.0, 0.0, -FRAC_PI_2),
    (0.0, 0.316, FRAC_PI_2),
    (0.0825, 0.0, FRAC_PI_2),
    (-0.0825, 0.384, -FRAC_PI_2),
    (0.0, 0.0, FRAC_PI_2),
    (0.088, 0.0, FRAC_PI_2),
];
/// Joint 7 to flange.
pub const FLANGE_D: f64 = 0.107;
/// The Franka Hand sits turned -45 degrees about the flange z.
pub const HAND_YAW: f64 = -std::f64::consts::FRAC_PI_4;
/// Flange to the tool centre point between the fingertips (Franka Hand).
pub const TCP_Z: f64 = 0.1034;

/// Tool centre point pose in the base frame for joint angles `q`.
pub fn dh_tcp(q: &[f64; 7]) -> Isometry3<f64> {
    let mut t = Isometry3::identity();
    for (&(a, d, alpha), &theta) in DH.iter().zip(q) {
        t *= Isometry3::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), alpha),
        ) * Translation3::new(a, 0.0, 0.0)
            * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), theta)
            * Translation3::new(0.0, 0.0, d);
    }
    t * Translation3::new(0.0, 0.0, FLANGE_D)
        * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), HAND_YAW)
        * Translation3::new(0.0, 0.0, TCP_Z)
}

/// A comfortable posture above the table: the null-space pull of the IK and the seed of a reset.
pub const REST_POSTURE: [f64; 7] = [0.0, -0.3, 0.0, -2.2, 0.0, 1.9, std::f64::consts::FRAC_PI_4];
