//! Sensing: which cells a robot sees from where it stands, and what it learns of them.
//!
//! A [`Sensor`] reads the ground truth ([`Truth`]) and writes the robots' shared belief: an
//! unknown cell it sees takes its true state, free or obstacle. The paper's sensor is ideal
//! and omni-directional ([`DiscSensor`]); line-of-sight sensors implement the same trait and
//! slot into the world unchanged.

use crate::geometry::Vec2;
use crate::grid::{state, GridMap, GridSpec};

/// What is really there, against which the belief is revealed.
#[derive(Clone, Debug)]
pub enum Truth {
    /// Every cell that is not an obstacle in the belief at the start is free: the known
    /// border of a region with no obstacle inside (the paper's case). Costs no memory.
    KnownBorder,
    /// A map of its own: `FREE` and `OBSTACLE` states, the belief's shape.
    Map(GridMap),
}

impl Truth {
    /// The true state (`FREE` or `OBSTACLE`) of a cell that is unknown in the belief.
    #[inline]
    pub fn state_of_unknown(&self, cell: usize) -> u8 {
        match self {
            Truth::KnownBorder => state::FREE,
            Truth::Map(map) => map.state(cell),
        }
    }
}

/// The cells a sensing step changed in the belief, appended robot after robot.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Seen {
    /// Cells that turned `FREE`.
    pub free: Vec<u32>,
    /// Cells that turned `OBSTACLE`.
    pub obstacle: Vec<u32>,
}

impl Seen {
    /// Forgets the cells (keeps the buffers).
    pub fn clear(&mut self) {
        self.free.clear();
        self.obstacle.clear();
    }

    /// Cells changed in all.
    pub fn len(&self) -> usize {
        self.free.len() + self.obstacle.len()
    }

    /// Whether no cell changed.
    pub fn is_empty(&self) -> bool {
        self.free.is_empty() && self.obstacle.is_empty()
    }

    /// A sensor sees cell `cell` of the belief `states`: an `UNKNOWN` or `FRONTIER` cell
    /// becomes `FREE` when it is free in `truth`, else `OBSTACLE`, and is recorded; a known
    /// cell is left alone. Every sensor writes the belief through this, so the world's
    /// frontier and counts stay right whatever the sensor.
    #[inline]
    pub fn see(&mut self, truth: &Truth, states: &mut [u8], cell: usize) {
        let s = &mut states[cell];
        if *s == state::UNKNOWN || *s == state::FRONTIER {
            if truth.state_of_unknown(cell) == state::FREE {
                *s = state::FREE;
                self.free.push(cell as u32);
            } else {
                *s = state::OBSTACLE;
                self.obstacle.push(cell as u32);
            }
        }
    }
}

/// A sensor model.
pub trait Sensor: Send + Sync {
    /// Reveals what is seen from `position`: every cell it sees that is `UNKNOWN` or
    /// `FRONTIER` in `belief` takes its state in `truth` and is appended to `seen.free` or
    /// `seen.obstacle`. Known cells never change.
    fn sense(&self, truth: &Truth, belief: &mut GridMap, position: Vec2, seen: &mut Seen);

    /// Appends to `cells` every cell of `spec` that the sensor sees from `position` whatever
    /// the belief holds (the known cells too: what [`Sensor::sense`] would reveal on an
    /// empty belief), in increasing index order, and returns true; the overlap metric
    /// (`docs/compare.md`) is built on it. A sensor that cannot tell returns false (the
    /// default), and a run with it has no overlap figure.
    fn footprint(
        &self,
        truth: &Truth,
        spec: &GridSpec,
        position: Vec2,
        cells: &mut Vec<u32>,
    ) -> bool {
        let _ = (truth, spec, position, cells);
        false
    }
}

