//! Voronoi partition of the region among the robots, and nearest-robot ownership
//! (`docs/algorithm.md` section 4).
//!
//! Both rest on [`RobotIndex`], a uniform bucket grid over the robot positions sized to about
//! one robot per bucket and searched in growing square rings around the query:
//!
//! - [`RobotIndex::nearest`] is exactly the brute-force owner (smallest `dx*dx + dy*dy`,
//!   ties to the smaller position): rings are searched until the distance from the query to the
//!   unsearched buckets exceeds the best distance found, and candidates compare by
//!   `(d2, index)` lexicographically.
//! - [`voronoi_cells`] clips each cell, starting from the region, by the bisectors of the
//!   other robots nearest first (order `(d2, index)`), and stops once the cell's farthest
//!   vertex from its robot is closer than half the distance to every remaining robot (a
//!   robot at distance `D` cuts only points farther than `D/2`). The search starts with the
//!   5 x 5 block of buckets around the robot, then goes on ring by ring. Every cell is
//!   computed independently with a fixed clipping order, so the result does not depend on
//!   the number of threads (rayon is used from [`PARALLEL_MIN_ROBOTS`] robots on).
//!
//! The geometry (half-planes, clipping) lives in [`crate::geometry`].

use rayon::prelude::*;

use crate::geometry::{
    distance_sq, ConvexPolygon, ConvexRegion, EdgeTag, HalfPlane, LabelledClipper, LabelledPolygon,
    Vec2,
};

/// From this many robots on, [`voronoi_cells`] runs in parallel (rayon) over robots.
pub const PARALLEL_MIN_ROBOTS: usize = 64;

/// The Voronoi cell of one robot within the region.
#[derive(Clone, Debug, Default)]
pub struct Cell {
    /// The cell, CCW, metres (empty only for a robot outside the region).
    pub polygon: ConvexPolygon,
    /// The robots whose bisector contributes an edge (of positive length) to this cell,
    /// and the robots at exactly this robot's position (they have no bisector), ascending.
    pub neighbours: Vec<usize>,
}

/// Voronoi partition of `region` for `positions` (`algorithm.md` section 4): cell i is Q
/// clipped by the bisector half-planes `{q : (q - m_ij) · (p_j - p_i) <= 0}` of all j != i.
/// Positions are distinct (the caller validated them); one [`Cell`] per robot, in order.
pub fn voronoi_cells(region: &ConvexRegion, positions: &[Vec2]) -> Vec<Cell> {
    voronoi_cells_indexed(region, &RobotIndex::new(positions))
}

/// [`voronoi_cells`] for the robots of a prebuilt `index` (build one [`RobotIndex`] per
/// iteration and use it for the partition and for ownership).
pub fn voronoi_cells_indexed(region: &ConvexRegion, index: &RobotIndex) -> Vec<Cell> {
    let start = region.as_labelled_polygon();
    let n = index.len();
    // Cells are computed in bucket order (spatially coherent, so each cell finds its
    // neighbourhood of the index warm in cache) and then put into robot order.
    let by_slot: Vec<Cell> = if n >= PARALLEL_MIN_ROBOTS {
        (0..n)
            .into_par_iter()
            .with_min_len(64)
            .map_init(CellScratch::default, |scratch, t| {
                index.cell(&start, t, scratch)
            })
            .collect()
    } else {
        let mut scratch = CellScratch::default();
        (0..n)
            .map(|t| index.cell(&start, t, &mut scratch))
            .collect()
    };
    let mut cells = Vec::with_capacity(n);
    cells.resize_with(n, Cell::default);
    for (cell, &(_, i)) in by_slot.into_iter().zip(&index.entries) {
        cells[i] = cell;
    }
    cells
}

