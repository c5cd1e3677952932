//! `random-walk`: each robot drives along a seeded random heading, held for a seeded
//! number of iterations; where the full step ahead is cut (a wall, an unknown cell, the
//! region's border) it bounces: the heading mirrored across the vertical, then the
//! horizontal, then reversed, the first whose full step is free, else a fresh random
//! heading (up to 8 draws), else the candidate that goes farthest.

use std::f64::consts::PI;

use super::non_negative;
use crate::error::{Error, Result};
use crate::geometry::Vec2;
use crate::objective::wrap_heading;
use crate::partition::MotionLimits;
use crate::planner::{Action, Planner, View};
use crate::random::SplitMix64;

/// Fresh random headings tried when no mirror image of a blocked heading is free.
const BOUNCE_DRAWS: usize = 8;

/// The parameters (`planner_params.random-walk`).
#[derive(Clone, Debug, PartialEq)]
pub struct RandomWalkParams {
    /// The seed of every robot's generator (robot i draws from its own stream, so the
    /// walk does not depend on the thread count nor on the other robots).
    pub seed: u64,
    /// The fewest iterations a heading is held (default 5, a choice).
    pub min_hold: u64,
    /// The most iterations a heading is held (default 20, a choice).
    pub max_hold: u64,
}

impl Default for RandomWalkParams {
    fn default() -> Self {
        RandomWalkParams {
            seed: 0,
            min_hold: 5,
            max_hold: 20,
        }
    }
}

impl RandomWalkParams {
    /// Checks every parameter's domain (errors name `planner_params.random-walk.…`).
    pub fn validate(&self) -> Result<()> {
        if self.min_hold == 0 {
            return Err(Error::param(
                "planner_params.random-walk.min_hold",
                "must be at least 1",
            ));
        }
        if self.max_hold < self.min_hold {
            return Err(Error::param(
                "planner_params.random-walk.max_hold",
                format!(
                    "must be at least min_hold ({}), got {}",
                    self.min_hold, self.max_hold
                ),
            ));
        }
        Ok(())
    }
}

/// One robot's walk.
#[derive(Clone, Debug)]
struct Walker {
    rng: SplitMix64,
    heading: f64,
    left: u64,
}

/// The random walk: see the module documentation.
#[derive(Clone, Debug)]
pub struct RandomWalk {
    params: RandomWalkParams,
    limits: MotionLimits,
    walkers: Vec<Walker>,
}

impl RandomWalk {
    /// The walk with `params` (validated), for robots of radius `robot_radius` (the free
    /// step ahead is judged with it).
    pub fn new(params: RandomWalkParams, robot_radius: f64) -> Result<RandomWalk> {
        params.validate()?;
        non_negative("robot_radius", robot_radius)?;
        Ok(RandomWalk {
            params,
            limits: MotionLimits {
                stay_in_cell: false,
                robot_radius,
            },
            walkers: Vec::new(),
        })
    }

    /// The heading robot `i` holds, radians, once it has walked.
    pub fn heading(&self, i: usize) -> Option<f64> {
        self.walkers.get(i).map(|w| w.heading)
    }
}

impl Walker {
    fn new(seed: u64, i: usize) -> Walker {
        // Robot i's stream: a generator seeded from the (seed, i) pair's own mix.
        let mut mix = SplitMix64::new(seed ^ (i as u64).wrapping_mul(0xD1B5_4A32_D192_ED03));
        Walker {
            rng: SplitMix64::new(mix.next_u64()),
            heading: 0.0,
            left: 0,
        }
    }

    fn draw_heading(&mut self) -> f64 {
        wrap_heading(-PI + 2.0 * PI * self.rng.next_f64())
    }

    fn draw_hold(&mut self, params: &RandomWalkParams) -> u64 {
        let span = params.max_hold - params.min_hold + 1;
        params.min_hold + self.rng.next_u64() % span
    }
}

impl Planner for RandomWalk {
    fn plan(&mut self, view: &View<'_>, actions: &mut Vec<Action>) -> Result<()> {
        let n = view.positions.len();
        if self.walkers.len() != n {
            self.walkers = (0..n).map(|i| Walker::new(self.params.seed, i)).collect();
        }
        actions.clear();
        for (i, w) in self.walkers.iter_mut().enumerate() {
            if w.left == 0 {
                w.heading = w.draw_heading();
                w.left = w.draw_hold(&self.params);
            }
            w.left -= 1;
            let free = |h: f64| {
                let step = view.speed * Vec2::new(h.cos(), h.sin());
                view.partition.step_fraction(i, step, &self.limits)
            };
            if free(w.heading) < 1.0 {
                let h = w.heading;
                let mut candidates =
                    vec![wrap_heading(PI - h), wrap_heading(-h), wrap_heading(h + PI)];
                let mut chosen = candidates.iter().copied().find(|&c| free(c) >= 1.0);
                for _ in 0..BOUNCE_DRAWS {
                    if chosen.is_some() {
                        break;
                    }
                    let c = w.draw_heading();
                    candidates.push(c);
                    if free(c) >= 1.0 {
                        chosen = Some(c);
                    }
                }
                w.heading = chosen.unwrap_or_else(|| {
                    let mut best = (free(h), h);
                    for &c in &candidates {
                        let f = free(c);
                        if f > best.0 {
                            best = (f, c);
                        }
                    }
                    best.1
                });
            }
            actions.push(Action::Heading(w.heading));
        }
        Ok(())
    }

    /// Each robot walks on its own: it is not held in its cell.
    fn keeps_cells(&self) -> bool {
        false
    }
}
