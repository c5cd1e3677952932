//! Paths from one robot: the length and first waypoint of its shortest path to any cell,
//! whoever owns the cell (a target planner's goal may lie in another robot's cell).
//!
//! Where the view's partition says straight lines are paths ([`Partition::is_euclidean`]:
//! the convex partition, a region without walls) a path is the straight line to the cell
//! centre. Otherwise a [`GeodesicPartition`] of the same kind as the simulation's labels the
//! belief from that one robot ([`GeodesicPartition::label_from`], label-setting): every
//! cell's any-angle path around the known walls (`docs/algorithm.md` section 11) is then
//! that robot's, and its first vertex is the waypoint the robot drives toward (section 13).
//! The path to a single cell ([`RobotPaths::to_cell`]) is the same answer from a search
//! stopped at that cell ([`GeodesicPartition::path_from`]).
//!
//! [`Partition::is_euclidean`]: crate::partition::Partition::is_euclidean

use crate::error::Result;
use crate::geometry::{ConvexRegion, Vec2};
use crate::partition::{GeodesicOptions, GeodesicPartition};
use crate::planner::View;
use crate::scenario::{PathSpace, Scenario};

/// Paths from single robots, on the belief of a [`View`].
#[derive(Clone, Debug)]
pub struct RobotPaths {
    template: GeodesicPartition,
}

impl Default for RobotPaths {
    /// Paths on a map of its own (every obstacle cell a wall), freespace assumption.
    fn default() -> Self {
        RobotPaths::new(GeodesicPartition::new(GeodesicOptions::default()))
    }
}

/// A robot's scratch labelling, reused from one call to the next.
pub type Scratch = Option<GeodesicPartition>;

impl RobotPaths {
    /// Paths computed with partitions like `template` (its region and options).
    pub fn new(template: GeodesicPartition) -> RobotPaths {
        RobotPaths { template }
    }

    /// Paths as the scenario's own geodesic cells would give them: its region (or its map's
    /// rectangle), its path space (`paths`) and the robot radius as the corner clearance.
    pub fn for_scenario(scenario: &Scenario) -> Result<RobotPaths> {
        let options = GeodesicOptions {
            known_only: scenario.paths == PathSpace::KnownFree,
            clearance: scenario.controller.robot_radius,
        };
        let template = match &scenario.map {
            Some(m) if !m.in_region() => GeodesicPartition::new(options),
            _ => GeodesicPartition::in_region(ConvexRegion::new(&scenario.region)?, options),
        };
        Ok(RobotPaths::new(template))
    }

    /// Robot `i`'s shortest path to the centre of each of `cells` (linear indices of the
    /// belief): its length, metres, and its first vertex after the robot (the centre where
    /// the straight line is the path); `None` where no path reaches. `scratch` holds the
    /// labelling between calls (start with `None`; one per thread).
    pub fn from_robot(
        &self,
        scratch: &mut Scratch,
        view: &View<'_>,
        i: usize,
        cells: &[u32],
    ) -> Vec<Option<(f64, Vec2)>> {
        let spec = view.belief.spec();
        let p = view.positions[i];
        if view.partition.is_euclidean() {
            return cells
                .iter()
                .map(|&c| {
                    let q = spec.centre(c as usize);
                    Some(((q - p).norm(), q))
                })
                .collect();
        }
        let g = scratch.get_or_insert_with(|| self.template.clone());
        g.label_from(view.belief, p);
        cells
            .iter()
            .map(|&c| {
                let c = c as usize;
                Some((g.path_length(c)?, g.first_waypoint(c)?))
            })
            .collect()
    }

    /// Robot `i`'s shortest paths to those of `cells` (increasing linear indices) whose
    /// centre lies within `extra` metres plus the shortest path found to one of them: what
    /// [`RobotPaths::from_robot`] gives them, to the bit, and `None` for the others (from
    /// [`GeodesicPartition::paths_near`]; every cell where `extra` is infinite).
    pub fn near(
        &self,
        scratch: &mut Scratch,
        view: &View<'_>,
        i: usize,
        cells: &[u32],
        extra: f64,
    ) -> Vec<Option<(f64, Vec2)>> {
        if view.partition.is_euclidean() || !extra.is_finite() {
            return self.from_robot(scratch, view, i, cells);
        }
        let g = scratch.get_or_insert_with(|| self.template.clone());
        g.paths_near(view.belief, view.positions[i], cells, extra).0
    }

    /// Robot `i`'s shortest path to the centre of `cell` (a linear index of the belief):
    /// what [`RobotPaths::from_robot`] gives that cell, to the bit, from a search that
    /// stops once the cell's path is final (a planner keeping its goal needs no other).
    pub fn to_cell(
        &self,
        scratch: &mut Scratch,
        view: &View<'_>,
        i: usize,
        cell: u32,
    ) -> Option<(f64, Vec2)> {
        let spec = view.belief.spec();
        let p = view.positions[i];
        if view.partition.is_euclidean() {
            let q = spec.centre(cell as usize);
            return Some(((q - p).norm(), q));
        }
        let g = scratch.get_or_insert_with(|| self.template.clone());
        g.path_from(view.belief, p, cell as usize)
    }
}
