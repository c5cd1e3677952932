//! A robot stack's occupancy grid (the ROS `nav_msgs/OccupancyGrid` convention) read into a
//! [`GridMap`] the controller can decide on.
//!
//! Values are -1 (unknown) or an occupancy probability 0..=100: at most the free threshold
//! is `FREE`, at least the occupied threshold is `OBSTACLE`, the values between are
//! `UNKNOWN`. Cells whose centre lies outside the region are `OBSTACLE` whatever their value
//! (the controller's world is the region), so their values are neither read nor checked.

use crate::error::{Error, Result};
use crate::geometry::ConvexRegion;
use crate::grid::{state, GridMap, GridSpec};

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
        }
    )*};
}
occupancy_value!(i8, i16, i32, i64, u8, u16, u32, u64);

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
    pub fn from_occupancy_rows<'a, T: OccupancyValue + 'a>(
        spec: GridSpec,
        region: &ConvexRegion,
        row: impl Fn(usize) -> &'a [T],
        thresholds: OccupancyThresholds,
    ) -> Result<GridMap> {
        let mut states = vec![state::OBSTACLE; spec.len()];
        for (iy, out) in states.chunks_exact_mut(spec.nx).enumerate() {
            let values = row(iy);
            if values.len() != spec.nx {
                return Err(Error::param(
                    "occupancy",
                    format!("row {iy} has {} values, expected {}", values.len(), spec.nx),
                ));
            }
            read_row(&spec, region, iy, values, &thresholds, out)?;
        }
        GridMap::from_states(spec, states)
    }
}

/// Reads row `iy` into `out` (all `OBSTACLE` on entry): the region's sure run without an
/// inside test, the few candidates near its ends with one.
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
    let tested = |range: std::ops::Range<usize>, out: &mut [u8]| -> Result<()> {
        for ix in range {
            if region.contains(spec.centre_of(ix, iy)) {
                out[ix] = thresholds.state_of(values[ix]).ok_or_else(|| bad(ix))?;
            }
        }
        Ok(())
    };
    tested(row.candidates.start..row.inside.start, out)?;
    let sure = row.inside.clone();
    for (ix, (s, &v)) in out[sure.clone()].iter_mut().zip(&values[sure]).enumerate() {
        *s = thresholds
            .state_of(v)
            .ok_or_else(|| bad(row.inside.start + ix))?;
    }
    tested(row.inside.end..row.candidates.end, out)
}
