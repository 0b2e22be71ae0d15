//! From files to a checked program: parse the program, its cell and every skill folder, then
//! resolve and type-check everything, collecting every problem (not just the first).

use crate::check::Checker;
use crate::diag::Report;
use crate::program::{self, ProgramDef};
use crate::skill::{self, SkillDef};
use crate::types::CellNames;
use marked_yaml::{LoadError, LoaderOptions, Node};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

pub struct Checked {
    pub report: Report,
    pub program: Option<ProgramDef>,
    pub skills: Vec<SkillDef>,
    pub cell: Option<cell_config::CellConfig>,
    /// The plugin folder the servo steps were checked against (PluginsAt).
    pub plugins: Option<plugin_folder::Folder>,
}

/// Which plugin folder a program's servo steps are checked against.
#[derive(Debug, Clone, Copy)]
pub enum PluginsAt<'a> {
    /// None: any well-formed plugin name passes, and what it needs is not checked.
    Unchecked,
    /// This folder (`--plugins`), whatever the cell says.
    Given(&'a Path),
    /// The cell's (`plugins.dir` in cell.yaml), else this one (the host build's).
    CellOr(&'a Path),
}

/// Reads a YAML file into nodes stamped with its id in `report`.
pub fn parse_file(path: &Path, report: &mut Report) -> Option<Node> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) => {
            report.in_file(path, 0, 0, format!("cannot read: {e}"));
            return None;
        }
    };
    let id = report.add_file(path);
    let options = LoaderOptions::default()
        .error_on_duplicate_keys(true)
        .toplevel_mapping();
    match marked_yaml::parse_yaml_with_options(id, &text, options) {
        Ok(node) => Some(node),
        Err(e) => {
            let (mark, message) = match &e {
                LoadError::TopLevelMustBeMapping(m) => {
                    (Some(*m), "expected a mapping (field: value lines)".to_string())
                }
                LoadError::ScanError(m, s) => (Some(*m), format!("not YAML: {}", s.info())),
                LoadError::DuplicateKey(d) => (
                    d.key.span().start().copied(),
                    format!("`{}` given twice", d.key.as_str()),
                ),
                LoadError::UnexpectedAnchor(m)
                | LoadError::MappingKeyMustBeScalar(m)
                | LoadError::UnexpectedTag(m) => (Some(*m), e.to_string()),
                other => (None, other.to_string()),
            };
            let (line, column) = mark.map_or((0, 0), |m| (m.line(), m.column()));
            report.in_file(path, line, column, message);
            None
        }
    }
}

/// Every skill in `dirs` (each `*.yaml`), in file-name order; a name defined twice is a problem.
pub fn load_skills(dirs: &[PathBuf], report: &mut Report) -> Vec<SkillDef> {
    let mut by_name: BTreeMap<String, SkillDef> = BTreeMap::new();
    let primitives: Vec<String> = crate::primitives::all(None).into_iter().map(|p| p.name).collect();
    for dir in dirs {
        let mut files: Vec<PathBuf> = match std::fs::read_dir(dir) {
            Ok(rd) => rd
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "yaml" || x == "yml"))
                .collect(),
            Err(e) => {
                report.in_file(dir, 0, 0, format!("cannot read the skills folder: {e}"));
                continue;
            }
        };
        files.sort();
        for f in files {
            let Some(s) = parse_file(&f, report).and_then(|n| skill::parse(&n, report)) else {
                continue;
            };
            let name = s.name.as_str().to_string();
            if primitives.contains(&name) {
                report.at(
                    s.name.span(),
                    format!("`{name}` is a primitive of the host; name the skill otherwise"),
                    None,
                );
                continue;
            }
            if by_name.contains_key(&name) {
                report.at(s.name.span(), format!("skill `{name}` is defined twice"), None);
                continue;
            }
            by_name.insert(name, s);
        }
    }
    by_name.into_values().collect()
}

/// Parses and checks `path` with the skills of `skill_dirs` (and the program's own folders).
pub fn check_program(path: &Path, skill_dirs: &[PathBuf]) -> Checked {
    check_program_in(path, skill_dirs, None)
}

/// As [`check_program`], with the workspace folder given instead of the program's own.
pub fn check_program_in(path: &Path, skill_dirs: &[PathBuf], workspace: Option<&Path>) -> Checked {
    check_program_with(path, skill_dirs, workspace, PluginsAt::Unchecked)
}

/// As [`check_program_in`], and every plugin the program's servo steps name must be installed
/// in the plugin folder `plugins` says, with settings its manifest's schema accepts.
pub fn check_program_with(
    path: &Path,
    skill_dirs: &[PathBuf],
    workspace: Option<&Path>,
    plugins: PluginsAt,
) -> Checked {
    let mut report = Report::default();
    let Some(program) = parse_file(path, &mut report).and_then(|n| program::parse(&n, &mut report)) else {
        return Checked {
            report,
            program: None,
            skills: vec![],
            cell: None,
            plugins: None,
        };
    };
    let base = path.parent().unwrap_or(Path::new("."));
    let cell_path = base.join(program.cell.as_str());
    let cell = match cell_config::CellConfig::load(&cell_path) {
        Ok(c) => Some(c),
        Err(e) => {
            report.at(program.cell.span(), format!("the cell: {e}"), None);
            None
        }
    };
    let mut dirs = skill_dirs.to_vec();
    dirs.extend(program.skills.iter().map(|s| base.join(s.as_str())));
    let skills = load_skills(&dirs, &mut report);
    let names = cell.as_ref().map(CellNames::of).unwrap_or_default();
    let objects = names.objects.clone();
    let primitives = crate::primitives::all(cell.as_ref());
    let checker = Checker::new(primitives.clone(), &skills, names, cell.as_ref());
    for s in &skills {
        checker.skill(s, &mut report);
    }
    checker.steps(&program.steps, vec![], &mut report);
    crate::check::cycles(&skills, &mut report);
    let primitives = primitives.into_iter().map(|p| (p.name.clone(), p)).collect();
    crate::ranges::check(&program.steps, &skills, &primitives, &mut report);
    let workspace = workspace.map_or_else(|| base.join(workspace_of(&program)), Path::to_path_buf);
    let folder = match plugins {
        PluginsAt::Unchecked => None,
        PluginsAt::Given(dir) => Some(dir.to_path_buf()),
        PluginsAt::CellOr(dir) => Some(
            cell.as_ref()
                .and_then(|c| c.plugins.dir.clone())
                .unwrap_or_else(|| dir.to_path_buf()),
        ),
    }
    .map(plugin_folder::Folder::new);
    crate::artifacts::check(
        &program.steps,
        &skills,
        &objects,
        (&workspace, folder.as_ref()),
        &mut report,
    );
    Checked {
        report,
        program: Some(program),
        skills,
        cell,
        plugins: folder,
    }
}

/// The program's workspace folder, relative to the program file (default `runs`).
pub fn workspace_of(program: &ProgramDef) -> PathBuf {
    program
        .workspace
        .as_ref()
        .map_or_else(|| PathBuf::from("runs"), |w| PathBuf::from(w.as_str()))
}
