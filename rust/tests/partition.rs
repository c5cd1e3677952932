//! Integration tests of `discoverage::partition`: Voronoi cells within the region and the
//! nearest-robot ownership rule (algorithm.md section 4).

use discoverage::frontier::FrontierCache;
use discoverage::geometry::{ConvexPolygon, ConvexRegion, HalfPlane, Vec2};
use discoverage::grid::{GridMap, GridSpec};
use discoverage::partition::{
    voronoi_cells, voronoi_cells_indexed, Cell, ConvexPartition, Partition, RobotIndex,
};
use proptest::prelude::*;

fn v(x: f64, y: f64) -> Vec2 {
    Vec2::new(x, y)
}

fn square(side: f64) -> ConvexRegion {
    ConvexRegion::new(&[[0.0, 0.0], [side, 0.0], [side, side], [0.0, side]]).unwrap()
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

/// The cell by definition: the region clipped by all N - 1 bisectors, in index order.
fn brute_force_cell(region: &ConvexRegion, positions: &[Vec2], i: usize) -> ConvexPolygon {
    let mut p = region.as_polygon();
    for (j, q) in positions.iter().enumerate() {
        if j != i {
            p = p.clip(&HalfPlane::bisector(positions[i], *q));
        }
    }
    p
}

/// The owner by definition: smallest (dx*dx + dy*dy, index).
fn brute_force_nearest(positions: &[Vec2], q: Vec2) -> usize {
    let mut best = (f64::INFINITY, usize::MAX);
    for (j, p) in positions.iter().enumerate() {
        let dx = q.x - p.x;
        let dy = q.y - p.y;
        let d2 = dx * dx + dy * dy;
        let before = |b: usize| b == usize::MAX || (p.x, p.y) < (positions[b].x, positions[b].y);
        if d2 < best.0 || (d2 == best.0 && before(best.1)) {
            best = (d2, j);
        }
    }
    best.1
}

/// Vertex count after merging consecutive vertices closer than `tol`.
fn distinct_vertex_count(vs: &[Vec2], tol: f64) -> usize {
    let mut kept: Vec<Vec2> = Vec::new();
    for p in vs {
        if kept.last().is_none_or(|q| (p - q).norm() > tol) {
            kept.push(*p);
        }
    }
    while kept.len() > 1 && (kept[0] - kept[kept.len() - 1]).norm() <= tol {
        kept.pop();
    }
    kept.len()
}

/// All the partition properties, and agreement with the brute force.
fn check_partition(region: &ConvexRegion, positions: &[Vec2], cells: &[Cell]) {
    let scale = region.scale();
    let n = positions.len();
    assert_eq!(cells.len(), n);
    let total: f64 = cells.iter().map(|c| c.polygon.area()).sum();
    assert!(
        (total - region.area()).abs() <= 1e-9 * region.area(),
        "areas sum to {total}, region {}",
        region.area()
    );
    for (i, cell) in cells.iter().enumerate() {
        let vs = cell.polygon.vertices();
        assert!(vs.len() >= 3, "cell {i} is empty");
        assert!(
            cell.polygon.contains(positions[i], 1e-9),
            "robot {i} at {:?} not in its cell {vs:?}",
            positions[i]
        );
        for k in 0..vs.len() {
            let (a, b, c) = (vs[k], vs[(k + 1) % vs.len()], vs[(k + 2) % vs.len()]);
            assert!(a != b, "cell {i}: duplicate vertex {a:?}");
            let turn = (b - a).perp(&(c - b));
            assert!(
                turn >= -1e-12 * scale * scale,
                "cell {i}: turn {turn} at {b:?}"
            );
            assert!(
                region.contains(a),
                "cell {i}: vertex {a:?} outside the region"
            );
        }
        // Neighbours: ascending, symmetric, and exactly the robots that share a boundary
        // edge with the cell (long edges must be listed; listed ones must share some edge).
        assert!(cell.neighbours.windows(2).all(|w| w[0] < w[1]));
        for &j in &cell.neighbours {
            assert!(j != i && j < n);
            assert!(
                cells[j].neighbours.contains(&i),
                "neighbours not symmetric: {i} lists {j}, {j} lists {:?}",
                cells[j].neighbours
            );
        }
        let on_bisector = |q: Vec2, j: usize| {
            let h = HalfPlane::bisector(positions[i], positions[j]);
            h.signed_distance(q).abs() <= 1e-9 * (1.0 + scale)
        };
        for k in 0..vs.len() {
            let (a, b) = (vs[k], vs[(k + 1) % vs.len()]);
            for j in 0..n {
                if j != i && on_bisector(a, j) && on_bisector(b, j) && (b - a).norm() > 1e-6 * scale
                {
                    assert!(
                        cell.neighbours.contains(&j),
                        "cell {i}: edge {a:?} -> {b:?} lies on the bisector to {j}, \
                         neighbours {:?}",
                        cell.neighbours
                    );
                }
            }
        }
        for &j in &cell.neighbours {
            let shares = (0..vs.len())
                .any(|k| on_bisector(vs[k], j) && on_bisector(vs[(k + 1) % vs.len()], j));
            assert!(
                shares,
                "cell {i} lists {j} but has no edge on that bisector"
            );
        }
        // Brute force.
        let bf = brute_force_cell(region, positions, i);
        assert!(
            (bf.area() - cell.polygon.area()).abs() <= 1e-9 * region.area(),
            "cell {i}: area {} vs brute force {}",
            cell.polygon.area(),
            bf.area()
        );
        let tol = 1e-9 * scale;
        assert_eq!(
            distinct_vertex_count(vs, tol),
            distinct_vertex_count(bf.vertices(), tol),
            "cell {i}: {vs:?} vs brute force {:?}",
            bf.vertices()
        );
    }
}

// ------------------------------------------------------------------------------------------
// Fixed cases
// ------------------------------------------------------------------------------------------

#[test]
fn two_robots_in_a_square_split_it_at_the_bisector() {
    let region = square(2.0);
    let positions = [v(0.5, 1.0), v(1.5, 1.0)];
    let cells = voronoi_cells(&region, &positions);
    assert_eq!(cells.len(), 2);
    assert_vertices(
        cells[0].polygon.vertices(),
        &[[0.0, 0.0], [1.0, 0.0], [1.0, 2.0], [0.0, 2.0]],
        1e-12,
    );
    assert_vertices(
        cells[1].polygon.vertices(),
        &[[1.0, 0.0], [2.0, 0.0], [2.0, 2.0], [1.0, 2.0]],
        1e-12,
    );
    assert_eq!(cells[0].neighbours, vec![1]);
    assert_eq!(cells[1].neighbours, vec![0]);
    assert!((cells[0].polygon.area() - 2.0).abs() < 1e-12);
    assert_eq!(cells[0].polygon.centroid(), Some(v(0.5, 1.0)));
}

#[test]
fn one_robot_owns_the_whole_region() {
    let region = ConvexRegion::new(&[
        [0.0, 0.0],
        [2.0, 8.0],
        [6.0, 15.0],
        [15.0, 14.0],
        [19.0, 12.0],
        [20.0, 10.0],
        [14.0, 0.0],
    ])
    .unwrap();
    let cells = voronoi_cells(&region, &[v(8.0, 7.0)]);
    assert_eq!(cells.len(), 1);
    assert_eq!(cells[0].polygon.vertices(), region.corners());
    assert!(cells[0].neighbours.is_empty());
    assert!(voronoi_cells(&region, &[]).is_empty());
}

#[test]
fn paper_start_positions_partition_the_paper_region() {
    let region = ConvexRegion::new(&[
        [0.0, 0.0],
        [2.0, 8.0],
        [6.0, 15.0],
        [15.0, 14.0],
        [19.0, 12.0],
        [20.0, 10.0],
        [14.0, 0.0],
    ])
    .unwrap();
    let positions = [
        v(8.0, 7.0),
        v(9.0, 6.0),
        v(10.0, 9.0),
        v(10.0, 10.0),
        v(11.0, 9.0),
    ];
    let cells = voronoi_cells(&region, &positions);
    check_partition(&region, &positions, &cells);
    // Robot 3 (10, 10) is separated from robot 1 (9, 6) by robots 2 and 4.
    assert_eq!(cells[3].neighbours, vec![0, 2, 4]);
    assert!(!cells[1].neighbours.contains(&3));
}

#[test]
fn four_robots_on_a_square_meet_in_one_corner_without_diagonal_neighbours() {
    // The diagonal bisectors pass exactly through the common corner (2, 2): they touch each
    // cell at a vertex only, so they are not neighbours.
    let region = square(4.0);
    let positions = [v(1.0, 1.0), v(3.0, 1.0), v(1.0, 3.0), v(3.0, 3.0)];
    let cells = voronoi_cells(&region, &positions);
    assert_vertices(
        cells[0].polygon.vertices(),
        &[[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]],
        1e-12,
    );
    assert_vertices(
        cells[3].polygon.vertices(),
        &[[2.0, 2.0], [4.0, 2.0], [4.0, 4.0], [2.0, 4.0]],
        1e-12,
    );
    assert_eq!(cells[0].neighbours, vec![1, 2]);
    assert_eq!(cells[1].neighbours, vec![0, 3]);
    assert_eq!(cells[2].neighbours, vec![0, 3]);
    assert_eq!(cells[3].neighbours, vec![1, 2]);
}

#[test]
fn collinear_robots_get_strips() {
    let region = square(10.0);
    let positions: Vec<Vec2> = (1..10).map(|k| v(k as f64, 5.0)).collect();
    let cells = voronoi_cells(&region, &positions);
    for (k, cell) in cells.iter().enumerate() {
        let x = (k + 1) as f64;
        let (lo, hi) = (
            if k == 0 { 0.0 } else { x - 0.5 },
            if k == 8 { 10.0 } else { x + 0.5 },
        );
        assert_vertices(
            cell.polygon.vertices(),
            &[[lo, 0.0], [hi, 0.0], [hi, 10.0], [lo, 10.0]],
            1e-12,
        );
    }
    assert_eq!(cells[4].neighbours, vec![3, 5]);
    check_partition(&region, &positions, &cells);
}

#[test]
fn long_lines_of_robots_match_brute_force() {
    // Cells that are long thin strips (every vertex far from its robot) once took O(N) rings
    // each; the search now stops when no robot left can reach a vertex's disc. Lines along
    // x, along y and slanted, evenly and unevenly spaced, in a square and in the paper's
    // region.
    let mut rng = Lcg(11);
    for (region, side) in [
        (square(10.0), 10.0),
        (
            ConvexRegion::new(&discoverage::scenario::PAPER_REGION).unwrap(),
            14.0,
        ),
    ] {
        for layout in 0..4 {
            let n = 300;
            let positions: Vec<Vec2> = (0..n)
                .map(|k| {
                    let u = (k as f64 + 0.5) / n as f64;
                    let u = if layout == 3 {
                        u + 0.2 * rng.next() / n as f64
                    } else {
                        u
                    };
                    match layout {
                        0 => v(0.5 * side, 0.05 * side + 0.9 * side * u),
                        1 => v(0.05 * side + 0.9 * side * u, 0.45 * side),
                        _ => v(0.3 * side + 0.4 * side * u, 0.2 * side + 0.5 * side * u),
                    }
                })
                .filter(|&p| region.contains(p))
                .collect();
            let cells = voronoi_cells(&region, &positions);
            check_partition(&region, &positions, &cells);
        }
    }
}

#[test]
fn clustered_robots_in_a_large_region_match_brute_force() {
    // 100 robots in a 1 m patch of a 1 km square: the outer cells reach the far boundary.
    let region = square(1000.0);
    let mut rng = Lcg(7);
    let positions: Vec<Vec2> = (0..100)
        .map(|_| v(500.0 + rng.next(), 500.0 + rng.next()))
        .collect();
    let cells = voronoi_cells(&region, &positions);
    check_partition(&region, &positions, &cells);
}

#[test]
fn many_robots_partition_on_the_parallel_path_matches_brute_force() {
    let region = ConvexRegion::new(&[
        [0.0, 0.0],
        [2.0, 8.0],
        [6.0, 15.0],
        [15.0, 14.0],
        [19.0, 12.0],
        [20.0, 10.0],
        [14.0, 0.0],
    ])
    .unwrap();
    let mut rng = Lcg(11);
    let mut positions = Vec::new();
    while positions.len() < 300 {
        let q = v(20.0 * rng.next(), 15.0 * rng.next());
        if region.contains(q) {
            positions.push(q);
        }
    }
    let cells = voronoi_cells(&region, &positions);
    check_partition(&region, &positions, &cells);
}

#[test]
fn partition_does_not_depend_on_the_number_of_threads() {
    let region = square(100.0);
    let mut rng = Lcg(3);
    let positions: Vec<Vec2> = (0..2000)
        .map(|_| v(100.0 * rng.next(), 100.0 * rng.next()))
        .collect();
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| voronoi_cells(&region, &positions))
    };
    let one = run(1);
    let two = run(2);
    let four = run(4);
    for ((a, b), c) in one.iter().zip(&two).zip(&four) {
        assert_eq!(a.polygon, b.polygon);
        assert_eq!(a.polygon, c.polygon);
        assert_eq!(a.neighbours, b.neighbours);
        assert_eq!(a.neighbours, c.neighbours);
    }
    // And the cells partition the square.
    let total: f64 = one.iter().map(|c| c.polygon.area()).sum();
    assert!((total - 10_000.0).abs() <= 1e-9 * 10_000.0);
    let index = RobotIndex::new(&positions);
    let again = voronoi_cells_indexed(&region, &index);
    assert!(again.iter().zip(&one).all(|(a, b)| a.polygon == b.polygon));
}

