//! Who owns which part of the map: the [`Partition`] interface, and its convex Euclidean
//! implementation (Voronoi cells of a convex region, `docs/algorithm.md` section 4).
//!
//! A partition answers the three questions the planners and the motion law ask of the
//! robots' cells, so that another kind of cell (geodesic cells on a grid with walls) can
//! replace the convex one without touching them:
//!
//! - ownership: which robot owns a grid cell ([`Partition::assign`]);
//! - the motion cut: how far a robot may move along a step and stay in its motion region
//!   ([`Partition::step_fraction`]);
//! - the centroid of a robot's part of the map, weighted by the density
//!   ([`Partition::centroid`]), the target of centroidal (Lloyd) coverage.
//!
//! [`ConvexPartition`] is exact: its cells are the clipped Voronoi polygons of
//! [`voronoi_cells`] (module `voronoi`), and ownership is the brute-force nearest robot
//! (ties to the smaller position), found through the bucket index [`RobotIndex`].

mod convex;
mod geodesic;
mod horizon;
mod voronoi;
mod wavefront;

pub use convex::ConvexPartition;
pub use geodesic::{GeodesicOptions, GeodesicPartition};
pub use voronoi::{voronoi_cells, voronoi_cells_indexed, Cell, RobotIndex, PARALLEL_MIN_ROBOTS};

use crate::density::Density;
use crate::error::{Error, Result};
use crate::frontier::FrontierCache;
use crate::geometry::ConvexRegion;
use crate::geometry::Vec2;
use crate::grid::{GridMap, GridSpec};

/// Checks robot positions for a convex partition: at least one, finite, inside `region`,
/// distinct (errors name `positions` and the robots).
pub fn validate_positions(region: &ConvexRegion, positions: &[Vec2]) -> Result<()> {
    if positions.is_empty() {
        return Err(Error::param("positions", "needs at least one robot"));
    }
    for (i, p) in positions.iter().enumerate() {
        if !(p.x.is_finite() && p.y.is_finite()) {
            return Err(Error::param(
                "positions",
                format!("robot {i} is at ({}, {}): not finite", p.x, p.y),
            ));
        }
        if !region.contains(*p) {
            return Err(Error::param(
                "positions",
                format!("robot {i} at ({}, {}) is outside the region", p.x, p.y),
            ));
        }
    }
    let (lo, _) = region.bounding_box();
    let least = least_separation(region);
    if let Some((a, b, d)) = closest_within(positions, lo, least) {
        let (pa, pb) = (positions[a], positions[b]);
        return Err(Error::param(
            "positions",
            if d == 0.0 {
                format!(
                    "robots {a} and {b} are both at ({}, {}): positions must be distinct",
                    pa.x, pa.y
                )
            } else {
                format!(
                    "robots {a} at ({}, {}) and {b} at ({}, {}) are {d:.3e} m apart: robots must \
                     be at least {least:.3e} m apart ({MIN_SEPARATION:e} of the region's size), \
                     closer than that their cells lose their shape to rounding",
                    pa.x, pa.y, pb.x, pb.y
                )
            },
        ));
    }
    Ok(())
}

/// The least distance between two robots, relative to the size (bounding-box diagonal) of
/// the region: closer robots get cells that rounding empties or misassigns.
pub const MIN_SEPARATION: f64 = 1e-6;

/// How far a robot keeps off the bisector with another robot it can reach: its radius, and
/// for robots out of their cells at least half the partition's least separation
/// ([`MIN_SEPARATION`] of `region`'s size), so that two robots never come closer than
/// `max(2 radius, least)` ([`contact_distance`]).
pub fn robot_gap(region: &ConvexRegion, limits: &MotionLimits) -> f64 {
    if limits.stay_in_cell {
        limits.robot_radius
    } else {
        limits.robot_radius.max(0.5 * least_separation(region))
    }
}

/// The least distance the partition needs between two robots of `region`:
/// [`MIN_SEPARATION`] of its bounding-box diagonal.
pub fn least_separation(region: &ConvexRegion) -> f64 {
    let (lo, hi) = region.bounding_box();
    MIN_SEPARATION * (hi - lo).norm()
}

/// Below this distance two robots touch: `2 radius`, and never less than the partition's
/// least separation ([`least_separation`]), so point robots touch when (nearly) coinciding.
pub fn contact_distance(region: &ConvexRegion, radius: f64) -> f64 {
    (2.0 * radius).max(least_separation(region))
}

