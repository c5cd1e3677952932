//! Many independent runs at once, in parallel over all cores (rayon), with a shared
//! progress counter and a cancel flag. Each run is computed exactly as on its own, so a
//! batch gives identical numbers on any number of threads.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::scenario::Scenario;
use crate::simulation::{RunRecord, Simulation};

/// Shared between a batch and whoever watches it.
#[derive(Debug, Default)]
pub struct BatchControl {
    done: AtomicUsize,
    /// Seen inside a step too ([`Simulation::step_or_cancel`]).
    cancel: Arc<AtomicBool>,
}

impl BatchControl {
    /// Runs finished so far.
    pub fn done(&self) -> usize {
        self.done.load(Ordering::Relaxed)
    }
    /// Asks the batch to stop: runs in progress end at their next iteration, or inside a
    /// long one (which is then not recorded).
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }
    /// Whether the batch was asked to stop.
    pub fn cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }
}

/// Runs every scenario to its end, in parallel, on `threads` threads (`None`: all cores).
/// Results come back in the order of `scenarios`. A cancelled batch returns the runs cut
/// short where they were.
pub fn run_batch(
    scenarios: &[Scenario],
    threads: Option<usize>,
    control: &BatchControl,
) -> Result<Vec<RunRecord>> {
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(t) = threads {
        if t == 0 {
            return Err(Error::param("threads", "must be at least 1"));
        }
        builder = builder.num_threads(t);
    }
    let pool = builder
        .build()
        .map_err(|e| Error::param("threads", e.to_string()))?;
    // Validate everything first: a bad scenario fails the batch before any work is done.
    for (i, s) in scenarios.iter().enumerate() {
        s.validate().map_err(|e| match e {
            Error::InvalidParameter { name, reason } => Error::InvalidParameter {
                name: format!("scenarios[{i}].{name}"),
                reason,
            },
            other => other,
        })?;
    }
    pool.install(|| {
        scenarios
            .par_iter()
            .with_max_len(1)
            .map(|s| {
                let mut sim = Simulation::new(s)?;
                while !control.cancelled() {
                    match sim.step_or_cancel(&control.cancel)? {
                        Some(None) => {}
                        Some(Some(_)) | None => break,
                    }
                }
                control.done.fetch_add(1, Ordering::Relaxed);
                Ok(sim.into_record())
            })
            .collect()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn batch_equals_single_runs_on_one_and_two_threads() {
        let base = Scenario::preset("paper-fig7").unwrap();
        let scenarios: Vec<Scenario> = (0..6)
            .map(|seed| base.with_random_starts(5, seed, 0.4).unwrap())
            .collect();
        let control = BatchControl::default();
        let one = run_batch(&scenarios, Some(1), &control).unwrap();
        let two = run_batch(&scenarios, Some(2), &control).unwrap();
        assert_eq!(control.done(), 12);
        for (k, s) in scenarios.iter().enumerate() {
            let mut sim = Simulation::new(s).unwrap();
            sim.run().unwrap();
            assert_eq!(one[k].history.positions, sim.history().positions);
            assert_eq!(two[k].history.positions, sim.history().positions);
            assert_eq!(one[k].summary, sim.summary());
        }
    }

    #[test]
    fn cancelled_batch_stops_early() {
        let base = Scenario::preset("paper-fig6").unwrap();
        let control = BatchControl::default();
        control.cancel();
        let out = run_batch(&[base], Some(1), &control).unwrap();
        assert_eq!(out[0].summary.iterations, 0);
    }
}
