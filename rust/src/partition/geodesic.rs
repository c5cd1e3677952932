//! The geodesic partition: each robot owns the grid cells to which it has the shortest path
//! around the known obstacles (`docs/algorithm.md` sections 10-13).
//!
//! Paths are any-angle: straight segments between the robot, corners of obstacle cells and
//! the cell, so a path's length is (within the corner offset below) the exact shortest path
//! around the obstacle squares, not a length on grid moves, and its first segment points
//! anywhere, not in one of eight directions.
//!
//! The labelling of one update, for robots `p_0 .. p_{N-1}` on the belief
//! (`docs/algorithm.md` section 11 has the why):
//!
//! 1. **Straight sight (exact).** Every cell gets its Euclidean-nearest robot, exactly as
//!    [`ConvexPartition::assign`] gives it (smallest `dx*dx + dy*dy`, ties to the smaller
//!    position). When the segment from that robot to the cell's centre crosses no occluding
//!    cell ([`crate::sensing::segment_clear`]'s rules), that robot owns the cell with the
//!    Euclidean distance: no path to the cell is shorter than a straight line, nor is
//!    another robot's, so the label is final. On a map without occluding cells this is the
//!    whole labelling, and the cells are exactly the Voronoi cells of the convex partition.
//!    Each robot's [`Horizon`] (module `horizon`: per direction bin, how near the occluding
//!    cells come and how far the solid ones end) answers almost every one of these tests
//!    in O(1) with the walk's own answer; the few near a shadow's edge are walked.
//! 2. **Around corners.** The other cells are labelled by the wavefront of module
//!    `wavefront`: a Dijkstra over *roots*, the robots and the *convex corners* (grid
//!    points where exactly one of the four cells around occludes, where shortest paths
//!    around squares bend), each root taken in order of its path length sweeping the
//!    cells it sees row by row (shadow casting), labelling the centres it beats and
//!    offering the silhouette corners it sees as roots; a corner root sweeps only the
//!    shadow it bends around. A sweep stops at occluding cells and at cells whose label
//!    is shorter than the root's by more than a cell's diagonal (no shortest path from the
//!    root passes there), so the final cells of step 1 confine each robot's sweep to about
//!    its own region. Into an end cell that occludes (a frontier cell with `known_only`) a
//!    path may also bend at one of the cell's own grid points that is a convex corner once
//!    the cell is left out ([`GeodesicPartition::end_bends`]).
//!
//! One robot's paths ([`GeodesicPartition::label_from`], `path_from`, `paths_near`) take a
//! label-setting search in place of step 2, over cells and convex corners in a bucket
//! queue on path length (buckets of half a cell), which can stop as soon as the cells
//! asked for are final. Each node keeps an *apex* (the last vertex of its path: a robot or
//! a corner), the length and the owner. A cell passes its apex to a neighbour whose centre
//! the apex sees (the line-of-sight parent relaxation of Theta*) and offers it to its
//! convex corners that the apex sees; a settled corner is the apex of the cells around it
//! and offers the path along each wall face it starts to the corner at the face's far
//! end; a blocked neighbour bends at a labelled corner around the blocking cell or of the
//! two cells. Into an end cell that occludes a path may also bend at one of the cell's own
//! grid points, and a blocked one at a labelled corner around the blocking cell nearest to
//! the end cell. The queue keeps the exact order of its buckets, so nodes come out nearly
//! in order of length; the order is part of the algorithm: a corner's label reaches only
//! the cells relaxed after it.
//!
//! Sight tests jump through open space (a Chebyshev distance-to-occluder map per update)
//! and walk cell by cell only near walls. A corner apex sits `CORNER_OFFSET` (a thousandth
//! of a cell), plus the option `clearance`, off its grid point along both axes, into the
//! free cell diagonally opposite the obstacle: a robot sent to it stands in free space from
//! which it sees both sides of the corner, never on an obstacle's boundary. Path lengths
//! grow by at most that offset per bend.

use rayon::prelude::*;

use super::horizon::{Horizon, Sight};
use super::wavefront::{self, Wavefront};
use super::{ConvexPartition, MotionLimits, Partition};
use crate::density::Density;
use crate::frontier::FrontierCache;
use crate::geometry::{distance_sq, ConvexRegion, HalfPlane, Vec2};
use crate::grid::{state, GridMap, GridSpec};
use crate::sensing::{ceil_i, end_cell, floor_i, grid_units, walk_segment};

/// Options of the geodesic model.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GeodesicOptions {
    /// Paths only through known free space: unknown cells occlude and are not passed
    /// through (a frontier cell is still the end of a path). Off by default: unknown cells
    /// count as free (the freespace assumption of planning in unknown terrain), so that on
    /// an obstacle-free convex map the cells are exactly the Voronoi cells.
    pub known_only: bool,
    /// Clearance of the paths at obstacle corners, metres (0 by default): a path bends that
    /// far off each of the corner's two faces, so that a robot of this radius following it
    /// does not touch the corner. Set it to the robot radius of the motion limits; at most
    /// half a cell is used (a robot wider than a cell does not pass a one-cell door anyway).
    pub clearance: f64,
}

/// No robot, no corner.
const NONE: u32 = u32::MAX;
/// Apex codes with this bit are robots (the low bits the index); the others are corners
/// (an index into the corner table).
const ROBOT: u32 = 1 << 31;
/// How far a corner apex sits off its grid point beyond the clearance, grid units (along
/// each axis).
const CORNER_OFFSET: f64 = 1e-3;
/// How far short of a cell it may not enter a cut stops, grid units (along the axis
/// crossed), so that rounding never puts a robot inside it.
const MOTION_MARGIN: f64 = 1e-6;
/// The clearance (cells, Chebyshev, to the nearest occluding cell) at which a sight test's
/// walk stops to jump again.
const RESUME_CLEARANCE: u8 = 3;
/// Bucket width of the search queue, cells.
const BUCKET_CELLS: f64 = 0.5;

/// How a labelling goes around corners: the wavefront ([`GeodesicPartition::sweep`]), or
/// the label-setting search ([`GeodesicPartition::search`]), to the end or stopped early.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Settle {
    /// The wavefront, to the end (the partition's update).
    Sweep,
    /// The search, to the end: a node is final once taken from the queue with its label,
    /// and later offers to it are dropped (single-robot paths).
    Setting,
    /// Label-setting, stopped once this cell and every corner of its path are final: what
    /// `Setting` gives that cell, without the rest of the map.
    Until(usize),
    /// Label-setting, stopped once the cells of [`Near`] within its radius and the corners
    /// of their paths are final.
    Near,
}

/// The targets of a [`Settle::Near`] search: `cells` (increasing linear indices), of which
/// those whose centre lies within `radius` of the robot are wanted, `radius` the length of
/// the first of them to become final plus `extra`.
#[derive(Clone, Debug, Default)]
struct Near {
    cells: Vec<u32>,
    extra: f64,
    /// Infinite until the first of `cells` is final.
    radius: f64,
    /// The robot, metres.
    from: Vec2,
    /// Wanted cells not final yet (once `radius` is set).
    remaining: usize,
}

/// How a cell-by-cell stretch of a sight test ended ([`GeodesicPartition::stretch`]).
#[derive(Clone, Copy, Debug, PartialEq)]
enum Stretch {
    /// At this occluding cell (or the first of two meeting at a corner).
    Blocked((i64, i64)),
    /// In a cell with room to jump, this fraction of the way along.
    Resume(f64),
    /// At the end, clear.
    Clear,
}

/// Cell flags (one byte per cell, rebuilt per update).
mod flag {
    /// Blocks sight and paths: a known obstacle inside the region (and, with
    /// `known_only`, an unknown cell).
    pub const OCCLUDES: u8 = 1;
    /// Gets a path: a passable cell, or a frontier cell as a path's end (`known_only`).
    pub const LABELLED: u8 = 2;
    /// Paths go on through it.
    pub const EXPANDS: u8 = 4;
    /// A robot may not enter it: a known obstacle inside the region, or an unknown cell.
    pub const FORBIDDEN: u8 = 8;
    /// Labelled in the straight-sight pass: exact and final.
    pub const FINAL: u8 = 16;
    /// Queued as a seed of the search.
    pub const SEED: u8 = 32;
    /// One of the cell's four grid points is a convex corner (per update).
    pub const CORNERED: u8 = 64;
    /// The search remembers a blocked straight line to the cell's centre
    /// (`GeodesicPartition::blocked`; per update).
    pub const BLOCKED: u8 = 128;
}

/// A cell's label: its path's length, owner and apex, together (the search reads and
/// writes the three at once).
#[derive(Clone, Copy, Debug)]
struct Label {
    /// Path length, metres (infinite where no path reaches).
    dist: f64,
    /// The owner (`NONE` where no path reaches).
    owner: u32,
    /// The apex code (`NONE` where no path reaches).
    apex: u32,
}

impl Label {
    const NONE: Label = Label {
        dist: f64::INFINITY,
        owner: NONE,
        apex: NONE,
    };
}

/// A path into an end cell bent last at one of its own grid points
/// ([`GeodesicPartition::end_bend`]).
#[derive(Clone, Copy, Debug)]
struct EndBend {
    /// The whole length, metres.
    via: f64,
    /// The grid point.
    point: (i64, i64),
    /// The apex off it, grid units.
    at: Vec2,
    /// The length to the apex, metres.
    length: f64,
    /// The apex before it (an apex code).
    parent: u32,
}

/// A corner apex: a grid point where one of the four cells around occludes.
#[derive(Clone, Copy, Debug)]
struct Corner {
    /// The grid point.
    point: (i64, i64),
    /// The apex, grid units (off the grid point by the corner offset).
    at: Vec2,
    /// The apex, metres.
    metres: Vec2,
    /// Length of the best path to it, metres.
    length: f64,
    /// The previous vertex of that path (an apex code).
    parent: u32,
    /// The robot at its start.
    owner: u32,
    /// The path's first corner after the robot (index into the corner table).
    first: u32,
    /// Final: taken from the queue in a label-setting search (an end cell's bend, never
    /// queued nor offered again, is final when made).
    settled: bool,
}

/// The geodesic cells of the robots on the belief grid, with any-angle path lengths and
/// first waypoints (module documentation; `docs/algorithm.md` sections 10-13).
///
/// Built on the convex Voronoi partition of a region ([`GeodesicPartition::in_region`], the
/// scenario's region: the belief's obstacle cells outside it are its border, not walls) or
/// of the grid's rectangle ([`GeodesicPartition::new`], a map of its own: every obstacle
/// cell is a wall). Where no occluding cell is in the way the answers are the convex
/// partition's, bit for bit.
#[derive(Clone, Debug)]
pub struct GeodesicPartition {
    options: GeodesicOptions,
    /// Each robot's rank in position order (x, then y): exact ties of length go to the
    /// smaller rank, as in the convex partition, so no answer depends on the robots' order.
    rank: Vec<u32>,
    /// The region given, if any (else the grid's rectangle, built at the first update).
    region: Option<ConvexRegion>,
    /// The Euclidean partition underneath (the region's or the rectangle's Voronoi cells).
    inner: Option<ConvexPartition>,
    spec: Option<GridSpec>,
    /// Per cell: whether its centre lies outside the region (border, not wall).
    border: Vec<bool>,
    /// Robot positions, grid units.
    at: Vec<Vec2>,
    flags: Vec<u8>,
    /// The label of each cell.
    labels: Vec<Label>,
    corners: Vec<Corner>,
    /// Per grid point `Y * (nx + 1) + X`: its index in `corners`, or `NONE`.
    corner_slot: Vec<u32>,
    /// The labelled cells of each robot: `by_owner[start[i]..start[i + 1]]`, increasing.
    start: Vec<usize>,
    by_owner: Vec<u32>,
    /// Per robot: whether its cell is exactly its Voronoi cell, every cell in sight.
    euclidean: Vec<bool>,
    /// Occluding cells of the last update.
    occluders: usize,
    /// Per cell: the Chebyshev distance (in cells, at most 255) to the nearest occluding
    /// cell or the grid's edge, so that a sight test jumps through open space.
    clearance: Vec<u8>,
    /// How far a corner apex sits off its grid point along each axis, grid units.
    offset: f64,
    /// Whether the region is larger than the grid (a grid too small for a region's
    /// tolerances): then the cells outside the grid stop the motion.
    padded: bool,
    /// Per grid point `Y * (nx + 1) + X`: its convex corner code ([`AWAY`]), per update.
    corner_kind: Vec<u8>,
    /// The search's queue (kept between updates for its memory).
    queue: Buckets,
    /// Per robot: its horizon over the box of the cells it is Euclidean-nearest to (the
    /// straight-sight pass's certain answers), per update.
    horizons: Vec<Horizon>,
    /// Per cell with `flag::BLOCKED`, the last apex whose straight line to the cell's
    /// centre the search found blocked, and the blocking cell: a neighbour relaxing the
    /// cell with the same apex asks the same question (per update, as the flags).
    blocked: Vec<Blocked>,
    /// The targets of a [`Settle::Near`] search ([`GeodesicPartition::paths_near`]).
    near: Near,
    /// The update's labeller around corners, and its cell kinds (kept for their memory).
    wave: Wavefront,
    kinds: Vec<u8>,
}

/// A blocked straight line from an apex to a cell's centre (`GeodesicPartition::blocked`).
#[derive(Clone, Copy, Debug, Default)]
struct Blocked {
    apex: u32,
    at: (i32, i32),
}

impl GeodesicPartition {
    /// The geodesic partition of a map of its own: every obstacle cell of the belief is a
    /// wall, the grid's rectangle bounds the motion.
    pub fn new(options: GeodesicOptions) -> GeodesicPartition {
        GeodesicPartition::build(None, options)
    }

    /// The geodesic partition within the convex `region` (the belief is
    /// [`GridMap::for_region`] of it): the belief's obstacle cells whose centre lies outside
    /// the region are its border, which bounds the motion as in the convex partition and
    /// occludes nothing (a segment between two points of a convex region stays in it);
    /// obstacle cells inside the region are walls.
    pub fn in_region(region: ConvexRegion, options: GeodesicOptions) -> GeodesicPartition {
        GeodesicPartition::build(Some(region), options)
    }

    fn build(region: Option<ConvexRegion>, options: GeodesicOptions) -> GeodesicPartition {
        GeodesicPartition {
            options,
            rank: Vec::new(),
            region,
            inner: None,
            spec: None,
            border: Vec::new(),
            at: Vec::new(),
            flags: Vec::new(),
            labels: Vec::new(),
            corners: Vec::new(),
            corner_slot: Vec::new(),
            start: Vec::new(),
            by_owner: Vec::new(),
            euclidean: Vec::new(),
            occluders: 0,
            clearance: Vec::new(),
            offset: CORNER_OFFSET,
            padded: false,
            queue: Buckets::default(),
            horizons: Vec::new(),
            blocked: Vec::new(),
            corner_kind: Vec::new(),
            near: Near::default(),
            wave: Wavefront::default(),
            kinds: Vec::new(),
        }
    }

    /// The options.
    pub fn options(&self) -> GeodesicOptions {
        self.options
    }

    /// The owner of the cell with linear index `cell` after the last update, if a path
    /// reaches it.
    pub fn owner_of(&self, cell: usize) -> Option<usize> {
        self.labels
            .get(cell)
            .filter(|l| l.owner != NONE)
            .map(|l| l.owner as usize)
    }

