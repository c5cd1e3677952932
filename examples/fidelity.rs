//! The Fig. 7 run over sub-cell shifts of the cell lattice (`grid_offset`), with the cells
//! at exactly the vision radius left out, and with each sensing rule (`sensing_rule`): how
//! much the paper's open grid choices move the iterations to 98 % and 100 % explored
//! (`docs/reproduction.md`).
//!
//! ```sh
//! cargo run --release --example fidelity
//! ```

use discoverage::{Scenario, SensingRule, Simulation};

fn levels(s: &Scenario) -> (Option<usize>, Option<usize>) {
    let mut sim = Simulation::new(s).expect("a valid scenario");
    sim.run().expect("a built-in planner does not fail");
    let to = sim.summary().iterations_to;
    (to[2].1, to[3].1)
}

fn show(at: Option<usize>) -> String {
    at.map_or("never".into(), |k| k.to_string())
}

fn main() {
    let paper = Scenario::preset("paper-fig7").expect("a preset");
    let steps = [0.0, 0.25, 0.5, 0.75];
    let mut at98 = Vec::new();
    let mut at100 = Vec::new();
    println!("offset (x, y)   98 %   100 %");
    for &oy in &steps {
        for &ox in &steps {
            let mut s = paper.clone();
            s.grid_offset = [ox, oy];
            let (a, b) = levels(&s);
            println!("({ox:.2}, {oy:.2})    {:>5}  {:>6}", show(a), show(b));
            at98.extend(a);
            at100.extend(b);
        }
    }
    for (name, v) in [("98 %", &mut at98), ("100 %", &mut at100)] {
        v.sort_unstable();
        let median = if v.is_empty() { 0 } else { v[v.len() / 2] };
        println!(
            "{name}: {} of 16 reached; min {}, median {median}, max {}",
            v.len(),
            v.first().copied().unwrap_or(0),
            v.last().copied().unwrap_or(0)
        );
    }
    // The exact-radius tie: cells whose centre lies at exactly r are seen (a relative
    // tolerance of 1e-9 on r squared); a radius smaller by 1e-9 leaves them out.
    let mut strict = paper.clone();
    strict.vision_radius *= 1.0 - 1e-9;
    let (a, b) = levels(&paper);
    let (c, d) = levels(&strict);
    println!(
        "exact-radius cells seen: 98 % at {}, 100 % at {}; left out: {}, {}",
        show(a),
        show(b),
        show(c),
        show(d)
    );
    // The sensing rule: which cells of the disc count as seen.
    for rule in SensingRule::ALL {
        let mut s = paper.clone();
        s.sensing_rule = rule;
        let (a, b) = levels(&s);
        println!(
            "sensing rule {}: 98 % at {}, 100 % at {}",
            rule.name(),
            show(a),
            show(b)
        );
    }
}
