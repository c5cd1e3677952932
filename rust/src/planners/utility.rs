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
        let centres = spec.centres(frontier);
        let grid = TargetGrid::new(&centres, spec.resolution * BUCKET_CELLS);
        let straight = view.partition.is_euclidean();
        let beta = self.params.beta;
        // V(i, t): with walls, each robot's paths to the frontier cells (one labelling per
        // robot); without, the straight line, computed where it is needed. A robot is
        // paired while at most n - 1 others are, so every utility is then at least
        // 2 - n: its nearest target t0 is worth at least 2 - n - beta V(i, t0), and a
        // target farther than V(i, t0) + (n - 1) / beta is worth less than that (utilities
        // are at most 1). Beyond a known path plus that much no target can win (nor tie),
        // so the labelling stops there (`RobotPaths::near`: the same paths to the bit).
        let extra = if beta > 0.0 {
            n.saturating_sub(1) as f64 / beta
        } else {
            f64::INFINITY
        };
        let costs: Vec<Vec<Option<(f64, Vec2)>>> = if straight {
            Vec::new()
        } else if super::in_parallel(view) {
            (0..n)
                .into_par_iter()
                .map_init(|| None, |s, i| paths.near(s, view, i, frontier, extra))
                .collect()
        } else {
            let mut s = None;
            (0..n)
                .map(|i| paths.near(&mut s, view, i, frontier, extra))
                .collect()
        };
        let mut utility = vec![1.0f64; frontier.len()];
        // The largest U(t) - beta V(i, t), ties to the lowest t.
        let better = |value: f64, t: usize, best: Option<(f64, usize)>| {
            best.is_none_or(|b| value > b.0 || (value == b.0 && t < b.1))
        };
        let best_of = |utility: &[f64], i: usize| -> Option<(f64, usize)> {
            let mut best: Option<(f64, usize)> = None;
            if !straight {
                for (t, c) in costs[i].iter().enumerate() {
                    if let Some((length, _)) = c {
                        let value = utility[t] - beta * length;
                        if better(value, t, best) {
                            best = Some((value, t));
                        }
                    }
                }
                return best;
            }
            // Rings of buckets outward from the robot: a target r rings away is at least
            // (r - 1) bucket sides away, and no utility exceeds 1, so once
            // 1 - beta (r - 1) side falls below the best value no farther target wins.
            let p = view.positions[i];
            let (cx, cy) = grid.bucket_of(p);
            for r in 0..=grid.rings() {
                if r >= 1 {
                    let bound = 1.0 - beta * (r - 1) as f64 * grid.side;
                    if best.is_some_and(|b| bound < b.0) {
                        break;
                    }
                }
                grid.ring(cx, cy, r, |t| {
                    let value = utility[t] - beta * (centres[t] - p).norm();
                    if better(value, t, best) {
                        best = Some((value, t));
                    }
                });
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
            grid.within(c, self.range, |k| {
                let d = centres[k] - c;
                if k == t || d.x * d.x + d.y * d.y < range_sq {
                    utility[k] -= 1.0;
                }
            });
        }
        let waypoint = |i: usize, t: usize| -> Vec2 {
            if straight {
                centres[t]
            } else {
                costs[i][t].map_or(view.positions[i], |c| c.1)
            }
        };
        actions.clear();
        actions.extend((0..n).map(|i| match self.targets[i] {
            Some(cell) => {
                let t = frontier.binary_search(&cell).unwrap_or(0);
                Action::Target(waypoint(i, t))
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

/// Bucket side of [`TargetGrid`], cells.
const BUCKET_CELLS: f64 = 8.0;

/// The targets in square buckets (a counting sort of their centres), to visit the targets
/// near a point without scanning all of them.
struct TargetGrid {
    origin: Vec2,
    side: f64,
    nx: usize,
    ny: usize,
    /// Targets of bucket `b`: `items[start[b]..start[b + 1]]`, increasing.
    start: Vec<usize>,
    items: Vec<usize>,
}

impl TargetGrid {
    fn new(centres: &[Vec2], side: f64) -> TargetGrid {
        let mut lo = Vec2::new(f64::INFINITY, f64::INFINITY);
        let mut hi = -lo;
        for q in centres {
            lo = lo.inf(q);
            hi = hi.sup(q);
        }
        if centres.is_empty() {
            (lo, hi) = (Vec2::zeros(), Vec2::zeros());
        }
        let nx = ((hi.x - lo.x) / side).floor() as usize + 1;
        let ny = ((hi.y - lo.y) / side).floor() as usize + 1;
        let mut grid = TargetGrid {
            origin: lo,
            side,
            nx,
            ny,
            start: vec![0; nx * ny + 1],
            items: vec![0; centres.len()],
        };
        let buckets: Vec<usize> = centres
            .iter()
            .map(|&q| {
                let (x, y) = grid.bucket_of(q);
                y as usize * nx + x as usize
            })
            .collect();
        for &b in &buckets {
            grid.start[b + 1] += 1;
        }
        for b in 0..nx * ny {
            grid.start[b + 1] += grid.start[b];
        }
        let mut fill = grid.start.clone();
        for (t, &b) in buckets.iter().enumerate() {
            grid.items[fill[b]] = t;
            fill[b] += 1;
        }
        grid
    }

    /// The bucket holding `p`, clamped to the grid.
    fn bucket_of(&self, p: Vec2) -> (i64, i64) {
        let x = ((p.x - self.origin.x) / self.side).floor();
        let y = ((p.y - self.origin.y) / self.side).floor();
        (
            (x.max(0.0) as i64).min(self.nx as i64 - 1),
            (y.max(0.0) as i64).min(self.ny as i64 - 1),
        )
    }

    /// The largest ring that holds a bucket, from any bucket.
    fn rings(&self) -> usize {
        self.nx.max(self.ny)
    }

    fn bucket(&self, x: i64, y: i64, f: &mut impl FnMut(usize)) {
        if x < 0 || y < 0 || x >= self.nx as i64 || y >= self.ny as i64 {
            return;
        }
        let b = y as usize * self.nx + x as usize;
        for &t in &self.items[self.start[b]..self.start[b + 1]] {
            f(t);
        }
    }

    /// Visits every target in the buckets at Chebyshev distance `r` from bucket (cx, cy).
    fn ring(&self, cx: i64, cy: i64, r: usize, mut f: impl FnMut(usize)) {
        let r = r as i64;
        if r == 0 {
            self.bucket(cx, cy, &mut f);
            return;
        }
        for x in cx - r..=cx + r {
            self.bucket(x, cy - r, &mut f);
            self.bucket(x, cy + r, &mut f);
        }
        for y in cy - r + 1..=cy + r - 1 {
            self.bucket(cx - r, y, &mut f);
            self.bucket(cx + r, y, &mut f);
        }
    }

    /// Visits every target of the buckets that meet the square of half-side `radius`
    /// around `c` (a superset of the disc).
    fn within(&self, c: Vec2, radius: f64, mut f: impl FnMut(usize)) {
        let (x0, y0) = self.bucket_of(c - Vec2::new(radius, radius));
        let (x1, y1) = self.bucket_of(c + Vec2::new(radius, radius));
        for y in y0..=y1 {
            for x in x0..=x1 {
                self.bucket(x, y, &mut f);
            }
        }
    }
}