    /// The length of the owner's shortest path to the centre of `cell`, metres, if a path
    /// reaches it.
    pub fn path_length(&self, cell: usize) -> Option<f64> {
        self.labels
            .get(cell)
            .map(|l| l.dist)
            .filter(|d| d.is_finite())
    }

    /// The first vertex after the robot of the owner's path to `cell` (metres): the cell's
    /// centre where the straight line is the path. `None` where no path reaches.
    pub fn first_waypoint(&self, cell: usize) -> Option<Vec2> {
        let spec = self.spec?;
        let apex = self.labels.get(cell)?.apex;
        if apex == NONE {
            None
        } else if apex & ROBOT != 0 {
            Some(spec.centre(cell))
        } else {
            Some(self.corners[self.corners[apex as usize].first as usize].metres)
        }
    }

    /// The vertices of the owner's path to `cell`, metres: the robot's position, the corners
    /// it bends at, the cell's centre. Empty where no path reaches.
    pub fn path(&self, cell: usize) -> Vec<Vec2> {
        let (Some(spec), Some(inner)) = (&self.spec, &self.inner) else {
            return Vec::new();
        };
        let Some(apex) = self.labels.get(cell).map(|l| l.apex).filter(|&a| a != NONE) else {
            return Vec::new();
        };
        let mut out = vec![spec.centre(cell)];
        let mut a = apex;
        // A parent is always shorter, so the chain ends; bounded anyway.
        for _ in 0..=self.corners.len() {
            if a & ROBOT != 0 {
                out.push(inner.positions()[(a & !ROBOT) as usize]);
                break;
            }
            let k = &self.corners[a as usize];
            out.push(k.metres);
            a = k.parent;
        }
        out.reverse();
        out
    }

    /// The length of the shortest path found to the convex obstacle corner at grid point
    /// `(x, y)` (column and row of the point, `0..=nx` and `0..=ny`), metres, and its owner;
    /// `None` where no path reached it or the point is no convex corner.
    pub fn corner_path_length(&self, x: usize, y: usize) -> Option<(f64, usize)> {
        let spec = self.spec?;
        if x > spec.nx || y > spec.ny {
            return None;
        }
        let slot = *self.corner_slot.get(y * (spec.nx + 1) + x)?;
        let k = self.corners.get(slot as usize)?;
        k.length.is_finite().then_some((k.length, k.owner as usize))
    }

    /// Whether robot `i`'s cell was exactly its Voronoi cell at the last update, with every
    /// one of its cells in straight sight (then its centroid is the convex partition's).
    pub fn is_voronoi_cell(&self, i: usize) -> bool {
        self.euclidean.get(i).copied().unwrap_or(false)
    }

    /// Labels every cell from one robot at `position` (metres) with the label-setting
    /// search (module documentation) where [`Partition::update`] takes the wavefront: a
    /// node of the search is final once taken from its queue, so that [`Self::path_from`]
    /// and [`Self::paths_near`], which stop the same search early, give the same answers.
    /// The lengths differ from the update's with that robot alone in their last digits
    /// mostly, by up to 2 % where the search's rules miss a shorter bend
    /// (`docs/algorithm.md` section 11). Then [`Self::path_length`] and
    /// [`Self::first_waypoint`] give that robot's paths.
    pub fn label_from(&mut self, belief: &GridMap, position: Vec2) {
        self.prepare_single(belief.spec());
        self.label(belief, &[position], Settle::Setting);
    }

    /// The path from one robot at `position` (metres) to the centre of `cell` (a linear
    /// index of `belief`): its length, metres, and first waypoint, exactly what
    /// [`Self::label_from`] gives the cell (`None` where no path reaches it), with the
    /// search stopped once the cell and the corners of its path are final: a run of
    /// [`Self::label_from`] cut short, the cells farther along never expanded. Afterwards
    /// the partition holds no labels (no cell has a path) until the next update.
    pub fn path_from(
        &mut self,
        belief: &GridMap,
        position: Vec2,
        cell: usize,
    ) -> Option<(f64, Vec2)> {
        self.prepare_single(belief.spec());
        self.label(belief, &[position], Settle::Until(cell))
            .pop()
            .flatten()
    }

    /// The paths from one robot at `position` (metres) to those of `cells` (increasing
    /// linear indices of `belief`) whose centre lies within `radius` of it, exactly as
    /// [`Self::label_from`] gives them (`None` where no path reaches), and `None` for the
    /// others; `radius` is `extra` (metres) plus the length of the first path among `cells`
    /// found final, and is returned (infinite where none is: then every cell is answered).
    /// The search stops once the cells within it and the corners of their paths are final.
    /// A planner that can show that no target farther than a known path plus `extra` can
    /// win needs no other (Burgard et al.'s assignment, `planners::utility`). Afterwards the
    /// partition holds no labels until the next update.
    pub fn paths_near(
        &mut self,
        belief: &GridMap,
        position: Vec2,
        cells: &[u32],
        extra: f64,
    ) -> (Vec<Option<(f64, Vec2)>>, f64) {
        self.prepare_single(belief.spec());
        self.near = Near {
            cells: cells.to_vec(),
            extra,
            radius: f64::INFINITY,
            from: position,
            remaining: 0,
        };
        let answers = self.label(belief, &[position], Settle::Near);
        let near = std::mem::take(&mut self.near);
        (answers, near.radius)
    }

    /// [`Self::prepare`] for one robot's labelling (its rank 0).
    fn prepare_single(&mut self, spec: &GridSpec) {
        self.rank = vec![0];
        self.prepare(spec);
    }

    /// Sets up the per-grid state when the grid is new.
    fn prepare(&mut self, spec: &GridSpec) {
        if self.spec.as_ref() == Some(spec) && self.inner.is_some() {
            return;
        }
        let region = match &self.region {
            Some(r) => Some(r.clone()),
            None => {
                // The grid's rectangle; for a grid too small for a region's tolerances, a
                // larger one (the cells outside the grid stop every move anyway).
                let (o, w, h) = (
                    spec.origin,
                    spec.nx as f64 * spec.resolution,
                    spec.ny as f64 * spec.resolution,
                );
                let rect = |w: f64, h: f64| {
                    ConvexRegion::new(&[
                        [o.x, o.y],
                        [o.x + w, o.y],
                        [o.x + w, o.y + h],
                        [o.x, o.y + h],
                    ])
                };
                let exact = rect(w, h);
                self.padded = exact.is_err();
                exact.or_else(|_| rect(w.max(1.0), h.max(1.0))).ok()
            }
        };
        let Some(region) = region else {
            self.inner = None;
            return;
        };
        self.border = match &self.region {
            Some(r) => (0..spec.len())
                .map(|c| !r.contains(spec.centre(c)))
                .collect(),
            None => vec![false; spec.len()],
        };
        self.inner = Some(ConvexPartition::new(region));
        self.spec = Some(*spec);
        self.corner_slot = vec![NONE; (spec.nx + 1) * (spec.ny + 1)];
        self.corners.clear();
    }

    /// Whether cell `(ix, iy)` occludes (cells outside the grid do).
    #[inline]
    fn occludes(&self, ix: i64, iy: i64) -> bool {
        let Some(spec) = &self.spec else { return true };
        ix < 0
            || iy < 0
            || ix >= spec.nx as i64
            || iy >= spec.ny as i64
            || self.flags[iy as usize * spec.nx + ix as usize] & flag::OCCLUDES != 0
    }

    /// Cell `(x, y)`'s clearance: the Chebyshev distance in cells to the nearest occluding
    /// cell, 0 where the cell occludes or lies off the grid (sight tests, per update).
    #[inline]
    fn clearance_of(&self, x: i64, y: i64) -> u8 {
        match &self.spec {
            Some(spec) => clearance_in(&self.clearance, spec.nx, spec.ny, x, y),
            None => 0,
        }
    }

    /// Whether the segment between two points (grid units) is clear of occluding cells,
    /// the cell at `to` left out unless `check_last`.
    #[inline]
    fn sees(&self, from: Vec2, to: Vec2, check_last: bool) -> bool {
        self.occluders == 0 || self.first_blocker(from, to, check_last).is_none()
    }

    /// The first occluding cell on the segment between two points (grid units), the cell
    /// at `to` left out unless `check_last`; `None` where the segment is clear.
    ///
    /// The exact traversal of [`segment_clear`], but through open space in jumps: from a
    /// cell whose nearest occluding cell is `k >= 3` cells away (Chebyshev), the segment
    /// goes `k - 1` cells in any direction without meeting one, so it skips them (no
    /// corner between two occluding cells lies there either, so the touching rules are
    /// kept); near an occluder it steps cell by cell. The answer is the traversal's, except
    /// where a restart point's rounding decides a corner that only rounding decides anyway.
    fn first_blocker(&self, from: Vec2, to: Vec2, check_last: bool) -> Option<(i64, i64)> {
        let Some(spec) = &self.spec else {
            return Some((0, 0));
        };
        if ![from.x, from.y, to.x, to.y].iter().all(|v| v.is_finite()) {
            return Some((i64::MIN, i64::MIN));
        }
        let last = end_cell(from, to);
        // (`clearance_of` with the grid read once.)
        let clearance = |x: i64, y: i64| clearance_in(&self.clearance, spec.nx, spec.ny, x, y);
        // From the far end: where the whole segment lies within the open square around the
        // end's cell, it is clear (the first jump below, taken from the other end).
        let (ex, ey) = (floor_i(to.x), floor_i(to.y));
        let k = clearance(ex, ey);
        if k >= 3 {
            let d = to - from;
            if d.x.abs().max(d.y.abs()) <= (k - 1) as f64 {
                return None;
            }
        }
        let mut a = from;
        let mut jumps = true;
        // Each round either jumps (at least 2 cells) or walks to a cell with room to jump,
        // so rounds are bounded by the segment's length in cells; past the bound (or where
        // a restart made no progress) the rest is walked cell by cell.
        let rounds = 2 * spec.nx + 2 * spec.ny + 8;
        for round in 0..rounds {
            if round + 1 == rounds {
                jumps = false;
            }
            let d = to - a;
            let first = |p: f64, dp: f64| {
                if dp < 0.0 {
                    ceil_i(p) - 1
                } else {
                    floor_i(p)
                }
            };
            let (ix, iy) = (first(a.x, d.x), first(a.y, d.y));
            let k = clearance(ix, iy);
            if jumps && k >= 3 {
                let chebyshev = d.x.abs().max(d.y.abs());
                let jump = (k - 1) as f64;
                if chebyshev <= jump {
                    return None; // the rest, the end's cell too, lies in open space
                }
                a += d * (jump / chebyshev);
                continue;
            }
            // Cell by cell, until the segment enters a cell with room to jump.
            match self.stretch(a, to, last, check_last, jumps) {
                Stretch::Blocked(b) => return Some(b),
                Stretch::Resume(t) => {
                    let next = a + d * t;
                    if next == a {
                        jumps = false; // no progress (rounding): walk the rest exactly
                    }
                    a = next;
                }
                Stretch::Clear => return None,
            }
        }
        None
    }

    /// One cell-by-cell stretch of [`GeodesicPartition::first_blocker`] from `a` to `to`:
    /// the [`walk_segment`] traversal, stopped at the first occluding cell (a cell piece
    /// that occludes, or a corner between two that do), at the end cell `last` (which
    /// blocks only with `check_last`), or with `jumps` where it enters a cell with room
    /// to jump (clearance at least 3), at that piece's fraction of the segment.
    ///
    /// The traversal's own loop with the test inlined, for the segments off grid lines
    /// (the walks of almost every sight test); the decisions are [`walk_segment`]'s, the
    /// same comparisons on the same numbers, so the answers are the same
    /// (`stretch_is_the_walk_with_the_test`). One byte per cell: the clearance map is 0
    /// exactly where a cell occludes.
    #[inline]
    fn stretch(
        &self,
        a: Vec2,
        to: Vec2,
        last: (i64, i64),
        check_last: bool,
        jumps: bool,
    ) -> Stretch {
        if self.spec.is_none() {
            return Stretch::Blocked((0, 0));
        }
        let (dx, dy) = (to.x - a.x, to.y - a.y);
        const LIMIT: f64 = (1u64 << 52) as f64;
        let unusual = ![a.x, a.y, to.x, to.y]
            .iter()
            .all(|v| v.is_finite() && v.abs() < LIMIT)
            || (dx == 0.0 && a.x == floor_i(a.x) as f64)
            || (dy == 0.0 && a.y == floor_i(a.y) as f64);
        if unusual {
            return self.stretch_by_walk(a, to, last, check_last, jumps);
        }
        let clearance = |x: i64, y: i64| self.clearance_of(x, y);
        // A cell piece entered at fraction `at / of` of the segment (divided only where
        // the fraction is needed).
        let cell = |x: i64, y: i64, at: f64, of: f64| -> Option<Stretch> {
            let k = clearance(x, y);
            if (x, y) == last {
                return Some(if check_last && k == 0 {
                    Stretch::Blocked((x, y))
                } else {
                    Stretch::Clear
                });
            }
            if k == 0 {
                return Some(Stretch::Blocked((x, y)));
            }
            if jumps && k >= RESUME_CLEARANCE {
                let t = (at / of).clamp(0.0, 1.0);
                if t > 0.0 {
                    return Some(Stretch::Resume(t));
                }
            }
            None
        };
        let sign = |d: f64| -> i64 {
            if d > 0.0 {
                1
            } else if d < 0.0 {
                -1
            } else {
                0
            }
        };
        let (sx, sy) = (sign(dx), sign(dy));
        let first = |p: f64, d: f64| -> i64 {
            if d < 0.0 {
                ceil_i(p) - 1
            } else {
                floor_i(p)
            }
        };
        let (mut ix, mut iy) = (first(a.x, dx), first(a.y, dy));
        let (ex, ey) = if sx == 0 && sy == 0 {
            (ix, iy)
        } else {
            let (ex, ey) = end_cell(a, to);
            (if sx == 0 { ix } else { ex }, if sy == 0 { iy } else { ey })
        };
        if let Some(end) = cell(ix, iy, 0.0, 1.0) {
            return end;
        }
        let (adx, ady) = (dx.abs(), dy.abs());
        let mut ax = if sx > 0 {
            (ix + 1) as f64 - a.x
        } else {
            a.x - ix as f64
        };
        let mut ay = if sy > 0 {
            (iy + 1) as f64 - a.y
        } else {
            a.y - iy as f64
        };
        while (ix, iy) != (ex, ey) {
            let order = if ix == ex {
                std::cmp::Ordering::Greater
            } else if iy == ey {
                std::cmp::Ordering::Less
            } else {
                (ax * ady).total_cmp(&(ay * adx))
            };
            let end = match order {
                std::cmp::Ordering::Less => {
                    let at = ax;
                    ix += sx;
                    ax += 1.0;
                    cell(ix, iy, at, adx)
                }
                std::cmp::Ordering::Greater => {
                    let at = ay;
                    iy += sy;
                    ay += 1.0;
                    cell(ix, iy, at, ady)
                }
                std::cmp::Ordering::Equal => {
                    // Exactly through a corner: the two side cells meet there.
                    if clearance(ix + sx, iy) == 0 && clearance(ix, iy + sy) == 0 {
                        return Stretch::Blocked((ix + sx, iy));
                    }
                    let at = ax;
                    ix += sx;
                    iy += sy;
                    ax += 1.0;
                    ay += 1.0;
                    cell(ix, iy, at, adx)
                }
            };
            if let Some(end) = end {
                return end;
            }
        }
        Stretch::Clear
    }

