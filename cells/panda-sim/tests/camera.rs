//! The wrist camera: a block straight under the hovering gripper is centred in the image, and
//! the ground truth's image position agrees with what the pixels show.

mod common;

use cell_client::{Cell, Frame};
use cell_protocol::{Placement, Pose};
use common::{Sim, T, park_all_but};
use panda_sim::scene::Scene;

fn hue_sat(r: f64, g: f64, b: f64) -> (f64, f64) {
    let (mx, mn) = (r.max(g).max(b), r.min(g).min(b));
    let d = mx - mn;
    let h = if d == 0.0 {
        0.0
    } else if mx == r {
        60.0 * ((g - b) / d).rem_euclid(6.0)
    } else if mx == g {
        60.0 * ((b - r) / d + 2.0)
    } else {
        60.0 * ((r - g) / d + 4.0)
    };
    (h, if mx > 0.0 { d / mx } else { 0.0 })
}

/// Paint colour of a block, from its material in the scene.
fn paint(block_id: &str) -> [f32; 4] {
    let scene = Scene::load(&common::cell()).unwrap();
    let m = &scene.model;
    let b = &scene.blocks[scene.block(block_id).unwrap()];
    m.mat_rgba()[m.geom_matid()[b.geoms[0]] as usize]
}

/// Centroid and count of the pixels of this paint: its hue, and well over half its saturation
/// (the beige table, the grey bins and the shadows are all far from every paint).
fn painted(frame: &Frame, paint: [f32; 4]) -> Option<([f64; 2], usize)> {
    let (hue, sat) = hue_sat(paint[0] as f64, paint[1] as f64, paint[2] as f64);
    let (w, h) = (frame.meta.width as usize, frame.meta.height as usize);
    let (mut su, mut sv, mut n) = (0.0, 0.0, 0usize);
    for y in 0..h {
        for x in 0..w {
            let p = &frame.rgb[(y * w + x) * 3..][..3];
            let (ph, ps) = hue_sat(p[0] as f64, p[1] as f64, p[2] as f64);
            let dh = (ph - hue).abs().min(360.0 - (ph - hue).abs());
            if dh < 12.0 && ps > 0.6 * sat && p.iter().any(|&c| c > 40) {
                su += x as f64;
                sv += y as f64;
                n += 1;
            }
        }
    }
    (n > 0).then(|| ([su / n as f64, sv / n as f64], n))
}

fn hover_over(c: &Cell, sim: &Sim, xy: [f64; 2], yaw: f64) -> Frame {
    let z = sim.cell.table.height + sim.cell.hover_height;
    let done = c
        .move_to(Pose::top_down([xy[0], xy[1], z], yaw), None, T)
        .unwrap();
    // The frame of the move's last step may be stamped as the move: a lockstep cell then
    // waits for a command before the next (what `frame_after_move` sends).
    c.frame_after_move(done.stamp_ns, T).unwrap()
}

#[test]
fn each_block_under_the_hovering_gripper_is_centred_in_the_wrist_image() {
    let sim = Sim::start("lockstep");
    let c = sim.client();
    c.sim_reset(None, T).unwrap();
    let k = &sim.cell.camera;
    for (i, block) in sim.cell.blocks.iter().enumerate() {
        // The block alone on the table, somewhere else each time, turned.
        let xy = [0.42 + 0.02 * (i % 4) as f64, -0.1 + 0.05 * (i % 5) as f64];
        let mut place = park_all_but(&sim.cell, &block.id);
        place.push(Placement {
            name: block.id.clone(),
            xy: Some(xy),
            yaw_deg: 17.0 * i as f64,
            parked: false,
        });
        let truth = c.sim_place(place, T).unwrap();
        let obj = truth.objects.iter().find(|o| o.id == block.id).unwrap();
        let [x, y, _] = obj.pose.xyz();
        assert!(
            (x - xy[0]).hypot(y - xy[1]) < 0.001,
            "{} is at ({x}, {y}), not {xy:?}",
            block.name
        );
        assert!(
            (obj.yaw_deg - 17.0 * i as f64).abs() < 0.1 || i == 0,
            "{} turned {}",
            block.name,
            obj.yaw_deg
        );
        let frame = hover_over(&c, &sim, [x, y], 0.0);
        let (centroid, pixels) =
            painted(&frame, paint(&block.id)).unwrap_or_else(|| panic!("{} not seen", block.name));
        let seen = c.sim_truth(T).unwrap();
        let px = seen
            .objects
            .iter()
            .find(|o| o.id == block.id)
            .unwrap()
            .image
            .pixel;
        let off = (centroid[0] - k.cx).hypot(centroid[1] - k.cy);
        let truth_off = (centroid[0] - px[0]).hypot(centroid[1] - px[1]);
        println!(
            "{:>22}: {pixels:>6} px, centroid ({:.1}, {:.1}), {off:.2} px from the centre, truth ({:.1}, {:.1}) {truth_off:.2} px away",
            block.name, centroid[0], centroid[1], px[0], px[1]
        );
        assert!(pixels > 2000, "{} covers only {pixels} pixels", block.name);
        assert!(off < 3.0, "{} is {off:.1} px off the image centre", block.name);
        assert!(
            truth_off < 3.0,
            "ground truth disagrees with the pixels by {truth_off:.1} px"
        );
    }
}

