//! Seeded table layouts for the simulator: the target moved and turned away from where it was
//! taught, its look-alike and other blocks around it, the rest parked. `sim_shuffle` and the
//! evaluation (`cellhost eval`) draw the same layouts from the same seeds.

use cell_config::{Block, CellConfig};
use cell_protocol::Placement;
use graspnet::demo::ObjectPlace;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Blocks closer than this (centre to centre) could touch.
pub const CLEARANCE_M: f64 = 0.085;
/// How far the other blocks lie from the target, centre to centre.
const AROUND_M: (f64, f64) = (0.09, 0.15);

#[derive(Debug, Clone, Copy)]
pub struct Shuffle {
    /// The target lands uniformly on a disc of this radius around where it was taught.
    pub offset_m: f64,
    /// And is turned uniformly within +-this from how it was taught.
    pub turn_deg: f64,
    /// How many other blocks lie around it (its look-alike first).
    pub others: usize,
    pub seed: u64,
}

#[derive(Debug, Clone)]
pub struct Layout {
    /// Every block of the cell, the target first.
    pub placements: Vec<Placement>,
    /// The target's offset from where it was taught, m, and its extra turn, degrees.
    pub moved_m: [f64; 2],
    pub turned_deg: f64,
}

pub fn shuffle(cell: &CellConfig, block: &Block, taught: ObjectPlace, s: Shuffle) -> anyhow::Result<Layout> {
    let area = cell
        .sim
        .as_ref()
        .map(|s| s.layout_area)
        .ok_or_else(|| anyhow::anyhow!("cell.yaml has no sim section"))?;
    let inside =
        |p: [f64; 2]| (area.x[0]..=area.x[1]).contains(&p[0]) && (area.y[0]..=area.y[1]).contains(&p[1]);
    let [tx, ty] = taught.xy;
    let mut rng = ChaCha8Rng::seed_from_u64(s.seed);
    let r = s.offset_m * rng.random::<f64>().sqrt();
    let a = rng.random_range(0.0..std::f64::consts::TAU);
    let at = [tx + r * a.cos(), ty + r * a.sin()];
    let turn = rng.random_range(-s.turn_deg..=s.turn_deg);
    let mut placements = vec![Placement {
        name: block.id.clone(),
        xy: Some(at),
        yaw_deg: taught.yaw_deg + turn,
        parked: false,
    }];
    let mut taken = vec![at];
    let mut others: Vec<String> = block.lookalike.iter().cloned().collect();
    let mut rest: Vec<String> = cell
        .blocks
        .iter()
        .map(|b| b.id.clone())
        .filter(|id| *id != block.id && !others.contains(id))
        .collect();
    while !rest.is_empty() {
        others.push(rest.remove(rng.random_range(0..rest.len())));
    }
    for (i, id) in others.iter().enumerate() {
        let spot = (i < s.others)
            .then(|| {
                (0..200).find_map(|_| {
                    let d = rng.random_range(AROUND_M.0..AROUND_M.1);
                    let a = rng.random_range(0.0..std::f64::consts::TAU);
                    let p = [at[0] + d * a.cos(), at[1] + d * a.sin()];
                    let free = taken
                        .iter()
                        .all(|q| (p[0] - q[0]).hypot(p[1] - q[1]) > CLEARANCE_M);
                    (free && inside(p)).then_some(p)
                })
            })
            .flatten();
        if let Some(p) = spot {
            taken.push(p);
        }
        placements.push(Placement {
            name: id.clone(),
            xy: spot,
            yaw_deg: rng.random_range(-180.0..180.0),
            parked: spot.is_none(),
        });
    }
    Ok(Layout {
        placements,
        moved_m: [at[0] - tx, at[1] - ty],
        turned_deg: turn,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cell() -> CellConfig {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../cells/panda-blocks/cell.yaml");
        CellConfig::load(std::path::Path::new(path)).unwrap()
    }

    #[test]
    fn layouts_keep_their_promises() {
        let cell = cell();
        let taught = ObjectPlace {
            xy: [0.45, 0.0],
            yaw_deg: 10.0,
        };
        for block in &cell.blocks {
            for seed in 0..20 {
                let s = Shuffle {
                    offset_m: 0.08,
                    turn_deg: 45.0,
                    others: 3,
                    seed,
                };
                let l = shuffle(&cell, block, taught, s).unwrap();
                assert_eq!(l.placements.len(), cell.blocks.len());
                assert!(l.moved_m[0].hypot(l.moved_m[1]) <= 0.08 + 1e-12);
                assert!(l.turned_deg.abs() <= 45.0);
                let on: Vec<[f64; 2]> = l.placements.iter().filter_map(|p| p.xy).collect();
                assert!(
                    on.len() >= 3,
                    "{}: seed {seed}: only {} on the table",
                    block.id,
                    on.len()
                );
                for (i, p) in on.iter().enumerate() {
                    for q in &on[i + 1..] {
                        assert!((p[0] - q[0]).hypot(p[1] - q[1]) > CLEARANCE_M);
                    }
                }
                if let Some(twin) = &block.lookalike {
                    let t = l.placements.iter().find(|p| &p.name == twin).unwrap();
                    assert!(!t.parked, "{}: seed {seed}: look-alike parked", block.id);
                }
                // Same seed, same layout.
                let again = shuffle(&cell, block, taught, s).unwrap();
                assert_eq!(format!("{:?}", again.placements), format!("{:?}", l.placements));
            }
        }
    }
}
