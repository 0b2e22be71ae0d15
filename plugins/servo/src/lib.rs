//! The paper's visual-servo controller, independent of how a plugin scores a view.
//!
//! A plugin scores the frame under a set of candidate rotations (the unrotated view first) and
//! hands this module, per rotation, its best score and where in the image it lies. The
//! controller then decides:
//! - not seen: every score is below the confidence floor (do not chase noise);
//! - the rotation: the middle of the plateau around the highest score (the rotations next to
//!   it that score within `hysteresis` of it), the unrotated view on a tie (so the decision
//!   does not flip between two near-equal views every tick, and a score that saturates over
//!   several rotations points at their middle, not at the first of them);
//! - the direction: from the image centre to the winner's peak;
//! - aligned: the peak within `tolerance_px` of the centre and the unrotated view winning.
//!
//! Once the target is seen, a plugin may track it: score only a window around the last
//! sighting (`track_radius_px`) and only the unrotated view, the last winner's rotation and
//! the half steps beside it (`tracking_rotations`), since between two frames the target moves
//! a few pixels and turns a degree or two. It goes back to the whole frame and every rotation when it loses it.
//! A tracked target stays seen down to a lower score (`keep_floor`) than it takes to find it
//! (`confidence_floor`): GraspNet's score on a block dips as the block turns between two
//! candidates, and a whole search then may settle on something the network has never been
//! shown (the cell's bin, far off) rather than the block it was moving towards.

use serde::Deserialize;

/// Settings a plugin reads from its configure string; every field has the paper's default.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ServoConfig {
    /// Candidate rotations from -max to +max, degrees.
    pub rotation_max_deg: f32,
    pub rotation_step_deg: f32,
    /// Below this score the target counts as not seen.
    pub confidence_floor: f32,
    /// Below this score a tracked target counts as lost (at most `confidence_floor`).
    pub keep_floor: f32,
    /// Views within this much of the highest score are a plateau; its middle wins.
    pub hysteresis: f32,
    /// Centred means the peak is this close to the image centre, pixels.
    pub tolerance_px: f32,
    /// A tracking plugin searches this far around the last sighting, pixels; 0: the whole
    /// frame at every step.
    pub track_radius_px: f32,
}

impl Default for ServoConfig {
    fn default() -> Self {
        Self {
            rotation_max_deg: 50.0,
            rotation_step_deg: 10.0,
            confidence_floor: 0.5,
            keep_floor: 0.25,
            hysteresis: 0.02,
            tolerance_px: 6.0,
            track_radius_px: 24.0,
        }
    }
}

impl ServoConfig {
    /// The candidate rotations, the unrotated view first.
    pub fn rotations(&self) -> Vec<f32> {
        self.fan(0.0)
    }

    /// The unrotated view, then the rotations half a step off the candidates (midway between
    /// each two neighbours), for a search after one that saw nothing: a block turned between
    /// two candidates is as far from both as the step allows, at the edge of what GraspNet
    /// answers to. Only the unrotated view when there is no rotation search.
    pub fn half_step_rotations(&self) -> Vec<f32> {
        self.fan(0.5)
    }

    /// The candidates, then the half steps: where a plugin that has just lost a tracked
    /// target looks for it around its last sighting.
    pub fn every_rotation(&self) -> Vec<f32> {
        let mut r = self.rotations();
        r.extend(self.half_step_rotations().into_iter().skip(1));
        r
    }

    /// 0, then -a, +a for a = (k - `back`) steps, k = 1 .. as many steps as the range holds.
    fn fan(&self, back: f32) -> Vec<f32> {
        let mut r = vec![0.0];
        if self.rotation_step_deg > 0.0 {
            let n = (self.rotation_max_deg / self.rotation_step_deg).floor() as i32;
            for k in 1..=n {
                let a = (k as f32 - back) * self.rotation_step_deg;
                r.extend([-a, a]);
            }
        }
        r
    }

