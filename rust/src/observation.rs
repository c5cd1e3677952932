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
    out.par_chunks_mut(per_robot.max(1))
        .enumerate()
        .for_each(|(i, robot)| {
            robot.fill(T::ZERO);
            let (cx, cy) = cell_of(positions[i], spec.origin, spec.resolution);
            // The window's cells of the map that someone may own, and where they sit.
            let mut cells: Vec<u32> = Vec::with_capacity(plane);
            let mut slots: Vec<u32> = Vec::with_capacity(plane);
            for r in 0..window {
                let iy = cy - half + r as i64;
                for c in 0..window {
                    let ix = cx - half + c as i64;
                    let slot = r * window + c;
                    if ix < 0 || iy < 0 || ix >= nx || iy >= ny {
                        robot[channel::OBSTACLE * plane + slot] = T::ONE;
                        continue;
                    }
                    let k = (iy * nx + ix) as usize;
                    match states[k] {
                        state::FREE => robot[channel::FREE * plane + slot] = T::ONE,
                        state::OBSTACLE => {
                            robot[channel::OBSTACLE * plane + slot] = T::ONE;
                            continue;
                        }
                        state::FRONTIER => {
                            robot[channel::UNKNOWN * plane + slot] = T::ONE;
                            robot[channel::FRONTIER * plane + slot] = T::ONE;
                        }
                        _ => robot[channel::UNKNOWN * plane + slot] = T::ONE,
                    }
                    cells.push(k as u32);
                    slots.push(slot as u32);
                }
            }
            let owners = partition.assign(spec, &cells, None);
            for (&o, &slot) in owners.iter().zip(&slots) {
                if o as usize == i {
                    robot[channel::OWN * plane + slot as usize] = T::ONE;
                }
            }
        });
    Ok(())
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
