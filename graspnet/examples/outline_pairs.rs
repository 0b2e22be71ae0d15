//! How well the outline and colour check (graspnet::outline) tells the blocks apart: every
//! demonstration against every other one's frame (the other block at the centre, at the turn
//! that fits best), and against its own frame turned and shifted as a servo leaves it.
//!
//! `cargo run --example outline_pairs -- graspnet/tests/fixtures/demos`

use graspnet::demo::load_all;
use graspnet::outline::compare;
use std::path::PathBuf;

fn main() -> anyhow::Result<()> {
    let dir = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or("graspnet/tests/fixtures/demos".into()),
    );
    let demos = load_all(&dir)?;
    println!(
        "| taught | closest other block (outline, colour, offset) | itself turned 7 deg, 5 px off (outline, colour, offset) |"
    );
    println!("|---|---|---|");
    for a in &demos {
        let closest = demos
            .iter()
            .filter(|b| b.name() != a.name())
            .filter_map(|b| {
                Some((
                    b.name(),
                    compare(&a.frame, &b.frame, b.frame.centre(), 0.0, 180.0)?,
                ))
            })
            .max_by(|x, y| x.1.iou.total_cmp(&y.1.iou));
        let turned = a.frame.turned(7.0);
        let (cu, cv) = a.frame.centre();
        let own = compare(&a.frame, &turned, (cu + 5.0, cv), 0.0, 12.0);
        let show = |l: Option<graspnet::outline::Likeness>| {
            l.map_or("-".into(), |l| {
                format!("{:.2}, {:.3}, {:.1} px", l.iou, l.colour_distance, l.offset_px)
            })
        };
        println!(
            "| {} | {} {} | {} |",
            a.name(),
            closest.map_or("-", |c| c.0),
            show(closest.map(|c| c.1)),
            show(own)
        );
    }
    Ok(())
}