    /// [`GeodesicPartition::stretch`] through [`walk_segment`] itself: the segments on grid
    /// lines and those with non-finite or huge ends.
    fn stretch_by_walk(
        &self,
        a: Vec2,
        to: Vec2,
        last: (i64, i64),
        check_last: bool,
        jumps: bool,
    ) -> Stretch {
        let clearance = |x: i64, y: i64| self.clearance_of(x, y);
        let mut end = Stretch::Clear;
        walk_segment(a, to, |p| {
            if p.a == p.b {
                if p.a == last {
                    if check_last && self.occludes(p.a.0, p.a.1) {
                        end = Stretch::Blocked(p.a);
                    }
                    return false;
                }
                if self.occludes(p.a.0, p.a.1) {
                    end = Stretch::Blocked(p.a);
                    return false;
                }
                if jumps && p.t > 0.0 && clearance(p.a.0, p.a.1) >= RESUME_CLEARANCE {
                    end = Stretch::Resume(p.t);
                    return false;
                }
                true
            } else if self.occludes(p.a.0, p.a.1) && self.occludes(p.b.0, p.b.1) {
                end = Stretch::Blocked(p.a);
                false
            } else {
                true
            }
        });
        end
    }

    /// The first occluding cell on the segment between two points (grid units), the cell
    /// at `to` left out; `None` where the segment is clear.
    fn blocker(&self, from: Vec2, to: Vec2) -> Option<(i64, i64)> {
        if self.occluders == 0 {
            return None;
        }
        self.first_blocker(from, to, false)
    }

    /// [`GeodesicPartition::blocker`] of the line from `apex` (at `from`) to the centre `to`
    /// of cell `m`, remembered per cell where blocked (`flag::BLOCKED`):
    /// the answer is the same. (The flag keeps the look-up to the cells that have one: the
    /// flags are in the cache, a second array at random cells is not.)
    #[inline]
    fn direct_blocker(&mut self, m: usize, apex: u32, from: Vec2, to: Vec2) -> Option<(i64, i64)> {
        if self.flags[m] & flag::BLOCKED != 0 {
            let k = self.blocked[m];
            if k.apex == apex {
                return Some((k.at.0 as i64, k.at.1 as i64));
            }
        }
        let b = self.blocker(from, to)?;
        // (Cells beyond i32 are beyond any grid; such a blocker is not remembered.)
        if let (Ok(x), Ok(y)) = (i32::try_from(b.0), i32::try_from(b.1)) {
            self.blocked[m] = Blocked { apex, at: (x, y) };
            self.flags[m] |= flag::BLOCKED;
        }
        Some(b)
    }

    /// The occluding cell nearest to `from` on the segment from `from` to `to` (grid
    /// units), the cell at `from` left out (it is the segment's end cell, `from` its
    /// centre), walked cell by cell; `None` where the segment is clear.
    fn last_blocker(&self, from: Vec2, to: Vec2) -> Option<(i64, i64)> {
        let own = (floor_i(from.x), floor_i(from.y));
        let occludes = |c: (i64, i64)| c != own && self.occludes(c.0, c.1);
        let mut blocker = None;
        walk_segment(from, to, |p| {
            let hit = if p.a == p.b {
                occludes(p.a)
            } else {
                occludes(p.a) && occludes(p.b)
            };
            if hit {
                blocker = Some(if p.a == own { p.b } else { p.a });
            }
            !hit
        });
        blocker
    }

    /// The apex's position (grid units and metres) and its path length.
    #[inline]
    fn apex_geometry(&self, apex: u32, positions: &[Vec2]) -> (Vec2, Vec2, f64) {
        if apex & ROBOT != 0 {
            let i = (apex & !ROBOT) as usize;
            (self.at[i], positions[i], 0.0)
        } else {
            let c = &self.corners[apex as usize];
            (c.at, c.metres, c.length)
        }
    }

    #[inline]
    fn apex_owner(&self, apex: u32) -> u32 {
        if apex & ROBOT != 0 {
            apex & !ROBOT
        } else {
            self.corners[apex as usize].owner
        }
    }

    /// The straight-sight pass and the search (module documentation).
    /// Labels every cell (`Sweep`, `Setting`: no answers), or (`Until(cell)`, `Near`)
    /// the cells asked for, answers their lengths and first waypoints as `Setting` gives
    /// them, and forgets every label.
    fn label(
        &mut self,
        belief: &GridMap,
        positions: &[Vec2],
        mode: Settle,
    ) -> Vec<Option<(f64, Vec2)>> {
        let Some(spec) = self.spec else {
            return Vec::new();
        };
        let Some(inner) = self.inner.as_mut() else {
            return Vec::new();
        };
        inner.update(belief, positions);
        let n = positions.len();
        let len = spec.len();
        let known_only = self.options.known_only;
        let clearance = self.options.clearance / spec.resolution;
        self.offset = CORNER_OFFSET
            + if clearance.is_finite() && clearance > 0.0 {
                clearance.min(0.5)
            } else {
                0.0
            };
        self.at = positions.iter().map(|&p| grid_units(&spec, p)).collect();
        // Cell classes from the belief.
        self.flags.clear();
        self.flags.reserve(len);
        let mut occluders = 0;
        for (c, &s) in belief.states().iter().enumerate() {
            let f = match s {
                state::OBSTACLE if self.border[c] => 0,
                state::OBSTACLE => flag::OCCLUDES | flag::FORBIDDEN,
                state::FREE => flag::LABELLED | flag::EXPANDS,
                state::FRONTIER if known_only => flag::OCCLUDES | flag::LABELLED | flag::FORBIDDEN,
                _ if known_only => flag::OCCLUDES | flag::FORBIDDEN,
                _ => flag::LABELLED | flag::EXPANDS | flag::FORBIDDEN,
            };
            occluders += (f & flag::OCCLUDES != 0) as usize;
            self.flags.push(f);
        }
        self.occluders = occluders;
        if occluders > 0 {
            self.clearance = chebyshev_clearance(&self.flags, spec.nx, spec.ny);
            self.build_corner_kinds(&spec);
        }
        // 1. Straight sight from the Euclidean-nearest robot.
        let labelled: Vec<u32> = (0..len as u32)
            .filter(|&c| self.flags[c as usize] & flag::LABELLED != 0)
            .collect();
        let Some(inner) = self.inner.as_ref() else {
            return Vec::new();
        };
        // Whole row runs at once where every labelled cell lies in the region (always on a
        // map of its own, whose region is the grid's rectangle): the same owners.
        let nearest = if labelled.iter().all(|&c| !self.border[c as usize]) {
            let all = inner.assign_all(&spec);
            labelled.iter().map(|&c| all[c as usize]).collect()
        } else {
            inner.assign(&spec, &labelled, None)
        };
        if self.occluders > 0 {
            self.build_horizons(&spec, &labelled, &nearest);
        }
        let this = &*self;
        // Neighbouring cells behind one wall are mostly hidden by the same occluding cell:
        // each run of cells keeps the last blockers of its robot's tests, and a segment
        // through the inside of one of them is hidden without a walk (the walk would stop
        // there or before: the same answer).
        let sight = |seen: &mut ShadowCache, (&c, &o): (&u32, &u32)| -> bool {
            if o as usize >= n {
                return false;
            }
            let (ix, iy) = (c as usize % spec.nx, c as usize / spec.nx);
            let (from, to) = (this.at[o as usize], cell_centre(c as usize, spec.nx));
            // Most cells are well inside the robot's sight or well inside a shadow.
            match this.horizons[o as usize].sight(to) {
                Sight::Seen => return true,
                Sight::Hidden => return false,
                Sight::Unsure => {}
            }
            if seen.hides(o, from, to) {
                return false;
            }
            match this.first_blocker(from, to, false) {
                None => true,
                Some(b) => {
                    if b != (ix as i64, iy as i64) {
                        seen.remember(o, b);
                    }
                    false
                }
            }
        };
        let in_sight: Vec<bool> = if self.occluders == 0 {
            nearest.iter().map(|&o| (o as usize) < n).collect()
        } else {
            labelled
                .par_iter()
                .zip(nearest.par_iter())
                .with_min_len(4096)
                .map_init(ShadowCache::default, sight)
                .collect()
        };
        self.labels.clear();
        self.labels.resize(len, Label::NONE);
        self.reset_corners(&spec);
        let mut voronoi = vec![0usize; n];
        let mut pending = 0usize;
        for ((&c, &o), &seen) in labelled.iter().zip(&nearest).zip(&in_sight) {
            let c = c as usize;
            if (o as usize) < n {
                voronoi[o as usize] += 1;
            }
            if seen {
                self.labels[c].dist = distance_sq(spec.centre(c), positions[o as usize]).sqrt();
                self.labels[c].owner = o;
                self.labels[c].apex = ROBOT | o;
                self.flags[c] |= flag::FINAL;
            } else {
                pending += 1;
            }
        }
        // 2. Around corners.
        if let Settle::Until(target) = mode {
            let f = self.flags.get(target).copied().unwrap_or(0);
            if f & flag::LABELLED != 0 && f & flag::FINAL == 0 {
                self.search(&spec, positions, &labelled, mode);
            }
            let answer = self.answer(target);
            self.forget(&spec, n);
            return vec![answer];
        }
        if mode == Settle::Near {
            // The targets in straight sight are final already: the shortest of them sets
            // the radius before the search.
            let first = self
                .near
                .cells
                .iter()
                .filter(|&&t| {
                    self.flags
                        .get(t as usize)
                        .is_some_and(|f| f & flag::FINAL != 0)
                })
                .map(|&t| self.labels[t as usize].dist)
                .fold(f64::INFINITY, f64::min);
            self.set_near_radius(&spec, first);
            if pending > 0 && !self.near_done(&spec) {
                self.search(&spec, positions, &labelled, mode);
            }
            let near = &self.near;
            let answers = near
                .cells
                .iter()
                .map(|&t| {
                    let within = (spec.centre(t as usize) - near.from).norm() <= near.radius;
                    if within {
                        self.answer(t as usize)
                    } else {
                        None
                    }
                })
                .collect();
            self.forget(&spec, n);
            return answers;
        }
        if pending > 0 {
            if mode == Settle::Sweep {
                self.sweep(&spec, positions);
            } else {
                self.search(&spec, positions, &labelled, mode);
            }
        }
        self.settle_owners();
        // The cells of each robot (a counting sort), and which cells are Voronoi cells.
        self.start.clear();
        self.start.resize(n + 1, 0);
        let mut in_sight_count = vec![0usize; n];
        for &c in &labelled {
            let o = self.labels[c as usize].owner;
            if o != NONE {
                self.start[o as usize + 1] += 1;
                if self.flags[c as usize] & flag::FINAL != 0 {
                    in_sight_count[o as usize] += 1;
                }
            }
        }
        for i in 0..n {
            self.start[i + 1] += self.start[i];
        }
        self.by_owner.clear();
        self.by_owner.resize(self.start[n], 0);
        let mut fill = self.start.clone();
        for &c in &labelled {
            let o = self.labels[c as usize].owner;
            if o != NONE {
                self.by_owner[fill[o as usize]] = c;
                fill[o as usize] += 1;
            }
        }
        self.euclidean = (0..n)
            .map(|i| {
                let owned = self.start[i + 1] - self.start[i];
                !known_only && voronoi[i] == in_sight_count[i] && owned == in_sight_count[i]
            })
            .collect();
        Vec::new()
    }

    /// The update's labelling around corners (module documentation, step 2): the
    /// wavefront of module `wavefront` from the robots and the convex corners, the final
    /// cells fixed; its corner roots become the corner table, its roots the cells' apexes.
    fn sweep(&mut self, spec: &GridSpec, positions: &[Vec2]) {
        let res = spec.resolution;
        let mut wave = std::mem::take(&mut self.wave);
        let mut kinds = std::mem::take(&mut self.kinds);
        wave.reset(spec.nx, spec.ny);
        kinds.clear();
        for (c, &f) in self.flags.iter().enumerate() {
            let mut k = 0;
            if f & flag::OCCLUDES != 0 {
                k |= wavefront::kind::OCCLUDES;
                if f & flag::LABELLED != 0 {
                    k |= wavefront::kind::END;
                }
            }
            if f & flag::FINAL != 0 {
                k |= wavefront::kind::FIXED;
                wave.fix(c, self.labels[c].dist / res, self.labels[c].owner);
            }
            kinds.push(k);
        }
        let robots: Vec<(f64, f64)> = self.at.iter().map(|p| (p.x, p.y)).collect();
        // (Cancelled, the labels are partial: the step that asked is dropped.)
        let _ = wave.label(&kinds, &robots, &self.rank, self.offset);
        // The corner roots, then the paths to them and to the cells.
        let mut slot = vec![NONE; wave.roots.len()];
        for (id, r) in wave.roots.iter().enumerate() {
            if !r.robot && r.g.is_finite() {
                let at = Vec2::new(r.x, r.y);
                slot[id] = self.corner(spec, r.point.0, r.point.1, at, spec.origin + at * res);
            }
        }
        let apex = |id: u32| -> u32 {
            let r = &wave.roots[id as usize];
            if r.robot {
                ROBOT | r.owner
            } else {
                slot[id as usize]
            }
        };
        for (id, r) in wave.roots.iter().enumerate() {
            if slot[id] != NONE {
                let k = &mut self.corners[slot[id] as usize];
                k.length = r.g * res;
                k.parent = apex(r.parent);
                k.owner = r.owner;
                k.settled = true;
            }
        }
        for (c, &k) in kinds.iter().enumerate() {
            let root = wave.root[c];
            if k & wavefront::kind::FIXED == 0
                && root != NONE
                && self.flags[c] & flag::LABELLED != 0
            {
                self.labels[c] = Label {
                    dist: wave.length[c] * res,
                    owner: wave.owner[c],
                    apex: apex(root),
                };
            }
        }
        self.wave = wave;
        self.kinds = kinds;
        if self.options.known_only {
            self.end_bends(spec, positions);
        }
    }

