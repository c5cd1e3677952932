//! Observations for learning agents (`docs/env.md`): for each robot a local window of the
//! shared belief around it, its pose, and where its nearest teammates are.
//!
//! The windows are read straight from the belief into the caller's buffer (one
//! `(n, CHANNELS, w, w)` array for the team): no copy of the map per robot, and no
//! allocation but the list of a window's cells whose owner the partition is asked for.
//!
//! A window is centred on the cell that holds the robot and aligned with the grid: window
//! row 0 is the lowest y and column 0 the lowest x, as in the belief (`GridMap::states`),
//! and the robot sits at `(w / 2, w / 2)`. Cells beyond the grid read as obstacles.

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::frontier::FrontierCache;
use crate::geometry::Vec2;
use crate::grid::{state, GridMap};
use crate::partition::Partition;

/// Channels of a window, in this order.
pub const CHANNELS: usize = 5;

/// The channel of each kind of cell in a window.
pub mod channel {
    /// Known free.
    pub const FREE: usize = 0;
    /// Known obstacle (also every cell beyond the grid).
    pub const OBSTACLE: usize = 1;
    /// Not yet seen (frontier cells included).
    pub const UNKNOWN: usize = 2;
    /// Frontier: unknown with a free neighbour.
    pub const FRONTIER: usize = 3;
    /// Owned by this robot in the partition (its cell; obstacles belong to no one).
    pub const OWN: usize = 4;
}

/// Floats per robot of [`poses`]: x, y (metres from the grid's origin), heading (radians).
pub const POSE: usize = 3;

/// Floats per teammate of [`teammates`]: dx, dy (metres), and 1 for a teammate (0 for a
/// row of padding, when there are fewer teammates than rows).
pub const TEAMMATE: usize = 3;

/// A value of a window: 0 or 1, as bytes or floats.
pub trait Mark: Copy + Send + Sync {
    /// The absence.
    const ZERO: Self;
    /// The presence.
    const ONE: Self;
}

impl Mark for u8 {
    const ZERO: u8 = 0;
    const ONE: u8 = 1;
}

impl Mark for f32 {
    const ZERO: f32 = 0.0;
    const ONE: f32 = 1.0;
}

