//! After training: does the model find its target, and nothing else, on the frames the cell
//! already has? Validation accuracy cannot say: its samples are drawn as the training ones
//! are, and a model that scored 0.95-0.98 there took a strip of the table's grain for the
//! orange cross in every pick (docs/evaluation.md). Here the model is read as the servo reads
//! it, whole frames through the rotation search:
//!
//! - its own demonstration frame, turned: the search must win at the centre and at the turn
//!   that undoes it (up to the object's symmetry);
//! - every other demonstration's frame: no map cell may score above the servo's confidence
//!   floor on bare table, on that demonstration's object (at its frame's centre, where it is
//!   known not to be the target), or on anything else that does not have the target's colour
//!   (another block, a bin). Places that have the target's colour may be the target itself,
//!   taught beside that object, and are not judged;
//! - its own frame, turned: a cell on a part of the target (away from its centre) must score
//!   less than the target does in the same view, by a margin, so that the search picks the
//!   target; beyond the target's parts, on its neighbours and the table, no cell may score
//!   above the floor;
//! - its own frame, turned clearly away from every orientation that looks as demonstrated:
//!   the target's centre must score less than it does unturned, by the same margin, so that
//!   the search can tell the turn. A teal pentagon model that scored 0.91-0.98 at every turn
//!   of its own frame passed the rest of the check and missed 18 of 40 dev scenes, 16 of
//!   them with the unrotated view's answer, up to 35 degrees off (docs/evaluation.md).
//!
//! The same check runs on an exported model (`graspnet verify`), so a model on disk can be
//! checked after the fact.

use crate::demo::Demo;
use crate::frame::{Frame, crop_into};
use crate::map::ActivationMap;
use crate::model::CROP;
use crate::seen::Seen;
use crate::symmetry::{Symmetry, wrap};
use rayon::prelude::*;

/// The servo's confidence floor: a score above it can start a pick.
pub const FLOOR: f32 = 0.5;
/// The servo's candidate rotations (vision_servo's defaults): every map the search reads.
pub const ROTATIONS: [f32; 11] = [
    0.0, -10.0, 10.0, -20.0, 20.0, -30.0, 30.0, -40.0, 40.0, -50.0, 50.0,
];
/// The own frame's test turns: the search must undo each.
pub const TEST_TURNS: [f32; 5] = [-40.0, -20.0, 0.0, 20.0, 40.0];
/// A right answer: this close to the target's centre (px, one map cell) and its turn (deg,
/// half a rotation step and the positives' spread).
pub const RIGHT_PX: f32 = 8.0;
pub const RIGHT_DEG: f32 = 8.0;
/// Beyond this (px from the target's centre, the sampler's partly-in-view negatives' reach) a
/// cell of its own frame no longer shows a part of the target.
const PARTIAL_PX: f32 = 90.0;
/// In its own frame, an answer away from the target counts as a mistake unless it scores
/// this much below the target's own answer in the same view (the servo's hysteresis between
/// rotations is 0.02; this leaves room for the target's score to dip as it turns).
pub const OWN_MARGIN: f32 = 0.1;
/// A view of the own frame turned this far from every symmetric orientation (a right answer's
/// reach and hard negative mining's clearance, crate::hard) shows the target turned.
pub const TURNED_DEG: f32 = RIGHT_DEG + crate::hard::CLEAR;
/// How far from the own frame's centre, and how densely, a turned target is read (px).
const NEAR_PX: f32 = 4.0;
const NEAR_STEP: f32 = 2.0;
/// Farther than this from the target's centre, a cell of its own frame is not the target:
/// the sampler's other objects lie within the same distance of theirs (crate::sampler).
const OFF_TARGET_PX: f32 = 40.0;

/// Where a map cell that scored too high looks.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Looks {
    /// Nothing but table (and shadow) near the cell's centre.
    Table,
    /// The object of another demonstration, at its frame's centre.
    Other(String),
    /// Its own frame, a part of the target away from its centre (or its shadow), scoring
    /// nearly as high as the target.
    OffTarget,
    /// Something in another frame that is neither table nor the target's colour.
    Elsewhere,
    /// Its own frame turned clearly away, at the target's centre, scoring nearly as high as
    /// the target unturned: the search cannot tell the turn.
    Turned,
}

/// A cell the labels call a negative that scores above [`FLOOR`].
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Mistake {
    /// Whose demonstration frame.
    pub frame: String,
    pub looks: Looks,
    /// The cell's centre in that frame (px) and the turn of the view it was read in.
    pub at: [f32; 2],
    pub turn_deg: f32,
    pub score: f32,
}

