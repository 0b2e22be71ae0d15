//! Training and test samples generated from demonstration frames, on the fly.
//!
//! Labels (docs/graspnet.md):
//! - positive: the target frame's centre crop, turned uniformly within +-3 degrees of an
//!   orientation that looks as demonstrated (0, or a symmetric angle), its centre shifted
//!   uniformly within +-`POSITIVE_SHIFT` px on each axis (beyond the paper: the servo reads a
//!   map with an 8 px stride, and a network trained on exact centre crops answers only within
//!   about 2.5 px of a cell, leaving most positions unseen; docs/graspnet.md);
//! - negative: a crop at least `POSITION_MARGIN` px off the centre, or turned at least
//!   `ROTATION_MARGIN` degrees from every such orientation, so no negative is visually a
//!   positive. The mix (fractions of negatives):
//!   far (anywhere, any turn) 35%, near miss (8-24 px off, turned like a positive) 20%,
//!   partly in view (40-90 px off) 15%, turned (centred, 8-18 degrees) 15%, turned far
//!   (0-40 px off, any turn beyond the margin) 15%;
//!   with the multi scheme `OTHER_SHARE` of the negatives are instead other objects (the paper:
//!   their positives), any part of them within `OTHER_SHIFT` px of their centre, turned any
//!   way, look-alikes (by colour, crate::likeness) drawn more often (beyond the paper: the
//!   rotation search shows the network every object at every turn).
//! - hard negatives (beyond the paper; `set_hard`, crate::hard): once training has mined where
//!   the part-trained network answers "target" on its own frame against these labels,
//!   `HARD_SHARE` of the target's training negatives are drawn around those places (within
//!   `HARD_JITTER` px and degrees), still subject to the margins above;
//! - with `with_table_elsewhere` (beyond the paper; on in training by default): `ELSEWHERE_SHARE`
//!   of the far negatives are cut from the other demonstrations' frames instead, anywhere but
//!   near something of the target's colour (crate::seen: where the target may lie in them).
//!   The target's frame shows a few hand-widths of the table; a pick's first view shows up to
//!   8 cm more of it in any direction, which only the other frames show, and a model that had
//!   never been told that their grain is not the target took a strip of it for the orange
//!   cross in every pick (docs/evaluation.md);
//!   Hard negatives are mined on those frames too (`set_hard_elsewhere`): the part-trained
//!   network's answers there on other blocks' shadows and strips of grain;
//! - every sample: brightness and contrast factors uniform in [0.5, 1.5];
//! - with `with_relight` (an option, off by default: it did not pay on held-out scenes,
//!   docs/graspnet.md), training samples of the target near its centre (positives, near
//!   misses, partly in view, turned): `RELIT_SHARE` of them with the light turned uniformly
//!   within +-`LIGHT_TURN` degrees (crate::relight: the cell's light does not turn with the
//!   block, so its shadow should not be part of the target). Validation and test keep the
//!   paper's scheme.
//! - with `with_parallax` (beyond the paper; an option of training): `PARALLAX_SHARE` of
//!   the training samples, of every frame and every kind, drawn as a camera off to one side
//!   sees the frame (crate::parallax: the top face where it was, the base and the table
//!   shifted towards the view's centre, the walls between them showing): a view up to
//!   `VIEW_REACH` px from the object, its top standing out `LEAN` of that from its base, the
//!   walls at `WALL_SHADE` of the top's brightness. The demonstration is taken from straight
//!   above the object, a pick's first view is not, and every first answer the models got
//!   wrong on the development scenes had the block 96 px or more off the view's centre.
//!
//! Each sample is drawn from its own ChaCha8 stream keyed by (seed, stream, index), so the
//! same seed gives the same samples in any order and on any number of threads.

use crate::frame::{Frame, brightness_contrast, crop_into};
use crate::model::{CROP, PIXEL_MEAN, PIXEL_STD};
use crate::parallax::Parallax;
use crate::relight::Relight;
use crate::seen::Seen;
use crate::symmetry::Symmetry;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use std::sync::{Arc, RwLock};

