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
    /// A primitive's result: named fields, reached as `${bound.field}`.
    Record(Vec<(String, Type)>),
}

/// The type names a skill's parameter may have.
pub const TYPE_NAMES: [&str; 7] = ["string", "number", "integer", "bool", "pose", "object", "enum"];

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
            Type::Record(_) => "a step's result".into(),
        }
    }

    /// Whether a value of this type may go where `want` is expected.
    pub fn fits(&self, want: &Type) -> bool {
        match (self, want) {
            (a, b) if a == b => true,
            (Type::Integer, Type::Number) => true,
            (Type::Object | Type::Enum(_), Type::String) => true,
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
                Some(xyz) if numbers(xyz) == Some(true) => {}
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
