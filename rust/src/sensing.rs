//! Sensing: which cells a robot sees from where it stands, and what it learns of them.
//!
//! A [`Sensor`] reads the ground truth ([`Truth`]) and writes the robots' shared belief: an
//! unknown cell it sees takes its true state, free or obstacle. The paper's sensor is ideal
//! and omni-directional ([`DiscSensor`]); line-of-sight sensors implement the same trait and
//! slot into the world unchanged.

use crate::geometry::Vec2;
use crate::grid::{state, GridMap};

/// What is really there, against which the belief is revealed.
#[derive(Clone, Debug)]
pub enum Truth {
    /// Every cell that is not an obstacle in the belief at the start is free: the known
    /// border of a region with no obstacle inside (the paper's case). Costs no memory.
    KnownBorder,
    /// A map of its own: `FREE` and `OBSTACLE` states, the belief's shape.
    Map(GridMap),
}

impl Truth {
    /// The true state (`FREE` or `OBSTACLE`) of a cell that is unknown in the belief.
    #[inline]
    pub fn state_of_unknown(&self, cell: usize) -> u8 {
        match self {
            Truth::KnownBorder => state::FREE,
            Truth::Map(map) => map.state(cell),
        }
    }
}

/// The cells a sensing step changed in the belief, appended robot after robot.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Seen {
    /// Cells that turned `FREE`.
    pub free: Vec<u32>,
    /// Cells that turned `OBSTACLE`.
    pub obstacle: Vec<u32>,
}

impl Seen {
    /// Forgets the cells (keeps the buffers).
    pub fn clear(&mut self) {
        self.free.clear();
        self.obstacle.clear();
    }

    /// Cells changed in all.
    pub fn len(&self) -> usize {
        self.free.len() + self.obstacle.len()
    }

    /// Whether no cell changed.
    pub fn is_empty(&self) -> bool {
        self.free.is_empty() && self.obstacle.is_empty()
    }
}

/// A sensor model.
pub trait Sensor: Send + Sync {
    /// Reveals what is seen from `position`: every cell it sees that is `UNKNOWN` or
    /// `FRONTIER` in `belief` takes its state in `truth` and is appended to `seen.free` or
    /// `seen.obstacle`. Known cells never change.
    fn sense(&self, truth: &Truth, belief: &mut GridMap, position: Vec2, seen: &mut Seen);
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

impl DiscSensor {
    /// Senses on a grid whose truth is its known border ([`Truth::KnownBorder`]): every
    /// unknown cell seen turns `FREE` and is appended to `revealed`.
    pub fn reveal(&self, grid: &mut GridMap, position: Vec2, revealed: &mut Vec<u32>) {
        let mut seen = Seen {
            free: std::mem::take(revealed),
            obstacle: Vec::new(),
        };
        self.sense(&Truth::KnownBorder, grid, position, &mut seen);
        *revealed = seen.free;
    }
}

impl Sensor for DiscSensor {
    fn sense(&self, truth: &Truth, grid: &mut GridMap, position: Vec2, seen: &mut Seen) {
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
            match truth {
                // Everything unknown is free: the loop of the paper's case, one compare less.
                Truth::KnownBorder => {
                    for (k, (s, &dx2)) in cells.iter_mut().zip(&dx2).enumerate() {
                        if dx2 + dy2 <= r2 && (*s == state::UNKNOWN || *s == state::FRONTIER) {
                            *s = state::FREE;
                            seen.free.push((row + x0 + k) as u32);
                        }
                    }
                }
                Truth::Map(_) => {
                    for (k, (s, &dx2)) in cells.iter_mut().zip(&dx2).enumerate() {
                        if dx2 + dy2 <= r2 && (*s == state::UNKNOWN || *s == state::FRONTIER) {
                            let c = row + x0 + k;
                            *s = truth.state_of_unknown(c);
                            if *s == state::FREE {
                                seen.free.push(c as u32);
                            } else {
                                seen.obstacle.push(c as u32);
                            }
                        }
                    }
                }
            }
        }
    }
}
