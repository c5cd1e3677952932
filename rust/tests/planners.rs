//! The baseline planners of issue 11 (`docs/planners.md`): each rule pinned on small
//! hand-made beliefs with real numbers, and every planner run on maps with walls.

use discoverage::frontier::Frontier;
use discoverage::grid::state::{FREE, OBSTACLE, UNKNOWN};
use discoverage::partition::{ConvexPartition, GeodesicOptions, GeodesicPartition, Partition};
use discoverage::planners::{
    self, NearestFrontier, NearestFrontierParams, RandomWalk, RandomWalkParams, RobotPaths,
    Utility, UtilityParams, VoronoiFrontier,
};
use discoverage::scenario::ScenarioMap;
use discoverage::{
    Action, ConvexRegion, Density, GridMap, GridSpec, Neighbourhood, Planner, PlannerKind,
    RobotStart, Scenario, Simulation, Vec2, View,
};

/// A belief of `nx` x `ny` cells of 1 m, free but for the `unknown` and `walls` cells
/// (column, row), with its frontier marked.
fn belief(nx: usize, ny: usize, unknown: &[(usize, usize)], walls: &[(usize, usize)]) -> GridMap {
    let spec = GridSpec::new(Vec2::zeros(), 1.0, nx, ny).unwrap();
    let mut states = vec![FREE; nx * ny];
    for &(x, y) in unknown {
        states[y * nx + x] = UNKNOWN;
    }
    for &(x, y) in walls {
        states[y * nx + x] = OBSTACLE;
    }
    GridMap::from_states(spec, states).unwrap()
}

/// The actions of `planner` for robots at `positions` on `grid`, cells of `partition`.
fn decide(
    planner: &mut dyn Planner,
    grid: &mut GridMap,
    partition: &mut dyn Partition,
    positions: &[Vec2],
) -> Vec<Action> {
    let frontier = Frontier::scan(grid, Neighbourhood::Eight);
    let grid = &*grid;
    partition.update(grid, positions);
    let owners = partition.assign(grid.spec(), frontier.cells(), None);
    let headings = vec![0.0; positions.len()];
    let view = View {
        belief: grid,
        frontier: frontier.cells(),
        cache: None,
        owners: &owners,
        positions,
        headings: &headings,
        density: &Density::Uniform,
        partition,
        speed: 0.4,
    };
    let mut actions = Vec::new();
    planner.plan(&view, &mut actions).unwrap();
    actions
}

fn convex(nx: usize, ny: usize) -> ConvexPartition {
    let (w, h) = (nx as f64, ny as f64);
    ConvexPartition::new(ConvexRegion::new(&[[0.0, 0.0], [w, 0.0], [w, h], [0.0, h]]).unwrap())
}

fn target(a: Action) -> Vec2 {
    match a {
        Action::Target(t) => t,
        Action::Heading(h) => panic!("a heading {h}, not a target"),
    }
}

fn near(a: Vec2, b: Vec2, tol: f64) -> bool {
    (a - b).norm() <= tol
}

/// Frontier A: 2 cells at 3.54 m (cost 3 x 3.536 - 1 x 2 = 8.61); frontier B: 12 cells from
/// 6.52 m (cost 3 x 6.519 - 12 = 7.56), goal at its middle cell (16, 5).
fn two_frontiers() -> GridMap {
    let mut unknown = vec![(8, 5), (9, 5)];
    unknown.extend((11..23).map(|x| (x, 5)));
    belief(30, 10, &unknown, &[])
}

fn nearest_frontier(params: NearestFrontierParams) -> NearestFrontier {
    NearestFrontier::new(params, RobotPaths::default()).unwrap()
}

