//! ONNX Runtime's nine-plane batch as a child process (plugins/benches/ort_perception.py
//! --serve) that runs one batch when asked: each of the bench's samples is timed beside one of
//! its batches, so that both see the same load. This machine is shared, and its speed drifts
//! by a third within seconds: a reference timed a minute apart can move a ratio by as much.

use anyhow::Context;
use std::io::{BufRead, BufReader, Lines, Write};
use std::path::Path;
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};

pub struct Reference {
    child: Child,
    ask: ChildStdin,
    answers: Lines<BufReader<ChildStdout>>,
}

impl Reference {
    /// Starts `python script model --serve` and waits until its session is ready.
    pub fn start(python: &Path, script: &Path, model: &Path) -> anyhow::Result<Self> {
        let mut child = Command::new(python)
            .arg(script)
            .arg(model)
            .arg("--serve")
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .spawn()
            .with_context(|| format!("starting {}", script.display()))?;
        let ask = child.stdin.take().context("its stdin")?;
        let mut answers = BufReader::new(child.stdout.take().context("its stdout")?).lines();
        let first = answers.next().context("it exited before it was ready")??;
        anyhow::ensure!(first == "ready", "it said {first:?}, not \"ready\"");
        Ok(Self { child, ask, answers })
    }

    /// Two batches, back to back as the bench's own samples are: the second's milliseconds.
    pub fn sample(&mut self) -> anyhow::Result<f64> {
        self.batch()?;
        self.batch()
    }

    fn batch(&mut self) -> anyhow::Result<f64> {
        writeln!(self.ask, "run")?;
        let line = self.answers.next().context("the reference exited")??;
        line.trim()
            .parse()
            .with_context(|| format!("the reference said {line:?}"))
    }
}

impl Drop for Reference {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}
