//! Where activation maps come from: tract inside the sandbox ([`crate::net::Net`]), or the
//! host's native inference (the component's `inference` import, in lib.rs). The search asks for
//! the maps of a step's windows all at once, so that either can run them together.

use crate::pixels::{Pixels, Window};

/// A window's map, row-major: cell (i, j) is centred on window pixel
/// (offset + stride * j, offset + stride * i).
pub struct Map {
    pub values: Vec<f32>,
    pub rows: usize,
    pub cols: usize,
    pub stride: f32,
    pub offset: f32,
}

pub trait Maps {
    /// The map of each of `windows` of the frame, in order.
    fn maps(&mut self, frame: &Pixels, windows: &[Window]) -> Result<Vec<Map>, String>;

    /// Makes ready what `maps` of such windows needs the first time, so that it is not paid
    /// on a step: by default, runs them once.
    fn warm(&mut self, frame: &Pixels, windows: &[Window]) -> Result<(), String> {
        self.maps(frame, windows).map(drop)
    }
}

/// Which of them a plugin uses (its config's `inference`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Inference {
    /// The host's, when it can run the model; else tract inside the sandbox.
    #[default]
    Auto,
    /// The host's, or configure fails.
    Host,
    /// tract inside the sandbox.
    Wasm,
}
