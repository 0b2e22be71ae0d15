//! Reptile (Nichol et al. 2018): initial weights phi meta-learned over other demonstrations,
//! so that fine-tuning on a new one takes a few hundred steps.
//!
//! 250 outer iterations; each trains copies of phi on a meta-batch of 4 tasks (4 of the other
//! demonstrations, multi scheme), 10 inner Adam steps of batch 10 with beta1 = 0, and moves phi
//! towards their average: phi += eps * mean(W - phi), eps annealed linearly from 0.6 to 0.
//! The inner optimiser persists across outer iterations (its second moments carry over, as in
//! the reference implementation); parameters keep their identity so its state stays attached.
//!
//! Meta-learned weights are cached, keyed by the demonstrations used and the options.

use crate::demo::{Demo, hex};
use crate::hand_net::bce;
use crate::model::GraspNet;
use crate::recipe::Job;
use crate::sampler::{Sampler, Scheme, Stream};
use crate::train::TrainError;
use burn::optim::AdamConfig;
use burn::prelude::*;
use rand::SeedableRng;
use rand::seq::index::sample;
use rand_chacha::ChaCha8Rng;
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ReptileOptions {
    pub outer_iterations: usize,
    pub outer_step: f64,
    pub meta_batch: usize,
    pub inner_iterations: usize,
    pub inner_batch: usize,
    pub lr: f64,
}

impl ReptileOptions {
    /// The paper's values.
    pub fn paper() -> Self {
        Self {
            outer_iterations: 250,
            outer_step: 0.6,
            meta_batch: 4,
            inner_iterations: 10,
            inner_batch: 10,
            lr: 1e-3,
        }
    }
}

#[derive(Debug, Clone, Copy)]
pub struct MetaProgress {
    pub iteration: usize,
    pub of: usize,
    pub loss: f32,
}

/// Meta-trains phi over `tasks` (one demonstration each); returns it as a flat vector.
pub fn meta_train(
    tasks: &[Demo],
    opts: &ReptileOptions,
    seed: u64,
    device: &Device,
    stop: &AtomicBool,
    observe: &mut dyn FnMut(MetaProgress),
) -> Result<Vec<f32>, TrainError> {
    let samplers: Vec<Sampler> = (0..tasks.len())
        .map(|i| {
            let others = tasks
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != i)
                .map(|(_, d)| &d.frame)
                .collect();
            let symmetry = crate::recipe::symmetry_of(&tasks[i], true);
            Sampler::new(
                &tasks[i].frame,
                others,
                symmetry,
                Scheme::Multi,
                seed ^ ((i as u64 + 1) * 0x51ed),
            )
        })
        .collect();
    device.seed(seed);
    let mut model = GraspNet::new(device);
    let mut phi = model.flat();
    let mut optim = AdamConfig::new().with_beta_1(0.0).with_epsilon(1e-8).init();
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x6d65_7461);
    let mut draws = vec![0u64; tasks.len()];
    for outer in 0..opts.outer_iterations {
        if stop.load(Ordering::Relaxed) {
            return Err(TrainError::Interrupted(outer));
        }
        let eps = opts.outer_step * (1.0 - outer as f64 / opts.outer_iterations as f64);
        let mut delta = vec![0.0f32; phi.len()];
        let mut loss_sum = 0.0;
        for task in sample(&mut rng, tasks.len(), opts.meta_batch) {
            model = model.with_flat(&phi);
            for _ in 0..opts.inner_iterations {
                let first = draws[task] * opts.inner_batch as u64;
                draws[task] += 1;
                let (inputs, labels) = samplers[task].batch(Stream::Train, first, opts.inner_batch);
                let (value, grads) = crate::step::gradients(&model, &inputs, bce(&labels));
                if !value.is_finite() {
                    return Err(TrainError::Diverged {
                        iteration: outer,
                        loss: value,
                    });
                }
                loss_sum += value;
                model = optim.step(opts.lr, model, grads);
            }
            for (d, (w, p)) in delta.iter_mut().zip(model.flat().iter().zip(&phi)) {
                *d += w - p;
            }
        }
        let scale = (eps / opts.meta_batch as f64) as f32;
        for (p, d) in phi.iter_mut().zip(&delta) {
            *p += scale * d;
        }
        let loss = loss_sum / (opts.meta_batch * opts.inner_iterations) as f32;
        observe(MetaProgress {
            iteration: outer + 1,
            of: opts.outer_iterations,
            loss,
        });
    }
    Ok(phi)
}

/// The cache key: what the meta-learned weights depend on.
pub fn cache_key(tasks: &[Demo], opts: &ReptileOptions, seed: u64) -> String {
    let mut prints: Vec<String> = tasks.iter().map(Demo::fingerprint).collect();
    prints.sort();
    let mut h = Sha256::new();
    for p in &prints {
        h.update(p.as_bytes());
    }
    h.update(serde_json::to_vec(opts).expect("options serialise"));
    h.update(seed.to_le_bytes());
    h.update(crate::VERSION.as_bytes());
    h.update(crate::sampler::LABELS_VERSION.to_le_bytes());
    hex(&h.finalize())[..16].to_string()
}

const MAGIC: &[u8; 8] = b"GNPARAM1";

pub fn save_params(path: &Path, flat: &[f32]) -> anyhow::Result<()> {
    let mut bytes = MAGIC.to_vec();
    bytes.extend((flat.len() as u32).to_le_bytes());
    for v in flat {
        bytes.extend(v.to_le_bytes());
    }
    crate::atomic::write(path, &bytes)
}

pub fn load_params(path: &Path) -> anyhow::Result<Vec<f32>> {
    let bytes = std::fs::read(path).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    anyhow::ensure!(
        bytes.len() >= 12 && &bytes[..8] == MAGIC,
        "{}: not a graspnet parameter file",
        path.display()
    );
    let n = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes")) as usize;
    anyhow::ensure!(
        bytes.len() == 12 + 4 * n,
        "{}: truncated parameter file",
        path.display()
    );
    Ok(bytes[12..]
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes(c.try_into().expect("4 bytes")))
        .collect())
}

/// Reptile's initial weights for a job: from the cache when present, else meta-trained over
/// `others` and cached. Returns them and whether they came from the cache.
pub fn initial_weights(
    job: &Job,
    others: &[Demo],
    device: &Device,
    stop: &AtomicBool,
    observe: &mut dyn FnMut(MetaProgress),
) -> anyhow::Result<(Vec<f32>, bool)> {
    let key = cache_key(others, &job.meta, job.seed);
    let path: Option<PathBuf> = job
        .cache_dir
        .as_ref()
        .map(|d| d.join(format!("reptile-{key}.params")));
    if let Some(p) = path.as_ref().filter(|p| p.exists()) {
        return Ok((load_params(p)?, true));
    }
    let phi = meta_train(others, &job.meta, job.seed, device, stop, observe)?;
    if let Some(p) = &path {
        save_params(p, &phi)?;
    }
    Ok((phi, false))
}