    /// Paths into the end cells (frontier cells with `known_only`, which occlude) that bend
    /// last at one of the cell's own grid points, convex once the cell is left out
    /// ([`Self::end_corner_away`]): to the bend's apex from the apex of a labelled
    /// neighbour sharing that point where it sees it, else bent at a labelled corner around
    /// the cell that blocks it, or from a labelled corner near the end cell. Each end cell
    /// keeps the shortest.
    fn end_bends(&mut self, spec: &GridSpec, positions: &[Vec2]) {
        let (nx, ny) = (spec.nx as i64, spec.ny as i64);
        let mut near = Vec::with_capacity(36);
        for m in 0..spec.len() {
            let f = self.flags[m];
            if f & (flag::OCCLUDES | flag::LABELLED) != flag::OCCLUDES | flag::LABELLED
                || f & flag::FINAL != 0
            {
                continue;
            }
            let (mx, my) = ((m % spec.nx) as i64, (m / spec.nx) as i64);
            let centre = spec.centre(m);
            near.clear();
            near.extend((my - 2..=my + 3).flat_map(|y| (mx - 2..=mx + 3).map(move |x| (x, y))));
            let mut best: Option<EndBend> = None;
            let beat = (self.labels[m].dist, self.labels[m].owner);
            for g in [(mx, my), (mx + 1, my), (mx, my + 1), (mx + 1, my + 1)] {
                let Some(away) = self.end_corner_away((mx, my), g) else {
                    continue;
                };
                let at = Vec2::new(g.0 as f64, g.1 as f64) + away * self.offset;
                let metres = spec.origin + at * spec.resolution;
                let leg = (centre - metres).norm();
                let target = (at, metres, true);
                // The best path to the bend's apex: from the corners near the end cell ...
                let mut to = self.best_bend(spec, None, &near, target, NONE, (f64::INFINITY, NONE));
                // ... and from the apexes of the labelled cells sharing the point.
                for (cx, cy) in [(g.0 - 1, g.1 - 1), (g.0, g.1 - 1), (g.0 - 1, g.1), g] {
                    if cx < 0 || cy < 0 || cx >= nx || cy >= ny {
                        continue;
                    }
                    let c = (cy * nx + cx) as usize;
                    let apex = self.labels[c].apex;
                    if self.flags[c] & flag::EXPANDS == 0 || apex == NONE {
                        continue;
                    }
                    let (a_grid, a_metres, a_length) = self.apex_geometry(apex, positions);
                    let beat = to.map_or((f64::INFINITY, NONE), |(l, a)| (l, self.apex_owner(a)));
                    let direct = a_length + (metres - a_metres).norm();
                    let found = match self.first_blocker(a_grid, at, true) {
                        None => Some((direct, apex)),
                        // Around the first blocking cell, else the one nearest the bend.
                        Some(b) => self
                            .best_bend(spec, Some(b), &[], target, NONE, beat)
                            .or_else(|| {
                                let last = self.last_blocker(at, a_grid).filter(|&l| l != b)?;
                                self.best_bend(spec, Some(last), &[], target, NONE, beat)
                            }),
                    };
                    if let Some((l, a)) = found {
                        if self.beats((l, self.apex_owner(a)), beat) {
                            to = Some((l, a));
                        }
                    }
                }
                let Some((length, parent)) = to else { continue };
                let bend = EndBend {
                    via: length + leg,
                    point: g,
                    at,
                    length,
                    parent,
                };
                self.keep_better(&mut best, beat, bend);
            }
            if let Some(e) = best {
                let slot = self.end_corner(spec, e.point, e.at, e.length, e.parent);
                self.labels[m] = Label {
                    dist: e.via,
                    owner: self.apex_owner(e.parent),
                    apex: slot,
                };
            }
        }
    }

    /// The length and first waypoint of the path found to `cell`: its first vertex after
    /// the robot along the parent chain ([`Self::path`]; a stopped search has no
    /// [`Self::settle_owners`] to make the corners' first vertices).
    fn answer(&self, cell: usize) -> Option<(f64, Vec2)> {
        let length = self.path_length(cell)?;
        self.path(cell).get(1).map(|&w| (length, w))
    }

    /// Forgets the labels and corners of a stopped search: no cell has a path, no robot
    /// a cell, until the next update.
    fn forget(&mut self, spec: &GridSpec, n: usize) {
        self.labels.clear();
        self.labels.resize(spec.len(), Label::NONE);
        self.reset_corners(spec);
        self.start.clear();
        self.start.resize(n + 1, 0);
        self.by_owner.clear();
        self.euclidean.clear();
        self.euclidean.resize(n, false);
    }

    /// Each robot's horizon over the box of the `labelled` cells whose Euclidean-nearest
    /// robot it is (`nearest`), grown by a cell: every segment of the straight-sight pass
    /// from that robot lies in the box, so the occluding cells outside it do not matter.
    fn build_horizons(&mut self, spec: &GridSpec, labelled: &[u32], nearest: &[u32]) {
        let (nx, ny) = (spec.nx, spec.ny);
        let n = self.at.len();
        let mut boxes = vec![(usize::MAX, usize::MAX, 0usize, 0usize); n];
        for (&c, &o) in labelled.iter().zip(nearest) {
            if let Some(b) = boxes.get_mut(o as usize) {
                let (x, y) = (c as usize % nx, c as usize / nx);
                *b = (b.0.min(x), b.1.min(y), b.2.max(x + 1), b.3.max(y + 1));
            }
        }
        let mut horizons = std::mem::take(&mut self.horizons);
        horizons.resize_with(n, Horizon::default);
        let (flags, at) = (&self.flags, &self.at);
        horizons
            .par_iter_mut()
            .zip(boxes.par_iter())
            .enumerate()
            .for_each(|(i, (h, &(x0, y0, x1, y1)))| {
                let p = at[i];
                let inside = p.x >= 0.0 && p.y >= 0.0 && p.x < nx as f64 && p.y < ny as f64;
                if x0 == usize::MAX || !inside {
                    // No cells, or a robot off the grid (whose walks' cells block): walk.
                    h.reset(p, 1.0);
                    h.set_blind();
                    return;
                }
                let (px, py) = (p.x as usize, p.y as usize);
                let (x0, y0) = (x0.min(px).saturating_sub(1), y0.min(py).saturating_sub(1));
                let (x1, y1) = ((x1.max(px + 1) + 1).min(nx), (y1.max(py + 1) + 1).min(ny));
                let reach = [(x0, y0), (x1, y0), (x0, y1), (x1, y1)]
                    .iter()
                    .map(|&(x, y)| (Vec2::new(x as f64, y as f64) - p).norm())
                    .fold(0.0, f64::max);
                h.reset(p, reach);
                h.add_box((nx, ny), (x0, y0, x1, y1), |c| {
                    flags[c] & flag::OCCLUDES != 0
                });
            });
        self.horizons = horizons;
    }

    /// Forgets the corners of the last update.
    fn reset_corners(&mut self, spec: &GridSpec) {
        let stride = spec.nx + 1;
        for c in &self.corners {
            let (x, y) = (c.point.0 as usize, c.point.1 as usize);
            if let Some(s) = self.corner_slot.get_mut(y * stride + x) {
                *s = NONE;
            }
        }
        self.corners.clear();
    }

    /// Whether a candidate `(length, owner)` beats the label of `cell`.
    #[inline]
    fn improves(&self, cell: usize, length: f64, owner: u32) -> bool {
        self.beats(
            (length, owner),
            (self.labels[cell].dist, self.labels[cell].owner),
        )
    }

    /// Whether a path of `(length, owner)` beats one of `(length, owner)` `b`: shorter, or
    /// as long and its owner takes the tie ([`Self::before`]).
    #[inline]
    fn beats(&self, (length, owner): (f64, u32), (b_length, b_owner): (f64, u32)) -> bool {
        length < b_length || (length == b_length && self.before(owner, b_owner))
    }

    /// Keeps in `best` whichever of it and `bend` is the shorter path into an end cell
    /// (ties by owner); where `best` is empty, `bend` only if it beats `beat`, the end
    /// cell's label.
    fn keep_better(&self, best: &mut Option<EndBend>, beat: (f64, u32), bend: EndBend) {
        let against = match best {
            Some(e) => (e.via, self.apex_owner(e.parent)),
            None => beat,
        };
        if self.beats((bend.via, self.apex_owner(bend.parent)), against) {
            *best = Some(bend);
        }
    }

    /// Whether robot `a` takes an exact tie of length from robot `b` (`NONE`: no robot):
    /// the smaller position does.
    #[inline]
    fn before(&self, a: u32, b: u32) -> bool {
        let rank = |o: u32| self.rank.get(o as usize).copied().unwrap_or(u32::MAX);
        rank(a) < rank(b)
    }

    /// The label-setting search from the final cells into the others (one robot's paths).
    /// Its nodes are the cells and the convex corners; a queue entry below `len` is a cell,
    /// at or above it the corner `entry - len`.
    fn search(&mut self, spec: &GridSpec, positions: &[Vec2], labelled: &[u32], mode: Settle) {
        let (nx, ny) = (spec.nx, spec.ny);
        let cells = spec.len() as u32;
        let mut queue = std::mem::take(&mut self.queue);
        queue.reset(BUCKET_CELLS * spec.resolution);
        // (Remembered blocked lines: read only where the cell's flag says so.)
        self.blocked.resize(spec.len(), Blocked::default());
        // Seeds: the final cells next to a pending one ...
        for &c in labelled {
            let c = c as usize;
            if self.flags[c] & flag::FINAL != 0 {
                continue;
            }
            let (cx, cy) = (c % nx, c / nx);
            for (ddx, ddy) in EIGHT {
                let (x, y) = (cx as i64 + ddx, cy as i64 + ddy);
                if x < 0 || y < 0 || x >= nx as i64 || y >= ny as i64 {
                    continue;
                }
                let m = y as usize * nx + x as usize;
                if self.flags[m] & (flag::FINAL | flag::SEED | flag::EXPANDS)
                    == flag::FINAL | flag::EXPANDS
                {
                    self.flags[m] |= flag::SEED;
                    queue.push(m as u32, self.labels[m].dist);
                }
            }
        }
        // ... each robot's own cell ...
        for (i, &p) in positions.iter().enumerate() {
            let g = self.at[i];
            if !(g.x >= 0.0 && g.y >= 0.0 && g.x < nx as f64 && g.y < ny as f64) {
                continue;
            }
            let c = g.y as usize * nx + g.x as usize;
            let f = self.flags[c];
            if f & flag::LABELLED == 0 || f & flag::FINAL != 0 {
                continue;
            }
            let d = distance_sq(spec.centre(c), p).sqrt();
            if self.improves(c, d, i as u32) && self.sees(g, cell_centre(c, nx), false) {
                self.set(c, d, ROBOT | i as u32);
                queue.push(c as u32, d);
            }
        }
        // ... and every convex corner: from its Euclidean-nearest robot where that one sees
        // it (exact, as for a cell), and from the robot of each final cell around it.
        for y in 0..=ny as i64 {
            for x in 0..=nx as i64 {
                let Some(away) = self.convex_corner(x, y) else {
                    continue;
                };
                if let Some(inner) = &self.inner {
                    let at = Vec2::new(x as f64, y as f64) + away * self.offset;
                    let s = inner.index().nearest(spec.origin + at * spec.resolution);
                    if s < positions.len() {
                        self.offer_corner(
                            spec,
                            positions,
                            ROBOT | s as u32,
                            x,
                            y,
                            away,
                            &mut queue,
                        );
                    }
                }
                for (cx, cy) in [(x - 1, y - 1), (x, y - 1), (x - 1, y), (x, y)] {
                    if cx < 0 || cy < 0 || cx >= nx as i64 || cy >= ny as i64 {
                        continue;
                    }
                    let c = cy as usize * nx + cx as usize;
                    if self.flags[c] & flag::FINAL != 0 {
                        self.offer_corner(
                            spec,
                            positions,
                            self.labels[c].apex,
                            x,
                            y,
                            away,
                            &mut queue,
                        );
                    }
                }
            }
        }
        let mut popped = 0u32;
        // Label-setting: a cell is final once taken from the queue with its label (marked
        // with `flag::SEED`, which the seeds, all final already, carry too), a corner
        // once taken with its length; the relaxations skip final nodes.
        // `Until(target)`: whether the target is final (then the search ends as soon as
        // the corners of its path are too).
        let mut target_final = false;
        while let Some((node, length)) = queue.pop() {
            // A cancelled step drops this partition (`crate::cancel`): stop early.
            popped = popped.wrapping_add(1);
            if popped % 4096 == 0 && crate::cancel::requested() {
                break;
            }
            if node >= cells {
                let slot = (node - cells) as usize;
                if length == self.corners[slot].length && !self.corners[slot].settled {
                    self.corners[slot].settled = true;
                    self.expand_corner(spec, positions, slot, &mut queue);
                    if let (Settle::Until(target), true) = (mode, target_final) {
                        if self.path_settled(target) {
                            break;
                        }
                    }
                    if mode == Settle::Near && self.near_done(spec) {
                        break;
                    }
                }
                continue;
            }
            let c = node as usize;
            let f = self.flags[c];
            if length != self.labels[c].dist || f & (flag::SEED | flag::FINAL) == flag::SEED {
                continue; // superseded, or final already
            }
            self.flags[c] |= flag::SEED;
            if f & flag::EXPANDS != 0 {
                self.expand(spec, positions, c, &mut queue);
            }
            if mode == Settle::Until(c) {
                target_final = true;
                if self.path_settled(c) {
                    break;
                }
            }
            if mode == Settle::Near && f & flag::FINAL == 0 && self.near_final(spec, c) {
                break;
            }
        }
        for f in &mut self.flags {
            *f &= !flag::SEED;
        }
        self.queue = queue;
    }

    /// In a [`Settle::Near`] search, after cell `c` became final: counts it, sets the radius
    /// at the first of the targets, and says whether the search may stop.
    fn near_final(&mut self, spec: &GridSpec, c: usize) -> bool {
        let near = &self.near;
        if near.cells.binary_search(&(c as u32)).is_err() {
            return false;
        }
        if near.radius.is_infinite() {
            self.set_near_radius(spec, self.labels[c].dist);
        } else if (spec.centre(c) - near.from).norm() <= near.radius {
            self.near.remaining -= 1;
        }
        self.near_done(spec)
    }

    /// Sets a [`Settle::Near`] search's radius from the length `first` of a final path to
    /// one of its cells (nothing where that is infinite, or the radius is set), and counts
    /// the wanted cells that may still become final (labelled, not final yet).
    fn set_near_radius(&mut self, spec: &GridSpec, first: f64) {
        let radius = first + self.near.extra;
        if self.near.radius.is_finite() || !radius.is_finite() {
            return;
        }
        let from = self.near.from;
        let remaining = self
            .near
            .cells
            .iter()
            .filter(|&&t| {
                let f = self.flags.get(t as usize).copied().unwrap_or(0);
                (spec.centre(t as usize) - from).norm() <= radius
                    && f & flag::LABELLED != 0
                    && f & (flag::FINAL | flag::SEED) == 0
            })
            .count();
        self.near.radius = radius;
        self.near.remaining = remaining;
    }

    /// Whether every wanted cell of a [`Settle::Near`] search and the corners of its path
    /// are final.
    fn near_done(&self, spec: &GridSpec) -> bool {
        let near = &self.near;
        near.radius.is_finite()
            && near.remaining == 0
            && near.cells.iter().all(|&t| {
                (spec.centre(t as usize) - near.from).norm() > near.radius
                    || self.path_settled(t as usize)
            })
    }

    /// Whether every corner of the path to `cell` is final (label-setting search).
    fn path_settled(&self, cell: usize) -> bool {
        let mut a = self.labels[cell].apex;
        // A parent is always shorter, so the chain ends; bounded anyway.
        for _ in 0..=self.corners.len() {
            if a == NONE || a & ROBOT != 0 {
                return true;
            }
            let k = &self.corners[a as usize];
            if !k.settled {
                return false;
            }
            a = k.parent;
        }
        true
    }

    #[inline]
    fn set(&mut self, cell: usize, length: f64, apex: u32) {
        self.labels[cell].dist = length;
        self.labels[cell].apex = apex;
        self.labels[cell].owner = self.apex_owner(apex);
    }

