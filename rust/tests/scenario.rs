//! Scenario options beyond the paper's defaults: the shift of the cell lattice.

use discoverage::{Scenario, Simulation, Vec2};

#[test]
fn a_grid_offset_shifts_the_lattice_against_the_region_and_zero_is_the_paper_grid() {
    let paper = Scenario::preset("paper-fig7").unwrap();
    let (_, base) = paper.validate().unwrap();
    let mut shifted = paper.clone();
    shifted.grid_offset = [0.5, 0.25];
    let (_, spec) = shifted.validate().unwrap();
    let r = paper.resolution;
    assert_eq!(spec.origin, base.origin - Vec2::new(0.5 * r, 0.25 * r));
    assert!(spec.nx >= base.nx && spec.ny >= base.ny);
    // The offset round-trips through TOML; zero is not written (the paper's grid).
    let text = shifted.to_toml_string();
    assert!(text.contains("grid_offset = [0.5, 0.25]"), "{text}");
    assert_eq!(Scenario::from_toml_str(&text).unwrap(), shifted);
    assert!(!paper.to_toml_string().contains("grid_offset"));
    // The same run at [0, 0]; another run where the lattice moves.
    let run = |s: &Scenario| {
        let mut sim = Simulation::new(s).unwrap();
        sim.run().unwrap();
        sim.summary().iterations_to
    };
    let mut zero = paper.clone();
    zero.grid_offset = [0.0, 0.0];
    assert_eq!(run(&zero), run(&paper));
    assert_ne!(run(&shifted), run(&paper));
    for bad in [[1.0, 0.0], [-0.1, 0.0], [0.0, f64::NAN]] {
        let mut s = paper.clone();
        s.grid_offset = bad;
        let e = s.validate().unwrap_err().to_string();
        assert!(e.contains("grid_offset"), "{e}");
    }
}
