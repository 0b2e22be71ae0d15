//! The value types of parameters and results, and how a YAML value is checked against one.

use crate::diag::{Report, unknown_hint};
use marked_yaml::Node;

#[derive(Debug, Clone, PartialEq)]
pub enum Type {
    String,
    Number,
    Integer,
    Bool,
    /// A named pose of the cell (`home`), or `{xyz: [x, y, z], yaw_deg: a}`.
    Pose,
    /// A block of the cell, by name or id.
    Object,
    /// One of the listed words.
    Enum(Vec<String>),
    /// The name of an installed plugin (docs/plugins.md).
    Plugin,
    /// A primitive's result: named fields, reached as `${bound.field}`.
    Record(Vec<(String, Type)>),
}

/// The type names a skill's parameter may have.
pub const TYPE_NAMES: [&str; 8] = [
    "string", "number", "integer", "bool", "pose", "object", "enum", "plugin",
];

impl Type {
    pub fn from_name(name: &str, values: Vec<String>) -> Option<Type> {
        Some(match name {
            "string" => Type::String,
            "number" => Type::Number,
            "integer" => Type::Integer,
            "bool" => Type::Bool,
            "pose" => Type::Pose,
            "object" => Type::Object,
            "enum" => Type::Enum(values),
            "plugin" => Type::Plugin,
            _ => return None,
        })
    }

    pub fn name(&self) -> String {
        match self {
            Type::String => "string".into(),
            Type::Number => "number".into(),
            Type::Integer => "integer".into(),
            Type::Bool => "bool".into(),
            Type::Pose => "pose".into(),
            Type::Object => "object".into(),
            Type::Enum(v) => format!("one of [{}]", v.join(", ")),
            Type::Plugin => "a plugin's name".into(),
            Type::Record(_) => "a step's result".into(),
        }
    }

    /// Whether a value of this type may go where `want` is expected.
    pub fn fits(&self, want: &Type) -> bool {
        match (self, want) {
            (a, b) if a == b => true,
            (Type::Integer, Type::Number) => true,
            (Type::Object | Type::Enum(_) | Type::Plugin, Type::String) => true,
            (Type::Enum(have), Type::Enum(allowed)) => have.iter().all(|v| allowed.contains(v)),
            _ => false,
        }
    }
}

/// What literal names mean in this cell (unknown when the cell could not be read: then
/// object and pose names are not checked, rather than all reported).
#[derive(Debug, Clone, Default)]
pub struct CellNames {
    pub known: bool,
    pub objects: Vec<String>,
    pub poses: Vec<String>,
    /// The box the tool stays in: a pose written as numbers must lie inside it.
    pub workspace: Option<cell_config::Workspace>,
}

impl CellNames {
    pub fn of(cell: &cell_config::CellConfig) -> Self {
        Self {
            known: true,
            objects: cell
                .blocks
                .iter()
                .flat_map(|b| [b.name.clone(), b.id.clone()])
                .collect(),
            poses: cell.poses.keys().cloned().collect(),
            workspace: Some(cell.workspace),
        }
    }
}

/// Checks a literal (no `${...}`) against `want`, reporting what is wrong where it is.
pub fn check_literal(node: &Node, want: &Type, names: &CellNames, report: &mut Report) {
    let scalar = node.as_scalar();
    let text = scalar.map(|s| s.as_str());
    let bad = |report: &mut Report, hint: Option<String>| {
        let found = match node {
            Node::Scalar(s) => format!("`{}`", s.as_str()),
            Node::Mapping(_) => "a mapping".into(),
            Node::Sequence(_) => "a list".into(),
        };
        report.at(
            node.span(),
            format!("expected {}, found {found}", want.name()),
            hint,
        );
    };
    match want {
        Type::String => {
            if scalar.is_none() {
                bad(report, None);
            }
        }
        Type::Number => {
            if !text
                .and_then(|t| t.parse::<f64>().ok())
                .is_some_and(f64::is_finite)
            {
                bad(report, None);
            }
        }
        Type::Integer => {
            if text.and_then(|t| t.parse::<i64>().ok()).is_none() {
                bad(report, None);
            }
        }
        Type::Bool => {
            if scalar.and_then(|s| s.as_bool()).is_none() {
                bad(report, Some("write true or false".into()));
            }
        }
        Type::Object | Type::Pose if !names.known => {}
        Type::Object => match text {
            Some(t) if names.objects.iter().any(|o| o == t) => {}
            Some(t) => {
                let hint = unknown_hint(t, names.objects.iter().map(String::as_str));
                report.at(node.span(), format!("the cell has no object `{t}`"), hint);
            }
            None => bad(report, None),
        },
        Type::Enum(values) => match text {
            Some(t) if values.iter().any(|v| v == t) => {}
            Some(_) => bad(
                report,
                unknown_hint(text.unwrap(), values.iter().map(String::as_str)),
            ),
            None => bad(report, None),
        },
        // Whether it is installed is the plugin folder's to say (crate::artifacts), at the
        // program's step: a skill's default names a plugin the controller may lack.
        Type::Plugin => {
            if !text.is_some_and(plugin_folder::valid_name) {
                bad(
                    report,
                    Some("a plugin's name: lowercase letters, digits and dashes".into()),
                );
            }
        }
        Type::Pose => check_pose(node, names, report),
        Type::Record(_) => bad(report, Some("a result can only be passed as ${name}".into())),
    }
}

