//! DisCoverage's decision: the [`DisCoverage`] planner, and the [`Controller`] that runs it
//! on its own for a robot stack that brings its own map.
//!
//! This is the whole of DisCoverage between two sensing steps (Algorithm 1 of the paper,
//! `docs/algorithm.md` §4-8). Data flows one way: partition -> ownership of frontier cells
//! -> per-robot heading search (in parallel) -> the move, cut short at the robot's motion
//! region.

use rayon::prelude::*;

use crate::density::Density;
use crate::error::{Error, Result};
use crate::geometry::{ConvexRegion, Vec2};
use crate::grid::GridMap;
use crate::motion::{self, Move};
use crate::objective::{HeadingMode, RobotObjective};
use crate::partition::{Cell, ConvexPartition, MotionLimits, Partition, PARALLEL_MIN_ROBOTS};
use crate::planner::{Action, Planner, View};

/// Parameters of the decision.
#[derive(Clone, Debug, PartialEq)]
pub struct ControllerParams {
    /// Opening angle theta of the angular Gaussian, radians (paper: 0.5).
    pub theta: f64,
    /// Standard deviation sigma of the distance Gaussian, metres (paper: 2).
    pub sigma: f64,
    /// Speed v, metres per iteration (paper: 0.4).
    pub speed: f64,
    /// Local (the paper's) or global maximum of H.
    pub heading_mode: HeadingMode,
    /// Keep each robot inside its own Voronoi cell (the paper's collision freedom).
    pub stay_in_cell: bool,
    /// Robot radius, metres: the motion region is shrunk by it (0: point robots). With a
    /// radius, every robot within `2 (radius + speed)` is checked, O(N) per robot.
    pub robot_radius: f64,
}

impl Default for ControllerParams {
    fn default() -> Self {
        ControllerParams {
            theta: 0.5,
            sigma: 2.0,
            speed: 0.4,
            heading_mode: HeadingMode::Local,
            stay_in_cell: true,
            robot_radius: 0.0,
        }
    }
}

impl ControllerParams {
    /// The limits of the motion cut.
    pub fn motion_limits(&self) -> MotionLimits {
        MotionLimits {
            stay_in_cell: self.stay_in_cell,
            robot_radius: self.robot_radius,
        }
    }

    /// Checks every parameter's domain.
    pub fn validate(&self) -> Result<()> {
        positive("theta", self.theta)?;
        if self.theta < MIN_THETA {
            return Err(Error::param(
                "theta",
                format!(
                    "must be at least {MIN_THETA} rad, got {}: the heading search samples \
                     every theta/4",
                    self.theta
                ),
            ));
        }
        positive("sigma", self.sigma)?;
        if self.sigma < MIN_SIGMA {
            return Err(Error::param(
                "sigma",
                format!("must be at least {MIN_SIGMA} m, got {}", self.sigma),
            ));
        }
        positive("speed", self.speed)?;
        if !(self.robot_radius.is_finite() && self.robot_radius >= 0.0) {
            return Err(Error::param(
                "robot_radius",
                format!("must be finite and >= 0, got {}", self.robot_radius),
            ));
        }
        Ok(())
    }
}

/// The heading search's limits on theta and sigma, checked here too (they live with the
/// search, so that `objective` does not depend on `controller`).
pub use crate::objective::{MIN_SIGMA, MIN_THETA};

/// Checks that `value` is positive and finite.
pub(crate) fn positive(name: &str, value: f64) -> Result<()> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(Error::param(
            name,
            format!("must be positive and finite, got {value}"),
        ))
    }
}

/// What the controller decided for every robot.
#[derive(Clone, Debug, Default)]
pub struct Decision {
    /// New heading of each robot, radians in (-π, π].
    pub headings: Vec<f64>,
    /// Whether each robot was sent toward a target point (for DisCoverage: it fell back to
    /// centroidal search, owning no frontier cell).
    pub fallback: Vec<bool>,
    /// Where each robot is sent: the target of a target action (DisCoverage: the centroid),
    /// else one full step `p + v (cos delta, sin delta)` ahead.
    pub targets: Vec<Vec2>,
    /// Positions after the move, cut short at each robot's motion region.
    pub next_positions: Vec<Vec2>,
    /// The cell of each robot, where the partition is made of convex polygons.
    pub cells: Vec<Cell>,
    /// Owner of each frontier cell, in the order of the frontier list given.
    pub owners: Vec<u32>,
}

impl Decision {
    /// The decision made of `moves`, the positions they lead to, the cells and the owners.
    pub fn new(
        moves: &[Move],
        next_positions: Vec<Vec2>,
        cells: Vec<Cell>,
        owners: Vec<u32>,
    ) -> Self {
        Decision {
            headings: moves.iter().map(|m| m.heading).collect(),
            fallback: moves.iter().map(|m| m.to_target).collect(),
            targets: moves.iter().map(|m| m.target).collect(),
            next_positions,
            cells,
            owners,
        }
    }
}

/// The DisCoverage planner (eq. 4-9 of the paper): each robot turns toward the heading that
/// maximises H over the frontier cells it owns; a robot that owns none is sent to the
/// weighted centroid of its cell (centroidal search).
#[derive(Clone, Debug, PartialEq)]
pub struct DisCoverage {
    params: ControllerParams,
}