/// Reusable buffers of one cell computation.
#[derive(Default)]
struct CellScratch {
    /// The cell being clipped.
    polygon: LabelledClipper,
    /// Candidates found but not yet clipped with: `(d2.to_bits(), j, entry slot)`. For the
    /// positive finite `d2` kept here the bit pattern orders like the number, so sorting the
    /// tuples is the `(d2, j)` order; the slot gives the position without a random access
    /// into the robot-ordered positions.
    pending: Vec<(u64, usize, usize)>,
    /// The candidates of the current ring that are nearer than every unsearched robot,
    /// ascending.
    ready: Vec<(u64, usize, usize)>,
    /// Robots at exactly this robot's position (possible when robots may leave their cells).
    coincident: Vec<usize>,
}

/// Inserts `c` into the ascending `v` (an insertion sort step, so `ready` is in order as
/// soon as a ring is scanned; measured as fast as one `sort_unstable` per ring).
#[inline]
fn insert_sorted<T: Ord + Copy>(v: &mut Vec<T>, c: T) {
    let mut k = v.len();
    v.push(c);
    while k > 0 && v[k - 1] > c {
        v[k] = v[k - 1];
        k -= 1;
    }
    v[k] = c;
}

/// [`RobotIndex::cell`] scans the block of rings `0..=FIRST_BLOCK` at once (about 25 robots,
/// in 5 contiguous row ranges instead of 25 bucket ranges of about one robot each), then
/// ring by ring. With uniform robots about two thirds of the cells stop after this block and
/// nearly all others after ring 3; a first block of radius 1 or 3 measured slower. The scan
/// order changes nothing but the work.
const FIRST_BLOCK: usize = 2;

/// Up to this many robots `nearest` scans them all (in index order, so a strict `<` keeps
/// the smaller position on ties).
const BRUTE_FORCE_MAX: usize = 24;

/// Nearest-robot lookup with the exact tie rule of `algorithm.md` section 4 (smallest
/// `dx*dx + dy*dy`, ties to the smaller position), on a uniform bucket grid over the positions.
#[derive(Clone, Debug)]
pub struct RobotIndex {
    positions: Vec<Vec2>,
    /// Lower-left corner of the bucket grid (the positions' bounding box minimum).
    origin: Vec2,
    /// The positions' bounding box maximum (the grid's buckets may reach beyond it).
    upper: Vec2,
    /// Bucket side, metres, and its inverse.
    size: f64,
    inv_size: f64,
    nx: usize,
    ny: usize,
    /// Bucket b (row-major, `by * nx + bx`) holds entries `starts[b]..starts[b + 1]`.
    starts: Vec<usize>,
    /// `(position, robot index)` sorted by bucket, ascending index within a bucket
    /// (interleaved so one cache line serves both).
    entries: Vec<(Vec2, usize)>,
    /// Absolute slack on distance lower bounds, metres: covers the rounding of bucket
    /// assignment and of the bucket boundaries.
    margin: f64,
}