/// Bumped whenever what a sample is changes (2: shifted positives; 3: shifted and turned other
/// objects; 4: turned far negatives off the centre too), so that weights cached from other
/// samples (Reptile's meta-weights) are not reused. Not for views from off to one side:
/// meta-training never draws them, and the samples it draws are the same as before.
pub const LABELS_VERSION: u32 = 4;
pub const POSITIVE_ROTATION: f32 = 5.0;
/// The paper's positives: turned within +-3 degrees, not shifted.
pub const PAPER_ROTATION: f32 = 3.0;
/// With the plugin's 8 px map every position lies within 4 px of a cell on each axis; a
/// network shifted by this much still answers there (4 px made training too slow to settle).
pub const POSITIVE_SHIFT: f32 = 4.0;
pub const POSITION_MARGIN: f32 = 8.0;
pub const ROTATION_MARGIN: f32 = 8.0;
const NEAR_MISS: (f32, f32) = (8.0, 24.0);
const PARTIAL: (f32, f32) = (40.0, 90.0);
const TURNED: (f32, f32) = (8.0, 18.0);
/// How far off the centre turned-far negatives lie: up to where partly-in-view ones begin.
/// The rotation search shows the network every part of the target at every turn; centred
/// only, the parts of a turned block near its centre were never negatives (a star turned 36
/// degrees answered 0.97 on the notch between its two upper points, and was grasped there).
const TURNED_FAR: (f32, f32) = (0.0, 40.0);
/// How far off another object's centre its negatives may lie: within its own extent, short
/// of where its demonstration frame shows other blocks (taught 8.5 cm, ~100 px, apart).
const OTHER_SHIFT: f32 = 40.0;
/// The fraction of negatives that are other objects (multi scheme).
const OTHER_SHARE: f32 = 0.4;
/// The share of training samples near the target's centre drawn with the light turned, and
/// how far it turns: the rotation search's +-50 degrees and a little more.
pub const RELIT_SHARE: f32 = 0.5;
pub const LIGHT_TURN: f32 = 60.0;
/// The share of training samples seen from off to one side (`with_parallax`); how far off the
/// object the view's centre lies (px: a pick's first view has it up to 8 cm, about 140 px,
/// away); how far the top stands out of the base for each px the view is off (H / h: objects
/// 12-47 mm tall under a camera 0.395 m above the table, the wrist camera at the hover
/// height); how bright the walls are against the top (a light from above).
pub const PARALLAX_SHARE: f32 = 0.5;
pub const VIEW_REACH: f32 = 140.0;
pub const LEAN: (f32, f32) = (0.03, 0.12);
pub const WALL_SHADE: (f32, f32) = (0.2, 0.6);
/// The share of the target's training negatives drawn near mined hard negatives, once there
/// are any, and how far around them (px on each axis, and degrees).
pub const HARD_SHARE: f32 = 0.3;
pub const HARD_JITTER: f32 = 4.0;
/// The share of the far negatives cut from other demonstrations' frames (`with_table_elsewhere`).
pub const ELSEWHERE_SHARE: f32 = 0.5;
pub const BRIGHTNESS: (f32, f32) = (0.5, 1.5);
pub const CONTRAST: (f32, f32) = (0.5, 1.5);

/// Where a crop is cut: its centre in the frame (px) and its turn (degrees).
pub type Place = ((f32, f32), f32);

/// Which streams of samples there are: training, validation and test never share samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stream {
    Train,
    Validation,
    Test,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scheme {
    /// The target's own frame only.
    Single,
    /// Plus the other objects' positives as negatives.
    Multi,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Positive,
    Far,
    NearMiss,
    Partial,
    Turned,
    TurnedFar,
    /// Another object's positive.
    Other,
    /// Near a place where the part-trained network answered wrongly (crate::hard).
    Hard,
}

/// What a sample is, before it is rendered.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spec {
    pub kind: Kind,
    /// Frame it is cut from: 0 the target, k > 0 the k-th other demonstration.
    pub source: usize,
    pub centre: (f32, f32),
    pub angle: f32,
    /// How far the light is turned about the target (degrees; 0 as demonstrated).
    pub light: f32,
    /// Seen from off to one side: how far the base lies from the top face (px, frame axes;
    /// zero: from straight above), and the walls' brightness against the top.
    pub lean: (f32, f32),
    pub shade: f32,
    pub brightness: f32,
    pub contrast: f32,
}

