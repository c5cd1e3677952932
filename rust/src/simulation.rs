//! The exploration loop of Algorithm 1: decide -> move -> sense, with metrics per iteration.

use crate::controller::{Controller, Decision, FrontierCache, PhaseTimes};
use crate::error::Result;
use crate::frontier::Frontier;
use crate::geometry::Vec2;
use crate::grid::{GridMap, StateCounts};
use crate::scenario::Scenario;
use crate::sensing::{DiscSensor, Sensor};

/// Why a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EndReason {
    /// No unknown cell of the region is left.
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

/// What one iteration did. Index 0 of a [`History`] describes the start: its
/// `newly_explored` counts the cells of the initial sensing, its `fallback_robots` is 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IterationMetrics {
    /// Explored (free) cells over the cells of the region, after sensing.
    pub explored_fraction: f64,
    /// Explored cells, after sensing.
    pub explored_cells: usize,
    /// Cells that became free in this iteration's sensing.
    pub newly_explored: usize,
    /// Frontier cells after sensing.
    pub frontier_cells: usize,
    /// Robots that fell back to centroidal search in this iteration's decision.
    pub fallback_robots: usize,
    /// Smallest distance between two robots after the move (infinite for one robot).
    pub min_distance: f64,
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
    /// First iteration at which 90 / 95 / 98 / 100 % of the region was explored.
    pub iterations_to: [(u32, Option<usize>); 4],
    /// Mean newly explored cells per iteration (iterations 1..=K).
    pub mean_newly_explored: f64,
    /// The paper's time-optimal rate 2 N v r / A, cells per iteration.
    pub time_optimal_rate: f64,
    /// Distance travelled by each robot, metres.
    pub path_lengths: Vec<f64>,
    /// Smallest distance between two robots over the run, metres (infinite for one robot).
    pub min_distance: f64,
}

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
    /// Cells of the region.
    pub region_cells: usize,
}

/// One exploration run (Algorithm 1 of the paper).
pub struct Simulation {
    scenario: Scenario,
    controller: Controller,
    sensor: DiscSensor,
    grid: GridMap,
    frontier: Frontier,
    /// Weight and last owner of each frontier cell, aligned with `frontier.cells()`.
    cache: Vec<FrontierCache>,
    positions: Vec<Vec2>,
    headings: Vec<f64>,
    region_cells: usize,
    free_cells: usize,
    unknown_cells: usize,
    iteration: usize,
    stalled_for: u64,
    end: Option<EndReason>,
    history: History,
    last_decision: Option<Decision>,
    revealed: Vec<u32>,
    profiling: bool,
    last_times: Option<PhaseTimes>,
}

impl Simulation {
    /// Sets up a run: validates the scenario, builds the grid and senses at the start
    /// positions (S(0)).
    pub fn new(scenario: &Scenario) -> Result<Simulation> {
        let (region, _) = scenario.validate()?;
        let mut grid = GridMap::for_region(&region, scenario.resolution)?;
        // Nothing is explored yet (the grid holds only unknown and obstacle cells).
        let mut frontier = Frontier::empty(scenario.neighbourhood);
        let StateCounts {
            unknown, obstacle, ..
        } = grid.count_states();
        let region_cells = grid.states().len() - obstacle;
        if region_cells == 0 {
            return Err(crate::Error::param(
                "resolution",
                format!(
                    "no cell centre lies in the region at {} m: use a finer resolution",
                    scenario.resolution
                ),
            ));
        }
        let controller = Controller::new(
            region,
            scenario.density.clone(),
            scenario.controller.clone(),
        )?;
        let sensor = DiscSensor {
            radius: scenario.vision_radius,
        };
        let positions: Vec<Vec2> = scenario.robots.iter().map(|r| r.position).collect();
        let headings: Vec<f64> = scenario.robots.iter().map(|r| r.heading).collect();
        let mut revealed = Vec::new();
        for &p in &positions {
            sensor.sense(&mut grid, p, &mut revealed);
        }
        let spec = *grid.spec();
        let new_entry = |c: u32| controller.cache_entry(&spec, c);
        let mut cache: Vec<FrontierCache> =
            frontier.cells().iter().map(|&c| new_entry(c)).collect();
        frontier.update_with(&mut grid, &revealed, &mut cache, &new_entry);
        let mut sim = Simulation {
            scenario: scenario.clone(),
            controller,
            sensor,
            grid,
            frontier,
            cache,
            positions,
            headings,
            region_cells,
            free_cells: revealed.len(),
            unknown_cells: unknown - revealed.len(),
            iteration: 0,
            stalled_for: 0,
            end: None,
            history: History::default(),
            last_decision: None,
            revealed,
            profiling: false,
            last_times: None,
        };
        let initial = sim.free_cells;
        sim.record(initial, 0);
        sim.end = sim.check_end();
        Ok(sim)
    }

