//! The geodesic partition: on an obstacle-free convex map it is the convex partition to the
//! last bit (ownership, and whole runs); with walls, its path lengths are within 2 % of the
//! exact shortest paths around the obstacle cells (a visibility-graph oracle), and its first
//! waypoints, centroids and motion cut keep robots out of walls and unknown space.

use discoverage::geometry::ConvexRegion;
use discoverage::grid::{state, GridMap, GridSpec, Neighbourhood};
use discoverage::random::SplitMix64;
use discoverage::sensing::{DiscSensor, Truth};
use discoverage::{
    ConvexPartition, EndLimits, GeodesicOptions, GeodesicPartition, MotionLimits, Partition, Parts,
    Scenario, Simulation, Vec2, World,
};
use proptest::prelude::*;

/// A world built as `Simulation::with_parts` builds it for `scenario`: the region's grid,
/// its known border, the ideal disc sensor.
fn paper_world(scenario: &Scenario) -> World {
    let (region, _) = scenario.validate().unwrap();
    let belief = GridMap::for_region(&region, scenario.resolution).unwrap();
    World::new(
        Truth::KnownBorder,
        belief,
        scenario.density.clone(),
        scenario.neighbourhood,
        scenario.robots.iter().map(|r| r.position).collect(),
        scenario.robots.iter().map(|r| r.heading).collect(),
        EndLimits {
            max_iterations: scenario.max_iterations,
            stall_iterations: scenario.stall_iterations,
        },
        &DiscSensor::new(scenario.vision_radius),
    )
    .unwrap()
}

/// Runs `scenario` to its end with the convex partition (`Simulation::new`) and with the
/// geodesic one on the same world, and checks that the two records are the same bits.
fn assert_same_run(scenario: &Scenario) -> usize {
    let mut convex = Simulation::new(scenario).unwrap();
    convex.run().unwrap();
    let region = ConvexRegion::new(&scenario.region).unwrap();
    let parts = Parts {
        partition: Some(Box::new(GeodesicPartition::in_region(
            region,
            GeodesicOptions::default(),
        ))),
        ..Parts::default()
    };
    let mut geodesic = Simulation::with_world(scenario, paper_world(scenario), parts).unwrap();
    geodesic.run().unwrap();
    let (a, b) = (convex.history(), geodesic.history());
    assert_eq!(a.positions.len(), b.positions.len(), "iterations");
    for k in 0..a.positions.len() {
        for (i, (p, q)) in a.positions[k].iter().zip(&b.positions[k]).enumerate() {
            assert_eq!(
                (p.x.to_bits(), p.y.to_bits()),
                (q.x.to_bits(), q.y.to_bits()),
                "iteration {k} robot {i}: {p} vs {q}"
            );
        }
        let bits = |h: &[f64]| h.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&a.headings[k]), bits(&b.headings[k]), "headings {k}");
        assert_eq!(a.metrics[k], b.metrics[k], "metrics {k}");
        assert_eq!(a.newly_by_robot[k], b.newly_by_robot[k], "newly {k}");
    }
    assert_eq!(convex.end_reason(), geodesic.end_reason());
    a.metrics.iter().map(|m| m.fallback_robots).sum()
}

#[test]
fn geodesic_run_equals_the_convex_run_on_paper_fig7() {
    let s = Scenario::preset("paper-fig7").unwrap();
    let fallbacks = assert_same_run(&s);
    // The run covers the centroidal fallback too, not only heading moves.
    assert!(fallbacks > 0, "no fallback move in the run");
}

#[test]
fn geodesic_run_equals_the_convex_run_from_random_starts() {
    let base = Scenario::preset("paper-fig7").unwrap();
    let mut fallbacks = 0;
    for (seed, count) in [(1, 5), (2, 8), (3, 12), (4, 3)] {
        let s = base.with_random_starts(count, seed, 0.5).unwrap();
        fallbacks += assert_same_run(&s);
    }
    assert!(fallbacks > 0);
}

/// A truth of rooms with doors: `nx` x `ny` cells of `res` metres, an outer wall, inner
/// walls every `room` cells in both directions, each wall segment between two crossings
/// opened by a door of `door` cells at a position drawn from `rng`.
fn rooms(
    nx: usize,
    ny: usize,
    res: f64,
    room: usize,
    door: usize,
    rng: &mut SplitMix64,
) -> GridMap {
    let spec = GridSpec::new(Vec2::zeros(), res, nx, ny).unwrap();
    let mut s = vec![state::FREE; spec.len()];
    let wall = |x: usize, y: usize, s: &mut Vec<u8>| s[y * nx + x] = state::OBSTACLE;
    for x in 0..nx {
        wall(x, 0, &mut s);
        wall(x, ny - 1, &mut s);
    }
    for y in 0..ny {
        wall(0, y, &mut s);
        wall(nx - 1, y, &mut s);
    }
    // Vertical walls at x = room, 2 room, ...; horizontal at y = room, ...
    let xs: Vec<usize> = (1..)
        .map(|k| k * room)
        .take_while(|&x| x < nx - 1)
        .collect();
    let ys: Vec<usize> = (1..)
        .map(|k| k * room)
        .take_while(|&y| y < ny - 1)
        .collect();
    for &x in &xs {
        for y in 0..ny {
            wall(x, y, &mut s);
        }
    }
    for &y in &ys {
        for x in 0..nx {
            wall(x, y, &mut s);
        }
    }
    // A door in every wall segment between crossings.
    let mut cuts_x = vec![0];
    cuts_x.extend(&xs);
    cuts_x.push(nx - 1);
    let mut cuts_y = vec![0];
    cuts_y.extend(&ys);
    cuts_y.push(ny - 1);
    for &x in &xs {
        for w in cuts_y.windows(2) {
            let span = w[1] - w[0] - 1;
            if span > door {
                let at = w[0] + 1 + (rng.next_f64() * (span - door) as f64) as usize;
                for y in at..at + door {
                    s[y * nx + x] = state::FREE;
                }
            }
        }
    }
    for &y in &ys {
        for w in cuts_x.windows(2) {
            let span = w[1] - w[0] - 1;
            if span > door {
                let at = w[0] + 1 + (rng.next_f64() * (span - door) as f64) as usize;
                for x in at..at + door {
                    s[y * nx + x] = state::FREE;
                }
            }
        }
    }
    GridMap::from_states(spec, s).unwrap()
}

/// `count` robots at distinct free cell centres of `truth`, drawn from `rng`.
fn free_starts(truth: &GridMap, count: usize, rng: &mut SplitMix64) -> Vec<Vec2> {
    let spec = truth.spec();
    let mut out: Vec<Vec2> = Vec::new();
    while out.len() < count {
        let c = (rng.next_f64() * spec.len() as f64) as usize;
        let q = spec.centre(c);
        if truth.state(c) == state::FREE && !out.contains(&q) {
            // Off the centre, so that rays from the robots are in general position.
            out.push(q + Vec2::new(0.1, -0.07) * spec.resolution);
        }
    }
    out
}

