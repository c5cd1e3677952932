//! The occupancy grid: cell geometry and cell states.
//!
//! Square cells of side `resolution` metres cover the bounding box of the region from its
//! lower-left corner (`docs/algorithm.md` §2). Cells are stored row-major with row = y, so
//! the state array seen from numpy has shape `(ny, nx)` and cell `(ix, iy)` has linear index
//! `iy * nx + ix`. A state is one byte.

use crate::error::{Error, Result};
use crate::geometry::{ConvexRegion, Vec2};

/// Cell states (one byte each).
pub mod state {
    /// Not yet seen.
    pub const UNKNOWN: u8 = 0;
    /// Explored.
    pub const FREE: u8 = 1;
    /// Outside the region (or occupied, for a map brought by a robot stack).
    pub const OBSTACLE: u8 = 2;
    /// Unknown, with at least one free neighbour.
    pub const FRONTIER: u8 = 3;
}

/// The most cells a grid may have (2^30: one GiB of states). Checked before allocating.
/// A run takes up to 5 bytes per cell (`docs/errors.md`, Limits: the states and, for a
/// vision radius that covers the map, the cells one iteration reveals), so the largest
/// grid fits about 5.4 GB.
pub const MAX_CELLS: u64 = 1 << 30;

/// Which cells count as neighbours for the frontier rule.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Neighbourhood {
    /// Left, right, below, above.
    Four,
    /// The 8 surrounding cells (the default).
    #[default]
    Eight,
}

impl Neighbourhood {
    /// The neighbourhood from its size, 4 or 8.
    pub fn from_size(size: i64) -> Result<Self> {
        match size {
            4 => Ok(Neighbourhood::Four),
            8 => Ok(Neighbourhood::Eight),
            _ => Err(Error::param(
                "neighbourhood",
                format!("must be 4 or 8, got {size}"),
            )),
        }
    }

    /// 4 or 8.
    pub fn size(self) -> u32 {
        match self {
            Neighbourhood::Four => 4,
            Neighbourhood::Eight => 8,
        }
    }

    /// Offsets `(dx, dy)` of the neighbours.
    pub fn offsets(self) -> &'static [(i32, i32)] {
        const FOUR: [(i32, i32); 4] = [(-1, 0), (1, 0), (0, -1), (0, 1)];
        const EIGHT: [(i32, i32); 8] = [
            (-1, -1),
            (0, -1),
            (1, -1),
            (-1, 0),
            (1, 0),
            (-1, 1),
            (0, 1),
            (1, 1),
        ];
        match self {
            Neighbourhood::Four => &FOUR,
            Neighbourhood::Eight => &EIGHT,
        }
    }
}

/// Where the cells are: origin (lower-left corner of cell (0, 0)), side, and shape.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridSpec {
    /// Lower-left corner of cell (0, 0), metres.
    pub origin: Vec2,
    /// Cell side, metres.
    pub resolution: f64,
    /// Columns (cells along x).
    pub nx: usize,
    /// Rows (cells along y).
    pub ny: usize,
}

impl GridSpec {
    /// A grid of explicit geometry, validated (finite origin, positive resolution, a size that
    /// fits in memory).
    pub fn new(origin: Vec2, resolution: f64, nx: usize, ny: usize) -> Result<Self> {
        if !(origin.x.is_finite() && origin.y.is_finite()) {
            return Err(Error::param("origin", "must be finite"));
        }
        check_resolution(resolution)?;
        if nx == 0 || ny == 0 {
            return Err(Error::param(
                "grid",
                format!("needs at least one cell, got {ny} x {nx}"),
            ));
        }
        check_cell_count(nx as u64, ny as u64, resolution)?;
        Ok(GridSpec {
            origin,
            resolution,
            nx,
            ny,
        })
    }

    /// The grid covering the bounding box of `region` from its lower-left corner.
    pub fn covering(region: &ConvexRegion, resolution: f64) -> Result<Self> {
        GridSpec::covering_shifted(region, resolution, [0.0, 0.0])
    }

