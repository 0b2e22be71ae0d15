//! The template-match vision plugin: what a user might pick instead of GraspNet. It correlates
//! the demonstration's centre disc, under every candidate rotation, with the frame (see
//! matcher.rs) and hands the best matches to the shared servo controller.
//!
//! configure: `model` is the demonstration frame (PNG); `config` is YAML or JSON with the
//! servo settings (`vision_servo::ServoConfig`), empty for the defaults.

pub mod image;
pub mod matcher;

use cellhost::vision::types::RotationSearch;
use image::Planes;
use matcher::Matcher;
use std::cell::RefCell;
use vision_servo::{Candidate, ServoConfig, decide};

wit_bindgen::generate!({ path: "../wit", world: "vision-plugin" });

struct Configured {
    servo: ServoConfig,
    matcher: Matcher,
}

thread_local! {
    static STATE: RefCell<Option<Configured>> = const { RefCell::new(None) };
}

/// Builds the matcher from configure's arguments (also used natively, by the tests).
pub fn configured(model: &[u8], config: &str) -> Result<(ServoConfig, Matcher), String> {
    let servo: ServoConfig = if config.trim().is_empty() {
        ServoConfig::default()
    } else {
        serde_yaml::from_str(config).map_err(|e| format!("config: {e}"))?
    };
    servo.check().map_err(|e| format!("config: {e}"))?;
    let demo = Planes::from_png(model).map_err(|e| format!("model (the demonstration frame): {e}"))?;
    Ok((servo.clone(), Matcher::new(&demo, servo.rotations())))
}

/// One step's decision on a frame (also used natively, by the tests).
pub fn decide_on(
    servo: &ServoConfig,
    matcher: &Matcher,
    frame: &Planes,
) -> (vision_servo::Decision, Vec<f32>, usize) {
    let matches = matcher.search(frame);
    let candidates: Vec<Candidate> = matches
        .iter()
        .map(|m| Candidate {
            rotation_deg: matcher.rotations()[m.rotation],
            score: m.score.max(0.0),
            u: m.u,
            v: m.v,
        })
        .collect();
    let d = decide(servo, &candidates, frame.width as u32, frame.height as u32);
    let index = matches.get(d.winner).map_or(0, |m| m.rotation);
    (d, matcher.rotations().to_vec(), index)
}

fn planes(frame: &Frame) -> Result<Planes, String> {
    Planes::from_rgb8(frame.width as usize, frame.height as usize, &frame.rgb)
}

struct Plugin;

impl Guest for Plugin {
    fn configure(model: Vec<u8>, config: String) -> Result<(), String> {
        let (servo, matcher) = configured(&model, &config)?;
        log(
            Level::Info,
            &format!("template-match: {} rotations", servo.rotations().len()),
        );
        STATE.with(|s| *s.borrow_mut() = Some(Configured { servo, matcher }));
        Ok(())
    }

    fn step(frame: Frame) -> Result<Action, String> {
        let frame = planes(&frame)?;
        STATE.with(|s| {
            let s = s.borrow();
            let c = s.as_ref().ok_or("step before configure")?;
            let (d, rotations, index) = decide_on(&c.servo, &c.matcher, &frame);
            Ok(Action {
                seen: d.seen,
                du: d.du,
                dv: d.dv,
                yaw_deg: d.yaw_deg,
                aligned: d.aligned,
                score: d.score,
                search: Some(RotationSearch {
                    rotations_deg: rotations,
                    winner: index as u32,
                }),
            })
        })
    }

    fn activation(frame: Frame) -> Result<Heatmap, String> {
        let frame = planes(&frame)?;
        STATE.with(|s| {
            let s = s.borrow();
            let c = s.as_ref().ok_or("activation before configure")?;
            let (w, h, values, stride, offset) = c.matcher.map(&frame);
            Ok(Heatmap {
                width: w as u32,
                height: h as u32,
                values,
                stride,
                offset,
            })
        })
    }
}

export!(Plugin);