/// The cells the disc of `radius` at `position` covers by `rule` (the disc of
/// [`DiscSensor`], with its tolerance), row by row, each passed to `visit`.
fn for_disc_cells(
    spec: &GridSpec,
    position: Vec2,
    radius: f64,
    rule: SensingRule,
    mut visit: impl FnMut(usize, usize),
) {
    let r2 = radius * radius * (1.0 + EPS_SENSE);
    let half = 0.5 * spec.resolution;
    let reach = Vec2::repeat(rule.reach(radius, half)) * (1.0 + 1e-9);
    let Some(((x0, x1), (y0, y1))) = spec.cell_range(position - reach, position + reach) else {
        return;
    };
    for iy in y0..=y1 {
        let dy = rule.axis(spec.centre_of(0, iy).y - position.y, half);
        let dy2 = dy * dy;
        for ix in x0..=x1 {
            let dx = rule.axis(spec.centre_of(ix, 0).x - position.x, half);
            if dx * dx + dy2 <= r2 {
                visit(ix, iy);
            }
        }
    }
}

/// Which cells of the grid a disc of radius r covers (the scenario key `sensing_rule`; the
/// paper leaves it open, `docs/reproduction.md` measures it).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum SensingRule {
    /// The cell's centre lies within r (`docs/algorithm.md` §3; the default).
    #[default]
    Centre,
    /// The whole cell lies within r: its four corners do (the authors' later tool).
    CellInside,
    /// Some part of the cell lies within r: its square touches the disc.
    CellTouches,
}

impl SensingRule {
    /// Every rule, the default first.
    pub const ALL: [SensingRule; 3] = [
        SensingRule::Centre,
        SensingRule::CellInside,
        SensingRule::CellTouches,
    ];

    /// `"centre"`, `"cell_inside"` or `"cell_touches"`.
    pub fn name(self) -> &'static str {
        match self {
            SensingRule::Centre => "centre",
            SensingRule::CellInside => "cell_inside",
            SensingRule::CellTouches => "cell_touches",
        }
    }

    /// The rule named `name` (an error naming `sensing_rule` otherwise).
    pub fn from_name(name: &str) -> crate::error::Result<SensingRule> {
        SensingRule::ALL
            .into_iter()
            .find(|r| r.name() == name)
            .ok_or_else(|| {
                crate::error::Error::param(
                    "sensing_rule",
                    format!(
                        "must be one of \"centre\", \"cell_inside\", \"cell_touches\", got {name:?}"
                    ),
                )
            })
    }

    /// The offset along one axis that the rule compares with r, for a cell whose centre lies
    /// `d` from the robot along that axis (`half`: half a cell): the centre's own offset, its
    /// farthest edge's, or its nearest edge's (0 inside the cell). Per axis, so the squared
    /// distance stays a sum of a column's and a row's term.
    #[inline]
    pub fn axis(self, d: f64, half: f64) -> f64 {
        match self {
            SensingRule::Centre => d,
            SensingRule::CellInside => d.abs() + half,
            SensingRule::CellTouches => (d.abs() - half).max(0.0),
        }
    }

    /// How far (per axis) a cell centre can lie and still be covered.
    #[inline]
    fn reach(self, r: f64, half: f64) -> f64 {
        match self {
            SensingRule::CellTouches => r + half,
            _ => r,
        }
    }
}

/// Ideal omni-directional sensing: every cell whose centre lies within `radius` metres
/// (`docs/algorithm.md` §3, with a relative tolerance of 1e-9 on the squared distance), or
/// by another [`SensingRule`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiscSensor {
    /// Vision radius r, metres.
    pub radius: f64,
    /// Which cells the disc covers.
    pub rule: SensingRule,
}

impl DiscSensor {
    /// The disc of `radius` metres with the centre rule.
    pub fn new(radius: f64) -> DiscSensor {
        DiscSensor {
            radius,
            rule: SensingRule::Centre,
        }
    }
}

/// Relative tolerance on `r²`, so a cell centre at exactly distance r is seen.
pub const EPS_SENSE: f64 = 1e-9;

impl DiscSensor {
    /// Senses on a grid whose truth is its known border ([`Truth::KnownBorder`]): every
    /// unknown cell seen turns `FREE` and is appended to `revealed`.
    pub fn reveal(&self, grid: &mut GridMap, position: Vec2, revealed: &mut Vec<u32>) {
        let mut seen = Seen {
            free: std::mem::take(revealed),
            obstacle: Vec::new(),
        };
        self.sense(&Truth::KnownBorder, grid, position, &mut seen);
        *revealed = seen.free;
    }
}

