//! `nearest-frontier`: each robot on its own, as explore_lite (Hörner 2016, the ROS
//! `explore_lite` package) does it: the frontier cells grouped into connected frontiers,
//! each frontier's cost `potential_scale * distance - gain_scale * size` (both in metres),
//! the cheapest frontier the goal, kept until it is reached or gone, blacklisted when it
//! cannot be reached. `docs/planners.md` has the rule, the defaults and what differs.

use rayon::prelude::*;

use super::frontiers::{frontier_groups, FrontierGroup};
use super::non_negative;
use super::paths::{RobotPaths, Scratch};
use crate::error::{Error, Result};
use crate::geometry::Vec2;
use crate::planner::{Action, Planner, View};

/// explore_lite's goal blacklist tolerance: a goal within this many cells (along each
/// axis) of a blacklisted one is blacklisted too (`Explore::goalOnBlacklist`).
pub const BLACKLIST_CELLS: f64 = 5.0;

/// The parameters (`planner_params.nearest-frontier`).
#[derive(Clone, Debug, PartialEq)]
pub struct NearestFrontierParams {
    /// Weight of the path distance to the frontier, per metre (explore_lite's
    /// `potential_scale`, default 3.0).
    pub potential_scale: f64,
    /// Weight of the frontier's size, per metre (explore_lite's `gain_scale`, default 1.0).
    pub gain_scale: f64,
    /// Frontiers smaller than this, metres (cells times the cell side), are ignored
    /// (explore_lite's `min_frontier_size`, default 0.75).
    pub min_frontier_size: f64,
    /// A goal whose path has not become shorter for this many iterations is blacklisted
    /// (explore_lite's `progress_timeout`, 30 s, counted as 30 iterations).
    pub progress_iterations: u64,
}

impl Default for NearestFrontierParams {
    fn default() -> Self {
        NearestFrontierParams {
            potential_scale: 3.0,
            gain_scale: 1.0,
            min_frontier_size: 0.75,
            progress_iterations: 30,
        }
    }
}

impl NearestFrontierParams {
    /// Checks every parameter's domain (errors name `planner_params.nearest-frontier.…`).
    pub fn validate(&self) -> Result<()> {
        let key = |k: &str| format!("planner_params.nearest-frontier.{k}");
        non_negative(&key("potential_scale"), self.potential_scale)?;
        non_negative(&key("gain_scale"), self.gain_scale)?;
        non_negative(&key("min_frontier_size"), self.min_frontier_size)?;
        if self.progress_iterations == 0 {
            return Err(Error::param(
                key("progress_iterations"),
                "must be at least 1",
            ));
        }
        Ok(())
    }
}

/// What one robot keeps between iterations.
#[derive(Clone, Debug, Default, PartialEq)]
struct RobotGoal {
    /// The goal cell (a linear index of the belief), while it is a frontier cell.
    goal: Option<u32>,
    /// The shortest path length to the goal seen so far, metres.
    best: f64,
    /// Iterations since the path to the goal last became shorter.
    stale: u64,
    /// Goals given up (unreachable, no progress, reached but not explored), metres.
    blacklist: Vec<Vec2>,
}

/// The explore_lite planner: see the module documentation.
#[derive(Clone, Debug)]
pub struct NearestFrontier {
    params: NearestFrontierParams,
    paths: RobotPaths,
    robots: Vec<RobotGoal>,
    /// Scratch of the frontier grouping (a position per grid cell).
    lookup: Vec<u32>,
}

