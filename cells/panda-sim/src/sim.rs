//! The simulated cell without any I/O: physics, the arm and gripper controllers, resets,
//! object placement and ground truth. The zenoh node (node.rs) drives it.

use crate::arm::{Arm, ArmEvent, ArmLimits, JointMatrix};
use crate::camera::{self, Renderers};
use crate::fk::frame;
use crate::gripper::{Gripper, GripperOutcome};
use crate::ik::Joints;
use crate::layout;
use crate::scene::Scene;
use anyhow::Context;
use cell_config::CellConfig;
use cell_protocol::*;
use mujoco_rs::prelude::*;
use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
use std::sync::Arc;

/// Where parked blocks wait: on the floor behind the robot, out of the wrist camera's reach.
const PARK: (f64, f64, f64) = (-0.6, -0.5, -0.75);

/// Things that happened during a step that someone must hear about.
#[derive(Debug, Clone)]
pub enum SimEvent {
    Arm(ArmEvent),
    Gripper(GripperOutcome),
    /// The robot touched the table or the floor and stopped.
    Contact(String),
}

/// Cell time clear of the table before a touch faults the arm again after a recovery. A hand
/// held against the table touches, parts and touches again a few steps apart; re-arming on
/// the first clear step faulted the recovery move as it began.
const REARM_S: f64 = 0.06;

pub struct Sim {
    pub scene: Scene,
    data: MjData<Arc<MjModel>>,
    arm: Arm,
    gripper: Gripper,
    home_q: Joints,
    renderers: Renderers,
    steps: u64,
    dt: f64,
    /// Steps the robot has been clear of the table since the last touch; the check is armed
    /// from `rearm_steps` on ([`REARM_S`]: a hand resting on the table flickers in and out of
    /// contact).
    clear_steps: u32,
    rearm_steps: u32,
    parked: Vec<bool>,
    frame_seq: u64,
    mass_buf: Vec<f64>,
}

impl Sim {
    pub fn new(cell: &CellConfig) -> anyhow::Result<Self> {
        let scene = Scene::load(cell)?;
        let l = &cell.limits;
        let limits = ArmLimits {
            linear_speed: l.linear_speed,
            angular_speed: l.angular_speed,
            linear_accel: l.linear_accel,
            angular_accel: l.angular_accel,
            stop_accel: l.stop_accel,
            deadman_s: l.deadman_ms as f64 / 1e3,
            workspace: cell.workspace,
        };
        let mut arm = Arm::new(&scene, limits);
        let home = cell.poses["home"];
        let home_pose = Pose::top_down(home.xyz, home.yaw_deg.to_radians()).isometry();
        let home_q = arm
            .solve_from_rest(&home_pose)
            .with_context(|| format!("the home pose {:?} of cell.yaml is not reachable", home.xyz))?;
        let dt = scene.model.opt().timestep;
        let n = scene.blocks.len();
        let mut sim = Self {
            data: MjData::new(scene.model.clone()),
            gripper: Gripper::new(cell.gripper.clone()),
            arm,
            home_q,
            renderers: Renderers::default(),
            steps: 0,
            dt,
            clear_steps: u32::MAX,
            rearm_steps: (REARM_S / dt).round() as u32,
            parked: vec![false; n],
            frame_seq: 0,
            mass_buf: Vec::new(),
            scene,
        };
        sim.reset(None)
            .map_err(|e| anyhow::anyhow!("initial reset: {e}"))?;
        Ok(sim)
    }

    /// Generalised positions of the whole scene (for benchmarks that render copies of it).
    pub fn qpos(&self) -> &[f64] {
        self.data.qpos()
    }

    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Physics steps since the simulator started (never reset).
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Simulated time since the simulator started, s (never reset).
    pub fn time(&self) -> f64 {
        self.steps as f64 * self.dt
    }

    pub fn stamp_ns(&self) -> u64 {
        (self.time() * 1e9).round() as u64
    }

