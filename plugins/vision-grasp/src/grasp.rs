//! The paper's perception for the servo: the frame, turned about its centre by each candidate
//! rotation, through the fully convolutional GraspNet; the highest activation over all maps
//! says where the object is (its map cell, mapped back into the frame) and how it is turned
//! (the rotation whose map it is in). GraspNet is trained to answer only within a few degrees
//! of the demonstrated orientation, so every candidate rotation needs its own map.
//!
//! That whole search runs when the target is not being tracked. Once seen, a step scores only
//! a window around the last sighting (its centre cell on it, moved first as far as the image
//! moved since the last frame: crate::follow), turned by the unrotated view, the last winner's
//! rotation and the half steps beside it (`ServoConfig::tracking_rotations`): a few small
//! windows instead of eleven whole frames. A step that loses the target there looks at the
//! same window at every candidate and half-step rotation (the block has not gone far in a
//! frame; GraspNet answers a turn only within about 5 degrees), then searches
//! the whole frame again, at once; so does one just after the whole search, to place the first
//! window exactly. A window keeps the target down to `keep_floor`, below the floor that finds
//! it (vision_servo). A whole search that saw nothing is followed by one over the rotations half
//! a step off the candidates (then the candidates again, and so on): a block turned midway
//! between two candidates is at the edge of what the network answers to from both. Same frames
//! in the same order, same actions.
//!
//! Configure prepares the inference for the camera's frame size (`frame_size`) on a blank
//! frame, with a first step's windows, so that a pick's first step does not pay what a first
//! use costs (plans, buffers, memory).

use crate::follow::Patch;
use crate::maps::{Inference, Map, Maps};
use crate::meta::ModelMeta;
use crate::net::{Net, Onnx};
use crate::pixels::{Pixels, Window};
use vision_servo::{Candidate, Decision, ServoConfig, decide};

