//! The convex Euclidean partition: each robot owns its Voronoi cell of a convex region
//! (`docs/algorithm.md` sections 4, 6 and 8).

use rayon::prelude::*;

use super::voronoi::{voronoi_cells_indexed, Cell, RobotIndex};
use super::{robot_gap, MotionLimits, Partition};
use crate::density::{Density, DensityBlock};
use crate::frontier::FrontierCache;
use crate::geometry::{distance_sq, ConvexRegion, HalfPlane, Vec2};
use crate::grid::{state, GridMap, GridSpec};

/// Cells from which [`Partition::assign`] runs in parallel.
const PARALLEL_MIN_CELLS: usize = 16384;

/// The Voronoi cells of the robots within a convex region, and exact nearest-robot
/// ownership of grid cells (ties to the smaller position).
#[derive(Clone, Debug)]
pub struct ConvexPartition {
    region: ConvexRegion,
    index: RobotIndex,
    cells: Vec<Cell>,
}

impl ConvexPartition {
    /// The partition of `region`, with no robots yet ([`Partition::update`] places them).
    pub fn new(region: ConvexRegion) -> ConvexPartition {
        ConvexPartition {
            region,
            index: RobotIndex::new(&[]),
            cells: Vec::new(),
        }
    }

    /// The region.
    pub fn region(&self) -> &ConvexRegion {
        &self.region
    }

    /// The bucket index over the robots of the last update.
    pub fn index(&self) -> &RobotIndex {
        &self.index
    }

    /// The Voronoi cells of the last update, one per robot.
    pub fn cells(&self) -> &[Cell] {
        &self.cells
    }

    /// The cells, leaving the partition empty (no copy).
    pub fn take_cells(&mut self) -> Vec<Cell> {
        std::mem::take(&mut self.cells)
    }

    /// The owner of every cell of `spec`, in cell order: [`Partition::assign`] of all the
    /// cells (exactly so for the cells whose centres lie in the region), but the cells well
    /// inside each robot's Voronoi cell are given a row run at a time (the runs
    /// [`owned_run`] proves owned, in the rows and columns whose centres lie half a cell or
    /// more inside the cell's polygon, so inside the region) and only the others cell by
    /// cell.
    pub fn assign_all(&self, spec: &GridSpec) -> Vec<u32> {
        let positions = self.index.positions();
        let nx = spec.nx;
        let runs: Vec<Vec<(usize, usize, usize)>> = (0..self.cells.len())
            .into_par_iter()
            .map(|i| owned_rows(spec, positions, &self.cells[i], i))
            .collect();
        let mut owners = vec![u32::MAX; spec.len()];
        for (i, rows) in runs.iter().enumerate() {
            for &(iy, ra, rb) in rows {
                owners[iy * nx + ra..=iy * nx + rb].fill(i as u32);
            }
        }
        let rest: Vec<u32> = (0..spec.len() as u32)
            .filter(|&c| owners[c as usize] == u32::MAX)
            .collect();
        for (&c, o) in rest.iter().zip(self.assign(spec, &rest, None)) {
            owners[c as usize] = o;
        }
        owners
    }

