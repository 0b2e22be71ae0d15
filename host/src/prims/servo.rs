//! The closed visual-servo loop: every frame goes to the vision plugin, its action becomes a
//! twist, until the plugin says aligned. Any failure (the plugin's, a stale frame stream, the
//! cell vanishing, a timeout, Ctrl-C) stops the arm with a zero twist before it is reported.

use crate::ctx::{Ctx, STALE, STALE_LOCKSTEP, T};
use crate::value::{Args, Value, record};
use anyhow::{Context, bail};
use cell_client::Frame;
use cell_config::CellConfig;
use cell_protocol::{ClockMode, ClockRequest, Pose, Twist};
use graspnet::map::Peak;
use graspnet::plot::{Grid, overlay_grid};
use plugin_folder::Needs;
use plugin_runtime::{Action, HotPlugin, Limits, Source, SwapEvent};
use serde::Serialize;
use std::time::{Duration, Instant};

/// Proportional gains, 1/s: the share of the remaining error closed per second.
const GAIN: f64 = 2.5;
const YAW_GAIN: f64 = 2.5;
const MAX_SPEED: f64 = 0.05;
const MAX_YAW_RATE: f64 = 0.8;
/// The plugin must say aligned on this many frames in a row.
const ALIGNED_FRAMES: usize = 3;
/// Before the descent, the peak must have stayed on one spot of the table over this many
/// frames (the last ones the target was seen in), to within `STABLE_M`: a peak that jumps
/// between two places (the target and something like it, in turn) is not aligned on either.
const STABLE_FRAMES: usize = 10;
const STABLE_M: f64 = 0.005;
/// Not seen on this many frames in a row: the target is not there.
const UNSEEN_FRAMES: usize = 15;
/// Never seen yet after this many frames (a search over the candidate rotations, one half a
/// step off them, and the first again) from where the servo stands: it looks from the next
/// look-out instead.
const LOOK_AFTER: usize = 3;
/// The look-outs, metres from where the servo started (base frame, the same height and turn).
/// A block at the edge of the 8 cm it may have moved is seen from the side there (its wall,
/// its shadow further off), unlike the block right under the camera that the network was
/// taught; from a look-out 5 cm towards it, it is seen much as taught.
const LOOKOUTS_M: [[f64; 2]; 4] = [[0.05, 0.0], [0.0, 0.05], [-0.05, 0.0], [0.0, -0.05]];
/// While servoing in lockstep, the simulator waits this long for each step: a whole-frame
/// search must not let the cell run on without its controller.
const LOCKSTEP_PATIENCE_MS: u64 = 5_000;

/// The twist that moves the camera towards what the plugin sees: image offsets to metres at
/// the camera's height over the table, rotated from the image axes into the base frame (the
/// image turns with the tool), and the yaw that cancels the target's apparent turn.
pub fn control_twist(action: &Action, ee: &Pose, cell: &CellConfig) -> Twist {
    if !action.seen {
        return Twist::zero();
    }
    let d = image_offset_m(action.du as f64, action.dv as f64, ee, cell);
    let max = MAX_SPEED.min(cell.limits.linear_speed);
    let (mut vx, mut vy) = (GAIN * d[0], GAIN * d[1]);
    let speed = vx.hypot(vy);
    if speed > max {
        (vx, vy) = (vx * max / speed, vy * max / speed);
    }
    let max_w = MAX_YAW_RATE.min(cell.limits.angular_speed);
    let wz = (YAW_GAIN * (action.yaw_deg as f64).to_radians()).clamp(-max_w, max_w);
    Twist::new(vx, vy, 0.0, wz)
}

/// The spot of the table the plugin's peak is on.
fn table_spot(action: &Action, ee: &Pose, cell: &CellConfig) -> [f64; 2] {
    image_to_table(action.du as f64, action.dv as f64, ee, cell)
}