    /// Offers cell `c`'s apex to each neighbour (where it sees the neighbour's centre) and
    /// to each convex corner of `c` (where it sees the corner).
    fn expand(&mut self, spec: &GridSpec, positions: &[Vec2], c: usize, queue: &mut Buckets) {
        let (nx, ny) = (spec.nx, spec.ny);
        let (cx, cy) = (c % nx, c / nx);
        let apex = self.labels[c].apex;
        let owner = self.labels[c].owner;
        let (a_grid, a_metres, a_length) = self.apex_geometry(apex, positions);
        // (No corner is made before the neighbours are done: this holds for all eight.)
        let near_c = self.near_corner(cx, cy);
        for (ddx, ddy) in EIGHT {
            let (x, y) = (cx as i64 + ddx, cy as i64 + ddy);
            if x < 0 || y < 0 || x >= nx as i64 || y >= ny as i64 {
                continue;
            }
            let m = y as usize * nx + x as usize;
            let f = self.flags[m];
            // (`SEED` outside the final cells: final in a label-setting search.)
            if f & flag::LABELLED == 0 || f & (flag::FINAL | flag::SEED) != 0 {
                continue;
            }
            let m_metres = spec.centre_of(x as usize, y as usize);
            let direct = a_length + (m_metres - a_metres).norm();
            let centre = Vec2::new(x as f64 + 0.5, y as f64 + 0.5);
            let target = (centre, m_metres, false);
            // The corners of c and m: a corner already reached may give m a shorter path
            // than c's apex does, where the cell centres near the corner lie on the other
            // side of an ownership boundary and so never carry it as their apex.
            // (Built only where a bend is tried: most relaxations need none.)
            let (qx, qy) = (cx as i64, cy as i64);
            let extra = || {
                [
                    (qx, qy),
                    (qx + 1, qy),
                    (qx, qy + 1),
                    (qx + 1, qy + 1),
                    (x, y),
                    (x + 1, y),
                    (x, y + 1),
                    (x + 1, y + 1),
                ]
            };
            let mut choice: Option<(f64, u32)> = None;
            let end = f & (flag::EXPANDS | flag::OCCLUDES) == flag::OCCLUDES;
            // (A bend of c's path is never shorter than its straight line.)
            if self.improves(m, direct, owner) {
                choice = match self.direct_blocker(m, apex, a_grid, centre) {
                    None => Some((direct, apex)),
                    // The path bends at a convex corner already reached around the obstacle
                    // cell that blocks the straight line (where a shadow starts, however
                    // far from the cells that border it).
                    Some(b) => {
                        let beat = (self.labels[m].dist, self.labels[m].owner);
                        let mut bend = self.best_bend(spec, Some(b), &extra(), target, apex, beat);
                        if end || bend.is_none() {
                            // The corner the path bends at can lie around the blocking cell
                            // nearest to m rather than the first one, where the line is
                            // blocked twice (a far obstacle, then the wall at m): m's
                            // neighbours may all see the apex, so none carries that corner
                            // (tried where the first blocker gives nothing; always for an
                            // end cell, which passes no corner's label on).
                            if let Some(last) = self.last_blocker(centre, a_grid) {
                                if last != b {
                                    let beat = bend.map_or(beat, |(l, a)| (l, self.apex_owner(a)));
                                    if let Some(better) = self.best_bend(
                                        spec,
                                        Some(last),
                                        &extra(),
                                        target,
                                        apex,
                                        beat,
                                    ) {
                                        bend = Some(better);
                                    }
                                }
                            }
                        }
                        bend
                    }
                };
            }
            if near_c || self.near_corner(x as usize, y as usize) {
                let beat = match choice {
                    Some((l, a)) => (l, self.apex_owner(a)),
                    None => (self.labels[m].dist, self.labels[m].owner),
                };
                if let Some(better) = self.best_bend(spec, None, &extra(), target, NONE, beat) {
                    choice = Some(better);
                }
            }
            if end {
                // An end cell that occludes (a frontier cell with `known_only`): its path may
                // bend last at one of its own grid points, convex once the cell is left out.
                let beat = match choice {
                    Some((l, a)) => (l, self.apex_owner(a)),
                    None => (self.labels[m].dist, self.labels[m].owner),
                };
                let end = self.end_bend(
                    spec,
                    (cx, cy),
                    (x, y),
                    (apex, a_grid, a_metres, a_length),
                    &extra(),
                    m_metres,
                    beat,
                );
                if let Some(e) = end {
                    let slot = self.end_corner(spec, e.point, e.at, e.length, e.parent);
                    choice = Some((e.via, slot));
                }
            }
            if let Some((via, a)) = choice {
                self.set(m, via, a);
                queue.push(m as u32, via);
            }
        }
        if self.flags[c] & flag::CORNERED == 0 {
            return;
        }
        let (gx, gy) = (cx as i64, cy as i64);
        for (x, y) in [(gx, gy), (gx + 1, gy), (gx, gy + 1), (gx + 1, gy + 1)] {
            if let Some(away) = self.convex_corner(x, y) {
                self.offer_corner(spec, positions, apex, x, y, away, queue);
            }
        }
    }

    /// The shortest path found into the occluding end cell `m` (a frontier cell with
    /// `known_only`, centre `m_metres`) that bends last at a grid point `g` shared by `m`
    /// and its neighbour `c`, where `g` is a convex corner once `m` is left out (one other
    /// cell of the four around `g` occludes, one sharing an edge with `m`): the path to the
    /// apex off `g` (from `c`'s apex, or bent at a labelled corner around the cell that
    /// blocks it or among `extra`), then into `m`. Only one that beats `(length, owner)`.
    #[allow(clippy::too_many_arguments)]
    fn end_bend(
        &self,
        spec: &GridSpec,
        (cx, cy): (usize, usize),
        (mx, my): (i64, i64),
        (apex, a_grid, a_metres, a_length): (u32, Vec2, Vec2, f64),
        extra: &[(i64, i64)],
        m_metres: Vec2,
        beat: (f64, u32),
    ) -> Option<EndBend> {
        let mut best: Option<EndBend> = None;
        let (cx, cy) = (cx as i64, cy as i64);
        for g in [(mx, my), (mx + 1, my), (mx, my + 1), (mx + 1, my + 1)] {
            if !(g.0 == cx || g.0 == cx + 1) || !(g.1 == cy || g.1 == cy + 1) {
                continue; // not a grid point of c
            }
            let Some(away) = self.end_corner_away((mx, my), g) else {
                continue;
            };
            let at = Vec2::new(g.0 as f64, g.1 as f64) + away * self.offset;
            let metres = spec.origin + at * spec.resolution;
            let leg = (m_metres - metres).norm();
            let target = (at, metres, true);
            let direct = a_length + (metres - a_metres).norm();
            let mut to: Option<(f64, u32)> = match self.first_blocker(a_grid, at, true) {
                None => Some((direct, apex)),
                Some(b) => {
                    self.best_bend(spec, Some(b), extra, target, NONE, (f64::INFINITY, NONE))
                }
            };
            let around = to.map_or((f64::INFINITY, NONE), |(l, a)| (l, self.apex_owner(a)));
            if let Some(better) = self.best_bend(spec, None, extra, target, NONE, around) {
                to = Some(better);
            }
            let Some((length, parent)) = to else { continue };
            let bend = EndBend {
                via: length + leg,
                point: g,
                at,
                length,
                parent,
            };
            self.keep_better(&mut best, beat, bend);
        }
        best
    }

    /// The direction away from the other occluding cell at grid point `g`, when `g` is a
    /// convex corner once the end cell `m` is left out: exactly one other of the four cells
    /// around `g` occludes, and it shares an edge with `m`. (Where it touches `m` only at
    /// `g`, the two free cells at `g` share edges with `m`, and a path enters `m` across
    /// them without bending at `g`.)
    fn end_corner_away(&self, (mx, my): (i64, i64), (gx, gy): (i64, i64)) -> Option<Vec2> {
        let mut other = None;
        for (x, y) in [(gx - 1, gy - 1), (gx, gy - 1), (gx - 1, gy), (gx, gy)] {
            if (x, y) == (mx, my) || !self.occludes(x, y) {
                continue;
            }
            if other.is_some() {
                return None;
            }
            other = Some((x, y));
        }
        let (ox, oy) = other?;
        if ox != mx && oy != my {
            return None; // diagonal to m
        }
        Some(Vec2::new(
            if ox == gx - 1 { 1.0 } else { -1.0 },
            if oy == gy - 1 { 1.0 } else { -1.0 },
        ))
    }

    /// A corner entry for the bend at grid point `g` into an end cell (apex `at`, grid
    /// units; path length `length` to it from `parent`). It is no node of the search (not
    /// in the corner table by grid point, never queued): only the vertex of that one path.
    fn end_corner(
        &mut self,
        spec: &GridSpec,
        g: (i64, i64),
        at: Vec2,
        length: f64,
        parent: u32,
    ) -> u32 {
        let owner = self.apex_owner(parent);
        let slot = self.corners.len() as u32;
        let first = if parent & ROBOT != 0 {
            slot
        } else {
            self.corners[parent as usize].first
        };
        self.corners.push(Corner {
            point: g,
            at,
            metres: spec.origin + at * spec.resolution,
            length,
            parent,
            owner,
            first,
            settled: true,
        });
        slot
    }

    /// Offers the path to `apex` and on to the convex corner at grid point `(x, y)` (its
    /// apex off the point along `away`), where the apex sees it.
    #[allow(clippy::too_many_arguments)]
    fn offer_corner(
        &mut self,
        spec: &GridSpec,
        positions: &[Vec2],
        apex: u32,
        x: i64,
        y: i64,
        away: Vec2,
        queue: &mut Buckets,
    ) {
        let owner = self.apex_owner(apex);
        let (a_grid, a_metres, a_length) = self.apex_geometry(apex, positions);
        let at = Vec2::new(x as f64, y as f64) + away * self.offset;
        let metres = spec.origin + at * spec.resolution;
        let length = a_length + (metres - a_metres).norm();
        let key = y as usize * (spec.nx + 1) + x as usize;
        if let Some(&slot) = self.corner_slot.get(key).filter(|&&s| s != NONE) {
            let k = &self.corners[slot as usize];
            if k.settled
                || !(length < k.length || (length == k.length && self.before(owner, k.owner)))
            {
                return;
            }
        }
        if apex & ROBOT == 0 && self.corners[apex as usize].at == at {
            return; // itself
        }
        let (parent, length, owner) = match self.blocker(a_grid, at) {
            None => (apex, length, owner),
            Some(blocker) => {
                // As for a cell: a bend at a corner around the blocking cell. (A line from
                // corner to corner often passes exactly through a third grid point, where
                // rounding decides; the path through that corner is then found this way.)
                let key = y as usize * (spec.nx + 1) + x as usize;
                let beat = match self.corner_slot[key] {
                    NONE => (f64::INFINITY, NONE),
                    s => (
                        self.corners[s as usize].length,
                        self.corners[s as usize].owner,
                    ),
                };
                let target = (at, metres, true);
                let exclude = self.corner_slot[key];
                let mut bend = self.best_bend(spec, Some(blocker), &[], target, exclude, beat);
                // And around the blocking cell nearest to the corner where the first gives
                // none (a line blocked twice, as for a cell).
                if bend.is_none() {
                    if let Some(last) = self.last_blocker(at, a_grid).filter(|&l| l != blocker) {
                        bend = self.best_bend(spec, Some(last), &[], target, exclude, beat);
                    }
                }
                match bend {
                    Some((length, slot)) => (slot, length, self.corners[slot as usize].owner),
                    None => return,
                }
            }
        };
        let slot = self.corner(spec, x, y, at, metres);
        let first = if parent & ROBOT != 0 {
            slot
        } else {
            self.corners[parent as usize].first
        };
        self.corners[slot as usize] = Corner {
            length,
            parent,
            owner,
            first,
            ..self.corners[slot as usize]
        };
        queue.push(spec.len() as u32 + slot, length);
    }

    /// The shortest path to `to` (grid units, metres, and whether the cell at `to` is
    /// checked) that bends last at a labelled convex corner (other than `exclude`) among
    /// the 4 x 4 grid points around the cell `blocker` (if any) and the points `extra`,
    /// seeing `to`; only one that beats `(length, owner)`: its length and corner.
    fn best_bend(
        &self,
        spec: &GridSpec,
        blocker: Option<(i64, i64)>,
        extra: &[(i64, i64)],
        (to, to_metres, check_last): (Vec2, Vec2, bool),
        exclude: u32,
        beat: (f64, u32),
    ) -> Option<(f64, u32)> {
        let mut best: Option<(f64, u32)> = None;
        let (bx, by, rows) = match blocker {
            Some((bx, by)) => (bx, by, 4),
            None => (0, 0, 0),
        };
        let around =
            (by - 1..by - 1 + rows).flat_map(|py| (bx - 1..=bx + 2).map(move |px| (px, py)));
        for (px, py) in around.chain(extra.iter().copied()) {
            if px < 0 || py < 0 || px > spec.nx as i64 || py > spec.ny as i64 {
                continue;
            }
            let slot = self.corner_slot[py as usize * (spec.nx + 1) + px as usize];
            if slot == NONE || slot == exclude {
                continue;
            }
            let k = &self.corners[slot as usize];
            let via = k.length + (to_metres - k.metres).norm();
            let (b, o) = best.unwrap_or(beat);
            if (via < b || (via == b && k.owner < o)) && self.sees(k.at, to, check_last) {
                best = Some((via, slot));
            }
        }
        best
    }

    /// A settled corner: the cells around it take it as their apex where that shortens
    /// their path, and the convex corners at the far ends of the wall faces it starts are
    /// offered the path along the face.
    fn expand_corner(
        &mut self,
        spec: &GridSpec,
        positions: &[Vec2],
        slot: usize,
        queue: &mut Buckets,
    ) {
        let k = self.corners[slot];
        let (gx, gy) = k.point;
        for (x, y) in [(gx - 1, gy - 1), (gx, gy - 1), (gx - 1, gy), (gx, gy)] {
            if x < 0 || y < 0 || x >= spec.nx as i64 || y >= spec.ny as i64 {
                continue;
            }
            let m = y as usize * spec.nx + x as usize;
            let f = self.flags[m];
            if f & flag::LABELLED == 0 || f & (flag::FINAL | flag::SEED | flag::OCCLUDES) != 0 {
                continue;
            }
            let via = k.length + (spec.centre(m) - k.metres).norm();
            if self.improves(m, via, k.owner) && self.sees(k.at, cell_centre(m, spec.nx), false) {
                self.set(m, via, slot as u32);
                queue.push(m as u32, via);
            }
        }
        // The occluding cell's two faces through the corner, away from it.
        let Some(away) = self.convex_corner(gx, gy) else {
            return;
        };
        for direction in [(-away.x as i64, 0), (0, -away.y as i64)] {
            if let Some((x, y, far)) = self.face_end(spec, gx, gy, direction) {
                self.offer_corner(spec, positions, slot as u32, x, y, far, queue);
            }
        }
    }

