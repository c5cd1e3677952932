//! Integration tests of `discoverage::geometry`: region validation (algorithm.md section 1),
//! the inside test, half-planes (sections 4, 8) and half-plane clipping.

use discoverage::error::Error;
use discoverage::geometry::{
    ConvexPolygon, ConvexRegion, HalfPlane, LabelledClipper, LabelledScratch, Vec2, EPS_INSIDE,
    INLINE_VERTICES,
};
use proptest::prelude::*;

const PAPER: [[f64; 2]; 7] = [
    [0.0, 0.0],
    [2.0, 8.0],
    [6.0, 15.0],
    [15.0, 14.0],
    [19.0, 12.0],
    [20.0, 10.0],
    [14.0, 0.0],
];

fn v(x: f64, y: f64) -> Vec2 {
    Vec2::new(x, y)
}

fn square(side: f64) -> ConvexRegion {
    ConvexRegion::new(&[[0.0, 0.0], [side, 0.0], [side, side], [0.0, side]]).unwrap()
}

/// Signed shoelace area of a corner list.
fn shoelace(c: &[[f64; 2]]) -> f64 {
    let n = c.len();
    (0..n)
        .map(|k| c[k][0] * c[(k + 1) % n][1] - c[(k + 1) % n][0] * c[k][1])
        .sum::<f64>()
        / 2.0
}

fn region_error(corners: &[[f64; 2]]) -> String {
    match ConvexRegion::new(corners) {
        Err(Error::InvalidRegion(msg)) => msg,
        other => panic!("expected InvalidRegion for {corners:?}, got {other:?}"),
    }
}

/// Rotates a vertex cycle to start at its lexicographically smallest vertex.
fn canonical(vs: &[Vec2]) -> Vec<Vec2> {
    let k = (0..vs.len())
        .min_by(|&a, &b| (vs[a].x, vs[a].y).partial_cmp(&(vs[b].x, vs[b].y)).unwrap())
        .unwrap();
    vs[k..].iter().chain(&vs[..k]).copied().collect()
}

fn assert_vertices(actual: &[Vec2], expected: &[[f64; 2]], tol: f64) {
    let a = canonical(actual);
    let e: Vec<Vec2> = expected.iter().map(|p| v(p[0], p[1])).collect();
    let e = canonical(&e);
    assert_eq!(a.len(), e.len(), "vertex count: {a:?} vs {e:?}");
    for (p, q) in a.iter().zip(&e) {
        assert!((p - q).norm() <= tol, "vertex {p:?} != {q:?} (all: {a:?})");
    }
}

// ------------------------------------------------------------------------------------------
// Region validation
// ------------------------------------------------------------------------------------------

#[test]
fn paper_region_is_accepted_and_normalised_to_ccw() {
    // The paper's list is clockwise (signed area -217.5).
    assert_eq!(shoelace(&PAPER), -217.5);
    let r = ConvexRegion::new(&PAPER).unwrap();
    let expected: Vec<Vec2> = PAPER.iter().rev().map(|c| v(c[0], c[1])).collect();
    assert_eq!(r.corners(), expected.as_slice());
    assert_eq!(r.corners()[0], v(14.0, 0.0));
    assert_eq!(r.corners()[6], v(0.0, 0.0));
}

#[test]
fn paper_region_given_counter_clockwise_gives_the_same_corners() {
    let cw = ConvexRegion::new(&PAPER).unwrap();
    let ccw_list: Vec<[f64; 2]> = PAPER.iter().rev().copied().collect();
    assert_eq!(shoelace(&ccw_list), 217.5);
    let ccw = ConvexRegion::new(&ccw_list).unwrap();
    assert_eq!(cw.corners(), ccw.corners());
}

