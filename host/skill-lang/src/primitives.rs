//! The host's native primitives, as the checker sees them: their parameters and results.
//! Skills compose these; what each does is in docs/skills.md.

use crate::types::{Range, Type};

#[derive(Debug, Clone, PartialEq)]
pub struct Param {
    pub name: String,
    pub ty: Type,
    /// The caller must give it.
    pub required: bool,
    pub default: Option<String>,
    pub doc: String,
    /// Where a number must lie: `cellhost check` refuses a value outside it before anything
    /// moves.
    pub range: Option<Range>,
}

impl Param {
    fn range(mut self, range: Range) -> Self {
        self.range = Some(range);
        self
    }
}

/// What a call resolves to: a primitive or a skill, with its parameters and result.
#[derive(Debug, Clone, PartialEq)]
pub struct Signature {
    pub name: String,
    pub doc: String,
    pub params: Vec<Param>,
    pub result: Option<Type>,
    /// Runs only against a simulated cell.
    pub sim_only: bool,
}

/// A parameter: required when it has no default.
fn p(name: &str, ty: Type, default: Option<&str>, doc: &str) -> Param {
    Param {
        name: name.into(),
        ty,
        required: default.is_none(),
        default: default.map(Into::into),
        doc: doc.into(),
        range: None,
    }
}

/// An optional parameter whose default the host works out (the cell's, the recipe's).
fn opt(name: &str, ty: Type, doc: &str) -> Param {
    Param {
        required: false,
        ..p(name, ty, None, doc)
    }
}

fn words(w: &[&str]) -> Type {
    Type::Enum(w.iter().map(|s| s.to_string()).collect())
}

fn record(fields: &[(&str, Type)]) -> Option<Type> {
    Some(Type::Record(
        fields.iter().map(|(n, t)| (n.to_string(), t.clone())).collect(),
    ))
}

fn sig(name: &str, doc: &str, params: Vec<Param>, result: Option<Type>) -> Signature {
    Signature {
        name: name.into(),
        doc: doc.into(),
        params,
        result,
        sim_only: false,
    }
}

