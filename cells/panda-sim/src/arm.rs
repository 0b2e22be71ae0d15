//! Cartesian control of the arm: twists and straight-line moves turned into joint targets for
//! the position servos, through damped-least-squares IK on the MuJoCo Jacobian.
//!
//! The controller keeps a reference tool pose and a desired joint vector `q_des` whose own
//! forward kinematics follows that reference. The servos get `q_des` plus velocity and inertia
//! feed-forward, `ctrl = q_des + ((kv + d) dq_des + M ddq_des) / kp` (`d` the joint's own
//! damping, which the servo would otherwise fight with a lag), which is exact for MuJoCo's
//! affine position servo: the arm tracks its trajectory as a real arm's model-based joint
//! controller does, instead of lagging and settling with the servo's slow kp/kv time constant.

use crate::fk::Kinematics;
use crate::ik::{Joints, dls, rotation_error};
use crate::kinematics::REST_POSTURE;
use crate::scene::Scene;
use cell_config::Workspace;
use cell_protocol::{ArmMode, ErrorCode, ErrorReply, MoveRequest, Pose, Twist};
use nalgebra::{Isometry3, SMatrix, UnitQuaternion, Vector3, Vector4, Vector6};

/// A 7x7 joint-space matrix of the arm (its inertia).
pub type JointMatrix = SMatrix<f64, 7, 7>;

/// Panda joint velocity limits, rad/s, used at 80%.
const JOINT_SPEED: [f64; 7] = [2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61];
/// How fast `q_des` closes on the reference, 1/s.
const TRACK_GAIN: f64 = 100.0;
/// `q_des` this far from the reference means a joint limit or singularity holds it back.
const TRACK_TOL: (f64, f64) = (0.005, 0.035);
/// A twist this many times over the speed limit is a bug, not a request to go fast.
const ABSURD: f64 = 10.0;

#[derive(Debug, Clone)]
pub struct ArmLimits {
    pub linear_speed: f64,
    pub angular_speed: f64,
    pub linear_accel: f64,
    pub angular_accel: f64,
    /// Deceleration of a stop (deadman, refused twist).
    pub stop_accel: f64,
    pub deadman_s: f64,
    pub workspace: Workspace,
}

#[derive(Debug, Clone)]
struct MovePlan {
    start: Isometry3<f64>,
    goal: Isometry3<f64>,
    /// The rotation from start to goal, world frame, axis x angle: the short way, or the long
    /// way round where only that keeps the joints within their limits.
    turn: Vector3<f64>,
    t0: f64,
    profile: Profile,
}

#[derive(Debug, Clone)]
enum Motion {
    Idle,
    Twist {
        target: Vector4<f64>,
        last: f64,
    },
    /// Decelerating to a halt at the stop deceleration.
    Stopping,
    Move(MovePlan),
    Fault(String),
}

/// What a control step has to report.
#[derive(Debug, Clone)]
pub enum ArmEvent {
    MoveDone {
        pose: Pose,
        duration_s: f64,
    },
    MoveFailed(ErrorReply),
    /// The arm stopped or held back on its own (deadman, workspace edge, joint limit).
    Notice(ErrorCode, String),
}

pub struct Arm {
    kin: Kinematics,
    limits: ArmLimits,
    kp: Joints,
    /// The servo's velocity gain plus the joint's damping: both oppose the joint's speed.
    kv: Joints,
    rest: Joints,
    q_des: Joints,
    qd_des: Joints,
    reference: Isometry3<f64>,
    /// Commanded tool velocity in twist mode: vx, vy, vz, wz.
    vel: Vector4<f64>,
    motion: Motion,
    /// Set when the workspace edge already clipped the current twist stream (warn once).
    clipped: bool,
    /// The tool pose one step ago (to tell whether it is still).
    last_actual: Option<Isometry3<f64>>,
}

