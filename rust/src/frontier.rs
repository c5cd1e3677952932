//! The frontier: unknown cells of the region next to an explored cell.
//!
//! Kept up to date from the cells each sensing step reveals, never by rescanning the grid:
//! a revealed cell stops being frontier, and its unknown neighbours become frontier. The
//! frontier cells are marked `FRONTIER` in the grid's states and listed in increasing linear
//! index, so every sum over them has one fixed order (results do not depend on the order in
//! which robots sensed).

use rayon::prelude::*;

use crate::grid::{state, GridMap, Neighbourhood};

/// Grids of at least this many cells are scanned in bands of rows on all threads (below,
/// waking the threads costs more than it saves).
pub(crate) const PARALLEL_MIN_CELLS: usize = 1 << 18;

/// Cells per band of rows when scanning in parallel (about a band per 64 KiB of states).
pub(crate) const BAND_CELLS: usize = 1 << 16;

/// Rows per band for a grid `nx` cells wide.
pub(crate) fn band_rows(nx: usize) -> usize {
    (BAND_CELLS / nx.max(1)).max(1)
}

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
    ///
    /// Row by row, with byte-wise masks the compiler vectorises, and on large grids in
    /// bands of rows on all threads: the cells are the same, in the same order, whatever the
    /// number of threads.
    pub fn scan(grid: &mut GridMap, neighbourhood: Neighbourhood) -> Frontier {
        let spec = *grid.spec();
        let states = grid.states_mut();
        for s in states.iter_mut() {
            // FRONTIER (3) back to UNKNOWN (0), branch-free.
            *s &= !(u8::from(*s == state::FRONTIER) * state::FRONTIER);
        }
        let cells = frontier_cells(states, spec.nx, spec.ny, neighbourhood);
        for &c in &cells {
            states[c as usize] = state::FRONTIER;
        }
        Frontier {
            neighbourhood,
            cells,
            added: Vec::new(),
        }
    }

    /// The frontier made of `cells`, already marked `FRONTIER` in their grid (increasing
    /// linear index): what [`Frontier::scan`] gives, for a caller that found the cells
    /// itself ([`frontier_cells`]).
    pub(crate) fn from_cells(neighbourhood: Neighbourhood, cells: Vec<u32>) -> Frontier {
        debug_assert!(cells.windows(2).all(|w| w[0] < w[1]));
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

/// The frontier cells of `states` (a grid `nx` x `ny`, row-major): the `UNKNOWN` or
/// `FRONTIER` cells with a `FREE` neighbour (neighbours off the grid do not exist), in
/// increasing linear index. Large grids are scanned in bands of rows in parallel; the bands'
/// cells are joined in order, so the list does not depend on the number of threads.
pub(crate) fn frontier_cells(
    states: &[u8],
    nx: usize,
    ny: usize,
    neighbourhood: Neighbourhood,
) -> Vec<u32> {
    debug_assert_eq!(states.len(), nx * ny);
    if nx == 0 || ny == 0 {
        return Vec::new();
    }
    let band = |rows: std::ops::Range<usize>| -> Vec<u32> {
        let mut scan = RowScan::new(nx);
        let mut out = Vec::new();
        for iy in rows {
            scan.row(states, nx, ny, iy, neighbourhood, &mut out);
        }
        out
    };
    if states.len() < PARALLEL_MIN_CELLS {
        return band(0..ny);
    }
    let rows = band_rows(nx);
    let parts: Vec<Vec<u32>> = (0..ny.div_ceil(rows))
        .into_par_iter()
        .map(|b| band(b * rows..((b + 1) * rows).min(ny)))
        .collect();
    parts.concat()
}

/// The buffers of a row-wise frontier scan: per column (padded by one on each side) whether
/// a neighbour in the rows above and below (and, for the 8-neighbourhood, in the row itself)
/// is free; the hits of the row.
struct RowScan {
    near: Vec<u8>,
    side: Vec<u8>,
    hit: Vec<u8>,
}

impl RowScan {
    fn new(nx: usize) -> RowScan {
        RowScan {
            near: vec![0; nx + 2],
            side: vec![0; nx + 2],
            hit: vec![0; nx],
        }
    }

    /// Appends the frontier cells of row `iy` to `out`. Every loop is a byte-wise map over
    /// the row (vectorised); only the columns of nonzero 8-byte words of hits are visited
    /// one by one.
    fn row(
        &mut self,
        states: &[u8],
        nx: usize,
        ny: usize,
        iy: usize,
        neighbourhood: Neighbourhood,
        out: &mut Vec<u32>,
    ) {
        let free = |s: u8| u8::from(s == state::FREE);
        let unknown = |s: u8| u8::from(s == state::UNKNOWN) | u8::from(s == state::FRONTIER);
        let mid = &states[iy * nx..(iy + 1) * nx];
        // A missing row (off the grid) stands in as the row itself: its free cells are
        // neighbours already (8) or only ever the cell itself, which a hit is not (4).
        let up = if iy > 0 {
            &states[(iy - 1) * nx..iy * nx]
        } else {
            mid
        };
        let down = if iy + 1 < ny {
            &states[(iy + 1) * nx..(iy + 2) * nx]
        } else {
            mid
        };
        let hit = &mut self.hit[..];
        match neighbourhood {
            Neighbourhood::Eight => {
                // A free cell among the three rows, column by column; then the three
                // columns x - 1, x, x + 1 of those.
                let near = &mut self.near[1..=nx];
                for (((n, &u), &m), &d) in near.iter_mut().zip(up).zip(mid).zip(down) {
                    *n = free(u) | free(m) | free(d);
                }
                let near = &self.near;
                let (left, centre, right) = (&near[..nx], &near[1..=nx], &near[2..nx + 2]);
                for ((((h, &s), &l), &c), &r) in
                    hit.iter_mut().zip(mid).zip(left).zip(centre).zip(right)
                {
                    *h = unknown(s) & (l | c | r);
                }
            }
            Neighbourhood::Four => {
                let (near, side) = (&mut self.near[1..=nx], &mut self.side[1..=nx]);
                for ((((n, e), &u), &m), &d) in near
                    .iter_mut()
                    .zip(side.iter_mut())
                    .zip(up)
                    .zip(mid)
                    .zip(down)
                {
                    *n = free(u) | free(d);
                    *e = free(m);
                }
                let (near, side) = (&self.near[1..=nx], &self.side);
                let (left, right) = (&side[..nx], &side[2..nx + 2]);
                for ((((h, &s), &n), &l), &r) in
                    hit.iter_mut().zip(mid).zip(near).zip(left).zip(right)
                {
                    *h = unknown(s) & (n | l | r);
                }
            }
        }
        let base = iy * nx;
        let mut words = hit.chunks_exact(8);
        let mut x0 = 0;
        for word in &mut words {
            if u64::from_ne_bytes(word.try_into().unwrap_or([0; 8])) != 0 {
                push_hits(word, base + x0, out);
            }
            x0 += 8;
        }
        push_hits(words.remainder(), base + x0, out);
    }
}

/// Appends `first + k` for every nonzero `hits[k]`.
#[inline]
fn push_hits(hits: &[u8], first: usize, out: &mut Vec<u32>) {
    for (k, &h) in hits.iter().enumerate() {
        if h != 0 {
            out.push((first + k) as u32);
        }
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
            let sensor = DiscSensor::new(1.3);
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
        DiscSensor::new(0.1).reveal(&mut grid, Vec2::new(0.5, 0.5), &mut revealed);
        assert_eq!(revealed, vec![0]);
        frontier.update(&mut grid, &revealed);
        assert_eq!(frontier.cells(), &[1, 5, 6]);
        revealed.clear();
        DiscSensor::new(0.1).reveal(&mut grid, Vec2::new(1.5, 0.5), &mut revealed);
        frontier.update(&mut grid, &revealed);
        assert_eq!(frontier.cells(), &[2, 5, 6, 7]);
    }
}
