//! Planar geometry: the region Q, half-planes, and convex polygons clipped by half-planes.
//!
//! Units are metres, x right, y up; all arithmetic is IEEE f64. Polygons are stored
//! counter-clockwise (CCW, positive signed area). See `docs/algorithm.md` sections 1, 4 and 8
//! for the exact formulas this module implements.
//!
//! This is the only module of the crate that names parry (`parry2d_f64`), so a parry upgrade
//! touches this file alone. What parry is used for, and what is written here directly:
//!
//! - **area and centroid** are a shoelace fan from the first vertex, written here. Parry's
//!   `mass_properties::details::convex_polygon_area_and_center_of_mass` was tried first: it
//!   sums unsigned Kahan triangle areas (three square roots per triangle) and needs a copy into
//!   parry's point type, and it is not exact on simple input (a 3 m square comes out as
//!   8.999999999999998 m²), while the fan is exact there, signed, and allocation-free.
//! - **closest point** of the region ([`ConvexRegion::project`]): parry's exact closed-form
//!   [`Segment`] point projection, edge by edge. (Parry's `ConvexPolygon` point query runs GJK,
//!   an iterative approximation; we want the exact answer.)
//! - **half-plane clipping** ([`ConvexPolygon::clip`]) is a direct Sutherland–Hodgman pass.
//!   Parry has no half-plane clip: `convex_polygons_intersection` needs a second polygon (the
//!   half-plane would have to become a scale-dependent big box), works with its own
//!   tolerances, and cannot tell which input edge produced each output edge, which the Voronoi
//!   partition needs for its neighbour lists. Parry's `ConvexPolygon` constructors also merge
//!   near-parallel edges with a `sqrt(f64::EPSILON)` tolerance (about 1.5e-8 in the cosine),
//!   which would silently move cell corners. The direct pass classifies every vertex once with
//!   an explicit tolerance, so degenerate inputs (a line through a vertex, a polygon touching
//!   the line, a sliver) come out well formed or empty, never with duplicate corners, and it
//!   allocates nothing when the caller's scratch buffer is large enough. The partition's
//!   repeated clipping of one cell runs the same pass on fixed inline arrays
//!   ([`LabelledClipper`]), with bit-for-bit the same results.
//! - **region validation and the inside test** follow `algorithm.md` section 1 literally
//!   (a numpy reference replicates the inside test bit for bit), so they are written out here.

use nalgebra::{Point2, Vector2};
use parry2d_f64::query::PointQuery;
use parry2d_f64::shape::Segment;

use crate::error::{Error, Result};

/// A point or a vector in the plane, metres.
pub type Vec2 = Vector2<f64>;

/// Point-in-region and ownership tolerance, metres (`algorithm.md`, constants).
pub const EPS_INSIDE: f64 = 1e-9;

/// Clipping tolerance, metres per metre of coordinate magnitude. A vertex `v` counts as *on*
/// the clip line when `|signed distance| <= EPS_CLIP * max(1, |offset| + |v.x| + |v.y|)`:
/// 1e-12 m for coordinates below a metre, scaled with the magnitude of the numbers involved
/// above that (the rounding error of a signed distance grows with them). The same tolerance
/// decides when two consecutive output vertices are duplicates.
pub const EPS_CLIP: f64 = 1e-12;

/// Smallest distance between consecutive region corners, metres (`algorithm.md` section 1).
pub const EPS_CORNER: f64 = 1e-9;

/// Relative tolerance of the strict-convexity test: a corner turn must exceed
/// `EPS_TURN * scale²` (scale = diagonal of the bounding box).
pub const EPS_TURN: f64 = 1e-12;

/// Tolerance on the total turning of the region boundary, radians (must be 2π).
pub const EPS_WINDING: f64 = 1e-6;

/// The 2D cross product `a.x * b.y - a.y * b.x` (positive when `b` is counter-clockwise
/// of `a`).
#[inline]
pub fn cross(a: Vec2, b: Vec2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// The position of the lowest of `points` (least x, then least y; `-0.0` as `0.0`, as `==`
/// has them; the first of equals), 0 when there are none: where the corners of a polygon
/// start so that every listing of it from another corner compares equal.
pub fn lowest_index(points: impl IntoIterator<Item = (f64, f64)>) -> usize {
    let key = |(x, y): (f64, f64)| (x + 0.0, y + 0.0);
    points
        .into_iter()
        .map(key)
        .enumerate()
        .min_by(|(_, a), (_, b)| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal))
        .map_or(0, |(k, _)| k)
}

/// Squared distance `dx*dx + dy*dy` with `dx = a.x - b.x`, `dy = a.y - b.y`: the exact
/// expression of the ownership rule (`algorithm.md` section 4).
#[inline]
pub fn distance_sq(a: Vec2, b: Vec2) -> f64 {
    let dx = a.x - b.x;
    let dy = a.y - b.y;
    dx * dx + dy * dy
}

/// The clip tolerance at vertex `v` for a line with offset `offset` (see [`EPS_CLIP`]).
#[inline]
fn clip_tolerance(offset: f64, v: Vec2) -> f64 {
    EPS_CLIP * (offset.abs() + v.x.abs() + v.y.abs()).max(1.0)
}

/// Whether two consecutive vertices are duplicates (equal within [`EPS_CLIP`], relative).
#[inline]
fn near_duplicate(a: Vec2, b: Vec2) -> bool {
    let tol = EPS_CLIP * (a.x.abs() + a.y.abs()).max(1.0);
    (a.x - b.x).abs() <= tol && (a.y - b.y).abs() <= tol
}

// ---------------------------------------------------------------------------------------------
// HalfPlane
// ---------------------------------------------------------------------------------------------

/// Closed half-plane `{ q : normal · q <= offset }`, `normal` a unit vector, `offset` in metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HalfPlane {
    /// Outward unit normal.
    pub normal: Vec2,
    /// Offset along the normal, metres.
    pub offset: f64,
}