impl Sensor for DiscSensor {
    fn footprint(
        &self,
        _truth: &Truth,
        spec: &GridSpec,
        position: Vec2,
        cells: &mut Vec<u32>,
    ) -> bool {
        for_disc_cells(spec, position, self.radius, self.rule, |ix, iy| {
            cells.push((iy * spec.nx + ix) as u32);
        });
        true
    }

    fn sense(&self, truth: &Truth, grid: &mut GridMap, position: Vec2, seen: &mut Seen) {
        let (r, rule) = (self.radius, self.rule);
        let r2 = r * r * (1.0 + EPS_SENSE);
        let spec = *grid.spec();
        let half = 0.5 * spec.resolution;
        let reach = Vec2::repeat(rule.reach(r, half)) * (1.0 + 1e-9);
        let Some(((x0, x1), (y0, y1))) = spec.cell_range(position - reach, position + reach) else {
            return;
        };
        // Squared offsets per column and per row (the same products as per cell, so the
        // same bits), then one add and compare per cell.
        let dx2: Vec<f64> = (x0..=x1)
            .map(|ix| {
                let dx = rule.axis(spec.centre_of(ix, 0).x - position.x, half);
                dx * dx
            })
            .collect();
        let states = grid.states_mut();
        for iy in y0..=y1 {
            let dy = rule.axis(spec.centre_of(0, iy).y - position.y, half);
            let dy2 = dy * dy;
            let row = iy * spec.nx;
            let cells = &mut states[row + x0..=row + x1];
            match truth {
                // Everything unknown is free: the loop of the paper's case, one compare less.
                Truth::KnownBorder => {
                    for (k, (s, &dx2)) in cells.iter_mut().zip(&dx2).enumerate() {
                        if dx2 + dy2 <= r2 && (*s == state::UNKNOWN || *s == state::FRONTIER) {
                            *s = state::FREE;
                            seen.free.push((row + x0 + k) as u32);
                        }
                    }
                }
                Truth::Map(_) => {
                    for (k, &dx2) in dx2.iter().enumerate() {
                        if dx2 + dy2 <= r2 {
                            seen.see(truth, states, row + x0 + k);
                        }
                    }
                }
            }
        }
    }
}

/// Line of sight on the grid: a cell within `radius` metres (the disc of [`DiscSensor`], the
/// same tolerance [`EPS_SENSE`]) is seen when the straight segment from the robot's position
/// to the cell's centre crosses no obstacle cell of the truth ([`segment_clear`]: an exact
/// grid traversal, not sampled rays). An obstacle cell is seen (and marked `OBSTACLE`) when
/// the segment to its centre crosses no other obstacle cell.
///
/// With [`Truth::KnownBorder`] the truth has no obstacle inside the region, which is convex:
/// a segment between two of its points never leaves it, so nothing occludes and the sensor
/// sees exactly what [`DiscSensor`] sees (the border's obstacle cells are outside the
/// region, not walls).
///
/// Cost per call: one traversal of at most `radius / resolution + 2` cells for each cell of
/// the disc that is still unknown in the belief (known cells are skipped without one), and
/// a traversal stops at the first obstacle it meets.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LosSensor {
    /// Vision radius r, metres.
    pub radius: f64,
    /// Which cells of the disc are in reach (then each needs a clear line to its centre).
    pub rule: SensingRule,
}

impl LosSensor {
    /// Line of sight within `radius` metres, with the centre rule.
    pub fn new(radius: f64) -> LosSensor {
        LosSensor {
            radius,
            rule: SensingRule::Centre,
        }
    }

    fn disc(&self) -> DiscSensor {
        DiscSensor {
            radius: self.radius,
            rule: self.rule,
        }
    }
}

impl Sensor for LosSensor {
    fn footprint(
        &self,
        truth: &Truth,
        spec: &GridSpec,
        position: Vec2,
        cells: &mut Vec<u32>,
    ) -> bool {
        let map = match truth {
            Truth::KnownBorder => return self.disc().footprint(truth, spec, position, cells),
            Truth::Map(map) if map.spec() == spec => map,
            Truth::Map(_) => return true, // nothing to see on another grid (as in `sense`)
        };
        let from = grid_units(spec, position);
        let truth_states = map.states();
        let (nx, ny) = (spec.nx as i64, spec.ny as i64);
        let blocked = |ix: i64, iy: i64| {
            ix < 0
                || iy < 0
                || ix >= nx
                || iy >= ny
                || truth_states[(iy * nx + ix) as usize] == state::OBSTACLE
        };
        for_disc_cells(spec, position, self.radius, self.rule, |ix, iy| {
            let to = Vec2::new(ix as f64 + 0.5, iy as f64 + 0.5);
            if segment_clear(from, to, false, &blocked) {
                cells.push((iy * spec.nx + ix) as u32);
            }
        });
        true
    }

