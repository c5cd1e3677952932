//! The frontier: unknown cells of the region next to an explored cell.
//!
//! Kept up to date from the cells each sensing step reveals, never by rescanning the grid:
//! a revealed cell stops being frontier, and its unknown neighbours become frontier. The
//! frontier cells are marked `FRONTIER` in the grid's states and listed in increasing linear
//! index, so every sum over them has one fixed order (results do not depend on the order in
//! which robots sensed).

use crate::grid::{state, GridMap, Neighbourhood};

/// What a world keeps of each frontier cell, aligned with [`Frontier::cells`]: its weight,
/// computed once when the cell joins the frontier, and its owner in the last decision,
/// which the next decision's ownership checks first.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrontierCache {
    /// `ln(phi(q) A)`, A the cell area (minus infinity where phi is 0).
    pub log_weight: f64,
    /// The robot that owned the cell in the last decision (`u32::MAX`: none yet).
    pub owner: u32,
}

/// The frontier cells of a grid, in increasing linear index.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Frontier {
    neighbourhood: Neighbourhood,
    cells: Vec<u32>,
    added: Vec<u32>,
}

impl Frontier {
    /// The frontier of a grid with no explored cell: none (no pass over the grid).
    pub fn empty(neighbourhood: Neighbourhood) -> Frontier {
        Frontier {
            neighbourhood,
            cells: Vec::new(),
            added: Vec::new(),
        }
    }

    /// Computes the frontier of `grid` from scratch (one pass over the grid), marking the
    /// frontier cells `FRONTIER` and every other unknown cell `UNKNOWN`.
    pub fn scan(grid: &mut GridMap, neighbourhood: Neighbourhood) -> Frontier {
        let spec = *grid.spec();
        let (nx, ny) = (spec.nx as i64, spec.ny as i64);
        let offsets = neighbourhood.offsets();
        let mut cells = Vec::new();
        let states = grid.states_mut();
        for iy in 0..ny {
            for ix in 0..nx {
                let i = (iy * nx + ix) as usize;
                if states[i] != state::UNKNOWN && states[i] != state::FRONTIER {
                    continue;
                }
                let touches_free = offsets.iter().any(|&(dx, dy)| {
                    let (jx, jy) = (ix + dx as i64, iy + dy as i64);
                    jx >= 0
                        && jy >= 0
                        && jx < nx
                        && jy < ny
                        && states[(jy * nx + jx) as usize] == state::FREE
                });
                if touches_free {
                    states[i] = state::FRONTIER;
                    cells.push(i as u32);
                } else {
                    states[i] = state::UNKNOWN;
                }
            }
        }
        Frontier {
            neighbourhood,
            cells,
            added: Vec::new(),
        }
    }

    /// Brings the frontier up to date after the cells in `revealed` turned `FREE`.
    /// Work is proportional to the revealed cells plus the frontier, not to the grid.
    pub fn update(&mut self, grid: &mut GridMap, revealed: &[u32]) {
        // A payload of `()` is zero-sized: the vector never allocates.
        let mut none = vec![(); self.cells.len()];
        self.update_with(grid, revealed, &mut none, &|_| ());
    }

    /// [`Frontier::update`], keeping `payload` aligned with [`Frontier::cells`]: entries of
    /// cells that left the frontier are dropped, and `make(cell)` gives the entry of each
    /// cell that joined (computed once per cell, e.g. its weight).
    ///
    /// `payload` must be aligned on entry (`payload.len() == self.len()`).
    pub fn update_with<T: Copy>(
        &mut self,
        grid: &mut GridMap,
        revealed: &[u32],
        payload: &mut Vec<T>,
        make: &dyn Fn(u32) -> T,
    ) {
        debug_assert_eq!(payload.len(), self.cells.len());
        let spec = *grid.spec();
        let (nx, ny) = (spec.nx as i64, spec.ny as i64);
        let offsets = self.neighbourhood.offsets();
        let states = grid.states_mut();
        self.added.clear();
        // Linear offsets of the neighbours, for the cells off the grid's edge (nearly all).
        let mut linear = [0i64; 8];
        for (l, &(dx, dy)) in linear.iter_mut().zip(offsets) {
            *l = dy as i64 * nx + dx as i64;
        }
        let linear = &linear[..offsets.len()];
        for &cell in revealed {
            let (ix, iy) = (cell as i64 % nx, cell as i64 / nx);
            if ix > 0 && iy > 0 && ix + 1 < nx && iy + 1 < ny {
                for &l in linear {
                    let j = (cell as i64 + l) as usize;
                    if states[j] == state::UNKNOWN {
                        states[j] = state::FRONTIER;
                        self.added.push(j as u32);
                    }
                }
                continue;
            }
            for &(dx, dy) in offsets {
                let (jx, jy) = (ix + dx as i64, iy + dy as i64);
                if jx < 0 || jy < 0 || jx >= nx || jy >= ny {
                    continue;
                }
                let j = (jy * nx + jx) as usize;
                if states[j] == state::UNKNOWN {
                    states[j] = state::FRONTIER;
                    self.added.push(j as u32);
                }
            }
        }
        self.added.sort_unstable();
        // Revealed cells are FREE now: drop them, keeping the order.
        let values = payload;
        let mut kept = 0;
        for k in 0..self.cells.len() {
            if states[self.cells[k] as usize] == state::FRONTIER {
                self.cells[kept] = self.cells[k];
                values[kept] = values[k];
                kept += 1;
            }
        }
        self.cells.truncate(kept);
        values.truncate(kept);
        // Merge the new cells in, in place and from the back: the kept cells above the
        // first new one move up once, those below it never move, and nothing is allocated
        // once the vectors have grown to the frontier's size.
        let Some(&first_new) = self.added.first() else {
            return;
        };
        let total = kept + self.added.len();
        self.cells.resize(total, 0);
        let first_value = make(first_new);
        values.resize(total, first_value);
        let (mut i, mut w) = (kept, total);
        for (j, &c) in self.added.iter().enumerate().rev() {
            while i > 0 && self.cells[i - 1] > c {
                i -= 1;
                w -= 1;
                self.cells[w] = self.cells[i];
                values[w] = values[i];
            }
            w -= 1;
            self.cells[w] = c;
            values[w] = if j == 0 { first_value } else { make(c) };
        }
        debug_assert_eq!(w, i);
    }

