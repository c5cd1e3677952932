//! Occupancy maps: the worlds robots explore, of any shape.
//!
//! An [`OccupancyMap`] is a grid of cells, each `FREE`, `OBSTACLE` or `UNKNOWN` (the values of
//! [`crate::grid::state`]), with the geometry of a [`GridSpec`]: origin at the lower-left corner
//! of cell (0, 0), row 0 the lowest y. Maps come from a convex polygon, a polygon with obstacle
//! polygons inside, explicit states, ROS map_server files and images ([`ros`]), seeded
//! generators ([`generate`]) and the built-in named maps ([`builtin`]).
//!
//! What the states mean for an exploration ([`OccupancyMap::world_maps`], `docs/maps.md`):
//!
//! - the **ground truth** is the free cells reachable from the robots' starts (a flood fill,
//!   [`OccupancyMap::reachable_free`]); every other cell is an obstacle in the truth;
//! - the robots' **initial belief** knows every `UNKNOWN` cell of the map as an obstacle (it is
//!   not ground to explore, and never joins the frontier: the cells outside a polygon, the
//!   unknown cells of a laser map), and nothing else: walls and free cells are found by sensing.

pub mod builtin;
pub mod generate;
mod polygon;
pub mod ros;

use crate::error::{Error, Result};
use crate::geometry::{ConvexRegion, Vec2};
use crate::grid::{state, GridMap, GridSpec, Neighbourhood};
use crate::sensing::Truth;

pub use builtin::MAPS;
pub use polygon::Polygon;

/// A grid of `FREE`, `OBSTACLE` and `UNKNOWN` cells with its geometry.
#[derive(Clone, Debug, PartialEq)]
pub struct OccupancyMap {
    spec: GridSpec,
    states: Vec<u8>,
}

/// How many cells of a map are in each state.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MapCounts {
    /// Free cells.
    pub free: usize,
    /// Obstacle cells.
    pub obstacle: usize,
    /// Unknown cells (not part of the world to explore).
    pub unknown: usize,
}

/// The inputs of a [`crate::World`] on a map: the truth, the initial belief, and the number of
/// cells of the ground to explore.
#[derive(Clone, Debug)]
pub struct WorldMaps {
    /// `Truth::Map`: the reachable free cells `FREE`, every other cell `OBSTACLE`.
    pub truth: Truth,
    /// The map's `UNKNOWN` cells `OBSTACLE`, every other cell `UNKNOWN`.
    pub belief: GridMap,
    /// Free cells in the truth.
    pub ground_cells: usize,
}

impl OccupancyMap {
    /// A map from explicit states, row-major `(ny, nx)` (row 0 the lowest y): each value
    /// `UNKNOWN` (0), `FREE` (1) or `OBSTACLE` (2).
    pub fn from_states(spec: GridSpec, states: Vec<u8>) -> Result<Self> {
        if states.len() != spec.len() {
            return Err(Error::param(
                "states",
                format!(
                    "has {} cells, expected {} x {} = {}",
                    states.len(),
                    spec.ny,
                    spec.nx,
                    spec.len()
                ),
            ));
        }
        if let Some(k) = states
            .iter()
            .position(|&s| !matches!(s, state::UNKNOWN | state::FREE | state::OBSTACLE))
        {
            return Err(Error::param(
                "states",
                format!(
                    "cell (column {}, row {}) holds {}; a map's states are 0 unknown, 1 free, \
                     2 obstacle",
                    k % spec.nx,
                    k / spec.nx,
                    states[k]
                ),
            ));
        }
        Ok(OccupancyMap { spec, states })
    }

    /// The map of a convex region: the cells whose centre lies in the region (the rule of
    /// [`GridMap::for_region`], so the same cells) are `FREE`, the others `UNKNOWN`: outside
    /// the world, known to the robots as the paper's border is.
    pub fn from_region(region: &ConvexRegion, resolution: f64) -> Result<Self> {
        let grid = GridMap::for_region(region, resolution)?;
        let states = grid
            .states()
            .iter()
            .map(|&s| {
                if s == state::OBSTACLE {
                    state::UNKNOWN
                } else {
                    state::FREE
                }
            })
            .collect();
        Ok(OccupancyMap {
            spec: *grid.spec(),
            states,
        })
    }