    fn sense(&self, truth: &Truth, grid: &mut GridMap, position: Vec2, seen: &mut Seen) {
        let map = match truth {
            Truth::KnownBorder => return self.disc().sense(truth, grid, position, seen),
            Truth::Map(map) => map,
        };
        let (r, rule) = (self.radius, self.rule);
        let r2 = r * r * (1.0 + EPS_SENSE);
        let spec = *grid.spec();
        if map.spec() != &spec {
            return; // World::new refuses such a truth; nothing to see on another grid.
        }
        let half = 0.5 * spec.resolution;
        let reach = Vec2::repeat(rule.reach(r, half)) * (1.0 + 1e-9);
        let Some(((x0, x1), (y0, y1))) = spec.cell_range(position - reach, position + reach) else {
            return;
        };
        let from = grid_units(&spec, position);
        let truth_states = map.states();
        let (nx, ny) = (spec.nx as i64, spec.ny as i64);
        let blocked = |ix: i64, iy: i64| {
            ix < 0
                || iy < 0
                || ix >= nx
                || iy >= ny
                || truth_states[(iy * nx + ix) as usize] == state::OBSTACLE
        };
        let states = grid.states_mut();
        for iy in y0..=y1 {
            let dy = rule.axis(spec.centre_of(0, iy).y - position.y, half);
            let dy2 = dy * dy;
            for ix in x0..=x1 {
                // The same products as the disc sensor's, so the same cells are in reach.
                let dx = rule.axis(spec.centre_of(ix, 0).x - position.x, half);
                let c = iy * spec.nx + ix;
                let s = states[c];
                if dx * dx + dy2 <= r2
                    && (s == state::UNKNOWN || s == state::FRONTIER)
                    && segment_clear(
                        from,
                        Vec2::new(ix as f64 + 0.5, iy as f64 + 0.5),
                        false,
                        &blocked,
                    )
                {
                    seen.see(truth, states, c);
                }
            }
        }
    }
}

/// One piece of a segment's passage through the grid (grid units: cell `(i, j)` is the
/// square `[i, i + 1) x [j, j + 1)`): from parameter `t` on (0 at the start, 1 at the end)
/// the segment is in the cell `a`, or, when `a != b`, it touches the two cells `a` and `b`
/// only where they meet: passing exactly through a grid corner between the two side cells
/// `a` and `b`, or running along the edge between them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Passage {
    /// A cell, `(column, row)`, possibly outside the grid.
    pub a: (i64, i64),
    /// The same cell, or the second cell touched.
    pub b: (i64, i64),
    /// Where the piece starts, as a fraction of the segment, in [0, 1].
    pub t: f64,
}

/// Whether the segment from `from` to `to` (grid units) crosses no blocked cell: its pieces
/// ([`walk_segment`]) are each clear, a piece of one cell when the cell is not blocked, a
/// piece that touches two cells where they meet when not both are blocked.
///
/// **Touching (choice).** The segment is blocked where it enters a blocked cell's interior,
/// where it passes exactly through a grid corner between two diagonal blocked cells (a
/// diagonal wall has no gap), and where it runs along the edge between two blocked cells; a
/// segment that only touches one blocked cell (through a corner of it, or along one of its
/// edges) is clear. With `check_last` false the cell holding `to` is not tested (a sensor
/// sees an obstacle cell whose centre it reaches; a path may end at a frontier cell).
/// `blocked` gets cells outside the grid too: answer `true` there. A non-finite end point
/// blocks.
#[inline]
pub fn segment_clear(
    from: Vec2,
    to: Vec2,
    check_last: bool,
    blocked: &impl Fn(i64, i64) -> bool,
) -> bool {
    let last = end_cell(from, to);
    walk_segment(from, to, |p| {
        if p.a == p.b {
            (!check_last && p.a == last) || !blocked(p.a.0, p.a.1)
        } else {
            !(blocked(p.a.0, p.a.1) && blocked(p.b.0, p.b.1))
        }
    })
}