impl HalfPlane {
    /// The half of the plane nearer to `a` than to `b` (bisector, `algorithm.md` section 4):
    /// `normal = (b - a) / |b - a|` (component-wise, `|d| = sqrt(dx*dx + dy*dy)`),
    /// `offset = normal · m` with `m = (a + b) / 2`. The caller guarantees `a != b`
    /// (otherwise the normal is NaN and clipping by it is a no-op; nothing panics).
    #[inline]
    pub fn bisector(a: Vec2, b: Vec2) -> HalfPlane {
        let dx = b.x - a.x;
        let dy = b.y - a.y;
        let len = (dx * dx + dy * dy).sqrt();
        let normal = Vec2::new(dx / len, dy / len);
        let mx = (a.x + b.x) / 2.0;
        let my = (a.y + b.y) / 2.0;
        HalfPlane {
            normal,
            offset: normal.x * mx + normal.y * my,
        }
    }

    /// The half-plane to the left of the directed edge `a -> b` (the inside of a CCW polygon
    /// edge): outward normal `n = (dy, -dx) / |d|` for `d = b - a`, `offset = n · a`
    /// (`algorithm.md` section 8). `a != b` is the caller's business.
    #[inline]
    pub fn left_of_edge(a: Vec2, b: Vec2) -> HalfPlane {
        let dx = b.x - a.x;
        let dy = b.y - a.y;
        let len = (dx * dx + dy * dy).sqrt();
        let normal = Vec2::new(dy / len, -dx / len);
        HalfPlane {
            normal,
            offset: normal.x * a.x + normal.y * a.y,
        }
    }

    /// `normal · q - offset`, metres (`<= 0` inside), computed as
    /// `normal.x * q.x + normal.y * q.y - offset`.
    #[inline]
    pub fn signed_distance(&self, q: Vec2) -> f64 {
        self.normal.x * q.x + self.normal.y * q.y - self.offset
    }

    /// The same half-plane moved inward by `amount` metres (`offset - amount`).
    #[inline]
    pub fn shrunk(&self, amount: f64) -> HalfPlane {
        HalfPlane {
            normal: self.normal,
            offset: self.offset - amount,
        }
    }

    /// The motion cut of `algorithm.md` section 8 for a robot at `p` taking the step `step`
    /// (metres): the largest fraction `t` of the step this half-plane allows, or
    /// `f64::INFINITY` when it sets no limit. With `s0 = signed_distance(p)` and
    /// `nd = normal · step`: `s0 <= 0` and `nd > 0` gives `-s0 / nd`; `s0 > 0` (already
    /// outside) gives `0` when `nd > 0` and no limit otherwise; everything else no limit.
    /// The caller takes `max(0, min(1, all limits))`.
    #[inline]
    pub fn step_limit(&self, p: Vec2, step: Vec2) -> f64 {
        let s0 = self.signed_distance(p);
        let nd = self.normal.x * step.x + self.normal.y * step.y;
        if s0 <= 0.0 && nd > 0.0 {
            -s0 / nd
        } else if s0 > 0.0 && nd > 0.0 {
            0.0
        } else {
            f64::INFINITY
        }
    }
}

// ---------------------------------------------------------------------------------------------
// ConvexRegion
// ---------------------------------------------------------------------------------------------

/// A validated convex region Q, corners counter-clockwise (metres).
#[derive(Clone, Debug)]
pub struct ConvexRegion {
    corners: Vec<Vec2>,
    half_planes: Vec<HalfPlane>,
    /// Per edge k: `b - a` and `|b - a|` of the inside test, precomputed with the exact
    /// expressions of `algorithm.md` section 1.
    edge_vectors: Vec<Vec2>,
    edge_lengths: Vec<f64>,
    area: f64,
    centroid: Vec2,
    bbox: (Vec2, Vec2),
}

fn fmt_corner(k: usize, c: [f64; 2]) -> String {
    format!("corner {k} ({}, {})", short(c[0]), short(c[1]))
}

/// The smallest region, across (its bounding-box diagonal), relative to its largest
/// coordinate: below it the coordinates' rounding would deform the cells.
pub const MIN_RELATIVE_SIZE: f64 = 1e-7;

/// A number in short form for messages (`1e300`, not 301 digits).
pub(crate) fn short(x: f64) -> String {
    if x != 0.0 && (x.abs() >= 1e6 || x.abs() < 1e-4) {
        format!("{x:.3e}")
    } else {
        format!("{}", (x * 1e6).round() / 1e6)
    }
}

