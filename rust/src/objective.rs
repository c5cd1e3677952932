//! The objective H_i (paper eq. 4-5), its derivative (eq. 7), and the heading search
//! (eq. 6 and 9): `docs/algorithm.md` §6-7.
//!
//! The search works on log-scaled sums, so that nothing underflows: with
//! `t_q = ln w_q - d_q²/(2 sigma²) - alpha_q²/(2 theta²)` and `m = max_q t_q`, each evaluation
//! forms `sum exp(t_q - m)`. That is H up to the positive factor `exp(m)`, so the sign of H'
//! and the maximiser are exact, for frontiers kilometres away and for small theta alike.

use std::f64::consts::{PI, TAU};

use crate::error::{Error, Result};
use crate::geometry::Vec2;
use crate::math::{atan2, exp_nonpositive, ROUND_SHIFT};

/// The smallest opening angle theta, radians: the heading search samples every theta/4,
/// so its cost grows as 1/theta.
pub const MIN_THETA: f64 = 1e-3;

/// The smallest distance width sigma, metres (below it `d²/(2 sigma²)` overflows for
/// every frontier).
pub const MIN_SIGMA: f64 = 1e-6;

/// How the heading is chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum HeadingMode {
    /// Track the local maximum of H reached by climbing from the previous heading (the
    /// paper's direct method).
    #[default]
    Local,
    /// The global maximum of H.
    Global,
}

impl HeadingMode {
    /// `"local"` or `"global"`.
    pub fn name(self) -> &'static str {
        match self {
            HeadingMode::Local => "local",
            HeadingMode::Global => "global",
        }
    }

    /// Parses `"local"` or `"global"`.
    pub fn from_name(name: &str) -> Result<Self> {
        match name {
            "local" => Ok(HeadingMode::Local),
            "global" => Ok(HeadingMode::Global),
            other => Err(Error::param(
                "heading_mode",
                format!("must be \"local\" or \"global\", got {other:?}"),
            )),
        }
    }
}

/// Wraps an angle into [-π, π): `x - 2π floor((x + π) / 2π)` (paper eq. 3).
#[inline]
pub fn wrap_angle(x: f64) -> f64 {
    x - TAU * floor((x + PI) / TAU)
}

/// `y.floor()`, bit for bit, without a call into libm (baseline x86-64 has no rounding
/// instruction): through the truncating integer conversion where that is exact.
#[inline(always)]
fn floor(y: f64) -> f64 {
    if y.is_nan() || y.abs() >= 4.0e15 {
        return y.floor(); // huge (already integral), infinite or NaN
    }
    let t = y as i64 as f64;
    if t > y {
        t - 1.0
    } else {
        t
    }
}

/// Wraps a heading into (-π, π].
#[inline]
pub fn wrap_heading(x: f64) -> f64 {
    let y = wrap_angle(x);
    if y <= -PI {
        PI
    } else {
        y
    }
}

/// Partial sums kept by the one-pass objective (see `RobotObjective::sums`).
const LANES: usize = 4;

/// `|delta|` up to which [`wrap_near`] is exact for every frontier direction in [-π, π].
const WRAP_NEAR_LIMIT: f64 = 1.0e9;

/// The largest `|heading|` taken as input, radians: beyond it a heading has lost its digits
/// after the point (1e9 rad keeps about 7) and wrapping it means nothing.
pub const MAX_HEADING: f64 = WRAP_NEAR_LIMIT;

/// Checks that `heading` (named `name`) is finite and within [`MAX_HEADING`].
pub fn check_heading(name: &str, heading: f64) -> Result<()> {
    if !heading.is_finite() {
        return Err(Error::param(name, format!("is {heading}: not finite")));
    }
    if heading.abs() > MAX_HEADING {
        return Err(Error::param(
            name,
            format!("is {heading:.3e} rad: headings must be within +-{MAX_HEADING:e} rad"),
        ));
    }
    Ok(())
}

