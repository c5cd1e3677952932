//! A robot stack's occupancy grid (the ROS `nav_msgs/OccupancyGrid` convention) read into a
//! [`GridMap`] the controller can decide on.
//!
//! Values are -1 (unknown) or an occupancy probability 0..=100: at most the free threshold
//! is `FREE`, at least the occupied threshold is `OBSTACLE`, the values between are
//! `UNKNOWN`. Cells whose centre lies outside the region are `OBSTACLE` whatever their value
//! (the controller's world is the region), so their values are neither read nor checked.

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::frontier::{frontier_cells, Frontier, PARALLEL_MIN_CELLS};
use crate::geometry::ConvexRegion;
use crate::grid::{state, GridMap, GridSpec, Neighbourhood};

/// Where occupancy probabilities turn free and occupied (values 0..=100).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct OccupancyThresholds {
    free: u8,
    occupied: u8,
    /// The state of each value -1..=100, at index `value + 1`.
    table: [u8; 102],
}

impl OccupancyThresholds {
    /// Values `<= free` are free, values `>= occupied` occupied; `0 <= free < occupied <= 100`.
    pub fn new(free: i64, occupied: i64) -> Result<Self> {
        if !(0..=100).contains(&free) {
            return Err(Error::param(
                "free_threshold",
                format!("must be in 0..=100, got {free}"),
            ));
        }
        if !(free < occupied && occupied <= 100) {
            return Err(Error::param(
                "occupied_threshold",
                format!(
                    "must be in free_threshold+1..=100 ({}..=100), got {occupied}",
                    free + 1
                ),
            ));
        }
        Ok(OccupancyThresholds::build(free as u8, occupied as u8))
    }

    /// The thresholds with their table (`free < occupied <= 100`, checked by the caller).
    fn build(free: u8, occupied: u8) -> Self {
        let mut table = [state::UNKNOWN; 102];
        for (v, s) in (0u8..=100).zip(&mut table[1..]) {
            if v <= free {
                *s = state::FREE;
            } else if v >= occupied {
                *s = state::OBSTACLE;
            }
        }
        OccupancyThresholds {
            free,
            occupied,
            table,
        }
    }

    /// The largest free value.
    pub fn free(&self) -> u8 {
        self.free
    }

    /// The smallest occupied value.
    pub fn occupied(&self) -> u8 {
        self.occupied
    }

    /// The cell state of an occupancy value (`None` for a value that is not -1 or 0..=100).
    #[inline]
    pub fn state_of(&self, value: impl OccupancyValue) -> Option<u8> {
        value.table_index().map(|i| self.table[i])
    }
}

impl Default for OccupancyThresholds {
    /// 25 and 65, the thresholds of ROS `map_server` (0.25 and 0.65) in percent.
    fn default() -> Self {
        OccupancyThresholds::build(25, 65)
    }
}

mod sealed {
    pub trait Sealed {}
}

/// An integer type occupancy values come in: `i8` (the ROS type), `i16`, `i32`, `i64`,
/// `u8`, `u16`, `u32`, `u64`.
pub trait OccupancyValue: Copy + Send + Sync + std::fmt::Display + sealed::Sealed {
    /// `value + 1` for a value in -1..=100, else `None`.
    fn table_index(self) -> Option<usize>;

    /// The value clamped to -2..=101 (so -2 and 101 stand for every value out of range),
    /// as an `i16`: branch-free, for the vectorised conversion of a row.
    fn saturate(self) -> i16;

    /// The states of `values` into `out` (the same length) for the thresholds `free` and
    /// `occupied`; false if a value is not -1 or 0..=100 (then `out` holds garbage).
    /// Branch-free, so that it vectorises: `FREE` (1) for `0..=free`, `OBSTACLE` (2) for
    /// `occupied..=100`, `UNKNOWN` (0) otherwise.
    #[inline]
    fn classify_run(values: &[Self], out: &mut [u8], free: u8, occupied: u8) -> bool {
        let (free, occupied) = (i16::from(free), i16::from(occupied));
        let mut bad = 0u8;
        for (s, &v) in out.iter_mut().zip(values) {
            let v = v.saturate();
            let is_free = u8::from(v >= 0) & u8::from(v <= free);
            let is_occupied = u8::from(v >= occupied) & u8::from(v <= 100);
            bad |= u8::from(v < -1) | u8::from(v > 100);
            *s = is_free | (is_occupied << 1);
        }
        bad == 0
    }
}

