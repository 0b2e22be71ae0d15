//! The teach pendant in a real terminal (a pty): held keys jog the arm of a realtime cell,
//! letting go stops it, Enter teaches the pose it stopped at; Esc aborts and teaches nothing.

use e2e::{Sim, T, Workspace, bin};
use portable_pty::{CommandBuilder, PtySize, native_pty_system};
use std::io::{Read, Write};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// `cellhost run` in a terminal of its own: what it prints, and the keyboard.
struct Terminal {
    child: Box<dyn portable_pty::Child + Send + Sync>,
    keys: Box<dyn Write + Send>,
    screen: Arc<Mutex<String>>,
}

impl Terminal {
    fn run(args: &[&str]) -> Self {
        let pty = native_pty_system()
            .openpty(PtySize {
                rows: 40,
                cols: 160,
                pixel_width: 0,
                pixel_height: 0,
            })
            .expect("a pty");
        let mut cmd = CommandBuilder::new(bin("cellhost"));
        cmd.args(args);
        let child = pty.slave.spawn_command(cmd).expect("cellhost starts");
        drop(pty.slave);
        let mut out = pty.master.try_clone_reader().unwrap();
        let screen = Arc::new(Mutex::new(String::new()));
        let s = screen.clone();
        std::thread::spawn(move || {
            let mut buf = [0u8; 4096];
            while let Ok(n) = out.read(&mut buf) {
                if n == 0 {
                    break;
                }
                s.lock().unwrap().push_str(&String::from_utf8_lossy(&buf[..n]));
            }
        });
        let keys = pty.master.take_writer().unwrap();
        // The master must outlive the child's use of the terminal.
        std::mem::forget(pty.master);
        Self { child, keys, screen }
    }

    fn wait_for(&self, text: &str) {
        let deadline = Instant::now() + Duration::from_secs(60);
        while !self.screen.lock().unwrap().contains(text) {
            assert!(
                Instant::now() < deadline,
                "`{text}` never appeared:\n{}",
                self.screen.lock().unwrap()
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// A key held down for `secs`: the terminal repeats it about 30 times a second.
    fn hold(&mut self, key: &[u8], secs: f64) {
        let until = Instant::now() + Duration::from_secs_f64(secs);
        while Instant::now() < until {
            self.keys.write_all(key).unwrap();
            self.keys.flush().unwrap();
            std::thread::sleep(Duration::from_millis(33));
        }
    }

    fn press(&mut self, key: &[u8]) {
        self.keys.write_all(key).unwrap();
        self.keys.flush().unwrap();
    }

    fn exit_code(&mut self) -> u32 {
        let deadline = Instant::now() + Duration::from_secs(60);
        loop {
            if let Some(s) = self.child.try_wait().unwrap() {
                return s.exit_code();
            }
            assert!(Instant::now() < deadline, "cellhost did not end");
            std::thread::sleep(Duration::from_millis(50));
        }
    }
}

const RIGHT: &[u8] = b"\x1b[C";
const UP: &[u8] = b"\x1b[A";

#[test]
fn held_keys_jog_the_arm_and_enter_teaches_where_it_stopped() {
    let sim = Sim::start("realtime");
    let c = sim.client();
    let ws = Workspace::new();
    let program = ws.program(
        "teach-by-hand",
        "  - {call: teach, with: {object: red_cube, by: pendant}}\n",
    );
    let run = |ws: &Workspace| {
        let p = program.display().to_string();
        let w = ws.path().display().to_string();
        Terminal::run(&["run", &p, "--workspace", &w, "--connect", &sim.endpoint])
    };

    // Esc: the teach step fails, nothing is written.
    let mut t = run(&ws);
    t.wait_for("then press Enter");
    t.press(b"\x1b");
    assert_eq!(t.exit_code(), 3, "{}", t.screen.lock().unwrap());
    assert!(
        t.screen.lock().unwrap().contains("aborted at the pendant"),
        "{}",
        t.screen.lock().unwrap()
    );
    assert!(!ws.path().join("demos/red_cube").exists());

    let mut t = run(&ws);
    t.wait_for("then press Enter");
    let start = c.fresh_state(T).unwrap().ee_pose.xyz();
    let recorder = c.record_states().unwrap();
    // The middle speed (20 mm/s): 1.5 s of right arrow, then 1 s of up arrow.
    t.hold(RIGHT, 1.5);
    std::thread::sleep(Duration::from_millis(500));
    let after_right = c.fresh_state(T).unwrap().ee_pose.xyz();
    t.hold(UP, 1.0);
    std::thread::sleep(Duration::from_millis(500));
    let stopped = c.fresh_state(T).unwrap();
    std::thread::sleep(Duration::from_millis(300));
    let still = c.fresh_state(T).unwrap();
    let states = recorder.drain();
    t.press(b"\r");
    assert_eq!(t.exit_code(), 0, "{}", t.screen.lock().unwrap());

    let d = |a: [f64; 3], b: [f64; 3], i: usize| b[i] - a[i];
    let end = stopped.ee_pose.xyz();
    eprintln!("jogged {start:?} -> {after_right:?} -> {end:?}");
    // The tool went at the chosen speed, in the cell's own time (a loaded machine may slow
    // the cell's clock, not the tool).
    let top = top_speed(&states);
    assert!((0.016..0.022).contains(&top), "top speed {top} m/s, not 20 mm/s");
    // x only, then y only, each about speed x time (ramps at both ends; the time the keys
    // were held plus at most the pendant's hold and the 500 ms before the reading).
    assert!(
        (0.015..0.04).contains(&d(start, after_right, 0)),
        "{start:?} -> {after_right:?}"
    );
    assert!(
        d(start, after_right, 1).abs() < 0.003,
        "{start:?} -> {after_right:?}"
    );
    assert!(
        (0.01..0.03).contains(&d(after_right, end, 1)),
        "{after_right:?} -> {end:?}"
    );
    assert!(d(start, end, 2).abs() < 0.003, "{start:?} -> {end:?}");
    // Letting go stopped it.
    let drift = (0..3)
        .map(|i| d(end, still.ee_pose.xyz(), i).abs())
        .fold(0.0, f64::max);
    assert!(
        drift < 0.001,
        "the arm drifted {drift} m after the keys were let go"
    );

    // The demonstration holds the pose the operator confirmed.
    let demo = graspnet::demo::Demo::load(&ws.path().join("demos/red_cube")).unwrap();
    let grasp = demo.record.grasp_pose;
    for i in 0..3 {
        assert!(
            (grasp[i] - end[i]).abs() < 0.002,
            "taught {grasp:?}, stopped at {end:?}"
        );
    }
}

/// The highest tool speed over 100 ms of the cell's clock, m/s.
fn top_speed(states: &[cell_protocol::State]) -> f64 {
    let mut top: f64 = 0.0;
    for (i, a) in states.iter().enumerate() {
        let Some(b) = states[i..]
            .iter()
            .find(|b| b.stamp_ns >= a.stamp_ns + 100_000_000)
        else {
            break;
        };
        let dt = (b.stamp_ns - a.stamp_ns) as f64 * 1e-9;
        let (p, q) = (a.ee_pose.xyz(), b.ee_pose.xyz());
        let dist = (0..3).map(|k| (q[k] - p[k]).powi(2)).sum::<f64>().sqrt();
        top = top.max(dist / dt);
    }
    top
}
