//! One decision for all robots: (map, positions, previous headings) -> headings and moves.
//!
//! This is the whole of DisCoverage between two sensing steps (Algorithm 1 of the paper,
//! `docs/algorithm.md` §4-8), usable on its own by a robot stack that brings its own map.
//! Data flows one way: partition -> ownership of frontier cells -> per-robot heading search
//! (in parallel) -> the move, cut short at the robot's motion region.

use rayon::prelude::*;

use crate::density::{Density, DensityBlock};
use crate::error::{Error, Result};
use crate::geometry::{distance_sq, ConvexRegion, HalfPlane, Vec2};
use crate::grid::{state, GridMap, GridSpec};
use crate::objective::{wrap_heading, HeadingMode, RobotObjective};
use crate::partition::{voronoi_cells_indexed, Cell, RobotIndex, PARALLEL_MIN_ROBOTS};

/// Frontier cells from which ownership is computed in parallel.
const PARALLEL_MIN_CELLS: usize = 16384;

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
    /// Whether each robot fell back to centroidal search (it owns no frontier cell).
    pub fallback: Vec<bool>,
    /// Where each robot is sent: the centroid target for a fallback robot, else one full
    /// step `p + v (cos delta, sin delta)` ahead.
    pub targets: Vec<Vec2>,
    /// Positions after the move, cut short at each robot's motion region.
    pub next_positions: Vec<Vec2>,
    /// The Voronoi cell of each robot.
    pub cells: Vec<Cell>,
    /// Owner of each frontier cell, in the order of the frontier list given.
    pub owners: Vec<u32>,
}

/// DisCoverage's decision rule over a fixed region and density.
#[derive(Clone, Debug)]
pub struct Controller {
    region: ConvexRegion,
    density: Density,
    params: ControllerParams,
}

