//! The shipped skills and example programs check clean; each program of the invalid corpus
//! (tests/invalid/) gives exactly the problems its `# expect:` lines name, at those positions;
//! a step that needs a demonstration or model finds it on disk or after the step that makes it.

use skill_lang::load::{PluginsAt, check_program, check_program_in, check_program_with};
use std::path::{Path, PathBuf};

const BLOCKS: [&str; 10] = [
    "red_cube",
    "red_cuboid",
    "blue_cylinder",
    "blue_hexagon",
    "green_triangle",
    "yellow_half_cylinder",
    "orange_cross",
    "purple_l",
    "pink_star",
    "teal_pentagon",
];

/// A workspace holding a demonstration and a model of each of `objects` (empty files: the
/// checker looks for them, it does not read them).
fn workspace(name: &str, objects: &[&str]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("skill-lang-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    for o in objects {
        std::fs::create_dir_all(dir.join("demos").join(o)).unwrap();
        std::fs::write(dir.join("demos").join(o).join("demo.yaml"), "").unwrap();
        std::fs::create_dir_all(dir.join("models")).unwrap();
        std::fs::write(dir.join("models").join(format!("{o}.onnx")), "").unwrap();
    }
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A plugin folder holding the shipped plugins' manifests, each with a stand-in component
/// (the checker reads manifests, never components).
fn installed(ws: &Path) -> PathBuf {
    let folder = plugin_folder::Folder::new(ws.join("plugins"));
    let fake = ws.join("component.wasm");
    std::fs::write(&fake, b"\0asm\x0d\0\x01\0").unwrap();
    for p in ["vision-grasp", "template-match"] {
        folder
            .install(&root().join("plugins").join(p).join("plugin.yaml"), &fake)
            .unwrap();
    }
    folder.dir
}

fn problems(p: &Path, ws: Option<&Path>) -> Vec<String> {
    let plugins = installed(ws.unwrap());
    check_program_with(p, &shipped_skills(), ws, PluginsAt::Given(&plugins))
        .report
        .problems
        .iter()
        .map(|d| d.to_string())
        .collect()
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn shipped_skills() -> Vec<PathBuf> {
    vec![root().join("skills")]
}

#[test]
fn the_shipped_skills_and_example_programs_check_clean() {
    let dir = root().join("cells/panda-blocks/programs");
    let mut programs: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    programs.sort();
    assert!(programs.len() >= 4, "{programs:?}");
    let taught = workspace("taught", &BLOCKS);
    for p in &programs {
        let checked = check_program_in(p, &shipped_skills(), Some(&taught));
        let problems: Vec<String> = checked.report.problems.iter().map(|d| d.to_string()).collect();
        assert!(problems.is_empty(), "{}:\n{}", p.display(), problems.join("\n"));
        assert_eq!(checked.skills.len(), 4, "teach, train, pick, place");
    }
}

#[test]
fn what_a_step_needs_is_on_disk_or_made_by_an_earlier_step() {
    let programs = root().join("cells/panda-blocks/programs");
    let empty = workspace("empty", &[]);
    // Teaching makes the demonstrations; nothing is needed.
    assert_eq!(
        problems(&programs.join("teach-all.yaml"), Some(&empty)),
        Vec::<String>::new()
    );
    // Training needs the demonstration, picking also the model.
    let p = problems(&programs.join("train-one.yaml"), Some(&empty));
    assert_eq!(p.len(), 1, "{p:?}");
    assert!(
        p[0].contains("train-one.yaml:6:11: needs the demonstration of `red_cube`"),
        "{p:?}"
    );
    assert!(p[0].contains("hint: teach it first"), "{p:?}");
    let p = problems(&programs.join("pick-and-place.yaml"), Some(&empty));
    assert_eq!(p.len(), 2, "{p:?}");
    assert!(p[1].contains("needs the trained model of `red_cube`"), "{p:?}");
    // With the demonstration there, only the model is missing.
    let demo_only = workspace("demo-only", &[]);
    std::fs::create_dir_all(demo_only.join("demos/red_cube")).unwrap();
    std::fs::write(demo_only.join("demos/red_cube/demo.yaml"), "").unwrap();
    let p = problems(&programs.join("pick-and-place.yaml"), Some(&demo_only));
    assert_eq!(p.len(), 1, "{p:?}");
    assert!(p[0].contains("needs the trained model of `red_cube`"), "{p:?}");
    // The program's own workspace (runs/panda-blocks) is where it looks by default.
    let own = check_program(&programs.join("teach-all.yaml"), &shipped_skills());
    assert!(own.report.is_ok());
}

#[test]
fn every_invalid_program_gives_the_problems_it_expects() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/invalid");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "yaml"))
        .collect();
    files.sort();
    assert!(files.len() >= 10);
    for f in files {
        let text = std::fs::read_to_string(&f).unwrap();
        let expected: Vec<&str> = text
            .lines()
            .filter_map(|l| l.strip_prefix("# expect: "))
            .collect();
        assert!(!expected.is_empty(), "{} expects nothing", f.display());
        // Every block taught and trained but the pink star.
        let others: Vec<&str> = BLOCKS.iter().copied().filter(|b| *b != "pink_star").collect();
        let ws = workspace("corpus", &others);
        let plugins = installed(&ws);
        let checked = check_program_with(&f, &shipped_skills(), Some(&ws), PluginsAt::Given(&plugins));
        // Positions relative to the file: "line:column: message".
        let got: Vec<String> = checked
            .report
            .problems
            .iter()
            .map(|d| {
                let s = d.to_string();
                let file = format!("{}:", d.file.display());
                s.strip_prefix(&file).map_or(s.clone(), str::to_string)
            })
            .collect();
        println!("{}:\n  {}", f.display(), got.join("\n  "));
        for e in &expected {
            assert!(
                got.iter().any(|g| g.contains(e)),
                "{}: expected `{e}` among\n  {}",
                f.display(),
                got.join("\n  ")
            );
        }
        assert_eq!(
            got.len(),
            expected.len(),
            "{}: other problems as well:\n  {}",
            f.display(),
            got.join("\n  ")
        );
    }
}

#[test]
fn a_programs_primitive_calls_are_followed_through_its_skills_with_their_defaults() {
    let programs = root().join("cells/panda-blocks/programs");
    let checked = check_program(&programs.join("sort.yaml"), &shipped_skills());
    let program = checked.program.expect("sort.yaml parses");
    let calls = skill_lang::artifacts::primitive_calls(&program.steps, &checked.skills);
    let servos: Vec<(String, String)> = calls
        .iter()
        .filter(|c| c.primitive == "servo")
        .map(|c| (c.args["object"].clone(), c.args["plugin"].clone()))
        .collect();
    let want = [
        ("red_cube", "vision-grasp"),
        ("red_cuboid", "vision-grasp"),
        ("blue_hexagon", "vision-grasp"),
    ];
    assert_eq!(
        servos,
        want.map(|(o, p)| (o.to_string(), p.to_string())),
        "pick's default plugin reaches its servo step"
    );
    // A plugin the program names overrides the default; skills expand in program order.
    let dir = workspace("calls", &["red_cube"]);
    let file = dir.join("baseline.yaml");
    std::fs::write(
        &file,
        format!(
            "program: baseline\ncell: {}\nworkspace: .\nsteps:\n  - {{call: pick, with: {{object: red_cube, plugin: template-match}}}}\n  - {{call: move_to, with: {{pose: home}}}}\n",
            root().join("cells/panda-blocks/cell.yaml").display()
        ),
    )
    .unwrap();
    let checked = check_program(&file, &shipped_skills());
    assert!(checked.report.is_ok(), "{:?}", checked.report.problems);
    let calls = skill_lang::artifacts::primitive_calls(&checked.program.unwrap().steps, &checked.skills);
    let servo = calls.iter().find(|c| c.primitive == "servo").unwrap();
    assert_eq!(servo.args["plugin"], "template-match");
    assert_eq!(calls.last().unwrap().primitive, "move_to");
}

#[test]
fn a_plugin_that_is_not_installed_is_refused_where_it_is_named() {
    let ws = workspace("plugins", &BLOCKS);
    let program = ws.join("servo.yaml");
    std::fs::write(
        &program,
        format!(
            "program: servo\ncell: {}\nsteps:\n  - {{call: pick, with: {{object: red_cube, plugin: template-matcher}}}}\n  - {{call: pick, with: {{object: blue_cylinder}}}}\n",
            root().join("cells/panda-blocks/cell.yaml").display()
        ),
    )
    .unwrap();
    let check = |plugins: &Path| -> Vec<String> {
        let checked = check_program_with(&program, &shipped_skills(), Some(&ws), PluginsAt::Given(plugins));
        checked.report.problems.iter().map(|d| d.to_string()).collect()
    };
    let empty = ws.join("no-plugins");
    std::fs::create_dir_all(&empty).unwrap();
    let got = check(&empty);
    assert_eq!(got.len(), 2, "{got:#?}");
    // Written in the program: there; the pick skill's default: in the skill, from the program.
    assert!(
        got[0].contains("servo.yaml:4:")
            && got[0].contains("the plugin `template-matcher` is not installed in")
            && got[0].contains("cellhost plugin install"),
        "{}",
        got[0]
    );
    assert!(got[1].contains("servo.yaml:5:"), "{}", got[1]);
    assert!(
        got[1].contains("the plugin `vision-grasp` (`pick`'s default for `plugin`) is not installed"),
        "{}",
        got[1]
    );
    // Installed: a name close to the one written is offered.
    let plugins = installed(&ws);
    let got = check(&plugins);
    assert_eq!(got.len(), 1, "{got:#?}");
    assert!(got[0].contains("did you mean `template-match`"), "{}", got[0]);
}

#[test]
fn any_installed_plugin_may_be_named_and_needs_what_its_manifest_says() {
    // A workspace with no demonstrations and no models: a plugin that needs nothing runs
    // there; one that needs a model or a demonstration does not.
    let ws = workspace("third-party", &[]);
    let plugins = installed(&ws);
    let mine = ws.join("mine");
    std::fs::create_dir_all(&mine).unwrap();
    std::fs::write(
        mine.join("plugin.yaml"),
        "name: colour-centroid\nversion: 1.0.0\nworld: cellhost:vision/vision-plugin@0.3.0\nneeds: nothing\nconfig: {type: object, properties: {hue_deg: {type: number, minimum: 0, maximum: 360}}, additionalProperties: false}\n",
    )
    .unwrap();
    plugin_folder::Folder::new(&plugins)
        .install(&mine.join("plugin.yaml"), &ws.join("component.wasm"))
        .unwrap();
    let servo = |plugin: &str, config: &str| -> Vec<String> {
        let program = ws.join(format!("servo-{plugin}.yaml"));
        std::fs::write(
            &program,
            format!(
                "program: servo\ncell: {}\nsteps:\n  - {{call: servo, with: {{object: red_cube, plugin: {plugin}, config: \"{config}\"}}}}\n",
                root().join("cells/panda-blocks/cell.yaml").display()
            ),
        )
        .unwrap();
        let checked = check_program_with(&program, &shipped_skills(), Some(&ws), PluginsAt::Given(&plugins));
        checked.report.problems.iter().map(|d| d.to_string()).collect()
    };
    assert_eq!(servo("colour-centroid", "{hue_deg: 10}"), Vec::<String>::new());
    let got = servo("vision-grasp", "");
    assert!(
        got.len() == 1 && got[0].contains("needs the trained model of `red_cube`"),
        "{got:#?}"
    );
    let got = servo("template-match", "");
    assert!(
        got.len() == 1 && got[0].contains("needs the demonstration of `red_cube`"),
        "{got:#?}"
    );
    // Settings its schema refuses: at the step's `config`, with what it takes.
    let got = servo("colour-centroid", "{hue_deg: 400, sat: 1}");
    assert_eq!(got.len(), 2, "{got:#?}");
    assert!(
        got.iter()
            .all(|p| p.contains(":4:") && p.contains("of plugin `colour-centroid` 1.0.0")),
        "{got:#?}"
    );
    assert!(got.iter().any(|p| p.contains("hue_deg: 400")), "{got:#?}");
    assert!(got.iter().any(|p| p.contains("sat")), "{got:#?}");
    assert!(
        got.iter().all(|p| p.contains("its settings: hue_deg")),
        "{got:#?}"
    );
    // A name no plugin could have is a type error wherever it is written.
    let got = servo("Vision_Grasp", "");
    assert!(
        got.iter().any(|p| p.contains("expected a plugin's name")),
        "{got:#?}"
    );
}