#[test]
fn paper_region_area_centroid_and_bounding_box() {
    let r = ConvexRegion::new(&PAPER).unwrap();
    // Shoelace by hand: sum of x_k y_{k+1} - x_{k+1} y_k = 0 - 18 - 141 - 86 - 50 - 140 + 0
    // = -435, so |A| = 217.5.
    assert!((r.area() - 217.5).abs() < 1e-12, "area {}", r.area());
    // Centroid: (1 / 6A) sum (x_k + x_{k+1}) cross_k over the CCW list.
    let ccw: Vec<[f64; 2]> = PAPER.iter().rev().copied().collect();
    let n = ccw.len();
    let (mut cx, mut cy, mut a2) = (0.0, 0.0, 0.0);
    for k in 0..n {
        let (p, q) = (ccw[k], ccw[(k + 1) % n]);
        let c = p[0] * q[1] - q[0] * p[1];
        a2 += c;
        cx += (p[0] + q[0]) * c;
        cy += (p[1] + q[1]) * c;
    }
    let (cx, cy) = (cx / (3.0 * a2), cy / (3.0 * a2));
    let c = r.centroid();
    assert!(
        (c.x - cx).abs() < 1e-12 && (c.y - cy).abs() < 1e-12,
        "{c:?} vs ({cx}, {cy})"
    );
    assert_eq!(r.bounding_box(), (v(0.0, 0.0), v(20.0, 15.0)));
    assert!((r.scale() - 25.0).abs() < 1e-12);
}

#[test]
fn region_half_planes_are_outward_unit_normals_of_each_edge() {
    let r = square(2.0);
    let hs = r.half_planes();
    assert_eq!(hs.len(), 4);
    // Edge 0: (0,0) -> (2,0), outward normal (0,-1), offset 0; edge 1: (2,0) -> (2,2),
    // normal (1,0), offset 2; edge 2: normal (0,1), offset 2; edge 3: normal (-1,0), offset 0.
    let expected = [
        (v(0.0, -1.0), 0.0),
        (v(1.0, 0.0), 2.0),
        (v(0.0, 1.0), 2.0),
        (v(-1.0, 0.0), 0.0),
    ];
    for (h, (n, b)) in hs.iter().zip(expected) {
        assert!((h.normal - n).norm() < 1e-15, "{h:?}");
        assert!((h.offset - b).abs() < 1e-15, "{h:?}");
    }
}

#[test]
fn region_with_two_corners_is_rejected() {
    let msg = region_error(&[[0.0, 0.0], [1.0, 0.0]]);
    assert!(msg.contains("at least 3 corners"), "{msg}");
    assert!(msg.contains("got 2"), "{msg}");
}

#[test]
fn region_with_repeated_corner_is_rejected() {
    let msg = region_error(&[[0.0, 0.0], [4.0, 0.0], [4.0, 0.0], [0.0, 4.0]]);
    assert!(msg.contains("corner 2 (4, 0) repeats corner 1"), "{msg}");
    // Closing repetition (last == first) too.
    let msg = region_error(&[[0.0, 0.0], [4.0, 0.0], [0.0, 4.0], [0.0, 0.0]]);
    assert!(msg.contains("corner 0 (0, 0) repeats corner 3"), "{msg}");
}

