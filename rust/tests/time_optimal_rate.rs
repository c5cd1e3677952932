//! The time-optimal exploration rate `2 N v r / A` is computed once, by the scenario, and the
//! simulation's summary reports that same figure.

use discoverage::{Scenario, Simulation};

#[test]
fn time_optimal_rate_is_2_n_v_r_over_the_cell_area() {
    let fig7 = Scenario::preset("paper-fig7").unwrap();
    // Five robots, v = 0.4 m per iteration, r = 2 m, A = 0.4 x 0.4 m².
    assert!((fig7.time_optimal_rate() - 50.0).abs() < 1e-9);
    let mut s = fig7.clone();
    s.robots.truncate(2);
    s.controller.speed = 0.2;
    s.vision_radius = 3.0;
    s.resolution = 0.5;
    assert!((s.time_optimal_rate() - 2.0 * 2.0 * 0.2 * 3.0 / 0.25).abs() < 1e-12);
}

#[test]
fn the_summary_reports_the_scenarios_time_optimal_rate() {
    let mut s = Scenario::preset("paper-fig7").unwrap();
    s.vision_radius = 1.5;
    let mut sim = Simulation::new(&s).unwrap();
    sim.step().unwrap();
    assert_eq!(sim.summary().time_optimal_rate, s.time_optimal_rate());
    assert!((s.time_optimal_rate() - 37.5).abs() < 1e-9);
}