    /// `sum phi(q) q / sum phi(q)` over the cells of the region whose nearest robot is `i`
    /// (obstacle cells left out: in a simulation they are the cells outside the region, on
    /// a robot stack's map also the occupied ones).
    fn weighted_centroid(&self, i: usize, grid: &GridMap, density: &Density) -> Option<Vec2> {
        let (index, cell) = (&self.index, &self.cells[i]);
        let positions = index.positions();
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
        let phi = DensityBlock::new(density, spec, (x0, x1), (y0, y1));
        // Weights relative to the largest phi: the sums cannot overflow.
        let unit = 1.0 / density.upper_bound().max(f64::MIN_POSITIVE);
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
            // Inside the run every cell is owned; only the cells around it need `owns`, and
            // of those only the ones near a bisector (the others are decided by the bounds
            // of the run, as `owns` would decide them).
            let run_of_row = owned_run(spec, p, y - p.y, &offsets, (a, b));
            let (ra, rb) = run_of_row.cells;
            if ra > rb {
                (a..=b).for_each(|ix| one(ix, false));
            } else {
                let mut near = |ix: usize| {
                    let u = spec.centre_of(ix, iy).x - p.x;
                    if run_of_row.owned.0 <= u && u <= run_of_row.owned.1 {
                        one(ix, true);
                    } else if run_of_row.maybe.0 <= u && u <= run_of_row.maybe.1 {
                        one(ix, false);
                    }
                };
                (a..ra).for_each(&mut near);
                // The run's cells, less the obstacle cells, in obstacle-free pieces (most
                // runs have none: `contains` on bytes is a vectorised memchr, the split a
                // byte at a time).
                let cells = &row[ra..=rb];
                if !cells.contains(&state::OBSTACLE) {
                    run = phi.row_sums(iy, ra, rb, unit);
                } else {
                    let mut start = ra;
                    for piece in cells.split(|&s| s == state::OBSTACLE) {
                        if !piece.is_empty() {
                            let (s, sx) = phi.row_sums(iy, start, start + piece.len() - 1, unit);
                            run = (run.0 + s, run.1 + sx);
                        }
                        start += piece.len() + 1;
                    }
                }
                (rb + 1..=b).for_each(near);
            }
            let (w, wx) = (w + run.0, wx + run.1);
            sum += Vec2::new(wx, w * y);
            weight += w;
        }
        (weight > 0.0).then(|| sum / weight)
    }
}

impl Partition for ConvexPartition {
    fn update(&mut self, _belief: &GridMap, positions: &[Vec2]) {
        self.index = RobotIndex::new(positions);
        self.cells = voronoi_cells_indexed(&self.region, &self.index);
    }

    fn positions(&self) -> &[Vec2] {
        self.index.positions()
    }

