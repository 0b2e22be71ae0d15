//! Seeded random layouts: blocks scattered over the table without overlaps.

use cell_config::LayoutArea;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// One block placed: x, y, yaw (rad).
pub type Spot = (f64, f64, f64);

/// Places discs of the given radii in the area, none closer than `gap` to another; the same
/// seed gives the same layout on every machine (ChaCha8).
pub fn scatter(seed: u64, area: &LayoutArea, radii: &[f64], gap: f64) -> Option<Vec<Spot>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut placed: Vec<(f64, f64, f64)> = Vec::new();
    let mut spots = Vec::new();
    for &r in radii {
        let spot = (0..2000).find_map(|_| {
            let x = rng.random_range(area.x[0] + r..area.x[1] - r);
            let y = rng.random_range(area.y[0] + r..area.y[1] - r);
            let free = placed
                .iter()
                .all(|&(px, py, pr)| ((x - px).powi(2) + (y - py).powi(2)).sqrt() >= r + pr + gap);
            free.then(|| {
                (
                    x,
                    y,
                    rng.random_range(-std::f64::consts::PI..std::f64::consts::PI),
                )
            })
        })?;
        placed.push((spot.0, spot.1, r));
        spots.push(spot);
    }
    Some(spots)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_layout_and_no_overlaps() {
        let area = LayoutArea {
            x: [0.33, 0.67],
            y: [-0.25, 0.25],
        };
        let radii = [0.03, 0.035, 0.032, 0.03, 0.033, 0.034, 0.042, 0.036, 0.034, 0.03];
        let a = scatter(5, &area, &radii, 0.01).unwrap();
        assert_eq!(a, scatter(5, &area, &radii, 0.01).unwrap());
        assert_ne!(a, scatter(6, &area, &radii, 0.01).unwrap());
        for i in 0..a.len() {
            for j in 0..i {
                let d = ((a[i].0 - a[j].0).powi(2) + (a[i].1 - a[j].1).powi(2)).sqrt();
                assert!(d >= radii[i] + radii[j] + 0.01 - 1e-12);
            }
        }
    }
}
