//! # discoverage
//!
//! DisCoverage multi-robot exploration (Haumann, Listmann, Willert, ICRA 2010): each robot
//! owns its Voronoi cell of a convex region and turns toward the heading that maximises a
//! sum over the frontier cells of its cell; with no frontier it falls back to centroidal
//! coverage. `docs/algorithm.md` fixes every detail; `README.md` has the architecture.
//!
//! The house: a [`World`] (truth, belief, robots, metrics) advances on moves; a [`Planner`]
//! ([`DisCoverage`], [`Lloyd`], or a program's own) turns the belief into actions; a
//! [`partition::Partition`] gives ownership, the motion cut and centroids; a
//! [`sensing::Sensor`] reveals the belief; [`Simulation`] runs the loop.
//!
//! ```
//! use discoverage::{Scenario, Simulation, EndReason};
//!
//! let scenario = Scenario::preset("paper-fig7").unwrap();
//! let mut sim = Simulation::new(&scenario).unwrap();
//! assert_eq!(sim.run().unwrap(), EndReason::Complete);
//! let summary = sim.summary();
//! assert!(summary.iterations < 200);
//! ```

pub mod batch;
pub mod cancel;
pub mod controller;
pub mod density;
pub mod error;
pub mod frontier;
pub mod geometry;
pub mod grid;
pub mod map;
mod math;
pub mod metrics;
pub mod motion;
pub mod objective;
pub mod observation;
pub mod occupancy;
pub mod partition;
pub mod planner;
pub mod planners;
pub mod random;
pub mod scenario;
pub mod sensing;
pub mod simulation;
pub mod world;

#[cfg(feature = "python")]
mod python;

pub use batch::{run_batch, BatchControl};
#[allow(deprecated)]
pub use controller::Decision;
pub use controller::{ControlDecision, Controller, ControllerParams, DisCoverage};
pub use density::Density;
pub use error::{Error, Result};
pub use geometry::{ConvexPolygon, ConvexRegion, Vec2};
pub use grid::{GridMap, GridSpec, Neighbourhood};
pub use map::{MapCounts, OccupancyMap, Polygon, WorldMaps, MAPS};
pub use objective::HeadingMode;
pub use occupancy::{OccupancyThresholds, OccupancyValue};
pub use partition::{ConvexPartition, GeodesicOptions, GeodesicPartition, MotionLimits, Partition};
pub use planner::{Action, Lloyd, Planner, View};
pub use planners::{PlannerKind, PlannerParams};
pub use scenario::{RobotStart, Scenario, PRESETS};
pub use sensing::{DiscSensor, LosSensor, Seen, SensingRule, Sensor, Truth};
pub use simulation::{CellPaths, Parts, PhaseTimes, RunRecord, Simulation};
pub use world::{EndLimits, EndReason, History, IterationMetrics, Summary, World};
