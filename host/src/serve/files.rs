//! What the page lists: the programs of the cell, each checked as `cellhost check` checks it,
//! and the workspace's reports, newest first, with the files each holds.

use super::Hub;
use serde::Serialize;
use std::path::{Component, Path, PathBuf};

#[derive(Serialize)]
pub(crate) struct Program {
    /// The file name in the programs folder (what Run names).
    pub file: String,
    pub name: Option<String>,
    pub doc: Option<String>,
    pub ok: bool,
    pub steps: usize,
    pub problems: Vec<Problem>,
}

#[derive(Serialize)]
pub(crate) struct Problem {
    pub file: String,
    pub line: usize,
    pub column: usize,
    pub message: String,
    /// As `cellhost check` prints it.
    pub text: String,
}

/// The `*.yaml` files of the programs folder that are programs (a `program:` key), sorted.
fn program_files(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "yaml" || e == "yml"))
        .filter(|p| std::fs::read_to_string(p).is_ok_and(|t| t.lines().any(|l| l.starts_with("program:"))))
        .collect();
    files.sort();
    files
}

/// The program of that file name in the programs folder (a bare name: nothing outside it).
pub(crate) fn program_path(hub: &Hub, file: &str) -> Option<PathBuf> {
    let plain = Path::new(file).components().count() == 1 && !file.starts_with('.');
    plain
        .then(|| hub.args.programs.join(file))
        .filter(|p| program_files(&hub.args.programs).contains(p))
}

pub(crate) fn programs(hub: &Hub) -> Vec<Program> {
    use skill_lang::load::PluginsAt;
    let default = hub.args.options.plugins_dir.clone();
    let at = match &hub.args.plugins {
        Some(p) => PluginsAt::Given(p),
        None => PluginsAt::CellOr(&default),
    };
    program_files(&hub.args.programs)
        .into_iter()
        .map(|path| {
            let checked =
                skill_lang::load::check_program_with(&path, &hub.args.skills, Some(&hub.workspace), at);
            Program {
                file: path
                    .file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_default(),
                name: checked.program.as_ref().map(|p| p.name.as_str().to_string()),
                doc: checked
                    .program
                    .as_ref()
                    .map(|p| p.doc.trim().to_string())
                    .filter(|d| !d.is_empty()),
                ok: checked.report.is_ok(),
                steps: checked.program.as_ref().map_or(0, |p| p.steps.len()),
                problems: checked
                    .report
                    .problems
                    .iter()
                    .map(|d| Problem {
                        file: d.file.display().to_string(),
                        line: d.line,
                        column: d.column,
                        message: d.message.clone(),
                        text: d.to_string(),
                    })
                    .collect(),
            }
        })
        .collect()
}

/// The workspace the folder's programs name, when they agree (the page's runs share one).
pub(crate) fn programs_workspace(dir: &Path) -> anyhow::Result<PathBuf> {
    let mut seen = std::collections::BTreeSet::new();
    for path in program_files(dir) {
        let checked =
            skill_lang::load::check_program_with(&path, &[], None, skill_lang::load::PluginsAt::Unchecked);
        if let Some(p) = &checked.program {
            let base = path.parent().unwrap_or(Path::new("."));
            seen.insert(crate::run::tidy(&base.join(skill_lang::load::workspace_of(p))));
        }
    }
    let mut all = seen.into_iter();
    match (all.next(), all.next()) {
        (Some(w), None) => Ok(w),
        (None, _) => anyhow::bail!(
            "{}: no programs to take a workspace from; give --workspace",
            dir.display()
        ),
        (Some(a), Some(b)) => anyhow::bail!(
            "the programs in {} name more than one workspace ({} and {}, ...); give --workspace",
            dir.display(),
            a.display(),
            b.display()
        ),
    }
}

#[derive(Serialize)]
pub(crate) struct ReportEntry {
    pub name: String,
    pub outcome: serde_json::Value,
    pub overlays: Vec<String>,
    pub frames: Vec<String>,
    pub timings: serde_json::Value,
    pub recording: bool,
}

fn names(dir: &Path) -> Vec<String> {
    let mut n: Vec<String> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| !n.starts_with('.'))
        .collect();
    n.sort();
    n
}

fn json_file(path: &Path) -> serde_json::Value {
    std::fs::read(path)
        .ok()
        .and_then(|b| serde_json::from_slice(&b).ok())
        .unwrap_or(serde_json::Value::Null)
}

/// The newest `limit` reports (their names begin with the UTC time).
pub(crate) fn reports(hub: &Hub, limit: usize) -> Vec<ReportEntry> {
    let root = hub.workspace.join("reports");
    names(&root)
        .into_iter()
        .rev()
        .filter(|n| root.join(n).is_dir())
        .take(limit)
        .map(|name| {
            let dir = root.join(&name);
            ReportEntry {
                outcome: json_file(&dir.join("outcome.json")),
                overlays: names(&dir.join("overlays")),
                frames: names(&dir.join("frames")),
                timings: json_file(&dir.join("timings.json")),
                recording: dir.join("run.mcap").exists(),
                name,
            }
        })
        .collect()
}

/// A relative path that stays inside its folder (no `..`, no root, no `.`).
fn inside(p: &str) -> bool {
    !p.is_empty()
        && Path::new(p)
            .components()
            .all(|c| matches!(c, Component::Normal(_)))
}

/// A file of a report (`<report>/<path>`), refused when the path leaves the report folder.
pub(crate) fn report_file(hub: &Hub, report: &str, path: &str) -> Option<PathBuf> {
    (inside(report) && !report.contains('/') && inside(path))
        .then(|| hub.workspace.join("reports").join(report).join(path))
        .filter(|p| p.is_file())
}

#[cfg(test)]
mod tests {
    #[test]
    fn report_paths_stay_inside_the_report() {
        assert!(super::inside("overlays/servo01-step0001-aligned.png"));
        for bad in ["../x", "/etc/passwd", "a/../../b", "", "./a"] {
            assert!(!super::inside(bad), "{bad}");
        }
    }
}
