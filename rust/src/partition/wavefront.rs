//! Any-angle multi-source labelling of a grid by casting cones of sight from *roots*, the
//! robots and the convex obstacle corners, in the order of the roots' path lengths (a
//! Dijkstra over roots, each root's visible region swept row by row as in recursive shadow
//! casting): the geodesic partition's labelling around corners (`docs/algorithm.md`
//! section 11).
//!
//! Grid units throughout: cell `(x, y)` is the square `[x, x + 1] x [y, y + 1]`, its centre
//! `(x + 0.5, y + 0.5)`. A cell's label is `g(root) + |root - centre|` for the best root
//! that sees its centre; a corner root's `g` is the best such length to its own point, and
//! it casts only into the shadow it bends around (from the extension of its incoming
//! segment to the face of its obstacle cell). A sweep stops behind occluding cells (by the
//! touching rules of `docs/algorithm.md` section 10: a line through the inside of an
//! occluding cell, through the point between two diagonal ones or along the edge of two is
//! blocked) and behind cells whose label is shorter than the root's by more than a cell's
//! diagonal: no shortest path from the root passes through such a cell (every point of it
//! has a shorter path through its centre), so the sweep loses nothing there.

use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::f64::consts::{FRAC_PI_4, PI};

use crate::geometry::Vec2;
use crate::sensing::segment_clear;

/// Cell kind bits of [`Wavefront::label`]'s `kinds`.
pub(crate) mod kind {
    /// Blocks sight (an obstacle, an unknown cell with paths through known space only,
    /// and every cell off the grid).
    pub const OCCLUDES: u8 = 1;
    /// An occluding cell that is a path's end: labelled where a root sees its centre, but
    /// no path goes on through it.
    pub const END: u8 = 2;
    /// Labelled before ([`Wavefront::fix`]), exactly: never relabelled (it still stops the
    /// sweeps it dominates).
    pub const FIXED: u8 = 4;
}

/// A cell whose label is shorter than a root's by more than this stops the root's sweep.
const MARGIN: f64 = std::f64::consts::SQRT_2 + 1e-6;
/// No root, no robot.
pub(crate) const NONE: u32 = u32::MAX;
/// Roots cast between two looks at [`crate::cancel::requested`].
const CANCEL_EVERY: usize = 64;

/// A root: a robot, or the apex off a convex corner.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Root {
    /// Position, grid units.
    pub x: f64,
    pub y: f64,
    /// Length of the best path to it, grid units.
    pub g: f64,
    /// The robot at the path's start.
    pub owner: u32,
    /// The previous root of that path (`NONE` for a robot).
    pub parent: u32,
    /// The grid point of a corner root.
    pub point: (i64, i64),
    pub robot: bool,
    /// The directions it casts into, counter-clockwise from `lo` to `hi` (radians).
    lo: f64,
    hi: f64,
    done: bool,
}

/// The labeller; reuse it across updates to keep its buffers.
#[derive(Clone, Debug, Default)]
pub(crate) struct Wavefront {
    nx: usize,
    ny: usize,
    /// How far a corner root sits off its grid point along each axis, into the free cell
    /// diagonally opposite the occluding one (grid units, at most about half a cell).
    offset: f64,
    kinds: Vec<u8>,
    /// Per robot, its rank: exact ties of length go to the smaller.
    rank: Vec<u32>,
    /// Per cell: path length (grid units, `INFINITY` where nothing reaches), owner, root.
    pub length: Vec<f64>,
    pub owner: Vec<u32>,
    pub root: Vec<u32>,
    pub roots: Vec<Root>,
    corner_root: Vec<u32>,
    heap: BinaryHeap<Reverse<(u64, u32)>>,
    intervals: Vec<(f64, f64)>,
    next: Vec<(f64, f64)>,
    blocked: Vec<(f64, f64)>,
    corners: Vec<(i64, i64)>,
    /// Roots cast in the current labelling.
    roots_cast: usize,
}

/// The four sweep frames: up, left, down, right. A frame maps grid coordinates to `(a, b)`,
/// `b` growing away from the root along the frame's axis; its sweep covers the directions
/// with `|a| <= b`.
#[inline]
fn to_frame(f: u8, x: f64, y: f64) -> (f64, f64) {
    match f {
        0 => (x, y),
        1 => (y, -x),
        2 => (x, -y),
        _ => (y, x),
    }
}

