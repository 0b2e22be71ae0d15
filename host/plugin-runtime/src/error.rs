use std::time::Duration;

#[derive(Debug, thiserror::Error)]
pub enum PluginError {
    #[error("plugin {path}: cannot read: {source}")]
    Read { path: String, source: std::io::Error },
    #[error("plugin {path}: not a valid component: {message}")]
    Compile { path: String, message: String },
    #[error(
        "plugin {path}: implements none of the worlds this host runs ({}): {message}",
        crate::WORLDS.join(", ")
    )]
    WrongWorld { path: String, message: String },
    #[error("plugin {plugin}: {call} ran over its {budget:?} budget and was cut off")]
    OverBudget {
        plugin: String,
        call: &'static str,
        budget: Duration,
    },
    #[error("plugin {plugin}: {call} exceeded its memory limit of {limit} bytes")]
    OutOfMemory {
        plugin: String,
        call: &'static str,
        limit: usize,
    },
    #[error("plugin {plugin}: {call} trapped: {message}")]
    Trap {
        plugin: String,
        call: &'static str,
        message: String,
    },
    #[error("plugin {plugin}: {call} returned an invalid answer: {message}")]
    Garbage {
        plugin: String,
        call: &'static str,
        message: String,
    },
    #[error("plugin {plugin}: {call} failed: {message}")]
    Failed {
        plugin: String,
        call: &'static str,
        message: String,
    },
    #[error("plugin {plugin}: stopped after an earlier failure; load it again")]
    Spent { plugin: String },
}
