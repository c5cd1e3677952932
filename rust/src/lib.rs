//! # discoverage
//!
//! DisCoverage multi-robot exploration (Haumann, Listmann, Willert, ICRA 2010): each robot
//! owns its Voronoi cell of a convex region and turns toward the heading that maximises a
//! sum over the frontier cells of its cell; with no frontier it falls back to centroidal
//! coverage. `docs/algorithm.md` fixes every detail; `README.md` has the architecture.
//!
//! ```
//! use discoverage::{Scenario, Simulation, EndReason};
//!
//! let scenario = Scenario::preset("paper-fig7").unwrap();
//! let mut sim = Simulation::new(&scenario).unwrap();
//! assert_eq!(sim.run(), EndReason::Complete);
//! let summary = sim.summary();
//! assert!(summary.iterations < 200);
//! ```

pub mod batch;
pub mod controller;
pub mod density;
pub mod error;
pub mod frontier;
pub mod geometry;
pub mod grid;
mod math;
pub mod objective;
pub mod occupancy;
pub mod partition;
pub mod random;
pub mod scenario;
pub mod sensing;
pub mod simulation;

#[cfg(feature = "python")]
mod python;

pub use batch::{run_batch, BatchControl};
pub use controller::{Controller, ControllerParams, Decision};
pub use density::Density;
pub use error::{Error, Result};
pub use geometry::{ConvexPolygon, ConvexRegion, Vec2};
pub use grid::{GridMap, GridSpec, Neighbourhood};
pub use objective::HeadingMode;
pub use occupancy::{OccupancyThresholds, OccupancyValue};
pub use scenario::{RobotStart, Scenario, PRESETS};
pub use simulation::{EndReason, History, IterationMetrics, RunRecord, Simulation, Summary};