/// The spot of the table (base x, y) that image offset (du, dv) px from the centre shows.
pub(super) fn image_to_table(du: f64, dv: f64, ee: &Pose, cell: &CellConfig) -> [f64; 2] {
    let [x, y, _] = ee.xyz();
    let d = image_offset_m(du, dv, ee, cell);
    [x + d[0], y + d[1]]
}

/// An image offset (px from the centre) in metres at the camera's height over the table,
/// turned from the image axes into the base frame (the image turns with the tool).
fn image_offset_m(du: f64, dv: f64, ee: &Pose, cell: &CellConfig) -> [f64; 2] {
    let metres_per_px = (ee.xyz()[2] - cell.table.height).max(0.05) / cell.camera.fx;
    let yaw = ee.yaw();
    // At yaw 0 the image has base +x right and base +y up (v points down).
    let (right, down) = ([yaw.cos(), yaw.sin()], [yaw.sin(), -yaw.cos()]);
    [
        metres_per_px * (du * right[0] + dv * down[0]),
        metres_per_px * (du * right[1] + dv * down[1]),
    ]
}

/// How far the spots lie from the last one, at most (m).
fn spread(spots: &std::collections::VecDeque<[f64; 2]>) -> f64 {
    let Some(last) = spots.back() else {
        return f64::INFINITY;
    };
    spots
        .iter()
        .map(|p| (p[0] - last[0]).hypot(p[1] - last[1]))
        .fold(0.0, f64::max)
}

/// What a servo phase did, in the report as `servo-<object>-<n>.json`.
#[derive(Debug, Default, Serialize)]
struct Summary {
    /// This run's servo phase number (its overlays' and recording's).
    servo: usize,
    object: String,
    plugin: String,
    steps: usize,
    /// Frames the camera published during the loop that the loop did not use.
    frames_skipped: u64,
    /// Of those, the frames that came while a step no longer than half a frame period ran:
    /// the loop's own overhead. Zero when the loop uses every frame it can.
    frames_skipped_by_fast_steps: u64,
    cell_time_s: f64,
    wall_s: f64,
    loop_rate_hz: f64,
    step_ms_median: f64,
    step_ms_max: f64,
    /// The first step searches the whole frame; the others track.
    first_step_ms: f64,
    /// Steps longer than a camera frame period (whole-frame searches: the first, and after
    /// the plugin lost the target); each costs the frames that arrive meanwhile.
    slow_steps: usize,
    swaps: u64,
    /// Look-outs the camera moved to before it first saw the target.
    lookouts: usize,
    /// Half revolutions of the wrist to keep it in its range (super::wrist).
    half_turns: usize,
    outcome: String,
    last_action: Option<ActionJson>,
    /// Every step: when (cell time since the loop began), where the tool was, what the plugin
    /// said. What a failed pick is diagnosed from, step by step.
    trace: Vec<TraceStep>,
}

#[derive(Debug, Serialize)]
struct TraceStep {
    t_s: f64,
    /// The tool: x, y (m) and yaw (degrees).
    tool: [f64; 3],
    /// The plugin was shown the frame turned half a revolution (its du, dv are of that).
    half_turned: bool,
    #[serde(flatten)]
    action: ActionJson,
}

#[derive(Debug, Serialize)]
struct ActionJson {
    seen: bool,
    du: f32,
    dv: f32,
    yaw_deg: f32,
    aligned: bool,
    score: f32,
}

impl From<&Action> for ActionJson {
    fn from(a: &Action) -> Self {
        Self {
            seen: a.seen,
            du: a.du,
            dv: a.dv,
            yaw_deg: a.yaw_deg,
            aligned: a.aligned,
            score: a.score,
        }
    }
}

/// The frame as the plugin is shown it: turned half a revolution after the wrist has turned
/// half a revolution (super::wrist).
fn plugin_frame(f: &Frame, half_turned: bool) -> plugin_runtime::Frame {
    plugin_runtime::Frame {
        width: f.meta.width,
        height: f.meta.height,
        rgb: match half_turned {
            true => super::wrist::turned_frame(&f.rgb),
            false => f.rgb.clone(),
        },
        stamp_ns: f.meta.stamp_ns,
    }
}