impl Spec {
    pub fn label(&self) -> f32 {
        if self.kind == Kind::Positive { 1.0 } else { 0.0 }
    }
}

pub struct Sampler<'a> {
    target: &'a Frame,
    others: Vec<&'a Frame>,
    symmetry: Symmetry,
    relight: Option<Relight>,
    /// Per frame (the target, then the others), its object standing up (`with_parallax`;
    /// empty: every sample seen from straight above).
    parallax: Vec<Option<Parallax>>,
    scheme: Scheme,
    seed: u64,
    /// Cumulative draw weights of `others` (look-alikes more often; crate::likeness).
    others_cdf: Vec<f32>,
    /// Mined hard negatives of the target's frame: (centre, angle). Set between training
    /// phases, never while batches are drawn, so samples stay a function of (seed, index).
    hard: RwLock<Arc<[Place]>>,
    /// Mined hard negatives of the other frames (`with_table_elsewhere`): (which other frame,
    /// place).
    hard_elsewhere: RwLock<Arc<[(usize, Place)]>>,
    /// Where each other frame may show the target (`with_table_elsewhere`; empty: far
    /// negatives come from the target's frame only).
    elsewhere: Vec<Seen>,
    /// Positives as the paper draws them: the exact centre, turned within +-3 degrees
    /// (`with_paper_positives`; for a test set on the paper's distribution).
    paper_positives: bool,
}

fn uniform(rng: &mut ChaCha8Rng, (lo, hi): (f32, f32)) -> f32 {
    rng.random_range(lo..hi)
}

impl<'a> Sampler<'a> {
    pub fn new(
        target: &'a Frame,
        others: Vec<&'a Frame>,
        symmetry: Symmetry,
        scheme: Scheme,
        seed: u64,
    ) -> Self {
        let mut acc = 0.0;
        let others_cdf = crate::likeness::draw_weights(target, &others)
            .into_iter()
            .map(|w| {
                acc += w;
                acc
            })
            .collect();
        Self {
            relight: None,
            parallax: Vec::new(),
            target,
            others,
            symmetry,
            scheme,
            seed,
            others_cdf,
            hard: RwLock::new(Arc::from([])),
            hard_elsewhere: RwLock::new(Arc::from([])),
            elsewhere: Vec::new(),
            paper_positives: false,
        }
    }

    /// Positives as the paper draws them: the exact centre crop, turned uniformly within
    /// +-`PAPER_ROTATION` degrees (ours: shifted up to 4 px and turned up to 5 degrees). The
    /// negatives stay ours.
    pub fn with_paper_positives(mut self) -> Self {
        self.paper_positives = true;
        self
    }

    /// Far negatives from the other demonstrations' frames too, away from anything of the
    /// target's colour in them (the multi scheme only: single sees the target's frame alone).
    pub fn with_table_elsewhere(mut self) -> Self {
        if self.scheme == Scheme::Multi {
            let colour = crate::likeness::object_chroma(self.target);
            self.elsewhere = self.others.par_iter().map(|f| Seen::of(f, colour)).collect();
        }
        self
    }

    /// From now on, training negatives are drawn around these places too (crate::hard).
    pub fn set_hard(&self, places: Vec<Place>) {
        *self.hard.write().expect("not poisoned") = Arc::from(places);
    }

    /// And around these places of the other frames (index into the others, place); half the
    /// hard draws when there are both.
    pub fn set_hard_elsewhere(&self, places: Vec<(usize, Place)>) {
        *self.hard_elsewhere.write().expect("not poisoned") = Arc::from(places);
    }

    /// The other demonstrations' frames, each with what it shows where, when far negatives
    /// come from them too (`with_table_elsewhere`; empty otherwise).
    pub fn elsewhere(&self) -> impl Iterator<Item = (&Frame, &Seen)> {
        self.others.iter().copied().zip(&self.elsewhere)
    }

