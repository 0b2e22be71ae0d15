//! `cellhost eval`: measuring what the cell promises, against the simulator's ground truth.
//!
//! - [`scenes`]: held-out scenes: a taught block moved and turned, other blocks around it
//!   (its look-alike first), seen from the demonstration's hover pose; PNG + `scenes.yaml`
//! - [`detect`]: a vision plugin's first answer on each scene (whole frame, every rotation):
//!   does it point at the block and pick its rotation
//! - [`episodes`]: grasp-success episodes: shuffle, `cellhost run` a pick, judge by the truth;
//!   JSON lines (resumable) and a markdown summary with confidence intervals ([`stats`])
//! - [`report`]: the evaluation's compact raw record, and every figure recomputed from it
//! - [`split`]: the layouts for developing and the layouts for reporting, never shared

pub mod cli;
pub mod detect;
pub mod episodes;
pub mod report;
pub mod scenes;
pub mod split;
pub mod stats;

/// For an `f64` that may be NaN (a run refused before it started has no wall time): JSON has
/// no NaN, serde_json writes it as `null`, and this reads `null` back as NaN.
pub fn null_is_nan<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    use serde::Deserialize;
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}