/// The grid cell of frame cell `(p, k)` (the square `[p, p + 1] x [k, k + 1]` of the frame).
#[inline]
fn cell_of(f: u8, p: i64, k: i64) -> (i64, i64) {
    match f {
        0 => (p, k),
        1 => (-k - 1, p),
        2 => (p, -k - 1),
        _ => (k, p),
    }
}

/// The grid point of frame point `(pa, pb)`.
#[inline]
fn point_of(f: u8, pa: i64, pb: i64) -> (i64, i64) {
    match f {
        0 => (pa, pb),
        1 => (-pb, pa),
        2 => (pa, -pb),
        _ => (pb, pa),
    }
}

impl Wavefront {
    #[inline]
    fn occludes(&self, x: i64, y: i64) -> bool {
        x < 0
            || y < 0
            || x >= self.nx as i64
            || y >= self.ny as i64
            || self.kinds[y as usize * self.nx + x as usize] & kind::OCCLUDES != 0
    }

    /// Starts a labelling of an `nx` x `ny` grid: no cell labelled.
    pub fn reset(&mut self, nx: usize, ny: usize) {
        self.nx = nx;
        self.ny = ny;
        self.length.clear();
        self.length.resize(nx * ny, f64::INFINITY);
        self.owner.clear();
        self.owner.resize(nx * ny, NONE);
        self.root.clear();
        self.root.resize(nx * ny, NONE);
    }

    /// Gives cell `c` its final label (grid units) before [`Self::label`] (mark it
    /// [`kind::FIXED`] there).
    #[inline]
    pub fn fix(&mut self, c: usize, length: f64, owner: u32) {
        self.length[c] = length;
        self.owner[c] = owner;
    }

    /// Labels the cells of the grid of [`Self::reset`] (`kinds[y * nx + x]`, bits of
    /// [`kind`]) from `robots` (grid units; exact ties of length to the smaller `rank`),
    /// with corner roots `offset` off their grid points. Returns false where cancelled
    /// ([`crate::cancel`]): then the labels are partial.
    pub fn label(
        &mut self,
        kinds: &[u8],
        robots: &[(f64, f64)],
        rank: &[u32],
        offset: f64,
    ) -> bool {
        assert_eq!(kinds.len(), self.nx * self.ny);
        self.kinds.clear();
        self.kinds.extend_from_slice(kinds);
        self.rank.clear();
        self.rank.extend_from_slice(rank);
        self.offset = offset;
        self.corner_root.clear();
        self.corner_root.resize((self.nx + 1) * (self.ny + 1), NONE);
        self.roots.clear();
        self.heap.clear();
        self.roots_cast = 0;
        for (i, &(x, y)) in robots.iter().enumerate() {
            let inside = x.is_finite()
                && y.is_finite()
                && !self.occludes(x.floor() as i64, y.floor() as i64);
            if !inside {
                continue;
            }
            let id = self.roots.len() as u32;
            self.roots.push(Root {
                x,
                y,
                g: 0.0,
                owner: i as u32,
                parent: NONE,
                point: (0, 0),
                robot: true,
                lo: 0.0,
                hi: 2.0 * PI,
                done: false,
            });
            self.heap.push(Reverse((0f64.to_bits(), id)));
        }
        while let Some(Reverse((bits, id))) = self.heap.pop() {
            let r = self.roots[id as usize];
            if r.done || r.g.to_bits() != bits {
                continue;
            }
            self.roots[id as usize].done = true;
            self.roots_cast += 1;
            if self.roots_cast % CANCEL_EVERY == 0 && crate::cancel::requested() {
                return false;
            }
            for f in 0..4u8 {
                if let Some((s0, s1)) = frame_slopes(&r, f) {
                    self.cast(id, f, s0, s1);
                }
            }
        }
        true
    }

    /// Whether the segment from root `r` to the centre of cell `(x, y)` passes no occluding
    /// cell (the touching rules of [`crate::sensing::segment_clear`]; the cell itself not
    /// tested).
    fn sees_centre(&self, r: &Root, x: i64, y: i64) -> bool {
        let from = Vec2::new(r.x, r.y);
        let to = Vec2::new(x as f64 + 0.5, y as f64 + 0.5);
        segment_clear(from, to, false, &|x, y| self.occludes(x, y))
    }

    /// Whether robot `a` takes an exact tie from robot `b` (`NONE`: no robot).
    #[inline]
    fn before(&self, a: u32, b: u32) -> bool {
        let rank = |o: u32| self.rank.get(o as usize).copied().unwrap_or(u32::MAX);
        rank(a) < rank(b)
    }

