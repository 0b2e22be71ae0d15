//! Runs benchmarks, each in a child `xtask bench --no-write <which>` whose stdout (the
//! figures) is shown as it comes and kept, then writes each into its section of
//! docs/benchmarks.md, between `<!-- bench <which> -->` and `<!-- /bench -->`, with the date
//! and the machine. The prose around the sections (what the figures mean) stays as written.

use super::Which;
use crate::util::output;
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
        std::fs::write(&doc, replace_section(&text, &name, &section)?)?;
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

fn machine() -> String {
    let cpus = std::thread::available_parallelism().map_or(0, |n| n.get());
    let model = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines().find_map(|l| {
                l.strip_prefix("model name")
                    .map(|m| m.trim_start_matches([' ', '\t', ':']).to_string())
            })
        })
        .unwrap_or_else(|| "an unknown CPU".into());
    format!("{cpus} CPUs ({model})")
}

/// `text` with the lines between `<!-- bench name -->` and the next `<!-- /bench -->`
/// replaced by `section`.
fn replace_section(text: &str, name: &str, section: &str) -> anyhow::Result<String> {
    let open = format!("<!-- bench {name} -->\n");
    let start = text
        .find(&open)
        .with_context(|| format!("docs/benchmarks.md has no `{}` marker", open.trim()))?
        + open.len();
    let end = start
        + text[start..]
            .find("<!-- /bench -->")
            .with_context(|| format!("docs/benchmarks.md: `{}` is not closed", open.trim()))?;
    Ok(format!("{}{section}{}", &text[..start], &text[end..]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_section_is_replaced_and_the_prose_around_it_kept() {
        let doc = "# B\nprose\n<!-- bench sim -->\nold\nfigures\n<!-- /bench -->\nmore\n<!-- bench train -->\nt\n<!-- /bench -->\n";
        let new = replace_section(doc, "sim", "new\n").unwrap();
        assert_eq!(
            new,
            "# B\nprose\n<!-- bench sim -->\nnew\n<!-- /bench -->\nmore\n<!-- bench train -->\nt\n<!-- /bench -->\n"
        );
        assert!(replace_section(doc, "perception", "x").is_err());
    }
}