impl DisCoverage {
    /// The planner with `params` (validated).
    pub fn new(params: ControllerParams) -> Result<Self> {
        params.validate()?;
        Ok(DisCoverage { params })
    }

    /// The parameters.
    pub fn params(&self) -> &ControllerParams {
        &self.params
    }
}

impl Planner for DisCoverage {
    fn plan(&mut self, view: &View<'_>, actions: &mut Vec<Action>) -> Result<()> {
        let (start, owned) = view.frontier_by_robot();
        let n = view.positions.len();
        let spec = view.belief.spec();
        let (theta, sigma, mode) = (
            self.params.theta,
            self.params.sigma,
            self.params.heading_mode,
        );
        let euclidean = view.partition.is_euclidean();
        // One objective per thread, big enough for every robot: no reallocation.
        let most_owned = (0..n).map(|i| start[i + 1] - start[i]).max().unwrap_or(0);
        let decide_one = |objective: &mut RobotObjective, i: usize| -> Action {
            let p = view.positions[i];
            objective.reset(theta);
            for &k in &owned[start[i]..start[i + 1]] {
                let k = k as usize;
                let mut q = spec.centre(view.frontier[k] as usize);
                if !euclidean {
                    q = view.partition.apparent_point(i, q);
                    // A cell no path reaches (a non-finite point) cannot be explored from
                    // here: it is left out, not driven at in a straight line.
                    if !(q.x.is_finite() && q.y.is_finite()) {
                        continue;
                    }
                }
                objective.push_log(p, q, view.log_weight(k), sigma);
            }
            if objective.is_empty() {
                Action::Target(view.partition.centroid(i, view.belief, view.density))
            } else {
                Action::Heading(objective.best_heading(mode, view.headings[i]))
            }
        };
        actions.clear();
        // Threads pay off only for many robots; below that their wake-up costs more.
        if n >= PARALLEL_MIN_ROBOTS {
            (0..n)
                .into_par_iter()
                .map_init(|| RobotObjective::with_capacity(most_owned), decide_one)
                .collect_into_vec(actions);
        } else {
            let mut objective = RobotObjective::with_capacity(most_owned);
            actions.extend((0..n).map(|i| decide_one(&mut objective, i)));
        }
        Ok(())
    }
}

/// DisCoverage's decision rule over a fixed convex region and density, for a robot stack
/// that brings its own map: partition, planner and motion law in one call.
#[derive(Clone, Debug)]
pub struct Controller {
    region: ConvexRegion,
    density: Density,
    planner: DisCoverage,
}

impl Controller {
    /// A controller for `region` with `density`, parameters validated.
    pub fn new(region: ConvexRegion, density: Density, params: ControllerParams) -> Result<Self> {
        let planner = DisCoverage::new(params)?;
        density.validate()?;
        Ok(Controller {
            region,
            density,
            planner,
        })
    }

    /// The region.
    pub fn region(&self) -> &ConvexRegion {
        &self.region
    }

    /// The density.
    pub fn density(&self) -> &Density {
        &self.density
    }

    /// The parameters.
    pub fn params(&self) -> &ControllerParams {
        self.planner.params()
    }

    /// Decides headings and moves for robots at `positions` with previous `headings`, on
    /// `grid` whose frontier cells are `frontier` (increasing linear index).
    ///
    /// Positions must be finite, distinct and inside the region; headings finite.
    pub fn decide(
        &self,
        grid: &GridMap,
        frontier: &[u32],
        positions: &[Vec2],
        headings: &[f64],
    ) -> Result<Decision> {
        validate_robots(&self.region, positions, headings)?;
        self.density.validate_for(grid.spec())?;
        let mut partition = ConvexPartition::new(self.region.clone());
        partition.update(grid, positions);
        let owners = partition.assign(grid.spec(), frontier, None);
        let params = self.planner.params();
        let view = View {
            belief: grid,
            frontier,
            cache: None,
            owners: &owners,
            positions,
            headings,
            density: &self.density,
            partition: &partition,
            speed: params.speed,
        };
        let mut actions = Vec::with_capacity(positions.len());
        self.planner.clone().plan(&view, &mut actions)?;
        let moves = motion::moves_in(&actions, &partition, headings, params.speed);
        let next = motion::next_positions(&moves, &partition, &params.motion_limits());
        Ok(Decision::new(&moves, next, partition.take_cells(), owners))
    }
}

/// Checks robot positions ([`crate::partition::validate_positions`]: at least one, finite,
/// inside the region, distinct) and headings (one per robot, finite).
pub fn validate_robots(region: &ConvexRegion, positions: &[Vec2], headings: &[f64]) -> Result<()> {
    if !positions.is_empty() && headings.len() != positions.len() {
        return Err(Error::param(
            "headings",
            format!(
                "has {} entries for {} robots",
                headings.len(),
                positions.len()
            ),
        ));
    }
    crate::partition::validate_positions(region, positions)?;
    for (i, &h) in headings.iter().enumerate() {
        crate::objective::check_heading("headings", h).map_err(|e| match e {
            Error::InvalidParameter { name, reason } => Error::InvalidParameter {
                name,
                reason: format!("robot {i}: {reason}"),
            },
            other => other,
        })?;
    }
    Ok(())
}
