//! Forward kinematics and the tool Jacobian of the MJCF at any joint vector, on a scratch
//! MjData so the simulated state is never touched.

use crate::ik::{Jacobian, Joints, dls, rotation_error};
use crate::scene::Scene;
use mujoco_rs::prelude::*;
use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3, Vector6};
use std::sync::Arc;

pub struct Kinematics {
    data: MjData<Arc<MjModel>>,
    qpos: [usize; 7],
    dof: [usize; 7],
    site: usize,
    lo: Joints,
    hi: Joints,
}

/// A site or camera frame of MjData (position + row-major rotation) as an isometry.
pub fn frame(pos: &[f64; 3], mat: &[f64; 9]) -> Isometry3<f64> {
    let r = Rotation3::from_matrix_unchecked(Matrix3::from_row_slice(mat));
    Isometry3::from_parts(
        Translation3::from(Vector3::from(*pos)),
        UnitQuaternion::from_rotation_matrix(&r),
    )
}

impl Kinematics {
    /// `margin`: how far inside the joint ranges solutions must stay, rad.
    pub fn new(scene: &Scene, margin: f64) -> Self {
        let lo = Joints::from_fn(|i, _| scene.joint_range[i][0] + margin);
        let hi = Joints::from_fn(|i, _| scene.joint_range[i][1] - margin);
        Self {
            data: MjData::new(scene.model.clone()),
            qpos: scene.arm_qpos,
            dof: scene.arm_dof,
            site: scene.tcp_site,
            lo,
            hi,
        }
    }

    pub fn limits(&self) -> (&Joints, &Joints) {
        (&self.lo, &self.hi)
    }

    fn set(&mut self, q: &Joints) {
        let qpos = self.data.qpos_mut();
        for (i, &a) in self.qpos.iter().enumerate() {
            qpos[a] = q[i];
        }
        self.data.kinematics();
    }

    pub fn tcp(&mut self, q: &Joints) -> Isometry3<f64> {
        self.set(q);
        frame(
            &self.data.site_xpos()[self.site],
            &self.data.site_xmat()[self.site],
        )
    }

    /// Tool pose and its 6x7 Jacobian (rows: linear xyz, angular xyz; base frame).
    pub fn eval(&mut self, q: &Joints) -> (Isometry3<f64>, Jacobian) {
        let pose = self.tcp(q);
        self.data.com_pos();
        let (jp, jr) = self.data.jac_site(true, true, self.site);
        let nv = jp.len() / 3;
        let j = Jacobian::from_fn(|r, c| {
            let col = self.dof[c];
            if r < 3 {
                jp[r * nv + col]
            } else {
                jr[(r - 3) * nv + col]
            }
        });
        (pose, j)
    }

    /// Joint angles inside the limits that put the tool at `target`, starting from `q0`;
    /// None when the iteration does not get within 0.1 mm and 0.06 degrees.
    pub fn solve(&mut self, q0: &Joints, target: &Isometry3<f64>, rest: &Joints) -> Option<Joints> {
        let mut q = *q0;
        for _ in 0..200 {
            let (pose, j) = self.eval(&q);
            let ep = target.translation.vector - pose.translation.vector;
            let er = rotation_error(&pose.rotation, &target.rotation);
            if ep.norm() < 1e-4 && er.norm() < 1e-3 {
                return Some(q);
            }
            let step = Vector6::new(ep.x, ep.y, ep.z, er.x, er.y, er.z);
            // The posture pull leaks into the task through the damping; near the target it
            // would stop the iteration from converging, so it only shapes the way there.
            let pull = if ep.norm() > 1e-3 || er.norm() > 1e-2 {
                (rest - q) * 0.05
            } else {
                Joints::zeros()
            };
            let dq = dls(&j, &step, 0.02, &pull);
            // Limit the step so the linearisation holds, then stay inside the limits.
            let scale = (0.2 / dq.amax()).min(1.0);
            q = (q + dq * scale).zip_zip_map(&self.lo, &self.hi, |v, l, h| v.clamp(l, h));
        }
        None
    }
}