/// [`wrap_angle`], bit for bit, for `|x| < 2^51` (so `|x| <= WRAP_NEAR_LIMIT + π` is
/// well inside), without branches: the floor is a round-to-nearest corrected by one.
#[inline(always)]
fn wrap_near(x: f64) -> f64 {
    let y = (x + PI) / TAU;
    let t = (y + ROUND_SHIFT) - ROUND_SHIFT;
    let floor = if t > y { t - 1.0 } else { t };
    x - TAU * floor
}

/// The number M of heading samples, `max(16, ceil(2π / (theta / 4)))`, at most
/// [`MAX_SAMPLES`] (reached for theta below about 4e-4 rad, which the controller rejects).
pub fn sample_count(theta: f64) -> usize {
    let m = (TAU / (theta / 4.0)).ceil();
    if m.is_finite() && m >= 16.0 {
        (m as usize).min(MAX_SAMPLES)
    } else if m.is_nan() || m < 16.0 {
        16
    } else {
        MAX_SAMPLES
    }
}

/// The most heading samples the search takes.
pub const MAX_SAMPLES: usize = 1 << 16;

/// The raw objective H(delta) of eq. 4-5 at each heading, for a robot at `position` and
/// frontier points with weights (phi times cell area). No scaling: far frontiers underflow
/// to 0 here, exactly as the formula says. Inputs are validated (finite values, one weight
/// per point, weights >= 0, theta and sigma positive).
pub fn objective(
    position: Vec2,
    headings: &[f64],
    points: &[Vec2],
    weights: &[f64],
    theta: f64,
    sigma: f64,
) -> Result<Vec<f64>> {
    check_objective_inputs(position, headings, points, weights, theta, sigma)?;
    Ok(raw_sums(
        position,
        headings,
        points,
        weights,
        theta,
        sigma,
        |_| 1.0,
    ))
}

/// The raw derivative dH/d delta of eq. 7 at each heading (same inputs as [`objective`]).
pub fn objective_derivative(
    position: Vec2,
    headings: &[f64],
    points: &[Vec2],
    weights: &[f64],
    theta: f64,
    sigma: f64,
) -> Result<Vec<f64>> {
    check_objective_inputs(position, headings, points, weights, theta, sigma)?;
    let inv_t2 = 1.0 / (theta * theta);
    Ok(raw_sums(
        position,
        headings,
        points,
        weights,
        theta,
        sigma,
        |a| a * inv_t2,
    ))
}

/// The heading search of the engine on given frontier points and weights: the local
/// maximum climbed to from `previous`, or the global maximum (same checks as [`objective`]).
pub fn best_heading(
    position: Vec2,
    points: &[Vec2],
    weights: &[f64],
    previous: f64,
    theta: f64,
    sigma: f64,
    mode: HeadingMode,
) -> Result<f64> {
    check_objective_inputs(position, &[previous], points, weights, theta, sigma)?;
    check_heading("previous", previous)?;
    if sigma < MIN_SIGMA {
        return Err(Error::param(
            "sigma",
            format!("must be at least {MIN_SIGMA} m for the heading search, got {sigma}"),
        ));
    }
    if theta < MIN_THETA {
        return Err(Error::param(
            "theta",
            format!("must be at least {MIN_THETA} rad for the heading search, got {theta}"),
        ));
    }
    let mut objective = RobotObjective::default();
    objective.reset(theta);
    for (q, &w) in points.iter().zip(weights) {
        objective.push(position, *q, w, sigma);
    }
    Ok(objective.best_heading(mode, previous))
}

fn check_objective_inputs(
    position: Vec2,
    headings: &[f64],
    points: &[Vec2],
    weights: &[f64],
    theta: f64,
    sigma: f64,
) -> Result<()> {
    let finite = |v: Vec2| v.x.is_finite() && v.y.is_finite();
    if !finite(position) {
        return Err(Error::param("position", "must be finite"));
    }
    if let Some(i) = headings.iter().position(|h| !h.is_finite()) {
        return Err(Error::param("headings", format!("entry {i} is not finite")));
    }
    if let Some(i) = points.iter().position(|&q| !finite(q)) {
        return Err(Error::param("points", format!("point {i} is not finite")));
    }
    if weights.len() != points.len() {
        return Err(Error::param(
            "weights",
            format!("has {} entries for {} points", weights.len(), points.len()),
        ));
    }
    if let Some(i) = weights.iter().position(|w| !(w.is_finite() && *w >= 0.0)) {
        return Err(Error::param(
            "weights",
            format!(
                "entry {i} is {}: weights must be finite and >= 0",
                weights[i]
            ),
        ));
    }
    for (name, value) in [("theta", theta), ("sigma", sigma)] {
        if !(value.is_finite() && value > 0.0) {
            return Err(Error::param(
                name,
                format!("must be positive and finite, got {value}"),
            ));
        }
    }
    Ok(())
}