    fn cast(&mut self, id: u32, f: u8, s_lo: f64, s_hi: f64) {
        let r = self.roots[id as usize];
        let (oa, ob) = to_frame(f, r.x, r.y);
        let (width, k_end) = match f {
            0 => (self.nx as i64, self.ny as i64),
            1 => (self.ny as i64, 0),
            2 => (self.nx as i64, 0),
            _ => (self.ny as i64, self.nx as i64),
        };
        let mut intervals = std::mem::take(&mut self.intervals);
        let mut next = std::mem::take(&mut self.next);
        let mut blocked = std::mem::take(&mut self.blocked);
        let mut corners = std::mem::take(&mut self.corners);
        intervals.clear();
        intervals.push((s_lo, s_hi));
        let mut k = ob.floor() as i64;
        while k < k_end && !intervals.is_empty() {
            let partial = (k as f64) < ob;
            let yb = (k as f64 - ob).max(0.0);
            let yt = (k + 1) as f64 - ob;
            let cy = k as f64 + 0.5 - ob;
            next.clear();
            for &(s0, s1) in intervals.iter() {
                blocked.clear();
                corners.clear();
                let lo_x = oa + (s0 * yb).min(s0 * yt);
                let hi_x = oa + (s1 * yb).max(s1 * yt);
                // Widened by a few corner offsets: a corner whose offset point is in the
                // cone has its occluding cell within two offsets of the band's sweep.
                let q0 = (lo_x - 3.0 * self.offset).floor() as i64;
                let q1 = (hi_x + 3.0 * self.offset).ceil() as i64 - 1;
                if q0 < 0 {
                    blocked.push((f64::NEG_INFINITY, -oa / yt));
                }
                // Runs of blocking cells (occluding, or dominated), and of occluding ones.
                let mut run: Option<(i64, i64)> = None;
                let mut occ_run: Option<(i64, i64)> = None;
                for p in q0.max(0)..=q1.min(width - 1) {
                    let (x, y) = cell_of(f, p, k);
                    let c = y as usize * self.nx + x as usize;
                    let kind = self.kinds[c];
                    let occludes = kind & kind::OCCLUDES != 0;
                    if occludes {
                        occ_run = Some(match occ_run {
                            Some((a, _)) => (a, p),
                            None => (p, p),
                        });
                    } else if let Some(o) = occ_run.take() {
                        corners.push(o);
                    }
                    let mut blocking = occludes;
                    // (A root exactly at the centre, `cy` 0 in every frame: seen.)
                    let at_centre = cy == 0.0 && p as f64 + 0.5 == oa;
                    if (cy > 0.0 || at_centre) && (!occludes || kind & kind::END != 0) {
                        let sc = (p as f64 + 0.5 - oa) / cy;
                        // (On an interval's end, to rounding, the line may pass exactly
                        // between two diagonal occluding cells: walked.)
                        let seen = at_centre
                            || match within(sc, (s0, s1)) {
                                Within::Inside => true,
                                Within::OnEnd => self.sees_centre(&r, x, y),
                                Within::Outside => false,
                            };
                        if seen {
                            let dx = x as f64 + 0.5 - r.x;
                            let dy = y as f64 + 0.5 - r.y;
                            let d = r.g + (dx * dx + dy * dy).sqrt();
                            let l = self.length[c];
                            if kind & kind::FIXED == 0
                                && (d < l || (d == l && self.before(r.owner, self.owner[c])))
                            {
                                self.length[c] = d;
                                self.owner[c] = r.owner;
                                self.root[c] = id;
                            } else if l < d - MARGIN {
                                blocking = true;
                            }
                        }
                    }
                    if blocking {
                        run = Some(match run {
                            Some((a, _)) => (a, p),
                            None => (p, p),
                        });
                    } else if let Some((a, b)) = run.take() {
                        blocked.push(run_slopes(a, b, oa, yb, yt));
                    }
                }
                if let Some(o) = occ_run.take() {
                    corners.push(o);
                }
                if let Some((a, b)) = run.take() {
                    blocked.push(run_slopes(a, b, oa, yb, yt));
                }
                if q1 >= width {
                    blocked.push(((width as f64 - oa) / yt, f64::INFINITY));
                }
                // Corners of this band's occluding runs the root sees before the band
                // (bottom corners), then the sub-intervals the band leaves open.
                let start = next.len();
                subtract(s0, s1, &blocked, &mut next);
                for &(a, b) in corners.iter() {
                    let min_corner = if a as f64 - oa >= 0.0 {
                        (a, k + 1)
                    } else {
                        (a, k)
                    };
                    let max_corner = if (b + 1) as f64 - oa >= 0.0 {
                        (b + 1, k)
                    } else {
                        (b + 1, k + 1)
                    };
                    for (pa, pb) in [min_corner, max_corner] {
                        if partial && pb == k {
                            continue;
                        }
                        self.try_corner(id, &r, f, (pa, pb), (oa, ob), (s0, s1), &next[start..]);
                    }
                }
            }
            std::mem::swap(&mut intervals, &mut next);
            k += 1;
        }
        self.intervals = intervals;
        self.next = next;
        self.blocked = blocked;
        self.corners = corners;
    }