    /// While tracking a target last seen turned `last_deg`: the unrotated view first, then
    /// `last_deg` and the rotations half a step either side of it, within the search's range.
    /// GraspNet answers a turn only within about 4 degrees (its positives are turned up to 5,
    /// its negatives from 8): as the wrist turns the target from one candidate towards the
    /// next, views a whole step apart both fade midway, and the unrotated view (a cross
    /// turned 45 degrees, an X, scored 0.6 by one training) won on what it half resembled.
    pub fn tracking_rotations(&self, last_deg: f32) -> Vec<f32> {
        let mut r = vec![0.0];
        if self.rotation_step_deg > 0.0 {
            let half = self.rotation_step_deg / 2.0;
            for a in [last_deg, last_deg - half, last_deg + half] {
                if a.abs() <= self.rotation_max_deg + 1e-3 && !r.contains(&a) {
                    r.push(a);
                }
            }
        }
        r
    }

    /// The settings for a step that tracks: seen down to the keep floor.
    pub fn tracking(&self) -> Self {
        Self {
            confidence_floor: self.keep_floor.min(self.confidence_floor),
            ..self.clone()
        }
    }

    pub fn check(&self) -> Result<(), String> {
        let finite = [
            self.rotation_max_deg,
            self.rotation_step_deg,
            self.confidence_floor,
            self.keep_floor,
            self.hysteresis,
            self.tolerance_px,
            self.track_radius_px,
        ]
        .iter()
        .all(|v| v.is_finite());
        if !finite {
            return Err("servo settings must be finite numbers".into());
        }
        if !(0.0..=180.0).contains(&self.rotation_max_deg) || self.rotation_step_deg < 0.0 {
            return Err(format!(
                "rotation_max_deg must be in 0..180 and rotation_step_deg >= 0, found {} and {}",
                self.rotation_max_deg, self.rotation_step_deg
            ));
        }
        if self.rotation_max_deg > 0.0 && self.rotation_step_deg == 0.0 {
            return Err("rotation_step_deg must be > 0 when rotation_max_deg is".into());
        }
        if self.tolerance_px <= 0.0 || self.hysteresis < 0.0 || self.track_radius_px < 0.0 {
            return Err("tolerance_px must be > 0, hysteresis and track_radius_px >= 0".into());
        }
        Ok(())
    }
}

/// One candidate rotation's best score and where it lies in the image (pixels).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate {
    pub rotation_deg: f32,
    pub score: f32,
    pub u: f32,
    pub v: f32,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Decision {
    pub seen: bool,
    pub du: f32,
    pub dv: f32,
    pub yaw_deg: f32,
    pub aligned: bool,
    pub score: f32,
    pub winner: usize,
}

/// Decides from the candidates (the unrotated one first) in an image of `width` x `height`.
pub fn decide(config: &ServoConfig, candidates: &[Candidate], width: u32, height: u32) -> Decision {
    let not_seen = Decision {
        seen: false,
        du: 0.0,
        dv: 0.0,
        yaw_deg: 0.0,
        aligned: false,
        score: candidates.iter().map(|c| c.score).fold(0.0, f32::max),
        winner: 0,
    };
    if candidates.is_empty() {
        return not_seen;
    }
    let best = plateau_middle(candidates, config.hysteresis, config.rotation_step_deg);
    let w = &candidates[best];
    if w.score < config.confidence_floor {
        return not_seen;
    }
    // The image centre of a W-pixel axis is (W - 1) / 2 in pixel-centre coordinates.
    let du = w.u - (width as f32 - 1.0) / 2.0;
    let dv = w.v - (height as f32 - 1.0) / 2.0;
    let centred = du.hypot(dv) <= config.tolerance_px;
    Decision {
        seen: true,
        du,
        dv,
        yaw_deg: w.rotation_deg,
        aligned: centred && best == 0,
        score: w.score,
        winner: best,
    }
}