fn raw_sums(
    position: Vec2,
    headings: &[f64],
    points: &[Vec2],
    weights: &[f64],
    theta: f64,
    sigma: f64,
    factor: impl Fn(f64) -> f64,
) -> Vec<f64> {
    let ka = 1.0 / (2.0 * theta * theta);
    let kd = 1.0 / (2.0 * sigma * sigma);
    headings
        .iter()
        .map(|&delta| {
            points
                .iter()
                .zip(weights)
                .map(|(q, &w)| {
                    let (dx, dy) = (q.x - position.x, q.y - position.y);
                    let alpha = wrap_angle(dy.atan2(dx) - delta);
                    w * (-(dx * dx + dy * dy) * kd).exp()
                        * (-alpha * alpha * ka).exp()
                        * factor(alpha)
                })
                // From +0.0 (`sum` starts at -0.0): no frontier gives H = 0, not -0.
                .fold(0.0, |acc, v| acc + v)
        })
        .collect()
}

/// Scaled sums at one heading: `s0 = sum e_q`, `s1 = sum e_q alpha_q`,
/// `s2 = sum e_q alpha_q²`, with `e_q = exp(t_q - m)`.
#[derive(Clone, Copy, Debug)]
struct Sums {
    m: f64,
    s0: f64,
    s1: f64,
    s2: f64,
}

/// H_i of one robot in log-scaled form, with buffers reused across robots and iterations.
#[derive(Clone, Debug, Default)]
pub struct RobotObjective {
    theta: f64,
    /// Direction of each frontier point from the robot, radians; entries from
    /// `offsets_from` on still hold the point's y offset (x offset in `dx`) until
    /// [`RobotObjective::directions`] turns them into angles, all at once.
    gamma: Vec<f64>,
    dx: Vec<f64>,
    offsets_from: usize,
    /// Evaluations of the sums since the last reset.
    evaluations: usize,
    /// `ln w_q - d_q² / (2 sigma²)`.
    log_c: Vec<f64>,
    /// `max_q log_c_q`: an upper bound of every `t_q`, the scale of the one-pass sums.
    log_c_max: f64,
    alpha: Vec<f64>,
    t: Vec<f64>,
}

impl RobotObjective {
    /// Empties the objective and sets the opening angle theta (radians).
    pub fn reset(&mut self, theta: f64) {
        self.theta = theta;
        self.gamma.clear();
        self.dx.clear();
        self.offsets_from = 0;
        self.evaluations = 0;
        self.log_c.clear();
        self.log_c_max = f64::NEG_INFINITY;
    }

    /// Adds frontier point `q` of weight `w` (phi times cell area) seen from `p`, with the
    /// distance width `sigma`. Points of weight 0 add nothing and are left out.
    #[inline]
    pub fn push(&mut self, p: Vec2, q: Vec2, w: f64, sigma: f64) {
        if w > 0.0 {
            self.push_log(p, q, w.ln(), sigma);
        }
    }

    /// [`RobotObjective::push`] with the weight given as `ln w` (minus infinity: left out).
    #[inline]
    pub fn push_log(&mut self, p: Vec2, q: Vec2, log_w: f64, sigma: f64) {
        if log_w > f64::NEG_INFINITY {
            let (dx, dy) = (q.x - p.x, q.y - p.y);
            let log_c = log_w - (dx * dx + dy * dy) / (2.0 * sigma * sigma);
            self.gamma.push(dy);
            self.dx.push(dx);
            self.log_c.push(log_c);
            self.log_c_max = self.log_c_max.max(log_c);
        }
    }

