//! No input makes the checker panic: the example programs and shipped skills, mangled at
//! random (bytes replaced, dropped, duplicated, lines swapped), always come back as a report.

use rand::{Rng, SeedableRng};
use skill_lang::load::check_program;
use std::path::Path;

fn mangle(rng: &mut rand::rngs::StdRng, text: &str) -> String {
    let mut b: Vec<u8> = text.as_bytes().to_vec();
    for _ in 0..rng.random_range(1..6) {
        if b.is_empty() {
            break;
        }
        let i = rng.random_range(0..b.len());
        match rng.random_range(0..4) {
            0 => b[i] = b"{}[]:-,'\"#&*!|>%@`\n $\t\\"[rng.random_range(0..23)],
            1 => {
                b.remove(i);
            }
            2 => {
                let j = rng.random_range(i..b.len().min(i + 40));
                let piece = b[i..j].to_vec();
                b.splice(i..i, piece);
            }
            _ => b[i] = rng.random(),
        }
    }
    String::from_utf8_lossy(&b).into_owned()
}

#[test]
fn mangled_programs_and_skills_are_reported_not_panicked_on() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let dir = std::env::temp_dir().join(format!("skill-lang-fuzz-{}", std::process::id()));
    let skills = dir.join("skills");
    std::fs::create_dir_all(&skills).unwrap();
    let program = dir.join("program.yaml");
    let cell = root.join("cells/panda-blocks/cell.yaml");
    let sources: Vec<String> = ["pick-and-place", "sort", "teach-all"]
        .iter()
        .map(|p| {
            std::fs::read_to_string(root.join(format!("cells/panda-blocks/programs/{p}.yaml")))
                .unwrap()
                .replace("../cell.yaml", &cell.display().to_string())
        })
        .collect();
    let skill_sources: Vec<(String, String)> = ["teach", "train", "pick", "place"]
        .iter()
        .map(|s| {
            (
                s.to_string(),
                std::fs::read_to_string(root.join(format!("skills/{s}.yaml"))).unwrap(),
            )
        })
        .collect();
    let mut rng = rand::rngs::StdRng::seed_from_u64(7);
    let mut reported = 0;
    for i in 0..1500 {
        let text = &sources[i % sources.len()];
        std::fs::write(&program, mangle(&mut rng, text)).unwrap();
        for (name, s) in &skill_sources {
            let s = if rng.random_bool(0.3) {
                mangle(&mut rng, s)
            } else {
                s.clone()
            };
            std::fs::write(skills.join(format!("{name}.yaml")), s).unwrap();
        }
        let checked = check_program(&program, std::slice::from_ref(&skills));
        reported += usize::from(!checked.report.is_ok());
    }
    // Most mangled inputs are wrong somewhere; the checker must have said so, not shrugged.
    assert!(
        reported > 750,
        "only {reported} of 1500 mangled inputs were reported"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