    /// Arm at home, gripper open, blocks in the scene's layout or scattered by `seed`.
    pub fn reset(&mut self, seed: Option<u64>) -> Result<(), ErrorReply> {
        self.data.reset();
        let s = &self.scene;
        let width = s.cell.gripper.max_width;
        {
            let qpos = self.data.qpos_mut();
            for (i, &a) in s.arm_qpos.iter().enumerate() {
                qpos[a] = self.home_q[i];
            }
            for &a in &s.finger_qpos {
                qpos[a] = width / 2.0;
            }
        }
        self.parked.iter_mut().for_each(|p| *p = false);
        if let Some(seed) = seed {
            let area = s
                .cell
                .sim
                .as_ref()
                .map(|c| c.layout_area)
                .expect("a simulated cell");
            let radii: Vec<f64> = s.blocks.iter().map(|b| b.radius).collect();
            let spots = layout::scatter(seed, &area, &radii, 0.01).ok_or_else(|| {
                ErrorReply::new(ErrorCode::Internal, "the blocks do not fit in sim.layout_area")
            })?;
            for (i, (x, y, yaw)) in spots.into_iter().enumerate() {
                self.put_block(i, [x, y], yaw);
            }
        }
        self.arm.reset(self.home_q);
        self.gripper.reset(width);
        self.clear_steps = u32::MAX;
        self.hold_ctrl();
        self.data.forward();
        Ok(())
    }

    fn hold_ctrl(&mut self) {
        let s = &self.scene;
        let ctrl = self.data.ctrl_mut();
        for (i, &a) in s.arm_act.iter().enumerate() {
            ctrl[a] = self.home_q[i];
        }
        ctrl[s.gripper_act] = 0.0;
    }

