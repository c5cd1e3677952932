//! The exploration loop of Algorithm 1: decide -> move -> sense, with metrics per iteration.
//!
//! A [`Simulation`] ties four parts together, each replaceable: the [`World`] (truth,
//! belief, robots, record), a [`Partition`] of it among the robots, a [`Planner`] that
//! decides, and a [`Sensor`] that reveals. One iteration:
//!
//! ```text
//! partition.update -> partition.assign (frontier owners) -> planner.plan (actions)
//!   -> motion law (cut at each robot's motion region) -> world.advance (sense, frontier,
//!   metrics)
//! ```
//!
//! [`Simulation::apply`] runs the same iteration with actions given from outside (a Python
//! policy, a learning agent) instead of the planner's.

use crate::controller::ControlDecision;
use crate::error::{Error, Result};
use crate::geometry::{ConvexRegion, Vec2};
use crate::grid::{GridMap, GridSpec, Neighbourhood};
use crate::motion;
use crate::partition::{
    Cell, ConvexPartition, GeodesicOptions, GeodesicPartition, MotionLimits, Partition,
};
use crate::planner::{Action, Planner, View};
use crate::scenario::{CellKind, PathSpace, Scenario, SensorKind};
use crate::sensing::{DiscSensor, LosSensor, Sensor, Truth};

pub use crate::world::{
    min_pairwise_distance, ContactModel, EndLimits, EndReason, History, IterationMetrics,
    StepRecord, Summary, World,
};

/// What remains of a finished run once its map is dropped: the scenario, the record and the
/// summary (what a batch of thousands of runs keeps).
#[derive(Clone, Debug)]
pub struct RunRecord {
    /// The scenario that was run.
    pub scenario: Scenario,
    /// Metrics and trajectories per iteration.
    pub history: History,
    /// The summary figures.
    pub summary: Summary,
    /// Cells of the ground to explore (the region's cells).
    pub cells_in_region: usize,
}

/// Seconds spent in each phase of one iteration, when profiling (see
/// [`Simulation::set_profiling`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PhaseTimes {
    /// The partition (for the convex one: the robot index and the Voronoi cells).
    pub partition: f64,
    /// Frontier cells to their owners.
    pub ownership: f64,
    /// The planner (DisCoverage: objective, heading search and centroidal fallback).
    pub heading: f64,
    /// The move, cut at each robot's motion region.
    pub motion: f64,
    /// Sensing and the frontier update.
    pub sensing: f64,
}

/// The parts of a simulation that a program may bring instead of the scenario's: `None`
/// keeps the scenario's (its `planner`, DisCoverage by default; the ideal disc of the
/// vision radius; the convex Voronoi partition of the region).
#[derive(Default)]
pub struct Parts {
    /// The planner.
    pub planner: Option<Box<dyn Planner>>,
    /// The sensor.
    pub sensor: Option<Box<dyn Sensor>>,
    /// The partition.
    pub partition: Option<Box<dyn Partition>>,
}

/// The cells of a map with their owners and paths ([`Simulation::paths`]), aligned.
#[derive(Clone, Debug, PartialEq)]
pub struct CellPaths {
    /// Linear indices of the cells (every cell not a known obstacle).
    pub cells: Vec<u32>,
    /// The owner of each.
    pub owners: Vec<u32>,
    /// The owner's path to each: its length (metres) and first vertex after the robot;
    /// `None` where no path reaches.
    pub paths: Vec<Option<(f64, Vec2)>>,
}

/// One exploration run (Algorithm 1 of the paper).
pub struct Simulation {
    scenario: Scenario,
    world: World,
    partition: Box<dyn Partition>,
    planner: Box<dyn Planner>,
    sensor: Box<dyn Sensor>,
    speed: f64,
    limits: MotionLimits,
    /// Whether `partition` holds the cells of the current positions.
    partition_fresh: bool,
    actions: Vec<Action>,
    last_decision: Option<ControlDecision>,
    profiling: bool,
    last_times: Option<PhaseTimes>,
}

impl Simulation {
    /// Sets up a run of `scenario` with its own parts: validates the scenario, builds the
    /// grid and senses at the start positions (S(0)).
    pub fn new(scenario: &Scenario) -> Result<Simulation> {
        Simulation::with_parts(scenario, Parts::default())
    }

