//! graspnet: not written yet.
//!
//! Issue 3 builds it: sample generation from one 640x480 demonstration frame, the GraspNet CNN
//! on burn, single / multi / Reptile training, ONNX export checked against tract, and the
//! paper's evaluation protocol. This crate is an empty placeholder until then.
