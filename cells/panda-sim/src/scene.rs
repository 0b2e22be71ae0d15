//! The MJCF scene of a cell, loaded and cross-checked against its cell.yaml, with the ids the
//! simulator needs resolved once.

use anyhow::{Context, bail, ensure};
use cell_config::CellConfig;
use mujoco_rs::prelude::*;
use nalgebra::{UnitQuaternion, Vector3};
use std::sync::Arc;

pub const ARM_JOINTS: [&str; 7] = [
    "joint1", "joint2", "joint3", "joint4", "joint5", "joint6", "joint7",
];
/// Bodies of the robot that must never touch the table (link0 is bolted to it).
const ROBOT_BODIES: [&str; 10] = [
    "link1",
    "link2",
    "link3",
    "link4",
    "link5",
    "link6",
    "link7",
    "hand",
    "left_finger",
    "right_finger",
];

/// One block of the scene, as the simulator sees it.
#[derive(Debug, Clone)]
pub struct BlockInfo {
    pub id: String,
    pub name: String,
    pub body: usize,
    pub qpos: usize,
    pub dof: usize,
    pub geoms: Vec<usize>,
    /// From the body origin down to the block's bottom when it lies as modelled, m.
    pub half_height: f64,
    /// Radius of the block's footprint around its origin, m (for non-overlapping layouts).
    pub radius: f64,
}

#[derive(Debug)]
pub struct Scene {
    pub model: Arc<MjModel>,
    pub cell: CellConfig,
    pub arm_qpos: [usize; 7],
    pub arm_dof: [usize; 7],
    pub arm_act: [usize; 7],
    pub joint_range: [[f64; 2]; 7],
    pub finger_qpos: [usize; 2],
    pub finger_dof: [usize; 2],
    pub gripper_act: usize,
    pub tcp_site: usize,
    pub wrist_cam: usize,
    pub robot_geoms: Vec<bool>,
    pub finger_geoms: [usize; 2],
    pub table_geoms: Vec<usize>,
    pub blocks: Vec<BlockInfo>,
}

fn id(model: &MjModel, kind: MjtObjBase, name: &str) -> anyhow::Result<usize> {
    model
        .name_to_id(kind, name)
        .with_context(|| format!("the scene has no {kind:?} named {name:?}"))
}