    /// [`Simulation::new`] with some parts brought by the caller.
    ///
    /// A scenario with walls (a map) explores the map's ground (its free cells reachable
    /// from the starts) with the scenario's sensor and cells: by default line of sight and
    /// the geodesic partition (`docs/algorithm.md` sections 10-13).
    pub fn with_parts(scenario: &Scenario, mut parts: Parts) -> Result<Simulation> {
        let (region, _) = scenario.validate()?;
        let positions: Vec<Vec2> = scenario.robots.iter().map(|r| r.position).collect();
        let (truth, belief) = match &scenario.map {
            None => (
                Truth::KnownBorder,
                GridMap::for_region_shifted(&region, scenario.resolution, scenario.grid_offset)?,
            ),
            Some(m) => {
                let w = m
                    .map
                    .world_maps(&positions, Neighbourhood::Four)
                    .map_err(|e| e.renamed("starts", "robots.position"))?;
                (w.truth, w.belief)
            }
        };
        if belief.count_states().unknown == 0 {
            return Err(Error::param(
                "resolution",
                format!(
                    "no cell centre lies in the region at {} m: use a finer resolution",
                    scenario.resolution
                ),
            ));
        }
        let sensor: Box<dyn Sensor> = match parts.sensor.take() {
            Some(s) => s,
            None => default_sensor(scenario),
        };
        let world = World::new(
            truth,
            belief,
            scenario.density.clone(),
            scenario.neighbourhood,
            positions,
            scenario.robots.iter().map(|r| r.heading).collect(),
            EndLimits {
                max_iterations: scenario.max_iterations,
                stall_iterations: scenario.stall_iterations,
            },
            sensor.as_ref(),
        )?;
        parts.sensor = Some(sensor);
        if parts.partition.is_none() {
            parts.partition = Some(default_partition(scenario, region));
        }
        Simulation::with_world(scenario, world, parts)
    }

    /// A simulation of a world built by the caller (a map of its own, obstacles inside):
    /// the scenario gives the parameters (planner settings, speed, motion limits, the vision
    /// radius of the default sensor), `world` the truth, belief and robots. The caller's
    /// world has already sensed its start, with the sensor it was built with; pass the same
    /// one in `parts` (default: the ideal disc of the vision radius). The default partition
    /// is the convex Voronoi one of the scenario's region: a world with walls brings its own.
    pub fn with_world(scenario: &Scenario, world: World, parts: Parts) -> Result<Simulation> {
        let params = &scenario.controller;
        params.validate()?;
        let planner: Box<dyn Planner> = match parts.planner {
            Some(p) => p,
            None => crate::planners::build(scenario)?,
        };
        // A planner whose robots go their own way is not held in cells
        // ([`Planner::keeps_cells`], `docs/planners.md`).
        let mut limits = params.motion_limits();
        limits.stay_in_cell &= planner.keeps_cells();
        let sensor: Box<dyn Sensor> = parts.sensor.unwrap_or_else(|| default_sensor(scenario));
        let region = crate::geometry::ConvexRegion::new(&scenario.region)?;
        let mut world = world;
        world.set_contact_model(ContactModel {
            region: Some(region.clone()),
            radius: params.robot_radius,
        });
        if scenario.record_overlap && !world.track_seen_by_robot(sensor.as_ref()) {
            return Err(Error::param(
                "record_overlap",
                "needs a sensor that tells its footprint (Sensor::footprint)",
            ));
        }
        let partition = match parts.partition {
            Some(p) => p,
            None => default_partition(scenario, region),
        };
        Ok(Simulation {
            scenario: scenario.clone(),
            world,
            partition,
            planner,
            sensor,
            speed: params.speed,
            limits,
            partition_fresh: false,
            actions: Vec::new(),
            last_decision: None,
            profiling: false,
            last_times: None,
        })
    }

    /// Runs one iteration (the planner decides, the robots move and sense), unless the run
    /// has ended. Returns the end reason once the run is over. An error comes only from a
    /// planner of the caller's that failed or gave invalid actions; nothing moved then.
    pub fn step(&mut self) -> Result<Option<EndReason>> {
        Ok(self.step_unless_cancelled()?.flatten())
    }

