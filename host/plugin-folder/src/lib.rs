//! The controller's plugin folder (docs/plugins.md): what is installed, under which name,
//! built against which world, needing what, taking which settings.

mod error;
mod folder;
mod manifest;

pub use error::{FolderError, ManifestError};
pub use folder::{Folder, Install, Installed, MANIFEST};
pub use manifest::{Manifest, Needs, WORLDS, valid_name};