/// A step into the run's recording: the frame as the plugin saw it, its answer, and the answer
/// drawn over the frame. The answer says whether its frame is in the file (replay needs it).
fn record_step(
    r: &recording::Recorder,
    summary: &Summary,
    pf: &plugin_runtime::Frame,
    half_turned: bool,
    action: &Action,
) {
    let framed = r.frame(pf.width, pf.height, &pf.rgb);
    r.json(
        recording::Topic::Answer,
        &serde_json::json!({
            "servo": summary.servo,
            "step": summary.steps,
            "stamp_ns": pf.stamp_ns,
            "half_turned": half_turned,
            "frame_recorded": framed,
            "answer": ActionJson::from(action),
        }),
    );
    if action.seen {
        let (cu, cv) = ((pf.width as f64 - 1.0) / 2.0, (pf.height as f64 - 1.0) / 2.0);
        r.peak(
            cu + action.du as f64,
            cv + action.dv as f64,
            action.yaw_deg as f64,
        );
    }
}

/// How often a watched servo makes a heatmap for the operator's page.
const LIVE_MAP_EVERY: Duration = Duration::from_millis(500);

/// A heatmap of the step's frame for the operator's page, at most every LIVE_MAP_EVERY while a
/// page is connected, and only after a step that left three quarters of the frame period
/// free (the map is one full-frame inference: the next tick must not wait for it). Not while
/// the wrist is half turned (the plugin's frame is then the camera's turned over).
fn live_map(
    ctx: &Ctx,
    last: &mut Option<Instant>,
    (hot, pf, half_turned): (&mut HotPlugin, &plugin_runtime::Frame, bool),
    summary: &Summary,
    step_ms: f64,
    frame_ms: f64,
) {
    let Some(l) = ctx.report.live() else { return };
    let due = last.is_none_or(|t| t.elapsed() >= LIVE_MAP_EVERY);
    if !l.watched() || !due || half_turned || step_ms > frame_ms / 4.0 {
        return;
    }
    *last = Some(Instant::now());
    if let Ok(m) = hot.plugin().activation(pf) {
        l.send(map_event((summary.servo, summary.steps, "live"), pf.stamp_ns, m));
    }
}

/// A heatmap for the operator's page: of servo phase `servo`'s step `step`, view `view`.
fn map_event(
    (servo, step, view): (usize, usize, &str),
    stamp_ns: u64,
    m: plugin_runtime::Heatmap,
) -> crate::live::Event {
    crate::live::Event::Map {
        servo,
        step,
        view: view.into(),
        stamp_ns,
        width: m.width,
        height: m.height,
        stride: m.stride,
        offset: m.offset,
        values: m.values,
    }
}

/// A step on the operator's page: the peak and turn in the camera's own frame (the plugin saw
/// it turned half a revolution when `half_turned`).
fn show_step(
    l: &crate::live::Live,
    summary: &Summary,
    pf: &plugin_runtime::Frame,
    half_turned: bool,
    action: &Action,
) {
    let sign = if half_turned { -1.0 } else { 1.0 };
    let (cu, cv) = ((pf.width as f64 - 1.0) / 2.0, (pf.height as f64 - 1.0) / 2.0);
    l.send(crate::live::Event::Answer {
        servo: summary.servo,
        step: summary.steps,
        stamp_ns: pf.stamp_ns,
        seen: action.seen,
        aligned: action.aligned,
        u: cu + sign * action.du as f64,
        v: cv + sign * action.dv as f64,
        yaw_deg: action.yaw_deg as f64,
        score: action.score as f64,
    });
}

