//! The seams of the world: a program's own planner and sensor run a whole simulation,
//! actions given from outside go through the same motion law, and Lloyd's planner is
//! centroidal coverage.

use discoverage::{
    Action, EndReason, GridMap, Lloyd, Parts, Planner, Scenario, Seen, Sensor, Simulation, Truth,
    Vec2, View,
};

/// Drives every robot along a fixed heading and counts its calls.
struct Fixed {
    heading: f64,
    calls: usize,
}

impl Planner for Fixed {
    fn plan(&mut self, view: &View<'_>, actions: &mut Vec<Action>) -> discoverage::Result<()> {
        self.calls += 1;
        actions.clear();
        actions.extend(view.positions.iter().map(|_| Action::Heading(self.heading)));
        Ok(())
    }
}

/// Sees only the cell under the robot.
struct Under;

impl Sensor for Under {
    fn sense(&self, truth: &Truth, belief: &mut GridMap, p: Vec2, seen: &mut Seen) {
        let spec = *belief.spec();
        let (ix, iy) = spec.clamped_cell_of(p);
        seen.see(truth, belief.states_mut(), iy * spec.nx + ix);
    }
}

/// A number of `tests/golden.toml`, the one home of the engine's numbers for the presets.
fn golden(preset: &str, key: &str) -> i64 {
    let text = include_str!("../../tests/golden.toml");
    let table: toml::Table = text.parse().expect("tests/golden.toml is TOML");
    table[preset][key].as_integer().expect("an integer")
}

fn square(robots: &[[f64; 2]]) -> Scenario {
    let mut s = Scenario::preset("paper-fig7").unwrap();
    s.region = vec![[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]];
    s.density = discoverage::Density::Uniform;
    s.robots = robots
        .iter()
        .map(|p| discoverage::RobotStart {
            position: Vec2::new(p[0], p[1]),
            heading: 0.0,
        })
        .collect();
    s
}

#[test]
fn own_planner_and_sensor_drive_the_run() {
    let s = square(&[[1.0, 5.0]]);
    let parts = Parts {
        planner: Some(Box::new(Fixed {
            heading: 0.0,
            calls: 0,
        })),
        sensor: Some(Box::new(Under)),
        partition: None,
    };
    let mut sim = Simulation::with_parts(&s, parts).unwrap();
    // The start senses the one cell under the robot.
    assert_eq!(sim.history().metrics[0].newly_explored, 1);
    sim.run_for(10).unwrap();
    // Ten steps of 0.4 m east: x = 5.0, one new cell per 0.4 m cell crossed.
    let p = sim.positions()[0];
    assert!(
        (p.x - 5.0).abs() < 1e-12 && (p.y - 5.0).abs() < 1e-12,
        "{p}"
    );
    let newly: usize = sim.history().metrics.iter().map(|m| m.newly_explored).sum();
    assert_eq!(newly, 11);
    assert_eq!(sim.history().newly_by_robot[3], vec![1]);
    // Cut at the region's wall: x never passes 10.
    sim.run_for(30).unwrap();
    assert!((sim.positions()[0].x - 10.0).abs() < 1e-12);
}

#[test]
fn applied_actions_replay_the_planners_run_exactly() {
    let s = Scenario::preset("paper-fig7").unwrap();
    let mut planned = Simulation::new(&s).unwrap();
    let mut replayed = Simulation::new(&s).unwrap();
    let mut targets = 0;
    loop {
        let end = planned.step().unwrap();
        let d = planned.last_decision().unwrap();
        // The decision's actions: the target of a fallback robot, else its heading.
        let actions: Vec<Action> = (0..d.headings.len())
            .map(|i| match d.fallback[i] {
                true => Action::Target(d.targets[i]),
                false => Action::Heading(d.headings[i]),
            })
            .collect();
        targets += d.fallback.iter().filter(|&&f| f).count();
        replayed.apply(&actions).unwrap();
        let k = planned.iteration();
        assert_eq!(replayed.positions(), planned.positions(), "iteration {k}");
        assert_eq!(replayed.headings(), planned.headings(), "iteration {k}");
        assert_eq!(replayed.history().metrics[k], planned.history().metrics[k]);
        if end.is_some() {
            break;
        }
    }
    assert_eq!(replayed.end_reason(), Some(EndReason::Complete));
    assert_eq!(
        replayed.iteration() as i64,
        golden("paper-fig7", "iterations")
    );
    assert!(targets > 0, "the replay covers fallback moves too");
}

