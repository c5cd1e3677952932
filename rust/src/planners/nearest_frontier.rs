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
use crate::grid::state;
use crate::partition::PARALLEL_MIN_ROBOTS;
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
}

impl NearestFrontier {
    /// The planner with `params` (validated), its paths computed by `paths`.
    pub fn new(params: NearestFrontierParams, paths: RobotPaths) -> Result<NearestFrontier> {
        params.validate()?;
        Ok(NearestFrontier {
            params,
            paths,
            robots: Vec::new(),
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
        let groups: Vec<FrontierGroup> = frontier_groups(spec, view.frontier)
            .into_iter()
            .filter(|g| g.size(spec) >= self.params.min_frontier_size)
            .collect();
        let params = &self.params;
        let paths = &self.paths;
        let groups = &groups;
        let decide = |scratch: &mut Scratch, (i, robot): (usize, &mut RobotGoal)| {
            decide_one(params, paths, groups, view, scratch, i, robot)
        };
        actions.clear();
        if n >= PARALLEL_MIN_ROBOTS {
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

/// One robot's action, its goal kept or chosen anew.
fn decide_one(
    params: &NearestFrontierParams,
    paths: &RobotPaths,
    groups: &[FrontierGroup],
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
    // The cells whose paths are needed: the kept goal, and every cell of every frontier.
    let mut cells: Vec<u32> = Vec::with_capacity(view.frontier.len() + 1);
    let kept = robot
        .goal
        .filter(|&g| view.belief.state(g as usize) == state::FRONTIER);
    if robot.goal.is_some() && kept.is_none() {
        robot.goal = None; // gone: explored
    }
    if let Some(g) = kept {
        cells.push(g);
    }
    for group in groups {
        cells.extend(group.cells.iter().map(|&k| view.frontier[k]));
    }
    let found = paths.from_robot(scratch, view, i, &cells);
    if let Some(g) = kept {
        let q = spec.centre(g as usize);
        match found[0] {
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
    // A new goal: the cheapest frontier not blacklisted that a path reaches.
    let offset = usize::from(kept.is_some());
    let mut best: Option<(f64, u32, f64, Vec2)> = None;
    let mut at = offset;
    for group in groups {
        let found_here = &found[at..at + group.cells.len()];
        at += group.cells.len();
        let goal_cell = view.frontier[group.goal];
        if blacklisted(&robot.blacklist, spec.centre(goal_cell as usize)) {
            continue;
        }
        let Some(distance) = found_here
            .iter()
            .flatten()
            .map(|&(l, _)| l)
            .min_by(f64::total_cmp)
        else {
            continue;
        };
        let cost = params.potential_scale * distance - params.gain_scale * group.size(spec);
        if best.as_ref().is_some_and(|b| b.0 <= cost) {
            continue;
        }
        // The goal is the cell nearest the centroid, or where no path reaches that cell,
        // the frontier's cell nearest by path (lowest on ties).
        let goal_k = group
            .cells
            .iter()
            .position(|&k| k == group.goal)
            .unwrap_or(0);
        let (cell, (length, waypoint)) = match found_here[goal_k] {
            Some(path) => (goal_cell, path),
            None => {
                let (j, path) = found_here
                    .iter()
                    .enumerate()
                    .filter_map(|(j, f)| f.map(|f| (j, f)))
                    .min_by(|a, b| a.1 .0.total_cmp(&b.1 .0))
                    .expect("a frontier with a distance has a path");
                (view.frontier[group.cells[j]], path)
            }
        };
        best = Some((cost, cell, length, waypoint));
    }
    match best {
        Some((_, cell, length, waypoint)) => {
            robot.goal = Some(cell);
            robot.best = length;
            robot.stale = 0;
            Action::Target(waypoint)
        }
        None => Action::Target(p),
    }
}
