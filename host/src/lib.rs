//! cellhost: runs YAML robot programs (teach, train, pick, place) against a cell, over the
//! cell protocol only (docs/architecture.md).
//!
//! - [`run`]: check, connect, run, stop the arm however it ends
//! - [`exec`]: steps, skills and their scopes; [`value`]: arguments and `${...}`
//! - [`prims`]: the native primitives (moves, gripper, teach, train, servo, simulator set-ups)
//! - [`pendant`]: the terminal teach pendant; [`report`]: the run's report folder
//! - [`ctx`]: what every primitive works with; [`schema`]: JSON Schemas for editors
//! - [`record`]: the run's MCAP recording fed from the cell's traffic; [`replay`]: a
//!   recording's frames shown to a plugin again
//! - [`serve`]: the operator's web page (`cellhost serve`); [`live`]: what a run shows it
//! - [`plugin_cli`]: `cellhost plugin new|check|install|list|remove`; [`plugin_new`]: the skeleton

pub mod ctx;
pub mod eval;
pub mod exec;
pub mod layout;
pub mod live;
pub mod pendant;
pub mod plugin_cli;
pub mod plugin_new;
pub mod prims;
pub mod record;
pub mod replay;
pub mod report;
pub mod run;
pub mod schema;
pub mod serve;
pub mod value;
