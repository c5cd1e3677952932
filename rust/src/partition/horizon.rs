//! The horizon of one point among occluding grid cells: the cell centres it certainly sees
//! and those it certainly does not, each answered in O(1), without walking the segment
//! (`docs/algorithm.md` section 11, the straight-sight pass).
//!
//! Directions from the point are binned by a pseudo-angle (`dy / (|dx| + |dy|)` on each
//! side, increasing with the angle, a turn of `4`). Occluding cells come in as solid
//! runs: the maximal rows and the maximal columns of occluding cells, clipped to the box
//! the segments lie in. The inside of a run is the inside of its cells and the edges
//! between them, and a segment through either is blocked by the touching rules (section
//! 10). Each bin keeps two bounds:
//!
//! - `near`: no run reaches a direction of the bin (with a bin to spare on each side)
//!   closer than this. A segment in the bin that ends closer touches no occluding cell:
//!   **seen**.
//! - `far`: some run covers every direction of the bin with a bin to spare on each side
//!   (so a ray of the bin passes through its inside) and lies wholly closer than this. A
//!   segment in the bin that ends farther crosses that run's inside: **hidden**.
//!
//! Everything else (a segment near a shadow's edge, or ending among walls) is **unsure**,
//! for the exact walk. Both bounds keep a margin of about `1e-6` of the distance, so no
//! touching case, no rounding of an angle and no rounding of the walk decides a seen or a
//! hidden answer: they are the walk's answers, and the labels do not change
//! (`the_horizon_agrees_with_the_walk`).

use crate::geometry::Vec2;

/// What the horizon says of a segment from its point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Sight {
    /// The segment touches no occluding cell.
    Seen,
    /// The segment crosses the inside of an occluding run before its end.
    Hidden,
    /// Not decided here: walk it.
    Unsure,
}

/// The fewest and the most bins of a horizon.
const MIN_BINS: usize = 256;
const MAX_BINS: usize = 1 << 15;
/// Bins per grid unit of reach: a bin at the reach spans at most 2 cells of arc (a bin is
/// `4 / bins` of pseudo-angle, whose slope is at least 1/2 per radian). Finer bins thin
/// the shadows' unsure edges but cost more to fill, bin by bin, for the runs near the
/// point (measured: 3 to 8 per cell differ by a few percent on the bench's maps).
const BINS_PER_CELL: f64 = 4.0;
/// Closer than this (grid units) to an occluding cell, the point decides nothing.
const BLIND: f64 = 1e-6;

/// The horizon of one point (grid units): see the module documentation.
#[derive(Clone, Debug, Default)]
pub(crate) struct Horizon {
    from: Vec2,
    /// Bins per unit of pseudo-angle (a quarter of the bins).
    scale: f64,
    mask: usize,
    near: Vec<f32>,
    far: Vec<f32>,
    /// Scratch of `add_run`: where each cone edge enters and leaves the run.
    edges: Vec<(f64, f64)>,
    /// Per bin boundary `k`: the direction of pseudo-angle `k / scale`, its reciprocal
    /// components and its length (rebuilt only when the number of bins changes).
    rays: Vec<Ray>,
    /// The point is on or in an occluding cell (or not finite): everything is unsure.
    blind: bool,
}

/// A bin boundary's direction, with what a slab test needs of it.
#[derive(Clone, Copy, Debug, Default)]
struct Ray {
    u: Vec2,
    inv: Vec2,
    norm: f64,
}

/// The pseudo-angle of a direction: in `[0, 4)`, increasing counterclockwise from `+x`,
/// `pseudo(-d) = pseudo(d) + 2` (mod 4). NaN for the zero vector.
#[inline]
fn pseudo(dx: f64, dy: f64) -> f64 {
    let r = dy / (dx.abs() + dy.abs());
    if dx >= 0.0 {
        if dy >= 0.0 {
            r
        } else {
            4.0 + r
        }
    } else {
        2.0 - r
    }
}

/// A unit-free direction of pseudo-angle `v` (any real: taken mod 4), `|dx| + |dy| = 1`.
#[inline]
fn direction(v: f64) -> Vec2 {
    let v = v.rem_euclid(4.0);
    if v < 1.0 {
        Vec2::new(1.0 - v, v)
    } else if v < 2.0 {
        let r = 2.0 - v;
        Vec2::new(r - 1.0, r)
    } else if v < 3.0 {
        let r = 2.0 - v;
        Vec2::new(-(1.0 + r), r)
    } else {
        let r = v - 4.0;
        Vec2::new(1.0 + r, r)
    }
}

