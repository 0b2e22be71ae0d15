//! Files a program needs: a step that reads an object's demonstration or model must find it in
//! the workspace, or come after a step that makes it. Checked by walking the program's calls
//! through the skills they use, with the object names the program gives.

use crate::diag::{Report, unknown_hint};
use crate::primitives::{self, Signature};
use crate::skill::SkillDef;
use crate::syntax::Step;
use marked_yaml::Span;
use plugin_folder::{Folder, FolderError, Needs};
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

/// What a primitive reads and writes, given its arguments (object names are all that matter)
/// and what the servo's plugin needs (None: not known, nothing checked).
fn effects(primitive: &str, plugin_needs: Option<Needs>) -> (Vec<Artifact>, Vec<Artifact>) {
    use Artifact::*;
    match primitive {
        "record_demo" => (vec![], vec![Demo]),
        "load_demo" => (vec![Demo], vec![]),
        "train_model" => (vec![Demo], vec![Model]),
        "servo" => match plugin_needs {
            Some(Needs::Demo) => (vec![Demo], vec![]),
            Some(Needs::Model) => (vec![Model], vec![]),
            Some(Needs::Nothing) | None => (vec![], vec![]),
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

/// Where a value of `call` is best reported: where the program wrote it, else at the
/// program's step, saying which skill's parameter or default carried it there.
fn at_program<'a>(call: &'a Call, arg: &str) -> (&'a Span, String) {
    let source = |s: &Span| s.start().map(|m| m.source());
    match call.written.get(arg) {
        Some(w) if source(&w.at) == source(&call.at) => (&w.at, String::new()),
        Some(Written { through: Some(t), .. }) => (&call.at, format!(" ({t})")),
        _ => (&call.at, String::new()),
    }
}

/// Checks every servo step's plugin against the plugin folder: installed, a manifest this
/// host runs, its settings as its schema says. Refused before the run rather than failed at
/// the servo, with the arm already out at its pre-grasp pose. Returns what each installed
/// plugin needs.
fn check_plugins(calls: &[Call], folder: &Folder, report: &mut Report) -> BTreeMap<String, Needs> {
    let mut needs = BTreeMap::new();
    let mut told = BTreeSet::new();
    for call in calls.iter().filter(|c| c.primitive == "servo") {
        let Some(plugin) = call.args.get("plugin") else {
            continue;
        };
        let (at, via) = at_program(call, "plugin");
        let installed = match folder.find(plugin) {
            Ok(i) => i,
            Err(e) => {
                if told.insert(plugin.clone()) {
                    let (message, hint) = match &e {
                        FolderError::NotInstalled { installed, .. } => (
                            format!("the plugin `{plugin}`{via} is not installed in {}", folder.dir.display()),
                            match unknown_hint(plugin, installed.iter().map(String::as_str)) {
                                Some(h) if h.starts_with("did you mean") => h,
                                _ => "install it: `cellhost plugin install <its plugin.yaml> --wasm <its .wasm>`, or name the folder that holds it with --plugins or cell.yaml's `plugins.dir` (in the source tree, `cargo xtask setup` installs the shipped plugins)".into(),
                            },
                        ),
                        _ => (
                            format!("the plugin `{plugin}`{via} cannot be used: {e}"),
                            format!("reinstall it (`cellhost plugin install`), or `cellhost plugin remove {plugin}`"),
                        ),
                    };
                    report.at(at, message, Some(hint));
                }
                continue;
            }
        };
        needs.insert(plugin.clone(), installed.manifest.needs);
        // Settings the program (or a skill's default) wrote; a `${...}` result is not known
        // before the run, and the plugin's configure judges it then.
        let Some(config) = call.args.get("config") else {
            continue;
        };
        if let Err(problems) = installed.manifest.check_config(config) {
            let (at, via) = at_program(call, "config");
            let settings = installed.manifest.settings();
            let hint = match settings.is_empty() {
                true => format!("its schema: {}", installed.manifest.path.display()),
                false => format!(
                    "its settings: {} ({})",
                    settings.join(", "),
                    installed.manifest.path.display()
                ),
            };
            for p in problems {
                report.at(
                    at,
                    format!(
                        "the settings{via} of plugin `{plugin}` {}: {p}",
                        installed.manifest.version
                    ),
                    Some(hint.clone()),
                );
            }
        }
    }
    needs
}

/// Reports every step of `steps` (a program's) that needs a file neither in `workspace` nor
/// made by an earlier step, and, where the plugin folder is given, every servo step whose
/// plugin is not installed there or whose settings its schema refuses. Objects outside
/// `objects` (the cell's) are left to the checker's own report.
pub fn check(
    steps: &[Step],
    skills: &[SkillDef],
    objects: &[String],
    (workspace, plugins): (&Path, Option<&Folder>),
    report: &mut Report,
) {
    let calls = primitive_calls(steps, skills);
    let needs = plugins
        .map(|f| check_plugins(&calls, f, report))
        .unwrap_or_default();
    let mut made = BTreeSet::new();
    for call in calls {
        let Some(object) = call.args.get("object").filter(|o| objects.contains(o)) else {
            continue;
        };
        let plugin_needs = call.args.get("plugin").and_then(|p| needs.get(p)).copied();
        let (wants, makes) = effects(&call.primitive, plugin_needs);
        for a in wants {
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
