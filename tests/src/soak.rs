//! What the soak (src/bin/soak.rs) records per pick, and what it makes of them: the summary
//! its ceilings are judged on, and the pictures.

use serde::{Deserialize, Serialize};
use std::path::Path;

/// The picks before this many are the warm-up: growth is measured from the state after them.
pub const WARM_UP: usize = 20;

/// One process, as /proc says.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct Usage {
    pub pid: u32,
    pub rss_mb: f64,
    pub threads: u64,
    pub fds: u64,
    pub sockets: u64,
}

impl Usage {
    pub fn of(pid: u32) -> std::io::Result<Self> {
        let proc = std::path::PathBuf::from(format!("/proc/{pid}"));
        let status = std::fs::read_to_string(proc.join("status"))?;
        let field = |name: &str| -> u64 {
            status
                .lines()
                .find_map(|l| l.strip_prefix(name))
                .and_then(|v| v.split_whitespace().next()?.parse().ok())
                .unwrap_or(0)
        };
        let (mut fds, mut sockets) = (0, 0);
        for fd in std::fs::read_dir(proc.join("fd"))? {
            fds += 1;
            let link = std::fs::read_link(fd?.path()).unwrap_or_default();
            sockets += link.to_string_lossy().starts_with("socket:") as u64;
        }
        Ok(Self {
            pid,
            rss_mb: field("VmRSS:") as f64 / 1024.0,
            threads: field("Threads:"),
            fds,
            sockets,
        })
    }
}

#[derive(Debug, Serialize, Deserialize)]
pub struct Pick {
    pub pick: usize,
    pub clock: String,
    /// held, failed (a clean, reported stop), or lost (the host ended without saying why).
    pub outcome: String,
    pub error: Option<String>,
    pub wall_s: f64,
    /// The host process that ran the pick, sampled at its end.
    pub host: Option<Usage>,
    pub sim: Usage,
    /// The report folders, their recordings left out.
    pub reports_mb: f64,
    /// The largest recording so far (records from before recordings: 0).
    #[serde(default)]
    pub recording_mb: f64,
}

/// How a quantity moved after the warm-up: its value then, the largest after, the last, and
/// the medians of the first and the last third of the picks after it (a trend, where one
/// pick's sample of a process's memory may land on a transient high).
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct Growth {
    pub after_warm_up: f64,
    pub max: f64,
    pub last: f64,
    pub early: f64,
    pub late: f64,
    /// The median of every value after the warm-up (records from before it: 0).
    #[serde(default)]
    pub settled: f64,
    /// The straight line fitted to the values after the warm-up: its rise from the first to
    /// the last over their mean, and the low end of that rise's 95% interval. A climb lifts
    /// both; samples that only scatter (a process's memory sampled at one moment of each
    /// pick, ±15% here) leave the low end below 0.
    #[serde(default)]
    pub rise: f64,
    #[serde(default)]
    pub rise_low: f64,
}

/// Student's t, two-sided 95%, by degrees of freedom 1..=30 (beyond: 2.0).
const T_975: [f64; 30] = [
    12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160, 2.145, 2.131,
    2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042,
];

/// The least-squares line through `y` (at 0, 1, ...): its rise over the span relative to the
/// mean, and the low end of its 95% interval (the rise itself with fewer than 3 values).
fn rise(y: &[f64]) -> (f64, f64) {
    let n = y.len();
    if n < 2 {
        return (0.0, 0.0);
    }
    let (nf, xm) = (n as f64, (n - 1) as f64 / 2.0);
    let ym = y.iter().sum::<f64>() / nf;
    let sxx: f64 = (0..n).map(|i| (i as f64 - xm).powi(2)).sum();
    let b = (0..n).map(|i| (i as f64 - xm) * (y[i] - ym)).sum::<f64>() / sxx;
    let span = (nf - 1.0) / ym;
    if n < 3 {
        return (b * span, b * span);
    }
    let residual: f64 = (0..n).map(|i| (y[i] - ym - b * (i as f64 - xm)).powi(2)).sum();
    let se = (residual / (nf - 2.0) / sxx).sqrt();
    let t = T_975.get(n - 3).copied().unwrap_or(2.0);
    (b * span, (b - t * se) * span)
}

fn median(values: &[f64]) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    (v[(n - 1) / 2] + v[n / 2]) / 2.0
}

impl Growth {
    /// None with no pick after the warm-up.
    fn of(values: &[f64], warm_up: usize) -> Option<Self> {
        let base = *values.get(warm_up.checked_sub(1)?)?;
        let after = &values[warm_up..];
        let third = after.len().div_ceil(3);
        let (rise, rise_low) = rise(after);
        (!after.is_empty()).then(|| Self {
            after_warm_up: base,
            max: after.iter().copied().fold(base, f64::max),
            last: *after.last().unwrap_or(&base),
            early: median(&after[..third]),
            late: median(&after[after.len() - third..]),
            settled: median(after),
            rise,
            rise_low,
        })
    }

