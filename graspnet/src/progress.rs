//! Progress bars for a training job (meta-training, then training), with loss and validation
//! accuracy: what `graspnet train` and the host's train skill show.

use crate::recipe::JobProgress;
use crate::train::Progress;
use indicatif::{ProgressBar, ProgressStyle};

/// A bar labelled `what`, with position, message, elapsed time and eta.
pub fn bar(len: u64, what: &str) -> ProgressBar {
    let b = ProgressBar::new(len);
    b.set_style(
        ProgressStyle::with_template(&format!(
            "{what:>8} [{{bar:30}}] {{pos}}/{{len}} {{msg}} ({{elapsed}}, eta {{eta}})"
        ))
        .expect("valid template")
        .progress_chars("=> "),
    );
    b
}

pub struct Bars {
    meta: ProgressBar,
    train: ProgressBar,
    loss: f32,
    accuracy: f64,
}

impl Bars {
    /// `meta_iterations`: the outer iterations of Reptile (the bar stays empty otherwise).
    pub fn new(meta_iterations: usize) -> Self {
        Self {
            meta: bar(meta_iterations as u64, "meta"),
            train: bar(0, "train"),
            loss: f32::NAN,
            accuracy: f64::NAN,
        }
    }

    pub fn observe(&mut self, p: JobProgress) {
        match p {
            JobProgress::Meta(m) => {
                self.meta.set_position(m.iteration as u64);
                self.meta.set_message(format!("loss {:.3}", m.loss));
            }
            JobProgress::Train(Progress::Step { iteration, of, loss }) => {
                self.train.set_length(of as u64);
                self.train.set_position(iteration as u64);
                self.loss = loss;
                self.train
                    .set_message(format!("loss {:.3} val {:.3}", self.loss, self.accuracy));
            }
            JobProgress::Train(Progress::Validated { accuracy, .. }) => self.accuracy = accuracy,
            JobProgress::Train(Progress::Mined(m)) => self.train.println(format!(
                "   hard negatives at iteration {}: {} places, the highest {:.2}; {} in the other frames, the highest {:.2}",
                m.iteration, m.places, m.top, m.elsewhere, m.elsewhere_top
            )),
            JobProgress::Checked {
                attempt,
                seed,
                parallax,
                passed,
                mistakes,
                worst,
            } => {
                let views = if parallax { "" } else { ", from straight above" };
                self.train.println(match passed {
                    true => format!(
                        "   checked (attempt {attempt}, seed {seed}{views}): finds its target and nothing else"
                    ),
                    false => format!(
                        "   checked (attempt {attempt}, seed {seed}{views}): FAILED, {mistakes} wrong cells, the worst {worst:.2}"
                    ),
                })
            }
        }
    }

    pub fn finish(&self) {
        self.meta.finish_and_clear();
        self.train.finish();
    }
}
