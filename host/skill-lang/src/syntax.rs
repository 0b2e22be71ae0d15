//! Reading the YAML shape shared by skills and programs: mappings with known fields, and steps.

use crate::diag::{Report, unknown_hint};
use marked_yaml::types::{MarkedMappingNode, MarkedScalarNode};
use marked_yaml::{Node, Span};

/// One step: `call` a primitive or skill `with` arguments, optionally `bind` its result.
#[derive(Debug, Clone)]
pub struct Step {
    pub call: MarkedScalarNode,
    pub with: Vec<(MarkedScalarNode, Node)>,
    pub bind: Option<MarkedScalarNode>,
    pub span: Span,
}

/// The mapping at `node`, reporting unknown fields (with a did-you-mean) and missing required
/// ones; `what` names the thing for messages.
pub fn fields<'n>(
    node: &'n Node,
    what: &str,
    required: &[&str],
    optional: &[&str],
    report: &mut Report,
) -> Option<&'n MarkedMappingNode> {
    let Some(map) = node.as_mapping() else {
        report.at(node.span(), format!("{what} must be a mapping"), None);
        return None;
    };
    let known = || required.iter().chain(optional).copied();
    for (k, _) in map.iter() {
        if !known().any(|f| f == k.as_str()) {
            let hint = unknown_hint(k.as_str(), known());
            report.at(k.span(), format!("{what} has no field `{}`", k.as_str()), hint);
        }
    }
    // A mapping's own span starts oddly (after its first key); its first key is where a
    // reader looks.
    let at = *map.iter().next().map_or(map.span(), |(k, _)| k.span());
    for r in required {
        if map.get_node(r).is_none() {
            report.at(&at, format!("{what} needs `{r}`"), None);
        }
    }
    Some(map)
}

/// A scalar field's node, reporting one that is not a scalar.
pub fn scalar<'n>(
    map: &'n MarkedMappingNode,
    key: &str,
    report: &mut Report,
) -> Option<&'n MarkedScalarNode> {
    let node = map.get_node(key)?;
    let s = node.as_scalar();
    if s.is_none() {
        report.at(node.span(), format!("`{key}` must be a single value"), None);
    }
    s
}

/// `steps:` of a skill or program.
pub fn steps(map: &MarkedMappingNode, report: &mut Report) -> Vec<Step> {
    let Some(node) = map.get_node("steps") else {
        return vec![];
    };
    let Some(seq) = node.as_sequence() else {
        report.at(node.span(), "`steps` must be a list", None);
        return vec![];
    };
    if seq.is_empty() {
        report.at(node.span(), "`steps` is empty", None);
    }
    seq.iter().filter_map(|s| step(s, report)).collect()
}

fn step(node: &Node, report: &mut Report) -> Option<Step> {
    let map = fields(node, "a step", &["call"], &["with", "bind", "doc"], report)?;
    let call = scalar(map, "call", report)?.clone();
    let with = match map.get_node("with") {
        None => vec![],
        Some(Node::Mapping(w)) => w.iter().map(|(k, v)| (k.clone(), v.clone())).collect(),
        Some(other) => {
            report.at(other.span(), "`with` must be a mapping of arguments", None);
            vec![]
        }
    };
    let bind = scalar(map, "bind", report).cloned();
    if let Some(b) = &bind
        && !is_name(b.as_str())
    {
        report.at(
            b.span(),
            format!("`{}` is not a name (letters, digits, _)", b.as_str()),
            None,
        );
    }
    Some(Step {
        call,
        with,
        bind,
        span: *map.span(),
    })
}

pub fn is_name(s: &str) -> bool {
    let mut c = s.chars();
    c.next().is_some_and(|f| f.is_ascii_alphabetic() || f == '_')
        && c.all(|x| x.is_ascii_alphanumeric() || x == '_' || x == '-')
}