#[test]
fn nearest_frontier_takes_the_cheapest_frontier_by_distance_and_size() {
    let robot = [Vec2::new(5.0, 5.0)];
    // Defaults (3.0 x distance - 1.0 x size): the far, large frontier B.
    let mut p = nearest_frontier(NearestFrontierParams::default());
    let a = decide(&mut p, &mut two_frontiers(), &mut convex(30, 10), &robot);
    assert_eq!(target(a[0]), Vec2::new(16.5, 5.5));
    assert_eq!(p.goal(0), Some(5 * 30 + 16));
    // Without the size term: the nearest, A (its two cells tie for the middle: the lower).
    let mut p = nearest_frontier(NearestFrontierParams {
        gain_scale: 0.0,
        ..Default::default()
    });
    let a = decide(&mut p, &mut two_frontiers(), &mut convex(30, 10), &robot);
    assert_eq!(target(a[0]), Vec2::new(8.5, 5.5));
    // A frontier smaller than min_frontier_size is ignored: 2 m < 2.5 m leaves B, even
    // without the size term; 12 m < 12.5 m leaves none, and the robot stays.
    let mut p = nearest_frontier(NearestFrontierParams {
        gain_scale: 0.0,
        min_frontier_size: 2.5,
        ..Default::default()
    });
    let a = decide(&mut p, &mut two_frontiers(), &mut convex(30, 10), &robot);
    assert_eq!(target(a[0]), Vec2::new(16.5, 5.5));
    let mut p = nearest_frontier(NearestFrontierParams {
        min_frontier_size: 12.5,
        ..Default::default()
    });
    let a = decide(&mut p, &mut two_frontiers(), &mut convex(30, 10), &robot);
    assert_eq!(target(a[0]), robot[0]);
    assert_eq!(p.goal(0), None);
}

#[test]
fn nearest_frontier_keeps_its_goal_until_it_is_gone_and_blacklists_one_without_progress() {
    let robot = [Vec2::new(5.0, 5.0)];
    let mut p = nearest_frontier(NearestFrontierParams {
        progress_iterations: 3,
        ..Default::default()
    });
    let mut grid = two_frontiers();
    assert_eq!(
        target(decide(&mut p, &mut grid, &mut convex(30, 10), &robot)[0]).x,
        16.5
    );
    // The robot moves next to A, which is now far cheaper (3 x 0.71 - 2): the goal is kept.
    let by_a = [Vec2::new(8.0, 6.0)];
    let a = decide(&mut p, &mut grid, &mut convex(30, 10), &by_a);
    assert_eq!(target(a[0]), Vec2::new(16.5, 5.5));
    // Standing still: no progress for 3 iterations, then B is blacklisted and A taken.
    for _ in 0..2 {
        let a = decide(&mut p, &mut grid, &mut convex(30, 10), &by_a);
        assert_eq!(target(a[0]), Vec2::new(16.5, 5.5));
    }
    let a = decide(&mut p, &mut grid, &mut convex(30, 10), &by_a);
    assert_eq!(target(a[0]), Vec2::new(8.5, 5.5));
    assert_eq!(p.blacklist(0), &[Vec2::new(16.5, 5.5)]);
    // A explored (its cells free): the goal is gone, and B stays blacklisted: no goal.
    grid = belief(30, 10, &(11..23).map(|x| (x, 5)).collect::<Vec<_>>(), &[]);
    let a = decide(&mut p, &mut grid, &mut convex(30, 10), &by_a);
    assert_eq!(target(a[0]), by_a[0]);
}

#[test]
fn a_target_planner_drives_along_the_path_around_a_wall() {
    // A wall at column 5, rows 0-7; the frontier (column 8, rows 4-6) lies behind it. The
    // path from (2, 5) bends at the wall's top-left corner, grid point (5, 8).
    let walls: Vec<_> = (0..8).map(|y| (5, y)).collect();
    let unknown = [(8, 4), (8, 5), (8, 6)];
    let robot = [Vec2::new(2.0, 5.0)];
    let mut geodesic = GeodesicPartition::new(GeodesicOptions::default());
    let mut p = nearest_frontier(NearestFrontierParams::default());
    let a = decide(
        &mut p,
        &mut belief(12, 10, &unknown, &walls),
        &mut geodesic,
        &robot,
    );
    let w = target(a[0]);
    assert!(near(w, Vec2::new(5.0, 8.0), 0.01), "waypoint {w}");
    assert_eq!(p.goal(0), Some(5 * 12 + 8));
    // The same through a wall-less belief: straight at the goal cell.
    let a = decide(
        &mut p,
        &mut belief(12, 10, &unknown, &[]),
        &mut convex(12, 10),
        &robot,
    );
    assert_eq!(target(a[0]), Vec2::new(8.5, 5.5));
}

