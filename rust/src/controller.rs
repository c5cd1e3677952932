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
use crate::grid::{state, GridMap, GridSpec};
use crate::motion::{self, Move};
use crate::objective::{HeadingMode, RobotObjective};
use crate::partition::{
    Cell, ConvexPartition, GeodesicOptions, GeodesicPartition, MotionLimits, Partition,
    PARALLEL_MIN_ROBOTS,
};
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
pub struct ControlDecision {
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
    /// Whether the decision was made on geodesic cells ([`CellModel`]; `cells` is then
    /// empty: geodesic cells are sets of grid cells, not polygons).
    pub geodesic: bool,
    /// Where a [`Controller::decide`] spent its time (zero for other decisions).
    pub times: DecisionTimes,
}

/// The old name of [`ControlDecision`], the name the Python API has always used; kept for
/// one release.
#[deprecated(note = "renamed `ControlDecision` (the Python class's name)")]
pub type Decision = ControlDecision;

/// Wall-clock seconds of each phase of a [`Controller::decide`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DecisionTimes {
    /// Checks, and the choice of cells (a pass over the region's rows for `Auto`).
    pub check: f64,
    /// The partition's update for the positions.
    pub partition: f64,
    /// The owners of the frontier cells.
    pub ownership: f64,
    /// The planner: heading search, apparent points, centroids.
    pub heading: f64,
    /// The motion law, and the targets.
    pub motion: f64,
}

impl ControlDecision {
    /// The decision made of `moves`, the positions they lead to, the cells and the owners.
    pub fn new(
        moves: &[Move],
        next_positions: Vec<Vec2>,
        cells: Vec<Cell>,
        owners: Vec<u32>,
    ) -> Self {
        ControlDecision {
            headings: moves.iter().map(|m| m.heading).collect(),
            fallback: moves.iter().map(|m| m.to_target).collect(),
            targets: moves.iter().map(|m| m.target).collect(),
            next_positions,
            cells,
            owners,
            geodesic: false,
            times: DecisionTimes::default(),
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

/// Which cells a [`Controller`] decides on (`docs/algorithm.md` sections 4 and 11).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum CellModel {
    /// Geodesic where something inside the region blocks a path (an occupied cell, and with
    /// [`PathModel::KnownFree`] an unknown one), else convex: where nothing blocks, the
    /// geodesic cells are the convex ones, and the convex decision is the paper's, bit for
    /// bit.
    #[default]
    Auto,
    /// The convex Euclidean Voronoi cells of the region, walls or not (the paper's model:
    /// occupied cells are left out of the centroid, but cells and motion ignore them).
    Convex,
    /// [`GeodesicPartition::in_region`]: cells by shortest paths around the occupied cells,
    /// the objective on paths, motion that never enters an occupied or unknown cell.
    Geodesic,
}

impl CellModel {
    /// The model of its name: `"auto"`, `"convex"` or `"geodesic"`.
    pub fn from_name(name: &str) -> Result<Self> {
        match name {
            "auto" => Ok(CellModel::Auto),
            "convex" => Ok(CellModel::Convex),
            "geodesic" => Ok(CellModel::Geodesic),
            other => Err(Error::param(
                "partition",
                format!("must be 'auto', 'convex' or 'geodesic', got {other:?}"),
            )),
        }
    }

    /// The name, as [`CellModel::from_name`] reads it.
    pub fn name(self) -> &'static str {
        match self {
            CellModel::Auto => "auto",
            CellModel::Convex => "convex",
            CellModel::Geodesic => "geodesic",
        }
    }
}

/// Through which cells the geodesic paths run ([`GeodesicOptions::known_only`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum PathModel {
    /// Unknown cells count as free (the freespace assumption): only occupied cells block.
    #[default]
    Freespace,
    /// Only known free cells carry a path (a frontier cell is still a path's end).
    KnownFree,
}

impl PathModel {
    /// The model of its name: `"freespace"` or `"known-free"`.
    pub fn from_name(name: &str) -> Result<Self> {
        match name {
            "freespace" => Ok(PathModel::Freespace),
            "known-free" => Ok(PathModel::KnownFree),
            other => Err(Error::param(
                "paths",
                format!("must be 'freespace' or 'known-free', got {other:?}"),
            )),
        }
    }

