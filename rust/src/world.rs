//! The world: the ground truth, the robots' shared belief of it (unknown, free, obstacle,
//! frontier), the robots, and the metrics of the run. It advances on given moves and knows
//! no policy: a [`crate::planner::Planner`] decides the moves, a [`Sensor`] reveals the
//! belief, and [`crate::simulation::Simulation`] ties the three together.
//!
//! Data flows one way through an iteration: the robots move to the positions given, each
//! senses in index order, the frontier is brought up to date from the cells revealed, and
//! the iteration's metrics are recorded.

use crate::density::Density;
use crate::error::{Error, Result};
use crate::frontier::{Frontier, FrontierCache};
use crate::geometry::Vec2;
use crate::grid::{GridMap, Neighbourhood, StateCounts};
use crate::metrics::{robot_contacts, wall_contacts, SeenByRobot};
use crate::sensing::{DiscSensor, Seen, Sensor, Truth};

/// Why a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EndReason {
    /// No unknown cell of the ground to explore is left.
    Complete,
    /// The iteration limit was reached first.
    MaxIterations,
    /// Nothing new was explored for `stall_iterations` iterations in a row.
    Stalled,
}

impl EndReason {
    /// `"complete"`, `"max_iterations"` or `"stalled"`.
    pub fn name(self) -> &'static str {
        match self {
            EndReason::Complete => "complete",
            EndReason::MaxIterations => "max_iterations",
            EndReason::Stalled => "stalled",
        }
    }
}

/// When a run stops short of complete exploration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EndLimits {
    /// Iterations at most.
    pub max_iterations: u64,
    /// Iterations in a row with nothing newly explored after which the run has stalled
    /// (at least 1).
    pub stall_iterations: u64,
}

/// What one iteration did. Index 0 of a [`History`] describes the start: its
/// `newly_explored` counts the cells of the initial sensing, its `fallback_robots` is 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IterationMetrics {
    /// Explored (free) cells over the cells of the ground to explore, after sensing.
    pub explored_fraction: f64,
    /// Explored cells, after sensing.
    pub explored_cells: usize,
    /// Cells that became free in this iteration's sensing.
    pub newly_explored: usize,
    /// Frontier cells after sensing.
    pub frontier_cells: usize,
    /// Robots sent toward a target point rather than along a heading in this iteration's
    /// decision (for DisCoverage: the robots that fell back to centroidal search).
    pub fallback_robots: usize,
    /// Smallest distance between two robots after the move (infinite for one robot).
    pub min_distance: f64,
    /// Robots whose cell held no frontier cell at this iteration's decision (Haumann's
    /// "unemployed" robots; 0 at the start).
    pub unemployed_robots: usize,
    /// Robots touching a wall after the move ([`crate::metrics::wall_contacts`]).
    pub wall_contacts: usize,
    /// Pairs of robots touching after the move ([`crate::metrics::robot_contacts`]).
    pub robot_contacts: usize,
}

/// What the caller of [`World::advance`] tells of the decision that made the move.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepRecord {
    /// Robots sent toward a target point rather than along a heading.
    pub fallback: usize,
    /// Robots whose cell held no frontier cell.
    pub unemployed: usize,
    /// Seconds the planner took to decide (0 for actions given from outside).
    pub decision_seconds: f64,
}

/// How contacts are told ([`World::set_contact_model`]): the robot radius, and the convex
/// outline the robots must stay in, where there is one (with it, robots closer than the
/// partition's least separation touch too: [`crate::partition::contact_distance`]).
#[derive(Clone, Debug, Default)]
pub struct ContactModel {
    /// The outline (a wall); `None`: the map's obstacle cells only.
    pub region: Option<crate::geometry::ConvexRegion>,
    /// Robot radius, metres (0: point robots).
    pub radius: f64,
}

