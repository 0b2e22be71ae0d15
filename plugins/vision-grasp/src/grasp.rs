//! The paper's perception for the servo: the frame, turned about its centre by each candidate
//! rotation, through the fully convolutional GraspNet; the highest activation over all maps
//! says where the object is (its map cell, mapped back into the frame) and how it is turned
//! (the rotation whose map it is in). GraspNet is trained to answer only within a few degrees
//! of the demonstrated orientation, so every candidate rotation needs its own map.
//!
//! That whole search runs when the target is not being tracked. Once seen, a step scores only
//! a window around the last sighting (its centre cell on it), turned by the unrotated view and
//! the rotations next to the last winner (`ServoConfig::tracking_rotations`): a few small
//! windows instead of eleven whole frames. A step that loses the target there looks at the
//! same window at every candidate and half-step rotation (the block has not gone far in a
//! frame; GraspNet answers a turn only within about 5 degrees), then searches
//! the whole frame again, at once; so does one just after the whole search, to place the first
//! window exactly. A window keeps the target down to `keep_floor`, below the floor that finds
//! it (vision_servo). A whole search that saw nothing is followed by one over the rotations half
//! a step off the candidates (then the candidates again, and so on): a block turned midway
//! between two candidates is at the edge of what the network answers to from both. Same frames
//! in the same order, same actions.

use crate::meta::ModelMeta;
use crate::net::Net;
use crate::pixels::{Pixels, Window};
use vision_servo::{Candidate, Decision, ServoConfig, decide};

pub struct Grasp {
    net: Net,
    servo: ServoConfig,
    rotations: Vec<f32>,
    /// The last sighting: where (frame pixels) and how turned.
    track: Option<Candidate>,
    /// Whole searches in a row that saw nothing.
    misses: usize,
}

/// A step's outcome: the controller's decision, the candidate rotations, the winner's index.
pub struct Outcome {
    pub decision: Decision,
    pub rotations: Vec<f32>,
    pub winner: usize,
    candidates: Vec<Candidate>,
}

impl Grasp {
    pub fn new(model: &[u8], config: &str) -> Result<Self, String> {
        let servo: ServoConfig = if config.trim().is_empty() {
            ServoConfig::default()
        } else {
            serde_yaml::from_str(config).map_err(|e| format!("config: {e}"))?
        };
        servo.check().map_err(|e| format!("config: {e}"))?;
        let net = Net::from_onnx(model)?;
        let rotations = if net.meta.rotation_invariant {
            vec![0.0]
        } else {
            servo.rotations()
        };
        Ok(Self {
            net,
            servo,
            rotations,
            track: None,
            misses: 0,
        })
    }

    pub fn meta(&self) -> &ModelMeta {
        &self.net.meta
    }

    /// The unrotated activation map of a frame: (values, rows, columns).
    pub fn map(
        &mut self,
        width: usize,
        height: usize,
        rgb: &[u8],
    ) -> Result<(Vec<f32>, usize, usize), String> {
        let planes = Pixels::new(&self.net.meta, width, height, rgb)?.planes();
        self.net.run(&planes.data, [1, 3, height, width])
    }

    pub fn step(&mut self, width: usize, height: usize, rgb: &[u8]) -> Result<Outcome, String> {
        let planes = Pixels::new(&self.net.meta, width, height, rgb)?;
        let tracking = self.servo.track_radius_px > 0.0;
        if let Some(last) = self.track.take() {
            // Lost at the turns next to the last, the block is still where it was a frame
            // ago: look there at every turn before looking everywhere.
            for rotations in [self.near_turns(last.rotation_deg), self.every_turn()] {
                let o = self.around(&planes, last, rotations)?;
                if o.decision.seen {
                    self.track = Some(o.candidates[o.winner]);
                    return Ok(o);
                }
            }
        }
        let whole = self.whole(&planes)?;
        self.misses = if whole.decision.seen { 0 } else { self.misses + 1 };
        if !(tracking && whole.decision.seen) {
            return Ok(whole);
        }
        let best = whole.candidates[whole.winner];
        let refined = self.around(&planes, best, self.near_turns(best.rotation_deg))?;
        if !refined.decision.seen {
            return Ok(whole);
        }
        self.track = Some(refined.candidates[refined.winner]);
        Ok(refined)
    }