/// Fills `out` with the windows of side `window` cells (odd) around each robot of
/// `partition` (at its positions, which must be those of `belief`'s current iteration):
/// `out` is `n * CHANNELS * window * window` values, robot-major, then channel, row,
/// column. Each cell is one-hot over free / obstacle / unknown, with the frontier and the
/// robot's own cells marked on top.
pub fn local_maps<T: Mark>(
    belief: &GridMap,
    partition: &dyn Partition,
    window: usize,
    out: &mut [T],
) -> Result<()> {
    let positions = partition.positions();
    check_window(window)?;
    let plane = window * window;
    let per_robot = CHANNELS * plane;
    if out.len() != positions.len() * per_robot {
        return Err(Error::param(
            "out",
            format!(
                "has {} values, not {} robots x {CHANNELS} channels x {window} x {window}",
                out.len(),
                positions.len()
            ),
        ));
    }
    let spec = belief.spec();
    let states = belief.states();
    let (nx, ny) = (spec.nx as i64, spec.ny as i64);
    let half = (window / 2) as i64;
    let voronoi = partition.polygons().filter(|c| c.len() == positions.len());
    out.par_chunks_mut(per_robot.max(1))
        .enumerate()
        .for_each(|(i, robot)| {
            robot.fill(T::ZERO);
            let (cx, cy) = cell_of(positions[i], spec.origin, spec.resolution);
            let (x0, y0) = (cx - half, cy - half);
            // Columns c0..c1 of the window lie on the grid (the same for every row).
            let c0 = (-x0).clamp(0, window as i64) as usize;
            let c1 = (nx - x0).clamp(0, window as i64) as usize;
            let (c1, rows) = (c1.max(c0), (0..window).map(|r| y0 + r as i64));
            for (r, iy) in rows.enumerate() {
                let base = r * window;
                let obstacle = &mut robot[channel::OBSTACLE * plane + base..][..window];
                if iy < 0 || iy >= ny {
                    obstacle.fill(T::ONE);
                    continue;
                }
                obstacle[..c0].fill(T::ONE);
                obstacle[c1..].fill(T::ONE);
                let k0 = (iy * nx + x0 + c0 as i64) as usize;
                for (j, &s) in states[k0..k0 + (c1 - c0)].iter().enumerate() {
                    let slot = base + c0 + j;
                    match s {
                        state::FREE => robot[channel::FREE * plane + slot] = T::ONE,
                        state::OBSTACLE => robot[channel::OBSTACLE * plane + slot] = T::ONE,
                        state::FRONTIER => {
                            robot[channel::UNKNOWN * plane + slot] = T::ONE;
                            robot[channel::FRONTIER * plane + slot] = T::ONE;
                        }
                        _ => robot[channel::UNKNOWN * plane + slot] = T::ONE,
                    }
                }
            }
            // The window's cells of the map whose owner the partition must tell, and
            // where they sit: all of them, or with Voronoi polygons only the cells near
            // the cell's border (the others are decided row by row, see `VoronoiRows`).
            let mut cells: Vec<u32> = Vec::new();
            let mut slots: Vec<u32> = Vec::new();
            let rows = voronoi
                .map(|v| VoronoiRows::new(positions, &v[i].neighbours, i, window, spec.resolution));
            for r in 0..window {
                let iy = y0 + r as i64;
                if iy < 0 || iy >= ny || c0 == c1 {
                    continue;
                }
                let y = spec.origin.y + (iy as f64 + 0.5) * spec.resolution;
                let k0 = (iy * nx + x0) as usize; // the window column 0's cell (may be off)
                let decided = rows.as_ref().map(|v| v.row(y));
                for c in c0..c1 {
                    let k = k0.wrapping_add(c);
                    if states[k] == state::OBSTACLE {
                        continue;
                    }
                    let slot = r * window + c;
                    let x = spec.origin.x + ((x0 + c as i64) as f64 + 0.5) * spec.resolution;
                    match decided.map(|d| d.at(x)) {
                        Some(Some(true)) => robot[channel::OWN * plane + slot] = T::ONE,
                        Some(Some(false)) => {}
                        _ => {
                            cells.push(k as u32);
                            slots.push(slot as u32);
                        }
                    }
                }
            }
            if cells.is_empty() {
                return;
            }
            // Robot i as every cell's likely owner: the convex partition then checks the
            // cells of its own Voronoi cell against its few neighbours only.
            let hints = vec![
                FrontierCache {
                    log_weight: 0.0,
                    owner: i as u32,
                };
                cells.len()
            ];
            let owners = partition.assign(spec, &cells, Some(&hints));
            for (&o, &slot) in owners.iter().zip(&slots) {
                if o as usize == i {
                    robot[channel::OWN * plane + slot as usize] = T::ONE;
                }
            }
        });
    Ok(())
}

/// Robot i's Voronoi cell along the rows of its window, from its neighbours' bisectors:
/// a cell centre q is i's when `|q - p_j|^2 - |q - p_i|^2 > 0` for every neighbour j,
/// which along a row is linear in x. Where every margin exceeds `band` the centre is
/// surely i's, where one is below `-band` surely not (the convex partition's own test,
/// `ConvexPartition::assign`, decides the same way with a far smaller tolerance); the
/// centres between are left to the partition.
struct VoronoiRows {
    /// Per neighbour: `d = p_j - p_i`, and `|d|^2`.
    bisectors: Vec<(Vec2, f64)>,
    p: Vec2,
    band: f64,
}

/// One row of [`VoronoiRows`]: x-intervals, metres.
#[derive(Clone, Copy)]
struct Row {
    /// Surely own inside (sure_lo, sure_hi).
    sure: (f64, f64),
    /// Possibly own inside [maybe_lo, maybe_hi]; surely not outside.
    maybe: (f64, f64),
}

impl VoronoiRows {
    fn new(positions: &[Vec2], neighbours: &[usize], i: usize, window: usize, res: f64) -> Self {
        let p = positions[i];
        let reach = (window as f64 + 2.0) * res;
        VoronoiRows {
            bisectors: neighbours
                .iter()
                .map(|&j| {
                    let d = positions[j] - p;
                    (d, d.norm_squared())
                })
                .collect(),
            p,
            // Far above the partition's 1e-9 (1 + |q - p_i|^2) and the rounding here.
            band: 1e-6 * (1.0 + reach * reach),
        }
    }

