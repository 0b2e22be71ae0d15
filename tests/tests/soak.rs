//! A short soak: 24 picks in a row in one host process, then one on a realtime clock, with the
//! ceilings a cell left alone relies on (`cargo xtask soak` runs the long one).

use e2e::bin;
use e2e::soak::{Pick, Summary};

#[test]
fn picks_in_a_row_lose_nothing_and_grow_no_handles() {
    let out = tempfile::tempdir().unwrap();
    let done = std::process::Command::new(bin("soak"))
        .args([
            "--picks",
            "25",
            "--realtime",
            "1",
            "--plugin",
            "template-match",
            // A cap the picks reach: the recording stops growing there.
            "--record-cap-mb",
            "24",
            "--out",
        ])
        .arg(out.path())
        .status()
        .expect("soak runs");
    assert!(done.success());
    let picks: Vec<Pick> = std::fs::read_to_string(out.path().join("soak.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(picks.len(), 25);
    assert_eq!(picks.iter().filter(|p| p.clock == "realtime").count(), 1);
    let s: Summary =
        serde_json::from_str(&std::fs::read_to_string(out.path().join("summary.json")).unwrap()).unwrap();
    // Every pick ended cleanly: held, or a reported stop; none lost.
    assert_eq!((s.lost, s.held + s.failed), (0, 25), "{s:?}");
    assert!(s.held >= 23, "{s:?}");
    // One host process ran the 24 lockstep picks (unless one failed): nothing it holds
    // grew after the warm-up (half of them).
    let (threads, fds) = (s.host_threads.unwrap(), s.host_fds.unwrap());
    assert!(threads.increase() <= 1.0 && fds.increase() <= 1.0, "{s:?}");
    // The goal's ceiling (issue 27: flat within 10% after the warm-up): no climb of 10% over
    // the picks after the warm-up. A climb is the fitted line's rise, at the low end of its
    // 95% interval: the host's memory, sampled at one moment of each pick, scatters ±15%
    // (62-90 MB in one run, 69-83 in another of the same build; mimalloc's retained memory),
    // and the medians of two thirds of 4-6 picks each moved 12-15% on scatter alone.
    // One pick's sample may land on a transient high: that is bounded apart (ratio).
    let rss = s.host_rss_mb.unwrap();
    assert!(
        rss.rise_low < 0.10,
        "host memory climbed at least {:.0}% over the picks: {s:?}",
        rss.rise_low * 100.0
    );
    assert!(
        rss.ratio() < 0.25,
        "host memory peaked {:.0}% up: {s:?}",
        rss.ratio() * 100.0
    );
    let (sim_fds, sockets) = (s.sim_fds.unwrap(), s.sim_sockets.unwrap());
    assert!(sim_fds.increase() <= 1.0 && sockets.increase() <= 1.0, "{s:?}");
    let sim = s.sim_rss_mb.unwrap();
    assert!(sim.trend() < 0.10 && sim.ratio() < 0.25, "{s:?}");
    // A pick adds its servo record and a few overlays to the report, not more.
    assert!(s.reports_mb_per_pick < 1.5, "{s:?}");
    // Its recording grows to its cap and little further: the log, steps and answers go on
    // past it (a few tens of kB a pick), up to a tenth over it; the file's own index adds
    // a few per cent.
    let cap_mb = 24.0 * (1u64 << 20) as f64 / 1e6;
    assert!(
        s.recording_mb > 0.8 * cap_mb && s.recording_mb < 1.15 * cap_mb,
        "the recording is {:.1} MB, its cap {cap_mb:.1} MB: {s:?}",
        s.recording_mb
    );
    for png in ["memory.png", "handles.png"] {
        image::open(out.path().join(png)).expect(png);
    }
}
