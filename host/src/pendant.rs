//! The teach pendant: keys (or the operator page's buttons) move and turn the gripper, Enter
//! (or the page's Confirm) confirms the pose. Used by `cellhost jog` and by a teach step
//! guided `by: pendant`.
//!
//! A terminal reports key presses (and their auto-repeat), not releases: a key keeps the arm
//! moving for HOLD after its last press, so holding a key moves smoothly and letting go stops
//! within HOLD. Twists are streamed at RATE; the cell's deadman stops the arm if this dies.

use crate::ctx::{Ctx, T};
use crate::live::{Event as Shown, Jog};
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

/// What an operator does at a pendant.
enum Input {
    /// Move at this twist for HOLD (a held key or button repeats it).
    Move(Twist),
    Confirm,
    Abort,
    /// A key that changed a setting, or none.
    Other,
}

/// Streams twists at RATE from what `input` says (each call waits at most the time it is
/// given; None when nothing came) until Confirm (the tool pose) or Abort. `show` gets the
/// cell's state every SHOW.
fn drive(
    cell: &Cell,
    input: &mut dyn FnMut(Duration) -> anyhow::Result<Option<Input>>,
    show: &mut dyn FnMut(&cell_protocol::State),
) -> anyhow::Result<Pose> {
    let mut held: Option<(Twist, Instant)> = None;
    let mut shown = Instant::now() - SHOW;
    let result = 'jog: loop {
        if let Err(e) = cell.check() {
            break Err(e.into());
        }
        // Everything that is waiting, not one per pass: on a busy controller a backlog of
        // auto-repeats would keep the arm moving after the operator let go.
        let mut wait = RATE;
        while let Some(i) = input(wait)? {
            wait = Duration::ZERO;
            match i {
                Input::Move(t) => held = Some((t, Instant::now())),
                Input::Confirm => {
                    let _ = cell.twist(&Twist::zero());
                    break 'jog Ok(cell.fresh_state(T)?.ee_pose);
                }
                Input::Abort => break 'jog Err(anyhow::anyhow!("the operator aborted at the pendant")),
                Input::Other => {}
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
            show(&s);
        }
    };
    let _ = cell.twist(&Twist::zero());
    result
}

/// The terminal's keys as pendant inputs (`speed`: the jog speed the number keys set).
fn key(wait: Duration, speed: &mut f64) -> anyhow::Result<Option<Input>> {
    if !event::poll(wait)? {
        return Ok(None);
    }
    let Event::Key(k) = event::read()? else {
        return Ok(Some(Input::Other));
    };
    if k.kind == KeyEventKind::Release {
        return Ok(Some(Input::Other));
    }
    let (v, w) = (*speed, *speed * 8.0);
    let t = |x, y, z, wz| Input::Move(Twist::new(x, y, z, wz));
    Ok(Some(match k.code {
        KeyCode::Right => t(v, 0.0, 0.0, 0.0),
        KeyCode::Left => t(-v, 0.0, 0.0, 0.0),
        KeyCode::Up => t(0.0, v, 0.0, 0.0),
        KeyCode::Down => t(0.0, -v, 0.0, 0.0),
        KeyCode::PageUp => t(0.0, 0.0, v, 0.0),
        KeyCode::PageDown => t(0.0, 0.0, -v, 0.0),
        KeyCode::Char('q') => t(0.0, 0.0, 0.0, w),
        KeyCode::Char('e') => t(0.0, 0.0, 0.0, -w),
        KeyCode::Char(c @ '1'..='3') => {
            *speed = SPEEDS[c as usize - '1' as usize];
            Input::Other
        }
        KeyCode::Enter => Input::Confirm,
        KeyCode::Esc => Input::Abort,
        _ => Input::Other,
    }))
}

/// Runs the terminal pendant until Enter (returns the tool pose) or Esc (an error).
pub fn jog(cell: &Cell, title: &str) -> anyhow::Result<Pose> {
    anyhow::ensure!(
        std::io::stdin().is_terminal(),
        "the teach pendant needs an interactive terminal or the operator's page (`cellhost serve`); for scripted runs in the simulator, guide with by: sim_operator"
    );
    eprintln!("{title}\r\n{KEYS}\r");
    let _raw = Raw::enter()?;
    let mut speed = SPEEDS[1];
    let shown_speed = std::cell::Cell::new(speed);
    let result = drive(
        cell,
        &mut |wait| {
            let i = key(wait, &mut speed);
            shown_speed.set(speed);
            i
        },
        &mut |s| {
            let [x, y, z] = s.ee_pose.xyz();
            eprint!(
                "\r  tool [{x:.3}, {y:.3}, {z:.3}] yaw {:6.1} deg  speed {:.0} mm/s   ",
                s.ee_pose.yaw().to_degrees(),
                shown_speed.get() * 1e3
            );
            let _ = std::io::stderr().flush();
        },
    );
    eprintln!("\r");
    result
}

/// The page's pendant (`cellhost serve`): jogs as the page sends them, until it confirms.
fn page(cell: &Cell, jogs: &std::sync::mpsc::Receiver<Jog>) -> anyhow::Result<Pose> {
    use std::sync::mpsc::RecvTimeoutError;
    drive(
        cell,
        &mut |wait| match jogs.recv_timeout(wait) {
            Ok(Jog::Move([vx, vy, vz, wz])) => {
                // The page's numbers are capped as the terminal's fastest key is.
                let c = |v: f64, max: f64| if v.is_finite() { v.clamp(-max, max) } else { 0.0 };
                let (v, w) = (SPEEDS[2], SPEEDS[2] * 8.0);
                Ok(Some(Input::Move(Twist::new(
                    c(vx, v),
                    c(vy, v),
                    c(vz, v),
                    c(wz, w),
                ))))
            }
            Ok(Jog::Confirm) => Ok(Some(Input::Confirm)),
            Ok(Jog::Abort) => Ok(Some(Input::Abort)),
            Err(RecvTimeoutError::Timeout) => Ok(None),
            Err(RecvTimeoutError::Disconnected) => Ok(Some(Input::Abort)),
        },
        &mut |_| {},
    )
}

/// A teach step guided by a person: jog to the grasp pose of `object`, confirm. On the
/// operator's page when the run was started from it, else in the terminal.
pub fn guide(ctx: &mut Ctx, object: &str) -> anyhow::Result<Pose> {
    let pose = match ctx.report.live().cloned() {
        Some(live) => {
            ctx.report.log(format!(
                "  guide the gripper to the grasp pose of {object} with the page's pendant, then confirm"
            ));
            let jogs = live.take_pendant();
            live.send(Shown::Guide {
                object: object.into(),
                waiting: true,
            });
            let pose = page(&ctx.cell, &jogs);
            live.send(Shown::Guide {
                object: object.into(),
                waiting: false,
            });
            pose?
        }
        None => {
            ctx.report.log(format!(
                "  guide the gripper to the grasp pose of {object}, then press Enter"
            ));
            jog(&ctx.cell, &format!("teach {object}: the pendant"))?
        }
    };
    ctx.report.log(format!(
        "  the operator confirmed {}",
        crate::value::Value::Pose(pose)
    ));
    Ok(pose)
}