    /// The largest value after the warm-up over where the process settled, less one: a
    /// transient high. Settled is the larger of the first third's median and the median of
    /// every value after the warm-up, so that neither a few low samples early nor memory
    /// falling over the picks reads as a peak. (Against the one sample that ends the warm-up,
    /// itself of the ±15% scatter, a host whose memory fell 21% over the picks read as a 36%
    /// peak: 85.6 MB over a low sample of 62.9. Against the first third's median alone, four
    /// samples of a 24-pick soak, a flat run read 25.1%: two of the four were low.) A climb
    /// is the fitted rise's to catch (`rise_low`).
    pub fn ratio(&self) -> f64 {
        self.max / self.early.max(self.settled) - 1.0
    }

    /// The last third's median over the first third's, less one: growth, not a high sample.
    pub fn trend(&self) -> f64 {
        self.late / self.early - 1.0
    }

    pub fn increase(&self) -> f64 {
        self.max - self.after_warm_up
    }
}

#[derive(Debug, Serialize, Deserialize)]
pub struct Summary {
    pub picks: usize,
    pub held: usize,
    pub failed: usize,
    pub lost: usize,
    pub wall_s: f64,
    pub median_pick_s: f64,
    /// The picks growth is measured after (WARM_UP, or half the picks of a short soak).
    pub warm_up: usize,
    /// Over the picks of the host process whose memory grew most.
    pub host_rss_mb: Option<Growth>,
    /// That process's picks, and how many host processes ran the soak.
    pub host_picks: usize,
    pub host_processes: usize,
    pub host_threads: Option<Growth>,
    pub host_fds: Option<Growth>,
    pub sim_rss_mb: Option<Growth>,
    pub sim_threads: Option<Growth>,
    pub sim_fds: Option<Growth>,
    pub sim_sockets: Option<Growth>,
    pub reports_mb_per_pick: f64,
    /// The largest recording at the end (a host run's `run.mcap`, capped).
    pub recording_mb: f64,
}

pub fn summary(picks: &[Pick], wall_s: f64) -> Summary {
    let count = |o: &str| picks.iter().filter(|p| p.outcome == o).count();
    let mut times: Vec<f64> = picks.iter().map(|p| p.wall_s).collect();
    times.sort_by(f64::total_cmp);
    // Growth is measured within one host process (a failed pick ends one, the realtime part
    // starts one): the summary keeps the process whose memory grew most.
    let mut runs: Vec<Vec<Usage>> = vec![];
    for h in picks.iter().filter_map(|p| p.host) {
        match runs.last_mut() {
            Some(run) if run[0].pid == h.pid => run.push(h),
            _ => runs.push(vec![h]),
        }
    }
    let grown = |run: &Vec<Usage>| {
        Growth::of(
            &run.iter().map(|u| u.rss_mb).collect::<Vec<_>>(),
            WARM_UP.min(run.len() / 2),
        )
        .map_or(f64::MIN, |g| g.ratio())
    };
    let host = runs
        .iter()
        .max_by(|a, b| grown(a).total_cmp(&grown(b)))
        .cloned()
        .unwrap_or_default();
    let host_warm = WARM_UP.min(host.len() / 2);
    let warm_up = WARM_UP.min(picks.len() / 2);
    let of_host = |f: fn(&Usage) -> f64| Growth::of(&host.iter().map(f).collect::<Vec<_>>(), host_warm);
    let of_sim =
        |f: fn(&Usage) -> f64| Growth::of(&picks.iter().map(|p| f(&p.sim)).collect::<Vec<_>>(), warm_up);
    let reports = |p: Option<&Pick>| p.map_or(0.0, |p| p.reports_mb);
    Summary {
        picks: picks.len(),
        held: count("held"),
        failed: count("failed"),
        lost: count("lost"),
        wall_s,
        median_pick_s: times.get(times.len() / 2).copied().unwrap_or(0.0),
        warm_up,
        host_rss_mb: of_host(|u| u.rss_mb),
        host_picks: host.len(),
        host_processes: runs.len(),
        host_threads: of_host(|u| u.threads as f64),
        host_fds: of_host(|u| u.fds as f64),
        sim_rss_mb: of_sim(|u| u.rss_mb),
        sim_threads: of_sim(|u| u.threads as f64),
        sim_fds: of_sim(|u| u.fds as f64),
        sim_sockets: of_sim(|u| u.sockets as f64),
        reports_mb_per_pick: (reports(picks.last()) - reports(picks.first()))
            / picks.len().max(2).saturating_sub(1) as f64,
        recording_mb: picks.iter().map(|p| p.recording_mb).fold(0.0, f64::max),
    }
}