/// A scenario giving the paper's parameters for a world on `truth`.
fn walled_scenario(truth: &GridMap, robots: &[Vec2], radius: f64) -> Scenario {
    let spec = truth.spec();
    let (w, h) = (
        spec.nx as f64 * spec.resolution,
        spec.ny as f64 * spec.resolution,
    );
    let mut s = Scenario::preset("paper-fig7").unwrap();
    s.region = vec![[0.0, 0.0], [w, 0.0], [w, h], [0.0, h]];
    s.density = discoverage::Density::Uniform;
    s.resolution = spec.resolution;
    s.vision_radius = radius;
    s.robots = robots
        .iter()
        .map(|&p| discoverage::RobotStart {
            position: p,
            heading: 0.0,
        })
        .collect();
    s.max_iterations = 3000;
    s.stall_iterations = 200;
    s
}

/// Runs DisCoverage with line-of-sight sensing and the geodesic partition on `truth` from
/// `robots`; checks after every iteration that no robot stands in an obstacle cell of the
/// truth, nor in a cell that was unknown before it moved (nor, with a robot radius, overlaps
/// one); returns the simulation at its end.
fn run_walled(
    truth: &GridMap,
    robots: &[Vec2],
    options: GeodesicOptions,
    robot_radius: f64,
) -> Simulation {
    let mut scenario = walled_scenario(truth, robots, 2.0);
    scenario.controller.robot_radius = robot_radius;
    let sensor = discoverage::LosSensor::new(2.0);
    let spec = *truth.spec();
    let belief = GridMap::from_states(spec, vec![state::UNKNOWN; spec.len()]).unwrap();
    let world = World::new(
        Truth::Map(truth.clone()),
        belief,
        discoverage::Density::Uniform,
        Neighbourhood::Eight,
        robots.to_vec(),
        vec![0.0; robots.len()],
        EndLimits {
            max_iterations: scenario.max_iterations,
            stall_iterations: scenario.stall_iterations,
        },
        &sensor,
    )
    .unwrap();
    let parts = Parts {
        partition: Some(Box::new(GeodesicPartition::new(GeodesicOptions {
            clearance: robot_radius,
            ..options
        }))),
        sensor: Some(Box::new(sensor)),
        ..Parts::default()
    };
    let mut sim = Simulation::with_world(&scenario, world, parts).unwrap();
    let rho = robot_radius / spec.resolution;
    loop {
        let before: Vec<u8> = sim.grid().states().to_vec();
        let end = sim.step().unwrap();
        for (i, p) in sim.positions().iter().enumerate() {
            let g = (*p - spec.origin) / spec.resolution;
            // Every cell the robot's disc (or point) overlaps.
            let (x0, x1) = ((g.x - rho).floor() as i64, (g.x + rho).floor() as i64);
            let (y0, y1) = ((g.y - rho).floor() as i64, (g.y + rho).floor() as i64);
            for y in y0..=y1 {
                for x in x0..=x1 {
                    let (dx, dy) = (
                        (x as f64 - g.x).max(0.0).max(g.x - (x + 1) as f64),
                        (y as f64 - g.y).max(0.0).max(g.y - (y + 1) as f64),
                    );
                    let inside = if rho > 0.0 {
                        dx * dx + dy * dy < rho * rho
                    } else {
                        x == g.x.floor() as i64 && y == g.y.floor() as i64
                    };
                    if !inside {
                        continue;
                    }
                    assert!(
                        x >= 0 && y >= 0 && (x as usize) < spec.nx && (y as usize) < spec.ny,
                        "robot {i} at {p} leaves the grid"
                    );
                    let c = y as usize * spec.nx + x as usize;
                    let k = sim.iteration();
                    assert_eq!(
                        truth.state(c),
                        state::FREE,
                        "iteration {k}: robot {i} at {p} in an obstacle cell ({x}, {y})"
                    );
                    assert!(
                        before[c] == state::FREE,
                        "iteration {k}: robot {i} at {p} entered the unknown cell ({x}, {y})"
                    );
                }
            }
        }
        if end.is_some() {
            return sim;
        }
    }
}

/// Runs of `count` seeds on 48 x 36 maps of rooms with doors (1 to 7 robots each); the
/// iterations each took, panicking on any that did not explore every free cell.
fn explore_rooms(seeds: std::ops::Range<u64>, options: GeodesicOptions) -> Vec<usize> {
    let mut iterations = Vec::new();
    for seed in seeds {
        let mut rng = SplitMix64::new(1000 + seed);
        let truth = rooms(48, 36, 0.4, 12, 3, &mut rng);
        let robots = free_starts(&truth, 1 + (seed as usize % 7), &mut rng);
        let sim = run_walled(&truth, &robots, options, 0.0);
        let summary = sim.summary();
        assert_eq!(
            sim.end_reason(),
            Some(discoverage::EndReason::Complete),
            "seed {seed}: explored {} after {} iterations",
            summary.explored_fraction,
            summary.iterations
        );
        assert_eq!(summary.explored_fraction, 1.0);
        iterations.push(summary.iterations);
    }
    iterations
}

#[test]
fn robots_explore_rooms_with_doors_and_never_enter_walls_or_unknown_space() {
    let iterations = explore_rooms(0..21, GeodesicOptions::default());
    // One robot needs the longest; seven robots finish in a fraction of its time.
    let (one, seven) = (iterations[0], iterations[6]);
    assert!(
        seven * 3 < one,
        "1 robot: {one} iterations, 7 robots: {seven}"
    );
}

#[test]
fn with_paths_through_known_space_only_robots_explore_everything_too() {
    let options = GeodesicOptions {
        known_only: true,
        ..GeodesicOptions::default()
    };
    explore_rooms(0..14, options);
}

#[test]
fn robots_with_a_radius_never_overlap_walls_or_unknown_cells_and_explore_everything() {
    // The disc check is in run_walled; paths keep the radius as clearance at corners.
    for seed in 0..8u64 {
        let mut rng = SplitMix64::new(2000 + seed);
        let truth = rooms(48, 36, 0.4, 12, 3, &mut rng);
        let robots = free_starts(&truth, 1 + (seed as usize % 7), &mut rng);
        let sim = run_walled(&truth, &robots, GeodesicOptions::default(), 0.12);
        assert_eq!(
            sim.end_reason(),
            Some(discoverage::EndReason::Complete),
            "seed {seed}: explored {} after {}",
            sim.summary().explored_fraction,
            sim.iteration()
        );
    }
}

/// The exact shortest-path oracle on a grid of wall cells (grid units, resolution 1): a
/// visibility graph over the wall corners, Dijkstra from each robot. Sight here is its own
/// exact geometry, not the traversal under test: a segment is blocked where it meets the
/// interior of the union of the wall squares (shared edges between two walls included)
/// or passes through a grid point between two diagonal walls.
struct Oracle {
    nx: i64,
    ny: i64,
    wall: Vec<bool>,
    vertices: Vec<Vec2>,
}

impl Oracle {
    fn new(truth: &GridMap) -> Oracle {
        let spec = truth.spec();
        let (nx, ny) = (spec.nx as i64, spec.ny as i64);
        let wall: Vec<bool> = truth
            .states()
            .iter()
            .map(|&s| s == state::OBSTACLE)
            .collect();
        let mut o = Oracle {
            nx,
            ny,
            wall,
            vertices: Vec::new(),
        };
        for y in 0..=ny {
            for x in 0..=nx {
                let around = [o.w(x - 1, y - 1), o.w(x, y - 1), o.w(x - 1, y), o.w(x, y)];
                let walls = around.iter().filter(|&&b| b).count();
                let pinch = (around[0] && around[3]) || (around[1] && around[2]);
                let inside = x > 0 && y > 0 && x < nx && y < ny;
                if inside && (1..4).contains(&walls) && !pinch {
                    o.vertices.push(Vec2::new(x as f64, y as f64));
                }
            }
        }
        o
    }

