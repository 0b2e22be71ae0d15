//! The terminal teach pendant: keys move and turn the gripper, Enter confirms the pose.
//! Used by `cellhost jog` and by a teach step guided `by: pendant`.
//!
//! A terminal reports key presses (and their auto-repeat), not releases: a key keeps the arm
//! moving for HOLD after its last press, so holding a key moves smoothly and letting go stops
//! within HOLD. Twists are streamed at RATE; the cell's deadman stops the arm if this dies.

use crate::ctx::{Ctx, T};
use cell_client::Cell;
use cell_protocol::{Pose, Twist};
use crossterm::event::{self, Event, KeyCode, KeyEventKind};
use crossterm::terminal;
use std::io::{IsTerminal, Write};
use std::time::{Duration, Instant};

const HOLD: Duration = Duration::from_millis(150);
const RATE: Duration = Duration::from_millis(20);
/// How often the tool pose line is redrawn (a person reads no faster).
const SHOW: Duration = Duration::from_millis(100);
const SPEEDS: [f64; 3] = [0.005, 0.02, 0.05];

pub const KEYS: &str =
    "arrows: x/y   PgUp/PgDn: up/down   q/e: turn   1/2/3: slow/medium/fast   Enter: confirm   Esc: abort";

/// Leaves raw mode however the pendant ends.
struct Raw;

impl Raw {
    fn enter() -> anyhow::Result<Self> {
        terminal::enable_raw_mode()?;
        Ok(Self)
    }
}

impl Drop for Raw {
    fn drop(&mut self) {
        let _ = terminal::disable_raw_mode();
    }
}

/// Runs the pendant until Enter (returns the tool pose) or Esc (an error).
pub fn jog(cell: &Cell, title: &str) -> anyhow::Result<Pose> {
    anyhow::ensure!(
        std::io::stdin().is_terminal(),
        "the teach pendant needs an interactive terminal (for scripted runs in the simulator, guide with by: sim_operator)"
    );
    eprintln!("{title}\r\n{KEYS}\r");
    let _raw = Raw::enter()?;
    let mut speed = SPEEDS[1];
    let mut held: Option<(Twist, Instant)> = None;
    let mut shown = Instant::now() - SHOW;
    let result = 'jog: loop {
        if let Err(e) = cell.check() {
            break Err(e.into());
        }
        // Every key that is waiting, not one per pass: on a busy controller a backlog of
        // auto-repeats would keep the arm moving after the operator let go.
        let mut wait = RATE;
        while event::poll(wait)? {
            wait = Duration::ZERO;
            let Event::Key(k) = event::read()? else {
                continue;
            };
            if k.kind == KeyEventKind::Release {
                continue;
            }
            let (v, w) = (speed, speed * 8.0);
            let t = |x, y, z, wz| Some((Twist::new(x, y, z, wz), Instant::now()));
            match k.code {
                KeyCode::Right => held = t(v, 0.0, 0.0, 0.0),
                KeyCode::Left => held = t(-v, 0.0, 0.0, 0.0),
                KeyCode::Up => held = t(0.0, v, 0.0, 0.0),
                KeyCode::Down => held = t(0.0, -v, 0.0, 0.0),
                KeyCode::PageUp => held = t(0.0, 0.0, v, 0.0),
                KeyCode::PageDown => held = t(0.0, 0.0, -v, 0.0),
                KeyCode::Char('q') => held = t(0.0, 0.0, 0.0, w),
                KeyCode::Char('e') => held = t(0.0, 0.0, 0.0, -w),
                KeyCode::Char(c @ '1'..='3') => speed = SPEEDS[c as usize - '1' as usize],
                KeyCode::Enter => {
                    let _ = cell.twist(&Twist::zero());
                    break 'jog Ok(cell.fresh_state(T)?.ee_pose);
                }
                KeyCode::Esc => break 'jog Err(anyhow::anyhow!("the operator aborted at the pendant")),
                _ => {}
            }
        }
        let twist = match held {
            Some((t, at)) if at.elapsed() < HOLD => t,
            _ => Twist::zero(),
        };
        cell.twist(&twist)?;
        if shown.elapsed() >= SHOW
            && let Ok(s) = cell.state(Duration::from_millis(1))
        {
            shown = Instant::now();
            let [x, y, z] = s.ee_pose.xyz();
            eprint!(
                "\r  tool [{x:.3}, {y:.3}, {z:.3}] yaw {:6.1} deg  speed {:.0} mm/s   ",
                s.ee_pose.yaw().to_degrees(),
                speed * 1e3
            );
            let _ = std::io::stderr().flush();
        }
    };
    let _ = cell.twist(&Twist::zero());
    eprintln!("\r");
    result
}

/// A teach step guided by a person: jog to the grasp pose of `object`, confirm.
pub fn guide(ctx: &mut Ctx, object: &str) -> anyhow::Result<Pose> {
    ctx.report.log(format!(
        "  guide the gripper to the grasp pose of {object}, then press Enter"
    ));
    let pose = jog(&ctx.cell, &format!("teach {object}: the pendant"))?;
    ctx.report.log(format!(
        "  the operator confirmed {}",
        crate::value::Value::Pose(pose)
    ));
    Ok(pose)
}
