//! The motion law of eq. 10 for every planner: an [`Action`] becomes a step of length at
//! most `speed`, cut short where it would leave the robot's motion region
//! (`docs/algorithm.md` sections 8 and 13). A target is approached along the partition's
//! shortest path to it ([`Partition::waypoint`]): the straight line in the convex
//! partition, the first segment of the path around the walls in the geodesic one.

use std::f64::consts::PI;

use crate::error::{Error, Result};
use crate::geometry::Vec2;
use crate::objective::{wrap_heading, MAX_HEADING};
use crate::partition::{MotionLimits, Partition};
use crate::planner::Action;

/// One robot's move.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Move {
    /// The robot's new heading, radians in (-π, π].
    pub heading: f64,
    /// The full step, metres (before the cut).
    pub step: Vec2,
    /// Where the robot is sent: the point of a [`Action::Target`], else one full step ahead.
    pub target: Vec2,
    /// Whether the action was a target point.
    pub to_target: bool,
}

impl Move {
    /// The move of a robot at `p` with heading `previous` for `action`, at `speed`:
    /// a heading gives the full step `speed (cos δ, sin δ)`; a target the step toward it,
    /// shortened to `speed`, along which the robot then heads (it keeps `previous` when
    /// already there).
    pub fn new(action: Action, p: Vec2, previous: f64, speed: f64) -> Move {
        match action {
            Action::Heading(delta) => {
                let step = speed * Vec2::new(delta.cos(), delta.sin());
                Move {
                    heading: delta,
                    step,
                    target: p + step,
                    to_target: false,
                }
            }
            Action::Target(target) => {
                let mut step = target - p;
                let length = step.norm();
                if length > speed {
                    step *= speed / length;
                }
                let heading = if length > 1e-12 {
                    step.y.atan2(step.x)
                } else {
                    wrap_heading(previous)
                };
                Move {
                    heading,
                    step,
                    target,
                    to_target: true,
                }
            }
        }
    }
}

impl Move {
    /// [`Move::new`] for a robot that reaches its target along a path whose first vertex is
    /// `waypoint`: the step goes toward the waypoint (at most `speed`, and no farther than
    /// the waypoint), the move's target stays the action's. A heading action ignores the
    /// waypoint; a waypoint equal to the target gives [`Move::new`] exactly.
    pub fn via(action: Action, p: Vec2, previous: f64, speed: f64, waypoint: Vec2) -> Move {
        match action {
            Action::Target(target) if waypoint != target => Move {
                target,
                ..Move::new(Action::Target(waypoint), p, previous, speed)
            },
            _ => Move::new(action, p, previous, speed),
        }
    }
}

/// Checks `actions` against `n` robots: one each, finite; headings outside (-π, π] are
/// wrapped into it (in place; a heading inside is left as it is, bit for bit).
pub fn check_actions(actions: &mut [Action], n: usize) -> Result<()> {
    if actions.len() != n {
        return Err(Error::param(
            "actions",
            format!("has {} entries for {n} robots", actions.len()),
        ));
    }
    for (i, a) in actions.iter_mut().enumerate() {
        match a {
            Action::Heading(h) if !(h.is_finite() && h.abs() <= MAX_HEADING) => {
                return Err(Error::param(
                    "headings",
                    format!(
                        "heading of robot {i} is {h:e}: not finite or beyond +-{MAX_HEADING:e} rad"
                    ),
                ))
            }
            Action::Heading(h) => {
                if !(*h > -PI && *h <= PI) {
                    *h = wrap_heading(*h);
                }
            }
            Action::Target(t) if !(t.x.is_finite() && t.y.is_finite()) => {
                return Err(Error::param(
                    "targets",
                    format!("target of robot {i} is ({}, {}): not finite", t.x, t.y),
                ))
            }
            Action::Target(_) => {}
        }
    }
    Ok(())
}

/// The actions of `headings` (one per robot), of `targets` (one per robot), or of both
/// with `to_target` choosing per robot (true: its target).
pub fn actions_from(
    headings: Option<&[f64]>,
    targets: Option<&[Vec2]>,
    to_target: Option<&[bool]>,
) -> Result<Vec<Action>> {
    match (headings, targets, to_target) {
        (Some(h), None, None) => Ok(h.iter().map(|&d| Action::Heading(d)).collect()),
        (None, Some(t), None) => Ok(t.iter().map(|&q| Action::Target(q)).collect()),
        (Some(h), Some(t), Some(m)) => {
            if h.len() != t.len() || m.len() != t.len() {
                return Err(Error::param(
                    "to_target",
                    format!(
                        "headings, targets and to_target have {}, {} and {} entries: one each \
                         per robot",
                        h.len(),
                        t.len(),
                        m.len()
                    ),
                ));
            }
            Ok((0..m.len())
                .map(|i| match m[i] {
                    true => Action::Target(t[i]),
                    false => Action::Heading(h[i]),
                })
                .collect())
        }
        (Some(_), Some(_), None) => Err(Error::param(
            "to_target",
            "is needed with both headings and targets: which robots take their target",
        )),
        (_, None, Some(_)) | (None, _, Some(_)) => Err(Error::param(
            "to_target",
            "goes with both headings and targets",
        )),
        (None, None, None) => Err(Error::param(
            "headings",
            "give headings (n,), targets (n, 2), or both with to_target (n,)",
        )),
    }
}

/// The moves of robots at `positions` with `headings` for `actions`, at `speed`, each
/// target approached along the straight line.
pub fn moves(actions: &[Action], positions: &[Vec2], headings: &[f64], speed: f64) -> Vec<Move> {
    actions
        .iter()
        .zip(positions.iter().zip(headings))
        .map(|(&a, (&p, &h))| Move::new(a, p, h, speed))
        .collect()
}

/// The moves of the robots of `partition` (at its positions) with `headings` for
/// `actions`, at `speed`: a target is approached toward the first vertex of the
/// partition's path to it ([`Partition::waypoint`]; for the convex partition the target
/// itself, so the same moves as [`moves`]).
pub fn moves_in(
    actions: &[Action],
    partition: &dyn Partition,
    headings: &[f64],
    speed: f64,
) -> Vec<Move> {
    actions
        .iter()
        .zip(partition.positions().iter().zip(headings))
        .enumerate()
        .map(|(i, (&a, (&p, &h)))| match a {
            Action::Target(target) => Move::via(a, p, h, speed, partition.waypoint(i, target)),
            Action::Heading(_) => Move::new(a, p, h, speed),
        })
        .collect()
}

/// The positions after `moves`, each cut at its robot's motion region in `partition`
/// ([`Partition::step`]: for the convex partition `t * step`, `t` the cut).
pub fn next_positions(
    moves: &[Move],
    partition: &dyn Partition,
    limits: &MotionLimits,
) -> Vec<Vec2> {
    let positions = partition.positions();
    moves
        .iter()
        .enumerate()
        .map(|(i, m)| positions[i] + partition.step(i, m.step, limits))
        .collect()
}