    /// [`Simulation::step`], given up when `cancel` is set before the iteration's partition
    /// is done (the long part of a large map's step: its search looks at the flag, see
    /// [`crate::cancel`]): `Ok(None)` then, and nothing changed, so the next call runs the
    /// same iteration as if none had been cancelled. Otherwise `Ok(Some(end))` as `step`.
    pub fn step_or_cancel(
        &mut self,
        cancel: &std::sync::Arc<std::sync::atomic::AtomicBool>,
    ) -> Result<Option<Option<EndReason>>> {
        crate::cancel::with(cancel, || self.step_unless_cancelled())
    }

    /// Whether [`Simulation::step_or_cancel`] can give up inside a step: the partition's
    /// search looks at the cancel (the geodesic cells of a map with walls, whose step is
    /// the long one). For other partitions a step gives up only before it starts.
    pub fn cancels_inside_steps(&self) -> bool {
        !self.partition.is_euclidean()
    }

    fn step_unless_cancelled(&mut self) -> Result<Option<Option<EndReason>>> {
        if let Some(end) = self.world.end_reason() {
            return Ok(Some(Some(end)));
        }
        let mut clock = Clock::start(self.profiling);
        self.refresh_partition();
        if crate::cancel::requested() {
            // The partition may be cut short: computed again by the next call.
            self.partition_fresh = false;
            return Ok(None);
        }
        let (owners, partition_time, ownership_time) = self.cells_and_owners(&mut clock);
        let world = &self.world;
        let view = view_of(world, self.partition.as_ref(), self.speed, &owners);
        let mut actions = std::mem::take(&mut self.actions);
        let decide = std::time::Instant::now();
        let planned = self
            .planner
            .plan(&view, &mut actions)
            .and_then(|()| motion::check_actions(&mut actions, world.positions().len()));
        let decision_seconds = decide.elapsed().as_secs_f64();
        let heading_time = clock.lap();
        if let Err(e) = planned {
            self.actions = actions;
            return Err(e);
        }
        let end = self.advance(
            &actions,
            owners,
            &mut clock,
            [partition_time, ownership_time, heading_time],
            decision_seconds,
        );
        self.actions = actions;
        Ok(Some(end))
    }

    /// Runs one iteration with the robots' actions given (one per robot: a heading to drive
    /// along, or a point to drive toward), through the same motion law, sensing, frontier
    /// update and metrics as [`Simulation::step`]. Headings outside (-π, π] are wrapped.
    pub fn apply(&mut self, actions: &[Action]) -> Result<Option<EndReason>> {
        if let Some(end) = self.world.end_reason() {
            return Ok(Some(end));
        }
        let mut actions = actions.to_vec();
        motion::check_actions(&mut actions, self.world.positions().len())?;
        let mut clock = Clock::start(self.profiling);
        let (owners, partition_time, ownership_time) = self.cells_and_owners(&mut clock);
        Ok(self.advance(
            &actions,
            owners,
            &mut clock,
            [partition_time, ownership_time, 0.0],
            0.0,
        ))
    }

    /// The actions `planner` takes for the current state, without moving anything: the
    /// view [`Simulation::step`] gives its own planner (the partition of the current
    /// positions, the frontier owners), the actions checked as `step` checks them. A
    /// planner of the scenario's kind called once per iteration and its actions passed to
    /// [`Simulation::apply`] give the run of [`Simulation::step`] bit for bit (an expert
    /// policy for a learning agent, `docs/env.md`).
    pub fn decide_with(&mut self, planner: &mut dyn Planner) -> Result<Vec<Action>> {
        let (owners, _, _) = self.cells_and_owners(&mut Clock::start(false));
        let world = &self.world;
        let view = view_of(world, self.partition.as_ref(), self.speed, &owners);
        let mut actions = Vec::new();
        planner.plan(&view, &mut actions)?;
        motion::check_actions(&mut actions, world.positions().len())?;
        Ok(actions)
    }

    /// The world and the partition of its robots at their current positions (computed
    /// once per iteration, as [`Simulation::step`] would).
    pub fn world_and_partition(&mut self) -> (&World, &dyn Partition) {
        self.refresh_partition();
        (&self.world, self.partition.as_ref())
    }