impl ConvexRegion {
    /// Validates the corners per `algorithm.md` section 1 and normalises them to CCW.
    ///
    /// Rules, in the order they are checked (corner indices in messages refer to `corners` as
    /// given): at least 3 corners; every coordinate finite; consecutive corners (including
    /// last -> first) at least [`EPS_CORNER`] apart; every corner turn strictly convex,
    /// `cross(c_{k+1} - c_k, c_{k+2} - c_{k+1}) > EPS_TURN · scale²` in CCW order (scale = the
    /// bounding-box diagonal), so collinear and reflex corners are errors; total turning
    /// within [`EPS_WINDING`] of 2π (a star-shaped, self-intersecting list with all turns of
    /// one sign winds more than once). Either orientation is accepted: a list with negative
    /// signed (shoelace) area is reversed. Errors are [`Error::InvalidRegion`].
    pub fn new(corners: &[[f64; 2]]) -> Result<ConvexRegion> {
        let n = corners.len();
        if n < 3 {
            return Err(Error::InvalidRegion(format!(
                "a region needs at least 3 corners, got {n}"
            )));
        }
        for (k, c) in corners.iter().enumerate() {
            if !(c[0].is_finite() && c[1].is_finite()) {
                return Err(Error::InvalidRegion(format!(
                    "{} is not finite: every coordinate must be a finite number",
                    fmt_corner(k, *c)
                )));
            }
        }
        for k in 0..n {
            let next = (k + 1) % n;
            let (a, b) = (corners[k], corners[next]);
            let dx = b[0] - a[0];
            let dy = b[1] - a[1];
            if (dx * dx + dy * dy).sqrt() < EPS_CORNER {
                return Err(Error::InvalidRegion(format!(
                    "{} repeats {}: consecutive corners must be at least {EPS_CORNER} apart",
                    fmt_corner(next, b),
                    fmt_corner(k, a)
                )));
            }
        }

        // Orientation from the signed shoelace area (relative to corner 0 for accuracy).
        let p0 = corners[0];
        let mut twice_area = 0.0;
        for k in 1..n - 1 {
            let (a, b) = (corners[k], corners[k + 1]);
            twice_area += (a[0] - p0[0]) * (b[1] - p0[1]) - (b[0] - p0[0]) * (a[1] - p0[1]);
        }
        let reversed = twice_area < 0.0;
        // `ccw[m]` is the input index of the m-th CCW corner.
        let ccw: Vec<usize> = if reversed {
            (0..n).rev().collect()
        } else {
            (0..n).collect()
        };
        let pts: Vec<Vec2> = ccw
            .iter()
            .map(|&k| Vec2::new(corners[k][0], corners[k][1]))
            .collect();

        let (mut lo, mut hi) = (pts[0], pts[0]);
        for p in &pts {
            lo = Vec2::new(lo.x.min(p.x), lo.y.min(p.y));
            hi = Vec2::new(hi.x.max(p.x), hi.y.max(p.y));
        }
        let scale = (hi - lo).norm();
        // Far from the origin a small region loses its shape to rounding (16 digits of the
        // coordinates, and tolerances relative to them): refuse it rather than give cells
        // that overlap or vanish.
        let reach = lo.x.abs().max(lo.y.abs()).max(hi.x.abs()).max(hi.y.abs());
        if !(scale * scale).is_finite() {
            return Err(Error::InvalidRegion(format!(
                "reaches {} m from the origin: the cross products of its corners overflow (a \
                 region must span less than 1e150 m)",
                short(reach)
            )));
        }
        if scale < MIN_RELATIVE_SIZE * reach {
            return Err(Error::InvalidRegion(format!(
                "is {} m across at {} m from the origin: a region must be at least {} of its \
                 distance from the origin across (shift its coordinates toward the origin)",
                short(scale),
                short(reach),
                short(MIN_RELATIVE_SIZE)
            )));
        }
        let turn_min = EPS_TURN * scale * scale;

        // Turn at CCW corner m (between edges m-1 -> m and m -> m+1); report the failing
        // corner with the smallest input index.
        let mut failure: Option<(usize, f64)> = None;
        let mut total_turning = 0.0;
        for m in 0..n {
            let prev = pts[(m + n - 1) % n];
            let cur = pts[m];
            let next = pts[(m + 1) % n];
            let e1 = cur - prev;
            let e2 = next - cur;
            let turn = cross(e1, e2);
            if turn.is_nan() || turn <= turn_min {
                let k = ccw[m];
                if failure.is_none_or(|(f, _)| k < f) {
                    failure = Some((k, turn));
                }
            }
            total_turning += turn.atan2(e1.dot(&e2));
        }
        if let Some((k, turn)) = failure {
            let rule = if turn >= -turn_min {
                format!(
                    "is collinear with its neighbours (turn {turn:e}): every corner must make \
                     a strictly convex turn (no collinear corners)"
                )
            } else {
                "makes a reflex turn: the region must be convex".to_string()
            };
            return Err(Error::InvalidRegion(format!(
                "{} {rule}",
                fmt_corner(k, corners[k])
            )));
        }
        let tau = std::f64::consts::TAU;
        if (total_turning - tau).abs() > EPS_WINDING {
            return Err(Error::InvalidRegion(format!(
                "the corners wind {:.0} times around (total turning {total_turning} rad, \
                 expected 2π): the corner list is self-intersecting",
                total_turning / tau
            )));
        }

        let mut half_planes = Vec::with_capacity(n);
        let mut edge_vectors = Vec::with_capacity(n);
        let mut edge_lengths = Vec::with_capacity(n);
        for k in 0..n {
            let a = pts[k];
            let b = pts[(k + 1) % n];
            let u = Vec2::new(b.x - a.x, b.y - a.y);
            half_planes.push(HalfPlane::left_of_edge(a, b));
            edge_vectors.push(u);
            edge_lengths.push((u.x * u.x + u.y * u.y).sqrt());
        }
        let (area, centroid) = area_and_centroid(&pts);
        Ok(ConvexRegion {
            corners: pts,
            half_planes,
            edge_vectors,
            edge_lengths,
            area,
            centroid,
            bbox: (lo, hi),
        })
    }

    /// The corners, counter-clockwise, metres (a clockwise input list comes back reversed;
    /// the start corner is otherwise kept).
    #[inline]
    pub fn corners(&self) -> &[Vec2] {
        &self.corners
    }

    /// One half-plane per edge k (`c_k -> c_{k+1}`): outward unit normal `(dy, -dx) / |d|`,
    /// `offset = normal · c_k`. Q is their intersection.
    #[inline]
    pub fn half_planes(&self) -> &[HalfPlane] {
        &self.half_planes
    }

    /// Inside test of `algorithm.md` section 1: for every edge `a -> b`,
    /// `cross(b - a, q - a) >= -EPS_INSIDE * |b - a|`, evaluated as
    /// `u.x * (q.y - a.y) - u.y * (q.x - a.x)` with `u = (b.x - a.x, b.y - a.y)` and
    /// `|u| = sqrt(u.x*u.x + u.y*u.y)`. Points on the boundary (and within 1e-9 m outside it)
    /// are inside; NaN is outside.
    #[inline]
    pub fn contains(&self, q: Vec2) -> bool {
        for ((a, u), len) in self
            .corners
            .iter()
            .zip(&self.edge_vectors)
            .zip(&self.edge_lengths)
        {
            let c = u.x * (q.y - a.y) - u.y * (q.x - a.x);
            if c.is_nan() || c < -EPS_INSIDE * len {
                return false;
            }
        }
        true
    }

