//! The realtime clock: simulated time kept on the wall clock.
//!
//! The loop sleeps whenever simulated time runs ahead. When it falls behind (a slow render, a
//! busy machine) it catches up by running unpaced, but never by more than MAX_LAG: a cell that
//! lagged a second must not then run a second at full speed, which would make a held twist
//! travel further than its speed times the time it was held.

use std::time::{Duration, Instant};

/// Falls behind the wall clock by more than this and the realtime clock gives up catching up.
pub const MAX_LAG_S: f64 = 0.1;

pub struct Pacer {
    wall_ref: Instant,
    sim_ref: f64,
    /// How often the loop fell more than MAX_LAG_S behind the wall clock.
    pub overruns: u64,
}

impl Pacer {
    pub fn new(sim_time: f64) -> Self {
        Self::at(sim_time, Instant::now())
    }

    fn at(sim_time: f64, now: Instant) -> Self {
        Self {
            wall_ref: now,
            sim_ref: sim_time,
            overruns: 0,
        }
    }

    /// Starts again from here (after a clock change or a reset).
    pub fn restart(&mut self, sim_time: f64) {
        self.wall_ref = Instant::now();
        self.sim_ref = sim_time;
    }

    /// Sleeps until the wall clock reaches `sim_time`.
    pub fn pace(&mut self, sim_time: f64) {
        if let Some(d) = self.wait(sim_time, Instant::now()) {
            std::thread::sleep(d);
        }
    }

    /// How long to sleep at wall time `now` for the simulation to be at `sim_time`; when it is
    /// more than MAX_LAG_S behind, the reference moves so that it is exactly that far behind.
    fn wait(&mut self, sim_time: f64, now: Instant) -> Option<Duration> {
        let wall = now.saturating_duration_since(self.wall_ref).as_secs_f64();
        let ahead = (sim_time - self.sim_ref) - wall;
        if ahead > 0.0 {
            return Some(Duration::from_secs_f64(ahead));
        }
        if ahead < -MAX_LAG_S {
            self.sim_ref -= -ahead - MAX_LAG_S;
            self.overruns += 1;
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn secs(s: f64) -> Duration {
        Duration::from_secs_f64(s)
    }

    #[test]
    fn simulated_time_ahead_of_the_wall_clock_is_slept_off() {
        let t0 = Instant::now();
        let mut p = Pacer::at(5.0, t0);
        let d = p.wait(5.3, t0 + secs(0.1)).unwrap();
        assert!((d.as_secs_f64() - 0.2).abs() < 1e-6, "{d:?}");
    }

    #[test]
    fn a_lag_is_caught_up_only_to_max_lag_and_then_paced_again() {
        let t0 = Instant::now();
        let mut p = Pacer::at(0.0, t0);
        // One slow second: the simulation stands at 0.2 s when the wall clock is at 1.2 s.
        assert_eq!(p.wait(0.2, t0 + secs(1.2)), None);
        assert_eq!(p.overruns, 1);
        // It is now MAX_LAG behind: running 0.1 s unpaced catches up, then it sleeps again.
        assert_eq!(p.wait(0.25, t0 + secs(1.2)), None);
        let d = p.wait(0.35, t0 + secs(1.2)).expect("ahead again after MAX_LAG");
        assert!((d.as_secs_f64() - 0.05).abs() < 1e-6, "{d:?}");
        // From there on simulated time advances with the wall clock.
        let d = p.wait(1.35, t0 + secs(2.2)).unwrap();
        assert!((d.as_secs_f64() - 0.05).abs() < 1e-6, "{d:?}");
        assert_eq!(p.overruns, 1);
    }
}