    /// The map of a convex region with obstacles: [`OccupancyMap::from_region`], then every
    /// cell of the region whose centre lies in one of `obstacles` is `OBSTACLE` (the inside
    /// test of [`Polygon::contains`]: non-zero winding, any simple or self-intersecting
    /// polygon, either orientation). Obstacle parts outside the region change nothing.
    pub fn from_polygons(
        region: &ConvexRegion,
        obstacles: &[Polygon],
        resolution: f64,
    ) -> Result<Self> {
        let mut map = OccupancyMap::from_region(region, resolution)?;
        for polygon in obstacles {
            map.paint_polygon(polygon, state::OBSTACLE);
        }
        Ok(map)
    }

    /// Sets every `FREE` cell whose centre lies in `polygon` to `value`.
    fn paint_polygon(&mut self, polygon: &Polygon, value: u8) {
        let spec = self.spec;
        let (lo, hi) = polygon.bounding_box();
        let Some(((x0, x1), (y0, y1))) = spec.cell_range(lo, hi) else {
            return;
        };
        for iy in y0..=y1 {
            for ix in x0..=x1 {
                let k = iy * spec.nx + ix;
                if self.states[k] == state::FREE && polygon.contains(spec.centre_of(ix, iy)) {
                    self.states[k] = value;
                }
            }
        }
    }

    /// The cell geometry.
    pub fn spec(&self) -> &GridSpec {
        &self.spec
    }

    /// The states, row-major `(ny, nx)`, row 0 the lowest y.
    pub fn states(&self) -> &[u8] {
        &self.states
    }

    /// The states, taken out of the map.
    pub fn into_states(self) -> Vec<u8> {
        self.states
    }

    /// Counts of free, obstacle and unknown cells.
    pub fn counts(&self) -> MapCounts {
        let mut c = MapCounts::default();
        for &s in &self.states {
            match s {
                state::FREE => c.free += 1,
                state::OBSTACLE => c.obstacle += 1,
                _ => c.unknown += 1,
            }
        }
        c
    }

    /// The linear index of the cell that contains `p` (a point on the line between two cells
    /// belongs to the upper or right one), or `None` outside the grid or for a point that is
    /// not finite.
    pub fn cell_of(&self, p: Vec2) -> Option<usize> {
        let s = &self.spec;
        let fx = ((p.x - s.origin.x) / s.resolution).floor();
        let fy = ((p.y - s.origin.y) / s.resolution).floor();
        if !(fx >= 0.0 && fy >= 0.0 && fx < s.nx as f64 && fy < s.ny as f64) {
            return None;
        }
        Some(fy as usize * s.nx + fx as usize)
    }

    /// The free cells reachable from the cells of `starts` through free cells, as a mask of
    /// the grid's cells: a flood fill with the 4 side neighbours ([`Neighbourhood::Four`]: a
    /// diagonal gap between two obstacle cells that touch at a corner is no passage) or all
    /// 8 ([`Neighbourhood::Eight`]). A start outside the map, or in a cell that is not free,
    /// is an error naming the robot (parameter `starts`).
    pub fn reachable_free(
        &self,
        starts: &[Vec2],
        connectivity: Neighbourhood,
    ) -> Result<Vec<bool>> {
        let (nx, ny) = (self.spec.nx as i64, self.spec.ny as i64);
        let mut reached = vec![false; self.states.len()];
        let mut stack: Vec<u32> = Vec::new();
        for (i, &p) in starts.iter().enumerate() {
            let cell = self.start_cell(i, p)?;
            if !reached[cell] {
                reached[cell] = true;
                stack.push(cell as u32);
            }
        }
        let offsets = connectivity.offsets();
        while let Some(c) = stack.pop() {
            let (cx, cy) = (c as i64 % nx, c as i64 / nx);
            for &(dx, dy) in offsets {
                let (x, y) = (cx + dx as i64, cy + dy as i64);
                if x < 0 || y < 0 || x >= nx || y >= ny {
                    continue;
                }
                let k = (y * nx + x) as usize;
                if !reached[k] && self.states[k] == state::FREE {
                    reached[k] = true;
                    stack.push(k as u32);
                }
            }
        }
        Ok(reached)
    }