    /// Speed, metres per iteration.
    pub fn speed(&self) -> f64 {
        self.speed
    }

    /// Runs until the run ends.
    pub fn run(&mut self) -> Result<EndReason> {
        loop {
            if let Some(end) = self.step()? {
                return Ok(end);
            }
        }
    }

    /// Runs at most `steps` iterations; returns the end reason if the run ended.
    pub fn run_for(&mut self, steps: usize) -> Result<Option<EndReason>> {
        for _ in 0..steps {
            if let Some(end) = self.step()? {
                return Ok(Some(end));
            }
        }
        Ok(self.world.end_reason())
    }

    /// The cells of the current positions and the owner of each frontier cell (last
    /// iteration's owners as hints), with the seconds each took.
    fn cells_and_owners(&mut self, clock: &mut Clock) -> (Vec<u32>, f64, f64) {
        self.refresh_partition();
        let partition_time = clock.lap();
        let world = &self.world;
        let owners = self.partition.assign(
            world.belief().spec(),
            world.frontier().cells(),
            Some(world.frontier_cache()),
        );
        (owners, partition_time, clock.lap())
    }

    /// The partition for the current positions (computed once per iteration).
    fn refresh_partition(&mut self) {
        if !self.partition_fresh {
            self.partition
                .update(self.world.belief(), self.world.positions());
            self.partition_fresh = true;
        }
    }

    /// The motion law, then the world's sensing and record.
    fn advance(
        &mut self,
        actions: &[Action],
        owners: Vec<u32>,
        clock: &mut Clock,
        [partition, ownership, heading]: [f64; 3],
        decision_seconds: f64,
    ) -> Option<EndReason> {
        let world = &self.world;
        let moves = motion::moves_in(
            actions,
            self.partition.as_ref(),
            world.headings(),
            self.speed,
        );
        let next = motion::next_positions(&moves, self.partition.as_ref(), &self.limits);
        let motion_time = clock.lap();
        // The cells stay with the partition ([`Simulation::cells`]): no copy per iteration.
        let decision = ControlDecision::new(&moves, next, Vec::new(), owners);
        let step = StepRecord {
            fallback: decision.fallback.iter().filter(|&&f| f).count(),
            unemployed: unemployed(&decision.owners, decision.next_positions.len()),
            decision_seconds,
        };
        let end = self.world.advance(
            &decision.next_positions,
            &decision.headings,
            Some(&decision.owners),
            step,
            self.sensor.as_ref(),
        );
        self.partition_fresh = false;
        if self.profiling {
            self.last_times = Some(PhaseTimes {
                partition,
                ownership,
                heading,
                motion: motion_time,
                sensing: clock.lap(),
            });
        }
        self.last_decision = Some(decision);
        end
    }

    /// Turns the timing of each phase of an iteration on or off (off by default: it costs a
    /// few clock reads per iteration). [`Simulation::last_phase_times`] has the result.
    pub fn set_profiling(&mut self, on: bool) {
        self.profiling = on;
    }

    /// Seconds per phase of the last iteration, if it ran with profiling on.
    pub fn last_phase_times(&self) -> Option<PhaseTimes> {
        self.last_times
    }

    /// Runs up to `steps` iterations (fewer if the run ends) with each phase timed; returns
    /// per iteration the phase times and the whole iteration's seconds. Profiling is off
    /// again afterwards, as it was before.
    pub fn profile(&mut self, steps: usize) -> Result<Vec<(PhaseTimes, f64)>> {
        let was = self.profiling;
        self.profiling = true;
        let mut rows = Vec::new();
        for _ in 0..steps {
            if self.end_reason().is_some() {
                break;
            }
            let start = std::time::Instant::now();
            if let Err(e) = self.step() {
                self.profiling = was;
                return Err(e);
            }
            let total = start.elapsed().as_secs_f64();
            if let Some(t) = self.last_times {
                rows.push((t, total));
            }
        }
        self.profiling = was;
        Ok(rows)
    }

