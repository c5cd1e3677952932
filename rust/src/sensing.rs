//! Sensing: which cells a robot explores from where it stands.
//!
//! The paper's sensor is ideal and omni-directional ([`DiscSensor`]). Line-of-sight sensors
//! are the next capability; they implement [`Sensor`] and slot into the simulation unchanged.

use crate::geometry::Vec2;
use crate::grid::{state, GridMap};

/// A sensor model: marks as `FREE` the cells seen from `position` and reports them.
pub trait Sensor: Send + Sync {
    /// Reveal what is seen from `position`. Every cell that turns `FREE` (it was `UNKNOWN` or
    /// `FRONTIER`) is appended to `revealed`. Obstacle cells never change.
    fn sense(&self, grid: &mut GridMap, position: Vec2, revealed: &mut Vec<u32>);
}

/// Ideal omni-directional sensing: every cell whose centre lies within `radius` metres
/// (`docs/algorithm.md` §3, with a relative tolerance of 1e-9 on the squared distance).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiscSensor {
    /// Vision radius r, metres.
    pub radius: f64,
}

/// Relative tolerance on `r²`, so a cell centre at exactly distance r is seen.
pub const EPS_SENSE: f64 = 1e-9;

impl Sensor for DiscSensor {
    fn sense(&self, grid: &mut GridMap, position: Vec2, revealed: &mut Vec<u32>) {
        let r = self.radius;
        let r2 = r * r * (1.0 + EPS_SENSE);
        let spec = *grid.spec();
        let reach = Vec2::new(r, r) * (1.0 + 1e-9);
        let Some(((x0, x1), (y0, y1))) = spec.cell_range(position - reach, position + reach) else {
            return;
        };
        // Squared offsets per column and per row (the same products as per cell, so the
        // same bits), then one add and compare per cell.
        let dx2: Vec<f64> = (x0..=x1)
            .map(|ix| {
                let dx = spec.centre_of(ix, 0).x - position.x;
                dx * dx
            })
            .collect();
        let states = grid.states_mut();
        for iy in y0..=y1 {
            let dy = spec.centre_of(0, iy).y - position.y;
            let dy2 = dy * dy;
            let row = iy * spec.nx;
            let cells = &mut states[row + x0..=row + x1];
            for (k, (s, &dx2)) in cells.iter_mut().zip(&dx2).enumerate() {
                if dx2 + dy2 <= r2 && (*s == state::UNKNOWN || *s == state::FRONTIER) {
                    *s = state::FREE;
                    revealed.push((row + x0 + k) as u32);
                }
            }
        }
    }
}
