//! The baseline planners of issue 11, each behind the one [`Planner`] trait, on the same
//! world, sensing and motion law as DisCoverage (`docs/planners.md` has every rule and its
//! source):
//!
//! - `discoverage`: the paper's method ([`crate::controller::DisCoverage`]);
//! - `nearest-frontier`: each robot on its own, as explore_lite does ([`NearestFrontier`]);
//! - `utility`: the coordinated greedy assignment of Burgard et al. ([`Utility`]);
//! - `voronoi-frontier`: the nearest frontier cell of the robot's own cell
//!   ([`VoronoiFrontier`]);
//! - `lloyd`: centroidal coverage alone ([`crate::planner::Lloyd`]);
//! - `random-walk`: seeded random headings, bouncing off walls ([`RandomWalk`]).
//!
//! [`PlannerKind`] names them, [`PlannerParams`] holds every parameter (the scenario keys
//! `planner` and `planner_params`), and [`build`] makes the scenario's planner.

mod frontiers;
mod nearest_frontier;
mod paths;
mod random_walk;
mod utility;
mod voronoi_frontier;

pub use frontiers::{frontier_groups, FrontierGroup};
pub use nearest_frontier::{NearestFrontier, NearestFrontierParams};
pub use paths::RobotPaths;
pub use random_walk::{RandomWalk, RandomWalkParams};
pub use utility::{Utility, UtilityParams};
pub use voronoi_frontier::VoronoiFrontier;

use crate::controller::DisCoverage;
use crate::error::{Error, Result};
use crate::planner::{Lloyd, Planner, View};
use crate::scenario::Scenario;

/// The built-in planners, by their scenario names.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum PlannerKind {
    /// The paper's method.
    #[default]
    DisCoverage,
    /// explore_lite's rule, each robot on its own.
    NearestFrontier,
    /// Burgard et al.'s coordinated greedy assignment.
    Utility,
    /// The nearest frontier within the robot's own cell.
    VoronoiFrontier,
    /// Centroidal coverage alone.
    Lloyd,
    /// A seeded random walk.
    RandomWalk,
}

impl PlannerKind {
    /// Every planner, in the order the documentation lists them.
    pub const ALL: [PlannerKind; 6] = [
        PlannerKind::DisCoverage,
        PlannerKind::NearestFrontier,
        PlannerKind::Utility,
        PlannerKind::VoronoiFrontier,
        PlannerKind::Lloyd,
        PlannerKind::RandomWalk,
    ];

    /// The scenario name.
    pub fn name(self) -> &'static str {
        match self {
            PlannerKind::DisCoverage => "discoverage",
            PlannerKind::NearestFrontier => "nearest-frontier",
            PlannerKind::Utility => "utility",
            PlannerKind::VoronoiFrontier => "voronoi-frontier",
            PlannerKind::Lloyd => "lloyd",
            PlannerKind::RandomWalk => "random-walk",
        }
    }

    /// The planner called `name` (an error naming `planner` otherwise).
    pub fn from_name(name: &str) -> Result<PlannerKind> {
        PlannerKind::ALL
            .into_iter()
            .find(|k| k.name() == name)
            .ok_or_else(|| {
                Error::param(
                    "planner",
                    format!(
                        "must be one of {}, got {name:?}",
                        PlannerKind::ALL
                            .iter()
                            .map(|k| format!("\"{}\"", k.name()))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                )
            })
    }
}

/// The parameters of every planner that has any (the scenario key `planner_params`, one
/// table per planner; DisCoverage's are the top-level keys `theta`, `sigma`,
/// `heading_mode`). Every planner's table is kept, whichever planner runs.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PlannerParams {
    /// `planner_params.nearest-frontier`.
    pub nearest_frontier: NearestFrontierParams,
    /// `planner_params.utility`.
    pub utility: UtilityParams,
    /// `planner_params.random-walk`.
    pub random_walk: RandomWalkParams,
}

impl PlannerParams {
    /// Checks every parameter's domain (errors name the key path).
    pub fn validate(&self) -> Result<()> {
        self.nearest_frontier.validate()?;
        self.utility.validate()?;
        self.random_walk.validate()
    }
}

/// A finite number >= 0, or an error naming `name`.
pub(crate) fn non_negative(name: &str, value: f64) -> Result<()> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(Error::param(
            name,
            format!("must be finite and >= 0, got {value}"),
        ))
    }
}

/// The scenario's planner (`planner` and `planner_params`, with the scenario's speed,
/// vision radius, robot radius and path space where the planner needs them).
pub fn build(scenario: &Scenario) -> Result<Box<dyn Planner>> {
    build_kind(scenario, scenario.planner)
}

/// The planner `kind` with the parameters of `scenario`.
pub fn build_kind(scenario: &Scenario, kind: PlannerKind) -> Result<Box<dyn Planner>> {
    scenario.planner_params.validate()?;
    let p = &scenario.planner_params;
    Ok(match kind {
        PlannerKind::DisCoverage => Box::new(DisCoverage::new(scenario.controller.clone())?),
        PlannerKind::NearestFrontier => Box::new(NearestFrontier::new(
            p.nearest_frontier.clone(),
            RobotPaths::for_scenario(scenario)?,
        )?),
        PlannerKind::Utility => Box::new(Utility::new(
            p.utility.clone(),
            scenario.vision_radius,
            RobotPaths::for_scenario(scenario)?,
        )?),
        PlannerKind::VoronoiFrontier => {
            Box::new(VoronoiFrontier::new(RobotPaths::for_scenario(scenario)?))
        }
        PlannerKind::Lloyd => Box::new(Lloyd),
        PlannerKind::RandomWalk => Box::new(RandomWalk::new(
            p.random_walk.clone(),
            scenario.controller.robot_radius,
        )?),
    })
}

/// Whether a target planner decides its robots in parallel: from
/// [`crate::partition::PARALLEL_MIN_ROBOTS`] robots, and from two on maps with walls, where
/// each robot's paths cost a labelling of the whole map (milliseconds, worth a thread). The
/// decisions are collected in robot order either way, so the result is the same.
pub(crate) fn in_parallel(view: &View<'_>) -> bool {
    let n = view.positions.len();
    n >= crate::partition::PARALLEL_MIN_ROBOTS || (n >= 2 && !view.partition.is_euclidean())
}