    /// Along the straight wall face that leaves grid point `(x, y)` in `direction`: the
    /// convex corner at its far end and its direction away from the wall, or `None` where
    /// the face ends in a concave corner or at the grid's edge.
    fn face_end(
        &self,
        spec: &GridSpec,
        x: i64,
        y: i64,
        direction: (i64, i64),
    ) -> Option<(i64, i64, Vec2)> {
        let (mut x, mut y) = (x, y);
        loop {
            x += direction.0;
            y += direction.1;
            if x < 0 || y < 0 || x > spec.nx as i64 || y > spec.ny as i64 {
                return None;
            }
            if let Some(away) = self.convex_corner(x, y) {
                return Some((x, y, away));
            }
            // A straight stretch of the face: both cells on one side occlude, both on the
            // other are free. Sides: below and above a horizontal face, left and right of
            // a vertical one.
            let (one, other) = if direction.0 != 0 {
                ([(x - 1, y - 1), (x, y - 1)], [(x - 1, y), (x, y)])
            } else {
                ([(x - 1, y - 1), (x - 1, y)], [(x, y - 1), (x, y)])
            };
            let count = |cells: [(i64, i64); 2]| {
                cells.iter().filter(|&&(u, v)| self.occludes(u, v)).count()
            };
            let (a, b) = (count(one), count(other));
            let straight = (a == 2 && b == 0) || (a == 0 && b == 2);
            if !straight {
                return None;
            }
        }
    }

    /// Whether one of the four grid points of cell `(x, y)` is a convex corner that a path
    /// reached.
    #[inline]
    fn near_corner(&self, x: usize, y: usize) -> bool {
        let Some(spec) = &self.spec else { return false };
        if self.flags[y * spec.nx + x] & flag::CORNERED == 0 {
            return false;
        }
        let stride = spec.nx + 1;
        let k = y * stride + x;
        [k, k + 1, k + stride, k + stride + 1]
            .iter()
            .any(|&k| self.corner_slot.get(k).is_some_and(|&s| s != NONE))
    }

    /// The direction from grid point `(gx, gy)` into the free cell diagonally opposite its
    /// one occluding cell, when exactly one of the four cells around it occludes (a convex
    /// corner of the obstacles, where shortest paths bend).
    #[inline]
    fn convex_corner(&self, gx: i64, gy: i64) -> Option<Vec2> {
        if let Some(spec) = &self.spec {
            if gx >= 0 && gy >= 0 && gx <= spec.nx as i64 && gy <= spec.ny as i64 {
                return away_of(self.corner_kind[gy as usize * (spec.nx + 1) + gx as usize]);
            }
        }
        self.convex_corner_of(gx, gy)
    }

    /// [`GeodesicPartition::convex_corner`] from the cells around the point.
    fn convex_corner_of(&self, gx: i64, gy: i64) -> Option<Vec2> {
        let around = [
            (self.occludes(gx - 1, gy - 1), Vec2::new(1.0, 1.0)),
            (self.occludes(gx, gy - 1), Vec2::new(-1.0, 1.0)),
            (self.occludes(gx - 1, gy), Vec2::new(1.0, -1.0)),
            (self.occludes(gx, gy), Vec2::new(-1.0, -1.0)),
        ];
        let mut found = None;
        for (occludes, away) in around {
            if occludes {
                if found.is_some() {
                    return None;
                }
                found = Some(away);
            }
        }
        found
    }

    /// The convex corner table of the update's flags: per grid point its code in [`AWAY`].
    fn build_corner_kinds(&mut self, spec: &GridSpec) {
        let stride = spec.nx + 1;
        let mut kinds = std::mem::take(&mut self.corner_kind);
        kinds.clear();
        kinds.resize(stride * (spec.ny + 1), 0);
        // The occluding cells with one cell of padding around the grid (outside the grid
        // occludes); a grid point's 4-bit mask of the cells around it picks its code:
        // exactly one bit is a convex corner (`convex_corner_of`).
        let padded = spec.nx + 2;
        let mut occluding = vec![1u8; padded * (spec.ny + 2)];
        for (y, row) in self.flags.chunks(spec.nx).enumerate() {
            let out = &mut occluding[(y + 1) * padded + 1..][..spec.nx];
            for (o, &f) in out.iter_mut().zip(row) {
                *o = (f & flag::OCCLUDES != 0) as u8;
            }
        }
        kinds
            .par_chunks_mut(stride)
            .with_min_len(64)
            .enumerate()
            .for_each(|(gy, row)| {
                // Padded rows gy and gy + 1 are the grid rows below and above the line.
                let below = &occluding[gy * padded..][..padded];
                let above = &occluding[(gy + 1) * padded..][..padded];
                for (gx, k) in row.iter_mut().enumerate() {
                    let mask = below[gx] | below[gx + 1] << 1 | above[gx] << 2 | above[gx + 1] << 3;
                    *k = CORNER_CODE[mask as usize];
                }
            });
        self.corner_kind = kinds;
        let kinds = &self.corner_kind;
        self.flags
            .par_chunks_mut(spec.nx)
            .with_min_len(64)
            .enumerate()
            .for_each(|(y, row)| {
                let (below, above) = (&kinds[y * stride..], &kinds[(y + 1) * stride..]);
                for (x, f) in row.iter_mut().enumerate() {
                    if below[x] | below[x + 1] | above[x] | above[x + 1] != 0 {
                        *f |= flag::CORNERED;
                    }
                }
            });
    }

    /// The corner table's entry for grid point `(gx, gy)`, made when new.
    fn corner(&mut self, spec: &GridSpec, gx: i64, gy: i64, at: Vec2, metres: Vec2) -> u32 {
        let key = gy as usize * (spec.nx + 1) + gx as usize;
        if self.corner_slot[key] == NONE {
            self.corner_slot[key] = self.corners.len() as u32;
            self.corners.push(Corner {
                point: (gx, gy),
                at,
                metres,
                length: f64::INFINITY,
                parent: NONE,
                owner: NONE,
                first: NONE,
                settled: false,
            });
        }
        self.corner_slot[key]
    }

    /// Owners and first corners from the parent chains (a corner's parent is always
    /// shorter, so in order of length each parent is settled before its children).
    fn settle_owners(&mut self) {
        let mut order: Vec<u32> = (0..self.corners.len() as u32).collect();
        order.sort_by(|&a, &b| {
            self.corners[a as usize]
                .length
                .total_cmp(&self.corners[b as usize].length)
                .then(a.cmp(&b))
        });
        for &k in &order {
            let parent = self.corners[k as usize].parent;
            if parent == NONE {
                continue;
            }
            let (owner, first) = if parent & ROBOT != 0 {
                (parent & !ROBOT, k)
            } else {
                let p = &self.corners[parent as usize];
                (p.owner, p.first)
            };
            let c = &mut self.corners[k as usize];
            c.owner = owner;
            c.first = first;
        }
        let corners = &self.corners;
        self.labels
            .par_iter_mut()
            .with_min_len(1 << 14)
            .for_each(|l| match l.apex {
                NONE => {}
                a if a & ROBOT != 0 => l.owner = a & !ROBOT,
                a => l.owner = corners[a as usize].owner,
            });
    }

    /// Whether the point `q` (metres) is robot `i`'s: in a cell it owns, or in straight
    /// sight of it and nearer to it than to every other robot (then no path to `q` is
    /// shorter than its own, to the last bit the convex partition's test).
    fn owns_point(&self, i: usize, q: Vec2) -> bool {
        let (Some(spec), Some(inner)) = (&self.spec, &self.inner) else {
            return false;
        };
        let g = grid_units(spec, q);
        if !(g.x >= 0.0 && g.y >= 0.0 && g.x < spec.nx as f64 && g.y < spec.ny as f64) {
            return false;
        }
        let c = g.y as usize * spec.nx + g.x as usize;
        if self.flags.get(c).is_none_or(|f| f & flag::LABELLED == 0) || i >= self.at.len() {
            return false;
        }
        self.labels[c].owner == i as u32
            || (inner.index().nearest(q) == i && self.sees(self.at[i], g, true))
    }

    /// `sum phi(q) q / sum phi(q)` over robot `i`'s passable cells.
    fn weighted_centroid(&self, i: usize, density: &Density) -> Option<Vec2> {
        let spec = self.spec?;
        let unit = 1.0 / density.upper_bound().max(f64::MIN_POSITIVE);
        let (mut sum, mut weight) = (Vec2::zeros(), 0.0);
        for &c in self.own_cells(i) {
            if self.flags[c as usize] & flag::EXPANDS == 0 {
                continue;
            }
            let q = spec.centre(c as usize);
            let w = density.at_cell(q, c as usize) * unit;
            sum += w * q;
            weight += w;
        }
        (weight > 0.0).then(|| sum / weight)
    }

    /// The labelled cells robot `i` owns, increasing linear index.
    fn own_cells(&self, i: usize) -> &[u32] {
        match (self.start.get(i), self.start.get(i + 1)) {
            (Some(&a), Some(&b)) => &self.by_owner[a..b],
            _ => &[],
        }
    }

    /// The cut of a step of robot i taken from `from` (its position, or where a slide
    /// starts): the convex partition's cut (the region, and the bisectors of the robots
    /// that see robot i), and the cut at the cells it may not enter (known obstacles and
    /// unknown cells; its disc, with a robot radius, never overlaps one; with
    /// `stay_in_cell`, the cells of robots that do not see it). Where every robot sees it
    /// and no such cell is in reach, the cut is the convex partition's, bit for bit.
    /// Returns `t` and, where a cell cut it short, the unit normal of the wall it stopped at
    /// (pointing away from the wall).
    fn cut(&self, i: usize, from: Vec2, step: Vec2, limits: &MotionLimits) -> (f64, Option<Vec2>) {
        let (Some(inner), Some(spec)) = (&self.inner, &self.spec) else {
            return (0.0, None);
        };
        let index = inner.index();
        let positions = index.positions();
        let p = positions[i];
        let rho = limits.robot_radius;
        let mut seen: Vec<(usize, bool)> = Vec::new();
        let mut sees = |j: usize| -> bool {
            if let Some(&(_, s)) = seen.iter().find(|(k, _)| *k == j) {
                return s;
            }
            let s = self.robots_see(j, i);
            seen.push((j, s));
            s
        };
        let mut t: f64 = 1.0;
        let mut limit = |h: HalfPlane| {
            let s0 = h.signed_distance(from);
            let nd = h.normal.dot(&step);
            if s0 <= 0.0 {
                if nd > 0.0 {
                    t = t.min(-s0 / nd);
                }
            } else if nd > 0.0 {
                t = 0.0;
            }
        };
        for h in inner.region().half_planes() {
            limit(h.shrunk(rho));
        }
        if limits.stay_in_cell {
            let neighbours = &inner.cells()[i].neighbours;
            if rho > 0.0 || !neighbours.iter().all(|&j| sees(j)) {
                // Past a neighbour that does not see it, the robot may come nearer to a
                // robot that is no Voronoi neighbour: every robot whose bisector the step
                // can reach.
                // From where the step starts (a slide starts away from p).
                let reach = 2.0 * (rho + (from - p).norm() + step.norm());
                let mut near = Vec::new();
                index.for_each_within(p, reach, |j, q| {
                    if j != i && q != p {
                        near.push((j, q));
                    }
                });
                for (j, q) in near {
                    if sees(j) {
                        limit(HalfPlane::bisector(p, q).shrunk(rho));
                    }
                }
            } else {
                // Point robots stay in their cell, which only the neighbours' bisectors bound.
                for &j in neighbours {
                    if positions[j] != p {
                        limit(HalfPlane::bisector(p, positions[j]).shrunk(rho));
                    }
                }
            }
        } else {
            // Out of their cells, robots still keep off each other: the bisector, shrunk by
            // the gap, of every robot the step can reach bounds it (as in the convex cut).
            let gap = super::robot_gap(inner.region(), limits);
            let reach = 2.0 * (gap + (from - p).norm() + step.norm());
            index.for_each_within(p, reach, |j, q| {
                if j != i && q != p {
                    limit(HalfPlane::bisector(p, q).shrunk(gap));
                }
            });
        }
        let t = t.clamp(0.0, 1.0);
        let s = step / spec.resolution;
        let (cells, normal) = self.cell_cut(i, grid_units(spec, from), s, limits, &mut sees);
        if cells < t {
            (cells, normal)
        } else {
            (t, None)
        }
    }

    /// Whether robot `j` sees robot `i` (the segment between them is clear).
    fn robots_see(&self, j: usize, i: usize) -> bool {
        self.sees(self.at[j], self.at[i], true)
    }

    /// The cut at the cells robot `i` may not enter along `step` (grid units `s` from `p`):
    /// obstacles, unknown cells, and (with `stay_in_cell`) cells of robots that do not see
    /// it. `sees(j)` answers whether robot j sees robot i.
    fn cell_cut(
        &self,
        i: usize,
        p: Vec2,
        s: Vec2,
        limits: &MotionLimits,
        sees: &mut impl FnMut(usize) -> bool,
    ) -> (f64, Option<Vec2>) {
        let Some(spec) = &self.spec else {
            return (0.0, None);
        };
        let (nx, ny) = (spec.nx as i64, spec.ny as i64);
        let mut forbidden = |x: i64, y: i64| -> bool {
            if x < 0 || y < 0 || x >= nx || y >= ny {
                // The region's half-planes keep the robot in the grid, exactly as in the
                // convex partition (unless the region had to be larger than the grid).
                return self.padded;
            }
            let c = y as usize * spec.nx + x as usize;
            let f = self.flags[c];
            if f & flag::FORBIDDEN != 0 {
                return true;
            }
            if limits.stay_in_cell && f & flag::LABELLED != 0 {
                let o = self.labels[c].owner;
                return o == NONE || (o as usize != i && !sees(o as usize));
            }
            false
        };
        if s.x == 0.0 && s.y == 0.0 {
            return (1.0, None); // no move enters anything
        }
        let rho = limits.robot_radius / spec.resolution;
        if rho > 0.0 {
            return disc_cut(p, s, rho, &mut forbidden);
        }
        let mut t = 1.0;
        let mut normal = None;
        let mut previous: Option<(i64, i64)> = None;
        walk_segment(p, p + s, |piece| {
            let single = piece.a == piece.b;
            let blocked = if single {
                forbidden(piece.a.0, piece.a.1)
            } else {
                forbidden(piece.a.0, piece.a.1) && forbidden(piece.b.0, piece.b.1)
            };
            if !blocked {
                if single {
                    previous = Some(piece.a);
                }
                return true;
            }
            // Stop short of the line crossed, by the margin along the axis it is crossed in
            // (both axes at a corner), so that rounding never puts the robot over it.
            let along = if s.x == 0.0 {
                s.y.abs()
            } else if s.y == 0.0 {
                s.x.abs()
            } else {
                match previous {
                    Some(prev) if single => match (prev.0 != piece.a.0, prev.1 != piece.a.1) {
                        (true, false) => s.x.abs(),
                        (false, true) => s.y.abs(),
                        _ => s.x.abs().min(s.y.abs()),
                    },
                    _ => s.x.abs().min(s.y.abs()),
                }
            };
            t = match previous {
                None => 0.0, // its own cell: it may not move that way
                Some(_) => (piece.t - MOTION_MARGIN / along).max(0.0),
            };
            // The wall's normal where a single line was crossed (at a corner, none).
            normal = match previous {
                Some(prev) if single => match (prev.0 != piece.a.0, prev.1 != piece.a.1) {
                    (true, false) => Some(Vec2::new(-s.x.signum(), 0.0)),
                    (false, true) => Some(Vec2::new(0.0, -s.y.signum())),
                    _ => None,
                },
                _ => None,
            };
            false
        });
        (t, normal)
    }
}