#[test]
fn two_utility_robots_facing_two_frontiers_take_different_ones() {
    // Frontiers A (cells 8, 9 of row 5) and B (cells 14, 15), 5 m apart; both robots are
    // nearer A. Robot 0 takes A's cell 8 (3.54 m; robot 1's equal value loses the tie);
    // A is then discounted (within the 2 m range), and robot 1 takes B's cell 14:
    // 1 - 0.1 x 9.51 = 0.049 against 0 - 0.1 x 3.54 = -0.354.
    let unknown = [(8, 5), (9, 5), (14, 5), (15, 5)];
    let robots = [Vec2::new(5.0, 5.0), Vec2::new(5.0, 6.0)];
    let mut u = Utility::new(UtilityParams::default(), 2.0, RobotPaths::default()).unwrap();
    let a = decide(
        &mut u,
        &mut belief(20, 10, &unknown, &[]),
        &mut convex(20, 10),
        &robots,
    );
    assert_eq!(target(a[0]), Vec2::new(8.5, 5.5));
    assert_eq!(target(a[1]), Vec2::new(14.5, 5.5));
    assert_eq!(u.targets(), &[Some(5 * 20 + 8), Some(5 * 20 + 14)]);
    // With the cost weighing more (beta 0.2: 1 - 1.90 < 0 - 0.71) both take A.
    let mut u = Utility::new(UtilityParams { beta: 0.2 }, 2.0, RobotPaths::default()).unwrap();
    let a = decide(
        &mut u,
        &mut belief(20, 10, &unknown, &[]),
        &mut convex(20, 10),
        &robots,
    );
    assert_eq!(target(a[1]), Vec2::new(8.5, 5.5));
    // Uncoordinated, nearest-frontier sends both to A.
    let mut nf = nearest_frontier(NearestFrontierParams::default());
    let a = decide(
        &mut nf,
        &mut belief(20, 10, &unknown, &[]),
        &mut convex(20, 10),
        &robots,
    );
    assert_eq!(
        (target(a[0]), target(a[1])),
        (Vec2::new(8.5, 5.5), Vec2::new(8.5, 5.5))
    );
}

#[test]
fn voronoi_frontier_takes_the_nearest_frontier_of_its_own_cell_else_of_the_map() {
    // Robots at x = 2 and 9 (bisector x = 5.5). A (cell 4 of row 5) is robot 0's and the
    // nearest frontier to both; C (cell 15) is robot 1's own: robot 1 takes C.
    let robots = [Vec2::new(2.0, 5.0), Vec2::new(9.0, 5.0)];
    let mut v = VoronoiFrontier::default();
    let a = decide(
        &mut v,
        &mut belief(20, 10, &[(4, 5), (15, 5)], &[]),
        &mut convex(20, 10),
        &robots,
    );
    assert_eq!(target(a[0]), Vec2::new(4.5, 5.5));
    assert_eq!(target(a[1]), Vec2::new(15.5, 5.5));
    // Without C, robot 1's cell holds no frontier: the whole map's nearest, A.
    let a = decide(
        &mut v,
        &mut belief(20, 10, &[(4, 5)], &[]),
        &mut convex(20, 10),
        &robots,
    );
    assert_eq!(target(a[1]), Vec2::new(4.5, 5.5));
}

#[test]
fn random_walk_holds_a_seeded_heading_for_a_seeded_number_of_steps() {
    let robots = [Vec2::new(10.0, 10.0), Vec2::new(30.0, 10.0)];
    let headings = |seed: u64, hold: u64| -> Vec<Vec<f64>> {
        let params = RandomWalkParams {
            seed,
            min_hold: hold,
            max_hold: hold,
        };
        let mut w = RandomWalk::new(params, 0.0).unwrap();
        (0..9)
            .map(|_| {
                decide(
                    &mut w,
                    &mut belief(40, 20, &[], &[]),
                    &mut convex(40, 20),
                    &robots,
                )
                .iter()
                .map(|a| match a {
                    Action::Heading(h) => *h,
                    Action::Target(_) => panic!("a target"),
                })
                .collect()
            })
            .collect()
    };
    let h = headings(7, 3);
    for (k, row) in h.iter().enumerate() {
        // Held for 3 iterations, then a new one (no wall within a step).
        assert_eq!(row, &h[k - k % 3], "iteration {k}");
        assert!(row
            .iter()
            .all(|&x| x > -std::f64::consts::PI && x <= std::f64::consts::PI));
    }
    for r in [0, 1] {
        assert_ne!(h[0][r], h[3][r]);
        assert_ne!(h[3][r], h[6][r]);
    }
    assert_ne!(h[0][0], h[0][1], "each robot draws from its own stream");
    assert_eq!(headings(7, 3), h, "the same seed, the same walk");
    assert_ne!(headings(8, 3)[0], h[0], "another seed, another walk");
}