/// The component and what it is configured with: the file its manifest says it needs.
fn source(ctx: &Ctx, plugin: &str, object: &str, config: &str) -> anyhow::Result<Source> {
    // The check refused a program whose plugin was not installed; this is one removed since.
    let installed = ctx
        .plugin(plugin)
        .map_err(|e| anyhow::anyhow!("{e} (was it removed during the run?)"))?;
    let model = match installed.manifest.needs {
        Needs::Demo => Some(ctx.demo_dir(object).join("frame.png")),
        Needs::Model => Some(ctx.models_dir().join(format!("{object}.onnx"))),
        Needs::Nothing => None,
    };
    if let Some(m) = &model {
        anyhow::ensure!(
            m.exists(),
            "{} is missing (teach and train {object} first)",
            m.display()
        );
    }
    Ok(Source {
        wasm: installed.wasm(),
        model,
        config: config.to_string(),
    })
}

pub fn servo(ctx: &mut Ctx, args: &Args) -> anyhow::Result<Option<Value>> {
    let object = args.str("object").to_string();
    let plugin = args.str("plugin").to_string();
    let timeout = args.num("timeout_s");
    let p = &ctx.config.plugins;
    let limits = Limits {
        memory_bytes: (p.memory_mb as usize) << 20,
        call_budget: Duration::from_millis(p.step_budget_ms),
        configure_budget: Duration::from_millis(p.configure_budget_ms),
    };
    ctx.warmed();
    let runtime = ctx.runtime()?;
    let src = source(ctx, &plugin, &object, args.str("config"))?;
    let n = ctx.report.next_servo();
    if let Some(r) = ctx.report.recorder() {
        // What `cellhost replay` needs to load the plugin again as it ran here.
        r.json(
            recording::Topic::Session,
            &serde_json::json!({
                "servo": n,
                "object": object,
                "plugin": plugin,
                "wasm": src.wasm,
                "model": src.model,
                "config": src.config,
                "workspace": ctx.workspace,
                "limits": {
                    "memory_bytes": limits.memory_bytes,
                    "call_budget_ms": limits.call_budget.as_millis() as u64,
                    "configure_budget_ms": limits.configure_budget.as_millis() as u64,
                },
            }),
        );
    }
    let started = Instant::now();
    let mut hot = HotPlugin::start(runtime, src, limits).with_context(|| format!("loading {plugin}"))?;
    ctx.report.log(format!(
        "  {plugin} ready in {:.2} s (watching its files for a hot swap)",
        started.elapsed().as_secs_f64()
    ));
    let lockstep = ctx.state_now()?.clock == ClockMode::Lockstep;
    // The patience the simulator had before, given back afterwards.
    let patience = match lockstep && ctx.config.sim.is_some() {
        true => Some(patience(ctx, LOCKSTEP_PATIENCE_MS)?),
        false => None,
    };
    let mut summary = Summary {
        servo: n,
        object: object.clone(),
        plugin: plugin.clone(),
        ..Default::default()
    };
    let mut phases = vec![];
    let stale = if lockstep { STALE_LOCKSTEP } else { STALE };
    let result = run_loop(
        ctx,
        &mut hot,
        timeout,
        (stale, patience),
        &mut summary,
        &mut phases,
    );
    ctx.halt();
    overlays(ctx, &mut hot, phases, &format!("{object}-{n}"), n);
    if let Some(ms) = patience {
        let _ = self::patience(ctx, ms);
    }
    summary.outcome = match &result {
        Ok(_) => "aligned".into(),
        Err(e) => format!("{e:#}"),
    };
    ctx.report.json(&format!("servo-{object}-{n}.json"), &summary);
    ctx.report.log(format!(
        "  servo: {} steps in {:.2} s ({:.1} Hz; step median {:.1} ms, first {:.0} ms, {} longer than a frame); {} camera frames not used, {} of them after steps shorter than half a frame",
        summary.steps,
        summary.wall_s,
        summary.loop_rate_hz,
        summary.step_ms_median,
        summary.first_step_ms,
        summary.slow_steps,
        summary.frames_skipped,
        summary.frames_skipped_by_fast_steps
    ));
    let pose = result?;
    ctx.report
        .log(format!("  aligned over {object} at {}", Value::Pose(pose)));
    Ok(Some(record([
        ("pose", Value::Pose(pose)),
        ("steps", Value::Int(summary.steps as i64)),
    ])))
}