impl Controller {
    /// A controller for `region` with `density`, parameters validated.
    pub fn new(region: ConvexRegion, density: Density, params: ControllerParams) -> Result<Self> {
        params.validate()?;
        density.validate()?;
        Ok(Controller {
            region,
            density,
            params,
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
        &self.params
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
        Ok(self.decide_unchecked(grid, frontier, None, positions, headings, None))
    }

    /// The cache entry of a cell that just joined the frontier: its weight, no owner yet.
    pub fn cache_entry(&self, spec: &GridSpec, cell: u32) -> FrontierCache {
        FrontierCache {
            log_weight: self.log_weight(spec, cell),
            owner: u32::MAX,
        }
    }

    /// `ln(phi(q) A)` of the cell with linear index `cell` (A the cell area; minus infinity
    /// where phi is 0): the weight of a frontier cell in the objective, in log form.
    pub fn log_weight(&self, spec: &GridSpec, cell: u32) -> f64 {
        let q = spec.centre(cell as usize);
        // ln phi + ln A: the product itself could overflow for a huge phi or cell.
        self.density.at_cell(q, cell as usize).ln() + 2.0 * spec.resolution.ln()
    }

    /// [`Controller::decide`] without the input checks, for the simulation loop whose
    /// positions are valid by construction.
    pub(crate) fn decide_unchecked(
        &self,
        grid: &GridMap,
        frontier: &[u32],
        cache: Option<&[FrontierCache]>,
        positions: &[Vec2],
        headings: &[f64],
        times: Option<&mut PhaseTimes>,
    ) -> Decision {
        let mut clock = Clock::start(times.is_some());
        let index = RobotIndex::new(positions);
        let cells = voronoi_cells_indexed(&self.region, &index);
        let partition = clock.lap();
        let spec = grid.spec();
        let n = positions.len();

        // Ownership: each frontier cell to its nearest robot (ties: lowest index). Cells
        // come in index order, so a run of them usually shares its owner: the previous
        // owner is confirmed against its Voronoi neighbours alone, the full search is the
        // fallback.
        let owners_of = |base: usize, chunk: &[u32]| -> Vec<u32> {
            // The owners met most recently (a row crosses the frontiers of a few robots).
            let mut recent = [usize::MAX; 4];
            chunk
                .iter()
                .enumerate()
                .map(|(k, &c)| {
                    let q = spec.centre(c as usize);
                    // Robots move little: last iteration's owner usually still holds.
                    if let Some(hint) = cache.map(|c| c[base + k].owner as usize) {
                        if hint < n && owns(&index, positions, &cells[hint], hint, q) {
                            return hint as u32;
                        }
                    }
                    let hit = recent
                        .iter()
                        .position(|&r| r != usize::MAX && owns(&index, positions, &cells[r], r, q));
                    let owner = match hit {
                        Some(k) => recent[k],
                        None => index.nearest(q),
                    };
                    let k = hit.unwrap_or(recent.len() - 1);
                    recent.copy_within(0..k, 1);
                    recent[0] = owner;
                    owner as u32
                })
                .collect()
        };
        let owners: Vec<u32> = if frontier.len() >= PARALLEL_MIN_CELLS {
            frontier
                .par_chunks(4096)
                .enumerate()
                .flat_map_iter(|(ci, chunk)| owners_of(ci * 4096, chunk))
                .collect()
        } else {
            owners_of(0, frontier)
        };
        // Group by owner (a counting sort, so each robot's cells keep increasing index).
        let mut start = vec![0usize; n + 1];
        for &o in &owners {
            start[o as usize + 1] += 1;
        }
        for i in 0..n {
            start[i + 1] += start[i];
        }
        // Positions in the frontier list, grouped by owner.
        let mut owned = vec![0u32; frontier.len()];
        let mut fill = start.clone();
        for (k, &o) in owners.iter().enumerate() {
            owned[fill[o as usize]] = k as u32;
            fill[o as usize] += 1;
        }

        let ownership = clock.lap();
        // One objective per thread, big enough for every robot: no reallocation.
        let most_owned = (0..n).map(|i| start[i + 1] - start[i]).max().unwrap_or(0);
        let decide_one = |objective: &mut RobotObjective, i: usize| -> Move {
            let p = positions[i];
            objective.reset(self.params.theta);
            for &k in &owned[start[i]..start[i + 1]] {
                let c = frontier[k as usize];
                let log_w = match cache {
                    Some(cache) => cache[k as usize].log_weight,
                    None => self.log_weight(spec, c),
                };
                objective.push_log(p, spec.centre(c as usize), log_w, self.params.sigma);
            }
            if objective.is_empty() {
                self.fallback_move(grid, &index, positions, &cells[i], i, headings[i])
            } else {
                let delta = objective.best_heading(self.params.heading_mode, headings[i]);
                let step = self.params.speed * Vec2::new(delta.cos(), delta.sin());
                Move {
                    heading: delta,
                    fallback: false,
                    target: p + step,
                    step,
                }
            }
        };
        // Threads pay off only for many robots; below that their wake-up costs more.
        let moves: Vec<Move> = if n >= PARALLEL_MIN_ROBOTS {
            (0..n)
                .into_par_iter()
                .map_init(|| RobotObjective::with_capacity(most_owned), decide_one)
                .collect()
        } else {
            let mut objective = RobotObjective::with_capacity(most_owned);
            (0..n).map(|i| decide_one(&mut objective, i)).collect()
        };

        let heading = clock.lap();
        let next_positions = moves
            .iter()
            .enumerate()
            .map(|(i, m)| {
                let t = self.step_fraction(&index, &cells[i], i, m.step);
                positions[i] + t * m.step
            })
            .collect();
        if let Some(times) = times {
            *times = PhaseTimes {
                partition,
                ownership,
                heading,
                motion: clock.lap(),
                sensing: 0.0,
            };
        }
        Decision {
            headings: moves.iter().map(|m| m.heading).collect(),
            fallback: moves.iter().map(|m| m.fallback).collect(),
            targets: moves.iter().map(|m| m.target).collect(),
            next_positions,
            cells,
            owners,
        }
    }

    /// Centroidal search: toward the phi-weighted centroid of the grid cells robot `i`
    /// owns, at most one step of length v.
    fn fallback_move(
        &self,
        grid: &GridMap,
        index: &RobotIndex,
        positions: &[Vec2],
        cell: &Cell,
        i: usize,
        previous: f64,
    ) -> Move {
        let p = positions[i];
        let target = self
            .weighted_centroid(grid, index, positions, cell, i)
            .or_else(|| cell.polygon.centroid())
            .unwrap_or(p);
        let mut step = target - p;
        let length = step.norm();
        if length > self.params.speed {
            step *= self.params.speed / length;
        }
        let heading = if length > 1e-12 {
            step.y.atan2(step.x)
        } else {
            wrap_heading(previous)
        };
        Move {
            heading,
            fallback: true,
            target,
            step,
        }
    }

    /// `sum phi(q) q / sum phi(q)` over the cells of the region whose nearest robot is `i`
    /// (obstacle cells left out: in a simulation they are the cells outside the region, on
    /// a robot stack's map also the occupied ones).
    fn weighted_centroid(
        &self,
        grid: &GridMap,
        index: &RobotIndex,
        positions: &[Vec2],
        cell: &Cell,
        i: usize,
    ) -> Option<Vec2> {
        let spec = grid.spec();
        let vertices = cell.polygon.vertices();
        if vertices.is_empty() {
            return None;
        }
        let (mut lo, mut hi) = (vertices[0], vertices[0]);
        for v in vertices {
            lo = lo.inf(v);
            hi = hi.sup(v);
        }
        // One cell of slack around the polygon: cells on its border are decided by `owns`.
        let pad = Vec2::new(spec.resolution, spec.resolution);
        let ((x0, x1), (y0, y1)) = spec.cell_range(lo - pad, hi + pad)?;
        let phi = DensityBlock::new(&self.density, spec, (x0, x1), (y0, y1));
        // Weights relative to the largest phi: the sums cannot overflow.
        let unit = 1.0 / self.density.upper_bound().max(f64::MIN_POSITIVE);
        let p = positions[i];
        let offsets: Vec<Vec2> = cell.neighbours.iter().map(|&j| positions[j] - p).collect();
        let states = grid.states();
        let (mut sum, mut weight) = (Vec2::zeros(), 0.0);
        for iy in y0..=y1 {
            let y = spec.centre_of(0, iy).y;
            let Some((xl, xr)) = cell.polygon.span_at(y.clamp(lo.y, hi.y)) else {
                continue;
            };
            let Some((c0, c1)) = spec.column_range(xl - spec.resolution, xr + spec.resolution)
            else {
                continue;
            };
            let (a, b) = (c0.max(x0), c1.min(x1));
            if a > b {
                continue;
            }
            let row = &states[iy * spec.nx..(iy + 1) * spec.nx];
            let (mut w, mut wx) = (0.0, 0.0);
            let mut run = (0.0, 0.0);
            let mut one = |ix: usize, decided: bool| {
                let q = spec.centre_of(ix, iy);
                if row[ix] != state::OBSTACLE && (decided || owns(index, positions, cell, i, q)) {
                    let wq = phi.at(ix, iy) * unit;
                    w += wq;
                    wx += wq * q.x;
                }
            };
            // Inside the run every cell is owned; only the cells around it need `owns`.
            let (ra, rb) = owned_run(spec, p, y - p.y, &offsets, (a, b));
            if ra > rb {
                (a..=b).for_each(|ix| one(ix, false));
            } else {
                (a..ra).for_each(|ix| one(ix, false));
                // The run's cells, less the obstacle cells, in obstacle-free pieces.
                let mut start = ra;
                for piece in row[ra..=rb].split(|&s| s == state::OBSTACLE) {
                    if !piece.is_empty() {
                        let (s, sx) = phi.row_sums(iy, start, start + piece.len() - 1, unit);
                        run = (run.0 + s, run.1 + sx);
                    }
                    start += piece.len() + 1;
                }
                (rb + 1..=b).for_each(|ix| one(ix, false));
            }
            let (w, wx) = (w + run.0, wx + run.1);
            sum += Vec2::new(wx, w * y);
            weight += w;
        }
        (weight > 0.0).then(|| sum / weight)
    }

    /// The largest `t` in [0, 1] such that `p_i + t step` stays in robot i's motion region
    /// (`docs/algorithm.md` §8).
    fn step_fraction(&self, index: &RobotIndex, cell: &Cell, i: usize, step: Vec2) -> f64 {
        let positions = index.positions();
        let p = positions[i];
        let rho = self.params.robot_radius;
        let mut t: f64 = 1.0;
        let mut limit = |h: HalfPlane| {
            let s0 = h.signed_distance(p);
            let nd = h.normal.dot(&step);
            if s0 <= 0.0 {
                if nd > 0.0 {
                    t = t.min(-s0 / nd);
                }
            } else if nd > 0.0 {
                t = 0.0;
            }
        };
        for h in self.region.half_planes() {
            limit(h.shrunk(rho));
        }
        if self.params.stay_in_cell {
            if rho > 0.0 {
                // A robot may start outside its shrunk cell (robots closer than 2 rho), and
                // then a non-neighbour's shrunk bisector can bind too: check every robot
                // whose shrunk bisector the step can reach, |p_i - p_j| < 2 (rho + |step|).
                // The bucket index finds them without a pass over all N robots; `limit`
                // only takes minima, so the order they come in changes nothing.
                let reach = 2.0 * (rho + step.norm());
                index.for_each_within(p, reach, |j, q| {
                    if j != i && q != p {
                        limit(HalfPlane::bisector(p, q).shrunk(rho));
                    }
                });
            } else {
                // Point robots stay in their cell, which only the neighbours' bisectors bound.
                for &j in &cell.neighbours {
                    if positions[j] != p {
                        limit(HalfPlane::bisector(p, positions[j]).shrunk(rho));
                    }
                }
            }
        }
        t.clamp(0.0, 1.0)
    }
}

/// What a caller that keeps a frontier across iterations (the simulation) remembers of each
/// frontier cell: its weight, computed once, and its owner in the last decision, which the
/// next decision checks first.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrontierCache {
    /// `ln(phi(q) A)`.
    pub log_weight: f64,
    /// The robot that owned the cell in the last decision (`u32::MAX`: none yet).
    pub owner: u32,
}

/// Seconds spent in each phase of one iteration, when profiling (see
/// [`crate::Simulation::set_profiling`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PhaseTimes {
    /// Voronoi cells (and the robot index).
    pub partition: f64,
    /// Frontier cells to their nearest robot.
    pub ownership: f64,
    /// Objective, heading search and centroidal fallback targets.
    pub heading: f64,
    /// The move, cut at each robot's motion region.
    pub motion: f64,
    /// Sensing and the frontier update.
    pub sensing: f64,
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

struct Move {
    heading: f64,
    fallback: bool,
    target: Vec2,
    step: Vec2,
}

/// The columns `ra..=rb` (within `a..=b`; empty when `ra > rb`) of the grid row at height
/// `p.y + uy` whose cell centres [`owns`] certainly gives to the robot at `p`, whose
/// Voronoi neighbours sit at `p + offsets[j]`.
///
/// Along a row the margin `|q - p_j|² - |q - p|² = |r_j|² - 2 (q - p)·r_j` (with
/// `r_j = p_j - p`) is linear in x, so the centres where every margin exceeds the
/// tolerance of `owns` (at its largest over the row), plus a bound on the rounding of this
/// computation, form one interval; one column more is left out at each end.
fn owned_run(
    spec: &GridSpec,
    p: Vec2,
    uy: f64,
    offsets: &[Vec2],
    (a, b): (usize, usize),
) -> (usize, usize) {
    let (ua, ub) = (spec.centre_of(a, 0).x - p.x, spec.centre_of(b, 0).x - p.x);
    let umax = ua.abs().max(ub.abs());
    let tol = 1e-9 * (1.0 + uy * uy + umax * umax);
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    for r in offsets {
        let slope = 2.0 * r.x;
        let intercept = r.norm_squared() - 2.0 * uy * r.y;
        let rounding = 1e-12 * (r.norm_squared() + (2.0 * uy * r.y).abs() + slope.abs() * umax);
        let bound = intercept - (tol + rounding); // the margin is intercept - slope · u
        if slope > 0.0 {
            hi = hi.min(bound / slope);
        } else if slope < 0.0 {
            lo = lo.max(bound / slope);
        } else if bound <= 0.0 {
            return (1, 0);
        }
    }
    if lo >= hi {
        return (1, 0);
    }
    // Columns strictly inside (lo, hi), less one at each end; in f64 so that infinite
    // bounds clamp instead of overflowing.
    let column = |u: f64| ((p.x + u) - spec.origin.x) / spec.resolution - 0.5;
    let ra = (column(lo).floor() + 2.0).max(a as f64);
    let rb = (column(hi).ceil() - 2.0).min(b as f64);
    // (Neither is NaN: `max` and `min` return the other operand.)
    if ra > rb {
        return (1, 0);
    }
    (ra as usize, rb as usize)
}

/// Whether robot `i` owns point `q` (nearest robot, ties to the lowest index): decided from
/// the cell's neighbours alone when `q` is clearly nearer to or farther from `i`, and by the
/// exact nearest-robot search on near-ties (a point of V_i's border).
#[inline]
fn owns(index: &RobotIndex, positions: &[Vec2], cell: &Cell, i: usize, q: Vec2) -> bool {
    let di = distance_sq(q, positions[i]);
    let tol = 1e-9 * (1.0 + di);
    let mut margin = f64::INFINITY;
    for &j in &cell.neighbours {
        margin = margin.min(distance_sq(q, positions[j]) - di);
        if margin < -tol {
            return false;
        }
    }
    if margin > tol {
        true
    } else if margin < -tol {
        false
    } else {
        index.nearest(q) == i
    }
}

/// Checks robot positions (finite, inside the region, distinct) and headings (finite).
pub fn validate_robots(region: &ConvexRegion, positions: &[Vec2], headings: &[f64]) -> Result<()> {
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
    for (i, p) in positions.iter().enumerate() {
        if !(p.x.is_finite() && p.y.is_finite()) {
            return Err(Error::param(
                "positions",
                format!("robot {i} is at ({}, {}): not finite", p.x, p.y),
            ));
        }
        if !region.contains(*p) {
            return Err(Error::param(
                "positions",
                format!("robot {i} at ({}, {}) is outside the region", p.x, p.y),
            ));
        }
    }
    if let Some(i) = headings.iter().position(|h| !h.is_finite()) {
        return Err(Error::param(
            "headings",
            format!("heading of robot {i} is {}: not finite", headings[i]),
        ));
    }
    let mut order: Vec<usize> = (0..positions.len()).collect();
    order.sort_by(|&a, &b| {
        (positions[a].x, positions[a].y)
            .partial_cmp(&(positions[b].x, positions[b].y))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    for w in order.windows(2) {
        if positions[w[0]] == positions[w[1]] {
            let (a, b) = (w[0].min(w[1]), w[0].max(w[1]));
            return Err(Error::param(
                "positions",
                format!(
                    "robots {a} and {b} are both at ({}, {}): positions must be distinct",
                    positions[a].x, positions[a].y
                ),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::random::SplitMix64;
    use crate::scenario::{PAPER_CENTRES, PAPER_REGION};

    /// The centroid as first written: every cell of the padded row spans decided by
    /// [`owns`] and weighted by [`DensityBlock::at`], one cell at a time.
    fn centroid_cell_by_cell(
        controller: &Controller,
        grid: &GridMap,
        index: &RobotIndex,
        positions: &[Vec2],
        cell: &Cell,
        i: usize,
    ) -> Option<Vec2> {
        let spec = grid.spec();
        let vertices = cell.polygon.vertices();
        let (mut lo, mut hi) = (*vertices.first()?, vertices[0]);
        for v in vertices {
            lo = lo.inf(v);
            hi = hi.sup(v);
        }
        let pad = Vec2::new(spec.resolution, spec.resolution);
        let ((x0, x1), (y0, y1)) = spec.cell_range(lo - pad, hi + pad)?;
        let phi = DensityBlock::new(&controller.density, spec, (x0, x1), (y0, y1));
        let unit = 1.0 / controller.density.upper_bound();
        let (mut sum, mut weight) = (Vec2::zeros(), 0.0);
        for iy in y0..=y1 {
            let y = spec.centre_of(0, iy).y;
            let Some((xl, xr)) = cell.polygon.span_at(y.clamp(lo.y, hi.y)) else {
                continue;
            };
            let Some((c0, c1)) = spec.column_range(xl - spec.resolution, xr + spec.resolution)
            else {
                continue;
            };
            for ix in c0.max(x0)..=c1.min(x1) {
                let q = spec.centre_of(ix, iy);
                let in_region = grid.state(iy * spec.nx + ix) != state::OBSTACLE;
                if in_region && owns(index, positions, cell, i, q) {
                    let w = phi.at(ix, iy) * unit;
                    sum += w * q;
                    weight += w;
                }
            }
        }
        (weight > 0.0).then(|| sum / weight)
    }

    #[test]
    fn weighted_centroid_equals_the_cell_by_cell_sum() {
        let region = ConvexRegion::new(&PAPER_REGION).unwrap();
        let mut rng = SplitMix64::new(5);
        let values: Vec<f64> = (0..50 * 38).map(|_| rng.next_f64() * 2.0).collect();
        let densities = [
            Density::Uniform,
            Density::GaussianMixture {
                centres: PAPER_CENTRES
                    .iter()
                    .map(|c| Vec2::new(c[0], c[1]))
                    .collect(),
                sigma: 3.0,
                scale: 3.0,
            },
            Density::Grid {
                values,
                ny: 38,
                nx: 50,
            },
        ];
        let mut compared = 0;
        for density in densities {
            let controller =
                Controller::new(region.clone(), density, ControllerParams::default()).unwrap();
            for trial in 0..30 {
                let n = 1 + trial % 9;
                let mut positions = Vec::new();
                while positions.len() < n {
                    let p = Vec2::new(rng.next_f64() * 20.0, rng.next_f64() * 15.0);
                    if region.contains(p) {
                        positions.push(p);
                    }
                }
                if n > 2 && trial % 3 == 0 {
                    positions[1] = positions[0]; // coincident robots: ties everywhere
                }
                if n > 3 && trial % 4 == 1 {
                    // On a bisector's line through cell centres: margins of exactly 0.
                    positions[2] = Vec2::new(8.2, 6.2);
                    positions[3] = Vec2::new(9.0, 6.2);
                }
                // Occupied cells scattered over the map, as on a robot's own map.
                let base = GridMap::for_region(&region, 0.4).unwrap();
                let states: Vec<u8> = base
                    .states()
                    .iter()
                    .map(|&s| {
                        if rng.next_f64() < 0.05 {
                            state::OBSTACLE
                        } else {
                            s
                        }
                    })
                    .collect();
                let grid = GridMap::from_states(*base.spec(), states).unwrap();
                let index = RobotIndex::new(&positions);
                let cells = voronoi_cells_indexed(&region, &index);
                for (i, cell) in cells.iter().enumerate() {
                    let fast = controller.weighted_centroid(&grid, &index, &positions, cell, i);
                    let slow =
                        centroid_cell_by_cell(&controller, &grid, &index, &positions, cell, i);
                    match (fast, slow) {
                        (Some(a), Some(b)) => {
                            assert!((a - b).norm() <= 1e-10, "trial {trial} robot {i}: {a} {b}");
                            compared += 1;
                        }
                        (a, b) => assert_eq!(a, b, "trial {trial} robot {i}"),
                    }
                }
            }
        }
        assert!(compared > 300, "only {compared} centroids compared");
    }
}