    /// Where the horizontal line at height `y` is inside, as two x-intervals `(sure, maybe)`
    /// (`lo > hi`: empty): [`ConvexRegion::contains`] holds at every point of `sure` and at
    /// no point outside `maybe`, so only points of `maybe` not in `sure` need the test.
    ///
    /// Each edge's test is linear in x along the line, so the exact set is one interval;
    /// its ends are computed here with a bound on their rounding (and that of `contains`),
    /// which separates `sure` from `maybe`. For rasterising the region row by row.
    pub fn row_runs(&self, y: f64) -> ((f64, f64), (f64, f64)) {
        const EMPTY: ((f64, f64), (f64, f64)) = ((1.0, 0.0), (1.0, 0.0));
        let x_scale = self.bbox.0.x.abs().max(self.bbox.1.x.abs());
        let (mut sure, mut maybe) = (
            (f64::NEG_INFINITY, f64::INFINITY),
            (f64::NEG_INFINITY, f64::INFINITY),
        );
        for ((a, u), len) in self
            .corners
            .iter()
            .zip(&self.edge_vectors)
            .zip(&self.edge_lengths)
        {
            let tol = EPS_INSIDE * len;
            let along = u.x * (y - a.y);
            if u.y == 0.0 {
                // The test does not depend on x: `along - 0 · (x - a.x)` is `along`.
                if along.is_nan() || along < -tol {
                    return EMPTY;
                }
                continue;
            }
            // along - u.y (x - a.x) >= -tol  <=>  u.y x <= along + u.y a.x + tol.
            let x_edge = (along + u.y * a.x + tol) / u.y;
            let slack = 1e-14 * (along.abs() + u.y.abs() * (a.x.abs() + x_scale) + tol) / u.y.abs();
            if !(x_edge.is_finite() && slack.is_finite()) {
                return ((1.0, 0.0), maybe); // rounding unbounded: test every point
            }
            if u.y > 0.0 {
                sure.1 = sure.1.min(x_edge - slack);
                maybe.1 = maybe.1.min(x_edge + slack);
            } else {
                sure.0 = sure.0.max(x_edge + slack);
                maybe.0 = maybe.0.max(x_edge - slack);
            }
        }
        (sure, maybe)
    }

    /// Area, square metres.
    #[inline]
    pub fn area(&self) -> f64 {
        self.area
    }

    /// Area centroid, metres.
    #[inline]
    pub fn centroid(&self) -> Vec2 {
        self.centroid
    }

    /// Axis-aligned bounding box `(min, max)` of the corners, metres.
    #[inline]
    pub fn bounding_box(&self) -> (Vec2, Vec2) {
        self.bbox
    }

    /// Length of the bounding-box diagonal, metres (the scale of the convexity test).
    #[inline]
    pub fn scale(&self) -> f64 {
        (self.bbox.1 - self.bbox.0).norm()
    }

    /// The region as a cell polygon (same corners, CCW).
    pub fn as_polygon(&self) -> ConvexPolygon {
        ConvexPolygon {
            vertices: self.corners.clone(),
        }
    }

    /// The region as a [`LabelledPolygon`] whose edge k carries [`EdgeTag::Region`]`(k)`.
    pub fn as_labelled_polygon(&self) -> LabelledPolygon {
        LabelledPolygon {
            vertices: self.corners.clone(),
            tags: (0..self.corners.len()).map(EdgeTag::Region).collect(),
        }
    }

    /// The closest point of Q to `q` (`q` itself when [`contains`](Self::contains) holds),
    /// metres. Exact closed-form projection on each edge (parry's `Segment` point query).
    pub fn project(&self, q: Vec2) -> Vec2 {
        if self.contains(q) {
            return q;
        }
        let pt = Point2::from(q);
        let n = self.corners.len();
        let mut best = self.corners[0];
        let mut best_d2 = f64::INFINITY;
        for k in 0..n {
            let seg = Segment::new(
                Point2::from(self.corners[k]),
                Point2::from(self.corners[(k + 1) % n]),
            );
            let proj = seg.project_local_point(&pt, true).point.coords;
            let d2 = distance_sq(proj, q);
            if d2 < best_d2 {
                best_d2 = d2;
                best = proj;
            }
        }
        best
    }
}

impl From<&ConvexRegion> for ConvexPolygon {
    fn from(region: &ConvexRegion) -> ConvexPolygon {
        region.as_polygon()
    }
}

/// Area (square metres) and area centroid (metres) of a convex CCW vertex list: a fan of
/// triangles from the first vertex `v0`, `A = Σ cross(a_k, b_k) / 2` and
/// `C = v0 + Σ (a_k + b_k) cross(a_k, b_k) / (3 Σ cross(a_k, b_k))` with `a_k = v_k - v0`,
/// `b_k = v_{k+1} - v0`. A list without positive area gives `(0, vertex mean)` (`(0, 0)` when
/// empty).
fn area_and_centroid(vertices: &[Vec2]) -> (f64, Vec2) {
    let n = vertices.len();
    if n == 0 {
        return (0.0, Vec2::zeros());
    }
    let v0 = vertices[0];
    let (mut c2, mut sx, mut sy) = (0.0, 0.0, 0.0);
    for k in 1..n.saturating_sub(1) {
        let a = vertices[k] - v0;
        let b = vertices[k + 1] - v0;
        let c = cross(a, b);
        c2 += c;
        sx += (a.x + b.x) * c;
        sy += (a.y + b.y) * c;
    }
    if c2 > 0.0 {
        (
            c2 / 2.0,
            Vec2::new(v0.x + sx / (3.0 * c2), v0.y + sy / (3.0 * c2)),
        )
    } else {
        let mean = vertices.iter().fold(Vec2::zeros(), |s, v| s + v) / n as f64;
        (0.0, mean)
    }
}

/// Whether the signed area is positive (false for NaN).
#[inline]
fn has_positive_area(vertices: &[Vec2]) -> bool {
    twice_signed_area(vertices) > 0.0
}