#[test]
fn applied_targets_move_at_most_speed_toward_them() {
    let s = square(&[[2.0, 2.0], [8.0, 8.0]]);
    let mut sim = Simulation::new(&s).unwrap();
    sim.apply(&[
        Action::Target(Vec2::new(2.1, 2.0)),
        Action::Target(Vec2::new(8.0, 4.0)),
    ])
    .unwrap();
    let p = sim.positions();
    assert!((p[0] - Vec2::new(2.1, 2.0)).norm() < 1e-12, "{}", p[0]);
    assert!((p[1] - Vec2::new(8.0, 7.6)).norm() < 1e-12, "{}", p[1]);
    assert!((sim.headings()[1] + std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    assert_eq!(sim.history().metrics[1].fallback_robots, 2);
}

#[test]
fn bad_actions_are_errors_naming_the_parameter_and_move_nothing() {
    let s = square(&[[2.0, 2.0], [8.0, 8.0]]);
    let mut sim = Simulation::new(&s).unwrap();
    let e = sim.apply(&[Action::Heading(0.0)]).unwrap_err();
    assert!(e.to_string().contains("actions"), "{e}");
    let e = sim
        .apply(&[Action::Heading(f64::NAN), Action::Heading(0.0)])
        .unwrap_err();
    assert!(e.to_string().contains("headings"), "{e}");
    let e = sim
        .apply(&[
            Action::Heading(0.0),
            Action::Target(Vec2::new(1.0, f64::INFINITY)),
        ])
        .unwrap_err();
    assert!(e.to_string().contains("targets"), "{e}");
    assert_eq!(sim.iteration(), 0);
    // A heading of 2 pi + 0.1 is wrapped to 0.1.
    sim.apply(&[
        Action::Heading(std::f64::consts::TAU + 0.1),
        Action::Heading(0.0),
    ])
    .unwrap();
    assert!((sim.headings()[0] - 0.1).abs() < 1e-12);
}

#[test]
fn lloyd_planner_converges_to_the_centroids_of_the_cells() {
    // Two robots in a 10 m square, uniform density: Lloyd's fixed point puts them at the
    // centroids of the two halves, (2.5, 5) and (7.5, 5), whatever the split direction.
    let s = square(&[[3.0, 4.0], [6.0, 6.5]]);
    let parts = Parts {
        planner: Some(Box::new(Lloyd)),
        ..Parts::default()
    };
    let mut sim = Simulation::with_parts(&s, parts).unwrap();
    sim.run_for(200).unwrap();
    let p = sim.positions().to_vec();
    let d = (p[0] - p[1]).norm();
    let mid = (p[0] + p[1]) / 2.0;
    assert!((d - 5.0).abs() < 0.05, "distance {d}");
    assert!((mid - Vec2::new(5.0, 5.0)).norm() < 0.05, "midpoint {mid}");
    // Each robot sits at the centroid of its cell's grid cells (within a cell).
    for (i, cell) in sim.cells().iter().enumerate() {
        let c = cell.polygon.centroid().unwrap();
        assert!(
            (c - p[i]).norm() < 0.3,
            "robot {i} at {} vs centroid {c}",
            p[i]
        );
    }
}

/// Vertical strips: robot i owns the cells between the midpoints to its x-neighbours (in
/// a square region, with robots at distinct x). Not Voronoi: it shows that the planner and
/// the motion law only ask the partition.
struct Strips {
    positions: Vec<Vec2>,
    /// Strip bounds in x, per robot.
    bounds: Vec<(f64, f64)>,
}

impl discoverage::Partition for Strips {
    fn update(&mut self, _belief: &GridMap, positions: &[Vec2]) {
        self.positions = positions.to_vec();
        let mut order: Vec<usize> = (0..positions.len()).collect();
        order.sort_by(|&a, &b| positions[a].x.total_cmp(&positions[b].x));
        self.bounds = vec![(0.0, 10.0); positions.len()];
        for w in order.windows(2) {
            let mid = (positions[w[0]].x + positions[w[1]].x) / 2.0;
            self.bounds[w[0]].1 = mid;
            self.bounds[w[1]].0 = mid;
        }
    }
    fn positions(&self) -> &[Vec2] {
        &self.positions
    }
    fn assign(
        &self,
        spec: &discoverage::GridSpec,
        cells: &[u32],
        _hints: Option<&[discoverage::frontier::FrontierCache]>,
    ) -> Vec<u32> {
        cells
            .iter()
            .map(|&c| {
                let x = spec.centre(c as usize).x;
                self.bounds
                    .iter()
                    .position(|b| b.0 <= x && x < b.1)
                    .unwrap_or(0) as u32
            })
            .collect()
    }
    fn centroid(&self, i: usize, _belief: &GridMap, _density: &discoverage::Density) -> Vec2 {
        Vec2::new((self.bounds[i].0 + self.bounds[i].1) / 2.0, 5.0)
    }
    fn step_fraction(&self, i: usize, step: Vec2, _limits: &discoverage::MotionLimits) -> f64 {
        let (p, (lo, hi)) = (self.positions[i], self.bounds[i]);
        let x = p.x + step.x;
        let t: f64 = if x > hi && step.x > 0.0 {
            (hi - p.x) / step.x
        } else if x < lo && step.x < 0.0 {
            (lo - p.x) / step.x
        } else {
            1.0
        };
        let y = p.y + t * step.y;
        let t = if !(0.0..=10.0).contains(&y) { 0.0 } else { t };
        t.clamp(0.0, 1.0)
    }
}

#[test]
fn discoverage_runs_on_a_partition_of_the_programs_own() {
    let s = square(&[[2.0, 5.0], [5.0, 2.0], [8.0, 8.0]]);
    let parts = Parts {
        partition: Some(Box::new(Strips {
            positions: Vec::new(),
            bounds: Vec::new(),
        })),
        ..Parts::default()
    };
    let mut sim = Simulation::with_parts(&s, parts).unwrap();
    sim.run_for(300).unwrap();
    let h = sim.history();
    // Every move stays in its robot's strip of the iteration it was decided in.
    for k in 1..h.positions.len() {
        let mut xs: Vec<(f64, usize)> = h.positions[k - 1]
            .iter()
            .enumerate()
            .map(|(i, p)| (p.x, i))
            .collect();
        xs.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (r, &(x, i)) in xs.iter().enumerate() {
            let lo = if r == 0 { 0.0 } else { (xs[r - 1].0 + x) / 2.0 };
            let hi = if r + 1 == xs.len() {
                10.0
            } else {
                (xs[r + 1].0 + x) / 2.0
            };
            let next = h.positions[k][i].x;
            assert!(
                lo - 1e-9 <= next && next <= hi + 1e-9,
                "iteration {k} robot {i}"
            );
        }
    }
    assert!(
        sim.summary().explored_fraction > 0.9,
        "{}",
        sim.summary().explored_fraction
    );
}