/// Where the ray from `p` along `ray` enters and leaves the box `[x0, x1] x [y0, y1]`, as
/// distances from `p` (the entry `0` where `p` is inside); both infinite where it misses.
#[inline]
fn crossing(p: Vec2, ray: &Ray, (x0, y0, x1, y1): (f64, f64, f64, f64)) -> (f64, f64) {
    const MISS: (f64, f64) = (f64::INFINITY, f64::INFINITY);
    let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
    for (a, du, inv, lo, hi) in [
        (p.x, ray.u.x, ray.inv.x, x0, x1),
        (p.y, ray.u.y, ray.inv.y, y0, y1),
    ] {
        if du == 0.0 {
            if !(a > lo && a < hi) {
                return MISS;
            }
            continue;
        }
        let (s, t) = ((lo - a) * inv, (hi - a) * inv);
        let (s, t) = if s < t { (s, t) } else { (t, s) };
        t0 = t0.max(s);
        t1 = t1.min(t);
    }
    if t0 < t1 {
        (t0 * ray.norm, t1 * ray.norm)
    } else {
        MISS
    }
}

impl Horizon {
    /// Starts the horizon of `from` (grid units) for segments at most `reach` long, with
    /// nothing occluding yet.
    pub(crate) fn reset(&mut self, from: Vec2, reach: f64) {
        let wanted = (BINS_PER_CELL * reach.max(1.0)).ceil();
        let bins = if wanted.is_finite() && wanted < MAX_BINS as f64 {
            (wanted as usize).next_power_of_two().max(MIN_BINS)
        } else {
            MAX_BINS
        };
        self.from = from;
        self.scale = bins as f64 / 4.0;
        self.mask = bins - 1;
        if self.rays.len() != bins {
            let scale = self.scale;
            self.rays = (0..bins)
                .map(|k| {
                    let u = direction(k as f64 / scale);
                    Ray {
                        u,
                        inv: Vec2::new(1.0 / u.x, 1.0 / u.y),
                        norm: u.norm(),
                    }
                })
                .collect();
        }
        self.near.clear();
        self.near.resize(bins, f32::INFINITY);
        self.far.clear();
        self.far.resize(bins, f32::INFINITY);
        self.blind = !(from.x.is_finite() && from.y.is_finite());
    }

    /// Makes every answer unsure (a point whose segments the walk must decide).
    pub(crate) fn set_blind(&mut self) {
        self.blind = true;
    }

