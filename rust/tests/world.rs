//! The world on a truth map of its own: sensing marks cells free or obstacle from the truth,
//! obstacles never join the frontier, and the run is complete when every free cell is known.

use discoverage::grid::{state, GridMap, GridSpec, Neighbourhood};
use discoverage::sensing::{DiscSensor, Sensor, Truth};
use discoverage::world::StepRecord;
use discoverage::{Density, EndLimits, EndReason, Vec2, World};

/// A 10 x 10 grid of 1 m cells with a wall at column 5, rows 0..=6.
fn walled() -> (GridMap, GridMap) {
    let spec = GridSpec::new(Vec2::zeros(), 1.0, 10, 10).unwrap();
    let mut truth = vec![state::FREE; spec.len()];
    for iy in 0..=6 {
        truth[iy * 10 + 5] = state::OBSTACLE;
    }
    let truth = GridMap::from_states(spec, truth).unwrap();
    let belief = GridMap::from_states(spec, vec![state::UNKNOWN; spec.len()]).unwrap();
    (truth, belief)
}

fn world(sensor: &dyn Sensor, at: Vec2) -> World {
    let (truth, belief) = walled();
    World::new(
        Truth::Map(truth),
        belief,
        Density::Uniform,
        Neighbourhood::Eight,
        vec![at],
        vec![0.0],
        EndLimits {
            max_iterations: 100,
            stall_iterations: 10,
        },
        sensor,
    )
    .unwrap()
}

#[test]
fn sensing_marks_the_truths_obstacles_and_keeps_them_out_of_the_frontier() {
    let sensor = DiscSensor::new(1.5);
    let w = world(&sensor, Vec2::new(4.5, 3.5));
    let states = w.belief().states();
    // Within 1.5 m of (4.5, 3.5): columns 3..=5 of rows 2..=4 (9 cells, the corners at
    // sqrt 2); the wall cells (5, 2), (5, 3), (5, 4) among them are obstacles.
    for iy in 2..=4 {
        assert_eq!(states[iy * 10 + 5], state::OBSTACLE, "row {iy}");
        assert_eq!(states[iy * 10 + 4], state::FREE, "row {iy}");
    }
    assert_eq!(w.history().metrics[0].newly_explored, 6);
    assert_eq!(w.belief().count_states().obstacle, 3);
    // The frontier: unknown cells next to the 6 free ones. The unknown wall cell (5, 1)
    // is one (nothing tells it apart yet); the known wall cells are not.
    let frontier = w.frontier().cells().to_vec();
    assert!(frontier.contains(&15));
    for c in [25, 35, 45] {
        assert!(!frontier.contains(&c), "cell {c}");
    }
    // Seen, the wall cell (5, 1) turns obstacle and leaves the frontier.
    let mut w = w;
    w.advance(
        &[Vec2::new(4.5, 1.5)],
        &[0.0],
        None,
        StepRecord::default(),
        &sensor,
    );
    assert_eq!(w.belief().state(15), state::OBSTACLE);
    assert!(!w.frontier().cells().contains(&15));
    for &c in w.frontier().cells() {
        assert_eq!(w.belief().state(c as usize), state::FRONTIER);
    }
    // The ground to explore is the truth's free cells: 100 - 7 wall cells.
    assert_eq!(w.ground_cells(), 93);
}

#[test]
fn a_world_is_complete_when_every_free_cell_is_known() {
    let sensor = DiscSensor::new(20.0);
    let w = world(&sensor, Vec2::new(1.5, 1.5));
    assert_eq!(w.end_reason(), Some(EndReason::Complete));
    assert_eq!(w.explored_fraction(), 1.0);
    assert_eq!(w.belief().count_states().obstacle, 7);
    assert!(w.frontier().is_empty());
}

#[test]
fn advance_moves_senses_and_records() {
    let sensor = DiscSensor::new(0.6);
    let mut w = world(&sensor, Vec2::new(0.5, 9.5));
    for k in 1..=9 {
        let p = Vec2::new(0.5 + k as f64, 9.5);
        w.advance(&[p], &[0.0], None, StepRecord::default(), &sensor);
    }
    // A row above the wall: 10 cells seen, one per step, none an obstacle.
    let m = &w.history().metrics;
    assert_eq!(m.len(), 10);
    assert!(m.iter().all(|r| r.newly_explored == 1));
    assert_eq!(w.history().newly_by_robot[9], vec![1]);
    assert_eq!(w.iteration(), 9);
    assert_eq!(m[9].explored_cells, 10);
}

#[test]
fn a_truth_of_another_shape_is_an_error() {
    let (_, belief) = walled();
    let spec = GridSpec::new(Vec2::zeros(), 1.0, 9, 10).unwrap();
    let other = GridMap::from_states(spec, vec![state::FREE; spec.len()]).unwrap();
    let e = World::new(
        Truth::Map(other),
        belief,
        Density::Uniform,
        Neighbourhood::Eight,
        vec![Vec2::new(1.0, 1.0)],
        vec![0.0],
        EndLimits {
            max_iterations: 10,
            stall_iterations: 1,
        },
        &DiscSensor::new(1.0),
    )
    .unwrap_err();
    assert!(e.to_string().contains("truth"), "{e}");
}