impl RobotIndex {
    /// Builds the index (O(N)). Non-finite positions are allowed (they put everything in one
    /// bucket, which is a correct, slow brute force).
    pub fn new(positions: &[Vec2]) -> RobotIndex {
        let n = positions.len();
        let mut lo = Vec2::new(f64::INFINITY, f64::INFINITY);
        let mut hi = Vec2::new(f64::NEG_INFINITY, f64::NEG_INFINITY);
        for p in positions {
            lo = Vec2::new(lo.x.min(p.x), lo.y.min(p.y));
            hi = Vec2::new(hi.x.max(p.x), hi.y.max(p.y));
        }
        let all_finite = positions.iter().all(|p| p.x.is_finite() && p.y.is_finite());
        let (w, h) = (hi.x - lo.x, hi.y - lo.y);
        // About one robot per bucket: side sqrt(w h / N), but at least max(w, h) / N so a
        // (nearly) collinear set does not get N² buckets. Bucket count <= 2N + 2.
        let nf = n.max(1) as f64;
        let mut size = (w * h / nf).sqrt();
        let alt = w.max(h) / nf;
        if size.is_nan() || size < alt {
            size = alt;
        }
        let (origin, size, nx, ny) = if all_finite && n > 1 && size > 0.0 && size.is_finite() {
            let nx = ((w / size).floor() as usize)
                .saturating_add(1)
                .min(2 * n + 2);
            let ny = ((h / size).floor() as usize)
                .saturating_add(1)
                .min(2 * n + 2);
            (lo, size, nx, ny)
        } else {
            (Vec2::zeros(), 1.0, 1, 1)
        };
        let inv_size = 1.0 / size;
        let scale = if all_finite && n > 0 {
            lo.x.abs().max(lo.y.abs()).max(hi.x.abs()).max(hi.y.abs())
        } else {
            0.0
        };
        let mut index = RobotIndex {
            positions: positions.to_vec(),
            origin,
            upper: if all_finite && n > 1 {
                hi
            } else {
                Vec2::new(f64::INFINITY, f64::INFINITY)
            },
            size,
            inv_size,
            nx,
            ny,
            starts: vec![0; nx * ny + 1],
            entries: vec![(Vec2::zeros(), 0); n],
            margin: 1e-9 * (1.0 + scale + size),
        };
        // Counting sort by bucket; filling in index order keeps indices ascending per bucket.
        let buckets: Vec<usize> = positions.iter().map(|p| index.bucket_id(*p)).collect();
        for &b in &buckets {
            index.starts[b + 1] += 1;
        }
        for b in 0..nx * ny {
            index.starts[b + 1] += index.starts[b];
        }
        let mut fill = index.starts.clone();
        for (i, &b) in buckets.iter().enumerate() {
            let slot = fill[b];
            fill[b] += 1;
            index.entries[slot] = (positions[i], i);
        }
        index
    }

    /// Number of robots.
    #[inline]
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// True when there are no robots.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// The positions, in robot order, metres.
    #[inline]
    pub fn positions(&self) -> &[Vec2] {
        &self.positions
    }

    /// The owner of `q`: the robot with the smallest `dx*dx + dy*dy` (`dx = q.x - p.x`), ties
    /// to the smaller position (x, then y); exactly the brute-force answer. Returns `usize::MAX` for an empty
    /// index, and some valid index (the lowest, 0) when no distance compares (NaN query).
    #[inline]
    pub fn nearest(&self, q: Vec2) -> usize {
        match self.nearest_with_distance_sq(q) {
            Some((i, _)) => i,
            None if self.is_empty() => usize::MAX,
            None => 0,
        }
    }

    /// Whether robot `j` takes a point at exactly the same distance from it as from robot
    /// `best` (`usize::MAX`: no robot yet): the robot with the smaller position (x, then y)
    /// does, so the answer does not depend on the robots' order.
    #[inline]
    fn wins_tie(&self, j: usize, best: usize) -> bool {
        let Some(b) = self.positions.get(best) else {
            return true;
        };
        let p = self.positions[j];
        (p.x, p.y) < (b.x, b.y)
    }

    /// The owner of `q` and its squared distance, or `None` when the index is empty or the
    /// query is NaN.
    pub fn nearest_with_distance_sq(&self, q: Vec2) -> Option<(usize, f64)> {
        if self.is_empty() {
            return None;
        }
        if self.positions.len() <= BRUTE_FORCE_MAX {
            // A few robots: a plain scan beats the ring search.
            let mut best = (f64::INFINITY, usize::MAX);
            for (j, &pos) in self.positions.iter().enumerate() {
                let d2 = distance_sq(q, pos);
                if d2 < best.0 || (d2 == best.0 && self.wins_tie(j, best.1)) {
                    best = (d2, j);
                }
            }
            return (best.1 != usize::MAX).then_some((best.1, best.0));
        }
        let (bx, by) = self.bucket_xy(q);
        let mut best = (f64::INFINITY, usize::MAX);
        for r in 0.. {
            for range in self.ring_ranges(bx, by, r) {
                for t in range {
                    let (pos, j) = self.entries[t];
                    let d2 = distance_sq(q, pos);
                    if d2 < best.0 || (d2 == best.0 && self.wins_tie(j, best.1)) {
                        best = (d2, j);
                    }
                }
            }
            let lb = self.outside_lower_bound(q, bx, by, r);
            if lb == f64::INFINITY {
                break;
            }
            let lb = lb * (1.0 - 1e-12) - self.margin;
            if lb > 0.0 && lb * lb > best.0 {
                break;
            }
        }
        (best.1 != usize::MAX).then_some((best.1, best.0))
    }

