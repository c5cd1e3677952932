//! Planners: what turns the belief and the robots into moves.
//!
//! A [`Planner`] reads a [`View`] of the world (the belief, its frontier, the robots and
//! their cells) and gives one [`Action`] per robot: a heading to drive along, or a point to
//! drive toward. The motion law ([`crate::motion`]) turns actions into moves the same way
//! for every planner. DisCoverage ([`crate::controller::DisCoverage`]) and centroidal
//! coverage ([`Lloyd`]) live here and in `controller`; the baselines of issue 11 are in
//! [`crate::planners`]; a program can bring its own.

use rayon::prelude::*;

use crate::density::Density;
use crate::error::Result;
use crate::frontier::FrontierCache;
use crate::geometry::Vec2;
use crate::grid::GridMap;
use crate::partition::Partition;

/// What a planner tells one robot to do.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Action {
    /// Drive one step of length `speed` along this heading, radians.
    Heading(f64),
    /// Drive toward this point, metres: one step of at most `speed`.
    Target(Vec2),
}

/// What a planner sees of the world in one iteration.
#[derive(Clone, Copy)]
pub struct View<'a> {
    /// The robots' shared belief.
    pub belief: &'a GridMap,
    /// Its frontier cells, increasing linear index.
    pub frontier: &'a [u32],
    /// What the world keeps of each frontier cell (weights), aligned with `frontier`;
    /// `None` where the caller keeps nothing (the weights are then computed).
    pub cache: Option<&'a [FrontierCache]>,
    /// The owner of each frontier cell in `partition`, aligned with `frontier`.
    pub owners: &'a [u32],
    /// Robot positions, metres.
    pub positions: &'a [Vec2],
    /// Robot headings of the last iteration, radians.
    pub headings: &'a [f64],
    /// The density phi.
    pub density: &'a Density,
    /// The robots' cells at `positions`.
    pub partition: &'a dyn Partition,
    /// Speed, metres per iteration.
    pub speed: f64,
}

impl View<'_> {
    /// `ln(phi(q) A)` of the `k`-th frontier cell.
    #[inline]
    pub fn log_weight(&self, k: usize) -> f64 {
        match self.cache {
            Some(cache) => cache[k].log_weight,
            None => self
                .density
                .log_weight(self.belief.spec(), self.frontier[k]),
        }
    }

    /// The frontier cells of each robot: `start[i]..start[i + 1]` indexes `owned`, which
    /// holds positions in `frontier`, increasing within each robot (a counting sort).
    pub fn frontier_by_robot(&self) -> (Vec<usize>, Vec<u32>) {
        let n = self.positions.len();
        let mut start = vec![0usize; n + 1];
        for &o in self.owners {
            start[o as usize + 1] += 1;
        }
        for i in 0..n {
            start[i + 1] += start[i];
        }
        let mut owned = vec![0u32; self.owners.len()];
        let mut fill = start.clone();
        for (k, &o) in self.owners.iter().enumerate() {
            owned[fill[o as usize]] = k as u32;
            fill[o as usize] += 1;
        }
        (start, owned)
    }
}

/// A policy: one action per robot from what the robots know.
pub trait Planner: Send + Sync {
    /// Replaces `actions` by one action per robot of `view`, in robot order.
    ///
    /// An error (a planner backed by something outside, such as a Python callback, that
    /// failed) ends the iteration before any robot moves.
    fn plan(&mut self, view: &View<'_>, actions: &mut Vec<Action>) -> Result<()>;

    /// Whether the harness holds this planner's robots in their own cells where the
    /// scenario asks for it (`stay_in_cell`). True by default: the planners built on the
    /// partition (DisCoverage, Lloyd, voronoi-frontier, a program's own). Planners whose
    /// robots go their own way answer false ([`crate::planners`]: nearest-frontier,
    /// utility, random-walk); walls and unknown cells stop every robot either way.
    fn keeps_cells(&self) -> bool {
        true
    }
}

/// Centroidal coverage (Lloyd's algorithm, Cortés et al.): every robot drives toward the
/// density-weighted centroid of its own part of the known map, with no frontier term:
/// DisCoverage's fallback, as a planner of its own.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Lloyd;

impl Planner for Lloyd {
    fn plan(&mut self, view: &View<'_>, actions: &mut Vec<Action>) -> Result<()> {
        let n = view.positions.len();
        let centroid =
            |i: usize| Action::Target(view.partition.centroid(i, view.belief, view.density));
        actions.clear();
        // Each centroid sums the robot's own cells: in parallel for many robots (collected
        // in robot order, so the same actions on any thread count).
        if n >= crate::partition::PARALLEL_MIN_ROBOTS {
            (0..n)
                .into_par_iter()
                .map(centroid)
                .collect_into_vec(actions);
        } else {
            actions.extend((0..n).map(centroid));
        }
        Ok(())
    }
}