#[test]
fn large_partition_sums_to_the_region_and_keeps_each_robot_inside() {
    let region = square(1000.0);
    let mut rng = Lcg(5);
    let positions: Vec<Vec2> = (0..20_000)
        .map(|_| v(1000.0 * rng.next(), 1000.0 * rng.next()))
        .collect();
    let cells = voronoi_cells(&region, &positions);
    let total: f64 = cells.iter().map(|c| c.polygon.area()).sum();
    assert!((total - 1e6).abs() <= 1e-9 * 1e6, "total {total}");
    let mut edges = 0;
    for (i, c) in cells.iter().enumerate() {
        assert!(c.polygon.contains(positions[i], 1e-9));
        for &j in &c.neighbours {
            assert!(cells[j].neighbours.contains(&i));
        }
        edges += c.neighbours.len();
    }
    // A planar Voronoi diagram has on average just under 6 neighbours per cell.
    let mean = edges as f64 / cells.len() as f64;
    assert!(mean > 5.5 && mean < 6.0, "mean neighbour count {mean}");
}

#[test]
fn nearest_breaks_exact_ties_to_the_smaller_position() {
    let positions = [v(1.0, 1.0), v(0.0, 0.0), v(1.0, 0.0), v(0.0, 1.0)];
    let index = RobotIndex::new(&positions);
    // The centre is equidistant from all four: (0, 0) is the smallest position.
    assert_eq!(index.nearest(v(0.5, 0.5)), 1);
    // Midpoint of robots 1 (0, 0) and 2 (1, 0).
    assert_eq!(index.nearest(v(0.5, 0.0)), 1);
    // Midpoint of 2 (1, 0) and 0 (1, 1): the smaller y.
    assert_eq!(index.nearest(v(1.0, 0.5)), 2);
    assert_eq!(index.nearest(v(0.0, 0.5)), 1);
    assert_eq!(index.nearest(v(-100.0, 0.0)), 1);
    assert_eq!(index.nearest(v(1e9, 1e9)), 0);
    assert_eq!(index.nearest_with_distance_sq(v(2.0, 0.0)), Some((2, 1.0)));
    assert_eq!(RobotIndex::new(&[]).nearest(v(0.0, 0.0)), usize::MAX);
    assert_eq!(
        RobotIndex::new(&[]).nearest_with_distance_sq(v(0.0, 0.0)),
        None
    );
    assert_eq!(index.len(), 4);
    // The same answers whatever the order of the robots (the ring search too: 300 robots on
    // a lattice, every query point equidistant from several).
    let lattice: Vec<Vec2> = (0..300)
        .map(|k| v((k % 20) as f64, (k / 20) as f64))
        .collect();
    let mut reversed = lattice.clone();
    reversed.reverse();
    let (a, b) = (RobotIndex::new(&lattice), RobotIndex::new(&reversed));
    for k in 0..400 {
        let q = v((k % 40) as f64 * 0.5, (k / 40) as f64 * 0.5);
        assert_eq!(lattice[a.nearest(q)], reversed[b.nearest(q)], "query {q:?}");
        assert_eq!(a.nearest(q), brute_force_nearest(&lattice, q));
    }
}