/// Everything recorded over a run, one entry per iteration, index 0 the start.
#[derive(Clone, Debug, Default)]
pub struct History {
    /// Metrics per iteration.
    pub metrics: Vec<IterationMetrics>,
    /// Positions per iteration, `N` entries each.
    pub positions: Vec<Vec<Vec2>>,
    /// Headings per iteration, `N` entries each.
    pub headings: Vec<Vec<f64>>,
    /// Cells each robot newly explored per iteration, `N` entries each: a cell goes to the
    /// first robot, in index order, whose sensing revealed it, so each entry sums to the
    /// iteration's `newly_explored`.
    pub newly_by_robot: Vec<Vec<u32>>,
    /// Seconds the planner took per iteration (0 at the start and for actions given from
    /// outside): wall-clock time, the one record that differs between two runs of one
    /// scenario.
    pub decision_seconds: Vec<f64>,
    /// The cells a prior reveal ([`World::reveal`], [`World::reveal_cells`]) made known,
    /// as (iteration, linear cell index) in the order they were seen: the iteration is the
    /// one whose record took them (the reveal came after its sensing, before the next
    /// move). With the scenario, this is what replays a run that used a prior map.
    pub revealed: Vec<(usize, u32)>,
}

/// The figures a researcher reports for a run.
#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    /// Iterations run.
    pub iterations: usize,
    /// Why the run ended (`None` while it runs).
    pub end_reason: Option<EndReason>,
    /// Explored fraction at the end.
    pub explored_fraction: f64,
    /// First iteration at which 90 / 95 / 98 / 100 % of the ground was explored.
    pub iterations_to: [(u32, Option<usize>); 4],
    /// Mean newly explored cells per iteration (iterations 1..=K).
    pub mean_newly_explored: f64,
    /// The paper's time-optimal rate 2 N v r / A, cells per iteration.
    pub time_optimal_rate: f64,
    /// Distance travelled by each robot, metres.
    pub path_lengths: Vec<f64>,
    /// Smallest distance between two robots over the run, metres (infinite for one robot).
    pub min_distance: f64,
    /// Robot-iterations whose robot had no frontier cell in its cell, over all
    /// robot-iterations (iterations 1..=K; 0 before the first).
    pub unemployed_fraction: f64,
    /// Robot-iterations touching a wall, over the run (the start included).
    pub wall_contacts: usize,
    /// Robot pairs touching, summed over the iterations (the start included).
    pub robot_contacts: usize,
    /// Cells each robot saw with its own sensor, where the world tracks them
    /// ([`World::track_seen_by_robot`]).
    pub seen_by_robot: Option<Vec<usize>>,
    /// Cells any robot saw, where tracked.
    pub seen_cells: Option<usize>,
    /// The seen cells summed over the robots, over those any robot saw, minus 1, where
    /// tracked ([`crate::metrics::SeenByRobot::overlap`]).
    pub overlap: Option<f64>,
}

/// The truth, the belief and the robots of one run, and its record.
#[derive(Clone, Debug)]
pub struct World {
    truth: Truth,
    belief: GridMap,
    frontier: Frontier,
    /// Weight and last owner of each frontier cell, aligned with `frontier.cells()`.
    cache: Vec<FrontierCache>,
    density: Density,
    positions: Vec<Vec2>,
    headings: Vec<f64>,
    /// Cells of the ground to explore (free in the truth).
    ground_cells: usize,
    free_cells: usize,
    unknown_cells: usize,
    iteration: usize,
    stalled_for: u64,
    limits: EndLimits,
    end: Option<EndReason>,
    history: History,
    seen: Seen,
    contact: ContactModel,
    seen_by_robot: Option<SeenByRobot>,
    footprint: Vec<u32>,
}