    /// The name, as [`PathModel::from_name`] reads it.
    pub fn name(self) -> &'static str {
        match self {
            PathModel::Freespace => "freespace",
            PathModel::KnownFree => "known-free",
        }
    }
}

/// DisCoverage's decision rule over a fixed convex region and density, for a robot stack
/// that brings its own map: partition, planner and motion law in one call.
///
/// On a map with occupied cells inside the region it decides on geodesic cells (by default,
/// [`CellModel::Auto`]; `docs/algorithm.md` section 13, "The Controller"): robots are sent
/// around walls, never into them nor into unknown cells.
#[derive(Debug)]
pub struct Controller {
    region: ConvexRegion,
    density: Density,
    planner: DisCoverage,
    cells: CellModel,
    paths: PathModel,
    /// The geodesic partition of the last decision, kept for the next one on a grid of the
    /// same geometry: its per-grid set-up (which cells lie in the region) is then not
    /// redone. A decision takes it out (another decision at the same time builds its own),
    /// so results never depend on it: every update relabels the whole map.
    geodesic: std::sync::Mutex<Option<GeodesicPartition>>,
}

impl Clone for Controller {
    fn clone(&self) -> Self {
        Controller {
            region: self.region.clone(),
            density: self.density.clone(),
            planner: self.planner.clone(),
            cells: self.cells,
            paths: self.paths,
            geodesic: std::sync::Mutex::new(None),
        }
    }
}

impl Controller {
    /// A controller for `region` with `density`, parameters validated; cells
    /// [`CellModel::Auto`], paths [`PathModel::Freespace`].
    pub fn new(region: ConvexRegion, density: Density, params: ControllerParams) -> Result<Self> {
        let planner = DisCoverage::new(params)?;
        density.validate()?;
        Ok(Controller {
            region,
            density,
            planner,
            cells: CellModel::default(),
            paths: PathModel::default(),
            geodesic: std::sync::Mutex::new(None),
        })
    }

    /// The controller deciding on `cells`.
    pub fn with_cells(mut self, cells: CellModel) -> Self {
        self.cells = cells;
        self
    }