#[test]
fn partition_far_from_the_origin_and_at_small_scale_matches_brute_force() {
    for (offset, side) in [(1e6, 100.0), (-3e5, 1.0), (0.0, 1e-3), (1e4, 1e-2)] {
        let region = ConvexRegion::new(&[
            [offset, offset],
            [offset + side, offset],
            [offset + 1.3 * side, offset + 0.7 * side],
            [offset + 0.2 * side, offset + side],
        ])
        .unwrap();
        let mut rng = Lcg(17);
        let mut positions = Vec::new();
        while positions.len() < 80 {
            let q = v(offset + 1.3 * side * rng.next(), offset + side * rng.next());
            if region.contains(q) {
                positions.push(q);
            }
        }
        let cells = voronoi_cells(&region, &positions);
        check_partition(&region, &positions, &cells);
    }
}

#[test]
fn caller_errors_do_not_panic() {
    let region = square(10.0);
    // Coincident robots: no bisector between them; both get the same cell, and each lists
    // the other among its neighbours.
    let cells = voronoi_cells(&region, &[v(2.0, 2.0), v(2.0, 2.0), v(8.0, 8.0)]);
    assert_eq!(cells[0].polygon, cells[1].polygon);
    assert!((cells[0].polygon.area() - 50.0).abs() < 1e-12);
    assert_eq!(cells[0].neighbours, vec![1, 2]);
    assert_eq!(cells[1].neighbours, vec![0, 2]);
    // A robot outside the region: its cell is what is left of Q on its side (here nothing).
    let cells = voronoi_cells(&region, &[v(5.0, 5.0), v(-30.0, 5.0)]);
    assert!((cells[0].polygon.area() - 100.0).abs() < 1e-12);
    assert!(cells[1].polygon.is_empty());
    assert!(cells[1].neighbours.is_empty());
    // Non-finite positions fall back to one bucket and still answer.
    let odd = [v(f64::NAN, 0.0), v(1.0, 1.0), v(f64::INFINITY, 2.0)];
    let index = RobotIndex::new(&odd);
    assert_eq!(index.nearest(v(1.0, 1.5)), 1);
    assert_eq!(index.nearest(v(f64::NAN, 1.5)), 0);
    let _ = voronoi_cells(&region, &odd);
}