impl World {
    /// A world whose robots start at `positions` with `headings` on the initial `belief`
    /// (its `OBSTACLE` cells are known from the start, every other cell is unknown); they
    /// sense once with `sensor` (S(0)) before the first iteration.
    ///
    /// With [`Truth::KnownBorder`] the ground to explore is every cell not an obstacle in
    /// `belief`; with [`Truth::Map`], the free cells of the map, which must have the
    /// belief's shape.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        truth: Truth,
        belief: GridMap,
        density: Density,
        neighbourhood: Neighbourhood,
        positions: Vec<Vec2>,
        headings: Vec<f64>,
        limits: EndLimits,
        sensor: &dyn Sensor,
    ) -> Result<World> {
        if positions.is_empty() {
            return Err(Error::param("positions", "needs at least one robot"));
        }
        if headings.len() != positions.len() {
            return Err(Error::param(
                "headings",
                format!(
                    "has {} entries for {} robots",
                    headings.len(),
                    positions.len()
                ),
            ));
        }
        if limits.stall_iterations == 0 {
            return Err(Error::param("stall_iterations", "must be at least 1"));
        }
        density.validate_for(belief.spec())?;
        // Nothing is explored yet: the belief holds only unknown and obstacle cells.
        let StateCounts {
            unknown,
            obstacle,
            free,
            frontier,
        } = belief.count_states();
        if free + frontier > 0 {
            return Err(Error::param(
                "belief",
                "must hold only unknown and obstacle cells at the start",
            ));
        }
        let ground_cells = match &truth {
            Truth::KnownBorder => belief.states().len() - obstacle,
            Truth::Map(map) => {
                if map.spec() != belief.spec() {
                    return Err(Error::param(
                        "truth",
                        "must have the shape and geometry of the belief",
                    ));
                }
                map.count_states().free
            }
        };
        let mut world = World {
            truth,
            frontier: Frontier::empty(neighbourhood),
            cache: Vec::new(),
            density,
            positions: Vec::new(),
            headings,
            ground_cells,
            free_cells: 0,
            unknown_cells: unknown,
            iteration: 0,
            stalled_for: 0,
            limits,
            end: None,
            history: History::default(),
            seen: Seen::default(),
            contact: ContactModel::default(),
            seen_by_robot: None,
            footprint: Vec::new(),
            belief,
        };
        world.positions = positions;
        let newly = world.sense(sensor);
        world.record(StepRecord::default(), newly);
        world.end = world.check_end();
        Ok(world)
    }

    /// Moves the robots to `positions` with `headings` (the caller ran the motion law),
    /// senses, updates the frontier and records the iteration. `owners` (aligned with the
    /// frontier before the move) are kept as the next ownership's hints; `step` tells of
    /// the decision. Does nothing once the run has ended.
    pub fn advance(
        &mut self,
        positions: &[Vec2],
        headings: &[f64],
        owners: Option<&[u32]>,
        step: StepRecord,
        sensor: &dyn Sensor,
    ) -> Option<EndReason> {
        if self.end.is_some() {
            return self.end;
        }
        debug_assert_eq!(positions.len(), self.positions.len());
        if let Some(owners) = owners {
            for (entry, &owner) in self.cache.iter_mut().zip(owners) {
                entry.owner = owner;
            }
        }
        self.positions.clear();
        self.positions.extend_from_slice(positions);
        self.headings.clear();
        self.headings.extend_from_slice(headings);
        let newly = self.sense(sensor);
        self.iteration += 1;
        let explored = newly.iter().map(|&k| k as usize).sum::<usize>();
        self.stalled_for = if explored == 0 {
            self.stalled_for + 1
        } else {
            0
        };
        self.record(step, newly);
        self.end = self.check_end();
        self.end
    }

    /// Tells contacts by `model` from now on, and tells the start's again when no
    /// iteration has run (worlds are built with point robots and no outline).
    pub fn set_contact_model(&mut self, model: ContactModel) {
        self.contact = model;
        if self.iteration == 0 {
            if let Some(m) = self.history.metrics.first_mut() {
                let (walls, pairs) = contacts(
                    &self.truth,
                    &self.belief,
                    &self.contact,
                    &self.positions,
                    m.min_distance,
                );
                m.wall_contacts = walls;
                m.robot_contacts = pairs;
            }
        }
    }

    /// Keeps, from now on, the cells each robot sees with `sensor` (its
    /// [`Sensor::footprint`]), for the overlap figures of [`Summary`]; called before the
    /// first iteration, it counts the start's sensing. Costs one footprint per robot and
    /// iteration (for line of sight, a traversal per cell of the disc) and memory that
    /// grows with the cells seen. Returns false, and keeps nothing, for a sensor without a
    /// footprint.
    pub fn track_seen_by_robot(&mut self, sensor: &dyn Sensor) -> bool {
        let mut tracker = SeenByRobot::new(self.belief.spec(), self.positions.len());
        let spec = *self.belief.spec();
        for (i, &p) in self.positions.iter().enumerate() {
            self.footprint.clear();
            if !sensor.footprint(&self.truth, &spec, p, &mut self.footprint) {
                self.seen_by_robot = None;
                return false;
            }
            tracker.add(i, &self.footprint);
        }
        self.seen_by_robot = Some(tracker);
        true
    }

    /// Marks as seen every cell within `radius` metres of each of `points` (an ideal disc
    /// sensor against the truth): prior knowledge of the map. The cells are added to the
    /// current iteration's record; no iteration is run. Returns the cells newly explored.
    ///
    /// A run that has ended takes no reveal (its end reason and last record would no longer
    /// describe it): an error.
    pub fn reveal(&mut self, points: &[Vec2], radius: f64) -> Result<usize> {
        self.check_not_ended("points")?;
        if let Some(p) = points
            .iter()
            .find(|p| !(p.x.is_finite() && p.y.is_finite()))
        {
            return Err(Error::param(
                "points",
                format!("({}, {}) is not finite", p.x, p.y),
            ));
        }
        if !(radius.is_finite() && radius >= 0.0) {
            return Err(Error::param(
                "radius",
                format!("must be finite and >= 0, got {radius}"),
            ));
        }
        let sensor = DiscSensor::new(radius);
        self.seen.clear();
        for &p in points {
            sensor.sense(&self.truth, &mut self.belief, p, &mut self.seen);
        }
        Ok(self.absorb_prior())
    }

    fn check_not_ended(&self, name: &str) -> Result<()> {
        match self.end {
            Some(end) => Err(Error::param(
                name,
                format!(
                    "the run has ended ({}): a prior map is revealed before the run ends",
                    end.name()
                ),
            )),
            None => Ok(()),
        }
    }

    /// The frontier and the current record after a prior reveal; the cells newly explored.
    fn absorb_prior(&mut self) -> usize {
        let newly = self.seen.free.len();
        let at = self.iteration;
        let seen = self.seen.free.iter().chain(&self.seen.obstacle);
        self.history.revealed.extend(seen.map(|&c| (at, c)));
        self.absorb_seen();
        if let Some(m) = self.history.metrics.last_mut() {
            m.explored_cells = self.free_cells;
            m.explored_fraction = self.free_cells as f64 / self.ground_cells.max(1) as f64;
            m.frontier_cells = self.frontier.len();
            m.newly_explored += newly;
        }
        self.end = self.check_end();
        newly
    }

    /// Marks the cells with linear indices `cells` as seen (each takes its state in the
    /// truth): a prior map of any shape. Like [`World::reveal`], the cells are added to the
    /// current iteration's record. Returns the cells newly explored.
    pub fn reveal_cells(&mut self, cells: &[u32]) -> Result<usize> {
        self.check_not_ended("cells")?;
        let len = self.belief.states().len();
        if let Some(&c) = cells.iter().find(|&&c| c as usize >= len) {
            return Err(Error::param(
                "cells",
                format!("index {c} is outside the grid of {len} cells"),
            ));
        }
        self.seen.clear();
        let states = self.belief.states_mut();
        for &c in cells {
            self.seen.see(&self.truth, states, c as usize);
        }
        Ok(self.absorb_prior())
    }

    /// Each robot senses in index order; returns the cells each newly explored.
    fn sense(&mut self, sensor: &dyn Sensor) -> Vec<u32> {
        self.seen.clear();
        let mut newly = Vec::with_capacity(self.positions.len());
        let spec = *self.belief.spec();
        for (i, &p) in self.positions.iter().enumerate() {
            let before = self.seen.free.len();
            sensor.sense(&self.truth, &mut self.belief, p, &mut self.seen);
            newly.push((self.seen.free.len() - before) as u32);
            if let Some(tracker) = &mut self.seen_by_robot {
                self.footprint.clear();
                sensor.footprint(&self.truth, &spec, p, &mut self.footprint);
                tracker.add(i, &self.footprint);
            }
        }
        self.absorb_seen();
        newly
    }

    /// The frontier, its weights and the counts after the cells in `self.seen` changed.
    fn absorb_seen(&mut self) {
        let spec = *self.belief.spec();
        let density = &self.density;
        self.frontier
            .update_with(&mut self.belief, &self.seen.free, &mut self.cache, &|c| {
                FrontierCache {
                    log_weight: density.log_weight(&spec, c),
                    owner: u32::MAX,
                }
            });
        self.free_cells += self.seen.free.len();
        self.unknown_cells -= self.seen.len();
    }

    fn check_end(&self) -> Option<EndReason> {
        if self.unknown_cells == 0 || self.free_cells >= self.ground_cells {
            Some(EndReason::Complete)
        } else if self.iteration as u64 >= self.limits.max_iterations {
            Some(EndReason::MaxIterations)
        } else if self.stalled_for >= self.limits.stall_iterations {
            Some(EndReason::Stalled)
        } else {
            None
        }
    }

    fn record(&mut self, step: StepRecord, newly_by_robot: Vec<u32>) {
        let min_distance = min_pairwise_distance(&self.positions);
        let (wall_contacts, robot_contacts) = contacts(
            &self.truth,
            &self.belief,
            &self.contact,
            &self.positions,
            min_distance,
        );
        self.history.metrics.push(IterationMetrics {
            explored_fraction: self.free_cells as f64 / self.ground_cells.max(1) as f64,
            explored_cells: self.free_cells,
            newly_explored: self.seen.free.len(),
            frontier_cells: self.frontier.len(),
            fallback_robots: step.fallback,
            min_distance,
            unemployed_robots: step.unemployed,
            wall_contacts,
            robot_contacts,
        });
        self.history.decision_seconds.push(step.decision_seconds);
        self.history.positions.push(self.positions.clone());
        self.history.headings.push(self.headings.clone());
        self.history.newly_by_robot.push(newly_by_robot);
    }

    /// The ground truth.
    pub fn truth(&self) -> &Truth {
        &self.truth
    }
    /// The robots' shared belief.
    pub fn belief(&self) -> &GridMap {
        &self.belief
    }
    /// The frontier cells of the belief, increasing linear index.
    pub fn frontier(&self) -> &Frontier {
        &self.frontier
    }
    /// What is kept of each frontier cell (order of [`World::frontier`]).
    pub fn frontier_cache(&self) -> &[FrontierCache] {
        &self.cache
    }
    /// `phi(q) A` of each frontier cell (order of [`World::frontier`]), A the cell area.
    pub fn frontier_weights(&self) -> Vec<f64> {
        self.cache.iter().map(|c| c.log_weight.exp()).collect()
    }
    /// The density phi.
    pub fn density(&self) -> &Density {
        &self.density
    }
    /// Current positions.
    pub fn positions(&self) -> &[Vec2] {
        &self.positions
    }
    /// Current headings.
    pub fn headings(&self) -> &[f64] {
        &self.headings
    }
    /// Iterations run so far.
    pub fn iteration(&self) -> usize {
        self.iteration
    }
    /// Why the run ended, or `None` while it goes on.
    pub fn end_reason(&self) -> Option<EndReason> {
        self.end
    }
    /// Cells of the ground to explore.
    pub fn ground_cells(&self) -> usize {
        self.ground_cells
    }
    /// Explored cells over the cells of the ground to explore.
    pub fn explored_fraction(&self) -> f64 {
        self.history
            .metrics
            .last()
            .map_or(0.0, |m| m.explored_fraction)
    }
    /// The record so far.
    pub fn history(&self) -> &History {
        &self.history
    }
    /// The record, leaving the world's empty.
    pub fn into_history(self) -> History {
        self.history
    }

    /// The summary figures of the run so far; `time_optimal_rate` is the scenario's
    /// `2 N v r / A`.
    pub fn summary(&self, time_optimal_rate: f64) -> Summary {
        let m = &self.history.metrics;
        let first = |level: f64| {
            m.iter()
                .position(|r| r.explored_cells as f64 >= level * self.ground_cells as f64 - 1e-9)
        };
        let mut path_lengths = vec![0.0; self.positions.len()];
        for w in self.history.positions.windows(2) {
            for (i, (a, b)) in w[0].iter().zip(&w[1]).enumerate() {
                path_lengths[i] += (b - a).norm();
            }
        }
        let newly: usize = m.iter().skip(1).map(|r| r.newly_explored).sum();
        Summary {
            iterations: self.iteration,
            end_reason: self.end,
            explored_fraction: m.last().map_or(0.0, |r| r.explored_fraction),
            iterations_to: [
                (90, first(0.90)),
                (95, first(0.95)),
                (98, first(0.98)),
                (100, first(1.0)),
            ],
            mean_newly_explored: if self.iteration > 0 {
                newly as f64 / self.iteration as f64
            } else {
                0.0
            },
            time_optimal_rate,
            path_lengths,
            min_distance: m
                .iter()
                .map(|r| r.min_distance)
                .fold(f64::INFINITY, f64::min),
            unemployed_fraction: if self.iteration > 0 {
                let idle: usize = m.iter().skip(1).map(|r| r.unemployed_robots).sum();
                idle as f64 / (self.iteration * self.positions.len()) as f64
            } else {
                0.0
            },
            wall_contacts: m.iter().map(|r| r.wall_contacts).sum(),
            robot_contacts: m.iter().map(|r| r.robot_contacts).sum(),
            seen_by_robot: self.seen_by_robot.as_ref().map(SeenByRobot::cells_by_robot),
            seen_cells: self.seen_by_robot.as_ref().map(SeenByRobot::union_cells),
            overlap: self.seen_by_robot.as_ref().map(SeenByRobot::overlap),
        }
    }
}

/// Robots touching a wall and pairs of robots touching, by `model`.
fn contacts(
    truth: &Truth,
    belief: &GridMap,
    model: &ContactModel,
    positions: &[Vec2],
    min_distance: f64,
) -> (usize, usize) {
    (
        wall_contacts(
            truth,
            belief.spec(),
            model.region.as_ref(),
            positions,
            model.radius,
        ),
        robot_contacts(
            positions,
            model.region.as_ref().map_or(2.0 * model.radius, |r| {
                crate::partition::contact_distance(r, model.radius)
            }),
            min_distance,
        ),
    )
}

/// Smallest distance between two of `points` (infinite for fewer than two): a sweep over
/// the points sorted by x, O(N log N) for spread-out robots.
pub fn min_pairwise_distance(points: &[Vec2]) -> f64 {
    let mut sorted: Vec<Vec2> = points.to_vec();
    sorted.sort_by(|a, b| a.x.total_cmp(&b.x));
    let mut best = f64::INFINITY;
    for i in 0..sorted.len() {
        for j in i + 1..sorted.len() {
            let dx = sorted[j].x - sorted[i].x;
            if dx >= best {
                break;
            }
            best = best.min((sorted[j] - sorted[i]).norm());
        }
    }
    best
}