/// The winner: the candidate nearest the middle of the plateau around the highest score, the
/// rotations next to it (no gap wider than `step` degrees) that score within `hysteresis` of
/// it; the unrotated view on a tie. GraspNet's score saturates near 1 for several candidates
/// around the block's turn (the teal pentagon: 0.98 unrotated, 1.00 at 5-15 degrees, 0.99 at
/// 20, turned 10.3), and the highest of them, or the unrotated one, is then a step off.
fn plateau_middle(candidates: &[Candidate], hysteresis: f32, step: f32) -> usize {
    let top = (0..candidates.len()).fold(0, |b, i| {
        if candidates[i].score > candidates[b].score {
            i
        } else {
            b
        }
    });
    let floor = candidates[top].score - hysteresis;
    let mut order: Vec<usize> = (0..candidates.len()).collect();
    order.sort_by(|&a, &b| candidates[a].rotation_deg.total_cmp(&candidates[b].rotation_deg));
    let at = order.iter().position(|&i| i == top).expect("top is a candidate");
    let (mut lo, mut hi) = (at, at);
    let joins = |a: usize, b: usize| {
        let (a, b) = (&candidates[order[a]], &candidates[order[b]]);
        b.score >= floor && (b.rotation_deg - a.rotation_deg).abs() <= step + 1e-3
    };
    while lo > 0 && joins(lo, lo - 1) {
        lo -= 1;
    }
    while hi + 1 < order.len() && joins(hi, hi + 1) {
        hi += 1;
    }
    let middle = (candidates[order[lo]].rotation_deg + candidates[order[hi]].rotation_deg) / 2.0;
    let off = |i: usize| (candidates[i].rotation_deg - middle).abs();
    order[lo..=hi]
        .iter()
        .copied()
        .min_by(|&a, &b| {
            // Nearest the middle; on a tie the unrotated view (index 0), then the higher score.
            if (off(a) - off(b)).abs() > 1e-3 {
                off(a).total_cmp(&off(b))
            } else {
                a.min(1)
                    .cmp(&b.min(1))
                    .then(candidates[b].score.total_cmp(&candidates[a].score))
            }
        })
        .expect("the plateau holds the top")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn c(rotation_deg: f32, score: f32, u: f32, v: f32) -> Candidate {
        Candidate {
            rotation_deg,
            score,
            u,
            v,
        }
    }

    #[test]
    fn rotations_start_unrotated_and_cover_the_range() {
        let r = ServoConfig::default().rotations();
        assert_eq!(r.len(), 11);
        assert_eq!(r[0], 0.0);
        assert!(r.contains(&-50.0) && r.contains(&50.0));
    }

    #[test]
    fn tracking_keeps_the_unrotated_view_the_last_winner_and_the_half_steps_beside_it() {
        let cfg = ServoConfig::default();
        assert_eq!(cfg.tracking_rotations(0.0), [0.0, -5.0, 5.0]);
        assert_eq!(cfg.tracking_rotations(30.0), [0.0, 30.0, 25.0, 35.0]);
        assert_eq!(cfg.tracking_rotations(-50.0), [0.0, -50.0, -45.0]);
        assert_eq!(cfg.tracking_rotations(5.0), [0.0, 5.0, 10.0]);
        let fixed = ServoConfig {
            rotation_max_deg: 0.0,
            ..Default::default()
        };
        assert_eq!(fixed.tracking_rotations(0.0), [0.0]);
    }

    #[test]
    fn half_steps_lie_between_every_two_candidates() {
        let r = ServoConfig::default().half_step_rotations();
        let expected = [0.0, -5.0, 5.0, -15.0, 15.0, -25.0, 25.0, -35.0, 35.0, -45.0, 45.0];
        assert_eq!(r, expected, "the unrotated view first: it alone can be aligned");
        let fixed = ServoConfig {
            rotation_max_deg: 0.0,
            ..Default::default()
        };
        assert_eq!(fixed.half_step_rotations(), [0.0]);
    }

    #[test]
    fn every_rotation_is_the_candidates_then_the_half_steps() {
        let cfg = ServoConfig::default();
        let r = cfg.every_rotation();
        assert_eq!(r.len(), 21);
        assert_eq!(r[..11], cfg.rotations()[..]);
        assert_eq!(r[11..], cfg.half_step_rotations()[1..]);
    }

    #[test]
    fn a_centred_unrotated_target_is_aligned() {
        let d = decide(
            &ServoConfig::default(),
            &[c(0.0, 0.9, 321.0, 240.0), c(10.0, 0.7, 0.0, 0.0)],
            640,
            480,
        );
        assert!(d.seen && d.aligned);
        assert_eq!((d.du, d.dv), (1.5, 0.5));
    }

    #[test]
    fn a_rotated_view_wins_only_past_the_hysteresis() {
        let cfg = ServoConfig::default();
        let close = [c(0.0, 0.80, 319.5, 239.5), c(10.0, 0.81, 319.5, 239.5)];
        assert_eq!(decide(&cfg, &close, 640, 480).winner, 0);
        let clear = [c(0.0, 0.80, 319.5, 239.5), c(10.0, 0.85, 300.0, 239.5)];
        let d = decide(&cfg, &clear, 640, 480);
        assert_eq!((d.winner, d.yaw_deg, d.aligned), (1, 10.0, false));
        assert_eq!(d.du, -19.5);
    }

    #[test]
    fn a_saturated_score_points_at_the_middle_of_its_plateau() {
        let cfg = ServoConfig::default();
        let at = |r: f32, s: f32| c(r, s, 319.5, 239.5);
        // The teal pentagon turned 10.3 degrees (dev layout 118, whole search).
        let whole = [
            at(0.0, 0.98),
            at(-10.0, 0.83),
            at(10.0, 1.0),
            at(-20.0, 0.63),
            at(20.0, 0.99),
        ];
        assert_eq!(decide(&cfg, &whole, 640, 480).yaw_deg, 10.0);
        // A plateau runs only over neighbouring rotations: the unrotated view, 25 degrees
        // from the tracked ones, is not part of theirs.
        let tracked = [at(0.0, 0.99), at(30.0, 1.0), at(25.0, 1.0), at(35.0, 0.99)];
        assert_eq!(decide(&cfg, &tracked, 640, 480).yaw_deg, 30.0);
        // Even, the middle falls between two: the unrotated view wins the tie.
        let even = [at(0.0, 0.99), at(-5.0, 0.95), at(5.0, 1.0)];
        assert_eq!(decide(&cfg, &even, 640, 480).winner, 0);
    }

    #[test]
    fn below_the_floor_nothing_is_seen() {
        let d = decide(
            &ServoConfig::default(),
            &[c(0.0, 0.3, 10.0, 10.0), c(10.0, 0.4, 0.0, 0.0)],
            640,
            480,
        );
        assert!(!d.seen && !d.aligned);
        assert_eq!((d.du, d.dv, d.yaw_deg), (0.0, 0.0, 0.0));
    }

    #[test]
    fn a_tracked_target_is_kept_below_the_floor_that_finds_it() {
        let cfg = ServoConfig::default();
        let dipped = [c(0.0, 0.1, 300.0, 239.5), c(20.0, 0.4, 300.0, 239.5)];
        assert!(!decide(&cfg, &dipped, 640, 480).seen, "not found at 0.4");
        let kept = decide(&cfg.tracking(), &dipped, 640, 480);
        assert!(kept.seen && kept.yaw_deg == 20.0, "kept at 0.4");
        let gone = [c(0.0, 0.1, 300.0, 239.5), c(20.0, 0.2, 300.0, 239.5)];
        assert!(!decide(&cfg.tracking(), &gone, 640, 480).seen);
        let zero = ServoConfig {
            confidence_floor: 0.0,
            ..Default::default()
        };
        assert_eq!(zero.tracking().confidence_floor, 0.0, "never above the floor");
    }

    #[test]
    fn bad_settings_are_refused() {
        let bad = ServoConfig {
            tolerance_px: f32::NAN,
            ..Default::default()
        };
        assert!(bad.check().is_err());
        assert!(ServoConfig::default().check().is_ok());
    }
}