/// Cell `(x, y)`'s entry of an `nx` x `ny` clearance map, 0 off the grid (a negative
/// coordinate wraps to beyond it: one unsigned compare per axis).
#[inline]
fn clearance_in(map: &[u8], nx: usize, ny: usize, x: i64, y: i64) -> u8 {
    if (x as u64) < nx as u64 && (y as u64) < ny as u64 {
        map[y as usize * nx + x as usize]
    } else {
        0
    }
}

/// The last two occluding cells that hid a cell from one robot in the straight-sight pass.
#[derive(Default)]
struct ShadowCache {
    robot: u32,
    blockers: [Option<(i64, i64)>; 2],
}

impl ShadowCache {
    /// Whether the segment `from`-`to` (grid units) of robot `robot` passes through the
    /// inside of a remembered occluding cell, strictly between its ends: then the exact
    /// traversal meets that cell or an earlier one, and the segment is blocked. Only the
    /// cell shrunk by `1e-9` counts, so no touching case and no rounding of the
    /// traversal's restart points decides here.
    #[inline]
    fn hides(&self, robot: u32, from: Vec2, to: Vec2) -> bool {
        self.robot == robot
            && self
                .blockers
                .iter()
                .flatten()
                .any(|&b| crosses_inside(from, to, b))
    }

    #[inline]
    fn remember(&mut self, robot: u32, blocker: (i64, i64)) {
        if self.robot != robot {
            *self = ShadowCache {
                robot,
                blockers: [None; 2],
            };
        }
        if self.blockers[0] != Some(blocker) {
            self.blockers = [Some(blocker), self.blockers[0]];
        }
    }
}

/// Whether the segment `from`-`to` (grid units) meets the inside of cell `(bx, by)`
/// shrunk by `1e-9` on every side, with both ends outside it (a slab test).
#[inline]
fn crosses_inside(from: Vec2, to: Vec2, (bx, by): (i64, i64)) -> bool {
    const IN: f64 = 1e-9;
    let d = to - from;
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, dp, lo) in [(from.x, d.x, bx as f64), (from.y, d.y, by as f64)] {
        let (lo, hi) = (lo + IN, lo + 1.0 - IN);
        if dp == 0.0 {
            if !(p > lo && p < hi) {
                return false;
            }
            continue;
        }
        let (a, b) = ((lo - p) / dp, (hi - p) / dp);
        let (a, b) = if a < b { (a, b) } else { (b, a) };
        t0 = t0.max(a);
        t1 = t1.min(b);
    }
    t0 < t1 && t0 > 0.0 && t1 < 1.0
}

/// Per cell of an `nx` x `ny` grid with `flags`: the Chebyshev distance in cells to the
/// nearest occluding cell or to the grid's edge (a cell on the edge has 1), saturated at
/// 255. Two passes of the 8-neighbour distance transform.
fn chebyshev_clearance(flags: &[u8], nx: usize, ny: usize) -> Vec<u8> {
    let mut d: Vec<u8> = flags
        .iter()
        .map(|&f| if f & flag::OCCLUDES != 0 { 0 } else { 255 })
        .collect();
    let at = |x: usize, y: usize| y * nx + x;
    for y in 0..ny {
        for x in 0..nx {
            let c = at(x, y);
            if d[c] == 0 {
                continue;
            }
            let mut best: u8 = 1; // outside the grid: distance 1 from an edge cell
            if x > 0 && y > 0 && x + 1 < nx {
                best = d[at(x - 1, y)]
                    .min(d[at(x - 1, y - 1)])
                    .min(d[at(x, y - 1)])
                    .min(d[at(x + 1, y - 1)])
                    .saturating_add(1);
            }
            d[c] = d[c].min(best);
        }
    }
    for y in (0..ny).rev() {
        for x in (0..nx).rev() {
            let c = at(x, y);
            if d[c] == 0 {
                continue;
            }
            let mut best: u8 = 1;
            if x + 1 < nx && y + 1 < ny && x > 0 {
                best = d[at(x + 1, y)]
                    .min(d[at(x + 1, y + 1)])
                    .min(d[at(x, y + 1)])
                    .min(d[at(x - 1, y + 1)])
                    .saturating_add(1);
            }
            d[c] = d[c].min(best);
        }
    }
    d
}

/// The centre of cell `c` of a grid of `nx` columns, grid units.
#[inline]
fn cell_centre(c: usize, nx: usize) -> Vec2 {
    Vec2::new((c % nx) as f64 + 0.5, (c / nx) as f64 + 0.5)
}

/// The codes of the convex corner table: none, then the direction away from the one
/// occluding cell (into the free cell diagonally opposite).
const AWAY: [(f64, f64); 5] = [
    (0.0, 0.0),
    (1.0, 1.0),
    (-1.0, 1.0),
    (1.0, -1.0),
    (-1.0, -1.0),
];

/// The [`AWAY`] code of a grid point from the mask of the occluding cells around it (bit
/// 0 the cell below left, 1 below right, 2 above left, 3 above right): a convex corner
/// where exactly one occludes, away from it.
const CORNER_CODE: [u8; 16] = [0, 1, 2, 0, 3, 0, 0, 0, 4, 0, 0, 0, 0, 0, 0, 0];

/// The direction of a code of [`AWAY`], `None` for 0.
#[inline]
fn away_of(code: u8) -> Option<Vec2> {
    match AWAY.get(code as usize) {
        Some(&(x, y)) if code != 0 => Some(Vec2::new(x, y)),
        _ => None,
    }
}

/// The 8-neighbourhood.
const EIGHT: [(i64, i64); 8] = [
    (-1, -1),
    (0, -1),
    (1, -1),
    (-1, 0),
    (1, 0),
    (-1, 1),
    (0, 1),
    (1, 1),
];

/// The largest `t` in [0, 1] such that the disc of radius `rho` (grid units) centred at
/// `p + t s` overlaps no cell for which `forbidden` holds, stopping `MOTION_MARGIN` short of
/// touching. A disc that already overlaps a forbidden cell may move only so that its
/// distance to that cell does not shrink.
fn disc_cut(
    p: Vec2,
    s: Vec2,
    rho: f64,
    forbidden: &mut impl FnMut(i64, i64) -> bool,
) -> (f64, Option<Vec2>) {
    let lo = p.inf(&(p + s)) - Vec2::new(rho, rho);
    let hi = p.sup(&(p + s)) + Vec2::new(rho, rho);
    let (x0, x1) = (lo.x.floor() as i64, hi.x.floor() as i64);
    let (y0, y1) = (lo.y.floor() as i64, hi.y.floor() as i64);
    let length = s.norm();
    let mut t: f64 = 1.0;
    let mut normal = None;
    if !(x1 - x0 < 1 << 20 && y1 - y0 < 1 << 20) {
        return (0.0, None); // a step of a million cells: not a robot's
    }
    for y in y0..=y1 {
        for x in x0..=x1 {
            if !forbidden(x, y) {
                continue;
            }
            let (a, b) = (
                Vec2::new(x as f64, y as f64),
                Vec2::new(x as f64 + 1.0, y as f64 + 1.0),
            );
            let d0 = box_distance(p, a, b);
            if d0 < rho {
                // Already overlapping (a robot that started too close): only moves that go
                // away (the signed distance to a box along a line is convex, so one that
                // grows at first keeps growing).
                // Strictly away: along the shared edge of two such cells the distance to
                // each stays the same while the disc stays in both.
                let probe = box_distance(p + s * (1e-6 / length.max(1e-300)).min(1.0), a, b);
                if probe.partial_cmp(&d0) != Some(std::cmp::Ordering::Greater) {
                    t = 0.0;
                    normal = None;
                }
                continue;
            }
            if let Some(hit) = first_contact(p, s, rho, a, b) {
                let stop = (hit - MOTION_MARGIN / length.max(1e-300)).max(0.0);
                if stop < t {
                    t = stop;
                    // From the cell's nearest point to the disc's centre at contact.
                    let c = p + s * hit;
                    let n = c - Vec2::new(c.x.clamp(a.x, b.x), c.y.clamp(a.y, b.y));
                    normal = (n.norm() > 0.0).then(|| n / n.norm());
                }
            }
        }
    }
    (t, normal)
}

/// Signed distance from `q` to the box `[a, b]`: the distance outside, minus the distance to
/// its boundary inside.
#[inline]
fn box_distance(q: Vec2, a: Vec2, b: Vec2) -> f64 {
    let dx = (a.x - q.x).max(q.x - b.x);
    let dy = (a.y - q.y).max(q.y - b.y);
    if dx <= 0.0 && dy <= 0.0 {
        dx.max(dy)
    } else {
        let (dx, dy) = (dx.max(0.0), dy.max(0.0));
        (dx * dx + dy * dy).sqrt()
    }
}

/// The first `t` in [0, 1] at which the disc of radius `rho` at `p + t s` touches the box
/// `[a, b]` (the disc is clear of it at `t = 0`): the ray against the box's four faces
/// pushed out by `rho` and its four corner circles.
fn first_contact(p: Vec2, s: Vec2, rho: f64, a: Vec2, b: Vec2) -> Option<f64> {
    let mut best = f64::INFINITY;
    // Faces: x = a.x - rho (y in [a.y, b.y]), x = b.x + rho, y = a.y - rho, y = b.y + rho.
    for (fixed, value, lo, hi) in [
        (0, a.x - rho, a.y, b.y),
        (0, b.x + rho, a.y, b.y),
        (1, a.y - rho, a.x, b.x),
        (1, b.y + rho, a.x, b.x),
    ] {
        let (pc, sc, po, so) = if fixed == 0 {
            (p.x, s.x, p.y, s.y)
        } else {
            (p.y, s.y, p.x, s.x)
        };
        if sc == 0.0 {
            continue;
        }
        let t = (value - pc) / sc;
        let o = po + t * so;
        if (0.0..=1.0).contains(&t) && lo <= o && o <= hi {
            best = best.min(t);
        }
    }
    for c in [a, Vec2::new(b.x, a.y), Vec2::new(a.x, b.y), b] {
        // |p + t s - c|² = rho²: the smaller root.
        let w = p - c;
        let (qa, qb, qc) = (s.dot(&s), 2.0 * w.dot(&s), w.dot(&w) - rho * rho);
        if qa == 0.0 {
            continue;
        }
        let disc = qb * qb - 4.0 * qa * qc;
        if disc < 0.0 {
            continue;
        }
        let t = (-qb - disc.sqrt()) / (2.0 * qa);
        if (0.0..=1.0).contains(&t) {
            best = best.min(t);
        }
    }
    best.is_finite().then_some(best)
}

impl Partition for GeodesicPartition {
    fn update(&mut self, belief: &GridMap, positions: &[Vec2]) {
        let mut order: Vec<u32> = (0..positions.len() as u32).collect();
        order.sort_by(|&a, &b| {
            let (p, q) = (positions[a as usize], positions[b as usize]);
            p.x.total_cmp(&q.x).then(p.y.total_cmp(&q.y))
        });
        self.rank.clear();
        self.rank.resize(positions.len(), 0);
        for (r, &i) in order.iter().enumerate() {
            self.rank[i as usize] = r as u32;
        }
        self.prepare(belief.spec());
        self.label(belief, positions, Settle::Sweep);
    }

    fn positions(&self) -> &[Vec2] {
        match &self.inner {
            Some(inner) => inner.positions(),
            None => &[],
        }
    }

    /// The owner of each cell's shortest path; a cell no path reaches (an obstacle, or with
    /// `known_only` an unknown cell that is not a frontier cell) goes to its
    /// Euclidean-nearest robot.
    fn assign(&self, spec: &GridSpec, cells: &[u32], _hints: Option<&[FrontierCache]>) -> Vec<u32> {
        let Some(inner) = &self.inner else {
            return vec![0; cells.len()];
        };
        let same = self.spec.as_ref() == Some(spec);
        cells
            .iter()
            .map(|&c| match self.labels.get(c as usize).map(|l| l.owner) {
                Some(o) if same && o != NONE => o,
                _ => inner.index().nearest(spec.centre(c as usize)) as u32,
            })
            .collect()
    }

    /// The density-weighted centroid of the robot's own passable cells (the convex
    /// partition's, bit for bit, where the cell is a Voronoi cell); where that point is not
    /// the robot's (`owns_point`), the centre of its own passable cell nearest to it; the
    /// robot's position where it owns none.
    fn centroid(&self, i: usize, belief: &GridMap, density: &Density) -> Vec2 {
        let Some(inner) = &self.inner else {
            return Vec2::zeros();
        };
        let p = inner.positions()[i];
        let c = if self.is_voronoi_cell(i) {
            Some(inner.centroid(i, belief, density))
        } else {
            self.weighted_centroid(i, density)
        };
        let Some(c) = c else { return p };
        if self.owns_point(i, c) {
            return c;
        }
        let Some(spec) = &self.spec else { return p };
        let mut best = (f64::INFINITY, p);
        for &cell in self.own_cells(i) {
            if self.flags[cell as usize] & flag::EXPANDS == 0 {
                continue;
            }
            let q = spec.centre(cell as usize);
            let d = distance_sq(q, c);
            if d < best.0 {
                best = (d, q);
            }
        }
        best.1
    }

    /// The convex partition's cut (the region, and the bisectors of the robots that see
    /// robot i), and the cut at the cells it may not enter: known obstacles and unknown
    /// cells (its disc, with a robot radius, never overlaps one) and, with `stay_in_cell`,
    /// the cells of robots that do not see it. Where every robot sees it and no such cell
    /// is in reach, the cut is the convex partition's, bit for bit.
    fn step_fraction(&self, i: usize, step: Vec2, limits: &MotionLimits) -> f64 {
        match self
            .inner
            .as_ref()
            .and_then(|inner| inner.positions().get(i))
        {
            Some(&p) => self.cut(i, p, step, limits).0,
            None => 0.0,
        }
    }

    /// [`Partition::step_fraction`]'s move, and where a wall or unknown cell (not a
    /// bisector or the region) cut it short, the rest of the step slid along that wall:
    /// its part across the wall dropped, cut again from where the robot stopped. A heading
    /// that points slightly into a wall so still moves the robot along it.
    fn step(&self, i: usize, step: Vec2, limits: &MotionLimits) -> Vec2 {
        let Some(&p) = self
            .inner
            .as_ref()
            .and_then(|inner| inner.positions().get(i))
        else {
            return Vec2::zeros();
        };
        let (t, contact) = self.cut(i, p, step, limits);
        let moved = t * step;
        let Some(normal) = contact else {
            return moved;
        };
        let rest = step * (1.0 - t);
        let into = rest.dot(&normal);
        if into.is_nan() || into >= 0.0 {
            return moved;
        }
        let slide = rest - normal * into;
        if slide.norm() <= 1e-9 * step.norm() {
            return moved;
        }
        let (t2, _) = self.cut(i, p + moved, slide, limits);
        moved + t2 * slide
    }

    fn is_euclidean(&self) -> bool {
        false
    }