    /// An empty objective with room for `points` points (reset keeps the room).
    pub fn with_capacity(points: usize) -> Self {
        RobotObjective {
            gamma: Vec::with_capacity(points),
            dx: Vec::with_capacity(points),
            log_c: Vec::with_capacity(points),
            ..RobotObjective::default()
        }
    }

    /// How many times H (with H' and H'') was evaluated since the last reset: the cost of
    /// the heading search, in passes over the points.
    pub fn evaluations(&self) -> usize {
        self.evaluations
    }

    /// Whether no point of positive weight was added.
    pub fn is_empty(&self) -> bool {
        self.gamma.is_empty()
    }

    /// Number of points of positive weight.
    pub fn len(&self) -> usize {
        self.gamma.len()
    }

    /// Turns the offsets pushed since the last call into directions, in one vectorisable
    /// pass ([`atan2`] within 2 ulp of libm's).
    fn directions(&mut self) {
        let start = self.offsets_from;
        for (g, &dx) in self.gamma[start..].iter_mut().zip(&self.dx[start..]) {
            *g = atan2(*g, dx);
        }
        self.offsets_from = self.gamma.len();
    }

    /// The scaled sums at `delta`. One pass, scaled by `max_q log_c_q` (no term exceeds 1);
    /// when that scale underflows every term (no frontier within a few theta of `delta`,
    /// far apart in distance), a second pass scales by the exact `max_q t_q` instead.
    ///
    /// The pass is the hot loop of the controller. It keeps [`LANES`] partial sums and uses
    /// the branch-free [`exp_nonpositive`] and [`wrap_near`], so that it compiles to SIMD
    /// code; the lanes make the order of the additions fixed, whatever the vector width.
    fn sums(&mut self, delta: f64) -> Sums {
        self.evaluations += 1;
        self.directions();
        if delta.abs() > WRAP_NEAR_LIMIT {
            return self.exact_sums(delta);
        }
        let ka = 1.0 / (2.0 * self.theta * self.theta);
        let m = self.log_c_max;
        let term = |g: f64, c: f64| {
            let a = wrap_near(g - delta);
            let e = exp_nonpositive((c - m) - a * a * ka);
            (e, e * a, e * a * a)
        };
        let mut lanes = [[0.0; LANES]; 3];
        let gamma = self.gamma.chunks_exact(LANES);
        let log_c = self.log_c.chunks_exact(LANES);
        let (gamma_tail, log_c_tail) = (gamma.remainder(), log_c.remainder());
        for (g, c) in gamma.zip(log_c) {
            for l in 0..LANES {
                let (e0, e1, e2) = term(g[l], c[l]);
                lanes[0][l] += e0;
                lanes[1][l] += e1;
                lanes[2][l] += e2;
            }
        }
        for (l, (&g, &c)) in gamma_tail.iter().zip(log_c_tail).enumerate() {
            let (e0, e1, e2) = term(g, c);
            lanes[0][l] += e0;
            lanes[1][l] += e1;
            lanes[2][l] += e2;
        }
        let total = |s: &[f64; LANES]| (s[0] + s[1]) + (s[2] + s[3]);
        let (s0, s1, s2) = (total(&lanes[0]), total(&lanes[1]), total(&lanes[2]));
        if s0 >= 1e-250 {
            return Sums { m, s0, s1, s2 };
        }
        self.exact_sums(delta)
    }

    /// The sums scaled by the exact maximum `m = max_q t_q` (two passes).
    fn exact_sums(&mut self, delta: f64) -> Sums {
        self.directions();
        let ka = 1.0 / (2.0 * self.theta * self.theta);
        let n = self.gamma.len();
        self.alpha.resize(n, 0.0);
        self.t.resize(n, 0.0);
        let mut m = f64::NEG_INFINITY;
        for q in 0..n {
            let a = wrap_angle(self.gamma[q] - delta);
            let t = self.log_c[q] - a * a * ka;
            self.alpha[q] = a;
            self.t[q] = t;
            m = m.max(t);
        }
        let (mut s0, mut s1, mut s2) = (0.0, 0.0, 0.0);
        for q in 0..n {
            let e = (self.t[q] - m).exp();
            let a = self.alpha[q];
            s0 += e;
            s1 += e * a;
            s2 += e * a * a;
        }
        Sums { m, s0, s1, s2 }
    }