impl NearestFrontier {
    /// The planner with `params` (validated), its paths computed by `paths`.
    pub fn new(params: NearestFrontierParams, paths: RobotPaths) -> Result<NearestFrontier> {
        params.validate()?;
        Ok(NearestFrontier {
            params,
            paths,
            robots: Vec::new(),
            lookup: Vec::new(),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &NearestFrontierParams {
        &self.params
    }

    /// Robot `i`'s goal cell (a linear index of the belief), if it has one.
    pub fn goal(&self, i: usize) -> Option<u32> {
        self.robots.get(i).and_then(|r| r.goal)
    }

    /// Robot `i`'s blacklisted goals, metres.
    pub fn blacklist(&self, i: usize) -> &[Vec2] {
        self.robots.get(i).map_or(&[], |r| &r.blacklist)
    }
}

impl Planner for NearestFrontier {
    fn plan(&mut self, view: &View<'_>, actions: &mut Vec<Action>) -> Result<()> {
        let n = view.positions.len();
        if self.robots.len() != n {
            self.robots = vec![RobotGoal::default(); n];
        }
        let spec = view.belief.spec();
        let groups: Vec<(FrontierGroup, Bounds)> =
            frontier_groups(spec, view.frontier, &mut self.lookup)
                .into_iter()
                .filter(|g| g.size(spec) >= self.params.min_frontier_size)
                .map(|g| {
                    let b = Bounds::of(spec, view.frontier, &g);
                    (g, b)
                })
                .collect();
        let params = &self.params;
        let paths = &self.paths;
        let groups = &groups;
        let decide = |scratch: &mut Scratch, (i, robot): (usize, &mut RobotGoal)| {
            decide_one(params, paths, groups, view, scratch, i, robot)
        };
        actions.clear();
        if super::in_parallel(view) {
            self.robots
                .par_iter_mut()
                .enumerate()
                .map_init(|| None, decide)
                .collect_into_vec(actions);
        } else {
            let mut scratch = None;
            actions.extend(
                self.robots
                    .iter_mut()
                    .enumerate()
                    .map(|r| decide(&mut scratch, r)),
            );
        }
        Ok(())
    }

    /// Each robot goes its own way: it is not held in its cell.
    fn keeps_cells(&self) -> bool {
        false
    }
}

/// A frontier's bounding box of cell centres, metres: the distance to it bounds every
/// path to the frontier from below.
#[derive(Clone, Copy, Debug)]
struct Bounds {
    lo: Vec2,
    hi: Vec2,
}

impl Bounds {
    fn of(spec: &crate::grid::GridSpec, frontier: &[u32], group: &FrontierGroup) -> Bounds {
        let mut lo = Vec2::new(f64::INFINITY, f64::INFINITY);
        let mut hi = -lo;
        for &k in &group.cells {
            let q = spec.centre(frontier[k] as usize);
            lo = lo.inf(&q);
            hi = hi.sup(&q);
        }
        Bounds { lo, hi }
    }

    fn distance(&self, p: Vec2) -> f64 {
        let dx = (self.lo.x - p.x).max(p.x - self.hi.x).max(0.0);
        let dy = (self.lo.y - p.y).max(p.y - self.hi.y).max(0.0);
        (dx * dx + dy * dy).sqrt()
    }
}

/// One robot's action, its goal kept or chosen anew.
fn decide_one(
    params: &NearestFrontierParams,
    paths: &RobotPaths,
    groups: &[(FrontierGroup, Bounds)],
    view: &View<'_>,
    scratch: &mut Scratch,
    i: usize,
    robot: &mut RobotGoal,
) -> Action {
    let spec = view.belief.spec();
    let p = view.positions[i];
    let tolerance = BLACKLIST_CELLS * spec.resolution;
    let blacklisted = |blacklist: &[Vec2], q: Vec2| {
        blacklist
            .iter()
            .any(|b| (b.x - q.x).abs() < tolerance && (b.y - q.y).abs() < tolerance)
    };
    let kept = robot
        .goal
        .and_then(|g| view.frontier.binary_search(&g).ok());
    if robot.goal.is_some() && kept.is_none() {
        robot.goal = None; // gone: explored
    }
    if let Some(k) = kept {
        let q = spec.centre(view.frontier[k] as usize);
        // The path to the goal alone: the same answer as from labelling every cell.
        match paths.to_cell(scratch, view, i, view.frontier[k]) {
            None => {
                robot.blacklist.push(q);
                robot.goal = None;
            }
            Some((length, waypoint)) => {
                if length < robot.best {
                    robot.best = length;
                    robot.stale = 0;
                } else {
                    robot.stale += 1;
                }
                if length <= 0.5 * spec.resolution || robot.stale >= params.progress_iterations {
                    // Reached and still unexplored, or no progress: given up.
                    robot.blacklist.push(q);
                    robot.goal = None;
                } else {
                    return Action::Target(waypoint);
                }
            }
        }
    }
    // The path to the k-th frontier cell: the straight line where the partition says so,
    // else from one labelling of the map from this robot.
    let straight = view.partition.is_euclidean();
    let found = if straight {
        Vec::new()
    } else {
        paths.from_robot(scratch, view, i, view.frontier)
    };
    let path = |k: usize| -> Option<(f64, Vec2)> {
        if straight {
            let q = spec.centre(view.frontier[k] as usize);
            Some(((q - p).norm(), q))
        } else {
            found[k]
        }
    };
    // A new goal: the cheapest frontier not blacklisted that a path reaches (ties: the
    // lowest frontier). Frontiers are tried in the order of a lower bound of their cost
    // (the distance to their bounding box), and the search stops once that bound exceeds
    // the best cost found: the same choice as trying every frontier.
    let cost_of = |distance: f64, g: &FrontierGroup| {
        params.potential_scale * distance - params.gain_scale * g.size(spec)
    };
    let mut order: Vec<(f64, usize)> = groups
        .iter()
        .enumerate()
        .map(|(j, (g, b))| (cost_of(b.distance(p), g), j))
        .collect();
    order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let mut best: Option<(f64, usize, u32, f64, Vec2)> = None;
    for &(bound, j) in &order {
        if best.as_ref().is_some_and(|b| bound > b.0) {
            break;
        }
        let group = &groups[j].0;
        let goal_cell = view.frontier[group.goal];
        if blacklisted(&robot.blacklist, spec.centre(goal_cell as usize)) {
            continue;
        }
        let Some(distance) = group
            .cells
            .iter()
            .filter_map(|&k| path(k))
            .map(|(l, _)| l)
            .min_by(f64::total_cmp)
        else {
            continue;
        };
        let cost = cost_of(distance, group);
        if best.as_ref().is_some_and(|b| (b.0, b.1) <= (cost, j)) {
            continue;
        }
        // The goal is the cell nearest the centroid, or where no path reaches that cell,
        // the frontier's cell nearest by path (lowest on ties).
        let (cell, (length, waypoint)) = match path(group.goal) {
            Some(found) => (goal_cell, found),
            None => {
                let (k, found) = group
                    .cells
                    .iter()
                    .filter_map(|&k| path(k).map(|f| (k, f)))
                    .min_by(|a, b| a.1 .0.total_cmp(&b.1 .0))
                    .expect("a frontier with a distance has a path");
                (view.frontier[k], found)
            }
        };
        best = Some((cost, j, cell, length, waypoint));
    }
    match best {
        Some((_, _, cell, length, waypoint)) => {
            robot.goal = Some(cell);
            robot.best = length;
            robot.stale = 0;
            Action::Target(waypoint)
        }
        None => Action::Target(p),
    }
}
