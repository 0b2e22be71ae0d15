//! graspnet: a small CNN trained from ONE demonstration frame (Van Molle et al. 2018).
//!
//! - [`demo`]: demonstrations on disk (`demo.yaml` + `frame.png`)
//! - [`frame`]: frames and rotated crops; [`relight`]: the frame with its light turned;
//!   [`sampler`]: the training and test samples; [`hard`]: hard negatives mined while training;
//!   [`sheet`]: a contact sheet of them
//! - [`seen`]: where a frame shows table, objects, the target's colour
//! - [`outline`]: whether what lies under the camera has the taught object's outline and colour
//! - [`symmetry`]: rotations under which the object looks the same
//! - [`model`]: the network (burn); [`step`]: its training step on the CPU, by hand, from
//!   graspnet-net's [`hand_net`] and [`hand_conv`]; [`train`], [`reptile`]: the recipes
//! - [`isa`]: which instruction set the hand-written kernels run on (`GRASPNET_KERNELS`)
//! - [`export`]: ONNX with metadata, checked against tract; [`card`]: the model card
//! - [`eval`]: the paper's evaluation protocol; [`plot`]: curves and activation overlays
//! - [`verify`]: after training, the model read as the servo reads it on the cell's frames
//! - [`scene`]: held-out scenes rendered by the simulator, with ground truth

pub mod atomic;
pub mod bilinear;
pub mod demo;
pub mod frame;
pub mod hard;
pub mod likeness;
pub mod model;
pub mod outline;
pub mod parallax;
pub mod recipe;
pub mod relight;
pub mod reptile;
pub mod sampler;
pub mod scene;
pub mod seen;
pub mod segment;
pub mod sheet;
pub mod step;
pub mod symmetry;
pub mod train;
pub mod verify;

// The network by hand and its kernels live in graspnet-net (what a host's sandbox links);
// here they are graspnet's modules as before.
pub use graspnet_net::{VERSION, conv_kernels, hand_conv, hand_net, isa};
pub mod bench;
pub mod card;
pub mod eval;
pub mod export;
pub mod map;
pub mod pipeline;
pub mod plot;
pub mod progress;
