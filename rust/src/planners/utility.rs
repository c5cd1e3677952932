//! `utility`: the coordinated greedy assignment of Burgard, Moors, Stachniss and Schneider
//! ("Coordinated multi-robot exploration", IEEE T-RO 21(3), 2005): every frontier
//! cell is a target of utility 1; in turn, the robot and target with the largest
//! `U(t) - beta * V(i, t)` (V the path length, metres) are paired, and the utility of every
//! target within the sensing range of the one taken drops by the probability that it is
//! seen from there (1 inside the vision radius, 0 beyond: the ideal disc sensor).

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use rayon::prelude::*;

use super::non_negative;
use super::paths::RobotPaths;
use crate::error::Result;
use crate::geometry::Vec2;
use crate::partition::PARALLEL_MIN_ROBOTS;
use crate::planner::{Action, Planner, View};

/// The parameters (`planner_params.utility`).
#[derive(Clone, Debug, PartialEq)]
pub struct UtilityParams {
    /// Weight of the path cost against the utility, per metre (Burgard et al.'s beta; the
    /// default 0.1 is a choice: a target taken by another robot is worth a detour of up to
    /// 1 / beta = 10 m).
    pub beta: f64,
}

impl Default for UtilityParams {
    fn default() -> Self {
        UtilityParams { beta: 0.1 }
    }
}

impl UtilityParams {
    /// Checks every parameter's domain (errors name `planner_params.utility.…`).
    pub fn validate(&self) -> Result<()> {
        non_negative("planner_params.utility.beta", self.beta)
    }
}

/// Burgard et al.'s planner: see the module documentation.
#[derive(Clone, Debug)]
pub struct Utility {
    params: UtilityParams,
    range: f64,
    paths: RobotPaths,
    targets: Vec<Option<u32>>,
}

impl Utility {
    /// The planner with `params` (validated), the discount reaching `range` metres (the
    /// vision radius), its paths computed by `paths`.
    pub fn new(params: UtilityParams, range: f64, paths: RobotPaths) -> Result<Utility> {
        params.validate()?;
        non_negative("vision_radius", range)?;
        Ok(Utility {
            params,
            range,
            paths,
            targets: Vec::new(),
        })
    }

    /// The frontier cell (linear index) each robot was assigned in the last decision;
    /// `None` for a robot no path took to any.
    pub fn targets(&self) -> &[Option<u32>] {
        &self.targets
    }
}

/// A robot's best value, largest first, then the lowest robot.
#[derive(PartialEq)]
struct Best(f64, usize);

impl Eq for Best {}

impl PartialOrd for Best {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Best {
    fn cmp(&self, other: &Self) -> Ordering {
        self.0.total_cmp(&other.0).then(other.1.cmp(&self.1))
    }
}

impl Planner for Utility {
    fn plan(&mut self, view: &View<'_>, actions: &mut Vec<Action>) -> Result<()> {
        let n = view.positions.len();
        let spec = view.belief.spec();
        let frontier = view.frontier;
        let paths = &self.paths;
        // V(i, t): every robot's path to every frontier cell.
        let costs: Vec<Vec<Option<(f64, Vec2)>>> = if n >= PARALLEL_MIN_ROBOTS {
            (0..n)
                .into_par_iter()
                .map_init(|| None, |s, i| paths.from_robot(s, view, i, frontier))
                .collect()
        } else {
            let mut s = None;
            (0..n)
                .map(|i| paths.from_robot(&mut s, view, i, frontier))
                .collect()
        };
        let beta = self.params.beta;
        let mut utility = vec![1.0f64; frontier.len()];
        let best_of = |utility: &[f64], i: usize| -> Option<(f64, usize)> {
            let mut best: Option<(f64, usize)> = None;
            for (t, c) in costs[i].iter().enumerate() {
                if let Some((length, _)) = c {
                    let value = utility[t] - beta * length;
                    if best.is_none_or(|b| value > b.0) {
                        best = Some((value, t));
                    }
                }
            }
            best
        };
        // The greedy assignment, lazily: utilities only fall, so a robot's last best value
        // bounds its present one; a robot is paired when its present best still tops every
        // other robot's bound (the same pairs as recomputing every robot each round).
        let mut heap: BinaryHeap<Best> = (0..n)
            .filter_map(|i| best_of(&utility, i).map(|(v, _)| Best(v, i)))
            .collect();
        self.targets = vec![None; n];
        let centres = spec.centres(frontier);
        let range_sq = self.range * self.range;
        while let Some(Best(_, i)) = heap.pop() {
            let Some((value, t)) = best_of(&utility, i) else {
                continue;
            };
            if heap.peek().is_some_and(|top| *top > Best(value, i)) {
                heap.push(Best(value, i));
                continue;
            }
            self.targets[i] = Some(frontier[t]);
            let c = centres[t];
            // The chosen target itself (distance 0) is always discounted.
            for (k, (u, q)) in utility.iter_mut().zip(&centres).enumerate() {
                let d = q - c;
                if k == t || d.x * d.x + d.y * d.y < range_sq {
                    *u -= 1.0;
                }
            }
        }
        actions.clear();
        actions.extend((0..n).map(|i| match self.targets[i] {
            Some(cell) => {
                let t = frontier.binary_search(&cell).unwrap_or(0);
                Action::Target(costs[i][t].map_or(view.positions[i], |c| c.1))
            }
            None => Action::Target(view.positions[i]),
        }));
        Ok(())
    }

    /// The assignment keeps the robots apart; the motion does not hold them in cells.
    fn keeps_cells(&self) -> bool {
        false
    }
}
