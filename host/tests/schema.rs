//! `cellhost schema` writes schemas an editor can use: the shipped programs, skills and
//! cell.yaml validate against them, and the mistakes an editor should underline do not.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn yaml(path: &Path) -> Value {
    let text = std::fs::read_to_string(path).unwrap();
    serde_yaml::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn yaml_files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "yaml"))
        .collect();
    v.sort();
    v
}

fn validator(dir: &Path, name: &str) -> jsonschema::Validator {
    let schema: Value = serde_json::from_str(&std::fs::read_to_string(dir.join(name)).unwrap()).unwrap();
    jsonschema::validator_for(&schema).unwrap_or_else(|e| panic!("{name} is not a valid schema: {e}"))
}

#[test]
fn the_shipped_files_validate_and_mistakes_do_not() {
    let out = std::env::temp_dir().join(format!("cellhost-schema-{}", std::process::id()));
    let status = Command::new(env!("CARGO_BIN_EXE_cellhost"))
        .args(["schema", "--out"])
        .arg(&out)
        .status()
        .unwrap();
    assert!(status.success());
    let (program, skill, cell) = (
        validator(&out, "program.schema.json"),
        validator(&out, "skill.schema.json"),
        validator(&out, "cell.schema.json"),
    );
    for p in yaml_files(&root().join("cells/panda-blocks/programs")) {
        let errors: Vec<String> = program.iter_errors(&yaml(&p)).map(|e| e.to_string()).collect();
        assert!(errors.is_empty(), "{}: {errors:?}", p.display());
    }
    for s in yaml_files(&root().join("skills")) {
        let errors: Vec<String> = skill.iter_errors(&yaml(&s)).map(|e| e.to_string()).collect();
        assert!(errors.is_empty(), "{}: {errors:?}", s.display());
    }
    assert!(cell.is_valid(&yaml(&root().join("cells/panda-blocks/cell.yaml"))));

    let good: Value = serde_yaml::from_str(
        "program: p\ncell: c.yaml\nsteps:\n  - {call: pick, with: {object: red_cube}}\n",
    )
    .unwrap();
    assert!(program.is_valid(&good));
    let in_range: Value = serde_yaml::from_str(
        "program: p\ncell: c.yaml\nsteps:\n  - {call: pick, with: {object: red_cube, lift_m: 0.2, timeout_s: \"${t}\"}}\n",
    )
    .unwrap();
    assert!(program.is_valid(&in_range));
    for installed in ["vision-grasp", "template-match"] {
        let v: Value = serde_yaml::from_str(&format!(
            "program: p\ncell: c.yaml\nsteps:\n  - {{call: pick, with: {{object: red_cube, plugin: {installed}}}}}\n"
        ))
        .unwrap();
        assert!(program.is_valid(&v), "{installed} is installed");
    }
    for bad in [
        "program: p\ncell: c.yaml\nsteps:\n  - {call: pikc, with: {object: red_cube}}\n",
        "program: p\ncell: c.yaml\nsteps:\n  - {call: pick, with: {objekt: red_cube}}\n",
        "program: p\ncell: c.yaml\nsteps:\n  - {call: pick, with: {object: red_cueb}}\n",
        "program: p\ncell: c.yaml\nsteps:\n  - {call: move_to, with: {pose: bin_lef}}\n",
        "program: p\ncell: c.yaml\nsteps:\n  - {call: wait, with: {seconds: soon}}\n",
        // Numbers out of range: the editor underlines them as `cellhost check` refuses them.
        "program: p\ncell: c.yaml\nsteps:\n  - {call: pick, with: {object: red_cube, lift_m: 50}}\n",
        "program: p\ncell: c.yaml\nsteps:\n  - {call: wait, with: {seconds: -1}}\n",
        "program: p\ncell: c.yaml\nsteps:\n  - {call: move_to, with: {pose: home, speed: 3}}\n",
        "program: p\ncell: c.yaml\nstpes: []\n",
        // A plugin the host build's folder (cargo xtask setup) does not hold.
        "program: p\ncell: c.yaml\nsteps:\n  - {call: pick, with: {object: red_cube, plugin: vision-grap}}\n",
    ] {
        let v: Value = serde_yaml::from_str(bad).unwrap();
        assert!(!program.is_valid(&v), "accepted:\n{bad}");
    }
    let mut wrong_cell = yaml(&root().join("cells/panda-blocks/cell.yaml"));
    wrong_cell["camera"]["fx"] = Value::String("wide".into());
    assert!(!cell.is_valid(&wrong_cell));
}
