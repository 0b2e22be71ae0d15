//! Files a program needs: a step that reads an object's demonstration or model must find it in
//! the workspace, or come after a step that makes it. Checked by walking the program's calls
//! through the skills they use, with the object names the program gives.

use crate::diag::Report;
use crate::primitives::{self, Signature};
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

/// One primitive call of a program, with the arguments known before it runs.
pub struct Call {
    pub primitive: String,
    /// Literals, skill parameters and the primitive's defaults; results of earlier steps are
    /// absent.
    pub args: BTreeMap<String, String>,
    /// The program's step it comes from.
    pub at: Span,
    /// Where each argument's value was written (crate::ranges reports a bad value there).
    pub written: BTreeMap<String, Written>,
}

/// Where a value was written (a program's or a skill's literal, a skill's default), and the
/// outermost skill parameter that carried it to the primitive.
#[derive(Debug, Clone)]
pub struct Written {
    pub at: Span,
    pub through: Option<String>,
}

/// Every primitive call of `steps` (a program's), in order, followed through the skills they
/// use.
pub fn primitive_calls(steps: &[Step], skills: &[SkillDef]) -> Vec<Call> {
    let skills: BTreeMap<&str, &SkillDef> = skills.iter().map(|s| (s.name.as_str(), s)).collect();
    let mut out = Vec::new();
    for step in steps {
        let (args, written) = literal_args(step, &BTreeMap::new(), &BTreeMap::new());
        expand(
            step.call.as_str(),
            (args, written),
            step.call.span(),
            &skills,
            0,
            &mut out,
        );
    }
    let signatures: BTreeMap<String, Signature> = primitives::all(None)
        .into_iter()
        .map(|s| (s.name.clone(), s))
        .collect();
    for call in &mut out {
        for p in signatures.get(&call.primitive).map_or(&[][..], |s| &s.params) {
            if let Some(d) = &p.default {
                call.args.entry(p.name.clone()).or_insert_with(|| d.clone());
            }
        }
    }
    out
}

type Args = (BTreeMap<String, String>, BTreeMap<String, Written>);

fn expand(
    name: &str,
    (args, written): Args,
    at: &Span,
    skills: &BTreeMap<&str, &SkillDef>,
    depth: usize,
    out: &mut Vec<Call>,
) {
    if depth > 16 {
        return; // a loop of skills, reported by the checker
    }
    let Some(skill) = skills.get(name).copied() else {
        out.push(Call {
            primitive: name.to_string(),
            args,
            at: *at,
            written,
        });
        return;
    };
    // The skill's parameters: what the caller gave, else their defaults.
    let mut scope = args;
    let mut origins = written;
    for (param, w) in origins.iter_mut() {
        w.through.get_or_insert_with(|| format!("`{name}`'s `{param}`"));
    }
    for p in &skill.params {
        if let Some(d) = p.default.as_ref().and_then(|d| d.as_scalar()) {
            let param = p.name.as_str().to_string();
            if let std::collections::btree_map::Entry::Vacant(e) = scope.entry(param.clone()) {
                e.insert(d.as_str().to_string());
                let through = Some(format!("`{name}`'s default for `{param}`"));
                origins.insert(
                    param,
                    Written {
                        at: *d.span(),
                        through,
                    },
                );
            }
        }
    }
    for step in &skill.steps {
        let inner = literal_args(step, &scope, &origins);
        expand(step.call.as_str(), inner, at, skills, depth + 1, out);
    }
}

/// Where a plugin named `plugin` in a program (`vision-grasp`) is installed: its component,
/// `<plugins>/vision_grasp.wasm` (cargo names a crate's component with underscores).
pub fn plugin_file(plugins: &Path, plugin: &str) -> PathBuf {
    plugins.join(format!("{}.wasm", plugin.replace('-', "_")))
}

/// Reports every servo step whose plugin's component is not in `plugins`: refused before the
/// run rather than failed at the servo, with the arm already out at its pre-grasp pose.
fn check_plugins(calls: &[Call], plugins: &Path, report: &mut Report) {
    let mut told = BTreeSet::new();
    for call in calls.iter().filter(|c| c.primitive == "servo") {
        let Some(plugin) = call.args.get("plugin") else {
            continue;
        };
        let file = plugin_file(plugins, plugin);
        if !file.exists() && told.insert(plugin.clone()) {
            // At the program's own text: the value where the program wrote it, else the step
            // whose skill's default it is.
            let written = call.written.get("plugin");
            let source = |s: &Span| s.start().map(|m| m.source());
            let (at, via) = match written {
                Some(w) if source(&w.at) == source(&call.at) => (&w.at, String::new()),
                Some(Written { through: Some(t), .. }) => (&call.at, format!(" ({t})")),
                _ => (&call.at, String::new()),
            };
            report.at(
                at,
                format!("the plugin `{plugin}`{via} is not installed: {} is missing", file.display()),
                Some(format!(
                    "install its component there, or give the folder that holds {} with --plugins (in the source tree, `cargo xtask setup` builds the shipped plugins)",
                    file.file_name().map_or_else(String::new, |f| f.to_string_lossy().into_owned())
                )),
            );
        }
    }
}

/// Reports every step of `steps` (a program's) that needs a file neither in `workspace` nor
/// made by an earlier step, and, where `plugins` is given, every plugin not installed there.
/// Objects outside `objects` (the cell's) are left to the checker's own report.
pub fn check(
    steps: &[Step],
    skills: &[SkillDef],
    objects: &[String],
    (workspace, plugins): (&Path, Option<&Path>),
    report: &mut Report,
) {
    let calls = primitive_calls(steps, skills);
    if let Some(plugins) = plugins {
        check_plugins(&calls, plugins, report);
    }
    let mut made = BTreeSet::new();
    for call in calls {
        let Some(object) = call.args.get("object").filter(|o| objects.contains(o)) else {
            continue;
        };
        let (needs, makes) = effects(&call.primitive, &call.args);
        for a in needs {
            let known = made.contains(&(a, object.clone())) || a.path(workspace, object).exists();
            if !known {
                report.at(
                    &call.at,
                    format!(
                        "needs the {} of `{object}` ({}), which is not there and no earlier step makes",
                        a.what(),
                        a.path(workspace, object).display()
                    ),
                    Some(a.remedy().into()),
                );
                // Once is enough: later steps may count on it.
                made.insert((a, object.clone()));
            }
        }
        for a in makes {
            made.insert((a, object.clone()));
        }
    }
}

/// A step's arguments as plain text: literals, and `${param}` replaced from `scope`; anything
/// else (results of earlier steps) is left out.
fn literal_args(step: &Step, scope: &BTreeMap<String, String>, origins: &BTreeMap<String, Written>) -> Args {
    let (mut out, mut written) = (BTreeMap::new(), BTreeMap::new());
    for (k, v) in &step.with {
        let Some(s) = v.as_scalar() else { continue };
        let text = s.as_str().trim();
        let (value, origin) = match text.strip_prefix("${").and_then(|r| r.strip_suffix('}')) {
            Some(name) => (scope.get(name.trim()).cloned(), origins.get(name.trim()).cloned()),
            None if !text.contains("${") => (
                Some(text.to_string()),
                Some(Written {
                    at: *v.span(),
                    through: None,
                }),
            ),
            None => (None, None),
        };
        if let Some(v) = value {
            out.insert(k.as_str().to_string(), v);
        }
        if let Some(o) = origin {
            written.insert(k.as_str().to_string(), o);
        }
    }
    (out, written)
}