/// Twice the signed (shoelace) area, relative to the first vertex.
fn twice_signed_area(vertices: &[Vec2]) -> f64 {
    let n = vertices.len();
    if n < 3 {
        return 0.0;
    }
    let p0 = vertices[0];
    let mut s = 0.0;
    for k in 1..n - 1 {
        s += cross(vertices[k] - p0, vertices[k + 1] - p0);
    }
    s
}

// ---------------------------------------------------------------------------------------------
// Clipping core
// ---------------------------------------------------------------------------------------------

/// Which constraint produced an edge of a [`LabelledPolygon`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum EdgeTag {
    /// Edge k of the region (`c_k -> c_{k+1}`).
    Region(usize),
    /// The clip whose caller-chosen id this is (the partition uses the robot index).
    Cut(usize),
}

/// What a clip did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum ClipOutcome {
    /// No vertex strictly outside: the polygon is unchanged.
    Unchanged,
    /// No vertex strictly inside (or fewer than 3 vertices left): empty.
    Empty,
    /// The clipped polygon is in the destination buffers.
    Clipped,
}

/// Sutherland–Hodgman against one half-plane.
///
/// Each vertex is classified once as inside (`d < -tol`), on (`|d| <= tol`) or outside
/// (`d > tol`), `d` its signed distance and `tol` from [`clip_tolerance`]. No vertex outside:
/// unchanged. No vertex inside: empty (whatever is left lies within `tol` of the line).
/// Otherwise every edge `a -> b` emits: `a` when `a` is not outside; the crossing point when
/// one end is inside and the other outside (never for an *on* end, so a line through a
/// vertex adds no extra vertex). Tags: an emitted vertex's outgoing edge keeps the source
/// edge's tag, except a vertex after which the boundary runs along the clip line (inside or
/// on `a` followed by outside `b`), which gets `cut`. Consecutive duplicates are merged
/// (keeping the first position and the later outgoing tag); fewer than 3 vertices is empty.
///
/// `TAGGED = false` ignores `src_t` / `dst_t`.
fn clip_core<const TAGGED: bool>(
    src_v: &[Vec2],
    src_t: &[EdgeTag],
    h: &HalfPlane,
    cut: EdgeTag,
    dst_v: &mut Vec<Vec2>,
    dst_t: &mut Vec<EdgeTag>,
) -> ClipOutcome {
    let n = src_v.len();
    if n < 3 {
        return ClipOutcome::Empty;
    }
    // Classification: -1 inside, 0 on, 1 outside.
    let classify = |v: Vec2| -> (f64, i8) {
        let d = h.signed_distance(v);
        let tol = clip_tolerance(h.offset, v);
        let c = if d < -tol {
            -1
        } else if d > tol {
            1
        } else {
            0
        };
        (d, c)
    };
    // Each vertex is classified once (a cell has a few vertices; beyond 32 the second pass
    // classifies again).
    let mut classes = [(0.0f64, 0i8); 32];
    let (mut any_in, mut any_out) = (false, false);
    for (k, &v) in src_v.iter().enumerate() {
        let c = classify(v);
        if k < classes.len() {
            classes[k] = c;
        }
        match c.1 {
            -1 => any_in = true,
            1 => any_out = true,
            _ => {}
        }
    }
    let class_of = |k: usize| {
        if k < classes.len() {
            classes[k]
        } else {
            classify(src_v[k])
        }
    };
    if !any_out {
        return ClipOutcome::Unchanged;
    }
    if !any_in {
        return ClipOutcome::Empty;
    }

    dst_v.clear();
    dst_v.reserve(n + 1); // a clip adds at most one vertex: no reallocation while pushing
    if TAGGED {
        dst_t.clear();
        dst_t.reserve(n + 1);
    }
    let push = |dst_v: &mut Vec<Vec2>, dst_t: &mut Vec<EdgeTag>, v: Vec2, t: EdgeTag| {
        if let Some(&last) = dst_v.last() {
            if near_duplicate(last, v) {
                if TAGGED {
                    if let Some(lt) = dst_t.last_mut() {
                        *lt = t;
                    }
                }
                return;
            }
        }
        dst_v.push(v);
        if TAGGED {
            dst_t.push(t);
        }
    };

    let first = class_of(0);
    let (mut da, mut ca) = first;
    for k in 0..n {
        let kb = if k + 1 == n { 0 } else { k + 1 };
        let a = src_v[k];
        let b = src_v[kb];
        let (db, cb) = if kb == 0 { first } else { class_of(kb) };
        let tag = if TAGGED { src_t[k] } else { cut };
        if ca != 1 {
            if cb == 1 {
                if ca == -1 {
                    push(dst_v, dst_t, a, tag);
                    push(dst_v, dst_t, crossing(a, b, da, db), cut);
                } else {
                    push(dst_v, dst_t, a, cut);
                }
            } else {
                push(dst_v, dst_t, a, tag);
            }
        } else if cb == -1 {
            push(dst_v, dst_t, crossing(a, b, da, db), tag);
        }
        da = db;
        ca = cb;
    }
    // Close the ring: a last vertex equal to the first is dropped (the edge before it now
    // ends at the first vertex and keeps its tag).
    while dst_v.len() >= 2 && near_duplicate(dst_v[dst_v.len() - 1], dst_v[0]) {
        dst_v.pop();
        if TAGGED {
            dst_t.pop();
        }
    }
    if dst_v.len() < 3 {
        dst_v.clear();
        if TAGGED {
            dst_t.clear();
        }
        return ClipOutcome::Empty;
    }
    ClipOutcome::Clipped
}

/// The point where segment `a -> b` crosses the line, from the signed distances `da`, `db`
/// of opposite strict signs: `a + (b - a) · da / (da - db)`.
#[inline]
fn crossing(a: Vec2, b: Vec2, da: f64, db: f64) -> Vec2 {
    let t = (da / (da - db)).clamp(0.0, 1.0);
    Vec2::new(a.x + (b.x - a.x) * t, a.y + (b.y - a.y) * t)
}