    /// A wall (outside the grid: not, the grid's rectangle is convex).
    fn w(&self, x: i64, y: i64) -> bool {
        x >= 0 && y >= 0 && x < self.nx && y < self.ny && self.wall[(y * self.nx + x) as usize]
    }

    fn clear(&self, a: Vec2, b: Vec2) -> bool {
        let d = b - a;
        for y in 0..self.ny {
            for x in 0..self.nx {
                if !self.w(x, y) {
                    continue;
                }
                // Liang-Barsky against the open square: the segment meets its interior iff
                // the clipped parameter interval has positive length.
                let (mut t0, mut t1) = (0.0f64, 1.0f64);
                let mut inside = true;
                for (p, q) in [
                    (-d.x, a.x - x as f64),
                    (d.x, (x + 1) as f64 - a.x),
                    (-d.y, a.y - y as f64),
                    (d.y, (y + 1) as f64 - a.y),
                ] {
                    if p == 0.0 {
                        if q <= 0.0 {
                            inside = false;
                        }
                    } else {
                        let r = q / p;
                        if p < 0.0 {
                            t0 = t0.max(r);
                        } else {
                            t1 = t1.min(r);
                        }
                    }
                }
                if inside && t1 - t0 > 1e-12 {
                    return false;
                }
            }
        }
        // Along a grid line between two walls, or through a pinch point.
        let samples = 64 * (d.x.abs() + d.y.abs()).ceil() as usize + 2;
        for k in 1..samples {
            let p = a + d * (k as f64 / samples as f64);
            if p.x == p.x.round() && d.x == 0.0 {
                let (x, y) = (p.x as i64, p.y.floor() as i64);
                if self.w(x - 1, y) && self.w(x, y) {
                    return false;
                }
            }
            if p.y == p.y.round() && d.y == 0.0 {
                let (x, y) = (p.x.floor() as i64, p.y as i64);
                if self.w(x, y - 1) && self.w(x, y) {
                    return false;
                }
            }
        }
        for y in 1..self.ny {
            for x in 1..self.nx {
                let pinch = (self.w(x - 1, y - 1) && self.w(x, y))
                    || (self.w(x, y - 1) && self.w(x - 1, y));
                if !pinch {
                    continue;
                }
                let g = Vec2::new(x as f64, y as f64);
                let (u, v) = (g - a, b - a);
                let t = u.dot(&v) / v.dot(&v);
                if u.x * v.y - u.y * v.x == 0.0 && t > 0.0 && t < 1.0 {
                    return false;
                }
            }
        }
        true
    }

    /// Shortest path lengths from `source` to every vertex (Dijkstra, dense).
    fn from(&self, source: Vec2) -> Vec<f64> {
        let n = self.vertices.len();
        let mut d: Vec<f64> = self
            .vertices
            .iter()
            .map(|&v| {
                if self.clear(source, v) {
                    (v - source).norm()
                } else {
                    f64::INFINITY
                }
            })
            .collect();
        let mut done = vec![false; n];
        for _ in 0..n {
            let Some(u) = (0..n)
                .filter(|&k| !done[k] && d[k].is_finite())
                .min_by(|&a, &b| d[a].total_cmp(&d[b]))
            else {
                break;
            };
            done[u] = true;
            for v in 0..n {
                if !done[v] {
                    let via = d[u] + (self.vertices[v] - self.vertices[u]).norm();
                    if via < d[v] && self.clear(self.vertices[u], self.vertices[v]) {
                        d[v] = via;
                    }
                }
            }
        }
        d
    }

    /// The shortest path length from `source` (with its vertex lengths `d`) to `q`.
    fn to(&self, source: Vec2, d: &[f64], q: Vec2) -> f64 {
        let mut best = if self.clear(source, q) {
            (q - source).norm()
        } else {
            f64::INFINITY
        };
        for (v, &dv) in self.vertices.iter().zip(d) {
            if dv + (q - *v).norm() < best && self.clear(*v, q) {
                best = dv + (q - *v).norm();
            }
        }
        best
    }
}

/// A small map of random wall blocks (1 x 1 to 3 x 2 cells) on a grid of 1 m cells.
fn blocks(nx: usize, ny: usize, count: usize, rng: &mut SplitMix64) -> GridMap {
    let spec = GridSpec::new(Vec2::zeros(), 1.0, nx, ny).unwrap();
    let mut s = vec![state::FREE; spec.len()];
    for _ in 0..count {
        let (w, h) = (
            1 + (rng.next_f64() * 3.0) as usize,
            1 + (rng.next_f64() * 2.0) as usize,
        );
        let (w, h) = if rng.next_f64() < 0.5 { (w, h) } else { (h, w) };
        let x0 = (rng.next_f64() * (nx - w) as f64) as usize;
        let y0 = (rng.next_f64() * (ny - h) as f64) as usize;
        for y in y0..y0 + h {
            for x in x0..x0 + w {
                s[y * nx + x] = state::OBSTACLE;
            }
        }
    }
    GridMap::from_states(spec, s).unwrap()
}

/// Map `seed` of the oracle tests: a grid of 14-18 x 10-13 cells with 6-13 wall blocks and
/// one to three robots in free cells, off their centres.
fn block_map_case(seed: u64) -> (GridMap, Vec<Vec2>) {
    let mut rng = SplitMix64::new(77 + seed);
    let (nx, ny) = (14 + seed as usize % 5, 10 + seed as usize % 4);
    let truth = blocks(nx, ny, 6 + seed as usize % 8, &mut rng);
    let robots = free_starts(&truth, 1 + seed as usize % 3, &mut rng)
        .into_iter()
        .map(|p| p + Vec2::new(rng.next_f64() - 0.5, rng.next_f64() - 0.5) * 0.6)
        .collect();
    (truth, robots)
}

