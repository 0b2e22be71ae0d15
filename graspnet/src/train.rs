//! The training loop shared by every recipe: Adam on binary cross-entropy, batches generated one
//! ahead on another thread while the current one trains.

use crate::hand_net::bce;
use crate::model::{CROP, GraspNet};
use crate::sampler::{Sampler, Stream};
use burn::optim::AdamConfig;
use burn::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};

#[derive(Debug, Clone)]
pub struct TrainOptions {
    pub iterations: usize,
    pub batch: usize,
    pub lr: f64,
    /// Adam's beta1 (0.9 normally; Reptile's inner loop uses 0: no momentum).
    pub beta1: f32,
    /// Measure validation accuracy every this many iterations (and at the end).
    pub validate_every: usize,
    /// Mine hard negatives on the target's frame every this many iterations (crate::hard;
    /// beyond the paper), and draw training negatives around them from then on.
    pub mine_every: Option<usize>,
    /// With mining: after the last iteration, while the model still fails the check
    /// (crate::verify), mine and train `mine_every` iterations more, at most this many times.
    pub polish_rounds: usize,
}

impl TrainOptions {
    /// The paper's recipe: 512 iterations of 64, Adam with lr 0.001.
    pub fn paper() -> Self {
        Self {
            iterations: 512,
            batch: 64,
            lr: 1e-3,
            beta1: 0.9,
            validate_every: 32,
            mine_every: None,
            polish_rounds: 0,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CurvePoint {
    pub iteration: usize,
    pub accuracy: f64,
}

/// One mining of hard negatives (crate::hard): when, how many places of the target's frame
/// and the highest score, and the same for the other frames.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Mining {
    pub iteration: usize,
    pub places: usize,
    pub top: f32,
    #[serde(default)]
    pub elsewhere: usize,
    #[serde(default)]
    pub elsewhere_top: f32,
}

/// What happens while training, for progress bars.
#[derive(Debug, Clone, Copy)]
pub enum Progress {
    Step {
        iteration: usize,
        of: usize,
        loss: f32,
    },
    Validated {
        iteration: usize,
        accuracy: f64,
    },
    /// Hard negatives mined.
    Mined(Mining),
}

#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    #[error("interrupted at iteration {0}; nothing was written")]
    Interrupted(usize),
    #[error("the loss became {loss} at iteration {iteration}; training diverged, nothing was written")]
    Diverged { iteration: usize, loss: f32 },
}

pub struct Trained {
    pub model: GraspNet,
    /// Iterations trained: the recipe's, and any polishing after them.
    pub iterations: usize,
    pub curve: Vec<CurvePoint>,
    pub mined: Vec<Mining>,
    pub final_loss: f32,
    /// The check's verdict on this model where training checked it and it passed (on the
    /// frames it learns from, unnamed: a pass names none).
    pub passed: Option<crate::verify::Verdict>,
}

/// The learning rate while polishing, against the recipe's.
const POLISH_LR: f64 = 0.3;

/// Crops evaluated at a time on a device other than the CPU.
const CHUNK: usize = 64;

/// The network's logit for each of `crops` (`[n, 3, CROP, CROP]`), without gradients.
fn logits(model: &GraspNet, crops: &[f32], device: &Device) -> Vec<f32> {
    if *device == Device::flex() {
        return crate::hand_net::logits(&model.flat(), crops);
    }
    let model = model.valid();
    let device = device.clone().without_autodiff();
    let mut out = Vec::with_capacity(crops.len() / (3 * CROP * CROP));
    for chunk in crops.chunks(CHUNK * 3 * CROP * CROP) {
        let n = chunk.len() / (3 * CROP * CROP);
        let x = Tensor::<4>::from_data(TensorData::new(chunk.to_vec(), [n, 3, CROP, CROP]), &device);
        out.extend(crate::model::to_vec(model.forward(x)));
    }
    out
}

/// The network's probability for each sample of a batch of crops (inputs `[n, 3, CROP, CROP]`).
pub fn probabilities(model: &GraspNet, inputs: Vec<f32>, device: &Device) -> Vec<f32> {
    let sigmoid = |z: f32| 1.0 / (1.0 + (-z).exp());
    logits(model, &inputs, device).into_iter().map(sigmoid).collect()
}

fn right_answers(logits: &[f32], labels: &[f32]) -> usize {
    logits
        .iter()
        .zip(labels)
        .filter(|(z, l)| (**z > 0.0) == (**l > 0.5))
        .count()
}

/// Fraction of `count` samples of a stream (half positive, half negative) the model gets right.
pub fn accuracy(model: &GraspNet, sampler: &Sampler, stream: Stream, count: usize, device: &Device) -> f64 {
    let mut right = 0;
    let mut first = 0;
    while first < count {
        let n = CHUNK.min(count - first);
        let (crops, labels) = sampler.batch(stream, first as u64, n);
        right += right_answers(&logits(model, &crops, device), &labels);
        first += n;
    }
    right as f64 / count as f64
}

/// Samples drawn once and scored again and again: the validation set, 400 samples at every
/// 32nd iteration.
pub struct Drawn {
    crops: Vec<f32>,
    labels: Vec<f32>,
}

impl Drawn {
    pub fn new(sampler: &Sampler, stream: Stream, count: usize) -> Self {
        let (crops, labels) = sampler.batch(stream, 0, count);
        Self { crops, labels }
    }

