//! What a sane answer looks like: the host moves a robot on it.

use crate::{Action, Frame, Heatmap};

pub fn action(a: &Action, frame: &Frame) -> Result<(), String> {
    let numbers = [
        ("du", a.du),
        ("dv", a.dv),
        ("yaw-deg", a.yaw_deg),
        ("score", a.score),
    ];
    if let Some((name, v)) = numbers.iter().find(|(_, v)| !v.is_finite()) {
        return Err(format!("{name} is {v}"));
    }
    let (w, h) = (frame.width as f32, frame.height as f32);
    if a.du.abs() > w || a.dv.abs() > h {
        return Err(format!(
            "direction ({}, {}) points outside the {}x{} frame",
            a.du, a.dv, frame.width, frame.height
        ));
    }
    if a.yaw_deg.abs() > 180.0 {
        return Err(format!("yaw-deg {} is not in -180..180", a.yaw_deg));
    }
    if !(0.0..=1.0).contains(&a.score) {
        return Err(format!("score {} is not in 0..1", a.score));
    }
    if let Some(search) = &a.search {
        if search.rotations_deg.iter().any(|r| !r.is_finite()) {
            return Err("search.rotations-deg holds a non-finite angle".into());
        }
        if a.seen && search.winner as usize >= search.rotations_deg.len() {
            return Err(format!(
                "search.winner {} but only {} rotations",
                search.winner,
                search.rotations_deg.len()
            ));
        }
    }
    Ok(())
}

pub fn heatmap(m: &Heatmap) -> Result<(), String> {
    let n = m.width as usize * m.height as usize;
    if m.values.len() != n {
        return Err(format!(
            "{}x{} map with {} values",
            m.width,
            m.height,
            m.values.len()
        ));
    }
    if !(m.stride.is_finite() && m.stride > 0.0 && m.offset.is_finite()) {
        return Err(format!(
            "stride {} / offset {} are not usable",
            m.stride, m.offset
        ));
    }
    if m.values.iter().any(|v| !v.is_finite()) {
        return Err("the map holds non-finite values".into());
    }
    Ok(())
}