impl Arm {
    pub fn new(scene: &Scene, limits: ArmLimits) -> Self {
        let m = &scene.model;
        // Servo gains: gainprm[0] = kp, biasprm[2] = -kv. Without the damping term a joint
        // turning at speed lags by d dq / kp, which it makes up after a stop at the servo's
        // slow kp/kv rate (~100 ms for 1e-3 rad/s at 0.28 rad/s).
        let kp = Joints::from_fn(|i, _| m.actuator_gainprm()[scene.arm_act[i]][0]);
        let kv = Joints::from_fn(|i, _| {
            -m.actuator_biasprm()[scene.arm_act[i]][2] + m.dof_damping()[scene.arm_dof[i]]
        });
        let mut kin = Kinematics::new(scene, 0.01);
        let rest = Joints::from(REST_POSTURE);
        let reference = kin.tcp(&rest);
        Self {
            kin,
            limits,
            kp,
            kv,
            rest,
            q_des: rest,
            qd_des: Joints::zeros(),
            reference,
            vel: Vector4::zeros(),
            motion: Motion::Idle,
            clipped: false,
            last_actual: None,
        }
    }

    /// Joint angles that put the tool at `pose`, from the rest posture (for resets).
    pub fn solve_from_rest(&mut self, pose: &Isometry3<f64>) -> Option<Joints> {
        let rest = self.rest;
        self.kin.solve(&rest, pose, &rest)
    }

    /// Hold still at `q` (after a reset or a fault).
    pub fn hold(&mut self, q: Joints) {
        self.q_des = q;
        self.qd_des = Joints::zeros();
        self.reference = self.kin.tcp(&q);
        self.vel = Vector4::zeros();
        if !matches!(self.motion, Motion::Fault(_)) {
            self.motion = Motion::Idle;
        }
    }

    pub fn reset(&mut self, q: Joints) {
        self.motion = Motion::Idle;
        self.hold(q);
    }

    pub fn mode(&self) -> ArmMode {
        match self.motion {
            Motion::Idle => ArmMode::Idle,
            Motion::Twist { .. } | Motion::Stopping => ArmMode::Twist,
            Motion::Move(_) => ArmMode::Move,
            Motion::Fault(_) => ArmMode::Fault,
        }
    }

    pub fn fault_reason(&self) -> Option<&str> {
        match &self.motion {
            Motion::Fault(r) => Some(r),
            _ => None,
        }
    }

    pub fn is_moving(&self) -> bool {
        matches!(self.motion, Motion::Move(_))
    }

    fn refuse_in_fault(&self) -> Result<(), ErrorReply> {
        match &self.motion {
            Motion::Fault(r) => Err(ErrorReply::new(
                ErrorCode::Fault,
                format!("the arm is stopped by a fault ({r}); send cmd/recover first"),
            )),
            _ => Ok(()),
        }
    }

    /// Stops the arm where it is and refuses motion until [`Arm::recover`].
    pub fn fault(&mut self, reason: String, q_actual: Joints) {
        self.motion = Motion::Fault(reason);
        self.hold(q_actual);
    }

    pub fn recover(&mut self, q_actual: Joints) {
        self.motion = Motion::Idle;
        self.hold(q_actual);
    }

    /// A new twist. Invalid ones are refused and stop the arm: a controller that sends garbage
    /// should not keep the arm moving on its last good command.
    pub fn twist(&mut self, t: &Twist, now: f64) -> Result<(), ErrorReply> {
        self.refuse_in_fault()?;
        let lin = Vector3::new(t.vx, t.vy, t.vz);
        let problem = if !t.is_finite() {
            Some("contains NaN or infinity".to_string())
        } else if lin.norm() > ABSURD * self.limits.linear_speed
            || t.wz.abs() > ABSURD * self.limits.angular_speed
        {
            Some(format!(
                "{:.3} m/s, {:.3} rad/s is far beyond the limits ({} m/s, {} rad/s)",
                lin.norm(),
                t.wz,
                self.limits.linear_speed,
                self.limits.angular_speed
            ))
        } else {
            None
        };
        if let Some(p) = problem {
            self.stop();
            return Err(ErrorReply::new(
                ErrorCode::BadRequest,
                format!("twist refused, arm stopping: {p}"),
            ));
        }
        let lin = lin.cap_magnitude(self.limits.linear_speed);
        let wz = t.wz.clamp(-self.limits.angular_speed, self.limits.angular_speed);
        if !matches!(self.motion, Motion::Twist { .. }) {
            self.clipped = false;
        }
        self.motion = Motion::Twist {
            target: Vector4::new(lin.x, lin.y, lin.z, wz),
            last: now,
        };
        Ok(())
    }

    /// Decelerate to a stop at the stop deceleration.
    pub fn stop(&mut self) {
        if matches!(self.motion, Motion::Twist { .. } | Motion::Move(_)) {
            self.motion = Motion::Stopping;
        }
    }

