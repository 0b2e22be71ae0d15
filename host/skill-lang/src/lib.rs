//! The cell host's two languages, checked before anything moves (docs/skills.md):
//!
//! - a **skill** (`skills/*.yaml`): a named, documented, parameterised list of steps, each
//!   calling a primitive of the host or another skill, with `${param}`, `${bound.field}` and
//!   `${cell.*}` in its arguments;
//! - a **program** (task file): the cell, the workspace folder, the skills folders, the calls.
//!
//! [`load::check_program`] parses a program, its cell and its skills (with positions, from
//! marked-yaml), resolves every call, type-checks every argument and reference, and reports
//! every problem with file, line, column and a hint (did-you-mean).
//!
//! - [`diag`]: positions and hints; [`syntax`]: fields and steps
//! - [`types`]: value types and literals; [`primitives`]: the host's primitives
//! - [`skill`], [`program`]: the two file kinds; [`check`]: resolution and types; [`load`]: files
//! - [`artifacts`]: demonstrations and models a step needs, on disk or made by an earlier step

pub mod artifacts;
pub mod check;
pub mod diag;
pub mod load;
pub mod primitives;
pub mod program;
pub mod ranges;
pub mod skill;
pub mod syntax;
pub mod types;