    /// Whether a crop of the target's frame at `at` turned `angle` is a negative by the
    /// margins: far enough off the centre, or turned far enough from every orientation that
    /// looks as demonstrated.
    pub fn is_negative(&self, at: (f32, f32), angle: f32) -> bool {
        self.is_clearly_negative(at, angle, 0.0)
    }

    /// As `is_negative`, with both margins widened by `slack`.
    pub fn is_clearly_negative(&self, at: (f32, f32), angle: f32, slack: f32) -> bool {
        let centre = self.target.centre();
        let off = ((at.0 - centre.0).powi(2) + (at.1 - centre.1).powi(2)).sqrt();
        off >= POSITION_MARGIN + slack || self.symmetry.distance(angle) >= ROTATION_MARGIN + slack
    }

    pub fn target(&self) -> &Frame {
        self.target
    }

    /// Training samples near the target with the light turned too (none where the target's
    /// frame has no object at its centre to keep still).
    pub fn with_relight(mut self) -> Self {
        self.relight = Relight::new(self.target);
        self
    }

    /// Training samples seen from off to one side too (crate::parallax), of every frame with an
    /// object at its centre.
    pub fn with_parallax(mut self) -> Self {
        let frames: Vec<&Frame> = std::iter::once(self.target)
            .chain(self.others.iter().copied())
            .collect();
        self.parallax = frames.par_iter().map(|f| Parallax::new(f)).collect();
        self
    }

    pub fn symmetry(&self) -> &Symmetry {
        &self.symmetry
    }