    /// Calls `f(j, p_j)` for every robot `j` with `dx*dx + dy*dy < reach * reach` from `q`
    /// (the same expression as a brute-force scan, so exactly the same robots), in no
    /// particular order. Work: the robots in the buckets within `reach` of `q`, not all N.
    pub fn for_each_within(&self, q: Vec2, reach: f64, mut f: impl FnMut(usize, Vec2)) {
        let reach_sq = reach * reach;
        let mut visit = |pos: Vec2, j: usize| {
            if distance_sq(q, pos) < reach_sq {
                f(j, pos);
            }
        };
        let whole = self.nx.max(self.ny);
        // Buckets a robot within `reach` can be in: |dx| < reach is at most
        // ceil(reach / size) buckets away, one more for the rounding of the assignment.
        let r = ((reach.abs() + self.margin) * self.inv_size).ceil();
        // A reach past the grid, or NaN: scan everyone (the exact test then decides).
        let covers_all = r.is_nan() || r >= whole as f64;
        if self.positions.len() <= BRUTE_FORCE_MAX || covers_all {
            for (j, &pos) in self.positions.iter().enumerate() {
                visit(pos, j);
            }
            return;
        }
        let (bx, by) = self.bucket_xy(q);
        for range in self.block_ranges(bx, by, r as usize + 1) {
            for &(pos, j) in &self.entries[range] {
                visit(pos, j);
            }
        }
    }

    /// Bucket coordinates of `q`, `floor((q - origin) / size)` clamped to the grid (NaN goes
    /// to 0). No explicit `floor`: below 0 clamps to 0 anyway, `f >= n - 1` holds exactly
    /// when `floor(f) >= n - 1`, and in between `as usize` truncates, which is `floor` for
    /// `f >= 0` (and `f64::floor` is a libm call on baseline x86-64).
    #[inline]
    fn bucket_xy(&self, q: Vec2) -> (usize, usize) {
        let clamp = |f: f64, n: usize| -> usize {
            if f.is_nan() || f < 0.0 {
                0
            } else if f >= (n - 1) as f64 {
                n - 1
            } else {
                f as usize
            }
        };
        (
            clamp((q.x - self.origin.x) * self.inv_size, self.nx),
            clamp((q.y - self.origin.y) * self.inv_size, self.ny),
        )
    }

    #[inline]
    fn bucket_id(&self, q: Vec2) -> usize {
        let (bx, by) = self.bucket_xy(q);
        by * self.nx + bx
    }