#[test]
fn path_lengths_are_within_two_percent_of_the_visibility_graph_shortest_paths() {
    let (mut compared, mut worst, mut over_half_percent) = (0usize, 0.0f64, 0usize);
    for seed in 0..40u64 {
        let (truth, robots) = block_map_case(seed);
        let oracle = Oracle::new(&truth);
        let from: Vec<Vec<f64>> = robots.iter().map(|&r| oracle.from(r)).collect();
        let mut g = GeodesicPartition::new(GeodesicOptions::default());
        g.update(&truth, &robots);
        let spec = truth.spec();
        for c in 0..spec.len() {
            if truth.state(c) != state::FREE {
                assert_eq!(g.owner_of(c), None, "seed {seed}: wall cell {c} labelled");
                continue;
            }
            let q = spec.centre(c);
            let exact: Vec<f64> = (0..robots.len())
                .map(|i| oracle.to(robots[i], &from[i], q))
                .collect();
            let best = exact.iter().copied().fold(f64::INFINITY, f64::min);
            let (Some(owner), Some(length)) = (g.owner_of(c), g.path_length(c)) else {
                assert!(
                    best.is_infinite(),
                    "seed {seed}: cell {c} reachable ({best}) but unlabelled"
                );
                continue;
            };
            assert!(
                best.is_finite(),
                "seed {seed}: cell {c} labelled but unreachable"
            );
            // A real path: never shorter than the shortest (the corner offset only adds),
            // at most 2 % longer.
            assert!(
                length >= best - 1e-9,
                "seed {seed}: cell {c}: {length} shorter than the shortest path {best}"
            );
            let excess = (length - best) / best.max(1e-12);
            assert!(
                length <= best * 1.02 + 1e-6,
                "seed {seed}: cell {c}: {length} vs shortest {best} ({:.2} %)",
                100.0 * excess
            );
            // The owner's own shortest path is no longer than the found one, and the owner
            // is a nearest robot up to the 2 %.
            assert!(exact[owner] <= length + 1e-9);
            assert!(
                exact[owner] <= best * 1.02 + 1e-6,
                "seed {seed}: cell {c} owner {owner}"
            );
            // The apparent point is at the path's length, along the first segment.
            let a = g.apparent_point(owner, q);
            assert!(((a - robots[owner]).norm() - length).abs() < 1e-9);
            worst = worst.max(excess);
            over_half_percent += (excess > 0.005) as usize;
            compared += 1;
        }
    }
    eprintln!(
        "{compared} cells, worst excess {:.3} %, {over_half_percent} above 0.5 %",
        100.0 * worst
    );
    assert!(compared > 4000, "only {compared} cells compared");
}

/// Checks the geodesic partition against the convex one on an obstacle-free convex map, to
/// the last bit: owners, path lengths, first waypoints, apparent points, centroids and the
/// motion cut for `steps` (which the caller keeps out of unknown cells: a geodesic robot
/// never enters one, a convex one does not know them; in a run, sensing has revealed every
/// cell a step reaches).
fn assert_convex_equivalent(
    geodesic: &mut GeodesicPartition,
    region: &ConvexRegion,
    belief: &GridMap,
    positions: &[Vec2],
    steps: &[Vec2],
) {
    let mut convex = ConvexPartition::new(region.clone());
    convex.update(belief, positions);
    geodesic.update(belief, positions);
    let spec = belief.spec();
    let cells: Vec<u32> = (0..spec.len() as u32)
        .filter(|&c| belief.state(c as usize) != state::OBSTACLE)
        .collect();
    let expected = convex.assign(spec, &cells, None);
    assert_eq!(geodesic.assign(spec, &cells, None), expected);
    for (&c, &o) in cells.iter().zip(&expected) {
        let (c, q) = (c as usize, spec.centre(c as usize));
        let d2 = {
            let (dx, dy) = (q.x - positions[o as usize].x, q.y - positions[o as usize].y);
            dx * dx + dy * dy
        };
        assert_eq!(geodesic.owner_of(c), Some(o as usize));
        assert_eq!(
            geodesic.path_length(c).map(f64::to_bits),
            Some(d2.sqrt().to_bits())
        );
        assert_eq!(geodesic.first_waypoint(c), Some(q));
        assert_eq!(geodesic.apparent_point(o as usize, q), q);
    }
    let paper = discoverage::Scenario::preset("paper-fig7").unwrap().density;
    for i in 0..positions.len() {
        assert!(geodesic.is_voronoi_cell(i), "robot {i}");
        for density in [discoverage::Density::Uniform, paper.clone()] {
            let (a, b) = (
                convex.centroid(i, belief, &density),
                geodesic.centroid(i, belief, &density),
            );
            assert_eq!(
                (a.x.to_bits(), a.y.to_bits()),
                (b.x.to_bits(), b.y.to_bits())
            );
            assert_eq!(geodesic.waypoint(i, a), a);
        }
        for &step in steps {
            for (stay_in_cell, robot_radius) in [(true, 0.0), (false, 0.0), (true, 0.15)] {
                let limits = MotionLimits {
                    stay_in_cell,
                    robot_radius,
                };
                assert_eq!(
                    convex.step_fraction(i, step, &limits).to_bits(),
                    geodesic.step_fraction(i, step, &limits).to_bits(),
                    "robot {i} step {step:?} limits {limits:?} positions {positions:?}"
                );
            }
        }
    }
}

/// Distinct positions in `region` from the unit-square samples `raw`.
fn positions_in(region: &ConvexRegion, raw: &[(f64, f64)]) -> Vec<Vec2> {
    let (lo, hi) = region.bounding_box();
    let mut out: Vec<Vec2> = Vec::new();
    for &(u, v) in raw {
        let p = Vec2::new(lo.x + u * (hi.x - lo.x), lo.y + v * (hi.y - lo.y));
        if region.contains(p) && !out.contains(&p) {
            out.push(p);
        }
    }
    out
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn on_an_obstacle_free_convex_map_the_geodesic_cells_are_the_voronoi_cells(
        raw in prop::collection::vec((0.0f64..1.0, 0.0f64..1.0), 1..14),
        steps in prop::collection::vec((-0.5f64..0.5, -0.5f64..0.5), 4),
        paper in any::<bool>(),
    ) {
        let region = if paper {
            ConvexRegion::new(&discoverage::scenario::PAPER_REGION).unwrap()
        } else {
            ConvexRegion::new(&[[0.0, 0.0], [8.0, 0.0], [8.0, 6.0], [0.0, 6.0]]).unwrap()
        };
        let positions = positions_in(&region, &raw);
        prop_assume!(!positions.is_empty());
        let steps: Vec<Vec2> = steps.iter().map(|&(x, y)| Vec2::new(x, y)).collect();
        let unknown = GridMap::for_region(&region, 0.4).unwrap();
        let mut explored = unknown.clone();
        let mut half = unknown.clone();
        for (c, s) in explored.states_mut().iter_mut().enumerate() {
            if *s == state::UNKNOWN {
                *s = state::FREE;
                if c % 3 != 0 {
                    half.states_mut()[c] = state::FREE;
                }
            }
        }
        let mut geodesic = GeodesicPartition::in_region(region.clone(), GeodesicOptions::default());
        assert_convex_equivalent(&mut geodesic, &region, &explored, &positions, &steps);
        // Unknown cells count as free: the same cells, whatever is explored.
        assert_convex_equivalent(&mut geodesic, &region, &unknown, &positions, &[]);
        assert_convex_equivalent(&mut geodesic, &region, &half, &positions, &[]);
    }

    #[test]
    fn on_an_open_map_of_its_own_the_geodesic_cells_are_the_voronoi_cells_of_the_grid(
        raw in prop::collection::vec((0.0f64..1.0, 0.0f64..1.0), 1..10),
    ) {
        let spec = GridSpec::new(Vec2::new(-1.0, 2.0), 0.5, 15, 11).unwrap();
        let belief = GridMap::from_states(spec, vec![state::FREE; spec.len()]).unwrap();
        let region =
            ConvexRegion::new(&[[-1.0, 2.0], [6.5, 2.0], [6.5, 7.5], [-1.0, 7.5]]).unwrap();
        let positions = positions_in(&region, &raw);
        prop_assume!(!positions.is_empty());
        let mut geodesic = GeodesicPartition::new(GeodesicOptions::default());
        let steps = [Vec2::new(0.3, -0.2), Vec2::new(-5.0, 0.1)];
        assert_convex_equivalent(&mut geodesic, &region, &belief, &positions, &steps);
    }
}

