//! Files a program needs: a step that reads an object's demonstration or model must find it in
//! the workspace, or come after a step that makes it. Checked by walking the program's calls
//! through the skills they use, with the object names the program gives.

use crate::diag::Report;
use crate::skill::SkillDef;
use crate::syntax::Step;
use marked_yaml::Span;
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Artifact {
    /// demos/<object>/demo.yaml (+ frame.png)
    Demo,
    /// models/<object>.onnx (+ its card)
    Model,
}

impl Artifact {
    pub fn path(self, workspace: &Path, object: &str) -> PathBuf {
        match self {
            Artifact::Demo => workspace.join("demos").join(object).join("demo.yaml"),
            Artifact::Model => workspace.join("models").join(format!("{object}.onnx")),
        }
    }

    fn what(self) -> &'static str {
        match self {
            Artifact::Demo => "demonstration",
            Artifact::Model => "trained model",
        }
    }

    fn remedy(self) -> &'static str {
        match self {
            Artifact::Demo => "teach it first (an earlier `teach` step, or a program that does)",
            Artifact::Model => "train it first (an earlier `train` step, or a program that does)",
        }
    }
}

/// What a primitive reads and writes, given its arguments (object names are all that matter).
fn effects(primitive: &str, args: &BTreeMap<String, String>) -> (Vec<Artifact>, Vec<Artifact>) {
    use Artifact::*;
    match primitive {
        "record_demo" => (vec![], vec![Demo]),
        "load_demo" => (vec![Demo], vec![]),
        "train_model" => (vec![Demo], vec![Model]),
        "servo" => match args.get("plugin").map(String::as_str) {
            Some("template-match") => (vec![Demo], vec![]),
            _ => (vec![Model], vec![]),
        },
        _ => (vec![], vec![]),
    }
}

struct Walk<'a> {
    skills: BTreeMap<&'a str, &'a SkillDef>,
    workspace: &'a Path,
    objects: &'a [String],
    made: BTreeSet<(Artifact, String)>,
}

/// Reports every step of `steps` (a program's) that needs a file neither in `workspace` nor
/// made by an earlier step. Objects outside `objects` (the cell's) are left to the checker's
/// own report.
pub fn check(steps: &[Step], skills: &[SkillDef], objects: &[String], workspace: &Path, report: &mut Report) {
    let mut w = Walk {
        skills: skills.iter().map(|s| (s.name.as_str(), s)).collect(),
        workspace,
        objects,
        made: BTreeSet::new(),
    };
    for step in steps {
        let args = literal_args(step, &BTreeMap::new());
        w.call(step.call.as_str(), &args, step.call.span(), 0, report);
    }
}

impl Walk<'_> {
    fn call(
        &mut self,
        name: &str,
        args: &BTreeMap<String, String>,
        at: &Span,
        depth: usize,
        report: &mut Report,
    ) {
        if depth > 16 {
            return; // a loop of skills, reported by the checker
        }
        let Some(skill) = self.skills.get(name).copied() else {
            let Some(object) = args.get("object").filter(|o| self.objects.contains(o)) else {
                return;
            };
            let (needs, makes) = effects(name, args);
            for a in needs {
                let known =
                    self.made.contains(&(a, object.clone())) || a.path(self.workspace, object).exists();
                if !known {
                    report.at(
                        at,
                        format!(
                            "needs the {} of `{object}` ({}), which is not there and no earlier step makes",
                            a.what(),
                            a.path(self.workspace, object).display()
                        ),
                        Some(a.remedy().into()),
                    );
                    // Once is enough: later steps may count on it.
                    self.made.insert((a, object.clone()));
                }
            }
            for a in makes {
                self.made.insert((a, object.clone()));
            }
            return;
        };
        // The skill's parameters: what the caller gave, else their defaults.
        let mut scope = args.clone();
        for p in &skill.params {
            if let Some(d) = p.default.as_ref().and_then(|d| d.as_scalar()) {
                scope
                    .entry(p.name.as_str().to_string())
                    .or_insert_with(|| d.as_str().to_string());
            }
        }
        for step in &skill.steps {
            let inner = literal_args(step, &scope);
            self.call(step.call.as_str(), &inner, at, depth + 1, report);
        }
    }
}

/// A step's arguments as plain text: literals, and `${param}` replaced from `scope`; anything
/// else (results of earlier steps) is left out.
fn literal_args(step: &Step, scope: &BTreeMap<String, String>) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    for (k, v) in &step.with {
        let Some(s) = v.as_scalar() else { continue };
        let text = s.as_str().trim();
        let value = match text.strip_prefix("${").and_then(|r| r.strip_suffix('}')) {
            Some(name) => scope.get(name.trim()).cloned(),
            None if !text.contains("${") => Some(text.to_string()),
            None => None,
        };
        if let Some(v) = value {
            out.insert(k.as_str().to_string(), v);
        }
    }
    out
}