    /// `ln H(delta)` (without the constant of the scaling, exact otherwise).
    pub fn log_value(&mut self, delta: f64) -> f64 {
        let s = self.sums(delta);
        s.m + s.s0.ln()
    }

    /// `H'(delta)` scaled by the positive factor `exp(-m(delta))`: its sign is exact.
    pub fn scaled_derivative(&mut self, delta: f64) -> f64 {
        self.sums(delta).s1 / (self.theta * self.theta)
    }

    /// The heading that maximises H: in `Local` mode the local maximum climbed to from
    /// `previous`, in `Global` mode the global maximum (ties: closest to `previous`).
    /// Returns `previous` (wrapped) when H has no maximum to climb to (empty or flat).
    pub fn best_heading(&mut self, mode: HeadingMode, previous: f64) -> f64 {
        if self.is_empty() {
            return wrap_heading(previous);
        }
        self.drop_negligible();
        match mode {
            HeadingMode::Local => self.local_maximum(previous),
            HeadingMode::Global => self.global_maximum(previous),
        }
    }

    /// Leaves out the points too far away to matter: at every heading the nearest-weighted
    /// point contributes at least `exp(log_c_max - π²/(2 theta²))`, so a point with
    /// `log_c < log_c_max - π²/(2 theta²) - 50` changes H by less than `e^-50` (2e-22) of it,
    /// far below rounding. On large maps this keeps the search local to the robot.
    fn drop_negligible(&mut self) {
        self.directions();
        let cutoff = self.log_c_max - PI * PI / (2.0 * self.theta * self.theta) - 50.0;
        if !self.log_c.iter().any(|&c| c < cutoff) {
            return;
        }
        let mut kept = 0;
        for k in 0..self.log_c.len() {
            if self.log_c[k] >= cutoff {
                self.log_c[kept] = self.log_c[k];
                self.gamma[kept] = self.gamma[k];
                kept += 1;
            }
        }
        self.log_c.truncate(kept);
        self.gamma.truncate(kept);
        self.dx.truncate(kept);
        self.offsets_from = kept;
    }

    fn local_maximum(&mut self, d0: f64) -> f64 {
        let m = sample_count(self.theta);
        let h = TAU / m as f64;
        let at_d0 = self.sums(d0);
        // Walk from d0 in the direction H' points to the first sign change of H'.
        let up = at_d0.s1 >= 0.0;
        let (mut near, mut at_near) = (d0, at_d0);
        for k in 1..=m {
            let x = if up {
                d0 + k as f64 * h
            } else {
                d0 - k as f64 * h
            };
            let at_x = self.sums(x);
            let changed = if up { at_x.s1 <= 0.0 } else { at_x.s1 > 0.0 };
            if changed {
                let (lo, hi) = if up { (near, x) } else { (x, near) };
                let start = self.newton_start(lo, hi, [(near, at_near), (x, at_x)]);
                return self.refine(lo, hi, start);
            }
            (near, at_near) = (x, at_x);
        }
        wrap_heading(d0)
    }

    fn global_maximum(&mut self, d0: f64) -> f64 {
        let m = sample_count(self.theta);
        let h = TAU / m as f64;
        let g: Vec<f64> = (0..m)
            .map(|j| self.scaled_derivative(-PI + j as f64 * h))
            .collect();
        // (log H, heading) of every refined local maximum, in order of j.
        let mut candidates: Vec<(f64, f64)> = Vec::new();
        for j in 0..m {
            if g[j] > 0.0 && g[(j + 1) % m] <= 0.0 {
                let lo = -PI + j as f64 * h;
                let x = self.refine(lo, lo + h, 0.5 * (2.0 * lo + h));
                candidates.push((self.log_value(x), x));
            }
        }
        let top = candidates
            .iter()
            .map(|c| c.0)
            .fold(f64::NEG_INFINITY, f64::max);
        // Ties (within 1e-9 in log H): closest to the previous heading, then smallest j.
        let mut best: Option<(f64, f64)> = None;
        for &(value, x) in &candidates {
            if value >= top - 1e-9 {
                let distance = wrap_angle(x - d0).abs();
                if best.is_none_or(|(bd, _)| distance < bd) {
                    best = Some((distance, x));
                }
            }
        }
        best.map_or(wrap_heading(d0), |(_, x)| x)
    }