    /// Every rotation of the whole frame, turned about its centre: the candidates, or after
    /// an odd number of misses the half steps between them.
    fn whole(&mut self, planes: &Pixels) -> Result<Outcome, String> {
        let (w, h) = (planes.width, planes.height);
        let centre = ((w as f32 - 1.0) / 2.0, (h as f32 - 1.0) / 2.0);
        let rotations = match self.misses % 2 == 1 && self.rotations.len() > 1 {
            true => self.servo.half_step_rotations(),
            false => self.rotations.clone(),
        };
        let mut candidates = Vec::with_capacity(rotations.len());
        let unrotated = planes.planes();
        let mut turned = Vec::new();
        for &deg in &rotations {
            let input = if deg == 0.0 {
                &unrotated.data
            } else {
                turned.clear();
                let window = Window {
                    size: (w, h),
                    reference: centre,
                    at: centre,
                    deg,
                };
                unrotated.window_into(&window, &mut turned);
                &turned
            };
            let (map, rows, cols) = self.net.run(input, [1, 3, h, w])?;
            candidates.push(self.candidate(&map, rows, cols, centre, centre, deg));
        }
        Ok(outcome(
            decide(&self.servo, &candidates, w as u32, h as u32),
            candidates,
        ))
    }

    /// The tracking rotations next to a sighting turned `deg`.
    fn near_turns(&self, deg: f32) -> Vec<f32> {
        match self.rotations.len() > 1 {
            true => self.servo.tracking_rotations(deg),
            false => vec![0.0],
        }
    }

    /// Every candidate rotation and every half step between them, the unrotated view first.
    fn every_turn(&self) -> Vec<f32> {
        match self.rotations.len() > 1 {
            true => self.servo.every_rotation(),
            false => vec![0.0],
        }
    }

    /// A window around the last sighting, turned by each of `rotations` (0 first).
    fn around(&mut self, planes: &Pixels, last: Candidate, rotations: Vec<f32>) -> Result<Outcome, String> {
        let m = &self.net.meta;
        let cells = (self.servo.track_radius_px / m.stride).ceil().max(1.0);
        let side = m.crop_size + 2 * (cells * m.stride) as usize;
        // The window's pixel under its centre cell goes on the last sighting.
        let reference = m.offset + cells * m.stride;
        let windows: Vec<Window> = rotations
            .iter()
            .map(|&deg| Window {
                size: (side, side),
                reference: (reference, reference),
                at: (last.u, last.v),
                deg,
            })
            .collect();
        let region = planes.for_windows(&windows);
        // One window per run: tract 0.23 runs a batch of n windows several times slower than n
        // single runs (measured: 3 x 176 px, 6.6 ms batched, 3.4 ms one by one).
        let mut input = Vec::with_capacity(3 * side * side);
        let mut candidates = Vec::with_capacity(windows.len());
        for window in &windows {
            input.clear();
            region.window_into(window, &mut input);
            let (map, rows, cols) = self.net.run(&input, [1, 3, side, side])?;
            let r = (reference, reference);
            candidates.push(self.candidate(&map, rows, cols, r, window.at, window.deg));
        }
        let (w, h) = (planes.width as u32, planes.height as u32);
        Ok(outcome(
            decide(&self.servo.tracking(), &candidates, w, h),
            candidates,
        ))
    }

    /// The best cell of the map of a window turned `deg`, whose pixel `reference` lies on frame
    /// point `anchor`: its score and where it is in the frame.
    fn candidate(
        &self,
        map: &[f32],
        rows: usize,
        cols: usize,
        reference: (f32, f32),
        anchor: (f32, f32),
        deg: f32,
    ) -> Candidate {
        let (offset, stride) = (self.net.meta.offset, self.net.meta.stride);
        let (i, j) = peak(map, rows, cols);
        let (dx, dy) = (
            offset + stride * j - reference.0,
            offset + stride * i - reference.1,
        );
        let (s, c) = deg.to_radians().sin_cos();
        Candidate {
            rotation_deg: deg,
            score: map.iter().copied().fold(0.0, f32::max),
            u: anchor.0 + c * dx + s * dy,
            v: anchor.1 - s * dx + c * dy,
        }
    }
}

fn outcome(decision: Decision, candidates: Vec<Candidate>) -> Outcome {
    Outcome {
        winner: decision.winner,
        rotations: candidates.iter().map(|c| c.rotation_deg).collect(),
        decision,
        candidates,
    }
}

/// The map's maximum, refined between cells by a parabola through it and its neighbours on
/// each axis: (row, column), fractional.
pub fn peak(map: &[f32], rows: usize, cols: usize) -> (f32, f32) {
    let best = (0..map.len())
        .max_by(|&a, &b| map[a].total_cmp(&map[b]))
        .unwrap_or(0);
    let (i, j) = (best / cols, best % cols);
    let at = |i: usize, j: usize| map[i * cols + j];
    let fit = |a: f32, b: f32, c: f32| {
        let den = a - 2.0 * b + c;
        if den < 0.0 {
            (0.5 * (a - c) / den).clamp(-0.5, 0.5)
        } else {
            0.0
        }
    };
    let di = if i > 0 && i + 1 < rows {
        fit(at(i - 1, j), at(i, j), at(i + 1, j))
    } else {
        0.0
    };
    let dj = if j > 0 && j + 1 < cols {
        fit(at(i, j - 1), at(i, j), at(i, j + 1))
    } else {
        0.0
    };
    (i as f32 + di, j as f32 + dj)
}
