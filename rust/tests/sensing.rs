//! Line-of-sight sensing: on an open map it is the ideal disc, cell for cell; with walls it
//! never sees through one; the grid traversal under it visits exactly the cells a segment
//! crosses, with the touching rules of `docs/algorithm.md` §10.

use discoverage::geometry::ConvexRegion;
use discoverage::grid::{state, GridMap, GridSpec};
use discoverage::random::SplitMix64;
use discoverage::scenario::PAPER_REGION;
use discoverage::sensing::{segment_clear, walk_segment};
use discoverage::{DiscSensor, LosSensor, Seen, SensingRule, Sensor, Truth, Vec2};
use proptest::prelude::*;

/// Senses once from `p` with `sensor` on a fresh copy of `belief`.
fn sense(sensor: &dyn Sensor, truth: &Truth, belief: &GridMap, p: Vec2) -> (GridMap, Seen) {
    let mut b = belief.clone();
    let mut seen = Seen::default();
    sensor.sense(truth, &mut b, p, &mut seen);
    (b, seen)
}

/// Robot positions on a grid of `spec`: random ones, and some on grid lines and corners.
fn positions(spec: &GridSpec, rng: &mut SplitMix64, count: usize) -> Vec<Vec2> {
    let (w, h) = (
        spec.nx as f64 * spec.resolution,
        spec.ny as f64 * spec.resolution,
    );
    let mut out: Vec<Vec2> = (0..count)
        .map(|_| spec.origin + Vec2::new(rng.next_f64() * w, rng.next_f64() * h))
        .collect();
    for k in 0..count / 4 {
        let (ix, iy) = (k % spec.nx, (3 * k) % spec.ny);
        let corner = spec.origin + Vec2::new(ix as f64, iy as f64) * spec.resolution;
        out.push(corner);
        out.push(corner + Vec2::new(0.5 * spec.resolution, 0.0));
        out.push(spec.centre_of(ix, iy));
    }
    out
}

#[test]
fn line_of_sight_equals_the_disc_on_an_open_map() {
    let mut rng = SplitMix64::new(3);
    let spec = GridSpec::new(Vec2::new(-2.0, 1.0), 0.4, 40, 30).unwrap();
    let truth = Truth::Map(GridMap::from_states(spec, vec![state::FREE; spec.len()]).unwrap());
    let belief = GridMap::from_states(spec, vec![state::UNKNOWN; spec.len()]).unwrap();
    let mut compared = 0;
    for p in positions(&spec, &mut rng, 200) {
        for radius in [0.3, 1.0, 2.0, 3.7] {
            let (a, sa) = sense(&DiscSensor::new(radius), &truth, &belief, p);
            let (b, sb) = sense(&LosSensor::new(radius), &truth, &belief, p);
            assert_eq!(a.states(), b.states(), "at {p} radius {radius}");
            assert_eq!(sa, sb, "at {p} radius {radius}");
            compared += sa.free.len();
        }
    }
    assert!(compared > 50_000, "{compared}");
}

#[test]
fn line_of_sight_equals_the_disc_with_the_papers_known_border() {
    // The paper's case: no obstacle inside the convex region; its border occludes nothing.
    let region = ConvexRegion::new(&PAPER_REGION).unwrap();
    let belief = GridMap::for_region(&region, 0.4).unwrap();
    let mut rng = SplitMix64::new(5);
    let mut compared = 0;
    for _ in 0..300 {
        let p = Vec2::new(rng.next_f64() * 20.0, rng.next_f64() * 15.0);
        if !region.contains(p) {
            continue;
        }
        let (a, sa) = sense(&DiscSensor::new(2.0), &Truth::KnownBorder, &belief, p);
        let (b, sb) = sense(&LosSensor::new(2.0), &Truth::KnownBorder, &belief, p);
        assert_eq!(a.states(), b.states());
        assert_eq!(sa, sb);
        compared += 1;
    }
    assert!(compared > 100);
}

/// A map of 1 m cells with random wall cells (a fraction `density`).
fn random_walls(nx: usize, ny: usize, density: f64, rng: &mut SplitMix64) -> GridMap {
    let spec = GridSpec::new(Vec2::zeros(), 1.0, nx, ny).unwrap();
    let states = (0..spec.len())
        .map(|_| {
            if rng.next_f64() < density {
                state::OBSTACLE
            } else {
                state::FREE
            }
        })
        .collect();
    GridMap::from_states(spec, states).unwrap()
}

/// Whether the point `q` (1 m cells from the origin) lies in the interior of a wall cell
/// of `truth` other than `except`, by more than `margin`.
fn inside_a_wall(truth: &GridMap, q: Vec2, except: (usize, usize), margin: f64) -> bool {
    let spec = truth.spec();
    let (ix, iy) = (q.x.floor(), q.y.floor());
    if ix < 0.0 || iy < 0.0 || ix >= spec.nx as f64 || iy >= spec.ny as f64 {
        return false;
    }
    let (ix, iy) = (ix as usize, iy as usize);
    let (fx, fy) = (q.x - ix as f64, q.y - iy as f64);
    (ix, iy) != except
        && truth.state(iy * spec.nx + ix) == state::OBSTACLE
        && fx > margin
        && fx < 1.0 - margin
        && fy > margin
        && fy < 1.0 - margin
}