    /// The entry ranges of the buckets at Chebyshev distance exactly `r` from bucket
    /// `(bx, by)`, clipped to the grid: row by row, the whole row for the top and bottom rows
    /// of the ring (rows are contiguous) and the two end buckets for the rows between. An
    /// iterator rather than a callback, so that the caller's loop body is inlined once.
    #[inline]
    fn ring_ranges(&self, bx: usize, by: usize, r: usize) -> RingRanges<'_> {
        self.ranges(bx, by, r, false)
    }

    /// The entry ranges of all buckets within Chebyshev distance `r` of `(bx, by)` (rings
    /// `0..=r` at once), one whole row each.
    #[inline]
    fn block_ranges(&self, bx: usize, by: usize, r: usize) -> RingRanges<'_> {
        self.ranges(bx, by, r, true)
    }

    /// [`ring_ranges`](Self::ring_ranges), or with `block` [`block_ranges`](Self::block_ranges).
    #[inline]
    fn ranges(&self, bx: usize, by: usize, r: usize, block: bool) -> RingRanges<'_> {
        RingRanges {
            starts: &self.starts,
            nx: self.nx,
            y: by.saturating_sub(r),
            y_end: (by + r).min(self.ny - 1) + 1,
            top: by.checked_sub(r),
            bottom: by + r,
            block,
            x0: bx.saturating_sub(r),
            x1: (bx + r).min(self.nx - 1),
            left: bx.checked_sub(r),
            right: (bx + r < self.nx).then_some(bx + r),
            right_next: false,
        }
    }

    /// A lower bound on the distance from `q` to every robot outside the block of buckets
    /// within Chebyshev distance `r` of `(bx, by)`; infinite when the block covers the grid.
    #[inline]
    fn outside_lower_bound(&self, q: Vec2, bx: usize, by: usize, r: usize) -> f64 {
        let mut lb = f64::INFINITY;
        let (o, s) = (self.origin, self.size);
        if bx > r {
            lb = lb.min((q.x - (o.x + (bx - r) as f64 * s)).max(0.0));
        }
        if bx + r + 1 < self.nx {
            lb = lb.min(((o.x + (bx + r + 1) as f64 * s) - q.x).max(0.0));
        }
        if by > r {
            lb = lb.min((q.y - (o.y + (by - r) as f64 * s)).max(0.0));
        }
        if by + r + 1 < self.ny {
            lb = lb.min(((o.y + (by + r + 1) as f64 * s) - q.y).max(0.0));
        }
        lb
    }

    /// Clips `polygon` (robot at `p`, farthest vertex at squared distance `r2max`) with the
    /// bisectors of `candidates`, in their order, `(d2, j, slot)` ascending. Returns true when
    /// no robot left can cut: the cell is empty, or the next candidate is at `2 R` or more.
    #[inline]
    fn clip_all(
        &self,
        p: Vec2,
        candidates: &[(u64, usize, usize)],
        polygon: &mut LabelledClipper,
        r2max: &mut f64,
    ) -> bool {
        for &(d2, j, t) in candidates {
            let d2 = f64::from_bits(d2);
            if d2 >= 4.0 * *r2max {
                // This and every later candidate (pending or unsearched) is too far.
                return true;
            }
            // Cheap exact pre-test: the bisector cuts only if some vertex v has
            // (v - p) · (q - p) > |q - p|² / 2. When none does, every signed distance is
            // <= 0 up to rounding (far below the clip tolerance), so the clip would leave
            // the polygon unchanged: skip it.
            let q = self.entries[t].0;
            let (ex, ey) = (q.x - p.x, q.y - p.y);
            let half = 0.5 * d2;
            if !polygon
                .vertices()
                .iter()
                .any(|v| (v.x - p.x) * ex + (v.y - p.y) * ey > half)
            {
                continue;
            }
            let h = HalfPlane::bisector(p, q);
            if polygon.clip(&h, j) {
                *r2max = polygon.max_distance_sq(p);
                if polygon.is_empty() {
                    return true;
                }
            }
        }
        false
    }

    /// Whether no bucket outside the block of rings `0..=r` around `(bx, by)` meets the disc
    /// about any of `vertices` through `p`. The radii are inflated by a relative 1e-12 and
    /// an absolute 1e-12 (1 + coordinate scale + bucket side): a thousand times the rounding
    /// of the bucket assignment and of the pre-test in [`RobotIndex::clip_all`] (about 1e-15
    /// of the same scale), so a robot beyond could not even pass that test. (The index's
    /// `margin`, 1e-9 of that scale, would do too, but on a line of robots 1e-4 m apart the
    /// discs pass within 1e-8 m of the next robots: it would keep dozens of rings open.)
    fn no_unsearched_bucket_can_cut(
        &self,
        p: Vec2,
        vertices: &[Vec2],
        bx: usize,
        by: usize,
        r: usize,
    ) -> bool {
        let (o, s) = (self.origin, self.size);
        // Every robot lies in the bounding box of the positions, which the last buckets
        // may overhang: a strip of those buckets is cut back to it (a line of robots makes
        // one-bucket-wide strips whose far side would otherwise come closer to the discs).
        let m = 1e-3 * self.margin;
        let (gx1, gy1) = (
            (o.x + self.nx as f64 * s).min(self.upper.x + m),
            (o.y + self.ny as f64 * s).min(self.upper.y + m),
        );
        let (c0, c1) = (bx.saturating_sub(r), (bx + r).min(self.nx - 1));
        let (r0, r1) = (by.saturating_sub(r), (by + r).min(self.ny - 1));
        let (bx0, bx1) = (o.x + c0 as f64 * s, o.x + (c1 + 1) as f64 * s);
        let (by0, by1) = (o.y + r0 as f64 * s, o.y + (r1 + 1) as f64 * s);
        // The unsearched buckets: the rows below and above the block (whole width), and
        // the columns left and right of it (the block's rows), as (x0, x1, y0, y1).
        let mut strips = [(0.0, 0.0, 0.0, 0.0); 4];
        let mut n = 0;
        for (present, strip) in [
            (r0 > 0, (o.x, gx1, o.y, by0.min(gy1))),
            (r1 + 1 < self.ny, (o.x, gx1, by1.min(gy1), gy1)),
            (c0 > 0, (o.x, bx0, by0, by1.min(gy1))),
            (c1 + 1 < self.nx, (bx1.min(gx1), gx1, by0, by1.min(gy1))),
        ] {
            if present {
                strips[n] = strip;
                n += 1;
            }
        }
        let strips = &strips[..n];
        vertices.iter().all(|v| {
            let reach = distance_sq(*v, p).sqrt() * (1.0 + 1e-12) + m;
            let reach2 = reach * reach;
            strips.iter().all(|&(x0, x1, y0, y1)| {
                let dx = (x0 - v.x).max(v.x - x1).max(0.0);
                let dy = (y0 - v.y).max(v.y - y1).max(0.0);
                // (NaN compares false: a non-finite vertex keeps the search going.)
                dx * dx + dy * dy > reach2
            })
        })
    }

    /// The Voronoi cell of the robot in entry `slot`, clipping `start` (the region with edge
    /// tags) nearest robots first.
    fn cell(&self, start: &LabelledPolygon, slot: usize, scratch: &mut CellScratch) -> Cell {
        let (p, i) = self.entries[slot];
        let CellScratch {
            polygon,
            pending,
            ready,
            coincident,
        } = scratch;
        polygon.reset(start);
        pending.clear();
        coincident.clear();
        let mut r2max = polygon.max_distance_sq(p);
        let (bx, by) = self.bucket_xy(p);
        'rings: for r in FIRST_BLOCK.. {
            let lb = self.outside_lower_bound(p, bx, by, r);
            let lb2 = if lb == f64::INFINITY {
                f64::INFINITY
            } else {
                let l = (lb * (1.0 - 1e-12) - self.margin).max(0.0);
                l * l
            };
            // Every robot outside rings 0..=r is at d2 >= lb2, so the candidates below lb2
            // are the nearest of all remaining: they go to `ready` (kept in (d2, j) order) and
            // are clipped with after this ring. The others wait, unsorted, in `pending`.
            // Robots at distance >= 2 R (R = farthest vertex) can never cut: dropped.
            let cutoff = 4.0 * r2max;
            ready.clear();
            pending.retain(|&c| {
                let d2 = f64::from_bits(c.0);
                if d2 < lb2 {
                    insert_sorted(ready, c);
                    false
                } else {
                    d2 < cutoff
                }
            });
            let ranges = if r == FIRST_BLOCK {
                self.block_ranges(bx, by, r)
            } else {
                self.ring_ranges(bx, by, r)
            };
            for range in ranges {
                for t in range {
                    let (pos, j) = self.entries[t];
                    if j == i {
                        continue;
                    }
                    let d2 = distance_sq(pos, p);
                    // d2 == 0: a coincident robot has no bisector; it is listed as a
                    // neighbour, so that ownership sees the tie and applies the index rule.
                    if d2 > 0.0 && d2 < cutoff {
                        if d2 < lb2 {
                            insert_sorted(ready, (d2.to_bits(), j, t));
                        } else {
                            pending.push((d2.to_bits(), j, t));
                        }
                    } else if d2 == 0.0 {
                        coincident.push(j);
                    }
                }
            }
            if self.clip_all(p, ready, polygon, &mut r2max) {
                break 'rings;
            }
            if lb2 == f64::INFINITY || 4.0 * r2max <= lb2 {
                break;
            }
            // The cell may be long and thin (robots on a line): then its farthest vertex is
            // far, yet no robot left can cut it. A robot q cuts the cell only if it lies in
            // the disc about some vertex v through p (|v - q| < |v - p|; over a convex cell,
            // the union of these discs over the vertices holds that of every point of the
            // cell, so later cuts never widen it). When no unsearched bucket meets a vertex
            // disc, only the pending candidates can still cut: clip with them, in the same
            // (d2, j) order as ever, and stop.
            if self.no_unsearched_bucket_can_cut(p, polygon.vertices(), bx, by, r) {
                pending.sort_unstable();
                self.clip_all(p, pending, polygon, &mut r2max);
                break;
            }
        }
        let mut neighbours: Vec<usize> = Vec::with_capacity(polygon.tags().len());
        neighbours.extend(polygon.tags().iter().filter_map(|t| match t {
            EdgeTag::Cut(j) => Some(*j),
            EdgeTag::Region(_) => None,
        }));
        neighbours.extend_from_slice(coincident);
        neighbours.sort_unstable();
        neighbours.dedup();
        Cell {
            polygon: polygon.to_polygon(),
            neighbours,
        }
    }
}

