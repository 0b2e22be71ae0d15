//! Nothing to call: see Cargo.toml. A shared crate compiled with other features is a second
//! copy of it and of everything above it (regex under tracing-subscriber and zenoh, uuid under
//! burn), which made the suite recompile half the demo's build.