#[test]
fn line_of_sight_never_sees_through_a_wall() {
    let mut rng = SplitMix64::new(11);
    let (mut seen_cells, mut hidden) = (0usize, 0usize);
    for trial in 0..60 {
        let truth = random_walls(24, 18, 0.08 + 0.2 * (trial % 3) as f64 / 2.0, &mut rng);
        let spec = *truth.spec();
        let belief = GridMap::from_states(spec, vec![state::UNKNOWN; spec.len()]).unwrap();
        let disc_truth = Truth::Map(truth.clone());
        for p in positions(&spec, &mut rng, 8) {
            let (b, seen) = sense(&LosSensor::new(6.0), &disc_truth, &belief, p);
            let (d, _) = sense(&DiscSensor::new(6.0), &disc_truth, &belief, p);
            for c in 0..spec.len() {
                let seen_here = b.state(c) != state::UNKNOWN;
                let in_disc = d.state(c) != state::UNKNOWN;
                assert!(!seen_here || in_disc, "cell {c} seen outside the disc");
                if !in_disc {
                    continue;
                }
                if !seen_here {
                    hidden += 1;
                    continue;
                }
                seen_cells += 1;
                // A cell seen takes its true state.
                assert_eq!(b.state(c), truth.state(c));
                // The sampled ray (a conservative check: it may miss a clipped corner, never
                // invents a crossing) meets no wall before the cell.
                let (cx, cy) = (c % spec.nx, c / spec.nx);
                let q = Vec2::new(cx as f64 + 0.5, cy as f64 + 0.5);
                for k in 0..=2000 {
                    let x = p + (q - p) * (k as f64 / 2000.0);
                    assert!(
                        !inside_a_wall(&truth, x, (cx, cy), 1e-9),
                        "trial {trial}: from {p} cell ({cx}, {cy}) seen through a wall at {x}"
                    );
                }
            }
            assert_eq!(
                seen.free.len() + seen.obstacle.len(),
                b.states().iter().filter(|&&s| s != state::UNKNOWN).count()
            );
        }
    }
    assert!(
        seen_cells > 10_000 && hidden > 1000,
        "{seen_cells} {hidden}"
    );
}

#[test]
fn sight_rules_at_corners_and_edges() {
    // Walls at (2, 2) and (3, 3), diagonal neighbours meeting at the grid point (3, 3);
    // (6, 1) over (6, 2); (7, 5) beside (8, 5).
    let walls = [(2, 2), (3, 3), (6, 1), (6, 2), (7, 5), (8, 5)];
    let blocked =
        |x: i64, y: i64| !(0..10).contains(&x) || !(0..10).contains(&y) || walls.contains(&(x, y));
    let clear = |a: (f64, f64), b: (f64, f64)| {
        segment_clear(Vec2::new(a.0, a.1), Vec2::new(b.0, b.1), true, &blocked)
    };
    // Exactly through the corner between the two diagonal walls: blocked (no gap), from
    // cell centres and from grid points alike.
    assert!(!clear((2.5, 3.5), (3.5, 2.5)));
    assert!(!clear((1.0, 5.0), (5.0, 1.0)));
    // Through a corner of one wall only, touching it: clear.
    assert!(clear((1.5, 2.5), (2.5, 1.5)));
    assert!(clear((1.5, 0.5), (2.5, 1.5)));
    assert!(clear((4.5, 2.5), (2.5, 0.5)));
    // From grid point to grid point within one cell.
    assert!(clear((1.0, 0.0), (2.0, 1.0)));
    // Along the edge of one wall: clear; along the edge between two walls: blocked.
    assert!(clear((2.0, 1.5), (2.0, 2.9)));
    assert!(clear((5.0, 0.5), (5.0, 3.5)));
    assert!(clear((7.0, 0.5), (7.0, 3.5)));
    assert!(!clear((8.0, 5.2), (8.0, 5.8)));
    assert!(!clear((8.0, 4.5), (8.0, 6.5)));
    assert!(clear((7.0, 4.5), (7.0, 6.5)));
    // Into a wall cell.
    assert!(!clear((7.0, 0.5), (6.0, 3.5)));
    assert!(!clear((6.5, 1.5), (6.5, 2.5)));
    // Through the middle of a wall: blocked, in both directions.
    assert!(!clear((0.5, 2.5), (4.5, 2.5)));
    assert!(!clear((4.5, 2.5), (0.5, 2.5)));
    // The cell at the end is left out on request: a sensor sees a wall's own centre.
    assert!(!clear((0.5, 2.5), (2.5, 2.5)));
    assert!(segment_clear(
        Vec2::new(0.5, 2.5),
        Vec2::new(2.5, 2.5),
        false,
        &blocked
    ));
    // Outside the grid counts as blocked; a non-finite end blocks.
    assert!(!clear((0.5, 0.5), (-0.5, 0.5)));
    assert!(!clear((0.5, 0.5), (f64::NAN, 0.5)));
}

