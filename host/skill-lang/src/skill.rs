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
use crate::types::{TYPE_NAMES, Type};
use marked_yaml::Node;
use marked_yaml::types::MarkedScalarNode;

#[derive(Debug, Clone)]
pub struct ParamDef {
    pub name: MarkedScalarNode,
    pub ty: Type,
    pub default: Option<Node>,
    pub doc: String,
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
    let map = fields(node, &what, &["type"], &["default", "doc", "values"], report)?;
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
    Some(ParamDef {
        name: name.clone(),
        ty,
        default: map.get_node("default").cloned(),
        doc: scalar(map, "doc", report)
            .map(|d| d.as_str().to_string())
            .unwrap_or_default(),
    })
}