fn check_pose(node: &Node, names: &CellNames, report: &mut Report) {
    match node {
        Node::Scalar(s) => {
            let t = s.as_str();
            if !names.poses.iter().any(|p| p == t) {
                let hint = unknown_hint(t, names.poses.iter().map(String::as_str))
                    .or(Some("or write {xyz: [x, y, z], yaw_deg: a}".into()));
                report.at(node.span(), format!("the cell has no named pose `{t}`"), hint);
            }
        }
        Node::Mapping(m) => {
            for (k, _) in m.iter() {
                if !["xyz", "yaw_deg"].contains(&k.as_str()) {
                    let hint = unknown_hint(k.as_str(), ["xyz", "yaw_deg"]);
                    report.at(k.span(), format!("a pose has no field `{}`", k.as_str()), hint);
                }
            }
            let numbers = |n: &Node| {
                n.as_sequence().map(|s| {
                    s.iter().all(|v| {
                        v.as_scalar()
                            .and_then(|v| v.as_str().parse::<f64>().ok())
                            .is_some_and(f64::is_finite)
                    }) && s.len() == 3
                })
            };
            match m.get_node("xyz") {
                Some(xyz) if numbers(xyz) == Some(true) => {
                    let v: Vec<f64> = xyz
                        .as_sequence()
                        .into_iter()
                        .flat_map(|s| s.iter())
                        .filter_map(|n| n.as_scalar()?.as_str().parse().ok())
                        .collect();
                    if let Some(w) = &names.workspace
                        && !w.contains([v[0], v[1], v[2]])
                    {
                        report.at(
                            xyz.span(),
                            format!(
                                "[{}, {}, {}] is outside the cell's workspace: x {} to {}, y {} to {}, z {} to {} m",
                                short(v[0]),
                                short(v[1]),
                                short(v[2]),
                                short(w.x[0]),
                                short(w.x[1]),
                                short(w.y[0]),
                                short(w.y[1]),
                                short(w.z[0]),
                                short(w.z[1])
                            ),
                            None,
                        );
                    }
                }
                Some(xyz) => report.at(xyz.span(), "xyz must be three numbers, metres", None),
                None => report.at(node.span(), "a pose needs xyz: [x, y, z]", None),
            }
            if let Some(a) = m.get_node("yaw_deg") {
                check_literal(a, &Type::Number, names, report);
            }
        }
        Node::Sequence(_) => report.at(
            node.span(),
            "expected a pose",
            Some("a named pose of the cell, or {xyz: [x, y, z], yaw_deg: a}".into()),
        ),
    }
}

/// The values a number may take, both ends included, either one open; with its unit for the
/// messages (metres, seconds...).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Range {
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub unit: String,
}

impl Range {
    pub fn new(min: f64, max: f64, unit: &str) -> Self {
        Self {
            min: Some(min),
            max: Some(max),
            unit: unit.into(),
        }
    }

    pub fn at_least(min: f64, unit: &str) -> Self {
        Self {
            min: Some(min),
            max: None,
            unit: unit.into(),
        }
    }

    pub fn contains(&self, v: f64) -> bool {
        self.min.is_none_or(|m| v >= m) && self.max.is_none_or(|m| v <= m)
    }

    /// "0.001 to 0.25 m/s", "at least 0", "at most 9 s".
    pub fn describe(&self) -> String {
        let unit = if self.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", self.unit)
        };
        match (self.min, self.max) {
            (Some(a), Some(b)) => format!("{} to {}{unit}", short(a), short(b)),
            (Some(a), None) => format!("at least {}{unit}", short(a)),
            (None, Some(b)) => format!("at most {}{unit}", short(b)),
            (None, None) => "any number".into(),
        }
    }
}

/// A bound as a person writes it: 0.646, not 0.6459999999999999.
pub fn short(v: f64) -> String {
    let s = format!("{v:.6}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}