#[test]
fn a_simulation_runs_on_a_world_of_the_callers() {
    let mut s = discoverage::Scenario::preset("paper-fig7").unwrap();
    s.region = vec![[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]];
    s.density = Density::Uniform;
    let sensor = DiscSensor::new(2.0);
    let w = world(&sensor, Vec2::new(8.5, 8.5));
    let mut sim =
        discoverage::Simulation::with_world(&s, w, discoverage::Parts::default()).unwrap();
    sim.run_for(30).unwrap();
    let m = &sim.history().metrics;
    assert_eq!(m.len(), 31);
    // Explored only grows, and counts the truth's free cells (93) as the whole.
    assert!(m
        .windows(2)
        .all(|w| w[1].explored_cells >= w[0].explored_cells));
    let last = m.last().unwrap();
    assert!((last.explored_fraction - last.explored_cells as f64 / 93.0).abs() < 1e-15);
    assert!(last.explored_cells > m[0].explored_cells);
}

#[test]
fn a_seen_cell_takes_free_or_obstacle_and_is_recorded_once() {
    use discoverage::Seen;
    let spec = GridSpec::new(Vec2::zeros(), 1.0, 3, 1).unwrap();
    // A truth that is unknown at cell 2 (outside a real map): seen, it is not ground.
    let truth = Truth::Map(
        GridMap::from_states(spec, vec![state::FREE, state::OBSTACLE, state::UNKNOWN]).unwrap(),
    );
    let mut belief = vec![state::UNKNOWN, state::FRONTIER, state::UNKNOWN];
    let mut seen = Seen::default();
    for c in [0, 1, 2, 0] {
        seen.see(&truth, &mut belief, c);
    }
    assert_eq!(belief, vec![state::FREE, state::OBSTACLE, state::OBSTACLE]);
    assert_eq!((seen.free, seen.obstacle), (vec![0], vec![1, 2]));
}

#[test]
fn each_robot_counts_the_cells_it_saw_and_overlap_is_their_sum_over_the_union_minus_one() {
    let (truth, belief) = walled();
    let sensor = DiscSensor::new(1.0);
    // Two robots one metre apart on the row y = 8.5: discs of 5 cells (the centre and its
    // four neighbours), sharing the two cells between them.
    let mut w = World::new(
        Truth::Map(truth),
        belief,
        Density::Uniform,
        Neighbourhood::Eight,
        vec![Vec2::new(1.5, 8.5), Vec2::new(2.5, 8.5)],
        vec![0.0, 0.0],
        EndLimits {
            max_iterations: 100,
            stall_iterations: 10,
        },
        &sensor,
    )
    .unwrap();
    assert!(w.track_seen_by_robot(&sensor));
    let s = w.summary(0.0);
    assert_eq!(s.seen_by_robot, Some(vec![5, 5]));
    assert_eq!(s.seen_cells, Some(8));
    assert_eq!(s.overlap, Some(10.0 / 8.0 - 1.0));
    // Robot 0 steps onto robot 1's start, robot 1 one cell down.
    w.advance(
        &[Vec2::new(2.5, 8.5), Vec2::new(2.5, 7.5)],
        &[0.0, 0.0],
        None,
        StepRecord::default(),
        &sensor,
    );
    let s = w.summary(0.0);
    // Robot 0 sees (3, 8), (2, 9), (2, 7) anew; robot 1 (1, 7), (3, 7), (2, 6); of these
    // only (3, 7) and (2, 6) are new to the team.
    assert_eq!(s.seen_by_robot, Some(vec![8, 8]));
    assert_eq!(s.seen_cells, Some(10));
    assert_eq!(s.overlap, Some(16.0 / 10.0 - 1.0));
}

#[test]
fn a_world_without_tracking_has_no_overlap_figures() {
    let sensor = DiscSensor::new(1.0);
    let s = world(&sensor, Vec2::new(1.5, 8.5)).summary(0.0);
    assert_eq!(
        (s.seen_by_robot, s.seen_cells, s.overlap),
        (None, None, None)
    );
    assert_eq!((s.wall_contacts, s.robot_contacts), (0, 0));
}

#[test]
fn prior_reveals_are_recorded_with_their_iteration_free_cells_then_walls() {
    let sensor = DiscSensor::new(0.4);
    let mut w = world(&sensor, Vec2::new(0.5, 0.5));
    assert!(w.history().revealed.is_empty());
    // Within 1 m of (5.5, 7.5): the free cell (5, 7), its free neighbours (4, 7), (6, 7),
    // (5, 8) and the wall's top cell (5, 6).
    let newly = w.reveal(&[Vec2::new(5.5, 7.5)], 1.0).unwrap();
    assert_eq!(newly, 4);
    let at_start: Vec<(usize, u32)> = w.history().revealed.clone();
    assert_eq!(at_start.len(), 5);
    assert!(at_start.iter().all(|&(k, _)| k == 0));
    assert_eq!(
        at_start.last(),
        Some(&(0, 65)),
        "the wall cell comes after the free ones"
    );
    let mut free: Vec<u32> = at_start[..4].iter().map(|&(_, c)| c).collect();
    free.sort_unstable();
    assert_eq!(free, vec![74, 75, 76, 85]);
    // A reveal after one iteration is recorded at iteration 1; known cells are left out.
    w.advance(
        &[Vec2::new(0.5, 1.5)],
        &[0.0],
        None,
        StepRecord::default(),
        &sensor,
    );
    w.reveal_cells(&[75, 76, 77]).unwrap();
    assert_eq!(&w.history().revealed[5..], &[(1, 77)]);
}