macro_rules! occupancy_value {
    ($($t:ty),*) => {$(
        impl sealed::Sealed for $t {}
        impl OccupancyValue for $t {
            #[inline]
            fn table_index(self) -> Option<usize> {
                match i64::try_from(self) {
                    Ok(v @ -1..=100) => Some((v + 1) as usize),
                    _ => None,
                }
            }

            #[inline]
            #[allow(unused_comparisons, clippy::cast_possible_wrap)]
            fn saturate(self) -> i16 {
                // `as` after the clamp is exact: -2..=101 fits every type (unsigned types
                // have no value below 0, so their lower clamp never applies).
                let low = if <$t>::MIN < 0 { -2i16 as $t } else { 0 };
                (if self > 101 { 101 } else if self < low { low } else { self }) as i16
            }
        }
    )*};
}
occupancy_value!(i16, i32, i64, u8, u16, u32, u64);

impl sealed::Sealed for i8 {}
impl OccupancyValue for i8 {
    #[inline]
    fn table_index(self) -> Option<usize> {
        (-1..=100)
            .contains(&self)
            .then(|| (self as i64 + 1) as usize)
    }

    #[inline]
    fn saturate(self) -> i16 {
        i16::from(self).clamp(-2, 101)
    }

    /// The ROS type: compared as bytes, 16 or more to a vector instruction (thresholds
    /// are at most 100, so they fit an `i8`).
    #[inline]
    fn classify_run(values: &[i8], out: &mut [u8], free: u8, occupied: u8) -> bool {
        let (free, occupied) = (free as i8, occupied as i8);
        let mut bad = 0u8;
        for (s, &v) in out.iter_mut().zip(values) {
            let is_free = u8::from(v >= 0) & u8::from(v <= free);
            let is_occupied = u8::from(v >= occupied) & u8::from(v <= 100);
            bad |= u8::from(v < -1) | u8::from(v > 100);
            *s = is_free | (is_occupied << 1);
        }
        bad == 0
    }
}

impl GridMap {
    /// The map of an occupancy grid of shape `spec` given row-major in `values` (row 0 at
    /// `spec.origin`, the layout of `nav_msgs/OccupancyGrid::data`); see the module docs for
    /// the states. A value outside -1 and 0..=100 in a cell of the region is an error naming
    /// `occupancy` with its row and column.
    ///
    /// ```
    /// use discoverage::frontier::Frontier;
    /// use discoverage::occupancy::OccupancyThresholds;
    /// use discoverage::{ConvexRegion, Controller, Density, GridMap, GridSpec, Neighbourhood};
    /// use discoverage::Vec2;
    ///
    /// let region = ConvexRegion::new(&[[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0]])?;
    /// let spec = GridSpec::new(Vec2::new(0.0, 0.0), 0.4, 10, 10)?;
    /// let mut values = vec![-1i8; 100];
    /// values[..30].fill(0); // the three lowest rows are seen and free
    /// let thresholds = OccupancyThresholds::default(); // 25 and 65
    /// let mut map = GridMap::from_occupancy(spec, &region, &values, thresholds)?;
    /// let frontier = Frontier::scan(&mut map, Neighbourhood::Eight);
    /// assert_eq!(frontier.cells().len(), 10); // the fourth row
    /// let controller = Controller::new(region, Density::Uniform, Default::default())?;
    /// let decision = controller.decide(&map, frontier.cells(), &[Vec2::new(2.0, 0.5)], &[0.0])?;
    /// assert!(decision.headings[0] > 0.0); // up, toward the frontier
    /// # Ok::<(), discoverage::Error>(())
    /// ```
    pub fn from_occupancy<T: OccupancyValue>(
        spec: GridSpec,
        region: &ConvexRegion,
        values: &[T],
        thresholds: OccupancyThresholds,
    ) -> Result<GridMap> {
        if values.len() != spec.len() {
            return Err(Error::param(
                "occupancy",
                format!(
                    "has {} values, expected {} x {} = {}",
                    values.len(),
                    spec.ny,
                    spec.nx,
                    spec.len()
                ),
            ));
        }
        let nx = spec.nx;
        GridMap::from_occupancy_rows(
            spec,
            region,
            |iy| &values[iy * nx..(iy + 1) * nx],
            thresholds,
        )
    }

    /// [`GridMap::from_occupancy`] for values in any row layout: `row(iy)` is row `iy`,
    /// `spec.nx` values (a row of a strided array, say: rows need not be adjacent).
    ///
    /// Large grids are read in bands of rows on all threads; the map, and the error for a
    /// grid with bad values (the first in row-major order), do not depend on their number.
    pub fn from_occupancy_rows<'a, T: OccupancyValue + 'a>(
        spec: GridSpec,
        region: &ConvexRegion,
        row: impl Fn(usize) -> &'a [T] + Sync,
        thresholds: OccupancyThresholds,
    ) -> Result<GridMap> {
        let states = read_states(&spec, region, &row, &thresholds)?;
        Ok(GridMap::from_valid_states(spec, states))
    }
}