/// A 12 x 8 map of 1 m cells with a wall at column 6, rows 0..=5 (a gap at rows 6, 7).
fn wall_with_gap() -> GridMap {
    let spec = GridSpec::new(Vec2::zeros(), 1.0, 12, 8).unwrap();
    let mut s = vec![state::FREE; spec.len()];
    for y in 0..=5 {
        s[y * 12 + 6] = state::OBSTACLE;
    }
    GridMap::from_states(spec, s).unwrap()
}

#[test]
fn cells_behind_a_wall_go_to_the_robot_with_the_shorter_path_around_it() {
    let belief = wall_with_gap();
    let robots = [Vec2::new(5.5, 1.5), Vec2::new(11.0, 1.5)];
    let mut g = GeodesicPartition::new(GeodesicOptions::default());
    g.update(&belief, &robots);
    // (7, 1) is 2 m from robot 0 in a straight line, through the wall; robot 1 has it at
    // 3.5 m in sight, robot 0 only over the wall's top, about 10 m.
    let cell = 12 + 7;
    assert_eq!(g.owner_of(cell), Some(1));
    assert_eq!(g.path_length(cell), Some(3.5));
    assert_eq!(g.first_waypoint(cell), Some(Vec2::new(7.5, 1.5)));
    // (7, 7), past the gap: robot 0 around the wall's top left corner (6, 6), whose apex
    // sits 1e-3 of a cell off it, into the free cell (5, 6): 6.65 m against robot 1's
    // 6.95 m straight.
    let cell = 7 * 12 + 7;
    let q = Vec2::new(7.5, 7.5);
    let corner = Vec2::new(5.999, 6.001);
    let length = (corner - robots[0]).norm() + (q - corner).norm();
    assert_eq!(g.owner_of(cell), Some(0));
    assert!((g.path_length(cell).unwrap() - length).abs() < 1e-12);
    assert!(length < (q - robots[1]).norm());
    assert_eq!(g.path(cell), vec![robots[0], corner, q]);
    assert_eq!(g.first_waypoint(cell), Some(corner));
    // The objective sees (7, 7) at the path's length, in the first segment's direction.
    let a = g.apparent_point(0, q) - robots[0];
    assert!((a.norm() - length).abs() < 1e-12);
    assert!((a.y.atan2(a.x) - (corner - robots[0]).y.atan2((corner - robots[0]).x)).abs() < 1e-12);
    // Sent to (7.5, 7.5), robot 0 drives toward the corner first.
    assert_eq!(g.waypoint(0, q), corner);
    // Driving east into the wall, it stops just short of it.
    let limits = MotionLimits {
        stay_in_cell: true,
        robot_radius: 0.0,
    };
    let t = g.step_fraction(0, Vec2::new(1.0, 0.0), &limits);
    assert!(t < 0.5 && t > 0.5 - 1e-5, "{t}");
    // With a radius of 0.2 m, 0.2 m short of it.
    let limits = MotionLimits {
        stay_in_cell: true,
        robot_radius: 0.2,
    };
    let t = g.step_fraction(0, Vec2::new(1.0, 0.0), &limits);
    assert!(t < 0.3 && t > 0.3 - 1e-5, "{t}");
}

#[test]
fn a_robot_stays_out_of_the_cells_of_a_robot_that_does_not_see_it() {
    let belief = wall_with_gap();
    // Robot 0 left of the wall at the bottom, robot 1 right of it at the top: the wall is
    // between them. Up the left side, (5, 0..=5) are robot 0's (straight up; robot 1 comes
    // over the wall's top corners, 5.24 m to (5, 5)), but (5, 6) and (5, 7), by the gap,
    // are robot 1's (5 m and 5.1 m straight through the gap, against 6 and 7).
    let robots = [Vec2::new(5.5, 0.5), Vec2::new(10.5, 6.5)];
    let mut g = GeodesicPartition::new(GeodesicOptions::default());
    g.update(&belief, &robots);
    assert_eq!(g.owner_of(5 * 12 + 5), Some(0));
    assert_eq!(g.owner_of(6 * 12 + 5), Some(1));
    assert_eq!(g.owner_of(7 * 12 + 5), Some(1));
    let up = Vec2::new(0.0, 6.0);
    let stay = MotionLimits {
        stay_in_cell: true,
        robot_radius: 0.0,
    };
    // Robot 1 does not see robot 0: no bisector between them, but robot 0 stops where its
    // own cells end, just short of y = 6.
    let t = g.step_fraction(0, up, &stay);
    assert!(t < 5.5 / 6.0 && t > 5.5 / 6.0 - 1e-5, "{t}");
    // Out of its cells, only robots bound it: the bisector with robot 1 (robots keep off
    // each other in or out of their cells, even with a wall between them), which the
    // path up x = 5.5 crosses at t = 61/72 (|6t| = |(5, 6 - 6t)|), less the least gap.
    let free = MotionLimits {
        stay_in_cell: false,
        ..stay
    };
    let t = g.step_fraction(0, up, &free);
    assert!(t < 61.0 / 72.0 && t > 61.0 / 72.0 - 1e-5, "{t}");
    // Two robots in the gap's row see each other: the bisector between them bounds them,
    // to the last bit as in the convex partition.
    let robots = [Vec2::new(5.5, 6.5), Vec2::new(8.5, 6.5)];
    g.update(&belief, &robots);
    let t = g.step_fraction(0, Vec2::new(3.0, 0.0), &stay);
    assert_eq!(t, 0.5);
}

#[test]
fn known_only_paths_go_around_unknown_space() {
    // An unknown block (columns 4..=6, rows 0..=3) between the robot and the frontier cell
    // (9, 1): with the freespace assumption the path runs straight through it, with
    // known_only around it, over its top corners (4, 4) and (7, 4).
    let spec = GridSpec::new(Vec2::zeros(), 1.0, 10, 6).unwrap();
    let mut s = vec![state::FREE; spec.len()];
    for y in 0..4 {
        for x in 4..7 {
            s[y * 10 + x] = state::UNKNOWN;
        }
    }
    s[10 + 9] = state::UNKNOWN;
    let mut belief = GridMap::from_states(spec, s).unwrap();
    discoverage::frontier::Frontier::scan(&mut belief, Neighbourhood::Eight);
    assert_eq!(belief.state(19), state::FRONTIER);
    let robots = [Vec2::new(1.5, 1.5)];
    let mut free = GeodesicPartition::new(GeodesicOptions::default());
    free.update(&belief, &robots);
    assert_eq!(free.path_length(19), Some(8.0));
    let mut known = GeodesicPartition::new(GeodesicOptions {
        known_only: true,
        ..GeodesicOptions::default()
    });
    known.update(&belief, &robots);
    let path = known.path(19);
    assert_eq!(path.len(), 4, "{path:?}");
    assert!((path[1] - Vec2::new(4.0, 4.0)).norm() < 1e-2, "{path:?}");
    assert!((path[2] - Vec2::new(7.0, 4.0)).norm() < 1e-2, "{path:?}");
    let length = known.path_length(19).unwrap();
    let exact = 2.0 * (2.5f64 * 2.5 * 2.0).sqrt() + 3.0;
    assert!(
        length >= exact && length < exact + 1e-2,
        "{length} vs {exact}"
    );
    // The block's inner cell (5, 1) is not a frontier cell: no path; the Euclidean owner.
    assert_eq!(known.owner_of(15), None);
    assert_eq!(known.assign(&spec, &[15], None), vec![0]);
}

