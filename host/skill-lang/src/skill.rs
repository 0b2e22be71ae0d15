//! A skill file (skills/*.yaml): a named, documented, parameterised list of steps.
//!
//! ```yaml
//! skill: pick
//! doc: Pick a taught object wherever it lies.
//! params:
//!   object: {type: object, doc: the block to pick}
//!   timeout_s: {type: number, default: 20}
//! steps:
//!   - call: load_demo
//!     with: {object: "${object}"}
//!     bind: demo
//!   - call: move_to
//!     with: {pose: "${demo.hover_pose}"}
//! ```

use crate::diag::{Report, unknown_hint};
use crate::syntax::{Step, fields, is_name, scalar, steps};
use crate::types::{Range, TYPE_NAMES, Type};
use marked_yaml::Node;
use marked_yaml::types::MarkedScalarNode;

#[derive(Debug, Clone)]
pub struct ParamDef {
    pub name: MarkedScalarNode,
    pub ty: Type,
    pub default: Option<Node>,
    pub doc: String,
    /// `min`, `max` and `unit` of a number or integer.
    pub range: Option<Range>,
}

#[derive(Debug, Clone)]
pub struct SkillDef {
    pub name: MarkedScalarNode,
    pub doc: String,
    pub params: Vec<ParamDef>,
    pub steps: Vec<Step>,
}

pub fn parse(node: &Node, report: &mut Report) -> Option<SkillDef> {
    let map = fields(node, "a skill", &["skill", "doc", "steps"], &["params"], report)?;
    let name = scalar(map, "skill", report)?.clone();
    if !is_name(name.as_str()) {
        report.at(
            name.span(),
            format!("`{}` is not a name (letters, digits, _, -)", name.as_str()),
            None,
        );
    }
    let doc = scalar(map, "doc", report)
        .map(|d| d.as_str().to_string())
        .unwrap_or_default();
    let mut params = vec![];
    match map.get_node("params") {
        None => {}
        Some(Node::Mapping(ps)) => {
            for (k, v) in ps.iter() {
                if let Some(p) = param(k, v, report) {
                    params.push(p);
                }
            }
        }
        Some(other) => report.at(
            other.span(),
            "`params` must be a mapping of name: {type, ...}",
            None,
        ),
    }
    Some(SkillDef {
        name,
        doc,
        params,
        steps: steps(map, report),
    })
}

fn param(name: &MarkedScalarNode, node: &Node, report: &mut Report) -> Option<ParamDef> {
    if !is_name(name.as_str()) {
        report.at(name.span(), format!("`{}` is not a name", name.as_str()), None);
    }
    let what = format!("parameter `{}`", name.as_str());
    let map = fields(
        node,
        &what,
        &["type"],
        &["default", "doc", "values", "min", "max", "unit"],
        report,
    )?;
    let tname = scalar(map, "type", report)?;
    let values: Vec<String> = map
        .get_sequence("values")
        .map(|s| {
            s.iter()
                .filter_map(|v| v.as_scalar().map(|v| v.as_str().to_string()))
                .collect()
        })
        .unwrap_or_default();
    let Some(ty) = Type::from_name(tname.as_str(), values) else {
        let hint = unknown_hint(tname.as_str(), TYPE_NAMES);
        report.at(tname.span(), format!("no type `{}`", tname.as_str()), hint);
        return None;
    };
    if matches!(&ty, Type::Enum(v) if v.is_empty()) {
        report.at(map.span(), format!("{what}: an enum needs `values: [...]`"), None);
    }
    let bound = |key: &str, report: &mut Report| {
        let node = map.get_scalar(key)?;
        let v = node.as_str().parse::<f64>().ok().filter(|v| v.is_finite());
        if v.is_none() {
            report.at(node.span(), format!("{what}: `{key}` must be a number"), None);
        }
        v
    };
    let (min, max) = (bound("min", report), bound("max", report));
    let unit = map.get_scalar("unit").map(|u| u.as_str().to_string());
    let range = (min.is_some() || max.is_some() || unit.is_some()).then(|| Range {
        min,
        max,
        unit: unit.unwrap_or_default(),
    });
    if range.is_some() && !matches!(ty, Type::Number | Type::Integer) {
        report.at(
            map.span(),
            format!("{what}: `min`, `max` and `unit` are for a number or an integer"),
            None,
        );
    }
    if let (Some(a), Some(b)) = (min, max)
        && a > b
    {
        report.at(map.span(), format!("{what}: `min` {a} is above `max` {b}"), None);
    }
    Some(ParamDef {
        name: name.clone(),
        ty,
        range,
        default: map.get_node("default").cloned(),
        doc: scalar(map, "doc", report)
            .map(|d| d.as_str().to_string())
            .unwrap_or_default(),
    })
}