    /// Fraction of the samples the model gets right.
    pub fn accuracy(&self, model: &GraspNet, device: &Device) -> f64 {
        let right = right_answers(&logits(model, &self.crops, device), &self.labels);
        right as f64 / self.labels.len() as f64
    }
}

/// Mines the model's mistakes on the target's frame and the other frames, and has the sampler
/// draw negatives around them from now on.
fn mine(
    model: &GraspNet,
    sampler: &Sampler,
    device: &Device,
    iteration: usize,
    kept: &mut Vec<(usize, crate::sampler::Place)>,
) -> Mining {
    let hard = crate::hard::mine(model, sampler, device);
    let elsewhere = crate::hard::mine_elsewhere(model, sampler);
    // The network's mistakes now, not every one it ever made: kept, the places of the first
    // mining made the red cube's model miss the cube in 22 of 40 held-out scenes
    // (docs/graspnet.md).
    let keep = hard.iter().take(crate::hard::KEEP);
    sampler.set_hard(keep.map(|h| (h.centre, h.angle)).collect());
    // The other frames' mistakes, though, are kept from mining to mining (the newest first,
    // up to `KEEP_ELSEWHERE`): far from the target, they crowd out nothing near it, and
    // without them a model's false answers there came back as it trained on.
    let new: Vec<_> = elsewhere
        .iter()
        .take(crate::hard::KEEP)
        .map(|(k, h)| (*k, (h.centre, h.angle)))
        .collect();
    kept.splice(0..0, new);
    kept.truncate(crate::hard::KEEP_ELSEWHERE);
    sampler.set_hard_elsewhere(kept.clone());
    Mining {
        iteration,
        places: hard.len(),
        top: hard.first().map_or(0.0, |h| h.score),
        elsewhere: elsewhere.len(),
        elsewhere_top: elsewhere.first().map_or(0.0, |h| h.1.score),
    }
}

/// The check after training (crate::verify) on the frames the model learns from (the single
/// recipe: its own only).
fn check(model: &GraspNet, sampler: &Sampler) -> crate::verify::Verdict {
    let others: Vec<(&str, &crate::frame::Frame)> = sampler.elsewhere().map(|(f, _)| ("", f)).collect();
    crate::verify::verify_frames(&model.flat(), ("", sampler.target()), &others, sampler.symmetry())
}

/// Trains `model` on `sampler`'s training stream, validating on `validation` (the multi scheme,
/// 200 + 200 samples).
pub fn train(
    device: &Device,
    model: GraspNet,
    sampler: &Sampler,
    validation: &Sampler,
    opts: &TrainOptions,
    stop: &AtomicBool,
    observe: &mut dyn FnMut(Progress),
) -> Result<Trained, TrainError> {
    let mut optim = AdamConfig::new()
        .with_beta_1(opts.beta1)
        .with_epsilon(1e-8)
        .init();
    let validation = Drawn::new(validation, Stream::Validation, 400);
    let mut curve = vec![CurvePoint {
        iteration: 0,
        accuracy: validation.accuracy(&model, device),
    }];
    let mut final_loss = f32::NAN;
    let mut mined = Vec::new();
    let mut model = model;
    // Phases between minings: each draws its batches one ahead on another thread, and the
    // sampler's hard negatives change only between phases, so samples stay deterministic.
    let mut first = 0;
    let mut end = opts.iterations;
    let mut polished = 0;
    let mut kept = Vec::new();
    let mut passed = None;
    while first < end {
        let last = match opts.mine_every {
            Some(every) if first > 0 => {
                let m = mine(&model, sampler, device, first, &mut kept);
                mined.push(m);
                observe(Progress::Mined(m));
                (first + every).min(end)
            }
            Some(every) => every.min(end),
            None => end,
        };
        model = std::thread::scope(|scope| {
            let mut model = model;
            let (tx, rx) = std::sync::mpsc::sync_channel(2);
            // Used batches go back to the sample thread to be drawn into again.
            let (give_back, used) = std::sync::mpsc::channel::<Vec<f32>>();
            scope.spawn(move || {
                for it in first..last {
                    let mut inputs = used.try_recv().unwrap_or_default();
                    let first = (it * opts.batch) as u64;
                    let labels = sampler.batch_into(Stream::Train, first, opts.batch, &mut inputs);
                    if tx.send((inputs, labels)).is_err() {
                        return;
                    }
                }
            });
            for it in first..last {
                if stop.load(Ordering::Relaxed) {
                    return Err(TrainError::Interrupted(it));
                }
                let (inputs, labels) = rx.recv().expect("the sample thread runs as long as training");
                let (value, grads) = crate::step::gradients(&model, &inputs, bce(&labels));
                // The sample thread may have finished its last batch and gone.
                let _ = give_back.send(inputs);
                if !value.is_finite() {
                    return Err(TrainError::Diverged {
                        iteration: it,
                        loss: value,
                    });
                }
                // Past the recipe's iterations, polishing: smaller steps, so that fixing one
                // false answer does not make the next.
                let lr = match it < opts.iterations {
                    true => opts.lr,
                    false => opts.lr * POLISH_LR,
                };
                model = optim.step(lr, model, grads);
                final_loss = value;
                observe(Progress::Step {
                    iteration: it + 1,
                    of: end,
                    loss: value,
                });
                if (it + 1) % opts.validate_every == 0 || it + 1 == end {
                    let a = validation.accuracy(&model, device);
                    curve.push(CurvePoint {
                        iteration: it + 1,
                        accuracy: a,
                    });
                    observe(Progress::Validated {
                        iteration: it + 1,
                        accuracy: a,
                    });
                }
            }
            Ok(model)
        })?;
        first = last;
        // Only a training long enough to have mined once is polished: a short look (a test's
        // few iterations) stays as short as asked.
        if let Some(every) = opts.mine_every
            && first == end
            && opts.iterations > every
            && polished < opts.polish_rounds
        {
            let verdict = check(&model, sampler);
            if verdict.passed() {
                passed = Some(verdict);
            } else {
                // The model as it would be written still answers where it must not: its
                // mistakes are mined at the next phase's start, and it trains on them.
                end += every;
                polished += 1;
            }
        }
    }
    // The caller's sampler is left as it came.
    sampler.set_hard(Vec::new());
    sampler.set_hard_elsewhere(Vec::new());
    Ok(Trained {
        model,
        iterations: end,
        curve,
        mined,
        final_loss,
        passed,
    })
}