    /// Adds the solid run of occluding cells covering `[x0, x1] x [y0, y1]` (grid units,
    /// `x0 < x1`, `y0 < y1`).
    ///
    /// Bin `b` gets its bounds over the cone of directions from bin `b - 1` to bin `b + 1`
    /// (a bin to spare on each side, for a direction that rounds into a neighbouring bin):
    /// `near`, the least distance of the run's part in the cone (its closest point where
    /// that lies in the cone, else on one of the cone's two edges, the part being convex);
    /// `far`, where every direction of the cone passes through the run's inside, the
    /// greatest distance at which one leaves it (on a cone edge, or at a corner of the
    /// run inside the cone).
    pub(crate) fn add_run(&mut self, x0: f64, y0: f64, x1: f64, y1: f64) {
        if self.blind {
            return;
        }
        let p = self.from;
        let gx = (x0 - p.x).max(p.x - x1).max(0.0);
        let gy = (y0 - p.y).max(p.y - y1).max(0.0);
        let closest = (gx * gx + gy * gy).sqrt();
        if closest.is_nan() || closest <= BLIND {
            self.blind = true;
            return;
        }
        // The angular extent: the corners' pseudo-angles, unwrapped around the centre's
        // (from outside, the run spans less than half a turn: less than 2).
        let centre = pseudo((x0 + x1) * 0.5 - p.x, (y0 + y1) * 0.5 - p.y);
        let unwrap = |v: f64| {
            if v - centre > 2.0 {
                v - 4.0
            } else if v - centre < -2.0 {
                v + 4.0
            } else {
                v
            }
        };
        let corners = [(x0, y0), (x1, y0), (x0, y1), (x1, y1)].map(|(cx, cy)| {
            let (dx, dy) = (cx - p.x, cy - p.y);
            (unwrap(pseudo(dx, dy)), (dx * dx + dy * dy).sqrt())
        });
        let lo = corners.iter().map(|c| c.0).fold(f64::INFINITY, f64::min);
        let hi = corners
            .iter()
            .map(|c| c.0)
            .fold(f64::NEG_INFINITY, f64::max);
        // The closest point's direction (the point itself where the run is not straight
        // along an axis from `from`; the centre's direction otherwise).
        let (qx, qy) = (p.x.clamp(x0, x1) - p.x, p.y.clamp(y0, y1) - p.y);
        let toward = unwrap(pseudo(qx, qy));
        let (b0, b1) = (
            (lo * self.scale).floor() as i64,
            (hi * self.scale).floor() as i64,
        );
        // Where each cone edge (a bin boundary, pseudo-angle k / scale) enters and
        // leaves the run: boundaries b0 - 2 ..= b1 + 3.
        let first = b0 - 2;
        self.edges.clear();
        for k in first..=b1 + 3 {
            let ray = &self.rays[k as usize & self.mask];
            self.edges.push(crossing(p, ray, (x0, y0, x1, y1)));
        }
        let edge = |k: i64| self.edges[(k - first) as usize];
        let lower = |d: f64| (d * (1.0 - 1e-6) - 1e-6) as f32;
        let upper = |d: f64| (d * (1.0 + 1e-6) + 1e-6) as f32;
        for b in b0 - 1..=b1 + 1 {
            let (v1, v2) = ((b - 1) as f64 / self.scale, (b + 2) as f64 / self.scale);
            let mut near = edge(b - 1).0.min(edge(b + 2).0);
            if toward >= v1 && toward <= v2 {
                near = near.min(closest);
            }
            if near.is_finite() {
                let slot = &mut self.near[b as usize & self.mask];
                *slot = slot.min(lower(near));
            }
            if b >= b0 + 2 && b <= b1 - 2 {
                let mut far = edge(b - 1).1.max(edge(b + 2).1);
                for &(v, d) in &corners {
                    if v >= v1 && v <= v2 {
                        far = far.max(d);
                    }
                }
                if far.is_finite() {
                    let slot = &mut self.far[b as usize & self.mask];
                    *slot = slot.min(upper(far));
                }
            }
        }
    }

    /// Whether the segment from the horizon's point to `to` (grid units) is seen, hidden
    /// or not decided here.
    #[inline]
    pub(crate) fn sight(&self, to: Vec2) -> Sight {
        let (dx, dy) = (to.x - self.from.x, to.y - self.from.y);
        let d = (dx * dx + dy * dy).sqrt();
        let decidable = d > BLIND && d.is_finite();
        if self.blind || !decidable {
            return Sight::Unsure;
        }
        let b = (pseudo(dx, dy) * self.scale).floor() as i64 as usize & self.mask;
        if d < self.near[b] as f64 {
            Sight::Seen
        } else if d > self.far[b] as f64 {
            Sight::Hidden
        } else {
            Sight::Unsure
        }
    }

    /// Adds the occluding cells of the box `[x0, x1) x [y0, y1)` (cells) of an `nx` x `ny`
    /// grid that touch its free space, where `occludes(cell)` says which cells occlude, as
    /// maximal rows and columns of such cells.
    ///
    /// A cell whose four neighbours all occlude (or lie off the grid) is left out: a segment
    /// from a free point first touches the occluding cells at a cell next to a free one (or
    /// at a corner of two such cells), so the seen answers stay exact, and a run of fewer
    /// cells only hides less. The point itself in an occluding cell decides nothing.
    pub(crate) fn add_box(
        &mut self,
        (nx, ny): (usize, usize),
        (x0, y0, x1, y1): (usize, usize, usize, usize),
        occludes: impl Fn(usize) -> bool,
    ) {
        let p = self.from;
        if p.x >= 0.0 && p.y >= 0.0 && p.x < nx as f64 && p.y < ny as f64 {
            if occludes(p.y as usize * nx + p.x as usize) {
                self.blind = true;
            }
        } else {
            self.blind = true; // off the grid, where the walks' cells block
        }
        if self.blind {
            return;
        }
        let open = |x: usize, y: usize| -> bool {
            (x > 0 && !occludes(y * nx + x - 1))
                || (x + 1 < nx && !occludes(y * nx + x + 1))
                || (y > 0 && !occludes((y - 1) * nx + x))
                || (y + 1 < ny && !occludes((y + 1) * nx + x))
        };
        let edge = |x: usize, y: usize| occludes(y * nx + x) && open(x, y);
        for y in y0..y1 {
            runs(
                x0,
                x1,
                |x| edge(x, y),
                |a, b| self.add_run(a as f64, y as f64, b as f64, (y + 1) as f64),
            );
        }
        for x in x0..x1 {
            runs(
                y0,
                y1,
                |y| edge(x, y),
                |a, b| {
                    // A single cell is already in as a row.
                    if b - a > 1 {
                        self.add_run(x as f64, a as f64, (x + 1) as f64, b as f64);
                    }
                },
            );
        }
    }
}

