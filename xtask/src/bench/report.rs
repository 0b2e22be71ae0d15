//! Runs benchmarks, each in a child `xtask bench --no-write <which>` whose stdout (the
//! figures) is shown as it comes and kept, then writes each into its section of
//! docs/benchmarks.md, between `<!-- bench <which> -->` and `<!-- /bench -->`, with the date
//! and the machine. The prose around the sections (what the figures mean) stays as written.

use super::Which;
use crate::util::{machine, output, replace_section};
use anyhow::Context;
use clap::ValueEnum;
use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Command, Stdio};

pub fn run(root: &Path, which: &[Which], seconds: f64, write: bool) -> anyhow::Result<()> {
    let all = if which.is_empty() {
        Which::value_variants()
    } else {
        which
    };
    if !write {
        return all.iter().try_for_each(|w| super::run(root, *w, seconds));
    }
    let doc = root.join("docs/benchmarks.md");
    for w in all {
        let name = w
            .to_possible_value()
            .expect("a named variant")
            .get_name()
            .to_string();
        let figures = child(&name, seconds)?;
        let text = std::fs::read_to_string(&doc).with_context(|| format!("reading {}", doc.display()))?;
        let section = format!(
            "Measured {} on {} (`cargo xtask bench {name}`):\n\n```\n{}```\n",
            output(Command::new("date").args(["-u", "+%Y-%m-%d %H:%M UTC"]))?.trim(),
            machine(),
            figures
        );
        std::fs::write(&doc, replace_section(&text, "bench", &name, &section)?)?;
        println!("bench: {name} written to {}", doc.display());
    }
    Ok(())
}

/// One benchmark in a child process: its stdout shown line by line and returned.
fn child(name: &str, seconds: f64) -> anyhow::Result<String> {
    let mut c = Command::new(std::env::current_exe()?)
        .args(["bench", "--no-write", name, "--seconds", &seconds.to_string()])
        .stdout(Stdio::piped())
        .spawn()
        .with_context(|| format!("starting the {name} benchmark"))?;
    let mut kept = String::new();
    for line in BufReader::new(c.stdout.take().expect("piped")).lines() {
        let line = line?;
        println!("{line}");
        // The child's own setup check is not a figure.
        if !line.starts_with("setup: ") {
            kept += &line;
            kept.push('\n');
        }
    }
    let status = c.wait()?;
    anyhow::ensure!(status.success(), "the {name} benchmark failed with {status}");
    Ok(kept)
}

#[cfg(test)]
mod tests {
    use crate::util::replace_section;

    #[test]
    fn a_section_is_replaced_and_the_prose_around_it_kept() {
        let doc = "# B\nprose\n<!-- bench sim -->\nold\nfigures\n<!-- /bench -->\nmore\n<!-- bench train -->\nt\n<!-- /bench -->\n";
        let new = replace_section(doc, "bench", "sim", "new\n").unwrap();
        assert_eq!(
            new,
            "# B\nprose\n<!-- bench sim -->\nnew\n<!-- /bench -->\nmore\n<!-- bench train -->\nt\n<!-- /bench -->\n"
        );
        assert!(replace_section(doc, "bench", "perception", "x").is_err());
    }
}