    /// The controller whose geodesic paths run through `paths`.
    pub fn with_paths(mut self, paths: PathModel) -> Self {
        self.paths = paths;
        self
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

    /// Which cells the controller decides on.
    pub fn cells(&self) -> CellModel {
        self.cells
    }

    /// Through which cells its geodesic paths run.
    pub fn paths(&self) -> PathModel {
        self.paths
    }

    /// The options of its geodesic partition: `known_only` from the path model, the
    /// clearance at corners the robot radius.
    pub fn geodesic_options(&self) -> GeodesicOptions {
        GeodesicOptions {
            known_only: self.paths == PathModel::KnownFree,
            clearance: self.params().robot_radius,
        }
    }

    /// Whether a decision on `grid` uses geodesic cells: always or never for a fixed model;
    /// for [`CellModel::Auto`], when a cell inside the region blocks paths (an `OBSTACLE`
    /// cell whose centre lies in the region; with [`PathModel::KnownFree`] also an unknown
    /// or frontier cell). One pass over the region's rows of the grid at most, a byte
    /// search in each (it stops at the first such cell).
    pub fn is_geodesic_on(&self, grid: &GridMap) -> bool {
        match self.cells {
            CellModel::Convex => false,
            CellModel::Geodesic => true,
            CellModel::Auto => blocks_in_region(grid, &self.region, self.paths),
        }
    }

    /// Decides headings and moves for robots at `positions` with previous `headings`, on
    /// `grid` whose frontier cells are `frontier` (increasing linear index).
    ///
    /// Positions must be finite, distinct and inside the region; headings finite. On
    /// geodesic cells ([`Controller::is_geodesic_on`]) every robot must also stand in a
    /// known free cell of the grid. Then no next position lies in an occupied or unknown
    /// cell (with a robot radius, no robot's disc overlaps one, if none did before), and
    /// no target either: the target of a heading is where the step ends (a full step
    /// ahead may lie in a wall), and a centroid target outside the known free cells (or
    /// too close to them for the robot's disc) gives way to the step's end too.
    pub fn decide(
        &self,
        grid: &GridMap,
        frontier: &[u32],
        positions: &[Vec2],
        headings: &[f64],
    ) -> Result<ControlDecision> {
        let mut clock = Clock::start();
        validate_robots(&self.region, positions, headings)?;
        self.density.validate_for(grid.spec())?;
        if !self.is_geodesic_on(grid) {
            let check = clock.lap();
            let mut partition = ConvexPartition::new(self.region.clone());
            let mut d = self.decide_on(
                &mut partition,
                grid,
                frontier,
                positions,
                headings,
                &mut clock,
            )?;
            d.cells = partition.take_cells();
            d.times.check = check;
            d.times.motion += clock.lap();
            return Ok(d);
        }
        validate_on_grid(grid, positions)?;
        let check = clock.lap();
        // `try_lock`, never waiting: a decision running at the same time (or a lock held
        // across a fork) only means a partition built afresh.
        let cached = self
            .geodesic
            .try_lock()
            .map(|mut c| c.take())
            .unwrap_or_default();
        let options = self.geodesic_options();
        let mut partition = cached
            .filter(|g| g.options() == options)
            .unwrap_or_else(|| GeodesicPartition::in_region(self.region.clone(), options));
        let decided = self.decide_on(
            &mut partition,
            grid,
            frontier,
            positions,
            headings,
            &mut clock,
        );
        if let Ok(mut c) = self.geodesic.try_lock() {
            *c = Some(partition);
        }
        let mut d = decided?;
        let radius = self.params().robot_radius;
        for (i, m) in d.targets.iter_mut().enumerate() {
            if !d.fallback[i] || !stands_clear(grid, *m, radius) {
                *m = d.next_positions[i];
            }
        }
        d.geodesic = true;
        d.times.check = check;
        d.times.motion += clock.lap();
        Ok(d)
    }

    /// Partition, ownership, planner and motion law on `partition`.
    fn decide_on(
        &self,
        partition: &mut dyn Partition,
        grid: &GridMap,
        frontier: &[u32],
        positions: &[Vec2],
        headings: &[f64],
        clock: &mut Clock,
    ) -> Result<ControlDecision> {
        partition.update(grid, positions);
        let partition_time = clock.lap();
        let owners = partition.assign(grid.spec(), frontier, None);
        let ownership = clock.lap();
        let params = self.planner.params();
        let view = View {
            belief: grid,
            frontier,
            cache: None,
            owners: &owners,
            positions,
            headings,
            density: &self.density,
            partition: &*partition,
            speed: params.speed,
        };
        let mut actions = Vec::with_capacity(positions.len());
        self.planner.clone().plan(&view, &mut actions)?;
        let heading = clock.lap();
        let moves = motion::moves_in(&actions, &*partition, headings, params.speed);
        let next = motion::next_positions(&moves, &*partition, &params.motion_limits());
        let mut d = ControlDecision::new(&moves, next, Vec::new(), owners);
        d.times = DecisionTimes {
            check: 0.0,
            partition: partition_time,
            ownership,
            heading,
            motion: clock.lap(),
        };
        Ok(d)
    }
}

/// Laps of a wall clock.
struct Clock(std::time::Instant);

impl Clock {
    fn start() -> Clock {
        Clock(std::time::Instant::now())
    }

