//! Embeds discoverage in a plain Rust program, without Python: runs the paper's five-robot
//! scenario (Fig. 7) to completion and prints the coverage curve's milestones.
//!
//! ```text
//! cargo run --release --example explore [preset-or-file.toml]
//! ```

use discoverage::{Scenario, Simulation};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let arg = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "paper-fig7".into());
    let scenario = if arg.ends_with(".toml") {
        Scenario::from_toml_file(std::path::Path::new(&arg))?
    } else {
        Scenario::preset(&arg)?
    };
    let mut sim = Simulation::new(&scenario)?;
    let end = sim.run()?;
    let s = sim.summary();
    println!(
        "{}: {} after {} iterations",
        scenario.name,
        end.name(),
        s.iterations
    );
    for (level, at) in s.iterations_to {
        match at {
            Some(k) => println!("  {level:>3}% explored at iteration {k}"),
            None => println!("  {level:>3}% never reached"),
        }
    }
    println!(
        "  mean newly explored {:.2} cells/iteration (time-optimal {:.1})",
        s.mean_newly_explored, s.time_optimal_rate
    );
    for (i, length) in s.path_lengths.iter().enumerate() {
        println!("  robot {i} travelled {length:.2} m");
    }
    Ok(())
}