/// Iterator of [`RobotIndex::ring_ranges`] and [`RobotIndex::block_ranges`].
struct RingRanges<'a> {
    starts: &'a [usize],
    nx: usize,
    /// The next row, and one past the last row (clipped to the grid).
    y: usize,
    y_end: usize,
    /// The ring's top row (`None` when it is below the grid) and bottom row.
    top: Option<usize>,
    bottom: usize,
    /// Every row is a whole row (the block of rings `0..=r`).
    block: bool,
    /// The columns of the whole rows, clipped to the grid.
    x0: usize,
    x1: usize,
    /// The end columns of the rows between (`None` when outside the grid).
    left: Option<usize>,
    right: Option<usize>,
    /// Row `y`'s left end bucket is done; its right one is next.
    right_next: bool,
}

impl Iterator for RingRanges<'_> {
    type Item = std::ops::Range<usize>;

    #[inline]
    fn next(&mut self) -> Option<std::ops::Range<usize>> {
        let row = |y: usize, xa: usize, xb: usize| -> std::ops::Range<usize> {
            self.starts[y * self.nx + xa]..self.starts[y * self.nx + xb + 1]
        };
        while self.y < self.y_end {
            let y = self.y;
            if self.block || Some(y) == self.top || y == self.bottom {
                self.y += 1;
                return Some(row(y, self.x0, self.x1));
            }
            if self.left.is_none() && self.right.is_none() {
                // The rows between have no end bucket in the grid (a ring wider than the
                // grid): go straight to the bottom row. Without this jump a grid one bucket
                // wide (robots on a line) costs O(r) per ring, O(N^3) for the partition.
                self.y = if self.bottom < self.y_end {
                    self.bottom.max(y + 1)
                } else {
                    self.y_end
                };
                continue;
            }
            if !self.right_next {
                self.right_next = true;
                if let Some(x) = self.left {
                    return Some(row(y, x, x));
                }
            }
            self.right_next = false;
            self.y += 1;
            if let Some(x) = self.right {
                return Some(row(y, x, x));
            }
        }
        None
    }
}