/// Sets how long a lockstep simulator waits for each command; returns what it was.
fn patience(ctx: &Ctx, ms: u64) -> anyhow::Result<u64> {
    let before = ctx.cell.sim_clock(ClockRequest::query(), T)?.lockstep_timeout_ms;
    let at_least = ms.max(before);
    ctx.cell.sim_clock(
        ClockRequest {
            lockstep_timeout_ms: Some(at_least),
            ..ClockRequest::query()
        },
        T,
    )?;
    Ok(before)
}

/// The first frame from where the arm stands (Ctx::frame_now).
fn fresh_frame(ctx: &Ctx) -> anyhow::Result<Frame> {
    ctx.frame_now(Duration::from_secs(2))
}

/// Moves the camera to a look-out. A lockstep cell waits for its controller on every frame,
/// and a move sends none: the patience it had before the servo, for the move.
fn look_from(ctx: &mut Ctx, pose: Pose, patience_before: Option<u64>) -> anyhow::Result<()> {
    if let Some(ms) = patience_before {
        patience(ctx, ms)?;
    }
    ctx.cell.move_to(pose, Some(0.1), T)?;
    if patience_before.is_some() {
        patience(ctx, LOCKSTEP_PATIENCE_MS)?;
    }
    Ok(())
}

fn run_loop(
    ctx: &mut Ctx,
    hot: &mut HotPlugin,
    timeout_s: f64,
    (stale, patience_before): (Duration, Option<u64>),
    summary: &mut Summary,
    phases: &mut Vec<Phase>,
) -> anyhow::Result<Pose> {
    // Frame after frame: subscribed for the whole loop, not per frame.
    let _camera = ctx.cell.watch_camera()?;
    let mut frame = fresh_frame(ctx)?;
    let (t0, seq0, wall0) = (frame.meta.stamp_ns, frame.meta.seq, Instant::now());
    let start = frame.meta.ee_pose;
    let mut lookouts = LOOKOUTS_M.iter();
    let mut step_ms = vec![];
    let (mut aligned, mut unseen, mut ever_seen) = (0, 0, false);
    let mut half_turned = false;
    let mut phase = "";
    // Where on the table the plugin's peak was, frame by frame while seen (since the last
    // frame it was not).
    let mut spots: std::collections::VecDeque<[f64; 2]> = Default::default();
    let mut unsteady_logged = false;
    let mut map_at: Option<Instant> = None;
    loop {
        ctx.cell.check()?;
        match hot.poll() {
            Some(SwapEvent::Swapped { version }) => {
                summary.swaps += 1;
                ctx.report.log(format!(
                    "  plugin swapped: version {version} takes over at this tick"
                ));
            }
            Some(SwapEvent::Refused(e)) => ctx.report.log(format!(
                "  a changed plugin was refused, the running one goes on: {e}"
            )),
            None => {}
        }
        let pf = plugin_frame(&frame, half_turned);
        let t = Instant::now();
        let action = hot
            .step(&pf)
            .map_err(|e| anyhow::anyhow!("the plugin failed, arm stopped: {e}"))?;
        step_ms.push(t.elapsed().as_secs_f64() * 1e3);
        summary.steps += 1;
        summary.last_action = Some(ActionJson::from(&action));
        if let Some(r) = ctx.report.recorder() {
            record_step(r, summary, &pf, half_turned, &action);
        }
        if let Some(l) = ctx.report.live() {
            show_step(l, summary, &pf, half_turned, &action);
        }
        let [x, y, _] = frame.meta.ee_pose.xyz();
        summary.trace.push(TraceStep {
            t_s: (frame.meta.stamp_ns - t0) as f64 * 1e-9,
            tool: [x, y, frame.meta.ee_pose.yaw().to_degrees()],
            half_turned,
            action: ActionJson::from(&action),
        });
        let now = match (action.seen, action.aligned) {
            (false, _) => "searching",
            (true, false) => "approaching",
            (true, true) => "aligned",
        };
        if now != phase {
            phase = now;
            phases.push(Phase {
                step: summary.steps,
                name: phase,
                // As the plugin saw it, for its map in the overlay.
                frame: Frame {
                    meta: frame.meta.clone(),
                    rgb: pf.rgb.clone(),
                },
                action: action.clone(),
            });
        }
        unseen = if action.seen { 0 } else { unseen + 1 };
        ever_seen |= action.seen;
        aligned = if action.aligned { aligned + 1 } else { 0 };
        match action.seen {
            true => {
                let mut a = action.clone();
                if half_turned {
                    (a.du, a.dv) = (-a.du, -a.dv);
                }
                spots.push_back(table_spot(&a, &frame.meta.ee_pose, &ctx.config));
                if spots.len() > STABLE_FRAMES {
                    spots.pop_front();
                }
            }
            false => spots.clear(),
        }
        let frame_ms = 1e3 / ctx.config.camera.rate_hz;
        finish_summary(summary, &step_ms, &frame, (t0, seq0, wall0), frame_ms);
        if aligned >= ALIGNED_FRAMES {
            let drift = spread(&spots);
            if drift <= STABLE_M {
                ctx.halt();
                return Ok(frame.meta.ee_pose);
            }
            if !unsteady_logged {
                ctx.report.log(format!(
                    "  aligned, but the peak moved {:.1} mm on the table over the last {} frames: not descending on it",
                    drift * 1e3,
                    spots.len()
                ));
                unsteady_logged = true;
            }
        }
        if !ever_seen && unseen >= LOOK_AFTER {
            ctx.halt();
            let Some([dx, dy]) = lookouts.next() else {
                bail!(
                    "{} not seen from where the servo started nor from the {} look-outs {:.0} cm around it",
                    summary.object,
                    LOOKOUTS_M.len(),
                    LOOKOUTS_M[0][0] * 100.0
                );
            };
            let [x, y, z] = start.xyz();
            let to = Pose::top_down([x + dx, y + dy, z], start.yaw());
            ctx.report.log(format!(
                "  {} not seen yet: looking from {}",
                summary.object,
                Value::Pose(to)
            ));
            look_from(ctx, to, patience_before)?;
            summary.lookouts += 1;
            unseen = 0;
            frame = fresh_frame(ctx)?;
            continue;
        }
        if unseen >= UNSEEN_FRAMES {
            ctx.halt();
            bail!("{} not seen in {UNSEEN_FRAMES} frames in a row", summary.object);
        }
        if (frame.meta.stamp_ns - t0) as f64 * 1e-9 > timeout_s {
            ctx.halt();
            bail!(
                "not aligned within {timeout_s} s (last: du {:.1} px, dv {:.1} px, turn {:.0} deg)",
                action.du,
                action.dv,
                action.yaw_deg
            );
        }
        let yaw = frame.meta.ee_pose.yaw();
        if action.seen && super::wrist::needs_half_turn(yaw, action.yaw_deg) {
            ctx.halt();
            let to = Pose::top_down(frame.meta.ee_pose.xyz(), super::wrist::half_turned(yaw));
            ctx.report.log(format!(
                "  the wrist turns half a revolution (to {}) to stay in its range; the plugin is shown the frames turned back",
                Value::Pose(to)
            ));
            look_from(ctx, to, patience_before)?;
            half_turned = !half_turned;
            summary.half_turns += 1;
            frame = fresh_frame(ctx)?;
            continue;
        }
        let mut control = action.clone();
        if half_turned {
            (control.du, control.dv) = (-action.du, -action.dv);
        }
        ctx.cell
            .twist(&control_twist(&control, &frame.meta.ee_pose, &ctx.config))?;
        live_map(
            ctx,
            &mut map_at,
            (&mut *hot, &pf, half_turned),
            summary,
            step_ms[step_ms.len() - 1],
            frame_ms,
        );
        // Fast: the plugin left half the frame period for the host's own work, the camera's
        // jitter and whatever else runs on the machine.
        let (seq, fast) = (frame.meta.seq, step_ms[step_ms.len() - 1] <= frame_ms / 2.0);
        frame = match ctx.cell.next_frame_after(frame.meta.stamp_ns, stale) {
            Ok(f) => f,
            Err(cell_client::CellError::Timeout { .. }) => {
                ctx.halt();
                bail!(
                    "no new camera frame for {} ms: the frame stream is stale",
                    stale.as_millis()
                );
            }
            Err(e) => {
                ctx.halt();
                return Err(e.into());
            }
        };
        if fast {
            summary.frames_skipped_by_fast_steps += frame.meta.seq.saturating_sub(seq + 1);
        }
    }
}

