//! Hard negatives (beyond the paper): where the part-trained network answers "target" on its
//! own demonstration frame, though the labels say it is not.
//!
//! Why: the paper's network averages its features over the crop, so it knows little of where
//! in the crop a feature is. A crop of the orange cross shifted 24 px along an arm, or 67 px
//! down (its lower arm at the top, the half cylinder's shadow at the bottom) scored 0.99 and
//! 1.00 after 512 iterations, on the demonstration frame itself; in held-out scenes the same
//! places won the first search (docs/graspnet.md). Random negatives land on such places
//! rarely (the offset and the turn must both be right). So training looks for them: the
//! frame is turned through every `STEP` degrees, the network's map of each turned frame read,
//! and every cell the labels call a negative that scores above `FLOOR` becomes a place the
//! sampler draws negatives around (crate::sampler, `set_hard`).
//! The classic bootstrapping of detector training (hard negative mining), on one frame.
//! It took the cross's held-out first answers from 14 to 39 of 40; how is not settled: the
//! places themselves are learnt only slowly (docs/graspnet.md).

use crate::map::ActivationMap;
use crate::model::GraspNet;
use crate::sampler::Sampler;
use burn::prelude::*;
use rayon::prelude::*;

/// Turns of the frame the network is read at: the rotation search's 10-degree step, all round.
pub const STEP: f32 = 10.0;
/// A negative that scores above this is a hard one.
pub const FLOOR: f32 = 0.5;
/// How far past the margins (px, and degrees) a place must lie to count.
pub const CLEAR: f32 = 8.0;
/// Training draws around at most this many places, the highest-scoring (of the target's
/// frame, and as many of the other frames).
pub const KEEP: usize = 256;
/// The other frames' places are kept over minings, up to this many.
pub const KEEP_ELSEWHERE: usize = 1024;
/// Turns the other frames are read at: coarser than the target's own (nine frames, not one),
/// fine enough that a place found at one is within reach of the draws around it.
pub const ELSEWHERE_STEP: f32 = 20.0;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HardNegative {
    /// Frame point and turn of the crop that the cell sees.
    pub centre: (f32, f32),
    pub angle: f32,
    pub score: f32,
}

/// Every hard negative of the sampler's target frame under `model`, highest score first.
pub fn mine(model: &GraspNet, sampler: &Sampler, device: &Device) -> Vec<HardNegative> {
    let frame = sampler.target();
    let turns = (360.0 / STEP).round() as usize;
    // One turn per task, collected in turn order: the same list however rayon splits it.
    let per_turn: Vec<Vec<HardNegative>> = (0..turns)
        .into_par_iter()
        .map(|k| {
            let angle = crate::symmetry::wrap(-180.0 + STEP * k as f32);
            let map = ActivationMap::of(model, &frame.turned(angle), device);
            let mut found = Vec::new();
            for i in 0..map.height {
                for j in 0..map.width {
                    let score = map.at(i, j);
                    let centre = frame.point_of_turned(angle, ActivationMap::cell_centre(i, j));
                    if score > FLOOR && sampler.is_clearly_negative(centre, angle, CLEAR) {
                        found.push(HardNegative { centre, angle, score });
                    }
                }
            }
            found
        })
        .collect();
    let mut found: Vec<HardNegative> = per_turn.into_iter().flatten().collect();
    found.sort_by(|a, b| b.score.total_cmp(&a.score));
    found
}

/// Hard negatives of the other demonstrations' frames (when the sampler draws negatives from
/// them, `Sampler::with_table_elsewhere`): every cell above `FLOOR` not near anything of the
/// target's colour, with the index of its frame among the others, highest score first. These
/// are what the target's frame cannot show: other blocks' shadows, other strips of the grain,
/// the bins (crate::verify reads the same places after training).
pub fn mine_elsewhere(model: &GraspNet, sampler: &Sampler) -> Vec<(usize, HardNegative)> {
    let flat = model.flat();
    {
        let frames: Vec<_> = sampler.elsewhere().collect();
        let turns = (360.0 / ELSEWHERE_STEP).round() as usize;
        let jobs: Vec<(usize, f32)> = (0..frames.len())
            .flat_map(|k| {
                (0..turns).map(move |t| (k, crate::symmetry::wrap(-180.0 + ELSEWHERE_STEP * t as f32)))
            })
            .collect();
        let per_job: Vec<Vec<(usize, HardNegative)>> = jobs
            .par_iter()
            .map(|&(k, angle)| {
                let (frame, seen) = frames[k];
                let map = ActivationMap::of_params(&flat, &frame.turned(angle));
                let mut found = Vec::new();
                for i in 0..map.height {
                    for j in 0..map.width {
                        let score = map.at(i, j);
                        let centre = frame.point_of_turned(angle, ActivationMap::cell_centre(i, j));
                        if score > FLOOR && !seen.may_be_target(centre) {
                            found.push((k, HardNegative { centre, angle, score }));
                        }
                    }
                }
                found
            })
            .collect();
        let mut found: Vec<(usize, HardNegative)> = per_job.into_iter().flatten().collect();
        found.sort_by(|a, b| b.1.score.total_cmp(&a.1.score));
        found
    }
}