fn square(robots: &[[f64; 2]], side: f64) -> Scenario {
    let mut s = Scenario::paper_defaults(
        "square",
        &[[0.0, 0.0], [side, 0.0], [side, side], [0.0, side]],
        Density::Uniform,
    );
    s.robots = robots
        .iter()
        .map(|p| RobotStart {
            position: Vec2::new(p[0], p[1]),
            heading: 0.0,
        })
        .collect();
    s
}

#[test]
fn random_walk_bounces_off_the_border_and_never_loses_a_step() {
    // In a convex square a mirror image of a blocked heading is always free: every step is
    // a full one (0.4 m), and the robot stays inside.
    let mut s = square(&[[2.0, 2.0]], 6.0);
    s.vision_radius = 0.5;
    s.planner = PlannerKind::RandomWalk;
    let mut sim = Simulation::new(&s).unwrap();
    sim.run_for(150).unwrap();
    let p = &sim.history().positions;
    assert!(p.len() > 100, "{} iterations", p.len());
    for k in 1..p.len() {
        let step = (p[k][0] - p[k - 1][0]).norm();
        assert!((step - 0.4).abs() < 1e-9, "iteration {k}: step {step}");
        assert!(p[k][0].x > 0.0 && p[k][0].x < 6.0 && p[k][0].y > 0.0 && p[k][0].y < 6.0);
    }
}

#[test]
fn lloyd_from_the_scenario_key_converges_to_the_centroids() {
    // Two robots in a 10 m square of 0.5 m cells: the fixed point is the two halves'
    // centroids, (2.5, 5) and (7.5, 5), each the mean of its 200 owned cell centres.
    let mut s = square(&[[1.0, 5.0], [9.0, 5.0]], 10.0);
    s.resolution = 0.5;
    s.vision_radius = 0.3;
    s.planner = PlannerKind::Lloyd;
    let mut sim = Simulation::new(&s).unwrap();
    sim.run_for(60).unwrap();
    let p = sim.positions().to_vec();
    assert!(near(p[0], Vec2::new(2.5, 5.0), 1e-9), "{}", p[0]);
    assert!(near(p[1], Vec2::new(7.5, 5.0), 1e-9), "{}", p[1]);
}

#[test]
fn the_scenario_key_chooses_the_planner_and_discoverage_is_the_default() {
    let s = Scenario::preset("paper-fig7").unwrap();
    assert_eq!(s.planner, PlannerKind::DisCoverage);
    for kind in PlannerKind::ALL {
        assert_eq!(PlannerKind::from_name(kind.name()).unwrap(), kind);
    }
    let e = PlannerKind::from_name("frontier").unwrap_err().to_string();
    assert!(
        e.contains("planner") && e.contains("nearest-frontier"),
        "{e}"
    );
    // The default planner runs the paper's numbers.
    let mut default = Simulation::new(&s).unwrap();
    let mut chosen = Simulation::with_parts(
        &s,
        discoverage::Parts {
            planner: Some(planners::build_kind(&s, PlannerKind::DisCoverage).unwrap()),
            ..Default::default()
        },
    )
    .unwrap();
    default.run().unwrap();
    chosen.run().unwrap();
    assert_eq!(default.history().positions, chosen.history().positions);
}

/// Runs `kind` on `s` for at most `steps` iterations; checks every position lies in a free
/// cell of the truth; returns the explored fraction and the positions.
fn walls_run(s: &Scenario, kind: PlannerKind, steps: usize) -> (f64, Vec<Vec<Vec2>>) {
    let mut s = s.clone();
    s.planner = kind;
    let mut sim = Simulation::new(&s).unwrap();
    sim.run_for(steps).unwrap();
    let truth = sim.truth_states();
    let spec = *sim.spec();
    for (k, row) in sim.history().positions.iter().enumerate() {
        for (i, p) in row.iter().enumerate() {
            let (x, y) = spec.clamped_cell_of(*p);
            assert_eq!(
                truth[y * spec.nx + x],
                FREE,
                "{}: robot {i} at {p} in iteration {k}",
                kind.name()
            );
        }
    }
    // The contact figures agree: no robot touched a wall or another robot.
    let summary = sim.summary();
    assert_eq!(
        (summary.wall_contacts, summary.robot_contacts),
        (0, 0),
        "{}",
        kind.name()
    );
    (
        sim.world().explored_fraction(),
        sim.history().positions.clone(),
    )
}