/// memory.png (resident memory of host and simulator over the picks) and handles.png
/// (threads and open files).
pub fn plots(picks: &[Pick], dir: &Path) -> anyhow::Result<()> {
    let series = |name: &str, f: &dyn Fn(&Pick) -> Option<f64>| {
        let points = picks
            .iter()
            .filter_map(|p| Some(((p.pick + 1) as f64, f(p)?)))
            .collect();
        (name.to_string(), points)
    };
    let memory = [
        series("host", &|p| p.host.map(|h| h.rss_mb)),
        series("simulator", &|p| Some(p.sim.rss_mb)),
    ];
    let top = |s: &[(String, Vec<(f64, f64)>)]| {
        s.iter()
            .flat_map(|(_, v)| v.iter().map(|p| p.1))
            .fold(1.0, f64::max)
            * 1.15
    };
    graspnet::plot::lines(
        &dir.join("memory.png"),
        "resident memory over the soak",
        ("pick", "MB"),
        0.0..top(&memory),
        &memory,
    )?;
    let handles = [
        series("host threads", &|p| p.host.map(|h| h.threads as f64)),
        series("host open files", &|p| p.host.map(|h| h.fds as f64)),
        series("simulator threads", &|p| Some(p.sim.threads as f64)),
        series("simulator open files", &|p| Some(p.sim.fds as f64)),
    ];
    graspnet::plot::lines(
        &dir.join("handles.png"),
        "threads and open files over the soak",
        ("pick", "count"),
        0.0..top(&handles),
        &handles,
    )
}

#[cfg(test)]
mod tests {
    use super::Growth;

    #[test]
    fn a_transient_high_is_a_peak_not_a_trend_and_a_climb_is_both() {
        let noisy = Growth::of(&[80.0, 79.0, 80.0, 87.0, 79.0, 80.0, 79.0, 81.0, 80.0, 80.0], 2).unwrap();
        assert!(noisy.ratio() > 0.08 && noisy.trend().abs() < 0.02, "{noisy:?}");
        let climb: Vec<f64> = (0..20).map(|i| 100.0 + 3.0 * i as f64).collect();
        let g = Growth::of(&climb, 5).unwrap();
        // Its highest value is well over where it sat in the middle too.
        assert!(g.trend() > 0.2 && g.ratio() > 0.15, "{g:?}");
        assert!(g.rise_low > 0.3, "{g:?}");
    }

    /// The suite's soak with an evaluation running beside it: the warm-up ended on a low
    /// sample, then memory fell over the picks. Not a peak.
    #[test]
    fn a_warm_up_that_ends_on_a_low_sample_makes_no_peak() {
        let fell = [
            70.0, 75.0, 62.9, 82.0, 85.6, 80.0, 78.0, 70.0, 66.0, 63.0, 62.0, 64.0,
        ];
        let g = Growth::of(&fell, 3).unwrap();
        assert!(g.ratio() < 0.1 && g.trend() < -0.15, "{g:?}");
    }

    /// A flat run whose first four samples after the warm-up held two low ones (the suite's
    /// soak of 2026-12-24 read a 25.1% peak over their median, 90.7 MB; the samples here are
    /// shaped after it): one high sample against where the process settled, not a peak.
    #[test]
    fn low_samples_early_make_no_peak_of_a_flat_run() {
        let flat = [
            95.0, 95.0, 86.0, 90.0, 91.4, 100.0, 113.4, 98.0, 104.0, 96.0, 101.0, 99.0, 97.0,
        ];
        let g = Growth::of(&flat, 1).unwrap();
        assert!(g.max / g.early - 1.0 > 0.25, "{g:?}");
        assert!(g.ratio() < 0.2, "{g:?}");
    }

    /// The short soak's samples of one run (host MB, picks 13-24): they scatter 62-90 MB, and
    /// their medians of the first and last thirds differ by 15%; the fitted rise's interval
    /// reaches below 0. A climb of 1 MB a pick from 80 MB with the same scatter does not.
    #[test]
    fn scatter_is_not_a_climb_and_a_climb_under_scatter_is() {
        let scatter = [
            72.0, 78.0, 83.0, 66.0, 80.0, 85.0, 74.0, 62.0, 83.0, 85.0, 88.0, 88.0,
        ];
        let mut with_warm_up = vec![80.0];
        with_warm_up.extend(scatter);
        let g = Growth::of(&with_warm_up, 1).unwrap();
        assert!(g.trend() > 0.10 && g.rise_low < 0.0, "{g:?}");
        let climbing: Vec<f64> = with_warm_up
            .iter()
            .enumerate()
            .map(|(i, v)| v + 4.0 * i as f64)
            .collect();
        let g = Growth::of(&climbing, 1).unwrap();
        assert!(g.rise_low > 0.10, "{g:?}");
    }
}