impl Scene {
    pub fn load(cell: &CellConfig) -> anyhow::Result<Self> {
        let sim = cell.sim.as_ref().with_context(|| {
            format!(
                "{}: no `sim` section: not a simulated cell",
                cell.source.display()
            )
        })?;
        let model = MjModel::from_xml(&sim.scene).map_err(|e| {
            anyhow::anyhow!(
                "{}: sim.scene: MuJoCo cannot load {}: {e}",
                cell.source.display(),
                sim.scene.display()
            )
        })?;
        let m = &model;
        type O = MjtObjBase;

        let mut arm_qpos = [0; 7];
        let mut arm_dof = [0; 7];
        let mut arm_act = [0; 7];
        let mut joint_range = [[0.0; 2]; 7];
        for (i, name) in ARM_JOINTS.iter().enumerate() {
            let j = id(m, O::mjOBJ_JOINT, name)?;
            arm_qpos[i] = m.jnt_qposadr()[j] as usize;
            arm_dof[i] = m.jnt_dofadr()[j] as usize;
            joint_range[i] = m.jnt_range()[j];
            arm_act[i] = id(m, O::mjOBJ_ACTUATOR, &format!("act{}", i + 1))?;
        }
        let fingers = [
            id(m, O::mjOBJ_JOINT, "finger_left")?,
            id(m, O::mjOBJ_JOINT, "finger_right")?,
        ];

        let camera = &cell.camera;
        let wrist_cam = id(m, O::mjOBJ_CAMERA, &camera.name)?;
        let fovy = m.cam_fovy()[wrist_cam];
        let fy = camera.height as f64 / 2.0 / (fovy.to_radians() / 2.0).tan();
        ensure!(
            (fy - camera.fy).abs() < 0.5 && (camera.fx - camera.fy).abs() < 0.5,
            "cell.yaml camera.fx/fy = {}/{} but the scene's camera {:?} (fovy {fovy} deg) has {fy:.2} px",
            camera.fx,
            camera.fy,
            camera.name
        );
        let global = &m.vis().global;
        ensure!(
            camera.width as i32 <= global.offwidth && camera.height as i32 <= global.offheight,
            "the scene's offscreen buffer ({}x{}) is smaller than the camera image {}x{}",
            global.offwidth,
            global.offheight,
            camera.width,
            camera.height
        );

        let robot_bodies: Vec<usize> = ROBOT_BODIES
            .iter()
            .map(|b| id(m, O::mjOBJ_BODY, b))
            .collect::<Result<_, _>>()?;
        let ngeom = m.ffi().ngeom as usize;
        let robot_geoms = (0..ngeom)
            .map(|g| robot_bodies.contains(&(m.geom_bodyid()[g] as usize)))
            .collect();
        let table_geoms = vec![id(m, O::mjOBJ_GEOM, "table_top")?, id(m, O::mjOBJ_GEOM, "floor")?];

        let mut blocks = Vec::new();
        for b in &cell.blocks {
            let body = id(m, O::mjOBJ_BODY, &b.id)
                .with_context(|| format!("cell.yaml lists block {:?} ({})", b.id, b.name))?;
            let jnt = m.body_jntadr()[body];
            ensure!(
                jnt >= 0 && m.jnt_type()[jnt as usize] == MjtJoint::mjJNT_FREE,
                "block {:?} needs a free joint in the scene",
                b.id
            );
            let geoms: Vec<usize> = (0..ngeom)
                .filter(|&g| m.geom_bodyid()[g] as usize == body)
                .collect();
            let (half_height, radius) = footprint(m, &geoms);
            blocks.push(BlockInfo {
                id: b.id.clone(),
                name: b.name.clone(),
                body,
                qpos: m.jnt_qposadr()[jnt as usize] as usize,
                dof: m.jnt_dofadr()[jnt as usize] as usize,
                geoms,
                half_height,
                radius,
            });
        }
        let nbody = m.ffi().nbody as usize;
        for body in 0..nbody {
            let name = m.id_to_name(O::mjOBJ_BODY, body).unwrap_or_default();
            if name.starts_with("block") && !blocks.iter().any(|b| b.body == body) {
                bail!("the scene has a body {name:?} that cell.yaml's block list lacks");
            }
        }

        Ok(Self {
            arm_qpos,
            arm_dof,
            arm_act,
            joint_range,
            finger_qpos: fingers.map(|j| m.jnt_qposadr()[j] as usize),
            finger_dof: fingers.map(|j| m.jnt_dofadr()[j] as usize),
            gripper_act: id(m, O::mjOBJ_ACTUATOR, "gripper")?,
            tcp_site: id(m, O::mjOBJ_SITE, "tcp")?,
            wrist_cam,
            robot_geoms,
            finger_geoms: [
                id(m, O::mjOBJ_GEOM, "left_pad")?,
                id(m, O::mjOBJ_GEOM, "right_pad")?,
            ],
            table_geoms,
            blocks,
            cell: cell.clone(),
            model: Arc::new(model),
        })
    }

    pub fn block(&self, id_or_name: &str) -> Option<usize> {
        self.blocks
            .iter()
            .position(|b| b.id == id_or_name || b.name == id_or_name)
    }
}

/// Half height and footprint radius of a body's geoms, from their bounding boxes (MuJoCo
/// re-centres and re-orients mesh geoms, so each box is turned into the body frame).
fn footprint(m: &MjModel, geoms: &[usize]) -> (f64, f64) {
    let (mut half_height, mut radius) = (0.0f64, 0.0f64);
    for &g in geoms {
        let [cx, cy, cz, sx, sy, sz] = m.geom_aabb()[g];
        let pos = Vector3::from(m.geom_pos()[g]);
        let [w, x, y, z] = m.geom_quat()[g];
        let rot = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z));
        for corner in 0..8 {
            let sign = |bit: usize| if corner >> bit & 1 == 1 { 1.0 } else { -1.0 };
            let local = Vector3::new(cx + sign(0) * sx, cy + sign(1) * sy, cz + sign(2) * sz);
            let p = pos + rot * local;
            half_height = half_height.max(p.z.abs());
            radius = radius.max(p.xy().norm());
        }
    }
    (half_height, radius)
}
