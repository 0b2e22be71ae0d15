//! cellhost: runs YAML robot programs (teach, train, pick, place) against a cell.
//!
//! Today it checks programs (`cellhost check`): everything is parsed, resolved and type-checked
//! before anything could move, and every problem is printed with file, line and column. Running
//! them (`run`), the teach pendant (`jog`) and the JSON Schemas (`schema`) are issue 5's open
//! part; they say so and fail, so that nothing presents itself as working.

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Check a program and the skills it uses: every problem, with file, line and column.
    Check {
        program: PathBuf,
        /// Skill folders (default: the host's skills/ folder); a program may name more.
        #[arg(long = "skills")]
        skills: Vec<PathBuf>,
        /// Look for demonstrations and models here instead of the program's workspace.
        #[arg(long)]
        workspace: Option<PathBuf>,
    },
    /// Run a program (not written yet).
    Run { program: PathBuf },
    /// The terminal teach pendant (not written yet).
    Jog,
    /// Write JSON Schemas for programs, skills and cell.yaml (not written yet).
    Schema,
}

/// The skills shipped with the host.
fn default_skills() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../skills")
}

fn main() -> ExitCode {
    match Cli::parse().command {
        Command::Check {
            program,
            skills,
            workspace,
        } => {
            let skills = if skills.is_empty() {
                vec![default_skills()]
            } else {
                skills
            };
            let checked = skill_lang::load::check_program_in(&program, &skills, workspace.as_deref());
            for d in &checked.report.problems {
                eprintln!("{d}");
            }
            if checked.report.is_ok() {
                let steps = checked.program.as_ref().map_or(0, |p| p.steps.len());
                println!(
                    "{}: ok ({steps} steps; skills: {})",
                    program.display(),
                    checked
                        .skills
                        .iter()
                        .map(|s| s.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                );
                ExitCode::SUCCESS
            } else {
                eprintln!(
                    "{}: {} problem(s); nothing was run",
                    program.display(),
                    checked.report.problems.len()
                );
                ExitCode::from(1)
            }
        }
        Command::Run { .. } | Command::Jog | Command::Schema => {
            eprintln!("cellhost: only `check` is implemented yet (issue 5); see docs/skills.md");
            ExitCode::from(2)
        }
    }
}
