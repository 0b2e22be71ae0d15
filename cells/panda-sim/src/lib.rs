//! panda-sim: the MuJoCo Panda cell served over the zenoh cell protocol.
//!
//! - [`scene`]: the MJCF and its cell.yaml, cross-checked
//! - [`kinematics`]: the Panda's published DH kinematics (the reference the MJCF is tested on)
//! - [`fk`], [`ik`], [`arm`]: Cartesian control by differential IK on the MuJoCo Jacobian
//! - [`gripper`]: the force-limited parallel gripper
//! - [`camera`], [`layout`]: rendering, projection and seeded block layouts
//! - [`sim`]: the simulated cell without I/O; [`node`]: the zenoh node and its clocks

pub mod arm;
pub mod bench;
pub mod camera;
pub mod fk;
pub mod gripper;
pub mod ik;
pub mod kinematics;
pub mod layout;
pub mod node;
mod pacer;
pub mod scene;
pub mod sim;