/// Calls `run(start, end)` for each maximal run `start..end` of `lo..hi` where `keep`
/// holds, in order (`keep` asked once per index).
fn runs(lo: usize, hi: usize, keep: impl Fn(usize) -> bool, mut run: impl FnMut(usize, usize)) {
    let mut start = None;
    for i in lo..hi {
        match (keep(i), start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                run(s, i);
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = start {
        run(s, hi);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pseudo_angle_increases_with_the_angle() {
        let mut last = -1.0;
        for k in 0..3600 {
            let a = k as f64 * std::f64::consts::TAU / 3600.0;
            let v = pseudo(a.cos(), a.sin());
            assert!(v > last && (0.0..4.0).contains(&v), "{k}: {v} after {last}");
            last = v;
        }
        assert_eq!(pseudo(1.0, 0.0), 0.0);
        assert_eq!(pseudo(0.0, 1.0), 1.0);
        assert_eq!(pseudo(-1.0, 0.0), 2.0);
        assert_eq!(pseudo(0.0, -1.0), 3.0);
    }

    #[test]
    fn a_wall_hides_what_lies_behind_it_and_not_what_lies_before() {
        let mut h = Horizon::default();
        h.reset(Vec2::new(0.5, 0.5), 40.0);
        // A wall x in [10, 11], y in [-20, 21].
        h.add_run(10.0, -20.0, 11.0, 21.0);
        assert_eq!(h.sight(Vec2::new(5.5, 3.5)), Sight::Seen);
        assert_eq!(h.sight(Vec2::new(20.5, 3.5)), Sight::Hidden);
        assert_eq!(h.sight(Vec2::new(10.5, 3.5)), Sight::Unsure); // in the wall
                                                                  // The other way.
        assert_eq!(h.sight(Vec2::new(-20.5, 3.5)), Sight::Seen);
        // Past the wall's end (the ray through its corner (10, 21)): the shadow's edge is
        // unsure, well inside the shadow hidden, well outside seen.
        let edge = Vec2::new(20.5, 0.5 + 20.0 * (20.5 / 9.5));
        assert_eq!(h.sight(edge), Sight::Unsure);
        assert_eq!(h.sight(edge + Vec2::new(0.0, -8.0)), Sight::Hidden);
        assert_eq!(h.sight(edge + Vec2::new(0.0, 8.0)), Sight::Seen);
    }

    #[test]
    fn runs_are_the_maximal_stretches_where_the_predicate_holds() {
        let keep = |i: usize| [1, 2, 3, 6, 8, 9].contains(&i);
        let mut found = Vec::new();
        runs(0, 10, keep, |a, b| found.push((a, b)));
        assert_eq!(found, vec![(1, 4), (6, 7), (8, 10)]);
        found.clear();
        runs(2, 9, keep, |a, b| found.push((a, b)));
        assert_eq!(found, vec![(2, 4), (6, 7), (8, 9)]);
    }

    #[test]
    fn a_point_on_a_wall_decides_nothing() {
        let mut h = Horizon::default();
        h.reset(Vec2::new(2.0, 0.5), 10.0);
        h.add_run(2.0, 0.0, 3.0, 1.0);
        assert_eq!(h.sight(Vec2::new(-5.5, 0.5)), Sight::Unsure);
    }
}