    /// `p + L (w - p) / |w - p|` for a cell robot `i` reaches around a corner (L the path
    /// length, w the first waypoint); `q` itself where the straight line is the path or the
    /// cell is not the robot's; NaN for a cell that no path reaches.
    fn apparent_point(&self, i: usize, q: Vec2) -> Vec2 {
        let (Some(spec), Some(inner)) = (&self.spec, &self.inner) else {
            return q;
        };
        let (ix, iy) = spec.clamped_cell_of(q);
        let c = iy * spec.nx + ix;
        let (Some(&apex), Some(&owner), Some(&p)) = (
            self.labels.get(c).map(|l| &l.apex),
            self.labels.get(c).map(|l| &l.owner),
            inner.positions().get(i),
        ) else {
            return q;
        };
        if apex == NONE && self.flags.get(c).is_some_and(|f| f & flag::LABELLED != 0) {
            // A cell of the map no path reaches (behind a diagonal wall, or closed in):
            // nothing can see it, so it is no frontier worth driving at.
            return Vec2::new(f64::NAN, f64::NAN);
        }
        if owner != i as u32 || apex == NONE || apex & ROBOT != 0 {
            return q;
        }
        let w = self.corners[self.corners[apex as usize].first as usize].metres;
        let d = w - p;
        let length = d.norm();
        if length > 0.0 {
            p + d * (self.labels[c].dist / length)
        } else {
            q
        }
    }

    fn paths(&self, _spec: &GridSpec, cells: &[u32], owners: &[u32]) -> Vec<Option<(f64, Vec2)>> {
        cells
            .iter()
            .zip(owners)
            .map(|(&c, &o)| {
                let c = c as usize;
                if self.owner_of(c) != Some(o as usize) {
                    return None;
                }
                Some((self.path_length(c)?, self.first_waypoint(c)?))
            })
            .collect()
    }

    /// The first vertex of robot `i`'s path to `target`: the target itself when the
    /// straight line to it is clear; where the target lies in a cell the robot owns, the
    /// first vertex of its path to that cell (the cell's centre if the centre is in sight
    /// and the target is not); else the target (the motion cut stops the robot at the
    /// first cell it may not enter).
    fn waypoint(&self, i: usize, target: Vec2) -> Vec2 {
        let (Some(spec), Some(&from)) = (&self.spec, self.at.get(i)) else {
            return target;
        };
        let g = grid_units(spec, target);
        if self.sees(from, g, true) {
            return target;
        }
        let (ex, ey) = end_cell(from, g);
        if ex < 0 || ey < 0 || ex >= spec.nx as i64 || ey >= spec.ny as i64 {
            return target;
        }
        let c = ey as usize * spec.nx + ex as usize;
        if self.labels.get(c).map(|l| l.owner) != Some(i as u32) {
            return target;
        }
        self.first_waypoint(c).unwrap_or(target)
    }
}

/// A bucket queue on path length (Dial's): one bucket per `width` of length, indexed by the
/// absolute bucket number, grown on demand (keys past `MAX_BUCKETS` wait in the last
/// bucket, which changes the order only). Entries come out in order of bucket, last in
/// first out within one; a key below the current bucket moves the scan back to it. The
/// search corrects labels, so the order sets only the work, not the result; an exact order
/// of buckets keeps the corrections few (each node is expanded about once).
#[derive(Clone, Debug, Default)]
struct Buckets {
    width: f64,
    buckets: Vec<Vec<(u32, f64)>>,
    /// No bucket below this one holds an entry.
    current: usize,
    len: usize,
}

/// The most buckets of the queue (a path of 4 million half cells).
const MAX_BUCKETS: usize = 1 << 23;

impl Buckets {
    /// Empties the queue for buckets of `width` (the buckets' memory is kept).
    fn reset(&mut self, width: f64) {
        for b in &mut self.buckets {
            b.clear();
        }
        self.width = width;
        self.current = 0;
        self.len = 0;
    }

    fn push(&mut self, cell: u32, length: f64) {
        let key = (length / self.width).floor();
        let key = if key.is_finite() && key > 0.0 {
            key.min((MAX_BUCKETS - 1) as f64) as usize
        } else {
            0
        };
        if key >= self.buckets.len() {
            let grown = (key + 1).max(2 * self.buckets.len()).min(MAX_BUCKETS);
            self.buckets.resize_with(grown, Vec::new);
        }
        if self.len == 0 || key < self.current {
            self.current = key;
        }
        self.buckets[key].push((cell, length));
        self.len += 1;
    }

    fn pop(&mut self) -> Option<(u32, f64)> {
        if self.len == 0 {
            return None;
        }
        loop {
            if let Some(entry) = self.buckets[self.current].pop() {
                self.len -= 1;
                return Some(entry);
            }
            self.current += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::random::SplitMix64;

    /// A `nx` x `ny` belief of free cells with obstacle cells scattered at `density` and a
    /// few walls (runs along rows and columns), so that segments meet single cells, corners
    /// between diagonal cells and long faces.
    fn cluttered(nx: usize, ny: usize, density: f64, rng: &mut SplitMix64) -> GridMap {
        let spec = GridSpec::new(Vec2::new(-1.5, 2.0), 0.25, nx, ny).unwrap();
        let mut s = vec![state::FREE; spec.len()];
        for c in s.iter_mut() {
            if rng.next_f64() < density {
                *c = state::OBSTACLE;
            }
        }
        for _ in 0..4 {
            let (x, y) = (
                (rng.next_f64() * nx as f64) as usize,
                (rng.next_f64() * ny as f64) as usize,
            );
            let horizontal = rng.next_f64() < 0.5;
            for k in 0..12 {
                let (x, y) = if horizontal { (x + k, y) } else { (x, y + k) };
                if x < nx && y < ny {
                    s[y * nx + x] = state::OBSTACLE;
                }
            }
        }
        // Some unknown cells too (they do not occlude with freespace paths).
        for c in s.iter_mut() {
            if *c == state::FREE && rng.next_f64() < 0.1 {
                *c = state::UNKNOWN;
            }
        }
        GridMap::from_states(spec, s).unwrap()
    }

    /// A point of the grid (grid units): a cell centre, a grid point, a point on a grid
    /// line, or anywhere, so that walks pass exactly through corners and along lines.
    fn point(nx: usize, ny: usize, rng: &mut SplitMix64) -> Vec2 {
        let (x, y) = (rng.next_f64() * nx as f64, rng.next_f64() * ny as f64);
        match (rng.next_f64() * 5.0) as u32 {
            0 => Vec2::new(x.floor() + 0.5, y.floor() + 0.5),
            1 => Vec2::new(x.floor(), y.floor()),
            2 => Vec2::new(x.floor(), y),
            3 => Vec2::new(x, y.floor() + 0.5),
            _ => Vec2::new(x, y),
        }
    }

    /// The inlined stretch gives what the traversal with the test as its visitor gives, on
    /// every kind of segment: through corners, along lines, from and to centres.
    #[test]
    fn stretch_is_the_walk_with_the_test() {
        let mut rng = SplitMix64::new(19);
        let (mut blocked, mut resumed, mut clear) = (0usize, 0usize, 0usize);
        for trial in 0..40 {
            let (nx, ny) = (20 + trial % 17, 15 + (trial * 7) % 23);
            let belief = cluttered(nx, ny, 0.02 + 0.01 * (trial % 9) as f64, &mut rng);
            let mut g = GeodesicPartition::new(GeodesicOptions::default());
            let robots = [belief.spec().centre_of(1, 1)];
            g.update(&belief, &robots);
            assert!(g.occluders > 0);
            for _ in 0..2000 {
                let (a, to) = (point(nx, ny, &mut rng), point(nx, ny, &mut rng));
                let last = if rng.next_f64() < 0.8 {
                    end_cell(a, to)
                } else {
                    (
                        (rng.next_f64() * nx as f64) as i64,
                        (rng.next_f64() * ny as f64) as i64,
                    )
                };
                for (check_last, jumps) in
                    [(false, true), (true, true), (false, false), (true, false)]
                {
                    let fast = g.stretch(a, to, last, check_last, jumps);
                    let walked = g.stretch_by_walk(a, to, last, check_last, jumps);
                    assert_eq!(fast, walked, "trial {trial}: {a} -> {to}, last {last:?}");
                    match fast {
                        Stretch::Blocked(_) => blocked += 1,
                        Stretch::Resume(_) => resumed += 1,
                        Stretch::Clear => clear += 1,
                    }
                }
            }
        }
        // Every ending is exercised.
        assert!(
            blocked > 10_000 && resumed > 1_000 && clear > 10_000,
            "{blocked} {resumed} {clear}"
        );
    }

    /// The convex-corner table built row by row from bit masks gives, at every grid point,
    /// the direction `convex_corner_of` finds from the four cells around it.
    #[test]
    fn corner_table_is_convex_corner_of() {
        let mut rng = SplitMix64::new(23);
        let mut corners = 0usize;
        for trial in 0..20 {
            let (nx, ny) = (9 + trial % 13, 7 + (trial * 5) % 17);
            let belief = cluttered(nx, ny, 0.05 + 0.02 * (trial % 7) as f64, &mut rng);
            let mut g = GeodesicPartition::new(GeodesicOptions::default());
            g.update(&belief, &[belief.spec().centre_of(0, 0)]);
            for gy in 0..=ny as i64 {
                for gx in 0..=nx as i64 {
                    let table = away_of(g.corner_kind[gy as usize * (nx + 1) + gx as usize]);
                    assert_eq!(
                        table,
                        g.convex_corner_of(gx, gy),
                        "trial {trial}: ({gx}, {gy})"
                    );
                    corners += table.is_some() as usize;
                }
            }
        }
        assert!(corners > 500, "{corners}");
    }

    /// A remembered blocker hides a segment only where the exact test blocks it too:
    /// segments through its inside (other than the end cell, which the test leaves out),
    /// never ones that touch it at a corner or along an edge or that start or end in it.
    #[test]
    fn a_remembered_blocker_hides_only_what_the_walk_blocks() {
        let mut rng = SplitMix64::new(29);
        let (mut hidden, mut tried) = (0usize, 0usize);
        for trial in 0..30 {
            let (nx, ny) = (16 + trial % 11, 12 + (trial * 3) % 13);
            let belief = cluttered(nx, ny, 0.04 + 0.01 * (trial % 5) as f64, &mut rng);
            let mut g = GeodesicPartition::new(GeodesicOptions::default());
            g.update(&belief, &[belief.spec().centre_of(0, 0)]);
            let occluding: Vec<(i64, i64)> = (0..belief.spec().len())
                .filter(|&c| g.flags[c] & flag::OCCLUDES != 0)
                .map(|c| ((c % nx) as i64, (c / nx) as i64))
                .collect();
            for _ in 0..3000 {
                let (a, to) = (point(nx, ny, &mut rng), point(nx, ny, &mut rng));
                let b = occluding[(rng.next_f64() * occluding.len() as f64) as usize];
                if b == end_cell(a, to) {
                    continue; // the end cell is left out (the pass's ends are centres)
                }
                tried += 1;
                if crosses_inside(a, to, b) {
                    hidden += 1;
                    assert!(
                        g.first_blocker(a, to, false).is_some(),
                        "trial {trial}: {a} -> {to} through {b:?}"
                    );
                }
            }
            // Touching only: along an edge, through a corner, ending inside.
            for &(bx, by) in occluding.iter().take(20) {
                let (x, y) = (bx as f64, by as f64);
                for (a, to) in [
                    (Vec2::new(x - 2.0, y), Vec2::new(x + 3.0, y)),
                    (Vec2::new(x - 1.0, y + 1.0), Vec2::new(x + 1.0, y - 1.0)),
                    (Vec2::new(x - 2.0, y + 0.5), Vec2::new(x + 0.5, y + 0.5)),
                    (Vec2::new(x + 0.5, y + 0.5), Vec2::new(x + 4.0, y + 0.5)),
                ] {
                    assert!(
                        !crosses_inside(a, to, (bx, by)),
                        "{a} -> {to} at {bx}, {by}"
                    );
                }
            }
        }
        assert!(hidden > 1_000 && tried > 40_000, "{hidden} of {tried}");
    }

    /// A blocked straight line the search (one robot's labelling) remembers for a cell is
    /// the walk's own answer for that apex and centre (so a second neighbour relaxing the
    /// cell with the same apex gets the same blocker without walking), in both path spaces.
    #[test]
    fn a_remembered_blocked_line_is_the_walks_answer() {
        let mut rng = SplitMix64::new(37);
        let mut remembered = 0usize;
        for trial in 0..24 {
            let (nx, ny) = (20 + trial % 13, 16 + (trial * 5) % 17);
            let belief = cluttered(nx, ny, 0.05 + 0.01 * (trial % 4) as f64, &mut rng);
            let options = GeodesicOptions {
                known_only: trial % 2 == 1,
                ..GeodesicOptions::default()
            };
            let robots: Vec<Vec2> = (0..3)
                .map(|_| belief.spec().origin + point(nx, ny, &mut rng) * belief.spec().resolution)
                .collect();
            let mut g = GeodesicPartition::new(options);
            for &robot in &robots {
                g.label_from(&belief, robot);
                for c in 0..nx * ny {
                    if g.flags[c] & flag::BLOCKED == 0 {
                        continue;
                    }
                    let k = g.blocked[c];
                    remembered += 1;
                    let (a, _, _) = g.apex_geometry(k.apex, &[robot]);
                    let walk = g.first_blocker(a, cell_centre(c, nx), false);
                    assert_eq!(
                        walk,
                        Some((k.at.0 as i64, k.at.1 as i64)),
                        "trial {trial}: cell {c} from apex {}",
                        k.apex
                    );
                }
            }
        }
        assert!(remembered > 500, "{remembered}");
    }

    /// The horizon's certain answers are the exact test's: a seen centre has no blocker,
    /// a hidden one has one (the end cell left out, as in the straight-sight pass), from
    /// points anywhere (centres, grid points, grid lines, next to walls), in both path
    /// spaces (with `known_only` the unknown and frontier cells occlude, the end cell
    /// among them). And it decides most centres.
    #[test]
    fn the_horizon_agrees_with_the_walk() {
        let mut rng = SplitMix64::new(31);
        let (mut seen, mut hidden, mut unsure) = (0usize, 0usize, 0usize);
        for trial in 0..40 {
            let (nx, ny) = (24 + trial % 19, 18 + (trial * 7) % 29);
            let belief = cluttered(nx, ny, 0.01 + 0.01 * (trial % 6) as f64, &mut rng);
            let options = GeodesicOptions {
                known_only: trial % 3 == 2,
                ..GeodesicOptions::default()
            };
            let mut g = GeodesicPartition::new(options);
            g.update(&belief, &[belief.spec().centre_of(0, 0)]);
            for _ in 0..6 {
                let p = point(nx, ny, &mut rng);
                let mut h = Horizon::default();
                h.reset(p, ((nx * nx + ny * ny) as f64).sqrt());
                h.add_box((nx, ny), (0, 0, nx, ny), |c| {
                    g.flags[c] & flag::OCCLUDES != 0
                });
                for c in 0..nx * ny {
                    let to = cell_centre(c, nx);
                    let walk = g.first_blocker(p, to, false);
                    match h.sight(to) {
                        Sight::Seen => {
                            seen += 1;
                            assert_eq!(walk, None, "trial {trial}: {p} -> {to} seen");
                        }
                        Sight::Hidden => {
                            hidden += 1;
                            assert!(walk.is_some(), "trial {trial}: {p} -> {to} hidden");
                        }
                        Sight::Unsure => unsure += 1,
                    }
                }
            }
        }
        let all = seen + hidden + unsure;
        assert!(
            seen > all / 6 && hidden > all / 3,
            "{seen} {hidden} {unsure}"
        );
        assert!(unsure < all / 2, "{seen} {hidden} {unsure}");
    }
}