/// A 12 x 8 m room of 0.4 m cells split by a wall with a door (3 cells), two robots on the
/// left.
fn room() -> Scenario {
    let (nx, ny) = (30, 20);
    let mut states = vec![FREE; nx * ny];
    for y in 0..ny {
        for x in 0..nx {
            let border = x == 0 || y == 0 || x == nx - 1 || y == ny - 1;
            let wall = x == 15 && !(8..11).contains(&y);
            if border || wall {
                states[y * nx + x] = OBSTACLE;
            }
        }
    }
    let spec = GridSpec::new(Vec2::zeros(), 0.4, nx, ny).unwrap();
    let map = discoverage::OccupancyMap::from_states(spec, states).unwrap();
    let mut s = Scenario::on_map("room", ScenarioMap::inline(map));
    s.vision_radius = 1.6;
    s.max_iterations = 120;
    s.robots = [[1.0, 1.0], [1.0, 6.8]]
        .iter()
        .map(|p| RobotStart {
            position: Vec2::new(p[0], p[1]),
            heading: 0.0,
        })
        .collect();
    s
}

#[test]
fn every_planner_explores_a_map_with_walls_without_entering_one() {
    let s = room();
    let mut fractions = Vec::new();
    for kind in PlannerKind::ALL {
        let (fraction, positions) = walls_run(&s, kind, 120);
        let again = walls_run(&s, kind, 120).1;
        assert_eq!(positions, again, "{}: deterministic", kind.name());
        fractions.push((kind.name(), fraction));
    }
    let start = Simulation::new(&s).unwrap().world().explored_fraction();
    for (name, f) in &fractions {
        assert!(*f > start, "{name}: {f} <= {start}");
    }
    // The frontier planners get through the door: the right half is explored too.
    for (name, f) in &fractions[..4] {
        assert!(*f > 0.9, "{name}: {fractions:?}");
    }
}

#[test]
fn robots_with_a_radius_touch_no_wall_and_no_other_robot() {
    let mut s = room();
    s.controller.robot_radius = 0.15;
    for kind in PlannerKind::ALL {
        let mut s = s.clone();
        s.planner = kind;
        let mut sim = Simulation::new(&s).unwrap();
        sim.run_for(120).unwrap();
        let summary = sim.summary();
        assert_eq!(
            (summary.wall_contacts, summary.robot_contacts),
            (0, 0),
            "{}",
            kind.name()
        );
        assert!(
            summary.min_distance >= 0.3,
            "{}: {}",
            kind.name(),
            summary.min_distance
        );
    }
}

#[test]
fn unemployed_robots_are_those_whose_cell_holds_no_frontier() {
    // DisCoverage falls back exactly when its cell holds no frontier cell.
    let s = Scenario::preset("paper-fig7").unwrap();
    let mut sim = Simulation::new(&s).unwrap();
    sim.run().unwrap();
    let m = &sim.history().metrics;
    assert!(m.iter().any(|r| r.fallback_robots > 0));
    for (k, r) in m.iter().enumerate() {
        assert_eq!(r.unemployed_robots, r.fallback_robots, "iteration {k}");
    }
    let idle: usize = m.iter().map(|r| r.unemployed_robots).sum();
    let expected = idle as f64 / (5 * sim.iteration()) as f64;
    assert_eq!(sim.summary().unemployed_fraction, expected);
    // The same rule for a planner that ignores the cells.
    let mut nf = s.clone();
    nf.planner = PlannerKind::NearestFrontier;
    let mut sim = Simulation::new(&nf).unwrap();
    sim.run().unwrap();
    assert!(sim
        .history()
        .metrics
        .iter()
        .skip(1)
        .any(|r| r.unemployed_robots > 0));
}