/// Two robots closer than `least` (the lower indices first; `least` 0: only equal
/// positions), with their distance: a bucket grid of side `least`, so linear in the robots
/// whatever their layout.
fn closest_within(positions: &[Vec2], lo: Vec2, least: f64) -> Option<(usize, usize, f64)> {
    use std::collections::HashMap;
    let side = if least > 0.0 {
        least
    } else {
        f64::MIN_POSITIVE
    };
    let key = |p: Vec2| {
        (
            ((p.x - lo.x) / side).floor() as i64,
            ((p.y - lo.y) / side).floor() as i64,
        )
    };
    let mut buckets: HashMap<(i64, i64), Vec<usize>> = HashMap::with_capacity(positions.len());
    let mut found: Option<(usize, usize, f64)> = None;
    for (j, &p) in positions.iter().enumerate() {
        let (kx, ky) = key(p);
        for dx in -1..=1 {
            for dy in -1..=1 {
                let Some(list) = buckets.get(&(kx.saturating_add(dx), ky.saturating_add(dy)))
                else {
                    continue;
                };
                for &i in list {
                    let d = (positions[i] - p).norm();
                    if (d < least || d == 0.0) && found.is_none_or(|f| (i, j) < (f.0, f.1)) {
                        found = Some((i, j, d));
                    }
                }
            }
        }
        buckets.entry((kx, ky)).or_default().push(j);
    }
    found
}

/// How a robot may move within its cell: the parameters of the motion cut.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotionLimits {
    /// Keep each robot inside its own cell (the paper's collision freedom). Without it,
    /// robots with a radius still keep off each other (each step stays on the robot's side
    /// of the bisectors, shrunk by the radius, of the robots it can reach); point robots
    /// then pass through each other.
    pub stay_in_cell: bool,
    /// Robot radius, metres: the motion region is shrunk by it (0: point robots).
    pub robot_radius: f64,
}

/// The robots' cells of the map, rebuilt for each iteration's positions.
///
/// Implementations are deterministic: the same belief and positions give the same answers,
/// whatever the number of threads.
pub trait Partition: Send + Sync {
    /// Rebuilds the cells for robots at `positions` (finite and distinct) on the map
    /// `belief`.
    fn update(&mut self, belief: &GridMap, positions: &[Vec2]);

    /// The positions of the last [`Partition::update`].
    fn positions(&self) -> &[Vec2];

    /// The owner of each of `cells` (linear indices of `spec`, cells of the map: not
    /// obstacles, which for the convex partition means centres inside the region). `hints`, aligned with
    /// `cells`, hold a likely owner of each (last iteration's, `u32::MAX` for none): a
    /// hint only saves work, it never changes the answer.
    fn assign(&self, spec: &GridSpec, cells: &[u32], hints: Option<&[FrontierCache]>) -> Vec<u32>;

    /// The target of centroidal coverage for robot `i`: the `density`-weighted centroid of
    /// the cells of `belief` that are not obstacles and that robot `i` owns; where it owns
    /// none, the centroid of its cell's shape, and its own position at worst.
    fn centroid(&self, i: usize, belief: &GridMap, density: &Density) -> Vec2;

    /// The largest `t` in [0, 1] such that `p_i + t step` stays in robot `i`'s motion
    /// region (`docs/algorithm.md` section 8).
    fn step_fraction(&self, i: usize, step: Vec2, limits: &MotionLimits) -> f64;

    /// The move robot `i` makes for `step` (metres): by default the step cut at its motion
    /// region, `step_fraction(i, step, limits) * step`; a partition with walls may slide
    /// the rest of a step along the wall that cut it (`docs/algorithm.md` section 13).
    fn step(&self, i: usize, step: Vec2, limits: &MotionLimits) -> Vec2 {
        self.step_fraction(i, step, limits) * step
    }

    /// The cells as convex polygons, one per robot, where the partition is made of them.
    fn polygons(&self) -> Option<&[Cell]> {
        None
    }

    /// Whether a planner may take the straight line from a robot to a cell as the path to
    /// it (distance and direction both Euclidean). A partition with walls answers `false`
    /// and gives the path through [`Partition::apparent_point`].
    fn is_euclidean(&self) -> bool {
        true
    }

    /// The point at the path's length from robot `i`, in the direction of the path's first
    /// segment, toward the cell centre `q`: `q` itself where the straight line is the path.
    /// A non-finite point where no path reaches `q` (the planner then leaves the cell out).
    fn apparent_point(&self, _i: usize, q: Vec2) -> Vec2 {
        q
    }

    /// The point robot `i` drives toward on its way to `target` (a target action): the
    /// first vertex of its shortest path there. The straight line by default, so the
    /// target itself; a partition with walls answers the first corner of the path around
    /// them.
    fn waypoint(&self, _i: usize, target: Vec2) -> Vec2 {
        target
    }

    /// The path of each of `cells` (linear indices of `spec`) from its owner `owners[k]`
    /// (as [`Partition::assign`] gave them): its length, metres, and its first vertex after
    /// the robot (the cell's centre where the straight line is the path); `None` where no
    /// path reaches the cell. By default the straight line from the owner.
    fn paths(&self, spec: &GridSpec, cells: &[u32], owners: &[u32]) -> Vec<Option<(f64, Vec2)>> {
        let positions = self.positions();
        cells
            .iter()
            .zip(owners)
            .map(|(&c, &o)| {
                let q = spec.centre(c as usize);
                positions.get(o as usize).map(|&p| ((q - p).norm(), q))
            })
            .collect()
    }
}
