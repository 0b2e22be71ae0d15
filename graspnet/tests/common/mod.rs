//! The demonstration fixtures: the ten blocks taught in the simulated cell (cargo xtask fixtures).
#![allow(dead_code)]

use graspnet::demo::{Demo, load_all};
use std::path::PathBuf;

pub fn fixtures() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/demos")
}

pub fn demos() -> Vec<Demo> {
    load_all(&fixtures()).expect("the fixture demonstrations load")
}

/// The demonstration of `name` and all the others.
pub fn split(name: &str) -> (Demo, Vec<Demo>) {
    let (mut target, others): (Vec<Demo>, Vec<Demo>) = demos().into_iter().partition(|d| d.name() == name);
    (target.pop().expect("fixture exists"), others)
}

pub fn no_stop() -> std::sync::atomic::AtomicBool {
    std::sync::atomic::AtomicBool::new(false)
}
