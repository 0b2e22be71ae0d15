//! The shipped skills and example programs check clean; each program of the invalid corpus
//! (tests/invalid/) gives exactly the problems its `# expect:` lines name, at those positions.

use skill_lang::load::check_program;
use std::path::{Path, PathBuf};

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
    for p in programs {
        let checked = check_program(&p, &shipped_skills());
        let problems: Vec<String> = checked.report.problems.iter().map(|d| d.to_string()).collect();
        assert!(problems.is_empty(), "{}:\n{}", p.display(), problems.join("\n"));
        assert_eq!(checked.skills.len(), 4, "teach, train, pick, place");
    }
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
        let checked = check_program(&f, &shipped_skills());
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
