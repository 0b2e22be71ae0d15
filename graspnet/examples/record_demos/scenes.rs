//! Held-out scenes for the vision plugins' tests: the target block moved and turned away from
//! where it was taught, other blocks around it, seen from the demonstration's hover pose, with
//! the simulator's ground truth.
//!
//! The servo's job is to bring the camera back to where it was relative to the block in the
//! demonstration, so the answer a plugin should give is not the block's own centre but the
//! demonstration's image centre carried along with the block: `aim` = the block's pixel plus
//! its offset in the demonstration frame, turned as the block is turned.

use anyhow::Context;
use cell_client::Cell;
use cell_config::{Block, CellConfig};
use cell_protocol::{ObjectTruth, Placement, Pose};
use graspnet::scene::Scene;
use std::path::Path;
use std::time::Duration;

const T: Duration = Duration::from_secs(30);
pub const OBJECTS: [&str; 1] = ["purple_l"];
/// The target's offset from where it was taught (m) and its extra turn (degrees): within the
/// 8 cm and 45 degrees the product promises.
const MOVES: [(f64, f64, f64); 6] = [
    (0.03, -0.02, 20.0),
    (-0.05, 0.03, -35.0),
    (0.045, 0.04, 45.0),
    (-0.02, -0.055, 10.0),
    (0.0, 0.0, -15.0),
    (0.07, 0.01, 0.0),
];

fn truth_of(c: &Cell, id: &str) -> anyhow::Result<ObjectTruth> {
    let t = c.sim_truth(T)?;
    t.objects
        .into_iter()
        .find(|o| o.id == id)
        .context("object in truth")
}

/// Records the scenes of `block`, just taught (the arm at the demonstration's `hover`), into
/// `dir`.
pub fn record(c: &Cell, cell: &CellConfig, block: &Block, hover: Pose, dir: &Path) -> anyhow::Result<()> {
    let taught = truth_of(c, &block.id)?;
    let [x, y, _] = taught.pose.xyz();
    let k = &cell.camera;
    let demo_offset = (k.cx - taught.image.pixel[0], k.cy - taught.image.pixel[1]);
    // The look-alike if there is one, then others, up to three.
    let mut others: Vec<&str> = block.lookalike.iter().map(|s| s.as_str()).collect();
    others.extend(
        cell.blocks
            .iter()
            .filter(|b| b.id != block.id && Some(&b.id) != block.lookalike.as_ref())
            .map(|b| b.id.as_str())
            .take(3 - others.len()),
    );
    std::fs::create_dir_all(dir)?;
    let mut scenes = Vec::new();
    for (n, &(dx, dy, turn)) in MOVES.iter().enumerate() {
        let (tx, ty) = (x + dx, y + dy);
        let mut place: Vec<Placement> = cell
            .blocks
            .iter()
            .filter(|b| b.id != block.id && !others.contains(&b.id.as_str()))
            .map(|b| Placement {
                name: b.id.clone(),
                xy: None,
                yaw_deg: 0.0,
                parked: true,
            })
            .collect();
        place.push(Placement {
            name: block.id.clone(),
            xy: Some([tx, ty]),
            yaw_deg: taught.yaw_deg + turn,
            parked: false,
        });
        // Around the target, 10-12 cm away, on the table, apart from each other.
        let mut placed: Vec<[f64; 2]> = vec![];
        for (i, id) in others.iter().enumerate() {
            let r = 0.10 + 0.01 * i as f64;
            let xy = (0..12)
                .map(|j| {
                    let a = n as f64 * 0.9 + i as f64 * 2.1 + j as f64 * 0.52;
                    [tx + r * a.cos(), ty + r * a.sin()]
                })
                .find(|p| {
                    (0.32..0.72).contains(&p[0])
                        && placed.iter().all(|q| (p[0] - q[0]).hypot(p[1] - q[1]) > 0.08)
                })
                .context("no room for the other blocks")?;
            placed.push(xy);
            place.push(Placement {
                name: id.to_string(),
                xy: Some(xy),
                yaw_deg: 37.0 * (n + i) as f64,
                parked: false,
            });
        }
        c.sim_place(place, T)?;
        let done = c.move_to(hover, None, T)?;
        let frame = c.next_frame_after(done.stamp_ns, T)?;
        let seen = truth_of(c, &block.id)?;
        let turned = (seen.image.yaw_deg - taught.image.yaw_deg + 180.0).rem_euclid(360.0) - 180.0;
        let p = seen.image.pixel;
        let aim = graspnet::scene::aim(p, [demo_offset.0, demo_offset.1], turned);
        let file = format!("scene-{n}.png");
        frame.to_image().save(dir.join(&file))?;
        println!(
            "{} {file}: block at ({:.1}, {:.1}) px, aim ({:.1}, {:.1}), turned {turned:.1} deg",
            block.name, p[0], p[1], aim[0], aim[1]
        );
        scenes.push(Scene {
            frame: file,
            aim,
            block_pixel: p,
            turned_deg: turned,
            moved_m: [dx, dy],
            turned_on_table_deg: turn,
            others: others.iter().map(|s| s.to_string()).collect(),
        });
    }
    std::fs::write(dir.join("scenes.yaml"), serde_yaml::to_string(&scenes)?)?;
    Ok(())
}