    /// Marks as explored every cell within `radius` metres (the vision radius when `None`)
    /// of each of `points`: prior knowledge of the map, e.g. a benchmark's explored fraction
    /// or a map handed over from an earlier run. The explored cells are added to the current
    /// iteration's record; no iteration is run. Returns the number of cells newly explored.
    pub fn reveal(&mut self, points: &[Vec2], radius: Option<f64>) -> Result<usize> {
        let radius = radius.unwrap_or(self.scenario.vision_radius);
        self.world.reveal(points, radius)
    }

    /// Marks the cells with linear indices `cells` (row-major) as explored: a prior map of
    /// any shape ([`World::reveal_cells`]). Returns the number of cells newly explored.
    pub fn reveal_cells(&mut self, cells: &[u32]) -> Result<usize> {
        self.world.reveal_cells(cells)
    }

    /// The scenario being run.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }
    /// The world: truth, belief, robots and record.
    pub fn world(&self) -> &World {
        &self.world
    }
    /// The robots' belief of the map.
    pub fn grid(&self) -> &GridMap {
        self.world.belief()
    }
    /// The frontier cells, increasing linear index.
    pub fn frontier(&self) -> &crate::frontier::Frontier {
        self.world.frontier()
    }
    /// Current positions.
    pub fn positions(&self) -> &[Vec2] {
        self.world.positions()
    }
    /// Current headings.
    pub fn headings(&self) -> &[f64] {
        self.world.headings()
    }
    /// Iterations run so far.
    pub fn iteration(&self) -> usize {
        self.world.iteration()
    }
    /// Why the run ended, or `None` while it goes on.
    pub fn end_reason(&self) -> Option<EndReason> {
        self.world.end_reason()
    }
    /// Cells of the region (the ground to explore).
    pub fn cells_in_region(&self) -> usize {
        self.world.ground_cells()
    }
    /// The old name of [`Simulation::cells_in_region`] (the Python API's name); kept for one
    /// release.
    #[deprecated(note = "renamed `cells_in_region` (the Python API's name)")]
    pub fn region_cells(&self) -> usize {
        self.cells_in_region()
    }
    /// The decision of the last iteration (headings, targets, owners, fallback), if any ran;
    /// its `cells` are left empty ([`Simulation::cells`] has them).
    pub fn last_decision(&self) -> Option<&ControlDecision> {
        self.last_decision.as_ref()
    }
    /// The record so far.
    pub fn history(&self) -> &History {
        self.world.history()
    }
    /// Which robots were sent toward a target in the last iteration (DisCoverage: fell back
    /// to centroidal search); all false before the first iteration.
    pub fn fallback(&self) -> Vec<bool> {
        self.last_decision.as_ref().map_or_else(
            || vec![false; self.world.positions().len()],
            |d| d.fallback.clone(),
        )
    }

    /// The cells of the robots at their current positions (for the convex partition, the
    /// Voronoi polygons; empty for a partition not made of polygons).
    pub fn cells(&mut self) -> Vec<Cell> {
        self.refresh_partition();
        self.partition
            .polygons()
            .map(<[Cell]>::to_vec)
            .unwrap_or_default()
    }

    /// Owner of each current frontier cell (order of [`Simulation::frontier`]).
    pub fn frontier_owners(&mut self) -> Vec<u32> {
        self.refresh_partition();
        self.partition.assign(
            self.world.belief().spec(),
            self.world.frontier().cells(),
            None,
        )
    }

    /// The cells of the map (every cell not a known obstacle, as linear indices), their
    /// owners and each owner's path to it ([`Partition::paths`]: length and first vertex;
    /// `None` where no path reaches), for the robots at their current positions.
    pub fn paths(&mut self) -> CellPaths {
        self.refresh_partition();
        let belief = self.world.belief();
        let cells: Vec<u32> = belief
            .states()
            .iter()
            .enumerate()
            .filter(|(_, &s)| s != crate::grid::state::OBSTACLE)
            .map(|(k, _)| k as u32)
            .collect();
        let owners = self.partition.assign(belief.spec(), &cells, None);
        let paths = self.partition.paths(belief.spec(), &cells, &owners);
        CellPaths {
            cells,
            owners,
            paths,
        }
    }