    /// Seconds since the start or the last lap.
    fn lap(&mut self) -> f64 {
        let now = std::time::Instant::now();
        let seconds = (now - self.0).as_secs_f64();
        self.0 = now;
        seconds
    }
}

/// Whether a cell of `grid` whose centre lies in `region` blocks paths under `paths`: an
/// `OBSTACLE` cell, and for [`PathModel::KnownFree`] an `UNKNOWN` or `FRONTIER` one too.
fn blocks_in_region(grid: &GridMap, region: &ConvexRegion, paths: PathModel) -> bool {
    let spec = grid.spec();
    let blocks =
        |s: u8| s == state::OBSTACLE || (paths == PathModel::KnownFree && s != state::FREE);
    (0..spec.ny).any(|iy| {
        let row = &grid.states()[iy * spec.nx..(iy + 1) * spec.nx];
        let runs = spec.region_row(region, iy);
        let tested = |r: std::ops::Range<usize>| {
            r.into_iter()
                .any(|ix| blocks(row[ix]) && region.contains(spec.centre_of(ix, iy)))
        };
        // The sure run in words of 64 cells, each reduced without a branch (vectorised).
        tested(runs.candidates.start..runs.inside.start)
            || row[runs.inside.clone()]
                .chunks(64)
                .any(|w| w.iter().fold(0u8, |a, &s| a | u8::from(blocks(s))) != 0)
            || tested(runs.inside.end..runs.candidates.end)
    })
}

/// The cell of `p` in `spec`, if `p` lies on the grid.
fn cell_of(spec: &GridSpec, p: Vec2) -> Option<(usize, usize)> {
    let g = (p - spec.origin) / spec.resolution;
    (g.x >= 0.0 && g.y >= 0.0 && g.x < spec.nx as f64 && g.y < spec.ny as f64).then(|| {
        (
            (g.x as usize).min(spec.nx - 1),
            (g.y as usize).min(spec.ny - 1),
        )
    })
}

/// Checks that every robot stands in a known free cell of `grid`: its paths start there,
/// and the motion never enters an occupied or unknown cell (a robot in one could not move
/// at all).
fn validate_on_grid(grid: &GridMap, positions: &[Vec2]) -> Result<()> {
    let spec = grid.spec();
    for (i, &p) in positions.iter().enumerate() {
        let Some((ix, iy)) = cell_of(spec, p) else {
            return Err(Error::param(
                "positions",
                format!(
                    "robot {i} at ({}, {}) is outside the occupancy grid: with geodesic cells \
                     every robot must stand in a known free cell",
                    p.x, p.y
                ),
            ));
        };
        let what = match grid.state(iy * spec.nx + ix) {
            state::FREE => continue,
            state::OBSTACLE => "an occupied cell",
            _ => "an unknown cell",
        };
        return Err(Error::param(
            "positions",
            format!(
                "robot {i} at ({}, {}) is in {what} (column {ix}, row {iy}) of the occupancy \
                 grid: with geodesic cells every robot must stand in a known free cell",
                p.x, p.y
            ),
        ));
    }
    Ok(())
}

/// Whether a robot of `radius` at `p` stands in known free cells only: the cell of `p` is
/// `FREE`, and with a radius every cell its disc overlaps (the open disc against each
/// cell's square, the motion cut's rule).
fn stands_clear(grid: &GridMap, p: Vec2, radius: f64) -> bool {
    let spec = grid.spec();
    let free = |ix: i64, iy: i64| {
        ix >= 0
            && iy >= 0
            && (ix as usize) < spec.nx
            && (iy as usize) < spec.ny
            && grid.state(iy as usize * spec.nx + ix as usize) == state::FREE
    };
    let Some((cx, cy)) = cell_of(spec, p) else {
        return false;
    };
    if !free(cx as i64, cy as i64) {
        return false;
    }
    if radius <= 0.0 {
        return true;
    }
    let g = (p - spec.origin) / spec.resolution;
    let rho = radius / spec.resolution;
    let (x0, x1) = ((g.x - rho).floor() as i64, (g.x + rho).floor() as i64);
    let (y0, y1) = ((g.y - rho).floor() as i64, (g.y + rho).floor() as i64);
    (y0..=y1).all(|y| {
        (x0..=x1).all(|x| {
            let dx = (x as f64 - g.x).max(0.0).max(g.x - (x + 1) as f64);
            let dy = (y as f64 - g.y).max(0.0).max(g.y - (y + 1) as f64);
            dx * dx + dy * dy >= rho * rho || free(x, y)
        })
    })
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
