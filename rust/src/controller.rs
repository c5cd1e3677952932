//! One decision for all robots: (map, positions, previous headings) -> headings and moves.
//!
//! This is the whole of DisCoverage between two sensing steps (Algorithm 1 of the paper,
//! `docs/algorithm.md` §4-8), usable on its own by a robot stack that brings its own map.
//! Data flows one way: partition -> ownership of frontier cells -> per-robot heading search
//! (in parallel) -> the move, cut short at the robot's motion region.

use rayon::prelude::*;

use crate::density::Density;
use crate::error::{Error, Result};
use crate::geometry::{ConvexPolygon, ConvexRegion, HalfPlane, Vec2};
use crate::grid::GridMap;
use crate::objective::{wrap_heading, HeadingMode, RobotObjective};
use crate::partition::{voronoi_cells, Cell, RobotIndex};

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
    /// Robot radius, metres: the motion region is shrunk by it (0: point robots).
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

/// The smallest opening angle theta, radians: the heading search samples every theta/4,
/// so its cost grows as 1/theta.
pub const MIN_THETA: f64 = 1e-3;

/// The smallest distance width sigma, metres (below it `d²/(2 sigma²)` overflows for
/// every frontier).
pub const MIN_SIGMA: f64 = 1e-6;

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
        Ok(self.decide_unchecked(grid, frontier, positions, headings))
    }

    /// [`Controller::decide`] without the input checks, for the simulation loop whose
    /// positions are valid by construction.
    pub(crate) fn decide_unchecked(
        &self,
        grid: &GridMap,
        frontier: &[u32],
        positions: &[Vec2],
        headings: &[f64],
    ) -> Decision {
        let cells = voronoi_cells(&self.region, positions);
        let index = RobotIndex::new(positions);
        let spec = grid.spec();

        // Ownership: each frontier cell to its nearest robot (ties: lowest index).
        let owners: Vec<u32> = frontier
            .par_iter()
            .with_min_len(4096)
            .map(|&c| index.nearest(spec.centre(c as usize)) as u32)
            .collect();
        let mut owned: Vec<Vec<u32>> = vec![Vec::new(); positions.len()];
        for (&c, &o) in frontier.iter().zip(&owners) {
            owned[o as usize].push(c);
        }

        let area = spec.resolution * spec.resolution;
        let moves: Vec<Move> = (0..positions.len())
            .into_par_iter()
            .map_init(RobotObjective::default, |objective, i| {
                let p = positions[i];
                objective.reset(self.params.theta);
                for &c in &owned[i] {
                    let q = spec.centre(c as usize);
                    let w = self.density.at_cell(q, c as usize) * area;
                    objective.push(p, q, w, self.params.sigma);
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
            })
            .collect();

        let next_positions = moves
            .iter()
            .enumerate()
            .map(|(i, m)| {
                let t = self.step_fraction(positions, &cells[i], i, m.step);
                positions[i] + t * m.step
            })
            .collect();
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
            .weighted_centroid(grid, index, &cell.polygon, i)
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

    /// `sum phi(q) q / sum phi(q)` over the cells of the region whose nearest robot is `i`.
    fn weighted_centroid(
        &self,
        grid: &GridMap,
        index: &RobotIndex,
        polygon: &ConvexPolygon,
        i: usize,
    ) -> Option<Vec2> {
        let spec = grid.spec();
        let vertices = polygon.vertices();
        if vertices.is_empty() {
            return None;
        }
        let (mut lo, mut hi) = (vertices[0], vertices[0]);
        for v in vertices {
            lo = lo.inf(v);
            hi = hi.sup(v);
        }
        // Widen a little: cells exactly on the cell's border are decided by `nearest`.
        let pad = Vec2::new(1e-9, 1e-9) * (1.0 + hi.abs().max());
        let ((x0, x1), (y0, y1)) = spec.cell_range(lo - pad, hi + pad)?;
        let (mut sum, mut weight) = (Vec2::zeros(), 0.0);
        for iy in y0..=y1 {
            for ix in x0..=x1 {
                let q = spec.centre_of(ix, iy);
                if self.region.contains(q) && index.nearest(q) == i {
                    let w = self.density.at_cell(q, iy * spec.nx + ix);
                    sum += w * q;
                    weight += w;
                }
            }
        }
        (weight > 0.0).then(|| sum / weight)
    }

    /// The largest `t` in [0, 1] such that `p_i + t step` stays in robot i's motion region
    /// (`docs/algorithm.md` §8).
    fn step_fraction(&self, positions: &[Vec2], cell: &Cell, i: usize, step: Vec2) -> f64 {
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
            // Only the neighbours' bisectors bound the cell; the others are redundant.
            for &j in &cell.neighbours {
                if positions[j] != p {
                    limit(HalfPlane::bisector(p, positions[j]).shrunk(rho));
                }
            }
        }
        t.clamp(0.0, 1.0)
    }
}

struct Move {
    heading: f64,
    fallback: bool,
    target: Vec2,
    step: Vec2,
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