#[test]
fn region_with_collinear_corner_is_rejected() {
    let msg = region_error(&[[0.0, 0.0], [2.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0]]);
    assert!(msg.contains("corner 1 (2, 0)"), "{msg}");
    assert!(msg.contains("collinear"), "{msg}");
    // A completely flat list.
    let msg = region_error(&[[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]);
    assert!(msg.contains("collinear"), "{msg}");
}

#[test]
fn region_with_reflex_corner_is_rejected() {
    // An arrow-shaped pentagon whose corner 2 (2, 1) points inward.
    let msg = region_error(&[[0.0, 0.0], [4.0, 0.0], [2.0, 1.0], [4.0, 4.0], [0.0, 4.0]]);
    assert_eq!(
        msg,
        "corner 2 (2, 1) makes a reflex turn: the region must be convex"
    );
    // The same arrow given clockwise reports the same input corner.
    let msg = region_error(&[[0.0, 4.0], [4.0, 4.0], [2.0, 1.0], [4.0, 0.0], [0.0, 0.0]]);
    assert!(
        msg.starts_with("corner 2 (2, 1) makes a reflex turn"),
        "{msg}"
    );
}

#[test]
fn self_intersecting_pentagram_is_rejected() {
    // Five points of a circle visited in star order 0, 2, 4, 1, 3: all turns are left turns,
    // but the boundary winds twice (total turning 4π).
    let pts: Vec<[f64; 2]> = (0..5)
        .map(|k| {
            let a = std::f64::consts::TAU * ((2 * k) % 5) as f64 / 5.0;
            [10.0 * a.cos(), 10.0 * a.sin()]
        })
        .collect();
    let msg = region_error(&pts);
    assert!(msg.contains("self-intersecting"), "{msg}");
    assert!(msg.contains("wind 2 times"), "{msg}");
}

#[test]
fn self_intersecting_bow_tie_is_rejected() {
    let msg = region_error(&[[0.0, 0.0], [4.0, 4.0], [4.0, 0.0], [0.0, 4.0]]);
    assert!(msg.contains("reflex"), "{msg}");
}

#[test]
fn non_finite_corners_are_rejected() {
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let msg = region_error(&[[0.0, 0.0], [4.0, bad], [0.0, 4.0]]);
        assert!(msg.contains("corner 1"), "{msg}");
        assert!(msg.contains("not finite"), "{msg}");
    }
}

#[test]
fn invalid_region_error_displays_with_prefix() {
    let e = ConvexRegion::new(&[[0.0, 0.0]]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "invalid region: a region needs at least 3 corners, got 1"
    );
}

// ------------------------------------------------------------------------------------------
// Inside test
// ------------------------------------------------------------------------------------------

