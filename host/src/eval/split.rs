//! Which layouts are for developing and which for reporting. Every failure diagnosed and
//! fixed so far was found on layouts of the development split; a figure that says what a user
//! will get comes from layouts nobody has looked at while changing the code: the report
//! split, fixed here so that no command line can move it (docs/evaluation.md, "The rule").

use std::ops::Range;

/// A block's layouts are drawn from `sim_shuffle` seeds `seed + BLOCK_STRIDE * index` (its
/// index in cell.yaml), so that each block meets its own moves and turns.
pub const BLOCK_STRIDE: u64 = 1000;

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Split {
    /// Seeds 0-499: for developing and tuning, as much as one likes.
    Dev,
    /// Seeds 500-999: for the figures in the README and docs/evaluation.md only.
    Report,
}

impl Split {
    pub fn seeds(self) -> Range<u64> {
        match self {
            Split::Dev => 0..500,
            Split::Report => 500..BLOCK_STRIDE,
        }
    }

    /// `count` seeds of this split from its `first` on (counted from the split's start).
    pub fn take(self, first: u64, count: u64) -> anyhow::Result<Range<u64>> {
        let all = self.seeds();
        let from = all.start + first;
        anyhow::ensure!(
            from + count <= all.end,
            "the {self:?} split has seeds {}..{}: --first-seed {first} with {count} seeds runs past its end",
            all.start,
            all.end
        );
        Ok(from..from + count)
    }

    /// The split an episode's or a scene's seed belongs to.
    pub fn of(seed: u64) -> Option<Split> {
        [Split::Dev, Split::Report]
            .into_iter()
            .find(|s| s.seeds().contains(&seed))
    }
}

/// The `sim_shuffle` seed of a block's layout `seed`.
pub fn layout_seed(block_index: usize, seed: u64) -> u64 {
    seed + BLOCK_STRIDE * block_index as u64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_splits_never_share_a_layout() {
        let (dev, report) = (Split::Dev.seeds(), Split::Report.seeds());
        assert!(dev.end <= report.start && report.end <= BLOCK_STRIDE);
        // Every block's layouts of one split stay clear of every block's of either split.
        let ranges: Vec<(u64, u64)> = (0..10)
            .flat_map(|b| {
                [dev.clone(), report.clone()].map(|r| (layout_seed(b, r.start), layout_seed(b, r.end - 1)))
            })
            .collect();
        for (i, a) in ranges.iter().enumerate() {
            for b in &ranges[i + 1..] {
                assert!(a.1 < b.0 || b.1 < a.0, "{a:?} and {b:?} overlap");
            }
        }
        assert_eq!(Split::Report.take(0, 20).unwrap(), 500..520);
        assert!(Split::Dev.take(490, 20).is_err(), "past the split's end");
        assert_eq!(Split::of(3), Some(Split::Dev));
        assert_eq!(Split::of(512), Some(Split::Report));
    }
}