// ---------------------------------------------------------------------------------------------
// ConvexPolygon
// ---------------------------------------------------------------------------------------------

/// A convex polygon (possibly empty) produced by clipping; vertices CCW, metres.
///
/// Invariant: either no vertices (empty) or at least 3 vertices with no two consecutive
/// duplicates (except for an all-degenerate polygon built by the caller, which
/// [`is_empty`](Self::is_empty) reports as empty).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ConvexPolygon {
    vertices: Vec<Vec2>,
}

impl ConvexPolygon {
    /// The vertices, counter-clockwise, metres.
    #[inline]
    pub fn vertices(&self) -> &[Vec2] {
        &self.vertices
    }

    /// Consumes the polygon, returning its CCW vertices.
    #[inline]
    pub fn into_vertices(self) -> Vec<Vec2> {
        self.vertices
    }

    /// True when there are fewer than 3 vertices or the signed area is not positive.
    pub fn is_empty(&self) -> bool {
        self.vertices.len() < 3 || !has_positive_area(&self.vertices)
    }

    /// The part inside `h` (see [`clip_in_place`](Self::clip_in_place)).
    pub fn clip(&self, h: &HalfPlane) -> ConvexPolygon {
        let mut out = self.clone();
        let mut scratch = Vec::with_capacity(self.vertices.len() + 1);
        out.clip_in_place(h, &mut scratch);
        out
    }

    /// Keeps the part inside `h`, reusing `scratch` (no allocation when its capacity
    /// suffices: at most one vertex more than the polygon has).
    ///
    /// Robust on degenerate input: a vertex within [`EPS_CLIP`] (relative) of the line counts
    /// as on it, so a line through a vertex adds no duplicate; a polygon that only touches the
    /// line is unchanged (from inside) or empty (from outside); the output is CCW without
    /// consecutive duplicates, or empty. A NaN half-plane leaves the polygon unchanged.
    pub fn clip_in_place(&mut self, h: &HalfPlane, scratch: &mut Vec<Vec2>) {
        let mut no_tags = Vec::new();
        match clip_core::<false>(
            &self.vertices,
            &[],
            h,
            EdgeTag::Cut(0),
            scratch,
            &mut no_tags,
        ) {
            ClipOutcome::Unchanged => {}
            ClipOutcome::Empty => self.vertices.clear(),
            ClipOutcome::Clipped => std::mem::swap(&mut self.vertices, scratch),
        }
    }

    /// Area, square metres (0 when empty).
    pub fn area(&self) -> f64 {
        if self.is_empty() {
            return 0.0;
        }
        area_and_centroid(&self.vertices).0
    }

    /// Area centroid, metres; `None` when empty.
    pub fn centroid(&self) -> Option<Vec2> {
        if self.is_empty() {
            return None;
        }
        Some(area_and_centroid(&self.vertices).1)
    }

    /// Inside test with tolerance `eps` metres: `cross(b - a, q - a) >= -eps * |b - a|` for
    /// every edge `a -> b` (the formula of [`ConvexRegion::contains`]). False when empty.
    pub fn contains(&self, q: Vec2, eps: f64) -> bool {
        if self.is_empty() {
            return false;
        }
        let n = self.vertices.len();
        for k in 0..n {
            let a = self.vertices[k];
            let b = self.vertices[(k + 1) % n];
            let u = Vec2::new(b.x - a.x, b.y - a.y);
            let len = (u.x * u.x + u.y * u.y).sqrt();
            let c = u.x * (q.y - a.y) - u.y * (q.x - a.x);
            if c.is_nan() || c < -eps * len {
                return false;
            }
        }
        true
    }

    /// Largest squared distance from `p` to a vertex, square metres (0 when there are no
    /// vertices).
    #[inline]
    pub fn max_distance_sq(&self, p: Vec2) -> f64 {
        max_distance_sq(&self.vertices, p)
    }

    /// An interval `[x0, x1]` that contains the polygon's intersection with the horizontal
    /// line at `y` (`None` when the line misses it). Edges nearly parallel to the line,
    /// whose crossing point is ill-conditioned, contribute both their end points, so the
    /// interval may be a little wider than the exact one, never narrower.
    pub fn span_at(&self, y: f64) -> Option<(f64, f64)> {
        let n = self.vertices.len();
        let (mut x0, mut x1) = (f64::INFINITY, f64::NEG_INFINITY);
        for k in 0..n {
            let (a, b) = (self.vertices[k], self.vertices[(k + 1) % n]);
            let (lo, hi) = if a.y <= b.y { (a, b) } else { (b, a) };
            if y < lo.y || y > hi.y {
                continue;
            }
            let dy = hi.y - lo.y;
            if dy <= 1e-9 * (1.0 + (hi.x - lo.x).abs()) {
                x0 = x0.min(lo.x.min(hi.x));
                x1 = x1.max(lo.x.max(hi.x));
            } else {
                let x = lo.x + (y - lo.y) * (hi.x - lo.x) / dy;
                x0 = x0.min(x);
                x1 = x1.max(x);
            }
        }
        (x0 <= x1).then_some((x0, x1))
    }
}

/// The largest `distance_sq(v, p)` over `vertices`, 0 when empty; NaN distances are
/// ignored (as with `f64::max`, but a plain compare is cheaper than its NaN handling: this
/// runs after every clip of the partition).
#[inline]
fn max_distance_sq(vertices: &[Vec2], p: Vec2) -> f64 {
    let mut m = 0.0;
    for v in vertices {
        let d = distance_sq(*v, p);
        if d > m {
            m = d;
        }
    }
    m
}

// ---------------------------------------------------------------------------------------------
// LabelledPolygon
// ---------------------------------------------------------------------------------------------