/// The cell in which a segment from `from` ends at `to`: the one it arrives in (a point on
/// a grid line belongs to the cell the segment comes from).
#[inline]
pub fn end_cell(from: Vec2, to: Vec2) -> (i64, i64) {
    let coordinate = |a: f64, b: f64| -> i64 {
        if b > a {
            ceil_i(b) - 1
        } else {
            floor_i(b)
        }
    };
    (coordinate(from.x, to.x), coordinate(from.y, to.y))
}

/// Walks the segment from `from` to `to` (grid units) through the grid, calling `visit` on
/// each [`Passage`] in order, and stops as soon as `visit` returns `false`; returns whether
/// it went to the end. An exact supercover traversal (Amanatides and Woo): every cell whose
/// interior the segment crosses, and at each grid corner it passes exactly through, the two
/// side cells it touches there. Which line comes first is decided by comparing products
/// `(distance to the next x line) · |dy|` against `(distance to the next y line) · |dx|`, so
/// that corners are found exactly where those products are exact (cell centres and grid
/// points in moderate grids). A segment along a grid line touches the cells on both sides
/// of it, in pairs. At most `|Δcolumns| + |Δrows| + 1` cell pieces; a non-finite end point
/// gives one piece, the cell `(i64::MIN, i64::MIN)`.
pub fn walk_segment(from: Vec2, to: Vec2, mut visit: impl FnMut(Passage) -> bool) -> bool {
    let piece = |a: (i64, i64), b: (i64, i64), t: f64| Passage {
        a,
        b,
        t: t.clamp(0.0, 1.0),
    };
    const LIMIT: f64 = (1u64 << 52) as f64;
    if ![from.x, from.y, to.x, to.y]
        .iter()
        .all(|v| v.is_finite() && v.abs() < LIMIT)
    {
        let nowhere = (i64::MIN, i64::MIN);
        return visit(piece(nowhere, nowhere, 0.0));
    }
    let (dx, dy) = (to.x - from.x, to.y - from.y);
    // Along a grid line: the cells on both sides, in pairs, and the diagonal pairs at each
    // corner passed.
    let along_x_line = dx == 0.0 && from.x == floor_i(from.x) as f64;
    let along_y_line = dy == 0.0 && from.y == floor_i(from.y) as f64;
    if along_x_line || along_y_line {
        if dx == 0.0 && dy == 0.0 {
            // A point on a line: it touches the cells around it.
            let (x, y) = (floor_i(from.x), floor_i(from.y));
            let (xl, yl) = (
                if along_x_line { x - 1 } else { x },
                if along_y_line { y - 1 } else { y },
            );
            return visit(piece((xl, yl), (x, y), 0.0)) && visit(piece((x, yl), (xl, y), 0.0));
        }
        return walk_along_line(from, to, along_x_line, visit);
    }
    let sx: i64 = if dx > 0.0 {
        1
    } else if dx < 0.0 {
        -1
    } else {
        0
    };
    let sy: i64 = if dy > 0.0 {
        1
    } else if dy < 0.0 {
        -1
    } else {
        0
    };
    // The first cell is the one the segment leaves its start into.
    let first = |a: f64, d: f64| -> i64 {
        if d < 0.0 {
            ceil_i(a) - 1
        } else {
            floor_i(a)
        }
    };
    let (mut ix, mut iy) = (first(from.x, dx), first(from.y, dy));
    let (ex, ey) = if sx == 0 && sy == 0 {
        (ix, iy)
    } else {
        let (ex, ey) = end_cell(from, to);
        (if sx == 0 { ix } else { ex }, if sy == 0 { iy } else { ey })
    };
    if !visit(piece((ix, iy), (ix, iy), 0.0)) {
        return false;
    }
    let (adx, ady) = (dx.abs(), dy.abs());
    // Distances (along each axis) from the start to the next x and y grid lines.
    let mut ax = if sx > 0 {
        (ix + 1) as f64 - from.x
    } else {
        from.x - ix as f64
    };
    let mut ay = if sy > 0 {
        (iy + 1) as f64 - from.y
    } else {
        from.y - iy as f64
    };
    while (ix, iy) != (ex, ey) {
        // Never past the end cell in either axis: then only the other axis moves, which
        // also bounds the walk whatever the rounding.
        let order = if ix == ex {
            std::cmp::Ordering::Greater
        } else if iy == ey {
            std::cmp::Ordering::Less
        } else {
            (ax * ady).total_cmp(&(ay * adx))
        };
        match order {
            std::cmp::Ordering::Less => {
                let t = ax / adx;
                ix += sx;
                ax += 1.0;
                if !visit(piece((ix, iy), (ix, iy), t)) {
                    return false;
                }
            }
            std::cmp::Ordering::Greater => {
                let t = ay / ady;
                iy += sy;
                ay += 1.0;
                if !visit(piece((ix, iy), (ix, iy), t)) {
                    return false;
                }
            }
            std::cmp::Ordering::Equal => {
                // Exactly through a corner: the two side cells meet there.
                let t = ax / adx;
                if !visit(piece((ix + sx, iy), (ix, iy + sy), t)) {
                    return false;
                }
                ix += sx;
                iy += sy;
                ax += 1.0;
                ay += 1.0;
                if !visit(piece((ix, iy), (ix, iy), t)) {
                    return false;
                }
            }
        }
    }
    true
}

