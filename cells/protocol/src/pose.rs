//! A tool or object pose: `[x, y, z, qw, qx, qy, qz]`, metres, base frame, unit quaternion.

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Pose(pub [f64; 7]);

impl Pose {
    /// The tool pointing straight down, turned `yaw` radians about the vertical. At yaw 0 the
    /// fingers close along the base y axis and the wrist image has base +x to the right and
    /// base +y up.
    pub fn top_down(xyz: [f64; 3], yaw: f64) -> Self {
        let q = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw)
            * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
        Self::from_isometry(&Isometry3::from_parts(Translation3::from(Vector3::from(xyz)), q))
    }

    pub fn from_isometry(iso: &Isometry3<f64>) -> Self {
        let t = iso.translation.vector;
        let q = iso.rotation.into_inner();
        Self([t.x, t.y, t.z, q.w, q.i, q.j, q.k])
    }

    pub fn xyz(&self) -> [f64; 3] {
        [self.0[0], self.0[1], self.0[2]]
    }

    pub fn is_finite(&self) -> bool {
        self.0.iter().all(|v| v.is_finite())
    }

    /// The quaternion as given (not normalised).
    pub fn quaternion(&self) -> Quaternion<f64> {
        Quaternion::new(self.0[3], self.0[4], self.0[5], self.0[6])
    }

    /// The pose with its quaternion normalised.
    pub fn isometry(&self) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(self.0[0], self.0[1], self.0[2]),
            UnitQuaternion::from_quaternion(self.quaternion()),
        )
    }

    /// Rotation about the vertical of a top-down tool pose: the angle of its x axis in the
    /// table plane.
    pub fn yaw(&self) -> f64 {
        let x = self.isometry().rotation * Vector3::x();
        x.y.atan2(x.x)
    }

    /// Angle between the tool axis (z) and straight down, radians.
    pub fn tilt(&self) -> f64 {
        let z = self.isometry().rotation * Vector3::z();
        (-z.z).clamp(-1.0, 1.0).acos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn top_down_points_down_and_keeps_its_yaw() {
        for yaw in [-2.5, -0.3, 0.0, 0.7, 3.0] {
            let p = Pose::top_down([0.4, 0.1, 0.3], yaw);
            assert!(p.tilt() < 1e-12);
            assert!((p.yaw() - yaw).abs() < 1e-12);
            assert!((p.quaternion().norm() - 1.0).abs() < 1e-12);
        }
    }
}