    /// The frontier cells, increasing linear index.
    pub fn cells(&self) -> &[u32] {
        &self.cells
    }

    /// Number of frontier cells.
    pub fn len(&self) -> usize {
        self.cells.len()
    }

    /// Whether there is no frontier cell.
    pub fn is_empty(&self) -> bool {
        self.cells.is_empty()
    }

    /// The neighbourhood of the frontier rule.
    pub fn neighbourhood(&self) -> Neighbourhood {
        self.neighbourhood
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{ConvexRegion, Vec2};
    use crate::sensing::DiscSensor;

    fn square(side: f64) -> ConvexRegion {
        ConvexRegion::new(&[[0.0, 0.0], [side, 0.0], [side, side], [0.0, side]]).unwrap()
    }

    #[test]
    fn frontier_of_one_free_cell_is_its_ring() {
        let region = square(5.0);
        let mut grid = GridMap::for_region(&region, 1.0).unwrap();
        grid.states_mut()[2 * 5 + 2] = state::FREE;
        let eight = Frontier::scan(&mut grid.clone(), Neighbourhood::Eight);
        let four = Frontier::scan(&mut grid, Neighbourhood::Four);
        assert_eq!(eight.cells(), &[6, 7, 8, 11, 13, 16, 17, 18]);
        assert_eq!(four.cells(), &[7, 11, 13, 17]);
    }

    #[test]
    fn incremental_frontier_equals_full_scan_after_every_reveal() {
        let region = square(12.0);
        for nb in [Neighbourhood::Four, Neighbourhood::Eight] {
            let mut grid = GridMap::for_region(&region, 0.4).unwrap();
            let mut frontier = Frontier::scan(&mut grid, nb);
            assert!(frontier.is_empty());
            let sensor = DiscSensor { radius: 1.3 };
            let mut revealed = Vec::new();
            for k in 0..40 {
                let t = k as f64 * 0.37;
                let p = Vec2::new(6.0 + 4.5 * t.cos(), 6.0 + 4.0 * (1.3 * t).sin());
                revealed.clear();
                sensor.reveal(&mut grid, p, &mut revealed);
                frontier.update(&mut grid, &revealed);
                let mut fresh = grid.clone();
                let full = Frontier::scan(&mut fresh, nb);
                assert_eq!(frontier.cells(), full.cells(), "step {k}");
                assert_eq!(grid.states(), fresh.states(), "step {k}");
            }
            assert!(frontier.len() > 10);
        }
    }

    #[test]
    fn frontier_shrinks_when_cell_revealed() {
        let region = square(5.0);
        let mut grid = GridMap::for_region(&region, 1.0).unwrap();
        let mut frontier = Frontier::scan(&mut grid, Neighbourhood::Eight);
        let mut revealed = Vec::new();
        DiscSensor { radius: 0.1 }.reveal(&mut grid, Vec2::new(0.5, 0.5), &mut revealed);
        assert_eq!(revealed, vec![0]);
        frontier.update(&mut grid, &revealed);
        assert_eq!(frontier.cells(), &[1, 5, 6]);
        revealed.clear();
        DiscSensor { radius: 0.1 }.reveal(&mut grid, Vec2::new(1.5, 0.5), &mut revealed);
        frontier.update(&mut grid, &revealed);
        assert_eq!(frontier.cells(), &[2, 5, 6, 7]);
    }
}