/// A convex polygon that remembers which constraint produced each edge: `tags()[k]` is the
/// tag of edge `vertices()[k] -> vertices()[k + 1]`. Built from a region with
/// [`ConvexRegion::as_labelled_polygon`]; the Voronoi partition uses it to find neighbours.
#[derive(Debug, Default, PartialEq)]
pub struct LabelledPolygon {
    vertices: Vec<Vec2>,
    tags: Vec<EdgeTag>,
}

impl Clone for LabelledPolygon {
    fn clone(&self) -> LabelledPolygon {
        LabelledPolygon {
            vertices: self.vertices.clone(),
            tags: self.tags.clone(),
        }
    }

    /// Copies into the existing buffers. (`#[derive(Clone)]` would make this
    /// `*self = source.clone()`, a fresh allocation: the partition resets its working polygon
    /// to the region for every cell, and the clip scratch it swaps with would then start
    /// small again and grow on every cell.)
    fn clone_from(&mut self, source: &LabelledPolygon) {
        self.vertices.clone_from(&source.vertices);
        self.tags.clone_from(&source.tags);
    }
}

/// Reusable buffers for [`LabelledPolygon::clip_in_place`].
#[derive(Clone, Debug, Default)]
pub struct LabelledScratch {
    vertices: Vec<Vec2>,
    tags: Vec<EdgeTag>,
}

impl LabelledPolygon {
    /// The vertices, counter-clockwise, metres.
    #[inline]
    pub fn vertices(&self) -> &[Vec2] {
        &self.vertices
    }

    /// The tag of each edge (`k -> k + 1`).
    #[inline]
    pub fn tags(&self) -> &[EdgeTag] {
        &self.tags
    }

    /// True when there are fewer than 3 vertices or the signed area is not positive.
    pub fn is_empty(&self) -> bool {
        self.vertices.len() < 3 || !has_positive_area(&self.vertices)
    }

    /// Keeps the part inside `h`; edges along the clip line get `EdgeTag::Cut(id)`. Same
    /// rules as [`ConvexPolygon::clip_in_place`]. Returns whether the polygon changed.
    pub fn clip_in_place(
        &mut self,
        h: &HalfPlane,
        id: usize,
        scratch: &mut LabelledScratch,
    ) -> bool {
        match clip_core::<true>(
            &self.vertices,
            &self.tags,
            h,
            EdgeTag::Cut(id),
            &mut scratch.vertices,
            &mut scratch.tags,
        ) {
            ClipOutcome::Unchanged => false,
            ClipOutcome::Empty => {
                self.vertices.clear();
                self.tags.clear();
                true
            }
            ClipOutcome::Clipped => {
                std::mem::swap(&mut self.vertices, &mut scratch.vertices);
                std::mem::swap(&mut self.tags, &mut scratch.tags);
                true
            }
        }
    }

    /// Largest squared distance from `p` to a vertex, square metres (0 when empty).
    #[inline]
    pub fn max_distance_sq(&self, p: Vec2) -> f64 {
        max_distance_sq(&self.vertices, p)
    }

    /// The polygon without tags (copies the vertices).
    pub fn to_polygon(&self) -> ConvexPolygon {
        ConvexPolygon {
            vertices: self.vertices.clone(),
        }
    }

    /// Splits into the plain polygon and the tags.
    pub fn into_parts(self) -> (ConvexPolygon, Vec<EdgeTag>) {
        (
            ConvexPolygon {
                vertices: self.vertices,
            },
            self.tags,
        )
    }
}

// ---------------------------------------------------------------------------------------------
// LabelledClipper
// ---------------------------------------------------------------------------------------------

/// Vertices a [`LabelledClipper`] holds inline (a Voronoi cell has about 6; regions and cells
/// with more spill to heap buffers).
pub const INLINE_VERTICES: usize = 32;

/// A labelled polygon of at most [`INLINE_VERTICES`] vertices in fixed arrays.
#[derive(Clone, Copy, Debug)]
struct InlineLabelled {
    len: usize,
    vertices: [Vec2; INLINE_VERTICES],
    tags: [EdgeTag; INLINE_VERTICES],
}

impl Default for InlineLabelled {
    fn default() -> InlineLabelled {
        InlineLabelled {
            len: 0,
            vertices: [Vec2::zeros(); INLINE_VERTICES],
            tags: [EdgeTag::Region(0); INLINE_VERTICES],
        }
    }
}

impl InlineLabelled {
    /// Appends with the duplicate merge of [`clip_core`]: a vertex within [`EPS_CLIP`] of the
    /// last one is dropped and the last one takes its outgoing tag. False (and nothing
    /// changed) when the arrays are full.
    #[inline(always)]
    fn push(&mut self, v: Vec2, t: EdgeTag) -> bool {
        let m = self.len;
        if m > 0 && near_duplicate(self.vertices[m - 1], v) {
            self.tags[m - 1] = t;
            return true;
        }
        if m == INLINE_VERTICES {
            return false;
        }
        self.vertices[m] = v;
        self.tags[m] = t;
        self.len = m + 1;
        true
    }
}