    /// Offers the frame point `(pa, pb)`, a silhouette corner of an occluding run, as a
    /// root bent at from root `id`, if it is a convex corner the root sees.
    /// `(oa, ob)` is the root in the frame; `before` the interval of slopes the root sees
    /// up to the band, `after` those it sees past it.
    #[allow(clippy::too_many_arguments)]
    fn try_corner(
        &mut self,
        id: u32,
        r: &Root,
        f: u8,
        (pa, pb): (i64, i64),
        (oa, ob): (f64, f64),
        before: (f64, f64),
        after: &[(f64, f64)],
    ) {
        let (gx, gy) = point_of(f, pa, pb);
        if gx <= 0 || gy <= 0 || gx >= self.nx as i64 || gy >= self.ny as i64 {
            return;
        }
        let around = [(gx - 1, gy - 1), (gx, gy - 1), (gx - 1, gy), (gx, gy)];
        let mut the = None;
        for &(x, y) in &around {
            if self.occludes(x, y) {
                if the.is_some() {
                    return;
                }
                the = Some((x, y));
            }
        }
        let Some((cx, cy)) = the else { return };
        let sx = if cx == gx - 1 { 1.0 } else { -1.0 };
        let sy = if cy == gy - 1 { 1.0 } else { -1.0 };
        let wx = gx as f64 + sx * self.offset;
        let wy = gy as f64 + sy * self.offset;
        let (wa, wb) = to_frame(f, wx, wy);
        if wb - ob <= 0.0 {
            return;
        }
        let s = (wa - oa) / (wb - ob);
        let seen = if wb < pb as f64 {
            within(s, before)
        } else {
            after
                .iter()
                .map(|&i| within(s, i))
                .max()
                .unwrap_or(Within::Outside)
        };
        // (As for a cell: on an interval's end, walked.)
        let clear = || {
            let (from, to) = (Vec2::new(r.x, r.y), Vec2::new(wx, wy));
            segment_clear(from, to, true, &|x, y| self.occludes(x, y))
        };
        match seen {
            Within::Inside => {}
            Within::OnEnd if clear() => {}
            _ => return,
        }
        let (ex, ey) = (wx - r.x, wy - r.y);
        let d = r.g + (ex * ex + ey * ey).sqrt();
        let index = gy as usize * (self.nx + 1) + gx as usize;
        let mut w = self.corner_root[index];
        if w == NONE {
            w = self.roots.len() as u32;
            self.corner_root[index] = w;
            self.roots.push(Root {
                x: wx,
                y: wy,
                g: f64::INFINITY,
                owner: NONE,
                parent: NONE,
                point: (gx, gy),
                robot: false,
                lo: 0.0,
                hi: 0.0,
                done: false,
            });
        }
        let root = self.roots[w as usize];
        // (A root is cast once: an offer after that is longer, bar rounding.)
        if root.done || !(d < root.g || (d == root.g && self.before(r.owner, root.owner))) {
            return;
        }
        // The shadow it bends around: from the incoming direction, turning toward the
        // occluding cell, to that cell's face.
        let (ox, oy) = (-sx, -sy);
        let turn = ex * oy - ey * ox;
        if turn == 0.0 {
            return;
        }
        // Faces from the grid point: (ox, 0) and (0, oy); the bound is the one the turn
        // reaches first (cross(face, toward the cell) of the turn's sign).
        let ext = ey.atan2(ex);
        let face_x = (ox * oy > 0.0) == (turn > 0.0);
        let face = if face_x {
            0.0f64.atan2(ox)
        } else {
            oy.atan2(0.0)
        };
        let (lo, hi) = if turn > 0.0 {
            (ext, unwrap_after(face, ext))
        } else {
            (face, unwrap_after(ext, face))
        };
        self.roots[w as usize] = Root {
            g: d,
            owner: r.owner,
            parent: id,
            lo: lo - 1e-9,
            hi: hi + 1e-9,
            ..root
        };
        self.heap.push(Reverse((d.to_bits(), w)));
    }
}