    /// The intervals of the row at height `y`.
    fn row(&self, y: f64) -> Row {
        let uy = y - self.p.y;
        let (mut sure, mut maybe) = (
            (f64::NEG_INFINITY, f64::INFINITY),
            (f64::NEG_INFINITY, f64::INFINITY),
        );
        for &(d, dd) in &self.bisectors {
            // margin(ux) = |d|^2 - 2 uy dy - 2 ux dx, ux = x - p.x.
            let a = dd - 2.0 * uy * d.y;
            let b = -2.0 * d.x;
            for (bound, level) in [(&mut sure, self.band), (&mut maybe, -self.band)] {
                // margin(ux) > level
                if b.abs() < 1e-300 {
                    if a <= level {
                        *bound = (f64::INFINITY, f64::NEG_INFINITY);
                    }
                } else if b > 0.0 {
                    bound.0 = bound.0.max((level - a) / b);
                } else {
                    bound.1 = bound.1.min((level - a) / b);
                }
            }
        }
        let shift = |(lo, hi): (f64, f64)| (lo + self.p.x, hi + self.p.x);
        Row {
            sure: shift(sure),
            maybe: shift(maybe),
        }
    }
}

impl Row {
    /// Whether the centre at `x` is surely own (`Some(true)`), surely not (`Some(false)`),
    /// or near the border (`None`).
    fn at(&self, x: f64) -> Option<bool> {
        if x > self.sure.0 && x < self.sure.1 {
            Some(true)
        } else if x < self.maybe.0 || x > self.maybe.1 {
            Some(false)
        } else {
            None
        }
    }
}

/// Fills `out` (`n * POSE` floats) with each robot's x and y, metres from `origin`, and
/// heading, radians.
pub fn poses(positions: &[Vec2], headings: &[f64], origin: Vec2, out: &mut [f32]) -> Result<()> {
    if out.len() != positions.len() * POSE || headings.len() != positions.len() {
        return Err(Error::param(
            "out",
            format!(
                "has {} values, not {} robots x {POSE}",
                out.len(),
                positions.len()
            ),
        ));
    }
    for ((row, p), h) in out.chunks_exact_mut(POSE).zip(positions).zip(headings) {
        row[0] = (p.x - origin.x) as f32;
        row[1] = (p.y - origin.y) as f32;
        row[2] = *h as f32;
    }
    Ok(())
}

/// Fills `out` (`n * k * TEAMMATE` floats, `k` rows per robot) with the positions of each
/// robot's `k` nearest teammates relative to it, nearest first (ties: the lower index), and
/// rows of zeros where the team has fewer than `k` others.
pub fn teammates(positions: &[Vec2], k: usize, out: &mut [f32]) -> Result<()> {
    let n = positions.len();
    if out.len() != n * k * TEAMMATE {
        return Err(Error::param(
            "out",
            format!(
                "has {} values, not {n} robots x {k} x {TEAMMATE}",
                out.len()
            ),
        ));
    }
    if k == 0 {
        return Ok(());
    }
    let mut order: Vec<(f64, usize)> = Vec::with_capacity(n);
    for (i, rows) in out.chunks_exact_mut(k * TEAMMATE).enumerate() {
        rows.fill(0.0);
        let p = positions[i];
        order.clear();
        order.extend(
            positions
                .iter()
                .enumerate()
                .filter(|&(j, _)| j != i)
                .map(|(j, q)| ((q - p).norm_squared(), j)),
        );
        order.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        for (row, &(_, j)) in rows.chunks_exact_mut(TEAMMATE).zip(&order) {
            let d = positions[j] - p;
            row[0] = d.x as f32;
            row[1] = d.y as f32;
            row[2] = 1.0;
        }
    }
    Ok(())
}

/// Checks a window side: odd (the robot at the centre), at least 1, at most 1025 cells.
pub fn check_window(window: usize) -> Result<()> {
    if window % 2 == 0 || window > 1025 {
        return Err(Error::param(
            "window",
            format!("is {window} cells: it must be odd (the robot at its centre), 1 to 1025"),
        ));
    }
    Ok(())
}