/// The cells whose open interior the segment `a -> b` meets (a brute-force clip).
fn crossed(a: Vec2, b: Vec2) -> Vec<(i64, i64)> {
    let d = b - a;
    let (x0, x1) = (
        a.x.min(b.x).floor() as i64 - 1,
        a.x.max(b.x).floor() as i64 + 1,
    );
    let (y0, y1) = (
        a.y.min(b.y).floor() as i64 - 1,
        a.y.max(b.y).floor() as i64 + 1,
    );
    let mut out = Vec::new();
    for y in y0..=y1 {
        for x in x0..=x1 {
            let (mut t0, mut t1) = (0.0f64, 1.0f64);
            let mut ok = true;
            for (p, q) in [
                (-d.x, a.x - x as f64),
                (d.x, (x + 1) as f64 - a.x),
                (-d.y, a.y - y as f64),
                (d.y, (y + 1) as f64 - a.y),
            ] {
                if p == 0.0 {
                    ok &= q > 0.0;
                } else if p < 0.0 {
                    t0 = t0.max(q / p);
                } else {
                    t1 = t1.min(q / p);
                }
            }
            if ok && t1 - t0 > 1e-9 {
                out.push((x, y));
            }
        }
    }
    out.sort();
    out
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn the_traversal_visits_exactly_the_cells_a_segment_crosses(
        ax in -3.0f64..13.0, ay in -3.0f64..13.0, bx in -3.0f64..13.0, by in -3.0f64..13.0,
    ) {
        let (a, b) = (Vec2::new(ax, ay), Vec2::new(bx, by));
        let mut cells = Vec::new();
        let mut last_t = 0.0;
        walk_segment(a, b, |p| {
            assert!(p.t >= last_t - 1e-12, "pieces in order");
            last_t = p.t;
            if p.a == p.b {
                cells.push(p.a);
            }
            true
        });
        let mut sorted = cells.clone();
        sorted.sort();
        sorted.dedup();
        prop_assert_eq!(sorted.len(), cells.len(), "no cell twice");
        // Every cell whose interior the segment crosses, and (rounding aside) no other.
        let truth = crossed(a, b);
        for c in &truth {
            prop_assert!(sorted.contains(c), "missed {:?}", c);
        }
        prop_assert!(sorted.len() <= truth.len() + 2);
    }

    #[test]
    fn centre_to_centre_segments_find_corners_exactly(
        ax in 0i64..12, ay in 0i64..12, k in 1i64..5, sx in prop::bool::ANY, sy in prop::bool::ANY,
    ) {
        // A diagonal from a cell centre to another: it passes exactly through k corners.
        let (dx, dy) = (if sx { k } else { -k }, if sy { k } else { -k });
        let a = Vec2::new(ax as f64 + 0.5, ay as f64 + 0.5);
        let b = a + Vec2::new(dx as f64, dy as f64);
        let mut corners = 0;
        let mut cells = 0;
        walk_segment(a, b, |p| {
            if p.a == p.b { cells += 1 } else { corners += 1 }
            true
        });
        prop_assert_eq!(corners, k);
        prop_assert_eq!(cells, k + 1);
    }
}

#[test]
fn the_sensing_rule_decides_which_cells_of_the_disc_are_seen() {
    // A robot at a cell centre of 1 m cells, r = 1 m: its cell and the four neighbours have
    // their centres within r; only its own cell lies whole inside; its 3 x 3 block touches.
    let spec = GridSpec::new(Vec2::zeros(), 1.0, 9, 9).unwrap();
    let p = Vec2::new(4.5, 4.5);
    let count = |rule: SensingRule| {
        let mut cells = Vec::new();
        DiscSensor { radius: 1.0, rule }.footprint(&Truth::KnownBorder, &spec, p, &mut cells);
        let mut grid = GridMap::from_states(spec, vec![state::UNKNOWN; 81]).unwrap();
        let mut seen = Seen::default();
        DiscSensor { radius: 1.0, rule }.sense(&Truth::KnownBorder, &mut grid, p, &mut seen);
        assert_eq!(
            seen.free.len(),
            cells.len(),
            "{rule:?}: sense and footprint agree"
        );
        cells.len()
    };
    assert_eq!(count(SensingRule::Centre), 5);
    assert_eq!(count(SensingRule::CellInside), 1);
    assert_eq!(count(SensingRule::CellTouches), 9);
    // The names round-trip; a wrong one names the key.
    for rule in SensingRule::ALL {
        assert_eq!(SensingRule::from_name(rule.name()).unwrap(), rule);
    }
    let e = SensingRule::from_name("inside").unwrap_err().to_string();
    assert!(e.contains("sensing_rule"), "{e}");
}