/// [`GridMap::from_occupancy_rows`] and [`Frontier::scan`] of the map in one call: the map
/// with its frontier cells marked `FRONTIER`, and the frontier (the same as the two calls
/// give, in two passes over the grid that are each vectorised and, on large grids,
/// parallel over bands of rows).
pub fn read_with_frontier<'a, T: OccupancyValue + 'a>(
    spec: GridSpec,
    region: &ConvexRegion,
    row: impl Fn(usize) -> &'a [T] + Sync,
    thresholds: OccupancyThresholds,
    neighbourhood: Neighbourhood,
) -> Result<(GridMap, Frontier)> {
    let states = read_states(&spec, region, &row, &thresholds)?;
    let cells = frontier_cells(&states, spec.nx, spec.ny, neighbourhood);
    let mut map = GridMap::from_valid_states(spec, states);
    let marked = map.states_mut();
    for &c in &cells {
        marked[c as usize] = state::FRONTIER;
    }
    Ok((map, Frontier::from_cells(neighbourhood, cells)))
}

/// The states of the occupancy grid whose rows `row` gives (module docs), in bands of rows
/// on all threads for a large grid.
fn read_states<'a, T: OccupancyValue + 'a>(
    spec: &GridSpec,
    region: &ConvexRegion,
    row: &(impl Fn(usize) -> &'a [T] + Sync),
    thresholds: &OccupancyThresholds,
) -> Result<Vec<u8>> {
    let nx = spec.nx;
    // Zeroed memory comes untouched from the allocator; every row writes all its cells.
    let mut states = vec![0u8; spec.len()];
    if nx == 0 {
        return Ok(states);
    }
    let band_rows = crate::frontier::band_rows(nx);
    let read_band = |(band, out): (usize, &mut [u8])| -> Result<()> {
        for (k, out) in out.chunks_exact_mut(nx).enumerate() {
            let iy = band * band_rows + k;
            let values = row(iy);
            if values.len() != nx {
                return Err(Error::param(
                    "occupancy",
                    format!("row {iy} has {} values, expected {nx}", values.len()),
                ));
            }
            read_row(spec, region, iy, values, thresholds, out)?;
        }
        Ok(())
    };
    if states.len() < PARALLEL_MIN_CELLS {
        read_band((0, &mut states[..]))?;
    } else {
        let results: Vec<Result<()>> = states
            .par_chunks_mut(band_rows * nx)
            .enumerate()
            .map(read_band)
            .collect();
        // The first band's error is the first in row-major order.
        results.into_iter().collect::<Result<Vec<()>>>()?;
    }
    Ok(states)
}

/// Reads row `iy` into `out` (every cell written): the region's sure run without an inside
/// test and branch-free (vectorised), the few candidates near its ends with one, the rest
/// `OBSTACLE`. The error names the first bad value of the row's cells in the region.
fn read_row<T: OccupancyValue>(
    spec: &GridSpec,
    region: &ConvexRegion,
    iy: usize,
    values: &[T],
    thresholds: &OccupancyThresholds,
    out: &mut [u8],
) -> Result<()> {
    let bad = |ix: usize| {
        Error::param(
            "occupancy",
            format!(
                "value {} at row {iy}, column {ix}: values must be -1 or 0..=100",
                values[ix]
            ),
        )
    };
    let row = spec.region_row(region, iy);
    out[..row.candidates.start].fill(state::OBSTACLE);
    out[row.candidates.end..].fill(state::OBSTACLE);
    let tested = |range: std::ops::Range<usize>, out: &mut [u8]| -> Result<()> {
        for ix in range {
            out[ix] = if region.contains(spec.centre_of(ix, iy)) {
                thresholds.state_of(values[ix]).ok_or_else(|| bad(ix))?
            } else {
                state::OBSTACLE
            };
        }
        Ok(())
    };
    tested(row.candidates.start..row.inside.start, out)?;
    let sure = row.inside.clone();
    if !classify(&values[sure.clone()], &mut out[sure.clone()], thresholds) {
        let first = values[sure.clone()]
            .iter()
            .position(|&v| thresholds.state_of(v).is_none())
            .unwrap_or(0);
        return Err(bad(sure.start + first));
    }
    tested(row.inside.end..row.candidates.end, out)
}

/// [`OccupancyValue::classify_run`] with the thresholds.
#[inline]
fn classify<T: OccupancyValue>(
    values: &[T],
    out: &mut [u8],
    thresholds: &OccupancyThresholds,
) -> bool {
    const _: () = assert!(state::UNKNOWN == 0 && state::FREE == 1 && state::OBSTACLE == 2);
    T::classify_run(values, out, thresholds.free, thresholds.occupied)
}
