//! A short soak: twelve picks in a row in one host process, then one on a realtime clock, with the
//! ceilings a cell left alone relies on (`cargo xtask soak` runs the long one).

use e2e::bin;
use e2e::soak::{Pick, Summary};

#[test]
fn picks_in_a_row_lose_nothing_and_grow_no_handles() {
    let out = tempfile::tempdir().unwrap();
    let done = std::process::Command::new(bin("soak"))
        .args([
            "--picks",
            "13",
            "--realtime",
            "1",
            "--plugin",
            "template-match",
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
    assert_eq!(picks.len(), 13);
    assert_eq!(picks.iter().filter(|p| p.clock == "realtime").count(), 1);
    let s: Summary =
        serde_json::from_str(&std::fs::read_to_string(out.path().join("summary.json")).unwrap()).unwrap();
    // Every pick ended cleanly: held, or a reported stop; none lost.
    assert_eq!((s.lost, s.held + s.failed), (0, 13), "{s:?}");
    assert!(s.held >= 11, "{s:?}");
    // One host process ran the twelve lockstep picks (unless one failed): nothing it holds
    // grew after the warm-up (half of them).
    let (threads, fds) = (s.host_threads.unwrap(), s.host_fds.unwrap());
    assert!(threads.increase() <= 1.0 && fds.increase() <= 1.0, "{s:?}");
    // The goal's ceiling (issue 27: flat within 10% after the warm-up), on a short warm-up:
    // the last third of the picks against the first third after it. One pick's sample may
    // land on a transient high (79 -> 87 -> 79 MB once the picks took 8 s instead of 30):
    // that is bounded apart, not counted as growth.
    let rss = s.host_rss_mb.unwrap();
    assert!(
        rss.trend() < 0.10,
        "host memory grew {:.0}%: {s:?}",
        rss.trend() * 100.0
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
    for png in ["memory.png", "handles.png"] {
        image::open(out.path().join(png)).expect(png);
    }
}