    /// The cell of robot `i`'s start, which must be free.
    fn start_cell(&self, i: usize, p: Vec2) -> Result<usize> {
        let at = format!("robot {i} at ({}, {})", p.x, p.y);
        let Some(cell) = self.cell_of(p) else {
            let (lo, hi) = self.bounds();
            return Err(Error::param(
                "starts",
                format!(
                    "{at} is outside the map ([{}, {}] x [{}, {}] m)",
                    lo.x, hi.x, lo.y, hi.y
                ),
            ));
        };
        let (ix, iy) = (cell % self.spec.nx, cell / self.spec.nx);
        match self.states[cell] {
            state::FREE => Ok(cell),
            s => Err(Error::param(
                "starts",
                format!(
                    "{at} is inside {} cell (column {ix}, row {iy}); a robot starts in a free cell",
                    if s == state::OBSTACLE {
                        "an obstacle"
                    } else {
                        "an unknown"
                    }
                ),
            )),
        }
    }

    /// The lower-left and upper-right corners of the grid, metres.
    pub fn bounds(&self) -> (Vec2, Vec2) {
        let s = &self.spec;
        (
            s.origin,
            s.origin + Vec2::new(s.nx as f64, s.ny as f64) * s.resolution,
        )
    }

    /// The truth and the initial belief of an exploration of this map by robots starting at
    /// `starts` (see the module documentation): the truth's free cells are
    /// [`OccupancyMap::reachable_free`] with `connectivity`; the belief knows the map's
    /// `UNKNOWN` cells as obstacles and nothing else.
    pub fn world_maps(&self, starts: &[Vec2], connectivity: Neighbourhood) -> Result<WorldMaps> {
        if starts.is_empty() {
            return Err(Error::param("starts", "needs at least one robot"));
        }
        let reached = self.reachable_free(starts, connectivity)?;
        let truth: Vec<u8> = reached
            .iter()
            .map(|&r| if r { state::FREE } else { state::OBSTACLE })
            .collect();
        let ground_cells = reached.iter().filter(|&&r| r).count();
        let belief: Vec<u8> = self
            .states
            .iter()
            .map(|&s| {
                if s == state::UNKNOWN {
                    state::OBSTACLE
                } else {
                    state::UNKNOWN
                }
            })
            .collect();
        Ok(WorldMaps {
            truth: Truth::Map(GridMap::from_states(self.spec, truth)?),
            belief: GridMap::from_states(self.spec, belief)?,
            ground_cells,
        })
    }

    /// The map with cells `factor` times larger (same origin): a coarse cell is `OBSTACLE`
    /// when any of its fine cells is, `FREE` when all of them are, and `UNKNOWN` otherwise.
    /// Where the grid's size is not a multiple of `factor`, the coarse cells of the last
    /// column and row reach past the map, and the fine cells missing there count as unknown.
    pub fn downsample(&self, factor: usize) -> Result<Self> {
        if factor == 0 {
            return Err(Error::param("factor", "must be at least 1"));
        }
        let s = &self.spec;
        let (nx, ny) = (s.nx.div_ceil(factor), s.ny.div_ceil(factor));
        let spec = GridSpec::new(s.origin, s.resolution * factor as f64, nx, ny)?;
        let mut obstacle = vec![false; nx * ny];
        let mut free = vec![0usize; nx * ny];
        for iy in 0..s.ny {
            let row = (iy / factor) * nx;
            for ix in 0..s.nx {
                let k = row + ix / factor;
                match self.states[iy * s.nx + ix] {
                    state::OBSTACLE => obstacle[k] = true,
                    state::FREE => free[k] += 1,
                    _ => {}
                }
            }
        }
        let full = factor * factor;
        let states = obstacle
            .iter()
            .zip(&free)
            .map(|(&o, &f)| {
                if o {
                    state::OBSTACLE
                } else if f == full {
                    state::FREE
                } else {
                    state::UNKNOWN
                }
            })
            .collect();
        Ok(OccupancyMap { spec, states })
    }

    /// The built-in map `name` (one of [`MAPS`]).
    pub fn builtin(name: &str) -> Result<Self> {
        builtin::load(name)
    }

    /// A 64-bit FNV-1a checksum of the shape and the states (not of origin or resolution):
    /// pins a generator's output in tests, and tells two maps apart at a glance.
    pub fn checksum(&self) -> u64 {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        let mut eat = |b: u8| {
            h ^= b as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        };
        for b in (self.spec.nx as u64)
            .to_le_bytes()
            .into_iter()
            .chain((self.spec.ny as u64).to_le_bytes())
        {
            eat(b);
        }
        for &s in &self.states {
            eat(s);
        }
        h
    }
}
