//! graspnet-net: GraspNet's network without a framework, what a host needs to run a trained
//! model and what the trainer's hand-written step is made of.
//!
//! - [`geometry`]: a crop's, a map cell's and a pixel's numbers
//! - [`onnx`]: the graph as data, its metadata, and a model's weights read back
//! - [`hand_net`]: the network forward (whole-frame maps, crops) and its step's layers;
//!   [`hand_conv`]: a convolution laid out by stride phases; [`conv_kernels`]: its inner loops
//! - [`isa`]: which instruction set the kernels run on (`GRASPNET_KERNELS`)
//!
//! burn, the sample generator, training, export and plots stay in graspnet: a host's sandbox
//! links this crate alone.

pub mod conv_kernels;
pub mod geometry;
pub mod hand_conv;
pub mod hand_net;
pub mod isa;
mod lanes;
pub mod onnx;

/// Goes into cache keys and model metadata: weights from another version are not reused.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