fn finish_summary(
    s: &mut Summary,
    step_ms: &[f64],
    frame: &Frame,
    (t0, seq0, wall0): (u64, u64, Instant),
    frame_ms: f64,
) {
    let mut sorted = step_ms.to_vec();
    sorted.sort_by(f64::total_cmp);
    s.step_ms_median = sorted[sorted.len() / 2];
    s.step_ms_max = *sorted.last().expect("one step");
    s.first_step_ms = step_ms[0];
    s.slow_steps = step_ms.iter().filter(|t| **t > frame_ms).count();
    s.cell_time_s = (frame.meta.stamp_ns - t0) as f64 * 1e-9;
    s.wall_s = wall0.elapsed().as_secs_f64();
    s.loop_rate_hz = s.steps as f64 / s.wall_s.max(1e-9);
    s.frames_skipped = (frame.meta.seq - seq0 + 1).saturating_sub(s.steps as u64);
}

/// Where the loop entered a phase (searching, approaching, aligned): its overlay is made once
/// the loop has ended, since the plugin's whole-frame activation map takes about a frame
/// period and would cost the loop a camera frame.
struct Phase {
    step: usize,
    name: &'static str,
    frame: Frame,
    action: Action,
}

/// An activation overlay per phase: the frame, the plugin's unrotated map, the arrow to where
/// it was heading. The maps are taken here (the plugin lives on this thread), the pictures
/// drawn on other threads (drawing and PNG encoding are slow), all joined before the servo
/// step ends so that none is lost. A picture that cannot be made is logged, not fatal.
fn overlays(ctx: &Ctx, hot: &mut HotPlugin, phases: Vec<Phase>, servo: &str, servo_number: usize) {
    let mut drawings = vec![];
    for Phase {
        step,
        name,
        frame,
        action,
    } in phases
    {
        let map = match hot.plugin().activation(&plugin_frame(&frame, false)) {
            Ok(m) => {
                if let Some(r) = ctx.report.recorder() {
                    r.map(m.width, m.height, &m.values);
                }
                if let Some(l) = ctx.report.live() {
                    l.send(map_event(
                        (servo_number, step, name),
                        frame.meta.stamp_ns,
                        m.clone(),
                    ));
                }
                m
            }
            Err(e) => {
                ctx.report.log(format!("  (no overlay for step {step}: {e})"));
                continue;
            }
        };
        let (w, h) = (frame.meta.width as f32, frame.meta.height as f32);
        let peak = Peak {
            value: action.score,
            u: (w - 1.0) / 2.0 + action.du,
            v: (h - 1.0) / 2.0 + action.dv,
        };
        let path = ctx.report.overlay_path(&format!("{servo}-step{step:04}-{name}"));
        let caption = format!("step {step} {name}, turn {:+.0} deg", action.yaw_deg);
        let image = frame.to_image();
        drawings.push(std::thread::spawn(move || {
            let grid = Grid {
                width: map.width as usize,
                height: map.height as usize,
                values: &map.values,
                stride: map.stride,
                offset: map.offset,
            };
            (step, overlay_grid(&path, &image, &grid, &peak, &caption))
        }));
    }
    for d in drawings {
        match d.join() {
            Ok((_, Ok(()))) => {}
            Ok((step, Err(e))) => ctx.report.log(format!("  (no overlay for step {step}: {e:#})")),
            Err(_) => ctx.report.log("  (an overlay picture failed to draw)"),
        }
    }
    ctx.report.cap_overlays(servo);
}