/// [`walk_segment`] for a segment on the vertical grid line `x = from.x` (`vertical`) or the
/// horizontal line `y = from.y`.
fn walk_along_line(
    from: Vec2,
    to: Vec2,
    vertical: bool,
    mut visit: impl FnMut(Passage) -> bool,
) -> bool {
    // Work in (u along the line, w across it); cells are (w - 1 | w, row of u).
    let (u0, u1, w) = if vertical {
        (from.y, to.y, from.x as i64)
    } else {
        (from.x, to.x, from.y as i64)
    };
    let cell = |side: i64, row: i64| if vertical { (side, row) } else { (row, side) };
    let s: i64 = if u1 > u0 { 1 } else { -1 };
    let mut row = if s > 0 { floor_i(u0) } else { ceil_i(u0) - 1 };
    let end = if s > 0 { ceil_i(u1) - 1 } else { floor_i(u1) };
    let length = (u1 - u0).abs();
    let mut next = if s > 0 {
        (row + 1) as f64 - u0
    } else {
        u0 - row as f64
    };
    if !visit(Passage {
        a: cell(w - 1, row),
        b: cell(w, row),
        t: 0.0,
    }) {
        return false;
    }
    while row != end {
        let t = (next / length).clamp(0.0, 1.0);
        // The corner between this row and the next: its two diagonal pairs.
        let (r0, r1) = (row, row + s);
        if !visit(Passage {
            a: cell(w - 1, r0),
            b: cell(w, r1),
            t,
        }) || !visit(Passage {
            a: cell(w, r0),
            b: cell(w - 1, r1),
            t,
        }) {
            return false;
        }
        row += s;
        next += 1.0;
        if !visit(Passage {
            a: cell(w - 1, row),
            b: cell(w, row),
            t,
        }) {
            return false;
        }
    }
    true
}

/// `p` in grid units of `spec`: `(p - origin) / resolution`, so that cell `(i, j)` is the
/// square `[i, i + 1) x [j, j + 1)` and its centre is `(i + 0.5, j + 0.5)` exactly.
#[inline]
pub fn grid_units(spec: &GridSpec, p: Vec2) -> Vec2 {
    Vec2::new(
        (p.x - spec.origin.x) / spec.resolution,
        (p.y - spec.origin.y) / spec.resolution,
    )
}

/// `v.floor()` as an integer, inline (without SSE4.1 `floor` is a library call, and the
/// traversal takes two per segment); saturating like `as` beyond the `i64` range.
#[inline]
pub fn floor_i(v: f64) -> i64 {
    let t = v as i64;
    if (t as f64) > v {
        t - 1
    } else {
        t
    }
}

/// `v.ceil()` as an integer, inline (see [`floor_i`]).
#[inline]
pub fn ceil_i(v: f64) -> i64 {
    let t = v as i64;
    if (t as f64) < v {
        t + 1
    } else {
        t
    }
}
