//! Obstacle polygons: any simple or self-intersecting polygon, either orientation.

use crate::error::{Error, Result};
use crate::geometry::Vec2;

/// A closed polygon given by its corners (the last joins the first), metres. Convex or not;
/// its inside is where the boundary winds around a point a non-zero number of times.
#[derive(Clone, Debug, PartialEq)]
pub struct Polygon {
    corners: Vec<Vec2>,
    lo: Vec2,
    hi: Vec2,
}

impl Polygon {
    /// A polygon from at least 3 finite corners. `name` is the parameter to blame in errors
    /// (e.g. `"obstacles[2]"`).
    pub fn new(corners: &[[f64; 2]], name: &str) -> Result<Polygon> {
        if corners.len() < 3 {
            return Err(Error::param(
                name,
                format!("a polygon needs at least 3 corners, got {}", corners.len()),
            ));
        }
        if let Some(k) = corners
            .iter()
            .position(|c| !(c[0].is_finite() && c[1].is_finite()))
        {
            return Err(Error::param(
                name,
                format!(
                    "corner {k} ({}, {}) is not finite",
                    corners[k][0], corners[k][1]
                ),
            ));
        }
        let corners: Vec<Vec2> = corners.iter().map(|c| Vec2::new(c[0], c[1])).collect();
        let (mut lo, mut hi) = (corners[0], corners[0]);
        for c in &corners {
            lo = Vec2::new(lo.x.min(c.x), lo.y.min(c.y));
            hi = Vec2::new(hi.x.max(c.x), hi.y.max(c.y));
        }
        Ok(Polygon { corners, lo, hi })
    }

    /// The corners as given.
    pub fn corners(&self) -> &[Vec2] {
        &self.corners
    }

    /// The axis-aligned bounding box `(min, max)` of the corners.
    pub fn bounding_box(&self) -> (Vec2, Vec2) {
        (self.lo, self.hi)
    }

    /// Whether `q` is inside: the winding number of the boundary around `q` is not zero.
    ///
    /// An edge counts when it crosses the horizontal line through `q` with one end at or below
    /// `q.y` and the other above, at an x greater than `q.x`: the usual half-open rule, by which
    /// a point on the left or bottom side of an axis-aligned rectangle is in and a point on its
    /// right or top side is out, so rectangles that share a side never both hold a point.
    pub fn contains(&self, q: Vec2) -> bool {
        if !(q.x >= self.lo.x && q.x <= self.hi.x && q.y >= self.lo.y && q.y <= self.hi.y) {
            return false;
        }
        let n = self.corners.len();
        let mut winding = 0i64;
        for k in 0..n {
            let a = self.corners[k];
            let b = self.corners[(k + 1) % n];
            let (a_below, b_below) = (a.y <= q.y, b.y <= q.y);
            if a_below == b_below {
                continue;
            }
            // a.y != b.y here, so the division is defined.
            let x = a.x + (q.y - a.y) * (b.x - a.x) / (b.y - a.y);
            if q.x < x {
                winding += if a_below { 1 } else { -1 };
            }
        }
        winding != 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(x0: f64, y0: f64, x1: f64, y1: f64) -> Polygon {
        Polygon::new(&[[x0, y0], [x1, y0], [x1, y1], [x0, y1]], "p").unwrap()
    }

    #[test]
    fn a_rectangle_holds_its_left_and_bottom_sides_but_not_its_right_and_top() {
        let p = square(0.0, 0.0, 2.0, 1.0);
        assert!(p.contains(Vec2::new(1.0, 0.5)));
        assert!(p.contains(Vec2::new(0.0, 0.5)));
        assert!(p.contains(Vec2::new(1.0, 0.0)));
        assert!(!p.contains(Vec2::new(2.0, 0.5)));
        assert!(!p.contains(Vec2::new(1.0, 1.0)));
        assert!(!p.contains(Vec2::new(-0.1, 0.5)));
        assert!(!p.contains(Vec2::new(f64::NAN, 0.5)));
    }

    #[test]
    fn a_non_convex_polygon_leaves_its_notch_out() {
        // An L: the unit square's top-right quarter is cut away.
        let l = Polygon::new(
            &[
                [0.0, 0.0],
                [2.0, 0.0],
                [2.0, 1.0],
                [1.0, 1.0],
                [1.0, 2.0],
                [0.0, 2.0],
            ],
            "l",
        )
        .unwrap();
        assert!(l.contains(Vec2::new(0.5, 1.5)));
        assert!(l.contains(Vec2::new(1.5, 0.5)));
        assert!(!l.contains(Vec2::new(1.5, 1.5)));
        // Clockwise corners describe the same set.
        let mut cw: Vec<[f64; 2]> = l.corners().iter().map(|c| [c.x, c.y]).collect();
        cw.reverse();
        let cw = Polygon::new(&cw, "l").unwrap();
        for q in [(0.5, 1.5), (1.5, 0.5), (1.5, 1.5), (0.2, 0.2)] {
            let q = Vec2::new(q.0, q.1);
            assert_eq!(cw.contains(q), l.contains(q), "{q:?}");
        }
    }

    #[test]
    fn a_self_overlapping_polygon_holds_the_overlap_by_non_zero_winding() {
        // A pentagram: its centre is wound twice, still inside (even-odd would leave it out).
        let star: Vec<[f64; 2]> = (0..5)
            .map(|k| {
                let a =
                    std::f64::consts::FRAC_PI_2 + (2 * k) as f64 * 2.0 * std::f64::consts::PI / 5.0;
                [a.cos(), a.sin()]
            })
            .collect();
        let star = Polygon::new(&star, "star").unwrap();
        assert!(star.contains(Vec2::new(0.0, 0.0)));
        assert!(!star.contains(Vec2::new(0.9, -0.9)));
    }

    #[test]
    fn too_few_or_infinite_corners_are_errors_naming_the_polygon() {
        let e = Polygon::new(&[[0.0, 0.0], [1.0, 0.0]], "obstacles[1]").unwrap_err();
        assert!(e.to_string().contains("obstacles[1]"), "{e}");
        let e = Polygon::new(&[[0.0, 0.0], [1.0, f64::NAN], [0.0, 1.0]], "o").unwrap_err();
        assert!(e.to_string().contains("corner 1"), "{e}");
    }
}
