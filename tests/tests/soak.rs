//! A short soak: picks in a row in one host process, then one on a realtime clock, with the
//! ceilings a cell left alone relies on (`cargo xtask soak` runs the long one).

use e2e::bin;
use e2e::soak::{Pick, Summary};

#[test]
fn picks_in_a_row_lose_nothing_and_grow_no_handles() {
    let out = tempfile::tempdir().unwrap();
    let done = std::process::Command::new(bin("soak"))
        .args([
            "--picks",
            "4",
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
    assert_eq!(picks.len(), 4);
    assert_eq!(picks.iter().filter(|p| p.clock == "realtime").count(), 1);
    let s: Summary =
        serde_json::from_str(&std::fs::read_to_string(out.path().join("summary.json")).unwrap()).unwrap();
    // Every pick ended cleanly: held, or a reported stop; none lost.
    assert_eq!((s.lost, s.held + s.failed), (0, 4), "{s:?}");
    assert!(s.held >= 3, "{s:?}");
    // One host process ran the three lockstep picks: nothing it holds grew after the first.
    let (threads, fds) = (s.host_threads.unwrap(), s.host_fds.unwrap());
    assert!(threads.increase() <= 1.0 && fds.increase() <= 1.0, "{s:?}");
    // The goal's ceiling (issue 27: flat within 10% after the warm-up), on a short warm-up.
    let rss = s.host_rss_mb.unwrap();
    assert!(
        rss.ratio() < 0.10,
        "host memory grew {:.0}%: {s:?}",
        rss.ratio() * 100.0
    );
    let (sim_fds, sockets) = (s.sim_fds.unwrap(), s.sim_sockets.unwrap());
    assert!(sim_fds.increase() <= 1.0 && sockets.increase() <= 1.0, "{s:?}");
    assert!(s.sim_rss_mb.unwrap().ratio() < 0.10, "{s:?}");
    // A pick adds its servo record and a few overlays to the report, not more.
    assert!(s.reports_mb_per_pick < 1.5, "{s:?}");
    for png in ["memory.png", "handles.png"] {
        image::open(out.path().join(png)).expect(png);
    }
}