    /// Each cell to its nearest robot (ties: the smaller position). Cells come in index order, so a
    /// run of them usually shares its owner: the hinted owner and the owners met most
    /// recently are confirmed against their Voronoi neighbours alone, the full search is
    /// the fallback.
    fn assign(&self, spec: &GridSpec, cells: &[u32], hints: Option<&[FrontierCache]>) -> Vec<u32> {
        let (index, voronoi) = (&self.index, &self.cells);
        let positions = index.positions();
        let n = positions.len();
        let owners_of = |base: usize, chunk: &[u32]| -> Vec<u32> {
            // The owners met most recently (a row crosses the frontiers of a few robots).
            let mut recent = [usize::MAX; 4];
            chunk
                .iter()
                .enumerate()
                .map(|(k, &c)| {
                    let q = spec.centre(c as usize);
                    // Robots move little: last iteration's owner usually still holds.
                    if let Some(hint) = hints.map(|h| h[base + k].owner as usize) {
                        if hint < n && owns(index, positions, &voronoi[hint], hint, q) {
                            return hint as u32;
                        }
                    }
                    let hit = recent.iter().position(|&r| {
                        r != usize::MAX && owns(index, positions, &voronoi[r], r, q)
                    });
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
        if cells.len() >= PARALLEL_MIN_CELLS {
            cells
                .par_chunks(4096)
                .enumerate()
                .flat_map_iter(|(ci, chunk)| owners_of(ci * 4096, chunk))
                .collect()
        } else {
            owners_of(0, cells)
        }
    }

    fn centroid(&self, i: usize, belief: &GridMap, density: &Density) -> Vec2 {
        self.weighted_centroid(i, belief, density)
            .or_else(|| self.cells[i].polygon.centroid())
            .unwrap_or(self.index.positions()[i])
    }

    /// The largest `t` in [0, 1] such that `p_i + t step` stays in robot i's motion region
    /// (`docs/algorithm.md` §8).
    fn step_fraction(&self, i: usize, step: Vec2, limits: &MotionLimits) -> f64 {
        let (index, cell) = (&self.index, &self.cells[i]);
        let positions = index.positions();
        let p = positions[i];
        let rho = limits.robot_radius;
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
        if rho > 0.0 || !limits.stay_in_cell {
            // Robots keep off each other, in their cells or not: a step stays on the robot's
            // side of every bisector shrunk by the gap (out of their cells, point robots keep
            // the least separation the partition needs, MIN_SEPARATION of the region's size).
            // A robot may start outside its shrunk cell (robots closer than 2 gaps), and then
            // a non-neighbour's shrunk bisector can bind too: check every robot whose shrunk
            // bisector the step can reach, |p_i - p_j| < 2 (gap + |step|). The bucket index
            // finds them without a pass over all N robots; `limit` only takes minima, so the
            // order they come in changes nothing.
            let gap = robot_gap(&self.region, limits);
            let reach = 2.0 * (gap + step.norm());
            index.for_each_within(p, reach, |j, q| {
                if j != i && q != p {
                    limit(HalfPlane::bisector(p, q).shrunk(gap));
                }
            });
        } else if limits.stay_in_cell {
            // Point robots stay in their cell, which only the neighbours' bisectors bound.
            for &j in &cell.neighbours {
                if positions[j] != p {
                    limit(HalfPlane::bisector(p, positions[j]).shrunk(rho));
                }
            }
        }
        t.clamp(0.0, 1.0)
    }

    fn polygons(&self) -> Option<&[Cell]> {
        Some(&self.cells)
    }
}

/// The row runs `(iy, ra, rb)` of robot `i`'s cell that [`ConvexPartition::assign_all`]
/// gives at once: in each row whose centre line lies at least a cell inside the polygon's
/// height, the columns whose centres lie at least half a cell inside its span there and
/// that [`owned_run`] proves owned.
fn owned_rows(
    spec: &GridSpec,
    positions: &[Vec2],
    cell: &Cell,
    i: usize,
) -> Vec<(usize, usize, usize)> {
    let vertices = cell.polygon.vertices();
    let Some(&first) = vertices.first() else {
        return Vec::new();
    };
    let (mut lo, mut hi) = (first, first);
    for v in vertices {
        lo = lo.inf(v);
        hi = hi.sup(v);
    }
    let r = spec.resolution;
    let inset = Vec2::new(0.0, r);
    let Some((_, (y0, y1))) = spec.cell_range(lo + inset, hi - inset) else {
        return Vec::new();
    };
    let p = positions[i];
    let offsets: Vec<Vec2> = cell.neighbours.iter().map(|&j| positions[j] - p).collect();
    let mut rows = Vec::new();
    for iy in y0..=y1 {
        let y = spec.centre_of(0, iy).y;
        let Some((xl, xr)) = cell.polygon.span_at(y) else {
            continue;
        };
        let Some((a, b)) = spec.column_range(xl + 0.5 * r, xr - 0.5 * r) else {
            continue;
        };
        let run = owned_run(spec, p, y - p.y, &offsets, (a, b));
        if run.cells.0 <= run.cells.1 {
            rows.push((iy, run.cells.0, run.cells.1));
        }
    }
    rows
}

/// What [`owned_run`] knows of one grid row of a robot's cell.
struct RowRun {
    /// The columns `ra..=rb` (empty when `ra > rb`) whose cells are summed as one run.
    cells: (usize, usize),
    /// Offsets `u = x - p.x` of the centres [`owns`] certainly gives to the robot.
    owned: (f64, f64),
    /// Offsets outside which [`owns`] certainly refuses a centre: between `maybe` and
    /// `owned` it decides.
    maybe: (f64, f64),
}

/// The columns `ra..=rb` (within `a..=b`; empty when `ra > rb`) of the grid row at height
/// `p.y + uy` whose cell centres [`owns`] certainly gives to the robot at `p`, whose
/// Voronoi neighbours sit at `p + offsets[j]`, and the offsets that bound what `owns`
/// gives and refuses around them.
///
/// Along a row the margin `|q - p_j|² - |q - p|² = |r_j|² - 2 (q - p)·r_j` (with
/// `r_j = p_j - p`) is linear in x, so the centres where every margin exceeds the
/// tolerance of `owns` (at its largest over the row), plus a bound on the rounding of this
/// computation, form one interval `owned`; one column more is left out at each end of the
/// run. Beyond the bisector that bounds it on either side, a centre farther out than four
/// times that slack has a margin below minus the tolerance there, which `owns` refuses:
/// the interval `maybe`.
fn owned_run(
    spec: &GridSpec,
    p: Vec2,
    uy: f64,
    offsets: &[Vec2],
    (a, b): (usize, usize),
) -> RowRun {
    let none = RowRun {
        cells: (1, 0),
        owned: (f64::INFINITY, f64::NEG_INFINITY),
        maybe: (f64::NEG_INFINITY, f64::INFINITY),
    };
    let (ua, ub) = (spec.centre_of(a, 0).x - p.x, spec.centre_of(b, 0).x - p.x);
    let umax = ua.abs().max(ub.abs());
    let tol = 1e-9 * (1.0 + uy * uy + umax * umax);
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    let (mut lo_slack, mut hi_slack) = (0.0, 0.0);
    for r in offsets {
        let slope = 2.0 * r.x;
        let intercept = r.norm_squared() - 2.0 * uy * r.y;
        let rounding = 1e-12 * (r.norm_squared() + (2.0 * uy * r.y).abs() + slope.abs() * umax);
        let bound = intercept - (tol + rounding); // the margin is intercept - slope · u
        if slope > 0.0 {
            let at = bound / slope;
            if at < hi {
                (hi, hi_slack) = (at, (tol + rounding) / slope);
            }
        } else if slope < 0.0 {
            let at = bound / slope;
            if at > lo {
                (lo, lo_slack) = (at, (tol + rounding) / -slope);
            }
        } else if bound <= 0.0 {
            return none;
        }
    }
    if lo >= hi {
        return none;
    }
    // Columns strictly inside (lo, hi), less one at each end; in f64 so that infinite
    // bounds clamp instead of overflowing.
    let column = |u: f64| ((p.x + u) - spec.origin.x) / spec.resolution - 0.5;
    let ra = (column(lo).floor() + 2.0).max(a as f64);
    let rb = (column(hi).ceil() - 2.0).min(b as f64);
    // (Neither is NaN: `max` and `min` return the other operand.)
    if ra > rb {
        return none;
    }
    RowRun {
        cells: (ra as usize, rb as usize),
        owned: (lo, hi),
        maybe: (lo - 4.0 * lo_slack, hi + 4.0 * hi_slack),
    }
}

/// Whether robot `i` owns point `q` (nearest robot, ties to the smaller position): decided from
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::random::SplitMix64;
    use crate::scenario::{PAPER_CENTRES, PAPER_REGION};

    /// The centroid as first written: every cell of the padded row spans decided by
    /// [`owns`] and weighted by [`DensityBlock::at`], one cell at a time.
    fn centroid_cell_by_cell(
        density: &Density,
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
        let phi = DensityBlock::new(density, spec, (x0, x1), (y0, y1));
        let unit = 1.0 / density.upper_bound();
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

    /// `n` distinct robots in `region`, drawn by `pick` (given how many are placed) until
    /// enough fall inside.
    fn robots_in(
        region: &ConvexRegion,
        n: usize,
        mut pick: impl FnMut(usize) -> Vec2,
    ) -> Vec<Vec2> {
        let mut positions = Vec::new();
        while positions.len() < n {
            let p = pick(positions.len());
            if region.contains(p) && !positions.contains(&p) {
                positions.push(p);
            }
        }
        positions
    }

    /// Owners by row runs are `assign`'s owners of every cell of the region (on grids
    /// larger than the region), with robots anywhere, on centres and on lines.
    #[test]
    fn assign_all_is_assign_of_every_cell() {
        let mut rng = SplitMix64::new(13);
        let mut runs = 0usize;
        for trial in 0..40 {
            let region = ConvexRegion::new(&PAPER_REGION).unwrap();
            let resolution = [0.4, 0.25, 0.1][trial % 3];
            let grid = GridMap::for_region(&region, resolution).unwrap();
            let spec = *grid.spec();
            let n = 1 + trial % 15;
            let positions = robots_in(&region, n, |k| {
                if trial % 4 == 0 {
                    spec.centre_of(
                        (rng.next_f64() * spec.nx as f64) as usize,
                        (rng.next_f64() * spec.ny as f64) as usize,
                    )
                } else if trial % 4 == 1 {
                    Vec2::new(2.0 + k as f64, 7.0) // on a line: many ties
                } else {
                    Vec2::new(rng.next_f64() * 20.0, rng.next_f64() * 15.0)
                }
            });
            let mut partition = ConvexPartition::new(region.clone());
            partition.update(&grid, &positions);
            let all: Vec<u32> = (0..spec.len() as u32).collect();
            let (fast, slow) = (
                partition.assign_all(&spec),
                partition.assign(&spec, &all, None),
            );
            // (Outside the region `assign` keeps the owner met last that is nearer than its
            // Voronoi neighbours, which depends on the cells asked before.)
            for c in (0..spec.len()).filter(|&c| region.contains(spec.centre(c))) {
                let q = spec.centre(c);
                assert_eq!(
                    fast[c],
                    slow[c],
                    "trial {trial}: cell {c} at {q:?}, nearest {}",
                    partition.index().nearest(q)
                );
            }
            runs += (0..n)
                .map(|i| owned_rows(&spec, &positions, &partition.cells()[i], i).len())
                .sum::<usize>();
        }
        assert!(runs > 1000, "{runs}");
    }

    /// `owned_run`'s bounds decide a centre only where `owns` decides it the same way, so
    /// the centroid skips `owns` there without changing a bit.
    #[test]
    fn row_run_bounds_agree_with_owns() {
        let region = ConvexRegion::new(&PAPER_REGION).unwrap();
        let grid = GridMap::for_region(&region, 0.4).unwrap();
        let spec = *grid.spec();
        let mut rng = SplitMix64::new(11);
        let (mut decided, mut asked) = (0usize, 0usize);
        for trial in 0..60 {
            let n = 2 + trial % 12;
            let positions = robots_in(&region, n, |_| {
                // Some robots on cell centres and grid lines: margins of exactly 0.
                if trial % 3 == 0 {
                    spec.centre_of(
                        (rng.next_f64() * 49.0) as usize,
                        (rng.next_f64() * 37.0) as usize,
                    )
                } else {
                    Vec2::new(rng.next_f64() * 20.0, rng.next_f64() * 15.0)
                }
            });
            let mut partition = ConvexPartition::new(region.clone());
            partition.update(&grid, &positions);
            let index = partition.index();
            for (i, cell) in partition.cells().iter().enumerate() {
                let p = positions[i];
                let offsets: Vec<Vec2> =
                    cell.neighbours.iter().map(|&j| positions[j] - p).collect();
                for iy in 0..spec.ny {
                    let y = spec.centre_of(0, iy).y;
                    let (a, b) = (0, spec.nx - 1);
                    let run = owned_run(&spec, p, y - p.y, &offsets, (a, b));
                    if run.cells.0 > run.cells.1 {
                        continue; // (the centroid asks `owns` for every cell of such a row)
                    }
                    for ix in a..=b {
                        let q = spec.centre_of(ix, iy);
                        let u = q.x - p.x;
                        let owned = owns(index, &positions, cell, i, q);
                        if run.owned.0 <= u && u <= run.owned.1 {
                            assert!(owned, "trial {trial} robot {i} cell ({ix}, {iy})");
                            decided += 1;
                        } else if !(run.maybe.0 <= u && u <= run.maybe.1) {
                            assert!(!owned, "trial {trial} robot {i} cell ({ix}, {iy})");
                            decided += 1;
                        } else {
                            asked += 1;
                        }
                    }
                }
            }
        }
        // Almost every centre is decided by the bounds; a few near bisectors are not.
        assert!(
            decided > 100 * asked,
            "{decided} decided, {asked} left to owns"
        );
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
                let mut partition = ConvexPartition::new(region.clone());
                partition.update(&grid, &positions);
                let index = partition.index();
                for (i, cell) in partition.cells().iter().enumerate() {
                    let fast = partition.weighted_centroid(i, &grid, &density);
                    let slow = centroid_cell_by_cell(&density, &grid, index, &positions, cell, i);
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
