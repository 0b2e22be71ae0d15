//! Checks a parsed cell.yaml for values that parse but cannot be right.

use crate::{CELL_YAML_VERSION, CellConfig};
use std::collections::HashSet;

type Problem = (String, String);

fn fail<T>(field: impl Into<String>, message: impl Into<String>) -> Result<T, Problem> {
    Err((field.into(), message.into()))
}

fn positive(field: &str, v: f64) -> Result<(), Problem> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        fail(field, format!("must be a positive number, found {v}"))
    }
}

fn range(field: &str, r: [f64; 2]) -> Result<(), Problem> {
    if r.iter().all(|v| v.is_finite()) && r[0] < r[1] {
        Ok(())
    } else {
        fail(field, format!("must be [low, high] with low < high, found {r:?}"))
    }
}

pub fn check(c: &CellConfig) -> Result<(), Problem> {
    if c.v != CELL_YAML_VERSION {
        return fail(
            "v",
            format!("unknown version {}, this build reads {CELL_YAML_VERSION}", c.v),
        );
    }
    let id_ok = !c.id.is_empty()
        && c.id
            .chars()
            .all(|ch| ch.is_ascii_lowercase() || ch.is_ascii_digit() || ch == '-' || ch == '_');
    if !id_ok {
        return fail(
            "id",
            format!("{:?}: use lowercase letters, digits, '-' and '_'", c.id),
        );
    }
    for (i, e) in c.zenoh.listen.iter().chain(&c.zenoh.connect).enumerate() {
        if !e.contains('/') {
            return fail(
                format!("zenoh endpoint {i}"),
                format!("{e:?} is not a zenoh endpoint like tcp/127.0.0.1:7447"),
            );
        }
    }

    let cam = &c.camera;
    if cam.width == 0 || cam.height == 0 {
        return fail("camera", "width and height must be positive");
    }
    for (f, v) in [
        ("camera.fx", cam.fx),
        ("camera.fy", cam.fy),
        ("camera.rate_hz", cam.rate_hz),
    ] {
        positive(f, v)?;
    }
    if !(0.0..cam.width as f64).contains(&cam.cx) || !(0.0..cam.height as f64).contains(&cam.cy) {
        return fail("camera", "the principal point (cx, cy) must lie inside the image");
    }

    range("workspace.x", c.workspace.x)?;
    range("workspace.y", c.workspace.y)?;
    range("workspace.z", c.workspace.z)?;
    if c.workspace.z[0] < c.table.height {
        return fail("workspace.z", "the lower bound is below the table top");
    }
    positive("hover_height", c.hover_height)?;
    let hover_z = c.table.height + c.hover_height;
    if !(c.workspace.z[0]..=c.workspace.z[1]).contains(&hover_z) {
        return fail(
            "hover_height",
            format!("puts the tool at z = {hover_z}, outside workspace.z"),
        );
    }

    let l = &c.limits;
    for (f, v) in [
        ("limits.linear_speed", l.linear_speed),
        ("limits.angular_speed", l.angular_speed),
        ("limits.linear_accel", l.linear_accel),
        ("limits.angular_accel", l.angular_accel),
        ("limits.stop_accel", l.stop_accel),
    ] {
        positive(f, v)?;
    }
    if l.deadman_ms == 0 {
        return fail("limits.deadman_ms", "must be positive");
    }

    let g = &c.gripper;
    for (f, v) in [
        ("gripper.max_width", g.max_width),
        ("gripper.max_force", g.max_force),
        ("gripper.default_force", g.default_force),
        ("gripper.speed", g.speed),
    ] {
        positive(f, v)?;
    }
    if g.default_force > g.max_force {
        return fail("gripper.default_force", "is larger than gripper.max_force");
    }

    let pl = &c.plugins;
    if pl.memory_mb < 16 {
        return fail(
            "plugins.memory_mb",
            "must be at least 16 (a plugin needs room for a frame)",
        );
    }
    if pl.step_budget_ms == 0 || pl.configure_budget_ms == 0 {
        return fail(
            "plugins",
            "step_budget_ms and configure_budget_ms must be positive",
        );
    }

    if !c.poses.contains_key("home") {
        return fail("poses", "needs a `home` pose");
    }
    for (name, p) in &c.poses {
        if !c.workspace.contains(p.xyz) {
            return fail(
                format!("poses.{name}.xyz"),
                format!("{:?} is outside the workspace", p.xyz),
            );
        }
        if !p.yaw_deg.is_finite() {
            return fail(format!("poses.{name}.yaw_deg"), "must be a number");
        }
    }

    let mut ids = HashSet::new();
    let mut names = HashSet::new();
    for (i, b) in c.blocks.iter().enumerate() {
        let field = format!("blocks[{i}]");
        if !ids.insert(&b.id) {
            return fail(format!("{field}.id"), format!("{:?} appears twice", b.id));
        }
        if !names.insert(&b.name) {
            return fail(format!("{field}.name"), format!("{:?} appears twice", b.name));
        }
        if b.size_mm.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
            return fail(format!("{field}.size_mm"), "sizes must be positive");
        }
    }
    for (i, b) in c.blocks.iter().enumerate() {
        if let Some(other) = &b.lookalike
            && !c.blocks.iter().any(|o| &o.id == other && o.id != b.id)
        {
            return fail(
                format!("blocks[{i}].lookalike"),
                format!("{other:?} is not another block's id"),
            );
        }
    }

    if let Some(sim) = &c.sim {
        range("sim.layout_area.x", sim.layout_area.x)?;
        range("sim.layout_area.y", sim.layout_area.y)?;
        if sim.lockstep_timeout_ms == 0 {
            return fail("sim.lockstep_timeout_ms", "must be positive");
        }
    }
    Ok(())
}