#[test]
fn region_contains_corners_edges_and_interior_but_not_outside() {
    let r = ConvexRegion::new(&PAPER).unwrap();
    for c in PAPER {
        assert!(r.contains(v(c[0], c[1])), "corner {c:?}");
    }
    for k in 0..PAPER.len() {
        let (a, b) = (PAPER[k], PAPER[(k + 1) % PAPER.len()]);
        let m = v((a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0);
        assert!(r.contains(m), "edge midpoint {m:?}");
    }
    assert!(r.contains(v(10.0, 7.0)));
    assert!(!r.contains(v(-0.1, 0.0)));
    assert!(!r.contains(v(20.0, 12.0)));
    assert!(!r.contains(v(10.0, -1e-6)));
    assert!(!r.contains(v(f64::NAN, 5.0)));
}

#[test]
fn region_contains_uses_the_eps_inside_tolerance() {
    let r = square(10.0);
    // The bottom edge has |b - a| = 10, so points down to y = -1e-9 are inside.
    assert!(r.contains(v(5.0, -0.5 * EPS_INSIDE)));
    assert!(r.contains(v(5.0, -EPS_INSIDE)));
    assert!(!r.contains(v(5.0, -2.0 * EPS_INSIDE)));
    assert!(!r.contains(v(10.0 + 2.0 * EPS_INSIDE, 5.0)));
}

#[test]
fn region_project_gives_the_closest_point() {
    let r = square(2.0);
    assert_eq!(r.project(v(1.0, 1.0)), v(1.0, 1.0));
    assert_eq!(r.project(v(3.0, 1.0)), v(2.0, 1.0));
    assert_eq!(r.project(v(-1.0, -5.0)), v(0.0, 0.0));
    assert_eq!(r.project(v(1.5, 7.0)), v(1.5, 2.0));
}

// ------------------------------------------------------------------------------------------
// Half-planes
// ------------------------------------------------------------------------------------------

#[test]
fn bisector_is_the_half_nearer_to_a() {
    let h = HalfPlane::bisector(v(1.0, 1.0), v(3.0, 1.0));
    assert_eq!(h.normal, v(1.0, 0.0));
    assert_eq!(h.offset, 2.0);
    assert_eq!(h.signed_distance(v(1.0, 5.0)), -1.0);
    assert_eq!(h.signed_distance(v(2.0, -3.0)), 0.0);
    assert_eq!(h.signed_distance(v(3.5, 0.0)), 1.5);
    let s = h.shrunk(0.25);
    assert_eq!(s.normal, h.normal);
    assert_eq!(s.offset, 1.75);
    let d = HalfPlane::bisector(v(0.0, 0.0), v(3.0, 4.0));
    assert!((d.normal - v(0.6, 0.8)).norm() < 1e-16);
    assert!((d.offset - 2.5).abs() < 1e-15);
}

#[test]
fn step_limit_follows_the_motion_cut_rules() {
    // Half-plane x <= 2.
    let h = HalfPlane {
        normal: v(1.0, 0.0),
        offset: 2.0,
    };
    // Inside, moving out: stop at the boundary (t = 1 / 4).
    assert_eq!(h.step_limit(v(1.0, 0.0), v(4.0, 0.0)), 0.25);
    // Inside, moving along or away: no limit.
    assert_eq!(h.step_limit(v(1.0, 0.0), v(0.0, 3.0)), f64::INFINITY);
    assert_eq!(h.step_limit(v(1.0, 0.0), v(-1.0, 0.0)), f64::INFINITY);
    // On the boundary moving out: 0.
    assert_eq!(h.step_limit(v(2.0, 0.0), v(1.0, 0.0)), 0.0);
    // Outside: moving further out is forbidden, moving inward allowed.
    assert_eq!(h.step_limit(v(3.0, 0.0), v(1.0, 0.0)), 0.0);
    assert_eq!(h.step_limit(v(3.0, 0.0), v(-1.0, 0.0)), f64::INFINITY);
}

// ------------------------------------------------------------------------------------------
// Clipping
// ------------------------------------------------------------------------------------------

#[test]
fn clip_square_by_vertical_line_keeps_the_left_part() {
    let sq = square(2.0).as_polygon();
    let h = HalfPlane {
        normal: v(1.0, 0.0),
        offset: 0.5,
    };
    let c = sq.clip(&h);
    assert_vertices(
        c.vertices(),
        &[[0.0, 0.0], [0.5, 0.0], [0.5, 2.0], [0.0, 2.0]],
        1e-15,
    );
    assert!((c.area() - 1.0).abs() < 1e-15);
    assert_eq!(c.centroid(), Some(v(0.25, 1.0)));
    assert!(!c.is_empty());
}

#[test]
fn clip_square_by_oblique_line_cuts_a_corner() {
    // x + y <= 3 in the square [0,2]²: cuts the corner (2,2) off, leaving a pentagon of
    // area 4 - 1/2.
    let sq = square(2.0).as_polygon();
    let n = v(1.0, 1.0) / 2f64.sqrt();
    let h = HalfPlane {
        normal: n,
        offset: 3.0 / 2f64.sqrt(),
    };
    let c = sq.clip(&h);
    assert_vertices(
        c.vertices(),
        &[[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [1.0, 2.0], [0.0, 2.0]],
        1e-14,
    );
    assert!((c.area() - 3.5).abs() < 1e-14);
}

#[test]
fn clip_that_removes_everything_gives_empty() {
    let sq = square(2.0).as_polygon();
    let h = HalfPlane {
        normal: v(1.0, 0.0),
        offset: -1.0,
    };
    let c = sq.clip(&h);
    assert!(c.is_empty());
    assert!(c.vertices().is_empty());
    assert_eq!(c.area(), 0.0);
    assert_eq!(c.centroid(), None);
    assert!(!c.contains(v(0.0, 0.0), 1e-9));
    // Touching from outside along an edge (x <= 0) leaves nothing of positive area either.
    let touch = HalfPlane {
        normal: v(1.0, 0.0),
        offset: 0.0,
    };
    assert!(sq.clip(&touch).is_empty());
    // Clipping an empty polygon stays empty.
    assert!(ConvexPolygon::default().clip(&h).is_empty());
}

#[test]
fn clip_through_a_vertex_yields_no_duplicate_vertex() {
    // The diagonal x + y <= 2 passes exactly through corners (2,0) and (0,2).
    let sq = square(2.0).as_polygon();
    let n = v(1.0, 1.0) / 2f64.sqrt();
    let h = HalfPlane {
        normal: n,
        offset: 2.0 / 2f64.sqrt(),
    };
    let c = sq.clip(&h);
    assert_vertices(c.vertices(), &[[0.0, 0.0], [2.0, 0.0], [0.0, 2.0]], 1e-15);
    assert!((c.area() - 2.0).abs() < 1e-15);
    // A line touching one corner only, from the inside: unchanged.
    let corner = HalfPlane {
        normal: n,
        offset: 4.0 / 2f64.sqrt(),
    };
    assert_eq!(sq.clip(&corner), sq);
    // Nearly through a vertex (1e-14 off): still no extra vertex.
    let near = HalfPlane {
        normal: n,
        offset: 2.0 / 2f64.sqrt() + 1e-14,
    };
    assert_eq!(sq.clip(&near).vertices().len(), 3);
}

#[test]
fn clip_in_place_matches_clip_and_reuses_scratch() {
    let region = ConvexRegion::new(&PAPER).unwrap();
    let h = HalfPlane::bisector(v(8.0, 7.0), v(10.0, 10.0));
    let expected = region.as_polygon().clip(&h);
    let mut p = region.as_polygon();
    let mut scratch = Vec::with_capacity(16);
    let cap = scratch.capacity();
    p.clip_in_place(&h, &mut scratch);
    assert_eq!(p, expected);
    assert!(p.vertices().len() >= 3);
    // Area of both sides adds up to the region.
    let other = HalfPlane {
        normal: -h.normal,
        offset: -h.offset,
    };
    let q = region.as_polygon().clip(&other);
    assert!((p.area() + q.area() - 217.5).abs() < 1e-12);
    assert!(scratch.capacity() >= cap.min(p.vertices().len()));
}

#[test]
fn clip_by_nan_half_plane_leaves_polygon_unchanged() {
    let sq = square(1.0).as_polygon();
    let h = HalfPlane::bisector(v(0.5, 0.5), v(0.5, 0.5));
    assert_eq!(sq.clip(&h), sq);
}

#[test]
fn polygon_contains_and_max_distance() {
    let sq = square(2.0).as_polygon();
    assert!(sq.contains(v(1.0, 1.0), 0.0));
    assert!(sq.contains(v(2.0, 2.0), 0.0));
    assert!(!sq.contains(v(2.1, 1.0), 0.0));
    assert!(sq.contains(v(2.05, 1.0), 0.1));
    assert_eq!(sq.max_distance_sq(v(0.5, 0.5)), 4.5);
    assert_eq!(ConvexPolygon::default().max_distance_sq(v(0.0, 0.0)), 0.0);
    assert_eq!(ConvexPolygon::from(&square(3.0)).area(), 9.0);
}

// ------------------------------------------------------------------------------------------
// Properties
// ------------------------------------------------------------------------------------------

/// A regular polygon with `k` corners, radius `r`, centre `c`, rotated by `phase`.
/// The kinds of cut [`clipper_sequence`] applies: a line at a random offset, a line through
/// one current vertex, a chord through two current vertices (the degenerate cases of the
/// clip: vertices on the line, no crossing points), or a line cutting off a sliver at one
/// vertex (one vertex more).
fn cut_for(vs: &[Vec2], kind: u8, a: f64, b: f64, i: usize, j: usize, scale: f64) -> HalfPlane {
    let n = Vec2::new(a.cos(), a.sin());
    let centre = vs.iter().fold(Vec2::zeros(), |s, v| s + v) / vs.len().max(1) as f64;
    match kind % 4 {
        0 => HalfPlane {
            normal: n,
            offset: n.dot(&centre) + b * 0.5 * scale,
        },
        3 if !vs.is_empty() => {
            let p = vs[i % vs.len()];
            let normal = (p - centre).normalize();
            HalfPlane {
                normal,
                offset: normal.dot(&p) - b.abs() * 1e-3 * scale,
            }
        }
        1 if !vs.is_empty() => HalfPlane {
            normal: n,
            offset: n.dot(&vs[i % vs.len()]),
        },
        _ if vs.len() >= 2 => {
            let (p, q) = (
                vs[i % vs.len()],
                vs[(i + 1 + j % (vs.len() - 1)) % vs.len()],
            );
            let d = q - p;
            let len = d.norm();
            let normal = if b < 0.0 { 1.0 } else { -1.0 } * Vec2::new(d.y / len, -d.x / len);
            HalfPlane {
                normal,
                offset: normal.dot(&p),
            }
        }
        _ => HalfPlane {
            normal: n,
            offset: b,
        },
    }
}

/// Clips `corners` by a sequence of cuts with [`LabelledClipper::clip`] and with
/// [`discoverage::geometry::LabelledPolygon::clip_in_place`], asserting the same return
/// value, vertices and tags (bit for bit) after every cut.
fn clipper_sequence(corners: &[[f64; 2]], cuts: &[(u8, f64, f64, usize, usize)]) {
    let region = ConvexRegion::new(corners).unwrap();
    let scale = region.scale();
    let start = region.as_labelled_polygon();
    let mut reference = start.clone();
    let mut scratch = LabelledScratch::default();
    let mut clipper = LabelledClipper::default();
    // A clipper reused from an unrelated polygon must start over cleanly.
    clipper.reset(&square(3.0).as_labelled_polygon());
    clipper.clip(&HalfPlane::bisector(v(1.0, 1.0), v(2.0, 2.0)), 99);
    clipper.reset(&start);
    assert_eq!(clipper.vertices(), reference.vertices());
    for (id, &(kind, a, b, i, j)) in cuts.iter().enumerate() {
        let h = cut_for(reference.vertices(), kind, a, b, i, j, scale);
        let changed = reference.clip_in_place(&h, id, &mut scratch);
        assert_eq!(clipper.clip(&h, id), changed, "cut {id}: {h:?}");
        assert_eq!(clipper.vertices(), reference.vertices(), "cut {id}: {h:?}");
        assert_eq!(clipper.tags(), reference.tags(), "cut {id}: {h:?}");
        assert_eq!(clipper.is_empty(), reference.is_empty());
        let p = v(a, b);
        assert_eq!(clipper.max_distance_sq(p), reference.max_distance_sq(p));
    }
    assert_eq!(clipper.to_polygon(), reference.to_polygon());
}

#[test]
fn clipper_spills_to_the_heap_when_a_clip_outgrows_the_inline_arrays() {
    // A regular polygon with exactly INLINE_VERTICES corners: cutting one corner off makes
    // INLINE_VERTICES + 1 vertices, so the second clip continues on heap buffers.
    let corners = regular(INLINE_VERTICES, 10.0, (1.0, 2.0), 0.1);
    let cuts = [
        (3, 0.0, 0.5, 0, 0),
        (3, 0.0, 0.5, 5, 0),
        (0, 4.0, 0.2, 0, 0),
    ];
    clipper_sequence(&corners, &cuts);
    // More corners than fit: the clipper works on the heap from the start.
    clipper_sequence(&regular(INLINE_VERTICES + 5, 3.0, (0.0, 0.0), 0.0), &cuts);
}

fn regular(k: usize, r: f64, c: (f64, f64), phase: f64) -> Vec<[f64; 2]> {
    (0..k)
        .map(|i| {
            let a = phase + std::f64::consts::TAU * i as f64 / k as f64;
            [c.0 + r * a.cos(), c.1 + r * a.sin()]
        })
        .collect()
}

fn assert_convex_ccw(vs: &[Vec2], scale: f64) {
    let n = vs.len();
    for k in 0..n {
        let (a, b, c) = (vs[k], vs[(k + 1) % n], vs[(k + 2) % n]);
        assert!(a != b, "duplicate consecutive vertex {a:?} in {vs:?}");
        let turn = (b - a).perp(&(c - b));
        assert!(
            turn >= -1e-12 * scale * scale,
            "turn {turn} at {b:?} in {vs:?}"
        );
    }
}

proptest! {
    #[test]
    fn regular_polygons_are_accepted_in_either_orientation(
        k in 3usize..40, r in 0.01f64..1e4, cx in -1e3f64..1e3, cy in -1e3f64..1e3,
        phase in 0.0f64..7.0,
    ) {
        let ccw = regular(k, r, (cx, cy), phase);
        let cw: Vec<[f64; 2]> = ccw.iter().rev().copied().collect();
        let a = ConvexRegion::new(&ccw).unwrap();
        let b = ConvexRegion::new(&cw).unwrap();
        prop_assert_eq!(a.corners(), b.corners());
        let exact = 0.5 * k as f64 * r * r * (std::f64::consts::TAU / k as f64).sin();
        prop_assert!((a.area() - exact).abs() <= 1e-9 * exact);
        prop_assert!((a.centroid() - Vec2::new(cx, cy)).norm() <= 1e-9 * (r + cx.abs() + cy.abs()));
        prop_assert!(a.contains(a.centroid()));
    }

    #[test]
    fn clipping_splits_the_area_and_stays_convex(
        k in 3usize..16, r in 0.1f64..100.0, cx in -50f64..50.0, cy in -50f64..50.0,
        phase in 0.0f64..7.0, angle in 0.0f64..7.0, cut in -1.2f64..1.2,
    ) {
        let region = ConvexRegion::new(&regular(k, r, (cx, cy), phase)).unwrap();
        let n = Vec2::new(angle.cos(), angle.sin());
        let offset = n.dot(&Vec2::new(cx, cy)) + cut * r;
        let h = HalfPlane { normal: n, offset };
        let comp = HalfPlane { normal: -n, offset: -offset };
        let p = region.as_polygon();
        let a = p.clip(&h);
        let b = p.clip(&comp);
        prop_assert!((a.area() + b.area() - region.area()).abs() <= 1e-9 * region.area());
        let scale = region.scale();
        for c in [&a, &b] {
            if c.is_empty() {
                prop_assert!(c.vertices().is_empty());
            } else {
                assert_convex_ccw(c.vertices(), scale);
            }
        }
        for q in a.vertices() {
            prop_assert!(h.signed_distance(*q) <= 1e-12 * (1.0 + scale + offset.abs()));
            prop_assert!(region.contains(*q));
        }
    }

    #[test]
    fn clip_by_a_chord_through_two_corners_has_no_duplicates(
        k in 4usize..24, r in 1e-3f64..1e3, cx in -1e4f64..1e4, cy in -1e4f64..1e4,
        phase in 0.0f64..7.0, a in 0usize..24, gap in 2usize..22,
    ) {
        let corners = regular(k, r, (cx, cy), phase);
        let region = ConvexRegion::new(&corners).unwrap();
        let c = region.corners();
        let (i, j) = (a % k, (a + 2 + gap % (k - 3).max(1)) % k);
        prop_assume!(i != j);
        // The line through corners i and j, both ways round.
        let h = HalfPlane::bisector(Vec2::zeros(), Vec2::new(c[j].y - c[i].y, c[i].x - c[j].x));
        let h = HalfPlane { normal: h.normal, offset: h.normal.dot(&c[i]) };
        let comp = HalfPlane { normal: -h.normal, offset: -h.offset };
        let p = region.as_polygon();
        let (x, y) = (p.clip(&h), p.clip(&comp));
        prop_assert!((x.area() + y.area() - region.area()).abs() <= 1e-9 * region.area());
        let count = |q: &ConvexPolygon| q.vertices().len();
        // The chord splits the k corners into two chains sharing corners i and j: no
        // crossing points are added.
        prop_assert_eq!(count(&x) + count(&y), k + 2, "{:?} | {:?}", x.vertices(), y.vertices());
        for q in [&x, &y] {
            assert_convex_ccw(q.vertices(), region.scale());
        }
    }

    #[test]
    fn clipper_matches_clip_in_place_bit_for_bit(
        k in 3usize..48, r in 1e-3f64..1e3, cx in -1e4f64..1e4, cy in -1e4f64..1e4,
        phase in 0.0f64..7.0,
        cuts in prop::collection::vec(
            (0u8..4, 0.0f64..7.0, -0.6f64..0.6, 0usize..64, 0usize..64), 1..24),
    ) {
        clipper_sequence(&regular(k, r, (cx, cy), phase), &cuts);
    }
}

/// The states `GridMap::for_region` gives, against `contains` at every cell centre.
fn assert_raster_is_the_inside_test(region: &ConvexRegion, resolution: f64) {
    let grid = discoverage::GridMap::for_region(region, resolution).unwrap();
    let spec = *grid.spec();
    let mut inside = 0;
    for iy in 0..spec.ny {
        for ix in 0..spec.nx {
            let expected = region.contains(spec.centre_of(ix, iy));
            let state = grid.states()[iy * spec.nx + ix];
            assert_eq!(
                state == discoverage::grid::state::UNKNOWN,
                expected,
                "cell ({ix}, {iy}) at {:?}",
                spec.centre_of(ix, iy)
            );
            inside += usize::from(expected);
        }
    }
    assert!(inside > 0);
}

#[test]
fn raster_of_the_region_is_the_inside_test_on_edges_and_flat_edges() {
    // Cell centres exactly on the edges (x = 0.2, 2.2 and y = 0.2, 2.2).
    let aligned = ConvexRegion::new(&[[0.2, 0.2], [2.2, 0.2], [2.2, 2.2], [0.2, 2.2]]).unwrap();
    assert_raster_is_the_inside_test(&aligned, 0.4);
    // An edge within the tolerance of horizontal, and one just outside it.
    let flat = ConvexRegion::new(&[[0.0, 0.0], [10.0, 1e-10], [5.0, 5.0]]).unwrap();
    assert_raster_is_the_inside_test(&flat, 0.1);
    let tilted = ConvexRegion::new(&[[0.0, 0.0], [10.0, 1e-6], [5.0, 5.0]]).unwrap();
    assert_raster_is_the_inside_test(&tilted, 0.1);
    assert_raster_is_the_inside_test(&ConvexRegion::new(&PAPER).unwrap(), 0.4);
    // Far from the origin, where rounding is largest.
    let far =
        ConvexRegion::new(&[[1e6, 1e6], [1e6 + 30.0, 1e6], [1e6 + 12.0, 1e6 + 20.0]]).unwrap();
    assert_raster_is_the_inside_test(&far, 0.25);
}

proptest! {
    #[test]
    fn raster_of_random_regions_is_the_inside_test(
        angles in prop::collection::btree_set(0u32..3600, 3..9),
        rx in 1.0f64..40.0,
        ry in 1.0f64..40.0,
        cx in -50.0f64..50.0,
        cy in -50.0f64..50.0,
        resolution in 0.05f64..2.0,
    ) {
        // Corners on an ellipse, counter-clockwise: convex.
        let corners: Vec<[f64; 2]> = angles
            .iter()
            .map(|&a| {
                let t = a as f64 * std::f64::consts::TAU / 3600.0;
                [cx + rx * t.cos(), cy + ry * t.sin()]
            })
            .collect();
        if let Ok(region) = ConvexRegion::new(&corners) {
            if discoverage::GridMap::for_region(&region, resolution)
                .map(|g| g.states().contains(&discoverage::grid::state::UNKNOWN))
                .unwrap_or(false)
            {
                assert_raster_is_the_inside_test(&region, resolution);
            }
        }
    }
}