    /// Where to start refining `[lo, hi]`: the Newton point from the bracket end nearer
    /// to the previous heading (the maximum moves little between iterations), else from the
    /// other end, else the midpoint.
    fn newton_start(&self, lo: f64, hi: f64, ends: [(f64, Sums); 2]) -> f64 {
        for (x, s) in ends {
            if let Some(xn) = self.newton_point(x, &s) {
                if lo < xn && xn < hi {
                    return xn;
                }
            }
        }
        0.5 * (lo + hi)
    }

    /// `x - H'(x) / H''(x)` where `H''(x) < 0` (the scale of the sums cancels).
    #[inline]
    fn newton_point(&self, x: f64, s: &Sums) -> Option<f64> {
        let t2 = self.theta * self.theta;
        let h2 = s.s2 - s.s0 * t2; // H'' times theta⁴ exp(-m)
        (h2 < 0.0).then(|| x - s.s1 * t2 / h2)
    }

    /// Safeguarded Newton on H' inside `[lo, hi]`, where `H'(lo) > 0 >= H'(hi)`, from `x`:
    /// a Newton step that stays strictly inside the bracket is taken, else the bracket is
    /// bisected. Stops when the bracket is 1e-12 wide, or when the Newton step is below
    /// 1e-9 and stays in the bracket, ends included (quadratic convergence then leaves an
    /// error far below 1e-12).
    fn refine(&mut self, mut lo: f64, mut hi: f64, mut x: f64) -> f64 {
        for _ in 0..100 {
            let s = self.sums(x);
            if s.s1 > 0.0 {
                lo = x;
            } else {
                hi = x;
            }
            if hi - lo <= 1e-12 {
                break;
            }
            match self.newton_point(x, &s) {
                // Converged. The point may be a bracket end: a step that rounds to 0 (or
                // H' exactly 0) lands on x, which has just become lo or hi.
                Some(xn) if lo <= xn && xn <= hi && (xn - x).abs() <= 1e-9 => {
                    return wrap_heading(xn);
                }
                Some(xn) if lo < xn && xn < hi => x = xn,
                _ => x = 0.5 * (lo + hi),
            }
        }
        wrap_heading(0.5 * (lo + hi))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ring(centre: Vec2, radius: f64, n: usize) -> Vec<Vec2> {
        (0..n)
            .map(|k| {
                let a = TAU * k as f64 / n as f64;
                centre + radius * Vec2::new(a.cos(), a.sin())
            })
            .collect()
    }

    #[test]
    fn wrap_near_is_wrap_angle_bit_for_bit() {
        let mut rng = crate::random::SplitMix64::new(11);
        let edges = [PI, -PI, TAU, -TAU, 3.0 * PI, -3.0 * PI];
        let nudged = edges
            .iter()
            .flat_map(|&e| {
                [
                    e,
                    f64::from_bits(e.to_bits() + 1),
                    f64::from_bits(e.to_bits() - 1),
                ]
            })
            .chain([0.0, -0.0, 1e-300, -1e-300]);
        let random = (0..100_000).map(|_| (rng.next_f64() - 0.5) * 40.0);
        let large = (0..1000).map(|k| (k as f64 - 500.0) * 2.0e6 + 0.25);
        for x in nudged.chain(random).chain(large) {
            assert_eq!(wrap_near(x).to_bits(), wrap_angle(x).to_bits(), "x = {x:e}");
        }
    }

    #[test]
    fn wrap_angle_maps_into_half_open_interval() {
        assert_eq!(wrap_angle(PI), -PI);
        assert!((wrap_angle(3.0 * PI + 0.5) - (-PI + 0.5)).abs() < 1e-12);
        assert_eq!(wrap_heading(-PI), PI);
        assert!((wrap_heading(-0.25) + 0.25).abs() < 1e-15);
    }

    #[test]
    fn refinement_that_lands_on_a_bracket_end_stops_there() {
        // One point in direction 1: H' is exactly 0 at 1, so x = 1 becomes hi and its Newton
        // step is 0. That is convergence, not a reason to bisect down to 1e-12.
        let mut objective = RobotObjective::default();
        objective.reset(0.5);
        objective.push(Vec2::zeros(), Vec2::new(1f64.cos(), 1f64.sin()), 1.0, 2.0);
        let gamma = 1f64.sin().atan2(1f64.cos());
        let x = objective.refine(gamma - 0.1, gamma + 0.1, gamma);
        assert_eq!(x, gamma);
        assert_eq!(objective.evaluations(), 1);
        // From inside the bracket Newton converges in a few rounds.
        objective.reset(0.5);
        objective.push(Vec2::zeros(), Vec2::new(1f64.cos(), 1f64.sin()), 1.0, 2.0);
        let x = objective.refine(gamma - 0.1, gamma + 0.02, gamma - 0.05);
        assert!((x - gamma).abs() < 1e-12, "{x}");
        assert!(objective.evaluations() <= 5, "{}", objective.evaluations());
    }

    #[test]
    fn derivative_matches_finite_differences() {
        let p = Vec2::new(1.0, 2.0);
        let points = ring(Vec2::new(1.3, 2.2), 1.7, 23);
        let weights: Vec<f64> = (0..23)
            .map(|k| 0.5 + (k as f64 * 0.7).sin().abs())
            .collect();
        let hs: Vec<f64> = (0..40).map(|k| -3.1 + k as f64 * 0.155).collect();
        let d = objective_derivative(p, &hs, &points, &weights, 0.5, 2.0).unwrap();
        let e = 1e-6;
        for (k, &x) in hs.iter().enumerate() {
            let f = objective(p, &[x + e, x - e], &points, &weights, 0.5, 2.0).unwrap();
            let fd = (f[0] - f[1]) / (2.0 * e);
            assert!(
                (fd - d[k]).abs() < 1e-6 * (1.0 + d[k].abs()),
                "{x}: {fd} vs {}",
                d[k]
            );
        }
    }

    #[test]
    fn objective_rejects_bad_inputs_by_name() {
        let p = Vec2::zeros();
        let q = [Vec2::new(1.0, 0.0)];
        let name = |r: Result<Vec<f64>>| match r {
            Err(Error::InvalidParameter { name, .. }) => name,
            other => panic!("{other:?}"),
        };
        assert_eq!(
            name(objective(p, &[0.0], &q, &[1.0, 2.0], 0.5, 2.0)),
            "weights"
        );
        assert_eq!(
            name(objective(p, &[f64::NAN], &q, &[1.0], 0.5, 2.0)),
            "headings"
        );
        assert_eq!(name(objective(p, &[0.0], &q, &[-1.0], 0.5, 2.0)), "weights");
        assert_eq!(name(objective(p, &[0.0], &q, &[1.0], 0.0, 2.0)), "theta");
        assert_eq!(
            name(objective(p, &[0.0], &q, &[1.0], 0.5, f64::INFINITY)),
            "sigma"
        );
        let nan = Vec2::new(f64::NAN, 0.0);
        assert_eq!(
            name(objective(nan, &[0.0], &q, &[1.0], 0.5, 2.0)),
            "position"
        );
        assert_eq!(
            name(objective(p, &[0.0], &[nan], &[1.0], 0.5, 2.0)),
            "points"
        );
    }

    #[test]
    fn far_points_that_cannot_matter_leave_the_heading_unchanged() {
        let p = Vec2::new(0.0, 0.0);
        let near = ring(Vec2::new(0.5, -0.3), 2.5, 17);
        let far = ring(Vec2::new(40.0, 30.0), 3.0, 50); // 50 m away: weight e^-300
        let (mut a, mut b) = (RobotObjective::default(), RobotObjective::default());
        a.reset(0.5);
        b.reset(0.5);
        for (k, q) in near.iter().enumerate() {
            let w = 1.0 + 0.1 * k as f64;
            a.push(p, *q, w, 2.0);
            b.push(p, *q, w, 2.0);
        }
        for q in &far {
            b.push(p, *q, 1.0, 2.0);
        }
        assert_eq!(b.len(), 67);
        for mode in [HeadingMode::Local, HeadingMode::Global] {
            let (ha, hb) = (a.best_heading(mode, 0.3), b.best_heading(mode, 0.3));
            assert!((ha - hb).abs() < 1e-15, "{mode:?}: {ha} {hb}");
        }
        assert_eq!(b.len(), 17);
    }

    #[test]
    fn single_frontier_point_gives_its_direction() {
        let mut obj = RobotObjective::default();
        obj.reset(0.5);
        let p = Vec2::new(0.0, 0.0);
        obj.push(p, Vec2::new(-3.0, 4.0), 1.0, 2.0);
        let expected = 4.0f64.atan2(-3.0);
        for mode in [HeadingMode::Local, HeadingMode::Global] {
            let h = obj.best_heading(mode, 0.0);
            assert!((h - expected).abs() < 1e-9, "{mode:?}: {h}");
        }
    }

    #[test]
    fn far_frontier_still_gives_a_heading() {
        // 5 km away: exp(-d²/(2 sigma²)) underflows to 0 in the raw formula.
        let mut obj = RobotObjective::default();
        obj.reset(0.5);
        let p = Vec2::new(0.0, 0.0);
        obj.push(p, Vec2::new(3000.0, -4000.0), 1.0, 2.0);
        obj.push(p, Vec2::new(3000.0, -4000.4), 1.0, 2.0);
        assert_eq!(
            objective(p, &[0.0], &[Vec2::new(3000.0, -4000.0)], &[1.0], 0.5, 2.0).unwrap()[0],
            0.0
        );
        let h = obj.best_heading(HeadingMode::Local, 2.0);
        assert!((h - (-4000.0f64).atan2(3000.0)).abs() < 1e-4, "{h}");
    }

    #[test]
    fn small_theta_local_search_finds_the_direction() {
        let mut obj = RobotObjective::default();
        obj.reset(0.01);
        let p = Vec2::new(0.0, 0.0);
        obj.push(p, Vec2::new(0.0, -2.0), 1.0, 2.0);
        let h = obj.best_heading(HeadingMode::Local, 0.0);
        assert!((h + PI / 2.0).abs() < 1e-9, "{h}");
    }

    #[test]
    fn local_mode_climbs_to_the_nearer_of_two_maxima() {
        let mut obj = RobotObjective::default();
        obj.reset(0.5);
        let p = Vec2::new(0.0, 0.0);
        obj.push(p, Vec2::new(1.0, 1.0), 1.0, 2.0); // pi/4
        obj.push(p, Vec2::new(-1.0, -1.0), 1.0, 2.0); // -3pi/4
                                                      // Each point sits exactly behind the other's maximum, where its angular term has a
                                                      // cusp (alpha jumps from pi to -pi): that moves the maxima by ~1e-8, no more.
        let a = obj.best_heading(HeadingMode::Local, 0.5);
        let b = obj.best_heading(HeadingMode::Local, -2.0);
        assert!((a - PI / 4.0).abs() < 1e-7, "{a}");
        assert!((b + 3.0 * PI / 4.0).abs() < 1e-7, "{b}");
        // Global: equal maxima, the one closer to the previous heading wins.
        let g = obj.best_heading(HeadingMode::Global, -2.0);
        assert!((g + 3.0 * PI / 4.0).abs() < 1e-7, "{g}");
        let g = obj.best_heading(HeadingMode::Global, 1.0);
        assert!((g - PI / 4.0).abs() < 1e-7, "{g}");
    }
}