/// [`clip_core`]`::<true>` from `src` into `dst`, bit for bit the same vertices, tags and
/// outcome, on fixed arrays: no allocation, no capacity checks, and the classification kept
/// in stack arrays. `None` when the output would not fit (`dst` is then
/// garbage and `src` untouched, so the caller can redo the clip on heap buffers).
fn clip_inline(
    src: &InlineLabelled,
    h: &HalfPlane,
    cut: EdgeTag,
    dst: &mut InlineLabelled,
) -> Option<ClipOutcome> {
    let n = src.len;
    if n < 3 {
        return Some(ClipOutcome::Empty);
    }
    let vs = &src.vertices[..n];
    let mut dist = [0.0f64; INLINE_VERTICES];
    let mut class = [0i8; INLINE_VERTICES];
    let (mut any_in, mut any_out) = (false, false);
    for (k, &v) in vs.iter().enumerate() {
        let d = h.signed_distance(v);
        let tol = clip_tolerance(h.offset, v);
        let inside = d < -tol;
        let outside = d > tol;
        any_in |= inside;
        any_out |= outside;
        dist[k] = d;
        class[k] = outside as i8 - inside as i8;
    }
    if !any_out {
        return Some(ClipOutcome::Unchanged);
    }
    if !any_in {
        return Some(ClipOutcome::Empty);
    }
    dst.len = 0;
    let (mut da, mut ca) = (dist[0], class[0]);
    for k in 0..n {
        let kb = if k + 1 == n { 0 } else { k + 1 };
        let (a, b) = (vs[k], vs[kb]);
        let (db, cb) = (dist[kb], class[kb]);
        let tag = src.tags[k];
        let fits = if ca != 1 {
            if cb == 1 {
                if ca == -1 {
                    dst.push(a, tag) && dst.push(crossing(a, b, da, db), cut)
                } else {
                    dst.push(a, cut)
                }
            } else {
                dst.push(a, tag)
            }
        } else if cb == -1 {
            dst.push(crossing(a, b, da, db), tag)
        } else {
            true
        };
        if !fits {
            return None;
        }
        da = db;
        ca = cb;
    }
    while dst.len >= 2 && near_duplicate(dst.vertices[dst.len - 1], dst.vertices[0]) {
        dst.len -= 1;
    }
    if dst.len < 3 {
        dst.len = 0;
        return Some(ClipOutcome::Empty);
    }
    Some(ClipOutcome::Clipped)
}

/// One [`LabelledPolygon`] clipped by many half-planes in turn (the Voronoi partition's
/// working cell), with exactly the results of [`LabelledPolygon::clip_in_place`].
///
/// Polygons of up to [`INLINE_VERTICES`] vertices live in two fixed arrays, each clip reading
/// one and writing the other (no allocation, no buffer swap, no capacity checks); a larger
/// start polygon, or a clip whose result would not fit, moves the polygon to heap buffers
/// for the rest of the sequence. Reuse one clipper (it holds about 2 KiB) for many polygons.
#[derive(Clone, Debug, Default)]
pub struct LabelledClipper {
    inline: [InlineLabelled; 2],
    /// Which of `inline` holds the polygon.
    current: usize,
    /// The polygon is in `heap`, not in `inline`.
    spilled: bool,
    heap: LabelledPolygon,
    heap_scratch: LabelledScratch,
}

impl LabelledClipper {
    /// Starts over from `start` (copied; no allocation while it fits inline).
    pub fn reset(&mut self, start: &LabelledPolygon) {
        let n = start.vertices.len();
        if n <= INLINE_VERTICES {
            let buf = &mut self.inline[0];
            buf.vertices[..n].copy_from_slice(&start.vertices);
            buf.tags[..n].copy_from_slice(&start.tags);
            buf.len = n;
            self.current = 0;
            self.spilled = false;
        } else {
            self.heap.clone_from(start);
            self.spilled = true;
        }
    }

    /// The vertices, counter-clockwise, metres.
    #[inline]
    pub fn vertices(&self) -> &[Vec2] {
        if self.spilled {
            &self.heap.vertices
        } else {
            let buf = &self.inline[self.current];
            &buf.vertices[..buf.len]
        }
    }

    /// The tag of each edge (`k -> k + 1`).
    #[inline]
    pub fn tags(&self) -> &[EdgeTag] {
        if self.spilled {
            &self.heap.tags
        } else {
            let buf = &self.inline[self.current];
            &buf.tags[..buf.len]
        }
    }

    /// True when there are fewer than 3 vertices or the signed area is not positive.
    pub fn is_empty(&self) -> bool {
        let vs = self.vertices();
        vs.len() < 3 || !has_positive_area(vs)
    }

    /// Largest squared distance from `p` to a vertex, square metres (0 when empty).
    #[inline]
    pub fn max_distance_sq(&self, p: Vec2) -> f64 {
        max_distance_sq(self.vertices(), p)
    }

    /// [`LabelledPolygon::clip_in_place`] (same rules, same result): keeps the part inside
    /// `h`, edges along the clip line tagged `EdgeTag::Cut(id)`. Returns whether the polygon
    /// changed.
    pub fn clip(&mut self, h: &HalfPlane, id: usize) -> bool {
        if !self.spilled {
            let [a, b] = &mut self.inline;
            let (src, dst) = if self.current == 0 { (a, b) } else { (b, a) };
            match clip_inline(src, h, EdgeTag::Cut(id), dst) {
                Some(ClipOutcome::Unchanged) => return false,
                Some(ClipOutcome::Empty) => {
                    src.len = 0;
                    return true;
                }
                Some(ClipOutcome::Clipped) => {
                    self.current = 1 - self.current;
                    return true;
                }
                None => {
                    // Too many vertices for the arrays: continue on the heap.
                    self.heap.vertices.clear();
                    self.heap
                        .vertices
                        .extend_from_slice(&src.vertices[..src.len]);
                    self.heap.tags.clear();
                    self.heap.tags.extend_from_slice(&src.tags[..src.len]);
                    self.spilled = true;
                }
            }
        }
        self.heap.clip_in_place(h, id, &mut self.heap_scratch)
    }

    /// The polygon without tags (copies the vertices).
    pub fn to_polygon(&self) -> ConvexPolygon {
        ConvexPolygon {
            vertices: self.vertices().to_vec(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crossing_of_a_line_through_a_vertex_adds_no_vertex() {
        let sq = ConvexRegion::new(&[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
            .unwrap()
            .as_labelled_polygon();
        // Diagonal x + y <= 1 through corners (1,0) and (0,1).
        let n = Vec2::new(1.0, 1.0) / 2f64.sqrt();
        let h = HalfPlane {
            normal: n,
            offset: n.x,
        };
        let mut p = sq.clone();
        let mut s = LabelledScratch::default();
        assert!(p.clip_in_place(&h, 7, &mut s));
        assert_eq!(p.vertices().len(), 3);
        assert_eq!(
            p.tags(),
            &[EdgeTag::Region(0), EdgeTag::Cut(7), EdgeTag::Region(3)]
        );
    }
}