#[test]
fn ground_truth_follows_a_block_across_the_image() {
    let sim = Sim::start("lockstep");
    let c = sim.client();
    c.sim_reset(None, T).unwrap();
    let mut place = park_all_but(&sim.cell, "red_cube");
    place.push(Placement {
        name: "red_cube".into(),
        xy: Some([0.5, 0.0]),
        yaw_deg: 0.0,
        parked: false,
    });
    c.sim_place(place, T).unwrap();
    // The block is 6 cm off the tool axis in x and 4 cm in y, the gripper turned 30 degrees.
    for (dx, dy, yaw) in [
        (0.06, 0.0, 0.0),
        (0.0, -0.04, 0.0),
        (0.05, 0.03, 30f64.to_radians()),
    ] {
        let frame = hover_over(&c, &sim, [0.5 - dx, 0.0 - dy], yaw);
        let (centroid, _) = painted(&frame, paint("block01")).unwrap();
        let truth = c.sim_truth(T).unwrap();
        let seen = &truth.objects.iter().find(|o| o.name == "red_cube").unwrap().image;
        let px = seen.pixel;
        // Off the axis the camera also sees the side of the block that faces the axis, which
        // pulls the centroid of the block's pixels a little towards the image centre.
        let gap = (centroid[0] - px[0]).hypot(centroid[1] - px[1]);
        println!(
            "offset ({dx}, {dy}) yaw {:.0}: pixels at {centroid:.1?}, truth at {px:.1?}",
            yaw.to_degrees()
        );
        assert!(gap < 5.0, "truth {px:?} vs pixels {centroid:?}");
        // At yaw 0 image right is +x of the base and image up is +y.
        if yaw == 0.0 {
            let k = &sim.cell.camera;
            let expect = [k.cx + k.fx * dx / seen.depth, k.cy - k.fy * dy / seen.depth];
            let miss = (centroid[0] - expect[0]).hypot(centroid[1] - expect[1]);
            assert!(
                miss < 5.0,
                "pixels at {centroid:?}, pinhole model says {expect:?}"
            );
        }
    }
}

#[test]
fn frames_nobody_receives_are_not_rendered_and_a_new_watcher_gets_the_frame_of_now() {
    let sim = Sim::start("lockstep"); // waits up to 20 s for a command: a stall would show
    let c = sim.client();
    c.sim_reset(None, T).unwrap();
    let t = std::time::Instant::now();
    let first = c.next_frame(T).unwrap();
    assert!(
        t.elapsed().as_secs_f64() < 10.0,
        "no frame of now for a new watcher"
    );
    let z = sim.cell.table.height + sim.cell.hover_height;
    let away = Pose::top_down([0.50, 0.10, z], 0.3);
    let done = c.move_to(away, None, T).unwrap();
    assert!(done.duration_s > 0.5, "{done:?}");
    // Nobody watched the move: of its frames (30 a second) at most the first was rendered,
    // while the client's unsubscribing was on its way.
    let after = c.next_frame(T).unwrap();
    let between = after.meta.seq - first.meta.seq;
    assert!(
        between <= 2,
        "{between} frames rendered: {:?} then {:?}",
        first.meta,
        after.meta
    );
    assert!(after.meta.stamp_ns >= done.stamp_ns, "{:?} {done:?}", after.meta);
    let at = after.meta.ee_pose.xyz();
    assert!(
        (at[0] - 0.50).abs() < 2e-3 && (at[1] - 0.10).abs() < 2e-3,
        "{at:?}"
    );
    // Watched, a move's frames are all there, one per camera period.
    let watch = c.watch_camera().unwrap();
    let back = c.move_to(Pose::top_down([0.42, -0.1, z], 0.0), None, T).unwrap();
    let last = c.next_frame_after(back.stamp_ns, T).unwrap();
    drop(watch);
    let periods = (last.meta.stamp_ns - after.meta.stamp_ns) as f64 * 1e-9 * sim.cell.camera.rate_hz;
    let rendered = (last.meta.seq - after.meta.seq) as f64;
    assert!(
        rendered >= periods - 2.0,
        "{rendered} frames in {periods:.1} camera periods"
    );
}