    /// The truth's state of every cell (`FREE` or `OBSTACLE`): with a known border (the
    /// paper's case), the cells not obstacles in the initial belief are free.
    pub fn truth_states(&self) -> Vec<u8> {
        match self.world.truth() {
            Truth::Map(map) => map.states().to_vec(),
            // Sensing a known border reveals free cells only: the obstacles known now
            // are the border known at the start.
            Truth::KnownBorder => self
                .world
                .belief()
                .states()
                .iter()
                .map(|&s| {
                    if s == crate::grid::state::OBSTACLE {
                        s
                    } else {
                        crate::grid::state::FREE
                    }
                })
                .collect(),
        }
    }

    /// `phi(q) A` of each current frontier cell (order of [`Simulation::frontier`]), A the
    /// cell area: the weights of the objective.
    pub fn frontier_weights(&self) -> Vec<f64> {
        self.world.frontier_weights()
    }

    /// The grid geometry.
    pub fn spec(&self) -> &GridSpec {
        self.world.belief().spec()
    }

    /// The run's record, without the map.
    pub fn into_record(self) -> RunRecord {
        let summary = self.summary();
        RunRecord {
            summary,
            cells_in_region: self.world.ground_cells(),
            history: self.world.into_history(),
            scenario: self.scenario,
        }
    }

    /// The summary figures of the run so far.
    pub fn summary(&self) -> Summary {
        self.world.summary(self.scenario.time_optimal_rate())
    }
}

/// What a planner sees of `world`: its belief, frontier and robots, the cells of
/// `partition` and the frontier cells' `owners` in it ([`Simulation::step`] and
/// [`Simulation::decide_with`] give their planners the same view).
fn view_of<'a>(
    world: &'a World,
    partition: &'a dyn Partition,
    speed: f64,
    owners: &'a [u32],
) -> View<'a> {
    View {
        belief: world.belief(),
        frontier: world.frontier().cells(),
        cache: Some(world.frontier_cache()),
        owners,
        positions: world.positions(),
        headings: world.headings(),
        density: world.density(),
        partition,
        speed,
    }
}

/// Robots that own none of the frontier cells (`owners`: the owner of each).
fn unemployed(owners: &[u32], robots: usize) -> usize {
    let mut employed = vec![false; robots];
    for &o in owners {
        if let Some(e) = employed.get_mut(o as usize) {
            *e = true;
        }
    }
    employed.iter().filter(|&&e| !e).count()
}

/// Lap times, or nothing at all when not profiling.
struct Clock(Option<std::time::Instant>);

impl Clock {
    fn start(on: bool) -> Clock {
        Clock(on.then(std::time::Instant::now))
    }
    fn lap(&mut self) -> f64 {
        match &mut self.0 {
            Some(last) => {
                let now = std::time::Instant::now();
                let dt = (now - *last).as_secs_f64();
                *last = now;
                dt
            }
            None => 0.0,
        }
    }
}

/// The scenario's sensor ([`Scenario::sensor_kind`]) with its vision radius.
fn default_sensor(scenario: &Scenario) -> Box<dyn Sensor> {
    let (radius, rule) = (scenario.vision_radius, scenario.sensing_rule);
    match scenario.sensor_kind() {
        SensorKind::Disc => Box::new(DiscSensor { radius, rule }),
        SensorKind::LineOfSight => Box::new(LosSensor { radius, rule }),
    }
}

/// The scenario's cells ([`Scenario::cell_kind`]): convex Voronoi cells of `region`, or
/// geodesic cells in it (obstacle polygons, no walls) or on the map's own rectangle, with
/// the scenario's path space and the robot radius as clearance.
fn default_partition(scenario: &Scenario, region: ConvexRegion) -> Box<dyn Partition> {
    let options = GeodesicOptions {
        known_only: scenario.paths == PathSpace::KnownFree,
        clearance: scenario.controller.robot_radius,
    };
    match (scenario.cell_kind(), &scenario.map) {
        (CellKind::Convex, _) => Box::new(ConvexPartition::new(region)),
        (CellKind::Geodesic, Some(m)) if !m.in_region() => {
            Box::new(GeodesicPartition::new(options))
        }
        (CellKind::Geodesic, _) => Box::new(GeodesicPartition::in_region(region, options)),
    }
}
