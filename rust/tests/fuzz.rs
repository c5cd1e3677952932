//! Adversarial input through the public Rust entry points: every call returns a value or
//! an `Error`, never a panic.

use discoverage::controller::{Controller, ControllerParams};
use discoverage::frontier::Frontier;
use discoverage::grid::{GridMap, GridSpec, Neighbourhood};
use discoverage::objective::{best_heading, objective, HeadingMode};
use discoverage::partition::{voronoi_cells, RobotIndex};
use discoverage::{ConvexRegion, Density, RobotStart, Scenario, Simulation, Vec2};
use proptest::prelude::*;

fn nasty() -> impl Strategy<Value = f64> {
    prop_oneof![
        any::<f64>(),
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(-f64::INFINITY),
        Just(0.0),
        Just(-0.0),
        Just(1e-300),
        Just(1e300),
        Just(f64::MIN_POSITIVE),
        -30.0f64..30.0,
        0.01f64..5.0,
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn scenarios_validate_or_fail_cleanly(
        corners in prop::collection::vec((nasty(), nasty()), 0..8),
        robots in prop::collection::vec((nasty(), nasty(), nasty()), 0..5),
        theta in nasty(), sigma in nasty(), resolution in nasty(),
        radius in nasty(), speed in nasty(), rho in nasty(),
        global in any::<bool>(),
    ) {
        let corners: Vec<[f64; 2]> = corners.into_iter().map(|(x, y)| [x, y]).collect();
        let mut s = Scenario::paper_defaults("fuzz", &corners, Density::Uniform);
        s.robots = robots
            .into_iter()
            .map(|(x, y, h)| RobotStart { position: Vec2::new(x, y), heading: h })
            .collect();
        s.controller = ControllerParams {
            theta, sigma, speed, robot_radius: rho,
            heading_mode: if global { HeadingMode::Global } else { HeadingMode::Local },
            stay_in_cell: true,
        };
        s.resolution = resolution;
        s.vision_radius = radius;
        s.max_iterations = 5;
        if let Ok(mut sim) = Simulation::new(&s) {
            sim.run().unwrap();
            prop_assert!(sim.positions().iter().all(|p| p.x.is_finite() && p.y.is_finite()));
        }
        let _ = Scenario::from_toml_str(&s.to_toml_string());
    }

    #[test]
    fn partition_and_index_never_panic(
        robots in prop::collection::vec((nasty(), nasty()), 0..12),
        query in (nasty(), nasty()),
    ) {
        let region = ConvexRegion::new(&[[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]]).unwrap();
        let positions: Vec<Vec2> = robots.into_iter().map(|(x, y)| Vec2::new(x, y)).collect();
        let cells = voronoi_cells(&region, &positions);
        prop_assert_eq!(cells.len(), positions.len());
        let _ = RobotIndex::new(&positions).nearest(Vec2::new(query.0, query.1));
    }

    #[test]
    fn controller_decides_or_fails_cleanly(
        states in prop::collection::vec(0u8..6, 1..64),
        width in 1usize..8,
        origin in (nasty(), nasty()),
        resolution in nasty(),
        robots in prop::collection::vec((nasty(), nasty(), nasty()), 0..4),
    ) {
        let region = ConvexRegion::new(&[[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0]]).unwrap();
        let controller = Controller::new(region, Density::Uniform, ControllerParams::default()).unwrap();
        let height = states.len() / width;
        if height == 0 { return Ok(()); }
        let Ok(spec) = GridSpec::new(Vec2::new(origin.0, origin.1), resolution, width, height) else {
            return Ok(());
        };
        let Ok(mut grid) = GridMap::from_states(spec, states[..width * height].to_vec()) else {
            return Ok(());
        };
        let frontier = Frontier::scan(&mut grid, Neighbourhood::Eight);
        let positions: Vec<Vec2> = robots.iter().map(|r| Vec2::new(r.0, r.1)).collect();
        let headings: Vec<f64> = robots.iter().map(|r| r.2).collect();
        if let Ok(d) = controller.decide(&grid, frontier.cells(), &positions, &headings) {
            prop_assert_eq!(d.headings.len(), positions.len());
            prop_assert!(d.next_positions.iter().all(|p| controller.region().contains(*p)));
        }
    }

    #[test]
    fn objective_functions_validate(
        p in (nasty(), nasty()),
        pts in prop::collection::vec((nasty(), nasty(), nasty()), 0..6),
        theta in nasty(), sigma in nasty(), previous in nasty(),
    ) {
        let p = Vec2::new(p.0, p.1);
        let points: Vec<Vec2> = pts.iter().map(|q| Vec2::new(q.0, q.1)).collect();
        let weights: Vec<f64> = pts.iter().map(|q| q.2).collect();
        let _ = objective(p, &[previous, 0.0], &points, &weights, theta, sigma);
        if let Ok(h) = best_heading(p, &points, &weights, previous, theta, sigma, HeadingMode::Global) {
            prop_assert!(h.is_finite());
        }
    }
}