/// A belief of `nx` x `ny` free cells with the `obstacles` and `unknown` cells, its frontier
/// scanned (8-neighbourhood), and the known-only partition updated for `robots`.
fn known_only_on(
    nx: usize,
    ny: usize,
    obstacles: &[(usize, usize)],
    unknown: &[(usize, usize)],
    robots: &[Vec2],
) -> (GridMap, GeodesicPartition) {
    let spec = GridSpec::new(Vec2::zeros(), 1.0, nx, ny).unwrap();
    let mut s = vec![state::FREE; spec.len()];
    for &(x, y) in obstacles {
        s[y * nx + x] = state::OBSTACLE;
    }
    for &(x, y) in unknown {
        s[y * nx + x] = state::UNKNOWN;
    }
    let mut belief = GridMap::from_states(spec, s).unwrap();
    discoverage::frontier::Frontier::scan(&mut belief, Neighbourhood::Eight);
    let mut g = GeodesicPartition::new(GeodesicOptions {
        known_only: true,
        ..GeodesicOptions::default()
    });
    g.update(&belief, robots);
    (belief, g)
}

#[test]
fn known_only_paths_into_a_frontier_cell_bend_at_the_cells_own_corner() {
    // The rooms map of tests/test_differential_walls.py at its start, reduced: column 0 is
    // a known wall up to row 5 and unknown above, so (0, 6), (0, 7), ... are frontier cells
    // (they occlude and end paths). The straight line from the robot to (0, 6) crosses the
    // wall cell (0, 5), the one to (0, 7) the frontier cell (0, 6); the shortest paths bend
    // at the cells' own grid points (1, 6) and (1, 7), which are convex corners only once
    // the end cell is left out (two of their four cells occlude). Before, (0, 6) got no path
    // and (0, 7) one of 7.67 cells instead of 4.81.
    let wall: Vec<(usize, usize)> = (0..6).map(|y| (0, y)).collect();
    let unknown: Vec<(usize, usize)> = (6..10).map(|y| (0, y)).collect();
    let robot = Vec2::new(3.3, 3.6);
    let (belief, g) = known_only_on(10, 10, &wall, &unknown, &[robot]);
    assert_eq!(belief.state(60), state::FRONTIER);
    assert_eq!(belief.state(70), state::FRONTIER);
    for (cell, corner) in [(60, Vec2::new(1.0, 6.0)), (70, Vec2::new(1.0, 7.0))] {
        let centre = belief.spec().centre(cell);
        let exact = (corner - robot).norm() + (centre - corner).norm();
        let length = g.path_length(cell).expect("a path into the frontier cell");
        assert!(
            length >= exact && length < exact + 1e-2,
            "{cell}: {length} vs {exact}"
        );
        let path = g.path(cell);
        assert_eq!(path.len(), 3, "{path:?}");
        assert!((path[1] - corner).norm() < 1e-2, "{path:?}");
        // The bend is the path's first waypoint, and it lies in a free cell.
        let w = g.first_waypoint(cell).unwrap();
        assert_eq!(w, path[1]);
        assert_eq!(belief.state(w.y as usize * 10 + w.x as usize), state::FREE);
    }
    assert!((g.path_length(60).unwrap() - 4.0313).abs() < 1e-3);
    assert!((g.path_length(70).unwrap() - 4.8120).abs() < 1e-3);
}

#[test]
fn known_only_paths_into_a_frontier_cell_bend_around_the_blocking_cell_nearest_to_it() {
    // From the pillars map of tests/test_differential_walls.py: the robot's straight line to
    // the frontier cell (1, 2) is blocked first by the known pillar (3..=4, 7) next to the
    // robot and then by the frontier cell (2, 4). The shortest path bends at (2, 5), the top
    // left corner of (2, 4), which no corner around the pillar replaces; every free
    // neighbour of (1, 2) sees the robot, so none carries that corner to it. Before, the
    // path went another way, 6.60 cells instead of 6.57 (on the pillars map 5.7 % longer).
    let robot = Vec2::new(3.25, 8.82);
    let (belief, g) = known_only_on(8, 10, &[(3, 7), (4, 7)], &[(2, 4), (1, 2)], &[robot]);
    let cell = 2 * 8 + 1;
    assert_eq!(belief.state(cell), state::FRONTIER);
    let corner = Vec2::new(2.0, 5.0);
    let exact = (corner - robot).norm() + (belief.spec().centre(cell) - corner).norm();
    let length = g.path_length(cell).unwrap();
    assert!(
        length >= exact && length < exact + 1e-2,
        "{length} vs {exact}"
    );
    let path = g.path(cell);
    assert_eq!(path.len(), 3, "{path:?}");
    assert!((path[1] - corner).norm() < 1e-2, "{path:?}");
}

#[test]
fn nothing_panics_before_an_update_nor_for_robots_outside_the_grid() {
    let belief = wall_with_gap();
    let g = GeodesicPartition::new(GeodesicOptions::default());
    let q = Vec2::new(1.5, 1.5);
    assert_eq!(g.apparent_point(0, q), q);
    assert_eq!(g.waypoint(0, q), q);
    assert_eq!(g.owner_of(3), None);
    assert!(g.positions().is_empty());
    let mut g = GeodesicPartition::new(GeodesicOptions::default());
    let robots = [
        Vec2::new(-3.0, 1.0),
        Vec2::new(1e9, -1e9),
        Vec2::new(2.5, 2.5),
    ];
    g.update(&belief, &robots);
    let limits = MotionLimits {
        stay_in_cell: true,
        robot_radius: 0.1,
    };
    // Outside the grid a robot may only come back toward it (as outside a convex region);
    // inside, robot 2 owns everything it reaches.
    assert_eq!(g.step_fraction(0, Vec2::new(-1.0, 0.0), &limits), 0.0);
    assert_eq!(g.step_fraction(1, Vec2::new(1.0, -1.0), &limits), 0.0);
    assert_eq!(g.step_fraction(1, Vec2::new(-1.0, 1.0), &limits), 1.0);
    assert_eq!(g.owner_of(0), Some(2));
    let spec = *belief.spec();
    let all: Vec<u32> = (0..spec.len() as u32).collect();
    assert_eq!(g.assign(&spec, &all, None).len(), spec.len());
}

/// `truth` with every cell unknown where `unknown` says so, and its frontier marked.
fn partly_known(truth: &GridMap, unknown: impl Fn(usize) -> bool) -> GridMap {
    let spec = *truth.spec();
    let states = (0..spec.len())
        .map(|c| {
            if unknown(c) {
                state::UNKNOWN
            } else {
                truth.state(c)
            }
        })
        .collect();
    let mut belief = GridMap::from_states(spec, states).unwrap();
    discoverage::frontier::Frontier::scan(&mut belief, Neighbourhood::Eight);
    belief
}

