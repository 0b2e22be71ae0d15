//! cellhost: not written yet.
//!
//! Issue 5 builds it: the YAML skill and program runtime, the teach / train / pick / place
//! skills and the wasmtime plugin runtime (issue 4). Until then this binary says so and fails,
//! so that nothing presents itself as working.

fn main() {
    eprintln!("cellhost is not implemented yet (issues 4 and 5); see docs/architecture.md");
    std::process::exit(2);
}