/// The search on the own frame turned by `turn_deg`: what won.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Found {
    pub turn_deg: f32,
    pub score: f32,
    /// How far the winner lies from the frame's centre (px), and its turn from the one that
    /// undoes `turn_deg`, up to the symmetry.
    pub off_px: f32,
    pub off_deg: f32,
    pub right: bool,
}

#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Verdict {
    pub found: Vec<Found>,
    /// How many cells are mistakes, and the worst one of each frame, highest first.
    pub mistakes: usize,
    pub worst: Vec<Mistake>,
    /// Frames and turns read.
    pub maps: usize,
}

impl Verdict {
    pub fn passed(&self) -> bool {
        self.mistakes == 0 && self.found.iter().all(|f| f.right)
    }

    /// The highest-scoring mistake.
    pub fn worst_score(&self) -> f32 {
        self.worst.first().map_or(0.0, |m| m.score)
    }

    /// One line for a log or an error: passed, or what went wrong first.
    pub fn summary(&self, target: &str) -> String {
        let found = self.found.iter().filter(|f| f.right).count();
        let mut s = format!("{found} of {} turns of its own frame found", self.found.len());
        match self.worst.first() {
            None => s.push_str(&format!(", nothing else above {FLOOR} in {} views", self.maps)),
            Some(m) => s.push_str(&format!(
                ", {} cells above {FLOOR} that are not {target}; worst {:.2} on {} in {}'s frame at ({:.0}, {:.0}), turned {:+.0} deg",
                self.mistakes,
                m.score,
                match &m.looks {
                    Looks::Table => "bare table".to_string(),
                    Looks::Other(o) => o.clone(),
                    Looks::OffTarget => "a part of it, nearly as high as its centre".to_string(),
                    Looks::Elsewhere => "another object".to_string(),
                    Looks::Turned => "itself turned, nearly as high as unturned".to_string(),
                },
                m.frame,
                m.at[0],
                m.at[1],
                m.turn_deg
            )),
        }
        s
    }
}

/// The target's centre in its own frame turned clearly away (`TURNED_DEG` from every
/// symmetric orientation), scoring nearly as high as unturned. Read at every point within
/// `NEAR_PX` of the centre, `NEAR_STEP` apart: the servo's map has a cell every 8 px, so a
/// first answer can come from anywhere within 4 px of a point, and a turned target may peak a
/// few pixels off its centre (the teal pentagon above: 0.36-0.85 on the 16 px map's centre
/// cell, 0.91-0.93 within 4 px of it).
fn turned_mistakes(
    map_of: &(impl Fn(&Frame) -> ActivationMap + Sync),
    own: &View,
    symmetry: &Symmetry,
) -> Vec<Mistake> {
    let centre = own.frame.centre();
    let best_near = |turn: f32| -> (f32, (f32, f32)) {
        let steps = (NEAR_PX / NEAR_STEP) as i32;
        let mut best = (0.0, centre);
        for dy in -steps..=steps {
            for dx in -steps..=steps {
                let at = (centre.0 + dx as f32 * NEAR_STEP, centre.1 + dy as f32 * NEAR_STEP);
                let mut data = vec![0.0; 3 * CROP * CROP];
                crop_into(own.frame, at.0, at.1, turn, &mut data);
                let cell = Frame {
                    width: CROP,
                    height: CROP,
                    data,
                };
                let score = map_of(&cell).data[0];
                if score > best.0 {
                    best = (score, at);
                }
            }
        }
        best
    };
    let turns: Vec<f32> = own
        .turns
        .iter()
        .copied()
        .filter(|&t| t == 0.0 || symmetry.distance(t) >= TURNED_DEG)
        .collect();
    // Per turn: the best score near the centre, and where.
    let scored: Vec<(f32, f32, (f32, f32))> = turns
        .par_iter()
        .map(|&t| {
            let (score, at) = best_near(t);
            (t, score, at)
        })
        .collect();
    let unturned = scored.iter().find(|s| s.0 == 0.0).map_or(0.0, |s| s.1);
    scored
        .into_iter()
        .filter(|&(t, score, _)| t != 0.0 && score > FLOOR && score >= unturned - OWN_MARGIN)
        .map(|(turn_deg, score, at)| Mistake {
            frame: own.name.to_string(),
            looks: Looks::Turned,
            at: [at.0, at.1],
            turn_deg,
            score,
        })
        .collect()
}

/// One frame the check reads: whose it is, and the turns it is read at.
struct View<'a> {
    name: &'a str,
    frame: &'a Frame,
    own: bool,
    turns: Vec<f32>,
}