/// One robot's path to one cell, searched until that cell and the corners of its path are
/// final, is to the bit what labelling every cell from that robot gives the cell: on block
/// maps and on rooms with doors, partly unknown, in both path spaces, with and without a
/// corner clearance; and the stopped search leaves no label behind.
#[test]
fn a_path_searched_to_one_cell_is_what_labelling_every_cell_gives_it() {
    let (mut compared, mut searched, mut unreached) = (0usize, 0usize, 0usize);
    for seed in 0..24u64 {
        let mut rng = SplitMix64::new(301 + seed);
        let truth = if seed % 2 == 0 {
            blocks(
                16 + seed as usize % 7,
                12 + seed as usize % 5,
                8 + seed as usize % 9,
                &mut rng,
            )
        } else {
            rooms(40, 32, 0.25, 10, 3, &mut rng)
        };
        let nx = truth.spec().nx;
        let belief = if seed % 4 < 2 {
            partly_known(&truth, |c| c % nx > nx * 2 / 3)
        } else {
            let draws: Vec<f64> = (0..truth.spec().len()).map(|_| rng.next_f64()).collect();
            partly_known(&truth, |c| draws[c] < 0.12)
        };
        let robot = free_starts(&truth, 1, &mut rng)[0] + Vec2::new(0.013, -0.007);
        let (rx, ry) = belief.spec().clamped_cell_of(robot);
        if belief.state(ry * nx + rx) != state::FREE {
            continue;
        }
        for (known_only, clearance) in [(false, 0.0), (true, 0.0), (false, 0.05), (true, 0.05)] {
            let options = GeodesicOptions {
                known_only,
                clearance,
            };
            let mut all = GeodesicPartition::new(options);
            all.label_from(&belief, robot);
            let mut one = GeodesicPartition::new(options);
            for c in 0..belief.spec().len() {
                if (c as u64 + seed) % 3 != 0 {
                    continue;
                }
                let expected = all.path_length(c).zip(all.first_waypoint(c));
                let got = one.path_from(&belief, robot, c);
                assert_eq!(
                    got.map(|(l, w)| (l.to_bits(), w.x.to_bits(), w.y.to_bits())),
                    expected.map(|(l, w)| (l.to_bits(), w.x.to_bits(), w.y.to_bits())),
                    "seed {seed}, known_only {known_only}, clearance {clearance}: cell {c}"
                );
                match expected {
                    Some((_, w)) if w != belief.spec().centre(c) => searched += 1,
                    Some(_) => {}
                    None => unreached += 1,
                }
                compared += 1;
                assert_eq!(one.owner_of(c), None);
                assert_eq!(one.path_length(c), None);
            }
        }
    }
    // Paths that bend and cells no path reaches are both among them.
    assert!(
        compared > 15_000 && searched > 3_000 && unreached > 1_000,
        "{compared} {searched} {unreached}"
    );
}

/// Labelling every cell from one robot (label-setting) gives real paths within 2 % of the
/// shortest, as the partition's update does.
#[test]
fn one_robots_label_setting_paths_are_within_two_percent_of_the_shortest() {
    let (mut compared, mut worst) = (0usize, 0.0f64);
    for seed in 0..40u64 {
        let mut rng = SplitMix64::new(77 + seed);
        let (nx, ny) = (14 + seed as usize % 5, 10 + seed as usize % 4);
        let truth = blocks(nx, ny, 6 + seed as usize % 8, &mut rng);
        let robot = free_starts(&truth, 1, &mut rng)[0]
            + Vec2::new(rng.next_f64() - 0.5, rng.next_f64() - 0.5) * 0.6;
        let oracle = Oracle::new(&truth);
        let from = oracle.from(robot);
        let mut g = GeodesicPartition::new(GeodesicOptions::default());
        g.label_from(&truth, robot);
        let spec = truth.spec();
        for c in 0..spec.len() {
            if truth.state(c) != state::FREE {
                assert_eq!(
                    g.path_length(c),
                    None,
                    "seed {seed}: wall cell {c} labelled"
                );
                continue;
            }
            let best = oracle.to(robot, &from, spec.centre(c));
            match g.path_length(c) {
                None => assert!(
                    best.is_infinite(),
                    "seed {seed}: cell {c} reachable but unlabelled"
                ),
                Some(length) => {
                    assert!(
                        length >= best - 1e-9,
                        "seed {seed}: cell {c}: {length} < {best}"
                    );
                    assert!(
                        length <= best * 1.02 + 1e-6,
                        "seed {seed}: cell {c}: {length} vs {best}"
                    );
                    worst = worst.max((length - best) / best.max(1e-12));
                    compared += 1;
                }
            }
        }
    }
    assert!(compared > 4_000, "{compared}");
    eprintln!(
        "label-setting paths: {compared} cells, worst {:.3} % over the shortest",
        100.0 * worst
    );
}

/// The paths to the cells within a radius of the first path found final, from a search
/// stopped once they are final, are to the bit what labelling every cell gives them; the
/// radius is that path's length plus the extra, and no cell beyond it is answered.
#[test]
fn paths_near_a_robot_are_what_labelling_every_cell_gives_them() {
    let (mut compared, mut beyond) = (0usize, 0usize);
    for seed in 0..16u64 {
        let mut rng = SplitMix64::new(401 + seed);
        let truth = if seed % 2 == 0 {
            blocks(18 + seed as usize % 5, 14, 10 + seed as usize % 7, &mut rng)
        } else {
            rooms(40, 32, 0.25, 10, 3, &mut rng)
        };
        let nx = truth.spec().nx;
        let belief = partly_known(&truth, |c| c % nx > nx / 2);
        let robot = free_starts(&truth, 1, &mut rng)[0] + Vec2::new(0.013, -0.007);
        let (rx, ry) = belief.spec().clamped_cell_of(robot);
        if belief.state(ry * nx + rx) != state::FREE {
            continue;
        }
        // Targets: every fifth cell (any state), increasing.
        let cells: Vec<u32> = (0..belief.spec().len() as u32)
            .filter(|c| (c + seed as u32) % 5 == 0)
            .collect();
        for known_only in [false, true] {
            let options = GeodesicOptions {
                known_only,
                clearance: 0.0,
            };
            let mut all = GeodesicPartition::new(options);
            all.label_from(&belief, robot);
            let spec = belief.spec();
            for extra in [0.0, 1.5, 4.0, 10.0] {
                let mut near = GeodesicPartition::new(options);
                let (got, radius) = near.paths_near(&belief, robot, &cells, extra);
                // The radius: the shortest path to any of the cells, plus `extra`, at most.
                let shortest = cells
                    .iter()
                    .filter_map(|&c| all.path_length(c as usize))
                    .fold(f64::INFINITY, f64::min);
                assert!(radius >= shortest + extra - 1e-12, "seed {seed}");
                for (k, &c) in cells.iter().enumerate() {
                    let within = (spec.centre(c as usize) - robot).norm() <= radius;
                    let bits = |a: Option<(f64, Vec2)>| {
                        a.map(|(l, w)| (l.to_bits(), w.x.to_bits(), w.y.to_bits()))
                    };
                    if within {
                        let expected = all
                            .path_length(c as usize)
                            .zip(all.first_waypoint(c as usize));
                        assert_eq!(bits(got[k]), bits(expected), "seed {seed}, cell {c}");
                        compared += 1;
                    } else {
                        assert_eq!(got[k], None, "seed {seed}, cell {c} beyond the radius");
                        beyond += 1;
                    }
                }
            }
        }
    }
    assert!(compared > 2_500 && beyond > 3_000, "{compared} {beyond}");
}

