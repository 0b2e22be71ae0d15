//! A program (task file): which cell, where its data goes, which skills, and the calls.
//!
//! ```yaml
//! program: pick-red-cube
//! doc: Pick the red cube and drop it in the left bin.
//! cell: ../cell.yaml          # relative to this file
//! workspace: ../../../runs    # demos/, models/, reports/ go here
//! skills: [my-skills]         # more skill folders, besides the host's skills/
//! steps:
//!   - call: pick
//!     with: {object: red_cube}
//! ```

use crate::diag::Report;
use crate::syntax::{Step, fields, scalar, steps};
use marked_yaml::Node;
use marked_yaml::types::MarkedScalarNode;

#[derive(Debug, Clone)]
pub struct ProgramDef {
    pub name: MarkedScalarNode,
    pub doc: String,
    pub cell: MarkedScalarNode,
    pub workspace: Option<MarkedScalarNode>,
    pub skills: Vec<MarkedScalarNode>,
    pub steps: Vec<Step>,
}

pub fn parse(node: &Node, report: &mut Report) -> Option<ProgramDef> {
    let map = fields(
        node,
        "a program",
        &["program", "cell", "steps"],
        &["doc", "workspace", "skills"],
        report,
    )?;
    let name = scalar(map, "program", report)?.clone();
    let cell = scalar(map, "cell", report)?.clone();
    let skills = match map.get_node("skills") {
        None => vec![],
        Some(Node::Sequence(s)) => s.iter().filter_map(|n| n.as_scalar().cloned()).collect(),
        Some(other) => {
            report.at(other.span(), "`skills` must be a list of folders", None);
            vec![]
        }
    };
    Some(ProgramDef {
        name,
        doc: scalar(map, "doc", report)
            .map(|d| d.as_str().to_string())
            .unwrap_or_default(),
        cell,
        workspace: scalar(map, "workspace", report).cloned(),
        skills,
        steps: steps(map, report),
    })
}