    fn rng(&self, stream: Stream, index: u64) -> ChaCha8Rng {
        let s = match stream {
            Stream::Train => 0x7472_6169_6e00_0000u64,
            Stream::Validation => 0x7661_6c00_0000_0000,
            Stream::Test => 0x7465_7374_0000_0000,
        };
        let mut k = self.seed ^ s ^ index.wrapping_mul(0x9E37_79B9_7F4A_7C15);
        k = (k ^ (k >> 31)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        ChaCha8Rng::seed_from_u64(k ^ (k >> 29))
    }

    /// The sample at `index` of a stream: even indices are positives, odd ones negatives, so
    /// every batch is balanced.
    pub fn spec(&self, stream: Stream, index: u64) -> Spec {
        let mut rng = self.rng(stream, index);
        let brightness = uniform(&mut rng, BRIGHTNESS);
        let contrast = uniform(&mut rng, CONTRAST);
        // Drawn only when relighting, so that without it the samples are as they were.
        let relit = stream == Stream::Train && self.relight.is_some();
        let light = match relit && rng.random::<f32>() < RELIT_SHARE {
            true => uniform(&mut rng, (-LIGHT_TURN, LIGHT_TURN)),
            false => 0.0,
        };
        // Likewise; not with the light turned too (one change to the frame at a time).
        let leaning = stream == Stream::Train && !self.parallax.is_empty() && light == 0.0;
        let (lean, shade) = match leaning && rng.random::<f32>() < PARALLAX_SHARE {
            true => {
                let off = VIEW_REACH * rng.random::<f32>().sqrt();
                let towards = uniform(&mut rng, (0.0, std::f32::consts::TAU));
                let k = off * uniform(&mut rng, LEAN);
                let shade = uniform(&mut rng, WALL_SHADE);
                ((-k * towards.cos(), -k * towards.sin()), shade)
            }
            false => ((0.0, 0.0), 1.0),
        };
        let centre = self.target.centre();
        let spec = |kind, source, centre, angle| Spec {
            kind,
            source,
            centre,
            angle,
            // Far samples and other objects keep their light: they are anywhere anyway.
            light: if matches!(kind, Kind::Far | Kind::Other) {
                0.0
            } else {
                light
            },
            lean,
            shade,
            brightness,
            contrast,
        };
        if index.is_multiple_of(2) {
            let s = if self.symmetry.invariant {
                uniform(&mut rng, (-180.0, 180.0))
            } else {
                self.symmetry.angles[rng.random_range(0..self.symmetry.angles.len())]
            };
            let (turn, shift) = match self.paper_positives {
                true => (PAPER_ROTATION, 0.0),
                false => (POSITIVE_ROTATION, POSITIVE_SHIFT),
            };
            let a = s + uniform(&mut rng, (-turn, turn));
            let (cu, cv) = self.symmetry.crop_centre(centre, s);
            let at = match shift > 0.0 {
                true => (
                    cu + uniform(&mut rng, (-shift, shift)),
                    cv + uniform(&mut rng, (-shift, shift)),
                ),
                false => (cu, cv),
            };
            return spec(Kind::Positive, 0, at, crate::symmetry::wrap(a));
        }
        let mut pick: f32 = rng.random();
        if self.scheme == Scheme::Multi && !self.others.is_empty() {
            if pick < OTHER_SHARE {
                // Any part of it, turned any way: the rotation search shows the model every
                // object at every turn, and one end of a cuboid, turned, is a cube's look-alike.
                let x = rng.random::<f32>() * self.others_cdf.last().copied().unwrap_or(1.0);
                let k = self.others_cdf.iter().position(|&c| x < c).unwrap_or(0);
                let (cu, cv) = self.others[k].centre();
                let (r, t) = (
                    uniform(&mut rng, (0.0, OTHER_SHIFT)),
                    uniform(&mut rng, (0.0, std::f32::consts::TAU)),
                );
                let at = (cu + r * t.cos(), cv + r * t.sin());
                return spec(Kind::Other, k + 1, at, uniform(&mut rng, (-180.0, 180.0)));
            }
            pick = (pick - OTHER_SHARE) / (1.0 - OTHER_SHARE);
        }
        let (hard, elsewhere) = match stream {
            Stream::Train => (
                self.hard.read().expect("not poisoned").clone(),
                self.hard_elsewhere.read().expect("not poisoned").clone(),
            ),
            _ => (Arc::from([]), Arc::from([])),
        };
        if !hard.is_empty() || !elsewhere.is_empty() {
            // Decided by the same draw as the kind, so that without hard negatives the samples
            // are as they were.
            let other_frame = match (hard.is_empty(), elsewhere.is_empty()) {
                (false, false) => pick < HARD_SHARE && rng.random::<bool>(),
                (own_empty, _) => own_empty,
            };
            if pick < HARD_SHARE && other_frame {
                let (k, (c, a)) = elsewhere[rng.random_range(0..elsewhere.len())];
                let j = (-HARD_JITTER, HARD_JITTER);
                // The place itself is clear of the target's colour; a jittered one nearly
                // always is.
                let at = (0..16)
                    .map(|_| (c.0 + uniform(&mut rng, j), c.1 + uniform(&mut rng, j)))
                    .find(|at| !self.elsewhere[k].may_be_target(*at))
                    .unwrap_or(c);
                let angle = crate::symmetry::wrap(a + uniform(&mut rng, j));
                return spec(Kind::Hard, k + 1, at, angle);
            }
            if pick < HARD_SHARE {
                let (c, a) = hard[rng.random_range(0..hard.len())];
                let j = (-HARD_JITTER, HARD_JITTER);
                loop {
                    let at = (c.0 + uniform(&mut rng, j), c.1 + uniform(&mut rng, j));
                    let angle = crate::symmetry::wrap(a + uniform(&mut rng, j));
                    if self.is_negative(at, angle) {
                        return spec(Kind::Hard, 0, at, angle);
                    }
                }
            }
            pick = (pick - HARD_SHARE) / (1.0 - HARD_SHARE);
        }
        let any_turn = |rng: &mut ChaCha8Rng| uniform(rng, (-180.0, 180.0));
        let offset = |rng: &mut ChaCha8Rng, (lo, hi): (f32, f32)| {
            let (r, t) = (uniform(rng, (lo, hi)), uniform(rng, (0.0, std::f32::consts::TAU)));
            (centre.0 + r * t.cos(), centre.1 + r * t.sin())
        };
        if self.symmetry.invariant && pick >= 0.70 {
            // Turning tells nothing for this object: no rotation negatives, near misses instead.
            pick = 0.5;
        }
        if pick < 0.35 && !self.elsewhere.is_empty() && rng.random::<f32>() < ELSEWHERE_SHARE {
            let k = rng.random_range(0..self.elsewhere.len());
            let frame = self.others[k];
            loop {
                let at = (
                    uniform(&mut rng, (0.0, frame.width as f32 - 1.0)),
                    uniform(&mut rng, (0.0, frame.height as f32 - 1.0)),
                );
                if !self.elsewhere[k].may_be_target(at) {
                    return spec(Kind::Far, k + 1, at, any_turn(&mut rng));
                }
            }
        }
        loop {
            let (kind, at, angle) = if pick < 0.35 {
                let at = (
                    uniform(&mut rng, (0.0, self.target.width as f32 - 1.0)),
                    uniform(&mut rng, (0.0, self.target.height as f32 - 1.0)),
                );
                (Kind::Far, at, any_turn(&mut rng))
            } else if pick < 0.55 {
                (
                    Kind::NearMiss,
                    offset(&mut rng, NEAR_MISS),
                    uniform(&mut rng, (-POSITIVE_ROTATION, POSITIVE_ROTATION)),
                )
            } else if pick < 0.70 {
                (Kind::Partial, offset(&mut rng, PARTIAL), any_turn(&mut rng))
            } else if pick < 0.85 {
                let sign = if rng.random::<bool>() { 1.0 } else { -1.0 };
                (Kind::Turned, centre, sign * uniform(&mut rng, TURNED))
            } else {
                (Kind::TurnedFar, offset(&mut rng, TURNED_FAR), any_turn(&mut rng))
            };
            let off = ((at.0 - centre.0).powi(2) + (at.1 - centre.1).powi(2)).sqrt();
            let turned = self.symmetry.distance(angle) >= ROTATION_MARGIN;
            // Turned far stays turned wherever it lies; the others are negatives by either.
            let negative = match kind {
                Kind::TurnedFar => turned,
                _ => off >= POSITION_MARGIN || turned,
            };
            if negative {
                return spec(kind, 0, at, angle);
            }
            // Too close to a positive (a far sample near the centre, or a turn that is
            // symmetric): draw again from the same kind.
        }
    }

    /// Renders a sample as network input (planar RGB, normalised) into `out`.
    pub fn render(&self, spec: &Spec, out: &mut [f32]) {
        let frame = if spec.source == 0 {
            self.target
        } else {
            self.others[spec.source - 1]
        };
        let parallax = self.parallax.get(spec.source).and_then(Option::as_ref);
        match (&self.relight, spec.source, parallax) {
            (Some(r), 0, _) if spec.light != 0.0 => {
                r.crop_into(frame, spec.centre, spec.angle, spec.light, out)
            }
            (_, _, Some(p)) => p.crop_into(frame, spec.centre, spec.angle, spec.lean, spec.shade, out),
            _ => crop_into(frame, spec.centre.0, spec.centre.1, spec.angle, out),
        }
        brightness_contrast(out, spec.brightness, spec.contrast);
        // A multiplication: the standard deviation is a power of two, so the same bits as
        // the division, at a fraction of its cost.
        const SCALE: f32 = 1.0 / PIXEL_STD;
        const _: () = assert!(PIXEL_STD.to_bits() & 0x007f_ffff == 0, "a power of two");
        for v in out.iter_mut() {
            *v = (*v - PIXEL_MEAN) * SCALE;
        }
    }

    /// `count` samples of a stream from `first` on: inputs `[count, 3, CROP, CROP]` and labels.
    pub fn batch(&self, stream: Stream, first: u64, count: usize) -> (Vec<f32>, Vec<f32>) {
        let mut inputs = Vec::new();
        let labels = self.batch_into(stream, first, count, &mut inputs);
        (inputs, labels)
    }

    /// The same into `inputs`, resized to fit: a training loop hands its last batch back, so
    /// that no batch is a fresh 12 MB the kernel must zero page by page (a tenth of a
    /// training's time went there).
    pub fn batch_into(&self, stream: Stream, first: u64, count: usize, inputs: &mut Vec<f32>) -> Vec<f32> {
        let size = 3 * CROP * CROP;
        // Every element is written by its sample's render.
        inputs.resize(count * size, 0.0);
        inputs
            .par_chunks_mut(size)
            .enumerate()
            .map(|(i, out)| {
                let spec = self.spec(stream, first + i as u64);
                self.render(&spec, out);
                spec.label()
            })
            .collect()
    }
}