    /// The grid covering `region` whose lattice is shifted by `offset` (fractions of a cell
    /// in [0, 1) along x and y) against the region: the origin is the bounding box's lower
    /// corner less `offset * resolution` (a scenario's `grid_offset`).
    pub fn covering_shifted(
        region: &ConvexRegion,
        resolution: f64,
        offset: [f64; 2],
    ) -> Result<Self> {
        check_resolution(resolution)?;
        check_offset(offset)?;
        let (lo, hi) = region.bounding_box();
        let shift = Vec2::new(offset[0], offset[1]) * resolution;
        let origin = lo - shift;
        let count = |extent: f64| ((extent / resolution - 1e-9).ceil()).max(1.0);
        let (fx, fy) = (count(hi.x - origin.x), count(hi.y - origin.y));
        // Checked in floating point first: a tiny resolution must not overflow usize.
        if fx * fy > MAX_CELLS as f64 {
            return Err(cells_error(fx * fy, resolution));
        }
        GridSpec::new(origin, resolution, fx as usize, fy as usize)
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.nx * self.ny
    }

    /// Whether the grid has no cells (never true for a validated spec).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Centre of the cell with linear index `index`.
    #[inline]
    pub fn centre(&self, index: usize) -> Vec2 {
        self.centre_of(index % self.nx, index / self.nx)
    }

    /// Centre of cell `(ix, iy)`: `origin + (i + 0.5) * resolution`.
    #[inline]
    pub fn centre_of(&self, ix: usize, iy: usize) -> Vec2 {
        Vec2::new(
            self.origin.x + (ix as f64 + 0.5) * self.resolution,
            self.origin.y + (iy as f64 + 0.5) * self.resolution,
        )
    }

    /// Column and row of the cell containing `p`, clamped to the grid.
    #[inline]
    pub fn clamped_cell_of(&self, p: Vec2) -> (usize, usize) {
        let clamp = |v: f64, n: usize| -> usize {
            if v.is_nan() || v < 0.0 {
                0
            } else {
                (v as usize).min(n - 1)
            }
        };
        (
            clamp((p.x - self.origin.x) / self.resolution, self.nx),
            clamp((p.y - self.origin.y) / self.resolution, self.ny),
        )
    }

    /// The inclusive range of columns whose centres lie within `[x0, x1]`, clamped to the
    /// grid; `None` when there is none.
    pub fn column_range(&self, x0: f64, x1: f64) -> Option<(usize, usize)> {
        let r = self.resolution;
        let first = ((x0 - self.origin.x) / r - 0.5).ceil().max(0.0);
        let last = ((x1 - self.origin.x) / r - 0.5)
            .floor()
            .min(self.nx as f64 - 1.0);
        (first.is_finite() && last.is_finite() && first <= last)
            .then_some((first as usize, last as usize))
    }

    /// The inclusive range of columns and rows whose cells may have a centre within the box
    /// `[lo, hi]`, clamped to the grid; `None` when the box misses the grid.
    pub fn cell_range(&self, lo: Vec2, hi: Vec2) -> Option<((usize, usize), (usize, usize))> {
        let r = self.resolution;
        // centre_i = origin + (i + 0.5) r  =>  i = (x - origin)/r - 0.5
        let first = |x: f64, o: f64| ((x - o) / r - 0.5).ceil();
        let last = |x: f64, o: f64| ((x - o) / r - 0.5).floor();
        let (x0, x1) = (first(lo.x, self.origin.x), last(hi.x, self.origin.x));
        let (y0, y1) = (first(lo.y, self.origin.y), last(hi.y, self.origin.y));
        let (nx, ny) = (self.nx as f64, self.ny as f64);
        // An infinite bound clamps to the grid's edge (a sensor whose reach overflows to
        // infinity, a vision radius of f64::MAX, covers the whole grid); NaN covers nothing.
        if x0.is_nan() || x1.is_nan() || y0.is_nan() || y1.is_nan() {
            return None;
        }
        let (x0, x1) = (x0.max(0.0), x1.min(nx - 1.0));
        let (y0, y1) = (y0.max(0.0), y1.min(ny - 1.0));
        if x0 > x1 || y0 > y1 {
            return None;
        }
        Some(((x0 as usize, x1 as usize), (y0 as usize, y1 as usize)))
    }
}

impl GridSpec {
    /// Centres of the cells with linear indices `cells` (a frontier list, say), metres.
    pub fn centres(&self, cells: &[u32]) -> Vec<Vec2> {
        cells.iter().map(|&c| self.centre(c as usize)).collect()
    }