#[test]
fn overlap_is_recorded_when_the_scenario_asks_and_never_below_zero() {
    let mut s = room();
    s.record_overlap = true;
    for kind in [PlannerKind::DisCoverage, PlannerKind::NearestFrontier] {
        let mut s = s.clone();
        s.planner = kind;
        let mut sim = Simulation::new(&s).unwrap();
        sim.run_for(60).unwrap();
        let summary = sim.summary();
        let by_robot = summary.seen_by_robot.clone().unwrap();
        let union = summary.seen_cells.unwrap();
        let overlap = summary.overlap.unwrap();
        assert_eq!(by_robot.len(), 2);
        assert!(by_robot.iter().all(|&c| c <= union));
        assert!(by_robot.iter().sum::<usize>() >= union);
        assert!((0.0..=1.0).contains(&overlap), "{}: {overlap}", kind.name());
        let expected = by_robot.iter().sum::<usize>() as f64 / union as f64 - 1.0;
        assert_eq!(overlap, expected);
        // Every cell explored by sensing was seen by some robot (the team saw at least
        // the free cells it explored).
        let explored = sim.history().metrics.last().unwrap().explored_cells;
        assert!(union >= explored, "{union} < {explored}");
    }
    // Off by default: no figure, and the same trajectory.
    let off = room();
    let mut a = Simulation::new(&off).unwrap();
    a.run_for(60).unwrap();
    let mut b = Simulation::new(&s).unwrap();
    b.run_for(60).unwrap();
    assert_eq!(a.summary().overlap, None);
    assert_eq!(a.history().positions, b.history().positions);
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    // 70 robots: past PARALLEL_MIN_ROBOTS, so the planners decide in parallel.
    let s = room().with_random_starts(70, 3, 0.5).unwrap();
    for kind in [
        PlannerKind::NearestFrontier,
        PlannerKind::Utility,
        PlannerKind::VoronoiFrontier,
        PlannerKind::Lloyd,
    ] {
        let many = walls_run(&s, kind, 3).1;
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let one = pool.install(|| walls_run(&s, kind, 3).1);
        assert_eq!(many, one, "{}", kind.name());
    }
}

#[test]
fn bad_planner_parameters_are_errors_naming_the_key() {
    let mut s = Scenario::preset("paper-fig7").unwrap();
    s.planner_params.nearest_frontier.potential_scale = -1.0;
    let e = s.validate().unwrap_err().to_string();
    assert!(
        e.contains("planner_params.nearest-frontier.potential_scale"),
        "{e}"
    );
    let mut s = Scenario::preset("paper-fig7").unwrap();
    s.planner_params.random_walk.max_hold = 2;
    s.planner_params.random_walk.min_hold = 3;
    let e = Simulation::new(&s).err().unwrap().to_string();
    assert!(e.contains("planner_params.random-walk.max_hold"), "{e}");
    let mut s = Scenario::preset("paper-fig7").unwrap();
    s.planner_params.utility.beta = f64::NAN;
    let e = s.validate().unwrap_err().to_string();
    assert!(e.contains("planner_params.utility.beta"), "{e}");
}

#[test]
fn the_pruned_straight_line_searches_choose_what_every_path_would() {
    // Without walls the geodesic labelling gives every cell its straight line, and the
    // planners then scan every (robot, target) pair; through the convex partition they
    // search buckets (utility) and bounding boxes (nearest-frontier) instead: the same
    // choices. 12 robots, pockets of unknown cells scattered over a 40 x 30 map.
    let mut unknown = Vec::new();
    for k in 0..40usize {
        let (x, y) = ((k * 7 + 3) % 38 + 1, (k * 11 + 5) % 28 + 1);
        unknown.push((x, y));
        if k % 3 == 0 {
            unknown.push((x + 1, y));
        }
    }
    let robots: Vec<Vec2> = (0..12)
        .map(|i| Vec2::new(2.0 + 3.1 * i as f64, 4.0 + (i * 5 % 22) as f64))
        .collect();
    let targets = |partition: &mut dyn Partition, kind: PlannerKind| -> Vec<Vec2> {
        let mut planner: Box<dyn Planner> = match kind {
            PlannerKind::Utility => Box::new(
                Utility::new(UtilityParams::default(), 2.0, RobotPaths::default()).unwrap(),
            ),
            _ => Box::new(nearest_frontier(NearestFrontierParams::default())),
        };
        let mut grid = belief(40, 30, &unknown, &[]);
        decide(planner.as_mut(), &mut grid, partition, &robots)
            .into_iter()
            .map(target)
            .collect()
    };
    for kind in [PlannerKind::Utility, PlannerKind::NearestFrontier] {
        let pruned = targets(&mut convex(40, 30), kind);
        let mut geodesic = GeodesicPartition::new(GeodesicOptions::default());
        let every = targets(&mut geodesic, kind);
        assert_eq!(pruned, every, "{}", kind.name());
        let distinct: std::collections::HashSet<_> = pruned
            .iter()
            .map(|t| (t.x.to_bits(), t.y.to_bits()))
            .collect();
        assert!(distinct.len() > 6, "{}: {pruned:?}", kind.name());
    }
}
