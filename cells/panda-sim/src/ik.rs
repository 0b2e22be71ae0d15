//! Damped-least-squares differential IK with a null-space posture pull.

use nalgebra::{Matrix6, SMatrix, SVector, Vector6};

pub type Jacobian = SMatrix<f64, 6, 7>;
pub type Joints = SVector<f64, 7>;

/// Joint velocities that best produce the tool twist `v` (linear; angular, base frame), with
/// damping `lambda` near singularities, plus `pull` projected into the null space of the task.
pub fn dls(j: &Jacobian, v: &Vector6<f64>, lambda: f64, pull: &Joints) -> Joints {
    let jjt = j * j.transpose() + Matrix6::identity() * (lambda * lambda);
    let inv = jjt.try_inverse().unwrap_or_else(Matrix6::zeros);
    let pinv = j.transpose() * inv;
    let task = pinv * v;
    let null = (SMatrix::<f64, 7, 7>::identity() - pinv * j) * pull;
    task + null
}

/// Rotation error as a rotation vector (axis * angle) taking `from` to `to`.
pub fn rotation_error(
    from: &nalgebra::UnitQuaternion<f64>,
    to: &nalgebra::UnitQuaternion<f64>,
) -> nalgebra::Vector3<f64> {
    (to * from.inverse()).scaled_axis()
}
