//! The recording's topics: what each carries and in which schema (docs/recordings.md).

/// The JSON topics. Each message is one JSON object; its schema names the type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Topic {
    /// A servo phase begins: the plugin, its object, model and settings (what replay loads).
    Session,
    /// The plugin's answer to the frame recorded just before it on [`FRAME`].
    Answer,
    /// A command the host sent the cell: its key and the request as sent.
    Command,
    /// The robot's state as the cell published it.
    State,
    /// A step of the program ended: its name, start, duration and whether it passed.
    Step,
}

pub const FRAME: &str = "/wrist/image";
pub const MAP: &str = "/plugin/heatmap";
pub const PEAK: &str = "/plugin/peak";
pub const LOG: &str = "/log";
pub const TOOL: &str = "/tf";

impl Topic {
    pub const ALL: [Topic; 5] = [
        Topic::Session,
        Topic::Answer,
        Topic::Command,
        Topic::State,
        Topic::Step,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Topic::Session => "/plugin/session",
            Topic::Answer => "/plugin/answer",
            Topic::Command => "/cell/command",
            Topic::State => "/cell/state",
            Topic::Step => "/program/step",
        }
    }

    /// The schema's name, `cellhost.<Type>`.
    pub fn schema_name(self) -> &'static str {
        match self {
            Topic::Session => "cellhost.ServoSession",
            Topic::Answer => "cellhost.PluginAnswer",
            Topic::Command => "cellhost.CellCommand",
            Topic::State => "cellhost.RobotState",
            Topic::Step => "cellhost.StepEvent",
        }
    }

    /// Kept once the recording reached its size cap: what a reader needs to follow the run
    /// (the frames, maps, states and commands are what fill a file).
    pub fn kept_past_cap(self) -> bool {
        matches!(self, Topic::Session | Topic::Answer | Topic::Step)
    }

    pub fn of_name(name: &str) -> Option<Topic> {
        Topic::ALL.into_iter().find(|t| t.name() == name)
    }
}
