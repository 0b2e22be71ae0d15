//! Bad demonstrations and impossible requests are refused with the file and the cause, and no
//! partial model is left behind.

mod common;

use burn::prelude::*;
use graspnet::demo::{Demo, load_all};
use graspnet::pipeline::{Check, Output, train_and_export};
use graspnet::recipe::{Job, Recipe};
use std::path::{Path, PathBuf};

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("graspnet-bad-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A copy of the red cube's demonstration in `dir/red_cube`, for breaking.
fn copy_demo(dir: &Path) -> PathBuf {
    let src = common::fixtures().join("red_cube");
    let dst = dir.join("red_cube");
    std::fs::create_dir_all(&dst).unwrap();
    for f in ["demo.yaml", "frame.png"] {
        std::fs::copy(src.join(f), dst.join(f)).unwrap();
    }
    dst
}

fn error_of(dir: &Path) -> String {
    Demo::load(dir)
        .expect_err("a broken demonstration must not load")
        .to_string()
}

#[test]
fn broken_demonstrations_name_the_file_and_the_cause() {
    let d = scratch("demos");
    let demo = copy_demo(&d);
    let frame = demo.join("frame.png");

    std::fs::remove_file(&frame).unwrap();
    let e = error_of(&demo);
    assert!(e.contains("frame.png") && e.contains("no frame"), "{e}");

    std::fs::write(&frame, b"not a png at all").unwrap();
    let e = error_of(&demo);
    assert!(
        e.contains("frame.png") && e.contains("not a readable image"),
        "{e}"
    );

    image::RgbImage::new(320, 240).save(&frame).unwrap();
    let e = error_of(&demo);
    assert!(e.contains("320x240") && e.contains("640x480"), "{e}");

    copy_demo(&d);
    let yaml = demo.join("demo.yaml");
    let text = std::fs::read_to_string(&yaml).unwrap();
    std::fs::write(&yaml, text.replace("object:", "objekt:")).unwrap();
    let e = error_of(&demo);
    assert!(e.contains("demo.yaml") && e.contains("objekt"), "{e}");

    std::fs::remove_file(&yaml).unwrap();
    let e = error_of(&demo);
    assert!(e.contains("demo.yaml") && e.contains("cannot read"), "{e}");

    let empty = scratch("empty");
    let e = load_all(&empty).unwrap_err().to_string();
    assert!(e.contains("no demonstrations"), "{e}");
}

#[test]
fn recipes_that_need_other_demonstrations_refuse_without_them_and_write_nothing() {
    let (target, others) = common::split("red_cube");
    let device = Device::flex().autodiff();
    let out = scratch("models");
    for (recipe, have, says) in [
        (Recipe::Multi, 0, "needs other demonstrations"),
        (Recipe::Reptile, 2, "at least 4"),
    ] {
        let e = train_and_export(
            &Job::new(recipe, 0),
            &target,
            &others[..have],
            Output {
                dir: &out,
                test_accuracy: false,
                check: Check::OFF,
            },
            &device,
            &common::no_stop(),
            &mut |_| {},
        )
        .err()
        .unwrap()
        .to_string();
        assert!(e.contains(says), "{recipe:?}: {e}");
    }
    assert_eq!(
        std::fs::read_dir(&out).unwrap().count(),
        0,
        "a refused job left files behind"
    );
}

#[test]
fn an_unwritable_destination_fails_naming_it_and_leaves_no_partial_model() {
    let (target, _) = common::split("red_cube");
    let device = Device::flex().autodiff();
    let d = scratch("unwritable");
    // A regular file where the model folder should be: nothing can be created under it.
    let blocker = d.join("models");
    std::fs::write(&blocker, b"a file, not a folder").unwrap();
    let mut job = Job::new(Recipe::Single, 0);
    job.iterations = Some(2);
    let e = train_and_export(
        &job,
        &target,
        &[],
        Output {
            dir: &blocker.join("inner"),
            test_accuracy: false,
            check: Check::OFF,
        },
        &device,
        &common::no_stop(),
        &mut |_| {},
    )
    .err()
    .expect("writing under a file must fail")
    .to_string();
    assert!(e.contains("models"), "the error should name the destination: {e}");
    let left: Vec<_> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(
        left,
        vec![std::ffi::OsString::from("models")],
        "partial files left: {left:?}"
    );
}

/// A full disk, as a process sees it: writes fail part way through a file. (`ulimit -f` makes
/// every write past 24 KiB fail with EFBIG once SIGXFSZ is ignored; ENOSPC takes the same path.)
#[test]
fn a_full_disk_fails_naming_the_file_and_keeps_the_previous_model() {
    let d = scratch("full");
    let demos = d.join("demos");
    copy_demo(&demos);
    let models = d.join("models");
    std::fs::create_dir_all(&models).unwrap();
    for f in ["red_cube.onnx", "red_cube.yaml"] {
        std::fs::write(models.join(f), format!("previous {f}")).unwrap();
    }
    let out = std::process::Command::new("bash")
        .arg("-c")
        .arg("trap '' XFSZ; ulimit -f 24; exec \"$@\"")
        .arg("bash")
        .arg(env!("CARGO_BIN_EXE_graspnet"))
        .args([
            "train",
            "--object",
            "red_cube",
            "--recipe",
            "single",
            "--iterations",
            "2",
            "--no-test",
            // Two iterations make a model the check after training refuses; this is about
            // the writing.
            "--attempts",
            "0",
        ])
        .arg("--demos")
        .arg(&demos)
        .arg("--out")
        .arg(&models)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "training onto a full disk must fail");
    assert!(
        stderr.contains("red_cube.onnx") && stderr.contains("cannot write"),
        "the error should name the file and the cause: {stderr}"
    );
    for f in ["red_cube.onnx", "red_cube.yaml"] {
        assert_eq!(
            std::fs::read_to_string(models.join(f)).unwrap(),
            format!("previous {f}"),
            "{f} was replaced by a failed run"
        );
    }
    let mut left: Vec<_> = std::fs::read_dir(&models)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    left.sort();
    assert_eq!(
        left,
        ["red_cube.onnx", "red_cube.yaml"],
        "temporary files left behind"
    );
}