    /// Runs one iteration (decide, move, sense), unless the run has ended. Returns the end
    /// reason once the run is over.
    pub fn step(&mut self) -> Option<EndReason> {
        if self.end.is_some() {
            return self.end;
        }
        let mut times = self.profiling.then(PhaseTimes::default);
        let decision = self.controller.decide_unchecked(
            &self.grid,
            self.frontier.cells(),
            Some(&self.cache),
            &self.positions,
            &self.headings,
            times.as_mut(),
        );
        let sensing_start = self.profiling.then(std::time::Instant::now);
        for (entry, &owner) in self.cache.iter_mut().zip(&decision.owners) {
            entry.owner = owner;
        }
        self.positions.clone_from(&decision.next_positions);
        self.headings.clone_from(&decision.headings);
        self.revealed.clear();
        for &p in &self.positions {
            self.sensor.sense(&mut self.grid, p, &mut self.revealed);
        }
        self.update_frontier();
        if let (Some(t), Some(start)) = (times.as_mut(), sensing_start) {
            t.sensing = start.elapsed().as_secs_f64();
        }
        self.last_times = times;
        let newly = self.revealed.len();
        self.free_cells += newly;
        self.unknown_cells -= newly;
        self.iteration += 1;
        self.stalled_for = if newly == 0 { self.stalled_for + 1 } else { 0 };
        let fallback = decision.fallback.iter().filter(|&&f| f).count();
        self.last_decision = Some(decision);
        self.record(newly, fallback);
        self.end = self.check_end();
        self.end
    }

    /// Runs until the run ends.
    pub fn run(&mut self) -> EndReason {
        loop {
            if let Some(end) = self.step() {
                return end;
            }
        }
    }

