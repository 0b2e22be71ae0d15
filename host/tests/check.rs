//! `cellhost check` as a user runs it: a valid program passes, an invalid one fails with its
//! problems at file:line:column and says that nothing was run.

use std::process::Command;

fn cellhost(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_cellhost"))
        .args(args)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .output()
        .unwrap()
}

#[test]
fn a_valid_program_passes() {
    let out = cellhost(&["check", "cells/panda-blocks/programs/teach-all.yaml"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("ok (10 steps; skills: pick, place, teach, train)"),
        "{stdout}"
    );
}

#[test]
fn picking_what_was_never_taught_is_refused_before_anything_runs() {
    let empty = std::env::temp_dir().join(format!("cellhost-empty-{}", std::process::id()));
    std::fs::create_dir_all(&empty).unwrap();
    let out = cellhost(&[
        "check",
        "cells/panda-blocks/programs/pick-and-place.yaml",
        "--workspace",
        empty.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("pick-and-place.yaml:10:11: needs the demonstration of `red_cube`"),
        "{stderr}"
    );
    assert!(stderr.contains("2 problem(s); nothing was run"), "{stderr}");
}

#[test]
fn an_invalid_program_fails_at_file_line_column() {
    let out = cellhost(&["check", "host/skill-lang/tests/invalid/unknown-skill.yaml"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("unknown-skill.yaml:7:11: no primitive or skill `pikc` (hint: did you mean `pick`?)"),
        "{stderr}"
    );
    assert!(stderr.contains("1 problem(s); nothing was run"), "{stderr}");
}

#[test]
fn run_refuses_an_invalid_program_before_it_looks_for_the_cell() {
    // Nothing listens on this port: a run that tried to connect would wait for the cell and
    // fail differently.
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let start = std::time::Instant::now();
    let out = cellhost(&[
        "run",
        "host/skill-lang/tests/invalid/unknown-skill.yaml",
        "--connect",
        &format!("tcp/127.0.0.1:{port}"),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("unknown-skill.yaml:7:11: no primitive or skill `pikc`"),
        "{stderr}"
    );
    assert!(stderr.contains("nothing was sent to the cell"), "{stderr}");
    assert!(!stderr.contains("no cell"), "{stderr}");
    assert!(start.elapsed() < std::time::Duration::from_secs(5));
}

#[test]
fn run_refuses_a_kernel_path_this_cpu_cannot_run_before_it_looks_for_the_cell() {
    let mut asked = vec!["no-such-path".to_string()];
    asked.extend(
        graspnet::isa::Isa::not_here()
            .iter()
            .map(|i| i.name().to_string()),
    );
    for path in asked {
        let out = Command::new(env!("CARGO_BIN_EXE_cellhost"))
            .args(["run", "cells/panda-blocks/programs/teach-all.yaml"])
            .args(["--connect", "tcp/127.0.0.1:9"])
            .env("GRASPNET_KERNELS", &path)
            .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{path}: {stderr}");
        assert!(
            stderr.contains(&format!("GRASPNET_KERNELS={path}")) && stderr.contains("nothing was run"),
            "{path}: {stderr}"
        );
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
}

#[test]
fn the_skills_are_the_ones_cellhost_skills_names() {
    let empty = std::env::temp_dir().join(format!("cellhost-no-skills-{}", std::process::id()));
    std::fs::create_dir_all(&empty).unwrap();
    let check = |skills: Option<&std::path::Path>| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_cellhost"));
        c.args(["check", "cells/panda-blocks/programs/teach-all.yaml"])
            .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."));
        if let Some(s) = skills {
            c.env("CELLHOST_SKILLS", s);
        }
        c.output().unwrap()
    };
    assert!(check(None).status.success());
    let out = check(Some(&empty));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("no primitive or skill `teach`"), "{stderr}");
}