    /// Checks and plans a straight-line move; the move then runs in [`Arm::step`].
    pub fn start_move(&mut self, req: &MoveRequest, now: f64) -> Result<(), ErrorReply> {
        self.refuse_in_fault()?;
        let bad = |m: String| Err(ErrorReply::new(ErrorCode::BadRequest, m));
        if !req.pose.is_finite() {
            return bad("pose contains NaN or infinity".into());
        }
        let qn = req.pose.quaternion().norm();
        if (qn - 1.0).abs() > 1e-3 {
            return bad(format!("pose quaternion has norm {qn:.6}, expected 1"));
        }
        let speed = match req.speed {
            None => self.limits.linear_speed,
            // Above the cell's limit is refused, not quietly slowed: the client asked for a
            // motion this cell will not make.
            Some(s) if s.is_finite() && s > self.limits.linear_speed => {
                return bad(format!(
                    "speed {s} m/s is above the cell's limit {} m/s (limits.linear_speed)",
                    self.limits.linear_speed
                ));
            }
            Some(s) if s.is_finite() && s > 0.0 => s,
            Some(s) => return bad(format!("speed {s} must be a positive number of m/s")),
        };
        let xyz = req.pose.xyz();
        if !self.limits.workspace.contains(xyz) {
            let w = &self.limits.workspace;
            return Err(ErrorReply::new(
                ErrorCode::OutOfWorkspace,
                format!(
                    "target {xyz:?} is outside the workspace x {:?} y {:?} z {:?}",
                    w.x, w.y, w.z
                ),
            ));
        }
        let goal = req.pose.isometry();
        let start = self.reference;
        // Walk the path in joint space before moving: a move that cannot finish never starts.
        // A turn of the tool by about half a revolution may only fit the wrist's range one way
        // round (a parallel gripper taught at yaw 180 from a home at yaw 0): the other is tried.
        let short = rotation_error(&start.rotation, &goal.rotation);
        let mut turn = short;
        if let Err(e) = self.walk(&start, &goal, short) {
            if short.norm() < std::f64::consts::FRAC_PI_2 {
                return Err(e);
            }
            let long = short - short.normalize() * std::f64::consts::TAU;
            if self.walk(&start, &goal, long).is_err() {
                return Err(e);
            }
            turn = long;
        }
        let dist = (goal.translation.vector - start.translation.vector).norm();
        let angle = turn.norm();
        let profile = Profile::fit(&[
            (dist, speed, self.limits.linear_accel),
            (angle, self.limits.angular_speed, self.limits.angular_accel),
        ]);
        self.motion = Motion::Move(MovePlan {
            start,
            goal,
            turn,
            t0: now,
            profile,
        });
        Ok(())
    }