pub struct Grasp {
    maps: Box<dyn Maps>,
    meta: ModelMeta,
    /// Whose maps: "host" or "wasm", and why not the host's when it could have been.
    pub inference: (&'static str, Option<String>),
    servo: ServoConfig,
    rotations: Vec<f32>,
    /// The last sighting: where (frame pixels) and how turned.
    track: Option<Candidate>,
    /// The frame around the last sighting, to find where it went in the next (crate::follow).
    patch: Option<Patch>,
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

/// The host's native inference for a model, where there is one (the component's import).
pub type HostMaps<'a> = &'a dyn Fn(&[u8]) -> Result<Box<dyn Maps>, String>;

impl Grasp {
    /// `config`: the servo's settings (`ServoConfig`), `inference` (`Inference`) and
    /// `frame_size`, YAML.
    pub fn new(model: &[u8], config: &str, host: HostMaps) -> Result<Self, String> {
        let Settings {
            servo,
            inference,
            frame_size,
        } = settings(config)?;
        servo.check().map_err(|e| format!("config: {e}"))?;
        let onnx = Onnx::read(model)?;
        let meta = onnx.meta.clone();
        let (maps, inference): (Box<dyn Maps>, _) = match inference {
            Inference::Wasm => (Box::new(Net::new(onnx)?), ("wasm", None)),
            Inference::Host => (
                host(model).map_err(|e| format!("inference: host: {e}"))?,
                ("host", None),
            ),
            Inference::Auto => match host(model) {
                Ok(maps) => (maps, ("host", None)),
                Err(why) => (Box::new(Net::new(onnx)?), ("wasm", Some(why))),
            },
        };
        let rotations = if meta.rotation_invariant {
            vec![0.0]
        } else {
            servo.rotations()
        };
        let mut grasp = Self {
            maps,
            meta,
            inference,
            servo,
            rotations,
            track: None,
            patch: None,
            misses: 0,
        };
        if let Some((w, h)) = frame_size {
            grasp
                .warm(w, h)
                .map_err(|e| format!("config: frame_size: preparing for {w}x{h} frames: {e}"))?;
        }
        Ok(grasp)
    }

    /// Prepares the inference for `width` x `height` frames, on a blank one, with the windows
    /// a first step asks for: the whole search's, then the refining window's. What a first use
    /// costs once (plans, buffers, memory) is then paid here rather than on a control tick.
    /// Nothing the steps remember changes.
    fn warm(&mut self, width: usize, height: usize) -> Result<(), String> {
        let blank = vec![0u8; 3 * width * height];
        let planes = Pixels::new(&self.meta, width, height, &blank)?;
        let centre = ((width as f32 - 1.0) / 2.0, (height as f32 - 1.0) / 2.0);
        let sighting = Candidate {
            rotation_deg: 0.0,
            score: 0.0,
            u: centre.0,
            v: centre.1,
        };
        self.maps
            .warm(&planes, &self.whole_windows(&planes, self.rotations.clone()))?;
        if self.servo.track_radius_px > 0.0 {
            let windows = self.around_windows(sighting, self.near_turns(0.0));
            self.maps.warm(&planes, &windows)?;
        }
        Ok(())
    }

    pub fn meta(&self) -> &ModelMeta {
        &self.meta
    }

    /// The unrotated activation map of a frame.
    pub fn map(&mut self, width: usize, height: usize, rgb: &[u8]) -> Result<Map, String> {
        let pixels = Pixels::new(&self.meta, width, height, rgb)?;
        let centre = ((width as f32 - 1.0) / 2.0, (height as f32 - 1.0) / 2.0);
        let whole = Window {
            size: (width, height),
            reference: centre,
            at: centre,
            deg: 0.0,
        };
        let mut maps = self.maps.maps(&pixels, &[whole])?;
        maps.pop().ok_or_else(|| "no map".to_string())
    }

    pub fn step(&mut self, width: usize, height: usize, rgb: &[u8]) -> Result<Outcome, String> {
        let planes = Pixels::new(&self.meta, width, height, rgb)?;
        let tracking = self.servo.track_radius_px > 0.0;
        if let Some(mut last) = self.track.take() {
            if let Some(at) = self.patch.take().and_then(|p| p.find(rgb, width, height)) {
                (last.u, last.v) = at;
            }
            // Lost at the turns next to the last, the block is still where it was a frame
            // ago: look there at every turn before looking everywhere.
            for rotations in [self.near_turns(last.rotation_deg), self.every_turn()] {
                let o = self.around(&planes, last, rotations)?;
                if o.decision.seen {
                    self.follow(&o, rgb, width, height);
                    return Ok(o);
                }
            }
        }
        self.patch = None;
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
        self.follow(&refined, rgb, width, height);
        Ok(refined)
    }

    /// Tracks the winner of a step that saw the target, from this frame to the next.
    fn follow(&mut self, o: &Outcome, rgb: &[u8], width: usize, height: usize) {
        let c = o.candidates[o.winner];
        self.track = Some(c);
        self.patch = Patch::cut(rgb, width, height, (c.u, c.v));
    }

    /// Every rotation of the whole frame, turned about its centre: the candidates, or after
    /// an odd number of misses the half steps between them.
    fn whole(&mut self, planes: &Pixels) -> Result<Outcome, String> {
        let rotations = match self.misses % 2 == 1 && self.rotations.len() > 1 {
            true => self.servo.half_step_rotations(),
            false => self.rotations.clone(),
        };
        let candidates = self.scored(planes, &self.whole_windows(planes, rotations))?;
        let (w, h) = (planes.width as u32, planes.height as u32);
        Ok(outcome(decide(&self.servo, &candidates, w, h), candidates))
    }

    /// Each window's best cell on the frame, as a candidate.
    fn scored(&mut self, planes: &Pixels, windows: &[Window]) -> Result<Vec<Candidate>, String> {
        let maps = self.maps.maps(planes, windows)?;
        let frame = (planes.width as f32, planes.height as f32);
        Ok(maps
            .iter()
            .zip(windows)
            .map(|(map, w)| candidate(map, w, frame))
            .collect())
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
        let candidates = self.scored(planes, &self.around_windows(last, rotations))?;
        let (w, h) = (planes.width as u32, planes.height as u32);
        Ok(outcome(
            decide(&self.servo.tracking(), &candidates, w, h),
            candidates,
        ))
    }

    /// The whole frame turned about its centre by each of `rotations`.
    fn whole_windows(&self, planes: &Pixels, rotations: Vec<f32>) -> Vec<Window> {
        let (w, h) = (planes.width, planes.height);
        let centre = ((w as f32 - 1.0) / 2.0, (h as f32 - 1.0) / 2.0);
        rotations
            .into_iter()
            .map(|deg| Window {
                size: (w, h),
                reference: centre,
                at: centre,
                deg,
            })
            .collect()
    }

    /// A window around `last`, its centre cell on it, turned by each of `rotations`.
    fn around_windows(&self, last: Candidate, rotations: Vec<f32>) -> Vec<Window> {
        let m = &self.meta;
        let cells = (self.servo.track_radius_px / m.stride).ceil().max(1.0);
        let side = m.crop_size + 2 * (cells * m.stride) as usize;
        // The window's pixel under its centre cell goes on the last sighting.
        let reference = m.offset + cells * m.stride;
        rotations
            .into_iter()
            .map(|deg| Window {
                size: (side, side),
                reference: (reference, reference),
                at: (last.u, last.v),
                deg,
            })
            .collect()
    }
}

/// What the configure string sets.
struct Settings {
    servo: ServoConfig,
    inference: Inference,
    /// The camera's frame size (width, height), to prepare the inference for; None: not.
    frame_size: Option<(usize, usize)>,
}

/// The cell's wrist camera (and the paper's).
const FRAME_SIZE: (usize, usize) = (640, 480);

/// The largest frame side `frame_size` may name: the host's inference serves no larger.
const MAX_SIDE: usize = 4096;

/// The servo's settings and the plugin's own (`inference`, `frame_size`), from the configure
/// string.
fn settings(config: &str) -> Result<Settings, String> {
    let mut value: serde_yaml::Value = match config.trim().is_empty() {
        true => serde_yaml::Value::Mapping(Default::default()),
        false => serde_yaml::from_str(config).map_err(|e| format!("config: {e}"))?,
    };
    let mut own = |key: &str| value.as_mapping_mut().and_then(|m| m.remove(key));
    let inference = match own("inference") {
        Some(v) => serde_yaml::from_value(v).map_err(|e| format!("config: inference: {e}"))?,
        None => Inference::default(),
    };
    let frame_size = match own("frame_size") {
        Some(v) => serde_yaml::from_value::<Option<(usize, usize)>>(v)
            .map_err(|e| format!("config: frame_size: {e} (give [width, height], or null)"))?,
        None => Some(FRAME_SIZE),
    };
    if let Some((w, h)) = frame_size
        && [w, h].iter().any(|side| !(1..=MAX_SIDE).contains(side))
    {
        return Err(format!(
            "config: frame_size: [{w}, {h}]: each side must be 1..={MAX_SIDE}"
        ));
    }
    let servo = serde_yaml::from_value(value).map_err(|e| format!("config: {e}"))?;
    Ok(Settings {
        servo,
        inference,
        frame_size,
    })
}

/// The best cell of the map of a window turned `deg`, whose pixel `reference` lies on frame
/// point `anchor`: its score and where it is in the frame.
/// The window's best cell whose point lies on the `frame` (width, height): a turned window
/// reaches past the frame's edges, where it shows the frame mirrored (crate::pixels), and a
/// peak there is no place to go to (a search once answered 483 px above a 480-px frame's
/// centre, which the host refuses).
fn candidate(map: &Map, w: &Window, (width, height): (f32, f32)) -> Candidate {
    let at = |i: f32, j: f32| w.frame_point(map.offset + map.stride * j, map.offset + map.stride * i);
    let on_frame = |(u, v): (f32, f32)| (0.0..=width - 1.0).contains(&u) && (0.0..=height - 1.0).contains(&v);
    let values: Vec<f32> = (0..map.values.len())
        .map(
            |k| match on_frame(at((k / map.cols) as f32, (k % map.cols) as f32)) {
                true => map.values[k],
                false => 0.0,
            },
        )
        .collect();
    let (i, j) = peak(&values, map.rows, map.cols);
    // (The refinement between cells may reach half a cell past an edge cell.)
    let (u, v) = at(i, j);
    Candidate {
        rotation_deg: w.deg,
        score: values.iter().copied().fold(0.0, f32::max),
        u: u.clamp(0.0, width - 1.0),
        v: v.clamp(0.0, height - 1.0),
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
