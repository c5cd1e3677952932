//! `voronoi-frontier`: each robot drives to the nearest frontier cell (by path) of its own
//! cell of the partition, and where its cell holds none, to the nearest frontier cell of
//! the whole map: the partition-plus-frontier rule of recent work (e.g. Hu et al., IEEE
//! T-VT 2020, where each robot explores the frontiers of its Voronoi cell).

use rayon::prelude::*;

use super::paths::{RobotPaths, Scratch};
use crate::error::Result;
use crate::geometry::Vec2;
use crate::planner::{Action, Planner, View};

/// The planner: see the module documentation. It keeps nothing between iterations.
#[derive(Clone, Debug, Default)]
pub struct VoronoiFrontier {
    paths: RobotPaths,
}

impl VoronoiFrontier {
    /// The planner, its paths beyond a robot's own cell computed by `paths`.
    pub fn new(paths: RobotPaths) -> VoronoiFrontier {
        VoronoiFrontier { paths }
    }
}

/// The nearest of `found` (aligned with `cells`): shortest path, lowest cell on ties.
fn nearest(found: &[Option<(f64, Vec2)>]) -> Option<(f64, Vec2)> {
    let mut best: Option<(f64, Vec2)> = None;
    for f in found.iter().flatten() {
        if best.is_none_or(|b| f.0 < b.0) {
            best = Some(*f);
        }
    }
    best
}

impl Planner for VoronoiFrontier {
    fn plan(&mut self, view: &View<'_>, actions: &mut Vec<Action>) -> Result<()> {
        let n = view.positions.len();
        let spec = view.belief.spec();
        let (start, owned) = view.frontier_by_robot();
        // The owners' own paths, from the partition (its shortest paths within the cells).
        let cells: Vec<u32> = owned.iter().map(|&k| view.frontier[k as usize]).collect();
        let owners: Vec<u32> = owned.iter().map(|&k| view.owners[k as usize]).collect();
        let own_paths = view.partition.paths(spec, &cells, &owners);
        let paths = &self.paths;
        let decide = |scratch: &mut Scratch, i: usize| -> Action {
            let mine = nearest(&own_paths[start[i]..start[i + 1]])
                .or_else(|| nearest(&paths.from_robot(scratch, view, i, view.frontier)));
            Action::Target(mine.map_or(view.positions[i], |(_, waypoint)| waypoint))
        };
        actions.clear();
        if super::in_parallel(view) {
            (0..n)
                .into_par_iter()
                .map_init(|| None, decide)
                .collect_into_vec(actions);
        } else {
            let mut scratch = None;
            actions.extend((0..n).map(|i| decide(&mut scratch, i)));
        }
        Ok(())
    }
}