/// A small deterministic generator for the fixed large cases (uniform in [0, 1)).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

// ------------------------------------------------------------------------------------------
// Properties
// ------------------------------------------------------------------------------------------

/// Convex hull (Andrew's monotone chain, strict turns), CCW.
fn convex_hull(mut pts: Vec<[f64; 2]>) -> Vec<[f64; 2]> {
    pts.sort_by(|a, b| a.partial_cmp(b).unwrap());
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let turn = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let mut hull: Vec<[f64; 2]> = Vec::new();
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &[f64; 2]>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for &p in iter {
            while hull.len() >= start + 2
                && turn(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
}

/// A random convex region: a regular polygon or the hull of random points.
fn region_strategy() -> impl Strategy<Value = ConvexRegion> {
    let regular = (
        3usize..12,
        0.5f64..50.0,
        -100f64..100.0,
        -100f64..100.0,
        0.0f64..7.0,
    )
        .prop_map(|(k, r, cx, cy, phase)| {
            let corners: Vec<[f64; 2]> = (0..k)
                .map(|i| {
                    let a = phase + std::f64::consts::TAU * i as f64 / k as f64;
                    [cx + r * a.cos(), cy + r * a.sin()]
                })
                .collect();
            ConvexRegion::new(&corners).unwrap()
        });
    let hull = (
        proptest::collection::vec((0.0f64..30.0, 0.0f64..20.0), 6..30),
        -50f64..50.0,
    )
        .prop_filter_map("degenerate hull", |(pts, shift)| {
            let pts: Vec<[f64; 2]> = pts
                .into_iter()
                .map(|(x, y)| [x + shift, y - shift])
                .collect();
            ConvexRegion::new(&convex_hull(pts)).ok()
        });
    prop_oneof![regular, hull]
}

/// A region and min..max distinct robots inside it (convex combinations of the corners, some
/// on the boundary).
fn scene(min: usize, max: usize) -> impl Strategy<Value = (ConvexRegion, Vec<Vec2>)> {
    (
        region_strategy(),
        proptest::collection::vec(proptest::collection::vec(0.0f64..1.0, 12), min..max),
    )
        .prop_map(|(region, weights)| {
            let c = region.corners().to_vec();
            let mut positions: Vec<Vec2> = Vec::new();
            for w in weights {
                let ws: Vec<f64> = (0..c.len()).map(|k| w[k % w.len()].powi(3)).collect();
                let s: f64 = ws.iter().sum();
                let p = if s > 0.0 {
                    c.iter()
                        .zip(&ws)
                        .fold(Vec2::zeros(), |acc, (q, wk)| acc + q * (wk / s))
                } else {
                    region.centroid()
                };
                if region.contains(p) && !positions.contains(&p) {
                    positions.push(p);
                }
            }
            if positions.is_empty() {
                positions.push(region.centroid());
            }
            (region, positions)
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    #[test]
    fn voronoi_cells_partition_the_region_and_match_brute_force((region, positions) in scene(1, 41)) {
        let cells = voronoi_cells(&region, &positions);
        check_partition(&region, &positions, &cells);
    }

    #[test]
    fn nearest_equals_brute_force_on_random_queries(
        (region, positions) in scene(1, 41),
        queries in proptest::collection::vec((-0.5f64..1.5, -0.5f64..1.5), 1..50),
    ) {
        let index = RobotIndex::new(&positions);
        let (lo, hi) = region.bounding_box();
        for (a, b) in queries {
            let q = Vec2::new(lo.x + a * (hi.x - lo.x), lo.y + b * (hi.y - lo.y));
            prop_assert_eq!(index.nearest(q), brute_force_nearest(&positions, q));
        }
        // Exact ties: midpoints of every pair, and the robots themselves.
        for i in 0..positions.len() {
            prop_assert_eq!(index.nearest(positions[i]), i);
            for j in 0..positions.len() {
                let m = (positions[i] + positions[j]) / 2.0;
                prop_assert_eq!(index.nearest(m), brute_force_nearest(&positions, m));
            }
        }
    }

    #[test]
    fn convex_partition_assigns_every_cell_to_its_brute_force_owner_whatever_the_hints(
        (region, positions) in scene(1, 41),
        stale in proptest::collection::vec(0u32..60, 0..400),
        step in 0.02f64..0.2,
    ) {
        let (lo, hi) = region.bounding_box();
        let size = (hi - lo).norm();
        let res = step * size;
        let nx = ((hi.x - lo.x) / res).ceil() as usize + 1;
        let ny = ((hi.y - lo.y) / res).ceil() as usize + 1;
        let spec = GridSpec::new(lo, res, nx, ny).unwrap();
        let grid = GridMap::from_states(spec, vec![0; spec.len()]).unwrap();
        let mut partition = ConvexPartition::new(region.clone());
        partition.update(&grid, &positions);
        // The cells of the map: their centre in the region (the others are obstacles).
        let cells: Vec<u32> = (0..spec.len() as u32)
            .filter(|&c| region.contains(spec.centre(c as usize)))
            .collect();
        // Hints that are wrong, out of range (>= N) or missing must not change the owners.
        let hints: Vec<FrontierCache> = cells
            .iter()
            .map(|&c| FrontierCache {
                log_weight: 0.0,
                owner: stale.get(c as usize % 500).copied().unwrap_or(u32::MAX),
            })
            .collect();
        let expected: Vec<u32> = cells
            .iter()
            .map(|&c| brute_force_nearest(&positions, spec.centre(c as usize)) as u32)
            .collect();
        prop_assert_eq!(&partition.assign(&spec, &cells, None), &expected);
        prop_assert_eq!(&partition.assign(&spec, &cells, Some(&hints)), &expected);
    }

    #[test]
    fn nearest_equals_brute_force_on_a_lattice_full_of_ties(
        cells in proptest::collection::btree_set((-10i32..10, -10i32..10), 1..80),
        queries in proptest::collection::vec((-30i32..30, -30i32..30), 1..100),
        spacing in prop_oneof![Just(1.0f64), Just(0.25), Just(3.0), Just(1e-3)],
    ) {
        let positions: Vec<Vec2> = cells
            .iter()
            .map(|&(x, y)| Vec2::new(x as f64 * spacing, y as f64 * spacing))
            .collect();
        let index = RobotIndex::new(&positions);
        for (a, b) in queries {
            // Half-lattice points: equidistant from 2 or 4 robots.
            let q = Vec2::new(a as f64 * 0.5 * spacing, b as f64 * 0.5 * spacing);
            prop_assert_eq!(index.nearest(q), brute_force_nearest(&positions, q), "q = {:?}", q);
        }
    }

    #[test]
    fn robots_within_a_reach_are_exactly_the_brute_force_set(
        (region, positions) in scene(1, 200),
        duplicates in 0usize..4,
        reaches in proptest::collection::vec(0.0f64..1.2, 1..6),
    ) {
        // Coincident robots too: the motion cut asks about them.
        let mut positions = positions;
        for k in 0..duplicates.min(positions.len()) {
            positions.push(positions[k]);
        }
        let index = RobotIndex::new(&positions);
        let (lo, hi) = region.bounding_box();
        let scale = (hi - lo).norm();
        for &fraction in &reaches {
            let reach = fraction * scale;
            for (i, &q) in positions.iter().enumerate().step_by(7) {
                let mut found = Vec::new();
                index.for_each_within(q, reach, |j, p| {
                    assert_eq!(p, positions[j]);
                    found.push(j);
                });
                found.sort_unstable();
                let expected: Vec<usize> = (0..positions.len())
                    .filter(|&j| {
                        let d = q - positions[j];
                        d.x * d.x + d.y * d.y < reach * reach
                    })
                    .collect();
                prop_assert_eq!(&found, &expected, "robot {} reach {}", i, reach);
            }
        }
    }

    #[test]
    fn partition_with_many_robots_matches_brute_force((region, positions) in scene(70, 200)) {
        prop_assume!(positions.len() >= 64);
        let cells = voronoi_cells(&region, &positions);
        check_partition(&region, &positions, &cells);
    }
}

#[test]
fn reach_of_zero_infinity_and_nan() {
    let positions: Vec<Vec2> = (0..100)
        .map(|k| v((k % 10) as f64, (k / 10) as f64))
        .collect();
    let index = RobotIndex::new(&positions);
    let count = |reach: f64| {
        let mut n = 0;
        index.for_each_within(v(4.0, 4.0), reach, |_, _| n += 1);
        n
    };
    assert_eq!(count(0.0), 0); // strictly closer than the reach: not even the robot at q
    assert_eq!(count(1.0), 1);
    assert_eq!(count(1.0 + 1e-12), 5);
    assert_eq!(count(f64::INFINITY), 100);
    assert_eq!(count(f64::NAN), 0);
    // Only reach * reach counts, as in the formula: a negative reach is its magnitude.
    assert_eq!(count(3.5), 37);
    assert_eq!(count(-3.5), 37);
}

#[test]
fn coincident_robots_are_listed_as_each_others_neighbours() {
    // Robots may meet when they are free to leave their cells: the tie must stay visible.
    let region = ConvexRegion::new(&[[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0]]).unwrap();
    let p = [
        Vec2::new(1.0, 1.0),
        Vec2::new(3.0, 3.0),
        Vec2::new(1.0, 1.0),
    ];
    let cells = voronoi_cells(&region, &p);
    assert!(
        cells[0].neighbours.contains(&2),
        "{:?}",
        cells[0].neighbours
    );
    assert!(
        cells[2].neighbours.contains(&0),
        "{:?}",
        cells[2].neighbours
    );
    assert!(cells[0].neighbours.contains(&1));
    let index = RobotIndex::new(&p);
    assert_eq!(index.nearest(Vec2::new(0.5, 0.5)), 0);
}