    /// Runs at most `steps` iterations; returns the end reason if the run ended.
    pub fn run_for(&mut self, steps: usize) -> Option<EndReason> {
        for _ in 0..steps {
            self.step()?;
        }
        self.end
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

    /// Marks as explored every cell within `radius` metres (the vision radius when `None`)
    /// of each of `points`: prior knowledge of the map, e.g. a benchmark's explored fraction
    /// or a map handed over from an earlier run. The explored cells are added to the current
    /// iteration's record; no iteration is run. Returns the number of cells newly explored.
    pub fn reveal(&mut self, points: &[Vec2], radius: Option<f64>) -> Result<usize> {
        if let Some(p) = points
            .iter()
            .find(|p| !(p.x.is_finite() && p.y.is_finite()))
        {
            return Err(crate::Error::param(
                "points",
                format!("({}, {}) is not finite", p.x, p.y),
            ));
        }
        let sensor = match radius {
            Some(r) if !(r.is_finite() && r >= 0.0) => {
                return Err(crate::Error::param(
                    "radius",
                    format!("must be finite and >= 0, got {r}"),
                ))
            }
            Some(r) => DiscSensor { radius: r },
            None => self.sensor,
        };
        self.revealed.clear();
        for &p in points {
            sensor.sense(&mut self.grid, p, &mut self.revealed);
        }
        self.update_frontier();
        let newly = self.revealed.len();
        self.free_cells += newly;
        self.unknown_cells -= newly;
        if let Some(m) = self.history.metrics.last_mut() {
            m.explored_cells = self.free_cells;
            m.explored_fraction = self.free_cells as f64 / self.region_cells.max(1) as f64;
            m.frontier_cells = self.frontier.len();
            m.newly_explored += newly;
        }
        if self.end.is_none() || self.end == Some(EndReason::Complete) {
            self.end = self.check_end();
        }
        Ok(newly)
    }

    /// The frontier (and its weights) after the cells in `self.revealed` turned free.
    fn update_frontier(&mut self) {
        let spec = *self.grid.spec();
        let controller = &self.controller;
        self.frontier
            .update_with(&mut self.grid, &self.revealed, &mut self.cache, &|c| {
                controller.cache_entry(&spec, c)
            });
    }

    fn check_end(&self) -> Option<EndReason> {
        if self.unknown_cells == 0 {
            Some(EndReason::Complete)
        } else if self.iteration as u64 >= self.scenario.max_iterations {
            Some(EndReason::MaxIterations)
        } else if self.stalled_for >= self.scenario.stall_iterations {
            Some(EndReason::Stalled)
        } else {
            None
        }
    }

    fn record(&mut self, newly: usize, fallback: usize) {
        self.history.metrics.push(IterationMetrics {
            explored_fraction: self.free_cells as f64 / self.region_cells.max(1) as f64,
            explored_cells: self.free_cells,
            newly_explored: newly,
            frontier_cells: self.frontier.len(),
            fallback_robots: fallback,
            min_distance: min_pairwise_distance(&self.positions),
        });
        self.history.positions.push(self.positions.clone());
        self.history.headings.push(self.headings.clone());
    }

    /// The scenario being run.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }
    /// The controller (region, density, parameters).
    pub fn controller(&self) -> &Controller {
        &self.controller
    }
    /// The map.
    pub fn grid(&self) -> &GridMap {
        &self.grid
    }
    /// The frontier cells, increasing linear index.
    pub fn frontier(&self) -> &Frontier {
        &self.frontier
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
    /// Cells of the region.
    pub fn region_cells(&self) -> usize {
        self.region_cells
    }
    /// The decision of the last iteration (cells, owners, fallback), if any ran.
    pub fn last_decision(&self) -> Option<&Decision> {
        self.last_decision.as_ref()
    }
    /// The record so far.
    pub fn history(&self) -> &History {
        &self.history
    }

    /// The Voronoi cells of the robots at their current positions.
    pub fn cells(&self) -> Vec<crate::partition::Cell> {
        crate::partition::voronoi_cells(self.controller.region(), &self.positions)
    }

    /// Owner of each current frontier cell (order of [`Simulation::frontier`]).
    pub fn frontier_owners(&self) -> Vec<u32> {
        let index = crate::partition::RobotIndex::new(&self.positions);
        let spec = self.grid.spec();
        self.frontier
            .cells()
            .iter()
            .map(|&c| index.nearest(spec.centre(c as usize)) as u32)
            .collect()
    }

    /// The run's record, without the map.
    pub fn into_record(self) -> RunRecord {
        let summary = self.summary();
        RunRecord {
            summary,
            region_cells: self.region_cells,
            history: self.history,
            scenario: self.scenario,
        }
    }

    /// The summary figures of the run so far.
    pub fn summary(&self) -> Summary {
        let m = &self.history.metrics;
        let first = |level: f64| {
            m.iter()
                .position(|r| r.explored_cells as f64 >= level * self.region_cells as f64 - 1e-9)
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
            time_optimal_rate: self.scenario.time_optimal_rate(),
            path_lengths,
            min_distance: m
                .iter()
                .map(|r| r.min_distance)
                .fold(f64::INFINITY, f64::min),
        }
    }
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