/// Where a slope lies in a closed interval of slopes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Within {
    Outside,
    /// On one of its ends to rounding: the sweep's arithmetic cannot tell, a walk decides.
    OnEnd,
    Inside,
}

/// Where slope `s` lies in `[lo, hi]`.
#[inline]
fn within(s: f64, (lo, hi): (f64, f64)) -> Within {
    // Far below the frames' overlap (1e-9), far above the rounding of a slope.
    const ROUNDING: f64 = 1e-11;
    let tol = ROUNDING * (1.0 + s.abs());
    if s > lo + tol && s < hi - tol {
        Within::Inside
    } else if s >= lo - tol && s <= hi + tol {
        Within::OnEnd
    } else {
        Within::Outside
    }
}

/// `angle` shifted by whole turns to lie in `[base, base + 2 pi)`.
fn unwrap_after(angle: f64, base: f64) -> f64 {
    let mut a = angle;
    while a < base {
        a += 2.0 * PI;
    }
    while a >= base + 2.0 * PI {
        a -= 2.0 * PI;
    }
    a
}

/// The open interval of slopes through the inside of the run of cells `a..=b` of a band
/// `yb..yt` above the root (frame coordinates relative to the root's `oa`).
#[inline]
fn run_slopes(a: i64, b: i64, oa: f64, yb: f64, yt: f64) -> (f64, f64) {
    let left = a as f64 - oa;
    let right = (b + 1) as f64 - oa;
    let lo = if left >= 0.0 {
        left / yt
    } else if yb > 0.0 {
        left / yb
    } else {
        f64::NEG_INFINITY
    };
    let hi = if right <= 0.0 {
        right / yt
    } else if yb > 0.0 {
        right / yb
    } else {
        f64::INFINITY
    };
    (lo, hi)
}

/// Appends to `out` the closed sub-intervals of `[s0, s1]` outside the open intervals
/// `blocked` (sorted by their lower ends); single points are dropped (a line through
/// them passes between two blocking cells).
fn subtract(s0: f64, s1: f64, blocked: &[(f64, f64)], out: &mut Vec<(f64, f64)>) {
    let mut lo = s0;
    for &(a, b) in blocked {
        if b <= lo {
            continue;
        }
        if a >= s1 {
            break;
        }
        if a > lo {
            out.push((lo, a));
        }
        lo = lo.max(b);
        if lo >= s1 {
            return;
        }
    }
    if s1 > lo {
        out.push((lo, s1));
    }
}