/// Checks `flat` (GraspNet's parameters) for `target` against its own frame and `others`'.
pub fn verify(flat: &[f32], target: &Demo, others: &[Demo], symmetry: &Symmetry) -> Verdict {
    let others: Vec<(&str, &Frame)> = others.iter().map(|d| (d.name(), &d.frame)).collect();
    verify_frames(flat, (target.name(), &target.frame), &others, symmetry)
}

/// [`verify`] on named frames: the target's demonstration frame, and the others'.
pub fn verify_frames(
    flat: &[f32],
    target: (&str, &Frame),
    others: &[(&str, &Frame)],
    symmetry: &Symmetry,
) -> Verdict {
    verify_maps(|f| ActivationMap::of_params(flat, f), target, others, symmetry)
}

/// [`verify_frames`] with any network: `map_of` gives a whole frame's map.
pub fn verify_maps(
    map_of: impl Fn(&Frame) -> ActivationMap + Sync,
    target: (&str, &Frame),
    others: &[(&str, &Frame)],
    symmetry: &Symmetry,
) -> Verdict {
    let colour = crate::likeness::object_chroma(target.1);
    // The own frame at every turn the test turns and the search make together.
    let mut own_turns: Vec<f32> = TEST_TURNS
        .iter()
        .flat_map(|a| ROTATIONS.iter().map(move |r| wrap(a + r)))
        .collect();
    own_turns.sort_by(f32::total_cmp);
    own_turns.dedup();
    let mut views = vec![View {
        name: target.0,
        frame: target.1,
        own: true,
        turns: own_turns,
    }];
    views.extend(others.iter().map(|&(name, frame)| View {
        name,
        frame,
        own: false,
        turns: ROTATIONS.to_vec(),
    }));
    let seen: Vec<Seen> = views.par_iter().map(|v| Seen::of(v.frame, colour)).collect();
    let jobs: Vec<(usize, f32)> = views
        .iter()
        .enumerate()
        .flat_map(|(i, v)| v.turns.iter().map(move |&t| (i, t)))
        .collect();
    // One map a task, collected in job order: the same verdict however rayon splits it.
    let maps: Vec<ActivationMap> = jobs
        .par_iter()
        .map(|&(i, turn)| map_of(&views[i].frame.turned(turn)))
        .collect();

    let mut mistakes: Vec<Mistake> = Vec::new();
    for (&(i, turn), map) in jobs.iter().zip(&maps) {
        let view = &views[i];
        let centre = view.frame.centre();
        let off_centre = |r: usize, c: usize| {
            let at = view.frame.point_of_turned(turn, ActivationMap::cell_centre(r, c));
            ((at.0 - centre.0).hypot(at.1 - centre.1), at)
        };
        // In its own frame the target is in view: what scores there is what an answer
        // elsewhere must lose to.
        let target = match view.own {
            true => (0..map.height)
                .flat_map(|r| (0..map.width).map(move |c| (r, c)))
                .filter(|&(r, c)| off_centre(r, c).0 <= OFF_TARGET_PX)
                .map(|(r, c)| map.at(r, c))
                .fold(0.0, f32::max),
            false => 0.0,
        };
        for r in 0..map.height {
            for c in 0..map.width {
                let score = map.at(r, c);
                if score <= FLOOR {
                    continue;
                }
                let (off, at) = off_centre(r, c);
                let looks = if view.own && off <= PARTIAL_PX {
                    // The target itself, or near enough that the servo homes in on it; or a
                    // part of it in view, losing to it by a margin, so that the search picks
                    // the target (an arm of a cross, its shadow: the pooled network's
                    // weakness, docs/graspnet.md).
                    if off <= OFF_TARGET_PX || score < target - OWN_MARGIN {
                        continue;
                    }
                    Looks::OffTarget
                } else if view.own {
                    // Past the target's own parts: its neighbours and the table.
                    match seen[i].is_table(at) {
                        true => Looks::Table,
                        false => Looks::Elsewhere,
                    }
                } else if off <= OFF_TARGET_PX {
                    Looks::Other(view.name.to_string())
                } else if seen[i].may_be_target(at) {
                    continue; // may be the target, taught beside this frame's object
                } else if seen[i].is_table(at) {
                    Looks::Table
                } else {
                    Looks::Elsewhere
                };
                mistakes.push(Mistake {
                    frame: view.name.to_string(),
                    looks,
                    at: [at.0, at.1],
                    turn_deg: turn,
                    score,
                });
            }
        }
    }
    mistakes.extend(turned_mistakes(&map_of, &views[0], symmetry));
    let count = mistakes.len();
    mistakes.sort_by(|a, b| b.score.total_cmp(&a.score));
    let mut worst: Vec<Mistake> = Vec::new();
    for m in mistakes {
        if !worst.iter().any(|w| w.frame == m.frame) {
            worst.push(m);
        }
    }

    let own = &views[0];
    let found = TEST_TURNS
        .iter()
        .map(|&a| {
            // The search over the frame turned `a`: its view turned `r` is the frame turned
            // `a + r`. The single best view, the unrotated one on a tie (the servo takes the
            // middle of near-equal views; the check asks for a clear winner).
            let best = ROTATIONS
                .iter()
                .map(|&r| {
                    let k = jobs
                        .iter()
                        .position(|&(i, t)| i == 0 && t == wrap(a + r))
                        .expect("every own turn is read");
                    (r, maps[k].peak())
                })
                .fold(None::<(f32, crate::map::Peak)>, |best, (r, p)| match best {
                    Some((_, b)) if b.value >= p.value => best,
                    _ => Some((r, p)),
                })
                .expect("rotations");
            let (r, peak) = best;
            let at = own.frame.point_of_turned(wrap(a + r), (peak.u, peak.v));
            let centre = own.frame.centre();
            let off_px = (at.0 - centre.0).hypot(at.1 - centre.1);
            let off_deg = symmetry.distance(wrap(a + r));
            Found {
                turn_deg: a,
                score: peak.value,
                off_px,
                off_deg,
                right: peak.value > FLOOR && off_px <= RIGHT_PX && off_deg <= RIGHT_DEG,
            }
        })
        .collect();
    Verdict {
        found,
        mistakes: count,
        worst,
        maps: jobs.len(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::map_size;

    /// A grey frame with a bright bar from the centre to the right: its direction is the turn.
    fn barred() -> Frame {
        let (width, height) = (320, 240);
        let mut data = vec![0.5; 3 * width * height];
        for y in 118..122 {
            for x in 160..200 {
                data[y * width + x] = 1.0;
            }
        }
        Frame { width, height, data }
    }

    /// A network that finds the bar's centre in any view and scores it by the bar's direction
    /// (its principal axis, wherever in the view it lies): `selective` of the score is lost
    /// well away from the right turn, the rest is the same at every turn.
    fn network(selective: f32) -> impl Fn(&Frame) -> ActivationMap + Sync {
        move |f: &Frame| {
            let bright: Vec<(f32, f32)> = (0..f.width * f.height)
                .filter(|&k| f.data[k] > 0.9)
                .map(|k| ((k % f.width) as f32, (k / f.width) as f32))
                .collect();
            let n = bright.len() as f32;
            let (mx, my) = bright
                .iter()
                .fold((0.0, 0.0), |a, p| (a.0 + p.0 / n, a.1 + p.1 / n));
            let (sxx, syy, sxy) = bright.iter().fold((0.0, 0.0, 0.0), |a, p| {
                let (x, y) = (p.0 - mx, p.1 - my);
                (a.0 + x * x, a.1 + y * y, a.2 + x * y)
            });
            let turn = 0.5 * (2.0 * sxy).atan2(sxx - syy).to_degrees();
            let at_centre = 0.98 - selective * (1.0 - (-(turn / 12.0).powi(2)).exp());
            let (cu, cv) = f.centre();
            let (w, h) = (map_size(f.width), map_size(f.height));
            let data = (0..h * w)
                .map(|k| {
                    let (u, v) = ActivationMap::cell_centre(k / w, k % w);
                    if (u - cu).hypot(v - cv) <= 8.0 {
                        at_centre
                    } else {
                        0.01
                    }
                })
                .collect();
            ActivationMap {
                width: w,
                height: h,
                data,
            }
        }
    }

    #[test]
    fn a_network_that_cannot_tell_the_turn_is_refused_though_it_finds_every_turn() {
        let frame = barred();
        let none = Symmetry::none();
        let sharp = verify_maps(network(0.6), ("bar", &frame), &[], &none);
        assert!(sharp.passed(), "{}", sharp.summary("bar"));
        // 0.98 at the right turn, 0.92 at every other: the search still picks the right one
        // on its own frame, by too little to pick it in a scene.
        let flat = verify_maps(network(0.06), ("bar", &frame), &[], &none);
        assert!(flat.found.iter().all(|f| f.right), "{:?}", flat.found);
        assert!(!flat.passed());
        assert_eq!(flat.worst[0].looks, Looks::Turned, "{}", flat.summary("bar"));
        assert!(flat.worst[0].turn_deg.abs() >= TURNED_DEG);
    }
}