/// The cell (column, row) holding point `p`, possibly beyond the grid.
fn cell_of(p: Vec2, origin: Vec2, resolution: f64) -> (i64, i64) {
    (
        ((p.x - origin.x) / resolution).floor() as i64,
        ((p.y - origin.y) / resolution).floor() as i64,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::ConvexRegion;
    use crate::partition::ConvexPartition;

    fn square(side: f64) -> ConvexRegion {
        ConvexRegion::new(&[[0.0, 0.0], [side, 0.0], [side, side], [0.0, side]]).unwrap()
    }

    #[test]
    fn window_cells_are_one_hot_and_beyond_the_grid_is_obstacle() {
        let region = square(4.0);
        let mut belief = GridMap::for_region(&region, 1.0).unwrap();
        belief.states_mut()[0] = state::FREE;
        belief.states_mut()[1] = state::FRONTIER;
        let positions = [Vec2::new(0.5, 0.5), Vec2::new(3.5, 3.5)];
        let mut partition = ConvexPartition::new(region);
        partition.update(&belief, &positions);
        let w = 3;
        let mut out = vec![0u8; 2 * CHANNELS * w * w];
        local_maps(&belief, &partition, w, &mut out).unwrap();
        let at =
            |i: usize, ch: usize, r: usize, c: usize| out[i * CHANNELS * 9 + ch * 9 + r * 3 + c];
        // Robot 0 in cell (0, 0): the window's centre; row 0 and column 0 are off the grid.
        assert_eq!(at(0, channel::FREE, 1, 1), 1);
        assert_eq!(at(0, channel::UNKNOWN, 1, 2), 1);
        assert_eq!(at(0, channel::FRONTIER, 1, 2), 1);
        assert_eq!(at(0, channel::OBSTACLE, 0, 0), 1);
        assert_eq!(at(0, channel::OBSTACLE, 1, 0), 1);
        for r in 0..3 {
            for c in 0..3 {
                let kinds: u8 = (0..3).map(|ch| at(0, ch, r, c)).sum();
                assert_eq!(kinds, 1, "cell ({r}, {c}) of robot 0 is one of three kinds");
            }
        }
        // Ownership: slot (2, 2) of robot 0's window is cell (1, 1), nearer robot 0; slot
        // (0, 0) of robot 1's is cell (2, 2), nearer robot 1.
        assert_eq!(at(0, channel::OWN, 2, 2), 1);
        assert_eq!(at(1, channel::OWN, 1, 1), 1);
        assert_eq!(at(1, channel::OWN, 0, 0), 1);
        assert_eq!(
            at(0, channel::OWN, 0, 0),
            0,
            "beyond the grid belongs to no one"
        );
    }

    #[test]
    fn own_cells_decided_by_rows_are_the_partitions_owners() {
        use crate::random::SplitMix64;
        let region = square(20.0);
        let belief = GridMap::for_region(&region, 0.4).unwrap();
        let spec = *belief.spec();
        let mut rng = SplitMix64::new(7);
        for n in [1usize, 2, 5, 12] {
            let mut positions: Vec<Vec2> = (0..n)
                .map(|_| Vec2::new(20.0 * rng.next_f64(), 20.0 * rng.next_f64()))
                .collect();
            if n == 12 {
                // Robots on a bisector's grid line: centres exactly between two robots.
                positions[0] = Vec2::new(4.0, 10.2);
                positions[1] = Vec2::new(4.8, 10.2);
            }
            let mut partition = ConvexPartition::new(region.clone());
            partition.update(&belief, &positions);
            let all: Vec<u32> = (0..(spec.nx * spec.ny) as u32).collect();
            let owners = partition.assign(&spec, &all, None);
            let w = 21;
            let mut out = vec![0u8; n * CHANNELS * w * w];
            local_maps(&belief, &partition, w, &mut out).unwrap();
            for (i, p) in positions.iter().enumerate() {
                let (cx, cy) = cell_of(*p, spec.origin, spec.resolution);
                for r in 0..w {
                    for c in 0..w {
                        let (ix, iy) = (cx - 10 + c as i64, cy - 10 + r as i64);
                        let own = ix >= 0
                            && iy >= 0
                            && (ix as usize) < spec.nx
                            && (iy as usize) < spec.ny
                            && owners[iy as usize * spec.nx + ix as usize] as usize == i;
                        let got = out[i * CHANNELS * w * w + channel::OWN * w * w + r * w + c];
                        assert_eq!(got, u8::from(own), "n {n} robot {i} at ({r}, {c})");
                    }
                }
            }
        }
    }

    #[test]
    fn teammates_nearest_first_and_padded() {
        let positions = [
            Vec2::new(0.0, 0.0),
            Vec2::new(3.0, 0.0),
            Vec2::new(0.0, 1.0),
        ];
        let mut out = vec![9.0f32; 3 * 3 * TEAMMATE];
        teammates(&positions, 3, &mut out).unwrap();
        assert_eq!(&out[..9], &[0.0, 1.0, 1.0, 3.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
    }

    #[test]
    fn even_window_is_refused() {
        assert!(check_window(4).is_err());
        assert!(check_window(0).is_err());
        assert!(check_window(33).is_ok());
    }
}