/// On a thousand maps of wall blocks (the oracle test's generator), every cell a path
/// reaches in the oracle has one, within 2 % of the shortest, from the update (one to three
/// robots) and from one robot's label-setting search: a line blocked first by a far
/// obstacle and last by the wall at the cell bends at a corner around the last one.
#[test]
fn every_reachable_cell_of_a_thousand_block_maps_has_a_path_within_two_percent() {
    let (mut cells, mut worst) = (0usize, [0.0f64; 2]);
    for seed in 0..1000u64 {
        let (truth, robots) = block_map_case(seed);
        let nx = truth.spec().nx;
        let oracle = Oracle::new(&truth);
        let from: Vec<Vec<f64>> = robots.iter().map(|&r| oracle.from(r)).collect();
        let mut all = GeodesicPartition::new(GeodesicOptions::default());
        all.update(&truth, &robots);
        let mut one = GeodesicPartition::new(GeodesicOptions::default());
        one.label_from(&truth, robots[0]);
        let spec = truth.spec();
        for c in 0..spec.len() {
            if truth.state(c) != state::FREE {
                continue;
            }
            let q = spec.centre(c);
            let exact: Vec<f64> = (0..robots.len())
                .map(|i| oracle.to(robots[i], &from[i], q))
                .collect();
            let best = exact.iter().copied().fold(f64::INFINITY, f64::min);
            for (k, name, got, shortest) in [
                (0, "update", all.path_length(c), best),
                (1, "one robot", one.path_length(c), exact[0]),
            ] {
                if !shortest.is_finite() {
                    continue;
                }
                let Some(length) = got else {
                    panic!(
                        "{name}, seed {seed}: cell ({}, {}) reachable ({shortest}) but unlabelled",
                        c % nx,
                        c / nx
                    );
                };
                assert!(
                    length >= shortest - 1e-9 && length <= shortest * 1.02 + 1e-6,
                    "{name}, seed {seed}: cell ({}, {}): {length} vs shortest {shortest}",
                    c % nx,
                    c / nx
                );
                worst[k] = worst[k].max((length - shortest) / shortest);
                cells += 1;
            }
        }
    }
    eprintln!(
        "{cells} paths, worst {:.3} % (update) and {:.3} % (one robot) over the shortest",
        100.0 * worst[0],
        100.0 * worst[1]
    );
    assert!(cells > 300_000, "{cells}");
}

/// 8-connected grid path lengths (metres) from the nearest of `robots` to every cell of
/// `passable`, with a diagonal step only where both cells beside it are passable too: each is
/// the length of a real path through passable cells, so it bounds the shortest any-angle
/// path from above (by at most 8.3 % where the path runs at 22.5 degrees).
fn grid_path_lengths(spec: &GridSpec, passable: &[bool], robots: &[Vec2]) -> Vec<f64> {
    use std::cmp::Reverse;
    use std::collections::BinaryHeap;
    let (nx, ny) = (spec.nx as i64, spec.ny as i64);
    let mut dist = vec![f64::INFINITY; spec.len()];
    let mut heap = BinaryHeap::new();
    for &r in robots {
        let (x, y) = spec.clamped_cell_of(r);
        let c = y * spec.nx + x;
        let d = (spec.centre(c) - r).norm();
        if d < dist[c] {
            dist[c] = d;
            heap.push(Reverse((d.to_bits(), c)));
        }
    }
    while let Some(Reverse((bits, c))) = heap.pop() {
        let d = f64::from_bits(bits);
        if d > dist[c] {
            continue;
        }
        let (x, y) = ((c % spec.nx) as i64, (c / spec.nx) as i64);
        for (dx, dy) in [
            (1, 0),
            (-1, 0),
            (0, 1),
            (0, -1),
            (1, 1),
            (1, -1),
            (-1, 1),
            (-1, -1),
        ] {
            let (u, v) = (x + dx, y + dy);
            let open = |u: i64, v: i64| {
                u >= 0 && v >= 0 && u < nx && v < ny && passable[(v * nx + u) as usize]
            };
            if !open(u, v) || (dx != 0 && dy != 0 && !(open(x + dx, y) && open(x, y + dy))) {
                continue;
            }
            let m = (v * nx + u) as usize;
            let via = d + spec.resolution * if dx != 0 && dy != 0 { 2f64.sqrt() } else { 1.0 };
            if via < dist[m] {
                dist[m] = via;
                heap.push(Reverse((via.to_bits(), m)));
            }
        }
    }
    dist
}

/// The university map with its right half unknown (its frontier marked) and 12 robots at seeded cells of the part
/// the first reaches: a large real map whose walls block lines twice over and over.
fn half_known_campus() -> (GridMap, Vec<Vec2>) {
    let map = discoverage::map::OccupancyMap::builtin("campus").unwrap();
    let spec = *map.spec();
    let mut rng = SplitMix64::new(11);
    let mut draw = || (rng.next_f64() * spec.len() as f64) as usize;
    let at = |c: usize| spec.centre(c) + Vec2::new(0.011, -0.009);
    let first = loop {
        let c = draw();
        if map.states()[c] == state::FREE {
            break at(c);
        }
    };
    let reach = map.world_maps(&[first], Neighbourhood::Four).unwrap();
    let Truth::Map(ground) = &reach.truth else {
        unreachable!("a map's truth is a map")
    };
    let mut robots = vec![first];
    while robots.len() < 12 {
        let c = draw();
        if ground.state(c) == state::FREE && !robots.contains(&at(c)) {
            robots.push(at(c));
        }
    }
    let truth = GridMap::from_states(spec, map.states().to_vec()).unwrap();
    (partly_known(&truth, |c| c % spec.nx >= spec.nx / 2), robots)
}

#[test]
fn every_reachable_cell_of_half_known_campus_has_a_path_no_longer_than_the_grid_path() {
    let (belief, robots) = half_known_campus();
    let spec = *belief.spec();
    // Free space: the known free cells and the unknown ones (the freespace assumption).
    let passable: Vec<bool> = (0..spec.len())
        .map(|c| belief.state(c) != state::OBSTACLE)
        .collect();
    let grid = grid_path_lengths(&spec, &passable, &robots);
    let mut g = GeodesicPartition::new(GeodesicOptions::default());
    g.update(&belief, &robots);
    let (mut paths, mut worst, mut shorter) = (0usize, 0.0f64, 0usize);
    for (c, &bound) in grid.iter().enumerate() {
        let (x, y) = (c % spec.nx, c / spec.nx);
        if !bound.is_finite() {
            assert!(
                g.path_length(c).is_none(),
                "cell ({x}, {y}) unreachable but labelled"
            );
            continue;
        }
        let Some(length) = g.path_length(c) else {
            panic!("cell ({x}, {y}) reachable (grid path {bound:.3} m) but unlabelled");
        };
        let nearest = robots
            .iter()
            .map(|&r| (spec.centre(c) - r).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(
            length >= nearest - 1e-9 && length <= bound * 1.02 + 1e-9,
            "cell ({x}, {y}): path {length} m, straight line {nearest} m, grid path {bound} m"
        );
        worst = worst.max(length / bound - 1.0);
        shorter += usize::from(length < bound * 0.99);
        paths += 1;
    }
    eprintln!(
        "{paths} paths; worst {:.3} % over the grid path; {shorter} at least 1 % shorter than it",
        100.0 * worst
    );
    assert!(
        paths > 100_000 && shorter > paths / 2,
        "{paths} paths, {shorter} shorter"
    );
}