    /// Which cells of row `iy` have their centre in `region`, as column ranges for a row
    /// rasteriser: every cell of `inside` passes [`ConvexRegion::contains`], no cell outside
    /// `candidates` does, and only the cells of `candidates` outside `inside` (a few near the
    /// row's ends) need the test. Where the row's geometry is not finite, every cell is a
    /// candidate and none is sure.
    pub fn region_row(&self, region: &ConvexRegion, iy: usize) -> RegionRow {
        let nx = self.nx;
        let test_all = RegionRow {
            candidates: 0..nx,
            inside: nx..nx,
        };
        let y = self.centre_of(0, iy).y;
        if !y.is_finite() {
            return test_all;
        }
        let (sure, maybe) = region.row_runs(y);
        if [sure.0, sure.1, maybe.0, maybe.1]
            .iter()
            .any(|v| v.is_nan())
        {
            return test_all;
        }
        // The centre's x, `origin.x + (ix + 0.5) r`, never decreases with ix (each rounding
        // step is monotone), so each interval of x is a run of columns, found by bisection
        // on the very values `contains` is given.
        let x = |ix: usize| self.centre_of(ix, iy).x;
        let first = |below: &dyn Fn(f64) -> bool| first_false(nx, |ix| below(x(ix)));
        let c0 = first(&|v| v < maybe.0);
        let c1 = first(&|v| v <= maybe.1).max(c0);
        let s0 = first(&|v| v <= sure.0).clamp(c0, c1);
        let s1 = first(&|v| v < sure.1).clamp(s0, c1);
        RegionRow {
            candidates: c0..c1,
            inside: if s0 < s1 { s0..s1 } else { c1..c1 },
        }
    }
}

/// The columns of one grid row against a region: see [`GridSpec::region_row`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RegionRow {
    /// The columns whose centre may lie in the region; all others lie outside.
    pub candidates: std::ops::Range<usize>,
    /// The columns whose centre surely lies in the region (within `candidates`; empty ranges
    /// sit at `candidates.end`).
    pub inside: std::ops::Range<usize>,
}

/// The first `i` in `0..n` with `pred(i)` false, for a `pred` true on a prefix (n if none).
fn first_false(n: usize, pred: impl Fn(usize) -> bool) -> usize {
    let (mut lo, mut hi) = (0, n);
    while lo < hi {
        let mid = lo + (hi - lo) / 2;
        if pred(mid) {
            lo = mid + 1;
        } else {
            hi = mid;
        }
    }
    lo
}

fn check_resolution(resolution: f64) -> Result<()> {
    if !(resolution.is_finite() && resolution > 0.0) {
        return Err(Error::param(
            "resolution",
            format!("must be a positive finite number of metres, got {resolution}"),
        ));
    }
    Ok(())
}

fn check_cell_count(nx: u64, ny: u64, resolution: f64) -> Result<()> {
    match nx.checked_mul(ny) {
        Some(n) if n <= MAX_CELLS => Ok(()),
        _ => Err(cells_error(nx as f64 * ny as f64, resolution)),
    }
}

fn cells_error(cells: f64, resolution: f64) -> Error {
    Error::param(
        "resolution",
        format!(
            "{resolution} m gives a grid of {cells:.3e} cells, more than the limit of {MAX_CELLS}; \
             use a coarser resolution"
        ),
    )
}

/// Cell geometry plus one state byte per cell.
#[derive(Clone, Debug)]
pub struct GridMap {
    spec: GridSpec,
    states: Vec<u8>,
}

impl GridMap {
    /// The grid covering `region`: cells whose centre lies in the region are `UNKNOWN`, the
    /// others `OBSTACLE`.
    pub fn for_region(region: &ConvexRegion, resolution: f64) -> Result<Self> {
        GridMap::for_region_shifted(region, resolution, [0.0, 0.0])
    }