    /// Solves 20 waypoints of a move in joint space, each from the last, within the limits.
    fn walk(
        &mut self,
        start: &Isometry3<f64>,
        goal: &Isometry3<f64>,
        turn: Vector3<f64>,
    ) -> Result<(), ErrorReply> {
        let mut q = self.q_des;
        for k in 1..=20 {
            let s = k as f64 / 20.0;
            match self.kin.solve(&q, &interpolate(start, goal, turn, s), &self.rest) {
                Some(next) => q = next,
                None => {
                    return Err(ErrorReply::new(
                        ErrorCode::Unreachable,
                        format!(
                            "no joint configuration within the limits reaches {:.0}% of the way to the target",
                            s * 100.0
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// One control step: returns the servo targets (ctrl of the seven arm actuators).
    /// `mass` is the arm's joint-space inertia matrix at the current state.
    pub fn step(
        &mut self,
        now: f64,
        dt: f64,
        actual: &Isometry3<f64>,
        mass: &JointMatrix,
        events: &mut Vec<ArmEvent>,
    ) -> [f64; 7] {
        let feedforward = self.advance_reference(now, dt, actual, events);
        self.last_actual = Some(*actual);
        let q_old = self.q_des;
        self.track(feedforward, dt, events);
        let qd = (self.q_des - q_old) / dt;
        let qdd = (qd - self.qd_des) / dt;
        self.qd_des = qd;
        let torque = mass * qdd;
        // The servo acts over the coming step, from where the joints should be now (`q_old`)
        // at the step's velocity `qd`. Aiming at the step's end instead (`q_des`) puts the arm
        // one step ahead of its reference, dq * dt past it when the reference stops, which it
        // then crawls back at the servo's slow kp/kv rate (0.27 rad/s: 4.5e-4 rad, 155 ms to
        // fall under 1e-3 rad/s).
        std::array::from_fn(|i| q_old[i] + (self.kv[i] * qd[i] + torque[i]) / self.kp[i])
    }

    /// Moves the reference pose along the current motion; returns its velocity (feed-forward).
    fn advance_reference(
        &mut self,
        now: f64,
        dt: f64,
        actual: &Isometry3<f64>,
        events: &mut Vec<ArmEvent>,
    ) -> Vector6<f64> {
        match &mut self.motion {
            Motion::Idle | Motion::Fault(_) => Vector6::zeros(),
            Motion::Stopping => {
                let (lin, ang) = (self.limits.stop_accel * dt, self.limits.stop_accel * 4.0 * dt);
                let v = self.vel.xyz();
                let v = v - v.cap_magnitude(lin);
                let w = self.vel.w - self.vel.w.clamp(-ang, ang);
                self.vel = Vector4::new(v.x, v.y, v.z, w);
                if self.vel == Vector4::zeros() {
                    self.motion = Motion::Idle;
                }
                self.integrate(dt, events)
            }
            Motion::Twist { target, last } => {
                if now - *last > self.limits.deadman_s {
                    let moving = self.vel != Vector4::zeros();
                    self.motion = Motion::Stopping;
                    if moving {
                        let ms = self.limits.deadman_s * 1e3;
                        events.push(ArmEvent::Notice(
                            ErrorCode::Timeout,
                            format!("deadman: no twist for {ms:.0} ms, arm stopping"),
                        ));
                    }
                    return self.advance_reference(now, dt, actual, events);
                }
                let target = *target;
                let dv = target - self.vel;
                let lin = dv.xyz().cap_magnitude(self.limits.linear_accel * dt);
                let ang =
                    dv.w.clamp(-self.limits.angular_accel * dt, self.limits.angular_accel * dt);
                self.vel += Vector4::new(lin.x, lin.y, lin.z, ang);
                if target == Vector4::zeros() && self.vel == Vector4::zeros() {
                    self.motion = Motion::Idle;
                }
                self.integrate(dt, events)
            }
            Motion::Move(plan) => {
                let (s, rate) = plan.profile.at(now - plan.t0);
                self.reference = interpolate(&plan.start, &plan.goal, plan.turn, s);
                let dp = plan.goal.translation.vector - plan.start.translation.vector;
                let dr = plan.turn;
                if now - plan.t0 < plan.profile.duration {
                    let ff = Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z) * rate;
                    // Kept so that a stop in mid-move decelerates from the move's speed.
                    self.vel = Vector4::new(ff[0], ff[1], ff[2], ff[5]);
                    return ff;
                }
                self.vel = Vector4::zeros();
                let e = (plan.goal.translation.vector - actual.translation.vector).norm();
                let a = actual.rotation.angle_to(&plan.goal.rotation);
                let elapsed = now - plan.t0;
                // Settled = the tool is still; the joints may keep drifting in the null space.
                let still = self.last_actual.is_some_and(|prev| {
                    let v = (actual.translation.vector - prev.translation.vector).norm() / dt;
                    let w = prev.rotation.angle_to(&actual.rotation) / dt;
                    v < 0.002 && w < 0.02
                });
                if e < 0.001 && a < 0.01 && still {
                    events.push(ArmEvent::MoveDone {
                        pose: Pose::from_isometry(actual),
                        duration_s: elapsed,
                    });
                    self.motion = Motion::Idle;
                } else if elapsed > plan.profile.duration + 3.0 {
                    events.push(ArmEvent::MoveFailed(ErrorReply::new(
                        ErrorCode::Timeout,
                        format!(
                            "the arm did not settle on the target ({:.1} mm, {:.2} deg off)",
                            e * 1e3,
                            a.to_degrees()
                        ),
                    )));
                    self.motion = Motion::Idle;
                }
                Vector6::zeros()
            }
        }
    }

    /// Twist and stop modes: moves the reference by the commanded velocity, held inside the
    /// workspace; returns that velocity as feed-forward.
    fn integrate(&mut self, dt: f64, events: &mut Vec<ArmEvent>) -> Vector6<f64> {
        let p = self.reference.translation.vector + self.vel.xyz() * dt;
        let clamped = Vector3::from(self.limits.workspace.clamp(p.into()));
        if clamped != p {
            for i in 0..3 {
                if clamped[i] != p[i] {
                    self.vel[i] = 0.0;
                }
            }
            if !self.clipped {
                self.clipped = true;
                events.push(ArmEvent::Notice(
                    ErrorCode::OutOfWorkspace,
                    "twist would leave the workspace: motion held at its edge".into(),
                ));
            }
        }
        self.reference.translation.vector = clamped;
        self.reference.rotation =
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), self.vel.w * dt) * self.reference.rotation;
        Vector6::new(self.vel.x, self.vel.y, self.vel.z, 0.0, 0.0, self.vel.w)
    }

    /// Moves `q_des` so that its tool pose follows the reference.
    fn track(&mut self, feedforward: Vector6<f64>, dt: f64, events: &mut Vec<ArmEvent>) {
        let (pose, j) = self.kin.eval(&self.q_des);
        let ep = self.reference.translation.vector - pose.translation.vector;
        let er = rotation_error(&pose.rotation, &self.reference.rotation);
        if ep.norm() > TRACK_TOL.0 || er.norm() > TRACK_TOL.1 {
            // The joints cannot follow: give up the reference where the arm really can be.
            self.reference = pose;
            self.vel = Vector4::zeros();
            let msg = "a joint limit or singularity holds the arm back; it stopped".to_string();
            match self.motion {
                Motion::Move(_) => {
                    events.push(ArmEvent::MoveFailed(ErrorReply::new(ErrorCode::JointLimit, msg)))
                }
                Motion::Twist { .. } => events.push(ArmEvent::Notice(ErrorCode::JointLimit, msg)),
                _ => {}
            }
            if !matches!(self.motion, Motion::Fault(_)) {
                self.motion = Motion::Idle;
            }
            return;
        }
        let v = feedforward + Vector6::new(ep.x, ep.y, ep.z, er.x, er.y, er.z) * TRACK_GAIN;
        // The posture pull moves the joints with the tool held still: only while the arm
        // moves, or a stopped arm would keep creeping towards the rest posture.
        let pull = match self.motion {
            Motion::Idle | Motion::Fault(_) => Joints::zeros(),
            _ => (self.rest - self.q_des) * 0.5,
        };
        let mut dq = dls(&j, &v, 0.02, &pull);
        let over = (0..7)
            .map(|i| dq[i].abs() / (0.8 * JOINT_SPEED[i]))
            .fold(1.0, f64::max);
        dq /= over;
        let (lo, hi) = self.kin.limits();
        self.q_des = (self.q_des + dq * dt).zip_zip_map(lo, hi, |q, l, h| q.clamp(l, h));
    }
}

/// Pose a fraction `s` of the way from `a` to `b`: straight line and slerp.
/// The pose a share `s` along a move: straight in position, `turn` scaled by `s` in rotation.
fn interpolate(a: &Isometry3<f64>, b: &Isometry3<f64>, turn: Vector3<f64>, s: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        a.translation.vector.lerp(&b.translation.vector, s).into(),
        UnitQuaternion::from_scaled_axis(turn * s) * a.rotation,
    )
}

/// A move's timing: speed rises smoothly to a cruise, holds it, and falls as it rose.
///
/// Why not minimum jerk: its speed peaks at 1.875 times its mean, so a move capped at the
/// collaborative speed spent most of its time well under it (a 0.285 m descent 2.14 s where
/// this takes 1.39). Here the speed follows 3x^2 - 2x^3 over each ramp of `ramp` seconds:
/// the acceleration is continuous and its peak (1.5 times cruise over ramp) is held to the
/// limit.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Profile {
    duration: f64,
    ramp: f64,
}

impl Profile {
    /// The shortest profile that keeps every axis `(distance, speed, accel)` within its
    /// speed and acceleration, all axes on one timing (so that the line stays straight).
    fn fit(axes: &[(f64, f64, f64)]) -> Profile {
        let moving = || axes.iter().filter(|(d, _, _)| *d > 0.0);
        // Each axis's own best ramp: long enough for its cruise speed, or half its move.
        let ramp = moving()
            .map(|&(d, v, a)| (1.5 * v / a).min((1.5 * d / a).sqrt()))
            .fold(0.0, f64::max);
        if ramp == 0.0 {
            return Profile {
                duration: 0.0,
                ramp: 0.0,
            };
        }
        // With that ramp, the cruise time each axis needs: its speed d / cruise within v and
        // its peak acceleration 1.5 d / (cruise ramp) within a.
        let cruise = moving()
            .map(|&(d, v, a)| (d / v).max(1.5 * d / (a * ramp)))
            .fold(ramp, f64::max);
        Profile {
            duration: ramp + cruise,
            ramp,
        }
    }

    /// The fraction of the way done `t` seconds in, and its rate (1/s).
    fn at(&self, t: f64) -> (f64, f64) {
        if self.duration <= 0.0 {
            return (1.0, 0.0);
        }
        let t = t.clamp(0.0, self.duration);
        let cruise = 1.0 / (self.duration - self.ramp);
        // Into the first ramp (x of it done): the rise's distance and speed.
        let rising = |t: f64| {
            let x = t / self.ramp;
            let x2 = x * x;
            (
                cruise * self.ramp * (x2 * x - 0.5 * x2 * x2),
                cruise * (3.0 * x2 - 2.0 * x2 * x),
            )
        };
        if t < self.ramp {
            rising(t)
        } else if t <= self.duration - self.ramp {
            (cruise * (t - 0.5 * self.ramp), cruise)
        } else {
            let (s, v) = rising(self.duration - t);
            (1.0 - s, v)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Profile;

    /// Distance, speed and acceleration along a profile, sampled every 0.1 ms.
    fn walk(p: &Profile, distance: f64) -> (Vec<f64>, f64, f64) {
        let dt = 1e-4;
        let steps = (p.duration / dt).ceil() as usize + 1;
        let s: Vec<f64> = (0..=steps).map(|k| p.at(k as f64 * dt).0 * distance).collect();
        let v: Vec<f64> = s.windows(2).map(|w| (w[1] - w[0]) / dt).collect();
        let top_v = v.iter().copied().fold(0.0, f64::max);
        let top_a = v
            .windows(2)
            .map(|w| ((w[1] - w[0]) / dt).abs())
            .fold(0.0, f64::max);
        (s, top_v, top_a)
    }

    #[test]
    fn a_move_stays_within_its_speed_and_acceleration_and_ends_where_it_should() {
        // Long (a cruise), short (no cruise), tiny, and two axes of which the turn is slower.
        for axes in [
            vec![(0.285, 0.25, 1.5)],
            vec![(0.02, 0.25, 1.5)],
            vec![(1e-4, 0.25, 1.5)],
            vec![(0.05, 0.25, 1.5), (1.2, 1.0, 6.0)],
        ] {
            let p = Profile::fit(&axes);
            for &(d, v, a) in &axes {
                let (s, top_v, top_a) = walk(&p, d);
                assert_eq!(s[0], 0.0, "{axes:?}");
                assert!(
                    (s.last().unwrap() - d).abs() < 1e-12,
                    "{axes:?}: ends at {}",
                    s.last().unwrap()
                );
                assert!(s.windows(2).all(|w| w[1] >= w[0]), "{axes:?}: never backwards");
                assert!(top_v <= v * 1.0001, "{axes:?}: {top_v} m/s over {v}");
                assert!(top_a <= a * 1.01, "{axes:?}: {top_a} m/s^2 over {a}");
            }
        }
    }

    #[test]
    fn a_long_move_cruises_at_its_speed() {
        // The pick's descent at the collaborative speed: minimum jerk took 2.14 s.
        let p = Profile::fit(&[(0.285, 0.25, 1.5)]);
        assert!((p.duration - (0.285 / 0.25 + 0.25)).abs() < 1e-9, "{p:?}");
        let (_, top_v, _) = walk(&p, 0.285);
        assert!(top_v > 0.2499, "{top_v}");
    }

    #[test]
    fn nothing_to_do_takes_no_time() {
        let p = Profile::fit(&[(0.0, 0.25, 1.5), (0.0, 1.0, 6.0)]);
        assert_eq!(p.duration, 0.0);
        assert_eq!(p.at(0.0), (1.0, 0.0));
    }
}