/// The slopes of frame `f` a root casts into: its directions within the frame's quarter.
fn frame_slopes(r: &Root, f: u8) -> Option<(f64, f64)> {
    // The frames overlap by a hair, so that a direction on the line between two of them
    // (a corner exactly diagonal from a root) is in one whatever the rounding.
    const EDGE: f64 = 1.0 + 1e-9;
    if r.robot {
        return Some((-EDGE, EDGE));
    }
    let flo = FRAC_PI_4 + f as f64 * 0.5 * PI;
    let fhi = flo + 0.5 * PI;
    let mut best: Option<(f64, f64)> = None;
    for m in -2..=2 {
        let shift = m as f64 * 2.0 * PI;
        let lo = r.lo.max(flo + shift);
        let hi = r.hi.min(fhi + shift);
        if hi > lo {
            let (a0, b0) = to_frame(f, lo.cos(), lo.sin());
            let (a1, b1) = to_frame(f, hi.cos(), hi.sin());
            let (s0, s1) = (a0 / b0, a1 / b1);
            let (s0, s1) = (s0.min(s1).max(-EDGE), s0.max(s1).min(EDGE));
            best = Some(match best {
                Some((x, y)) => (x.min(s0), y.max(s1)),
                None => (s0, s1),
            });
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    fn labelled(nx: usize, ny: usize, kinds: &[u8], robots: &[(f64, f64)]) -> Wavefront {
        let mut w = Wavefront::default();
        w.reset(nx, ny);
        let rank: Vec<u32> = (0..robots.len() as u32).collect();
        assert!(w.label(kinds, robots, &rank, 1e-3));
        w
    }

    /// Without occluding cells every cell has the straight line from its nearest robot,
    /// exactly, ties to the smaller rank.
    #[test]
    fn an_open_grid_gets_the_straight_lines_from_the_nearest_robot() {
        let (nx, ny) = (23, 17);
        let robots = [(3.3, 4.1), (15.7, 11.2), (9.5, 9.5)];
        let w = labelled(nx, ny, &vec![0; nx * ny], &robots);
        for c in 0..nx * ny {
            let (x, y) = ((c % nx) as f64 + 0.5, (c / nx) as f64 + 0.5);
            let d: Vec<f64> = robots
                .iter()
                .map(|&(rx, ry)| ((x - rx).powi(2) + (y - ry).powi(2)).sqrt())
                .collect();
            let best = d.iter().copied().fold(f64::INFINITY, f64::min);
            let owner = d.iter().position(|&v| v == best).unwrap() as u32;
            assert_eq!((w.length[c], w.owner[c]), (best, owner), "cell {c}");
            assert!(w.roots[w.root[c] as usize].robot);
        }
    }

    /// A wall with a gap: the cells behind it are reached around the wall's end, through a
    /// corner root, with the length of the path bent there.
    #[test]
    fn cells_behind_a_wall_are_reached_around_its_end() {
        let (nx, ny) = (12, 8);
        let mut kinds = vec![0u8; nx * ny];
        for y in 0..=5 {
            kinds[y * nx + 6] = kind::OCCLUDES;
        }
        let w = labelled(nx, ny, &kinds, &[(5.5, 1.5)]);
        let c = nx + 7; // (7, 1), behind the wall
        let last = w.roots[w.root[c] as usize];
        // Over the wall's top: bent at its two top corners, (6, 6) then (7, 6), each root
        // a thousandth of a cell off its point, away from the wall.
        assert_eq!(last.point, (7, 6));
        let first = w.roots[last.parent as usize];
        assert_eq!(first.point, (6, 6));
        assert!(w.roots[first.parent as usize].robot);
        let leg = |(ax, ay): (f64, f64), (bx, by): (f64, f64)| (ax - bx).hypot(ay - by);
        let (a, b) = ((5.999, 6.001), (7.001, 6.001));
        let expect = leg((5.5, 1.5), a) + leg(a, b) + leg(b, (7.5, 1.5));
        assert!(
            (w.length[c] - expect).abs() < 1e-9,
            "{} vs {expect}",
            w.length[c]
        );
        assert!((last.g - leg((5.5, 1.5), a) - leg(a, b)).abs() < 1e-9);
        // The wall's own cells get nothing.
        assert!(w.length[3 * nx + 6].is_infinite());
    }

    /// A cell behind the point where two occluding cells touch diagonally is not seen
    /// through it (section 10's rule), though the line to its centre passes exactly there.
    #[test]
    fn no_line_passes_between_two_diagonal_occluding_cells() {
        let (nx, ny) = (8, 8);
        let mut kinds = vec![0u8; nx * ny];
        kinds[1..6].fill(kind::OCCLUDES);
        for y in 1..4 {
            kinds[y * nx] = kind::OCCLUDES;
        }
        let w = labelled(nx, ny, &kinds, &[(3.5, 3.5)]);
        assert!(w.length[0].is_infinite(), "{}", w.length[0]);
        // A cell the robot does see, for contrast.
        assert_eq!(w.length[nx + 1], (2.0f64 * 2.0 * 2.0).sqrt());
    }

    /// A cell dominated by a fixed label stops a root's sweep: behind it the root writes
    /// nothing, though it sees the cells there.
    #[test]
    fn a_dominated_cell_stops_the_sweep() {
        let (nx, ny) = (20, 3);
        let mut kinds = vec![0u8; nx * ny];
        let mut w = Wavefront::default();
        w.reset(nx, ny);
        // Row 1: cell (5, 1) fixed at length 0 (as if a robot stood there), owner 1.
        w.fix(nx + 5, 0.0, 1);
        kinds[nx + 5] = kind::FIXED;
        assert!(w.label(&kinds, &[(0.5, 1.5)], &[0, 1], 1e-3));
        // Cells right behind it along the row are not written by robot 0 ...
        assert!(w.length[nx + 7].is_infinite());
        // ... while cells before it are, and the fixed cell keeps its label.
        assert_eq!(w.length[nx + 3], 3.0);
        assert_eq!((w.length[nx + 5], w.owner[nx + 5]), (0.0, 1));
    }
}
