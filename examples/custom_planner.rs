//! A simulation with a planner and a sensor of the program's own, from plain Rust.
//!
//! The planner sends every robot toward the nearest frontier cell it owns (a greedy
//! baseline), and the sensor is a square field of view instead of the paper's disc. The
//! world, the partition and the motion law are the library's: only the policy and the
//! sensing change.
//!
//! ```text
//! cargo run --release --example custom_planner
//! ```

use discoverage::{
    Action, GridMap, Parts, Planner, Scenario, Seen, Sensor, Simulation, Truth, Vec2, View,
};

/// Every robot drives toward the nearest frontier cell of its own cell; with none, it
/// covers its cell (the centroid).
struct NearestFrontier;

impl Planner for NearestFrontier {
    fn plan(&mut self, view: &View<'_>, actions: &mut Vec<Action>) -> discoverage::Result<()> {
        let spec = view.belief.spec();
        let (start, owned) = view.frontier_by_robot();
        actions.clear();
        for (i, &p) in view.positions.iter().enumerate() {
            let nearest = owned[start[i]..start[i + 1]]
                .iter()
                .map(|&k| spec.centre(view.frontier[k as usize] as usize))
                .min_by(|a, b| (a - p).norm_squared().total_cmp(&(b - p).norm_squared()));
            actions.push(match nearest {
                Some(q) => Action::Target(q),
                None => Action::Target(view.partition.centroid(i, view.belief, view.density)),
            });
        }
        Ok(())
    }
}

/// Sees every cell whose centre lies in the axis-aligned square of half side `half`.
struct SquareSensor {
    half: f64,
}

impl Sensor for SquareSensor {
    fn sense(&self, truth: &Truth, belief: &mut GridMap, position: Vec2, seen: &mut Seen) {
        let spec = *belief.spec();
        let reach = Vec2::new(self.half, self.half);
        let Some(((x0, x1), (y0, y1))) = spec.cell_range(position - reach, position + reach) else {
            return;
        };
        let states = belief.states_mut();
        for iy in y0..=y1 {
            for ix in x0..=x1 {
                seen.see(truth, states, iy * spec.nx + ix);
            }
        }
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let scenario = Scenario::preset("paper-fig7")?;
    let parts = Parts {
        planner: Some(Box::new(NearestFrontier)),
        sensor: Some(Box::new(SquareSensor { half: 1.6 })),
        partition: None,
    };
    let mut sim = Simulation::with_parts(&scenario, parts)?;
    let end = sim.run()?;
    let s = sim.summary();
    println!(
        "nearest frontier, square sensor: {} after {} iterations",
        end.name(),
        s.iterations
    );
    for (level, at) in s.iterations_to {
        match at {
            Some(k) => println!("  {level:>3}% explored at iteration {k}"),
            None => println!("  {level:>3}% never reached"),
        }
    }
    Ok(())
}