/// Every primitive, its numbers' ranges from `cell` where the cell sets them (speed and
/// force limits, the workspace's height). A skill may not take a primitive's name (the
/// `train` skill calls `train_model`).
pub fn all(cell: Option<&cell_config::CellConfig>) -> Vec<Signature> {
    use Type::*;
    let up_to = |min: f64, max: Option<f64>, unit: &str| Range {
        min: Some(min),
        max,
        unit: unit.into(),
    };
    // The speed limit is the cell's; a move slower than 1 mm/s is a typo, not a motion.
    let speed = up_to(0.001, cell.map(|c| c.limits.linear_speed), "m/s");
    let force = up_to(1.0, cell.map(|c| c.gripper.max_force), "N");
    let tall = cell.map(|c| c.workspace.z[1] - c.workspace.z[0]);
    let offset = || Range::new(-1.0, 1.0, "m");
    let others = cell.map(|c| c.blocks.len().saturating_sub(1) as f64);
    let demo = || {
        record(&[
            ("dir", String),
            ("hover_pose", Pose),
            ("grasp_pose", Pose),
            ("grasp_height", Number),
            ("open_width", Number),
        ])
    };
    let mut v = vec![
        sig(
            "move_to",
            "Move the tool in a straight line to a pose and wait until it is there.",
            vec![
                p("pose", Pose, None, "a named pose of the cell or {xyz, yaw_deg}"),
                p("speed", Number, Some("0.1"), "m/s").range(speed.clone()),
            ],
            None,
        ),
        sig(
            "move_by",
            "Move the tool by an offset in the base frame and turn it about the vertical.",
            vec![
                p("dx", Number, Some("0"), "m").range(offset()),
                p("dy", Number, Some("0"), "m").range(offset()),
                p("dz", Number, Some("0"), "m").range(offset()),
                p(
                    "dyaw_deg",
                    Number,
                    Some("0"),
                    "degrees, counter-clockwise from above",
                )
                .range(Range::new(-360.0, 360.0, "degrees")),
                p("speed", Number, Some("0.05"), "m/s").range(speed),
            ],
            None,
        ),
        sig(
            "gripper",
            "Open or close the gripper; closing reports what it holds.",
            vec![
                p("action", words(&["open", "close"]), None, ""),
                opt("force", Number, "N, default the cell's").range(force),
                opt("width", Number, "m to open to, default fully").range(up_to(
                    0.0,
                    cell.map(|c| c.gripper.max_width),
                    "m",
                )),
            ],
            record(&[("width", Number), ("holding", Bool)]),
        ),
        sig(
            "capture",
            "Save the next wrist frame into the run's report.",
            vec![p("name", String, None, "file name, without .png")],
            record(&[("path", String)]),
        ),
        sig(
            "guide",
            "Bring the gripper to the grasp pose of an object: a person with the teach pendant (`cellhost jog`), or the simulator's scripted operator (ground truth; refused on a real cell).",
            vec![
                p("object", Object, None, ""),
                p("by", words(&["pendant", "sim_operator"]), Some("pendant"), ""),
            ],
            record(&[("grasp_pose", Pose)]),
        ),
        sig(
            "record_demo",
            "Write demos/<object>/ (frame + demo.yaml) from the grasp pose just guided to: rise to the hover height, capture one frame.",
            vec![
                p("object", Object, None, ""),
                p("grasp_pose", Pose, None, "where the gripper closed"),
            ],
            demo(),
        ),
        sig(
            "load_demo",
            "Read demos/<object>/ of the workspace.",
            vec![p("object", Object, None, "")],
            demo(),
        ),
        sig(
            "train_model",
            "Train GraspNet on the object's demonstration, export models/<object>.onnx and its card.",
            vec![
                p("object", Object, None, ""),
                p(
                    "recipe",
                    words(&["single", "multi", "reptile"]),
                    // Measured (issue 22): multi passed the check after training for every
                    // block and seed; Reptile's 200-iteration fine-tune was refused for the
                    // cross.
                    Some("multi"),
                    "",
                ),
                opt("iterations", Integer, "default the recipe's").range(Range::new(
                    1.0,
                    100_000.0,
                    "iterations",
                )),
                p("seed", Integer, Some("0"), "").range(Range::at_least(0.0, "")),
            ],
            record(&[("model", String), ("validation_accuracy", Number)]),
        ),
        sig(
            "servo",
            "The closed visual-servo loop through the vision plugin: turn and move over the object until aligned.",
            vec![
                p("object", Object, None, ""),
                p(
                    "plugin",
                    Plugin,
                    Some("vision-grasp"),
                    "an installed plugin (cellhost plugin list)",
                ),
                p("timeout_s", Number, Some("20"), "").range(Range::new(0.1, 600.0, "s")),
                p(
                    "config",
                    String,
                    Some(""),
                    "the plugin's settings, YAML, as its manifest's schema says (docs/plugins.md); empty: its defaults",
                ),
            ],
            record(&[("pose", Pose), ("steps", Integer)]),
        ),
        sig(
            "descend",
            "Move straight down to a height above the table (the demonstration's grasp height).",
            vec![p("height", Number, None, "m above the table").range(up_to(0.0, tall, "m"))],
            None,
        ),
        sig(
            "lift",
            "Move straight up.",
            vec![p("by", Number, Some("0.1"), "m").range(up_to(0.0, tall, "m"))],
            None,
        ),
        sig(
            "check_holding",
            "Fail unless the gripper holds something; with `object`, something as wide as the fingers closed on it when it was taught and of its colour (what fills the in-palm camera).",
            vec![opt("object", Object, "the object it should be")],
            record(&[("width", Number)]),
        ),
        sig(
            "centre_on",
            "After a servo: move the camera, at its height and turn, over where the object's outline says its taught grasp point lies (the network's map may peak on a part of a large block), a few times until within 3 px.",
            vec![p("object", Object, None, "")],
            record(&[("moves", Number)]),
        ),
        sig(
            "check_target",
            "Before a descent: fail unless what lies under the camera has the object's outline and colour, where its demonstration shows them (a servo aligned on a look-alike, or beside the object, grasps nothing).",
            vec![p("object", Object, None, "")],
            record(&[
                ("outline", Number),
                ("offset_px", Number),
                ("colour_distance", Number),
            ]),
        ),
        sig(
            "wait",
            "Wait.",
            vec![p("seconds", Number, None, "").range(Range::new(0.0, 3600.0, "s"))],
            None,
        ),
        sig(
            "log",
            "Write a line to the run's log.",
            vec![p("message", String, None, "")],
            None,
        ),
    ];
    let mut shuffle = sig(
        "sim_shuffle",
        "Move the object up to `offset_m` from where it was taught and turn it up to `turn_deg`, with others around it (simulator only).",
        vec![
            p("object", Object, None, ""),
            p("offset_m", Number, Some("0.08"), "").range(Range::new(0.0, 0.15, "m")),
            p("turn_deg", Number, Some("45"), "").range(Range::new(0.0, 180.0, "degrees")),
            p("others", Integer, Some("3"), "other blocks around it").range(up_to(0.0, others, "")),
            p("seed", Integer, Some("0"), "").range(Range::at_least(0.0, "")),
        ],
        None,
    );
    shuffle.sim_only = true;
    v.push(shuffle);
    v
}
