//! Whole runs: the loop ends, robots stay in the region and in their cells, explored only
//! grows, and the results do not depend on the number of threads.

use discoverage::partition::voronoi_cells;
use discoverage::{
    ConvexRegion, Density, EndReason, HeadingMode, RobotStart, Scenario, Simulation, Vec2,
};
use proptest::prelude::*;

fn scenario(corners: Vec<[f64; 2]>, starts: Vec<Vec2>, global: bool) -> Scenario {
    let mut s = Scenario::paper_defaults("random", &corners, Density::Uniform);
    s.robots = starts
        .into_iter()
        .map(|position| RobotStart {
            position,
            heading: 0.0,
        })
        .collect();
    s.max_iterations = 400;
    s.stall_iterations = 40;
    if global {
        s.controller.heading_mode = HeadingMode::Global;
    }
    s
}

#[test]
fn paper_fig7_completes_and_keeps_robots_apart() {
    let s = Scenario::preset("paper-fig7").unwrap();
    let mut sim = Simulation::new(&s).unwrap();
    assert_eq!(sim.run().unwrap(), EndReason::Complete);
    let summary = sim.summary();
    assert_eq!(summary.iterations_to[3].1, Some(summary.iterations));
    assert!(summary.min_distance > 0.5, "{}", summary.min_distance);
    assert!((summary.time_optimal_rate - 50.0).abs() < 1e-9);
}

#[test]
fn results_do_not_depend_on_the_number_of_threads() {
    let s = Scenario::preset("paper-fig7").unwrap();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut sim = Simulation::new(&s).unwrap();
            sim.run().unwrap();
            sim.history().positions.clone()
        })
    };
    assert_eq!(run(1), run(2));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn runs_end_and_robots_stay_in_region_and_cell(
        w in 4.0f64..14.0,
        h in 4.0f64..14.0,
        skew in 0.0f64..0.4,
        robots in prop::collection::vec((0.05f64..0.95, 0.05f64..0.95), 1..7),
        global in any::<bool>(),
    ) {
        let corners = vec![[0.0, 0.0], [w, 0.0], [w * (1.0 - skew), h], [w * skew, h]];
        let region = ConvexRegion::new(&corners).unwrap();
        let mut starts: Vec<Vec2> = Vec::new();
        for (u, v) in robots {
            let y = v * h;
            let (x0, x1) = (w * skew * v, w - w * skew * v);
            let p = Vec2::new(x0 + u * (x1 - x0), y);
            if region.contains(p) && starts.iter().all(|q| (q - p).norm() > 1e-3) {
                starts.push(p);
            }
        }
        prop_assume!(!starts.is_empty());
        let s = scenario(corners, starts, global);
        let mut sim = Simulation::new(&s).unwrap();
        let mut explored = sim.history().metrics[0].explored_cells;
        loop {
            let before: Vec<Vec2> = sim.positions().to_vec();
            let cells = voronoi_cells(&region, &before);
            let end = sim.step().unwrap();
            for (i, p) in sim.positions().iter().enumerate() {
                prop_assert!(region.contains(*p), "robot {} left the region: {:?}", i, p);
                prop_assert!(cells[i].polygon.contains(*p, 1e-9), "robot {} left its cell", i);
            }
            let now = sim.history().metrics.last().unwrap().explored_cells;
            prop_assert!(now >= explored);
            explored = now;
            if end.is_some() { break; }
        }
        prop_assert!(sim.iteration() <= 400);
    }
}
