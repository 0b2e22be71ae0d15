//! Small statistics for the evaluation's tables.

/// Wilson's 95% score interval of a success rate (`k` of `n`), as fractions.
pub fn wilson(k: usize, n: usize) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    wilson_rate(k as f64 / n as f64, n as f64)
}

/// Wilson's 95% interval of rate `p` measured on `n` trials' worth of information (`n` need
/// not be whole: an effective sample size).
fn wilson_rate(p: f64, n: f64) -> (f64, f64) {
    let z = 1.959_964;
    let centre = p + z * z / (2.0 * n);
    let half = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt();
    let den = 1.0 + z * z / n;
    (((centre - half) / den).max(0.0), ((centre + half) / den).min(1.0))
}

/// A success rate over clusters of trials (a model's episodes: they share its mistakes, so
/// they are not independent), with a 95% interval that counts the clusters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clustered {
    pub successes: usize,
    pub trials: usize,
    pub clusters: usize,
    pub rate: f64,
    /// How much the spread between clusters widens the interval over independent trials'
    /// (Kish's design effect, at least 1).
    pub design_effect: f64,
    pub lo: f64,
    pub hi: f64,
}

/// `clusters`: (successes, trials) per cluster. The interval is Wilson's on the effective
/// sample size, trials / design effect, the design effect being the variance of the pooled
/// rate as a ratio estimator over clusters against its variance as if every trial were
/// independent. Identical clusters give the plain Wilson interval; one good and one bad model
/// give a wide one, however many episodes each ran.
pub fn clustered(clusters: &[(usize, usize)]) -> Clustered {
    let k: usize = clusters.iter().map(|c| c.0).sum();
    let n: usize = clusters.iter().map(|c| c.1).sum();
    let m = clusters.iter().filter(|c| c.1 > 0).count();
    if n == 0 {
        return Clustered {
            successes: 0,
            trials: 0,
            clusters: 0,
            rate: f64::NAN,
            design_effect: 1.0,
            lo: 0.0,
            hi: 1.0,
        };
    }
    let (kf, nf) = (k as f64, n as f64);
    let p = kf / nf;
    let independent = p * (1.0 - p) / nf;
    let between = match m > 1 {
        true => {
            let sum: f64 = clusters
                .iter()
                .map(|&(y, t)| (y as f64 - p * t as f64).powi(2))
                .sum();
            m as f64 / (m as f64 - 1.0) * sum / (nf * nf)
        }
        false => independent,
    };
    let design_effect = match independent > 0.0 {
        true => (between / independent).max(1.0),
        // Every trial the same way: no spread to measure.
        false => 1.0,
    };
    let (lo, hi) = wilson_rate(p, nf / design_effect);
    Clustered {
        successes: k,
        trials: n,
        clusters: m,
        rate: p,
        design_effect,
        lo,
        hi,
    }
}

pub fn median(mut v: Vec<f64>) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    Some(if v.len().is_multiple_of(2) {
        (v[m - 1] + v[m]) / 2.0
    } else {
        v[m]
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_matches_the_textbook() {
        // 20 of 20: [0.839, 1]; 10 of 20: [0.299, 0.701].
        let (lo, hi) = wilson(20, 20);
        assert!((lo - 0.839).abs() < 1e-3 && hi == 1.0, "{lo} {hi}");
        let (lo, hi) = wilson(10, 20);
        assert!(
            (lo - 0.299).abs() < 1e-3 && (hi - 0.701).abs() < 1e-3,
            "{lo} {hi}"
        );
    }

    #[test]
    fn clusters_that_agree_give_wilsons_interval_and_clusters_that_differ_a_wider_one() {
        // Three models, 20 episodes each, 19 held each: as if independent.
        let even = clustered(&[(19, 20), (19, 20), (19, 20)]);
        assert_eq!((even.successes, even.trials, even.clusters), (57, 60, 3));
        assert!((even.design_effect - 1.0).abs() < 1e-12);
        assert_eq!((even.lo, even.hi), wilson(57, 60));
        // The same 57 of 60, but one model held 17 and another all 20: wider.
        let uneven = clustered(&[(20, 20), (20, 20), (17, 20)]);
        assert_eq!(uneven.rate, even.rate);
        assert!(uneven.design_effect > 1.0, "{uneven:?}");
        assert!(uneven.lo < even.lo, "{uneven:?} against {even:?}");
        // One model held nothing: the interval reaches far down, though 40 of 60 held.
        let bad = clustered(&[(20, 20), (20, 20), (0, 20)]);
        assert!(bad.lo < 0.35 && bad.design_effect > 10.0, "{bad:?}");
        // Every episode held: nothing spreads, Wilson's interval of 60 of 60.
        let all = clustered(&[(20, 20), (20, 20), (20, 20)]);
        assert_eq!((all.lo, all.hi), wilson(60, 60));
    }

    #[test]
    fn median_of_odd_and_even() {
        assert_eq!(median(vec![3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(vec![4.0, 1.0, 2.0, 3.0]), Some(2.5));
        assert_eq!(median(vec![]), None);
    }
}