    /// Drops block `i` at rest on the table at `xy`, turned `yaw` about the vertical.
    fn put_block(&mut self, i: usize, xy: [f64; 2], yaw: f64) {
        let b = &self.scene.blocks[i];
        let z = self.scene.cell.table.height + b.half_height + 0.0005;
        let q = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw).into_inner();
        let (qa, da) = (b.qpos, b.dof);
        self.data.qpos_mut()[qa..qa + 7].copy_from_slice(&[xy[0], xy[1], z, q.w, q.i, q.j, q.k]);
        self.data.qvel_mut()[da..da + 6].fill(0.0);
        self.parked[i] = false;
    }

    fn park_block(&mut self, i: usize) {
        let b = &self.scene.blocks[i];
        let (x, y0, floor) = PARK;
        let y = y0 + 0.11 * i as f64;
        let (qa, da) = (b.qpos, b.dof);
        self.data.qpos_mut()[qa..qa + 7].copy_from_slice(&[
            x,
            y,
            floor + b.half_height + 0.0005,
            1.0,
            0.0,
            0.0,
            0.0,
        ]);
        self.data.qvel_mut()[da..da + 6].fill(0.0);
        self.parked[i] = true;
    }

    pub fn set_objects(&mut self, objects: &[Placement]) -> Result<(), ErrorReply> {
        // Check everything first: a request with one bad entry changes nothing.
        let mut plan = Vec::new();
        for p in objects {
            let i = self.scene.block(&p.name).ok_or_else(|| {
                let known: Vec<&str> = self.scene.blocks.iter().map(|b| b.name.as_str()).collect();
                ErrorReply::new(
                    ErrorCode::UnknownObject,
                    format!("no block {:?}; blocks: {}", p.name, known.join(", ")),
                )
            })?;
            match (p.parked, p.xy) {
                (true, _) => plan.push((i, None)),
                (false, Some(xy)) => {
                    if !(xy.iter().all(|v| v.is_finite()) && p.yaw_deg.is_finite()) {
                        return Err(ErrorReply::new(
                            ErrorCode::BadRequest,
                            format!("{}: xy and yaw must be numbers", p.name),
                        ));
                    }
                    let area = self.scene.cell.workspace;
                    if !(area.x[0]..=area.x[1]).contains(&xy[0]) || !(area.y[0]..=area.y[1]).contains(&xy[1])
                    {
                        return Err(ErrorReply::new(
                            ErrorCode::OutOfWorkspace,
                            format!(
                                "{}: {xy:?} is outside the workspace x {:?} y {:?}",
                                p.name, area.x, area.y
                            ),
                        ));
                    }
                    plan.push((i, Some((xy, p.yaw_deg.to_radians()))));
                }
                (false, None) => {
                    return Err(ErrorReply::new(
                        ErrorCode::BadRequest,
                        format!("{}: give `xy` or `parked: true`", p.name),
                    ));
                }
            }
        }
        for (i, spot) in plan {
            match spot {
                Some((xy, yaw)) => self.put_block(i, xy, yaw),
                None => self.park_block(i),
            }
        }
        self.data.forward();
        Ok(())
    }

    // ---- commands ----

    pub fn twist(&mut self, t: &Twist) -> Result<(), ErrorReply> {
        let now = self.time();
        self.arm.twist(t, now)
    }

    pub fn start_move(&mut self, req: &MoveRequest) -> Result<(), ErrorReply> {
        let now = self.time();
        self.arm.start_move(req, now)
    }

    /// Decelerate to a stop (a bad twist, or a move given up).
    pub fn stop(&mut self) {
        self.arm.stop();
    }

    pub fn arm_busy(&self) -> bool {
        self.arm.is_moving()
    }

    pub fn start_gripper(&mut self, req: &GripperRequest) -> Result<(), ErrorReply> {
        let now = self.time();
        let width = self.gripper_width();
        self.gripper.start(req, width, now)
    }

    pub fn gripper_busy(&self) -> bool {
        self.gripper.busy()
    }

    pub fn recover(&mut self) {
        let q = self.arm_q();
        self.arm.recover(q);
        // Re-arm the contact check only once the robot is clear of the table.
        self.clear_steps = 0;
    }

    // ---- stepping ----

    fn arm_q(&self) -> Joints {
        let qpos = self.data.qpos();
        Joints::from_fn(|i, _| qpos[self.scene.arm_qpos[i]])
    }

    fn arm_dq(&self) -> Joints {
        let qvel = self.data.qvel();
        Joints::from_fn(|i, _| qvel[self.scene.arm_dof[i]])
    }

    /// The arm's 7x7 block of the joint-space inertia matrix (from the last step).
    fn arm_mass(&mut self) -> JointMatrix {
        let nv = self.scene.model.ffi().nv as usize;
        self.mass_buf.resize(nv * nv, 0.0);
        self.data
            .full_m(&mut self.mass_buf)
            .expect("buffer sized nv x nv");
        let d = self.scene.arm_dof;
        JointMatrix::from_fn(|r, c| self.mass_buf[d[r] * nv + d[c]])
    }

    pub fn gripper_width(&self) -> f64 {
        // The fingers' contacts let them pass each other by a hair (-3.8e-12 m closed on
        // nothing): a width is never below 0.
        let width: f64 = self.scene.finger_qpos.iter().map(|&a| self.data.qpos()[a]).sum();
        width.max(0.0)
    }

    fn tcp(&self) -> Isometry3<f64> {
        let s = self.scene.tcp_site;
        frame(&self.data.site_xpos()[s], &self.data.site_xmat()[s])
    }

    /// One physics step with both controllers.
    pub fn step(&mut self, events: &mut Vec<SimEvent>) {
        let now = self.time();
        let tcp = self.tcp();
        let mass = self.arm_mass();
        let mut arm_events = Vec::new();
        let ctrl = self.arm.step(now, self.dt, &tcp, &mass, &mut arm_events);
        events.extend(arm_events.into_iter().map(SimEvent::Arm));
        let width = self.gripper_width();
        let speed: f64 = self.scene.finger_dof.iter().map(|&d| self.data.qvel()[d]).sum();
        let (force, outcome) = self.gripper.step(now, self.dt, width, speed);
        events.extend(outcome.map(SimEvent::Gripper));
        {
            let s = &self.scene;
            let c = self.data.ctrl_mut();
            for (i, &a) in s.arm_act.iter().enumerate() {
                c[a] = ctrl[i];
            }
            c[s.gripper_act] = force;
        }
        self.data.step();
        self.steps += 1;
        self.check_contacts(events);
    }

    fn check_contacts(&mut self, events: &mut Vec<SimEvent>) {
        let s = &self.scene;
        let touching = self.data.contact().iter().find_map(|c| {
            let (a, b) = (c.geom1 as usize, c.geom2 as usize);
            let hit = |r: usize, t: usize| s.robot_geoms[r] && s.table_geoms.contains(&t);
            (hit(a, b) || hit(b, a)).then(|| {
                let robot = if s.robot_geoms[a] { a } else { b };
                let body = s.model.geom_bodyid()[robot] as usize;
                s.model
                    .id_to_name(MjtObjBase::mjOBJ_BODY, body)
                    .unwrap_or("robot")
                    .to_string()
            })
        });
        match touching {
            Some(body) if self.clear_steps >= self.rearm_steps => {
                self.clear_steps = 0;
                let q = self.arm_q();
                let reason = format!("{body} touched the table");
                self.arm.fault(reason.clone(), q);
                events.push(SimEvent::Contact(reason));
            }
            None => self.clear_steps = self.clear_steps.saturating_add(1),
            Some(_) => self.clear_steps = 0,
        }
    }

    // ---- what the cell publishes ----

    pub fn state(&self, clock: ClockMode) -> State {
        let q = self.arm_q();
        let dq = self.arm_dq();
        State {
            v: VERSION,
            stamp_ns: self.stamp_ns(),
            q: q.into(),
            dq: dq.into(),
            ee_pose: Pose::from_isometry(&self.tcp()),
            gripper_width: self.gripper_width(),
            holding: self.gripper.holding(),
            mode: self.arm.mode(),
            fault: self.arm.fault_reason().map(str::to_string),
            clock,
        }
    }

    fn camera_pose(&self) -> Isometry3<f64> {
        let c = self.scene.wrist_cam;
        frame(&self.data.cam_xpos()[c], &self.data.cam_xmat()[c])
    }

    /// The wrist frame: RGB8 bytes and their attachment.
    pub fn wrist_frame(&mut self) -> anyhow::Result<(Vec<u8>, FrameMeta)> {
        let k = self.scene.cell.camera.clone();
        let rgb = self.renderers.render(
            &self.scene.model,
            &mut self.data,
            self.scene.wrist_cam,
            k.width,
            k.height,
        )?;
        self.frame_seq += 1;
        let meta = FrameMeta {
            v: VERSION,
            seq: self.frame_seq,
            stamp_ns: self.stamp_ns(),
            width: k.width,
            height: k.height,
            encoding: "rgb8".into(),
            ee_pose: Pose::from_isometry(&self.tcp()),
        };
        Ok((rgb, meta))
    }

    /// Any named camera of the scene as a PNG.
    pub fn render_png(&mut self, camera: &str, width: u32, height: u32) -> Result<Vec<u8>, ErrorReply> {
        let m = &self.scene.model;
        let cam = m.name_to_id(MjtObjBase::mjOBJ_CAMERA, camera).ok_or_else(|| {
            let names: Vec<&str> = (0..m.ffi().ncam as usize)
                .filter_map(|c| m.id_to_name(MjtObjBase::mjOBJ_CAMERA, c))
                .collect();
            ErrorReply::new(
                ErrorCode::BadRequest,
                format!("no camera {camera:?}; cameras: {}", names.join(", ")),
            )
        })?;
        let g = &m.vis().global;
        if width == 0 || height == 0 || width as i32 > g.offwidth || height as i32 > g.offheight {
            return Err(ErrorReply::new(
                ErrorCode::BadRequest,
                format!(
                    "size {width}x{height} must be positive and at most {}x{}",
                    g.offwidth, g.offheight
                ),
            ));
        }
        let internal = |e: anyhow::Error| ErrorReply::new(ErrorCode::Internal, format!("{e:#}"));
        let rgb = self
            .renderers
            .render(&self.scene.model, &mut self.data, cam, width, height)
            .map_err(internal)?;
        camera::encode_png(&rgb, width, height).map_err(internal)
    }

    pub fn truth(&self) -> Truth {
        let cam = self.camera_pose();
        let k = &self.scene.cell.camera;
        let fingers = self.scene.finger_geoms;
        let objects = self
            .scene
            .blocks
            .iter()
            .enumerate()
            .map(|(i, b)| {
                let pose = frame(&self.data.xpos()[b.body], &self.data.xmat()[b.body]);
                let up = pose.rotation * Vector3::z();
                let top = pose.translation.vector + Vector3::z() * b.half_height * up.z.abs().max(0.0);
                let (pixel, depth) = camera::project(&cam, k, &Point3::from(top));
                let ahead = top + pose.rotation * Vector3::x() * 0.02;
                let (p2, _) = camera::project(&cam, k, &Point3::from(ahead));
                let image_yaw = (-(p2[1] - pixel[1])).atan2(p2[0] - pixel[0]).to_degrees();
                let x_axis = pose.rotation * Vector3::x();
                let bottom = pose.translation.z - b.half_height;
                let touches = |finger: usize| {
                    self.data.contact().iter().any(|c| {
                        let (g1, g2) = (c.geom1 as usize, c.geom2 as usize);
                        (g1 == finger && b.geoms.contains(&g2)) || (g2 == finger && b.geoms.contains(&g1))
                    })
                };
                ObjectTruth {
                    id: b.id.clone(),
                    name: b.name.clone(),
                    pose: Pose::from_isometry(&pose),
                    top_z: top.z - self.scene.cell.table.height,
                    yaw_deg: x_axis.y.atan2(x_axis.x).to_degrees(),
                    parked: self.parked[i],
                    grasped: bottom > self.scene.cell.table.height + 0.005
                        && touches(fingers[0])
                        && touches(fingers[1]),
                    image: ImageTruth {
                        pixel,
                        depth,
                        yaw_deg: image_yaw,
                        in_view: camera::in_view(k, pixel, depth),
                    },
                }
            })
            .collect();
        Truth {
            v: VERSION,
            stamp_ns: self.stamp_ns(),
            tcp_pose: Pose::from_isometry(&self.tcp()),
            camera_pose: Pose::from_isometry(&cam),
            objects,
        }
    }
}