    /// [`GridMap::for_region`] on the lattice shifted by `offset`
    /// ([`GridSpec::covering_shifted`]).
    pub fn for_region_shifted(
        region: &ConvexRegion,
        resolution: f64,
        offset: [f64; 2],
    ) -> Result<Self> {
        let spec = GridSpec::covering_shifted(region, resolution, offset)?;
        let mut states = vec![state::OBSTACLE; spec.len()];
        // Row by row: the cells of the region's sure run are inside without a test, only
        // those near its ends are tested (the same test, so the same cells).
        let r = spec.resolution;
        for iy in 0..spec.ny {
            let y = spec.centre_of(0, iy).y;
            let (sure, maybe) = region.row_runs(y);
            let Some((c0, c1)) = spec.column_range(maybe.0 - r, maybe.1 + r) else {
                continue;
            };
            let row = &mut states[iy * spec.nx..(iy + 1) * spec.nx];
            for (ix, s) in row.iter_mut().enumerate().take(c1 + 1).skip(c0) {
                let q = spec.centre_of(ix, iy);
                if (sure.0 < q.x && q.x < sure.1) || region.contains(q) {
                    *s = state::UNKNOWN;
                }
            }
        }
        Ok(GridMap { spec, states })
    }

    /// A grid from explicit states (values `UNKNOWN`, `FREE` or `OBSTACLE`; any `FRONTIER`
    /// value is read as `UNKNOWN` and recomputed by [`crate::frontier::Frontier::scan`]).
    pub fn from_states(spec: GridSpec, mut states: Vec<u8>) -> Result<Self> {
        if states.len() != spec.len() {
            return Err(Error::param(
                "grid",
                format!(
                    "has {} cells, expected {} x {} = {}",
                    states.len(),
                    spec.ny,
                    spec.nx,
                    spec.len()
                ),
            ));
        }
        for s in states.iter_mut() {
            match *s {
                state::FRONTIER => *s = state::UNKNOWN,
                state::UNKNOWN | state::FREE | state::OBSTACLE => {}
                other => {
                    return Err(Error::param(
                        "grid",
                        format!("holds the state value {other}; states are 0, 1, 2 or 3"),
                    ))
                }
            }
        }
        Ok(GridMap { spec, states })
    }

    /// A grid from states its maker guarantees to be `UNKNOWN`, `FREE` or `OBSTACLE`, one
    /// per cell of `spec` (the occupancy reader's: no second pass over the grid to check).
    pub(crate) fn from_valid_states(spec: GridSpec, states: Vec<u8>) -> Self {
        debug_assert_eq!(states.len(), spec.len());
        debug_assert!(states.iter().all(|&s| s <= state::OBSTACLE));
        GridMap { spec, states }
    }

    /// The cell geometry.
    pub fn spec(&self) -> &GridSpec {
        &self.spec
    }

    /// The states, row-major `(ny, nx)`.
    pub fn states(&self) -> &[u8] {
        &self.states
    }

    /// Mutable states, for the frontier and for sensors. A [`crate::sensing::Sensor`] turns
    /// only `UNKNOWN` or `FRONTIER` cells into `FREE` or `OBSTACLE` and reports each one, so
    /// that the world's frontier and counts stay right.
    pub fn states_mut(&mut self) -> &mut [u8] {
        &mut self.states
    }

    /// State of the cell with linear index `index`.
    #[inline]
    pub fn state(&self, index: usize) -> u8 {
        self.states[index]
    }

    /// Counts of (unknown or frontier, free, obstacle) cells: a full pass, for set-up and tests.
    pub fn count_states(&self) -> StateCounts {
        let mut c = StateCounts::default();
        for &s in &self.states {
            match s {
                state::FREE => c.free += 1,
                state::OBSTACLE => c.obstacle += 1,
                state::FRONTIER => {
                    c.unknown += 1;
                    c.frontier += 1
                }
                _ => c.unknown += 1,
            }
        }
        c
    }
}

/// How many cells are in each state.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StateCounts {
    /// Unknown cells, frontier cells included.
    pub unknown: usize,
    /// Of those, frontier cells.
    pub frontier: usize,
    /// Explored cells.
    pub free: usize,
    /// Obstacle cells (outside the region, or occupied).
    pub obstacle: usize,
}

/// A lattice shift: each component finite and in [0, 1) (fractions of a cell).
pub fn check_offset(offset: [f64; 2]) -> Result<()> {
    if offset.iter().all(|o| (0.0..1.0).contains(o)) {
        Ok(())
    } else {
        Err(Error::param(
            "grid_offset",
            format!(
                "must be two fractions of a cell in [0, 1), got [{}, {}]",
                offset[0], offset[1]
            ),
        ))
    }
}
