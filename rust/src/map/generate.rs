//! Seeded map generators: offices (rooms and corridors with doors), caves (a cellular
//! automaton), mazes (a perfect maze on a coarse lattice) and random obstacles.
//!
//! The same kind, parameters and seed give the same map on every machine and version of
//! Rust: the random numbers are [`SplitMix64`]'s and every decision is integer arithmetic on
//! cells (sizes in metres become cells once, by an IEEE division and rounding). Every map is
//! walled in (its outermost cells are obstacles) and its free cells form one 4-connected
//! component: from any free cell a robot reaches every other without squeezing diagonally
//! between two obstacle cells. A generator makes sure of it by filling every free cell
//! outside its largest component, so a pocket enclosed by random shapes becomes obstacle.
//!
//! Each kind's parameters, with their defaults, are in [`KINDS`]; [`generate`] takes them by
//! name (as the command line and Python do), the structs [`Office`], [`Cave`], [`Maze`] and
//! [`RandomObstacles`] by field.

use crate::error::{Error, Result};
use crate::geometry::{short, Vec2};
use crate::grid::{state, GridSpec};
use crate::random::SplitMix64;

use super::OccupancyMap;

/// One parameter of a generator: its name, default and meaning.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Param {
    /// The name, as `generate` and the command line take it.
    pub name: &'static str,
    /// The default value.
    pub default: f64,
    /// What it is, with its unit.
    pub help: &'static str,
}

/// A kind of generated map.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Kind {
    /// `office`, `cave`, `maze` or `random_obstacles`.
    pub name: &'static str,
    /// One line.
    pub description: &'static str,
    /// The parameters, in the order of the kind's struct fields.
    pub params: &'static [Param],
}

const fn p(name: &'static str, default: f64, help: &'static str) -> Param {
    Param {
        name,
        default,
        help,
    }
}

const WIDTH: &str = "width of the map, metres";
const HEIGHT: &str = "height of the map, metres";
const RESOLUTION: &str = "cell side, metres";

/// The generators and their parameters.
pub const KINDS: &[Kind] = &[
    Kind {
        name: "office",
        description: "rooms and corridors, a door from every room",
        params: &[
            p("width", 40.0, WIDTH),
            p("height", 30.0, HEIGHT),
            p("resolution", 0.2, RESOLUTION),
            p(
                "room_size",
                5.0,
                "largest side of a room, metres (the smallest is half)",
            ),
            p("corridor_width", 2.0, "width of a corridor, metres"),
            p("door_width", 1.0, "width of a door, metres"),
        ],
    },
    Kind {
        name: "cave",
        description: "a cave grown by a cellular automaton",
        params: &[
            p("width", 40.0, WIDTH),
            p("height", 30.0, HEIGHT),
            p("resolution", 0.2, RESOLUTION),
            p(
                "feature_size",
                0.4,
                "cell side of the automaton's lattice, metres",
            ),
            p(
                "fill",
                0.47,
                "fraction of the lattice that starts as rock, 0 to 0.75",
            ),
            p(
                "steps",
                5.0,
                "rounds of the automaton (a cell is rock when 5 of its 3 x 3 are)",
            ),
        ],
    },
    Kind {
        name: "maze",
        description: "a perfect maze: one path between any two places",
        params: &[
            p("width", 24.0, WIDTH),
            p("height", 24.0, HEIGHT),
            p("resolution", 0.2, RESOLUTION),
            p("corridor_width", 1.6, "width of a corridor, metres"),
            p(
                "wall_thickness",
                0.4,
                "thickness of a wall, metres (at least one cell)",
            ),
        ],
    },
    Kind {
        name: "random_obstacles",
        description: "rectangles and discs scattered over an open floor",
        params: &[
            p("width", 30.0, WIDTH),
            p("height", 30.0, HEIGHT),
            p("resolution", 0.2, RESOLUTION),
            p(
                "density",
                0.15,
                "fraction of the floor the obstacles cover, 0 to 0.8",
            ),
            p(
                "min_size",
                0.6,
                "smallest side or diameter of an obstacle, metres",
            ),
            p(
                "max_size",
                2.4,
                "largest side or diameter of an obstacle, metres",
            ),
            p(
                "discs",
                0.5,
                "fraction of the obstacles that are discs, 0 to 1",
            ),
        ],
    },
];

/// The most cells a generated map may have (2^26, 64 Mi): a typo in the resolution should
/// fail at once, not after minutes.
pub const MAX_GENERATED_CELLS: usize = 1 << 26;

/// The map of kind `kind` (one of [`KINDS`]) from `seed`, each parameter its default unless
/// `params` names it. An unknown kind or parameter is an error listing the known ones.
pub fn generate(kind: &str, seed: u64, params: &[(&str, f64)]) -> Result<OccupancyMap> {
    let k = KINDS.iter().find(|k| k.name == kind).ok_or_else(|| {
        Error::param(
            "kind",
            format!(
                "unknown map kind {kind:?}; the kinds are {}",
                KINDS.iter().map(|k| k.name).collect::<Vec<_>>().join(", ")
            ),
        )
    })?;
    let v = values(k, params)?;
    match kind {
        "office" => Office {
            width: v[0],
            height: v[1],
            resolution: v[2],
            room_size: v[3],
            corridor_width: v[4],
            door_width: v[5],
        }
        .generate(seed),
        "cave" => {
            let steps = v[5];
            if !(steps.fract() == 0.0 && (0.0..=100.0).contains(&steps)) {
                return Err(Error::param(
                    "steps",
                    format!("must be a whole number from 0 to 100, got {steps}"),
                ));
            }
            Cave {
                width: v[0],
                height: v[1],
                resolution: v[2],
                feature_size: v[3],
                fill: v[4],
                steps: steps as u32,
            }
            .generate(seed)
        }
        "maze" => Maze {
            width: v[0],
            height: v[1],
            resolution: v[2],
            corridor_width: v[3],
            wall_thickness: v[4],
        }
        .generate(seed),
        _ => RandomObstacles {
            width: v[0],
            height: v[1],
            resolution: v[2],
            density: v[3],
            min_size: v[4],
            max_size: v[5],
            discs: v[6],
        }
        .generate(seed),
    }
}

/// The kind's parameter values in table order: the defaults, overridden by `given`.
fn values(kind: &Kind, given: &[(&str, f64)]) -> Result<Vec<f64>> {
    let mut v: Vec<f64> = kind.params.iter().map(|p| p.default).collect();
    for &(name, value) in given {
        let Some(i) = kind.params.iter().position(|p| p.name == name) else {
            return Err(Error::param(
                name,
                format!(
                    "is not a parameter of `{}` maps; its parameters are {}",
                    kind.name,
                    kind.params
                        .iter()
                        .map(|p| p.name)
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            ));
        };
        v[i] = value;
    }
    Ok(v)
}

/// The defaults of a kind's parameters, in table order.
fn defaults(kind: &str) -> Vec<f64> {
    KINDS
        .iter()
        .find(|k| k.name == kind)
        .map(|k| k.params.iter().map(|p| p.default).collect())
        .unwrap_or_default()
}

/// Rooms and corridors: the floor is cut recursively (binary space partition). A part longer
/// than four rooms and a corridor is cut by a corridor; a part longer than a room by a wall.
/// Every wall between two parts gets one door; every room on a corridor gets a door onto
/// it; corridors meeting each other are open across their whole width.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Office {
    /// Width, metres.
    pub width: f64,
    /// Height, metres.
    pub height: f64,
    /// Cell side, metres.
    pub resolution: f64,
    /// Largest side of a room, metres (the smallest is half of it).
    pub room_size: f64,
    /// Corridor width, metres.
    pub corridor_width: f64,
    /// Door width, metres (narrower where a wall is shorter).
    pub door_width: f64,
}

impl Default for Office {
    fn default() -> Self {
        let v = defaults("office");
        Office {
            width: v[0],
            height: v[1],
            resolution: v[2],
            room_size: v[3],
            corridor_width: v[4],
            door_width: v[5],
        }
    }
}

/// A cave: a lattice of `feature_size` cells starts as rock with probability `fill` and runs
/// `steps` rounds of the 4-5 rule (a lattice cell becomes rock when at least 5 of the 9 cells
/// of its 3 x 3 block are rock, outside the lattice counting as rock); the lattice is scaled
/// to the map's cells and smoothed twice more by the same rule.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cave {
    /// Width, metres.
    pub width: f64,
    /// Height, metres.
    pub height: f64,
    /// Cell side, metres.
    pub resolution: f64,
    /// Cell side of the automaton's lattice, metres.
    pub feature_size: f64,
    /// Initial rock fraction, 0 to 0.75.
    pub fill: f64,
    /// Rounds of the automaton.
    pub steps: u32,
}

impl Default for Cave {
    fn default() -> Self {
        let v = defaults("cave");
        Cave {
            width: v[0],
            height: v[1],
            resolution: v[2],
            feature_size: v[3],
            fill: v[4],
            steps: v[5] as u32,
        }
    }
}

/// A perfect maze (a randomised depth-first search over a lattice of corridor cells): exactly
/// one path joins any two places. The lattice sits in the middle of the map; what is left
/// over at the sides (less than a corridor and a wall) is wall.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Maze {
    /// Width, metres.
    pub width: f64,
    /// Height, metres.
    pub height: f64,
    /// Cell side, metres.
    pub resolution: f64,
    /// Corridor width, metres.
    pub corridor_width: f64,
    /// Wall thickness, metres.
    pub wall_thickness: f64,
}

impl Default for Maze {
    fn default() -> Self {
        let v = defaults("maze");
        Maze {
            width: v[0],
            height: v[1],
            resolution: v[2],
            corridor_width: v[3],
            wall_thickness: v[4],
        }
    }
}

/// An open floor with rectangles and discs placed at random (sizes uniform in
/// `[min_size, max_size]`, centres uniform over the floor) until they cover `density` of it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RandomObstacles {
    /// Width, metres.
    pub width: f64,
    /// Height, metres.
    pub height: f64,
    /// Cell side, metres.
    pub resolution: f64,
    /// Fraction of the floor covered, 0 to 0.8 (pockets cut off by the obstacles are filled
    /// too, so the map's obstacle fraction can be a little higher).
    pub density: f64,
    /// Smallest side or diameter, metres.
    pub min_size: f64,
    /// Largest side or diameter, metres.
    pub max_size: f64,
    /// Fraction of discs among the obstacles, 0 to 1.
    pub discs: f64,
}

impl Default for RandomObstacles {
    fn default() -> Self {
        let v = defaults("random_obstacles");
        RandomObstacles {
            width: v[0],
            height: v[1],
            resolution: v[2],
            density: v[3],
            min_size: v[4],
            max_size: v[5],
            discs: v[6],
        }
    }
}

// ------------------------------------------------------------------------------------------
// Shared pieces
// ------------------------------------------------------------------------------------------

const ROCK: u8 = 0;
const ROOM: u8 = 1;
const HALL: u8 = 2;

/// Integer draws from SplitMix64.
struct Draw(SplitMix64);

impl Draw {
    /// Uniform in `0..n` (`n >= 1`), by the multiply-shift of Lemire (no division).
    fn below(&mut self, n: usize) -> usize {
        ((self.0.next_u64() as u128 * n as u128) >> 64) as usize
    }

    /// Uniform in `lo..=hi`.
    fn range(&mut self, lo: usize, hi: usize) -> usize {
        lo + self.below(hi - lo + 1)
    }

    /// True with probability `threshold / 2^64`.
    fn chance(&mut self, threshold: u64) -> bool {
        self.0.next_u64() < threshold
    }
}

/// `p` as a threshold of [`Draw::chance`]: exact, since multiplying by 2^64 is.
fn threshold(p: f64) -> u64 {
    if p >= 1.0 {
        u64::MAX
    } else {
        (p * 18_446_744_073_709_551_616.0) as u64
    }
}

/// A probability in `[lo, hi]`.
fn fraction(name: &str, v: f64, hi: f64) -> Result<f64> {
    if !(0.0..=hi).contains(&v) {
        return Err(Error::param(
            name,
            format!("must be in [0, {}], got {}", short(hi), short(v)),
        ));
    }
    Ok(v)
}

/// `metres` in cells of `resolution`, at least `min`.
fn cells(name: &str, metres: f64, resolution: f64, min: usize) -> Result<usize> {
    if !(metres.is_finite() && metres > 0.0) {
        return Err(Error::param(
            name,
            format!("must be a positive number of metres, got {}", short(metres)),
        ));
    }
    let n = (metres / resolution).round();
    if n < min as f64 {
        return Err(Error::param(
            name,
            format!(
                "{} m is {n} cells of {} m; it must be at least {min} cell{}",
                short(metres),
                short(resolution),
                if min == 1 { "" } else { "s" }
            ),
        ));
    }
    if n > MAX_GENERATED_CELLS as f64 {
        return Err(Error::param(
            name,
            format!(
                "{} m is too many cells of {} m (at most {MAX_GENERATED_CELLS})",
                short(metres),
                short(resolution)
            ),
        ));
    }
    Ok(n as usize)
}

/// The grid of `width` x `height` metres at `resolution`, at least `min` cells each way.
fn size(width: f64, height: f64, resolution: f64, min: usize) -> Result<(usize, usize)> {
    if !(resolution.is_finite() && resolution > 0.0) {
        return Err(Error::param(
            "resolution",
            format!(
                "must be a positive number of metres, got {}",
                short(resolution)
            ),
        ));
    }
    let nx = cells("width", width, resolution, min)?;
    let ny = cells("height", height, resolution, min)?;
    if nx * ny > MAX_GENERATED_CELLS {
        return Err(Error::param(
            "resolution",
            format!(
                "a {width} x {height} m map of {resolution} m cells has {} cells, more than \
                 the {MAX_GENERATED_CELLS} a generator makes",
                nx * ny
            ),
        ));
    }
    Ok((nx, ny))
}

/// Cells of kind `ROCK`, `ROOM` or `HALL`, row-major from the bottom.
struct Canvas {
    nx: usize,
    ny: usize,
    cells: Vec<u8>,
}

impl Canvas {
    fn new(nx: usize, ny: usize, fill: u8) -> Canvas {
        Canvas {
            nx,
            ny,
            cells: vec![fill; nx * ny],
        }
    }

    fn set(&mut self, x: usize, y: usize, v: u8) {
        self.cells[y * self.nx + x] = v;
    }

    fn get(&self, x: usize, y: usize) -> u8 {
        self.cells[y * self.nx + x]
    }

    /// Rock on the outermost ring.
    fn wall_in(&mut self) {
        let (nx, ny) = (self.nx, self.ny);
        for x in 0..nx {
            self.set(x, 0, ROCK);
            self.set(x, ny - 1, ROCK);
        }
        for y in 0..ny {
            self.set(0, y, ROCK);
            self.set(nx - 1, y, ROCK);
        }
    }

    /// The map: non-rock cells free, except those outside the largest 4-connected free
    /// component (ties: the one with the lowest cell), which become obstacles. `what` names
    /// the parameter to blame when nothing is free.
    fn finish(self, resolution: f64, what: &str) -> Result<OccupancyMap> {
        let mut states: Vec<u8> = self
            .cells
            .iter()
            .map(|&c| {
                if c == ROCK {
                    state::OBSTACLE
                } else {
                    state::FREE
                }
            })
            .collect();
        keep_largest_component(&mut states, self.nx, self.ny);
        if !states.contains(&state::FREE) {
            return Err(Error::param(
                what,
                "leaves no free space with this seed and size",
            ));
        }
        let spec = GridSpec::new(Vec2::zeros(), resolution, self.nx, self.ny)?;
        OccupancyMap::from_states(spec, states)
    }
}

/// Turns every free cell outside the largest 4-connected free component into an obstacle.
fn keep_largest_component(states: &mut [u8], nx: usize, ny: usize) {
    let mut label = vec![0u32; states.len()];
    let mut best = (0usize, 0u32);
    let mut next = 0u32;
    let mut stack: Vec<usize> = Vec::new();
    for start in 0..states.len() {
        if states[start] != state::FREE || label[start] != 0 {
            continue;
        }
        next += 1;
        label[start] = next;
        stack.push(start);
        let mut size = 0usize;
        while let Some(c) = stack.pop() {
            size += 1;
            let (x, y) = (c % nx, c / nx);
            let mut visit = |k: usize| {
                if states[k] == state::FREE && label[k] == 0 {
                    label[k] = next;
                    stack.push(k);
                }
            };
            if x > 0 {
                visit(c - 1);
            }
            if x + 1 < nx {
                visit(c + 1);
            }
            if y > 0 {
                visit(c - nx);
            }
            if y + 1 < ny {
                visit(c + nx);
            }
        }
        if size > best.0 {
            best = (size, next);
        }
    }
    for (s, &l) in states.iter_mut().zip(&label) {
        if *s == state::FREE && l != best.1 {
            *s = state::OBSTACLE;
        }
    }
}

// ------------------------------------------------------------------------------------------
// Office
// ------------------------------------------------------------------------------------------

/// A part of the floor, cells `[x, x + w) x [y, y + h)`.
#[derive(Clone, Copy, Debug)]
struct Rect {
    x: usize,
    y: usize,
    w: usize,
    h: usize,
}

/// What is left to do for a part once its two halves are done.
enum Task {
    Split(Rect),
    /// A wall across `rect` at offset `at` along its long side: one door.
    WallDoor {
        rect: Rect,
        vertical: bool,
        at: usize,
    },
    /// The two walls of a corridor across `rect` at offsets `a` and `b`: a door from every
    /// room, the whole width to every corridor.
    CorridorDoors {
        rect: Rect,
        vertical: bool,
        a: usize,
        b: usize,
    },
}

/// A line of cells across a part: the wall's cells and those on its two sides.
struct Line {
    vertical: bool,
    /// The wall's coordinate (x when vertical).
    at: usize,
    /// The first and one-past-last cell along the wall.
    from: usize,
    to: usize,
}

impl Line {
    fn cell(&self, along: usize, offset: isize) -> (usize, usize) {
        let across = (self.at as isize + offset) as usize;
        if self.vertical {
            (across, along)
        } else {
            (along, across)
        }
    }

    /// Runs `(start, len, kind)` of cells along the wall whose neighbours on the `sides`
    /// (offsets -1 and/or +1) are open, each run of one kind on each side (`kind` is that of
    /// the first side).
    fn runs(&self, canvas: &Canvas, sides: &[isize]) -> Vec<(usize, usize, u8)> {
        let key = |j: usize| -> Option<(u8, u8)> {
            let kind = |o: isize| {
                let (x, y) = self.cell(j, o);
                canvas.get(x, y)
            };
            let (a, b) = (kind(sides[0]), kind(sides[sides.len() - 1]));
            (a != ROCK && b != ROCK).then_some((a, b))
        };
        let mut runs = Vec::new();
        let mut j = self.from;
        while j < self.to {
            let Some(k) = key(j) else {
                j += 1;
                continue;
            };
            let start = j;
            while j < self.to && key(j) == Some(k) {
                j += 1;
            }
            runs.push((start, j - start, k.0));
        }
        runs
    }

    fn open(&self, canvas: &mut Canvas, start: usize, len: usize, kind: u8) {
        for j in start..start + len {
            let (x, y) = self.cell(j, 0);
            canvas.set(x, y, kind);
        }
    }
}

impl Office {
    /// The map from `seed`.
    pub fn generate(&self, seed: u64) -> Result<OccupancyMap> {
        let (nx, ny) = size(self.width, self.height, self.resolution, 3)?;
        let room = cells("room_size", self.room_size, self.resolution, 3)?;
        let corridor = cells("corridor_width", self.corridor_width, self.resolution, 1)?;
        let door = cells("door_width", self.door_width, self.resolution, 1)?;
        let min_side = (room / 2).max(2);
        let mut draw = Draw(SplitMix64::new(seed));
        let mut canvas = Canvas::new(nx, ny, ROOM);
        canvas.wall_in();
        let mut tasks = vec![Task::Split(Rect {
            x: 1,
            y: 1,
            w: nx - 2,
            h: ny - 2,
        })];
        while let Some(task) = tasks.pop() {
            match task {
                Task::Split(r) => {
                    let vertical = r.w >= r.h; // the cut runs across the long side
                    let long = r.w.max(r.h);
                    let part = |from: usize, len: usize| {
                        if vertical {
                            Rect {
                                x: r.x + from,
                                w: len,
                                ..r
                            }
                        } else {
                            Rect {
                                y: r.y + from,
                                h: len,
                                ..r
                            }
                        }
                    };
                    if long > 4 * room + corridor + 2 {
                        // [0, a) rooms | wall a | corridor | wall b | (b, long) rooms
                        let q = long - corridor - 2;
                        let lo = room.max(q / 4);
                        let hi = (q - room).min(3 * q / 4);
                        let a = draw.range(lo, hi.max(lo));
                        let b = a + 1 + corridor;
                        paint_across(&mut canvas, r, vertical, a, 1, ROCK);
                        paint_across(&mut canvas, r, vertical, a + 1, corridor, HALL);
                        paint_across(&mut canvas, r, vertical, b, 1, ROCK);
                        tasks.push(Task::CorridorDoors {
                            rect: r,
                            vertical,
                            a,
                            b,
                        });
                        tasks.push(Task::Split(part(0, a)));
                        tasks.push(Task::Split(part(b + 1, long - b - 1)));
                    } else if long > room && long > 2 * min_side {
                        let at = draw.range(min_side, long - 1 - min_side);
                        paint_across(&mut canvas, r, vertical, at, 1, ROCK);
                        tasks.push(Task::WallDoor {
                            rect: r,
                            vertical,
                            at,
                        });
                        tasks.push(Task::Split(part(0, at)));
                        tasks.push(Task::Split(part(at + 1, long - at - 1)));
                    }
                }
                Task::WallDoor { rect, vertical, at } => {
                    let line = line_across(rect, vertical, at);
                    let runs = line.runs(&canvas, &[-1, 1]);
                    if !runs.is_empty() {
                        let (start, len, _) = runs[draw.below(runs.len())];
                        let width = door.min(len);
                        let offset = draw.range(0, len - width);
                        line.open(&mut canvas, start + offset, width, ROOM);
                    }
                }
                Task::CorridorDoors {
                    rect,
                    vertical,
                    a,
                    b,
                } => {
                    for (at, away) in [(a, -1), (b, 1)] {
                        let line = line_across(rect, vertical, at);
                        for (start, len, kind) in line.runs(&canvas, &[away]) {
                            if kind == HALL {
                                line.open(&mut canvas, start, len, HALL);
                            } else {
                                let width = door.min(len);
                                let offset = draw.range(0, len - width);
                                line.open(&mut canvas, start + offset, width, ROOM);
                            }
                        }
                    }
                }
            }
        }
        canvas.finish(self.resolution, "width")
    }
}

/// The line of a wall across `r` at offset `at` of its long side.
fn line_across(r: Rect, vertical: bool, at: usize) -> Line {
    if vertical {
        Line {
            vertical,
            at: r.x + at,
            from: r.y,
            to: r.y + r.h,
        }
    } else {
        Line {
            vertical,
            at: r.y + at,
            from: r.x,
            to: r.x + r.w,
        }
    }
}

/// Sets `count` lines across `r` from offset `at` to `v`.
fn paint_across(canvas: &mut Canvas, r: Rect, vertical: bool, at: usize, count: usize, v: u8) {
    for k in at..at + count {
        let line = line_across(r, vertical, k);
        line.open(canvas, line.from, line.to - line.from, v);
    }
}

// ------------------------------------------------------------------------------------------
// Cave
// ------------------------------------------------------------------------------------------

/// One round of the 4-5 rule over a grid of rock flags (outside counts as rock).
fn automaton_round(rock: &[bool], nx: usize, ny: usize) -> Vec<bool> {
    let mut out = vec![false; rock.len()];
    for y in 0..ny {
        for x in 0..nx {
            let mut count = 0;
            for dy in -1i64..=1 {
                for dx in -1i64..=1 {
                    let (xx, yy) = (x as i64 + dx, y as i64 + dy);
                    let outside = xx < 0 || yy < 0 || xx >= nx as i64 || yy >= ny as i64;
                    if outside || rock[yy as usize * nx + xx as usize] {
                        count += 1;
                    }
                }
            }
            out[y * nx + x] = count >= 5;
        }
    }
    out
}

impl Cave {
    /// The map from `seed`.
    pub fn generate(&self, seed: u64) -> Result<OccupancyMap> {
        let (nx, ny) = size(self.width, self.height, self.resolution, 3)?;
        let f = cells("feature_size", self.feature_size, self.resolution, 1)?;
        let fill = threshold(fraction("fill", self.fill, 0.75)?);
        if self.steps > 100 {
            return Err(Error::param(
                "steps",
                format!("must be at most 100, got {}", self.steps),
            ));
        }
        let (lx, ly) = (nx.div_ceil(f), ny.div_ceil(f));
        let mut draw = Draw(SplitMix64::new(seed));
        let mut lattice = vec![true; lx * ly];
        for y in 1..ly.saturating_sub(1) {
            for x in 1..lx.saturating_sub(1) {
                lattice[y * lx + x] = draw.chance(fill);
            }
        }
        for _ in 0..self.steps {
            lattice = automaton_round(&lattice, lx, ly);
        }
        let mut rock: Vec<bool> = (0..nx * ny)
            .map(|k| lattice[(k / nx / f) * lx + (k % nx) / f])
            .collect();
        if f > 1 {
            for _ in 0..2 {
                rock = automaton_round(&rock, nx, ny);
            }
        }
        let mut canvas = Canvas {
            nx,
            ny,
            cells: rock.iter().map(|&r| if r { ROCK } else { ROOM }).collect(),
        };
        canvas.wall_in();
        canvas.finish(self.resolution, "fill")
    }
}

// ------------------------------------------------------------------------------------------
// Maze
// ------------------------------------------------------------------------------------------

impl Maze {
    /// The map from `seed`.
    pub fn generate(&self, seed: u64) -> Result<OccupancyMap> {
        let (nx, ny) = size(self.width, self.height, self.resolution, 3)?;
        let c = cells("corridor_width", self.corridor_width, self.resolution, 1)?;
        let t = cells("wall_thickness", self.wall_thickness, self.resolution, 1)?;
        let pitch = c + t;
        let (mx, my) = (nx.saturating_sub(t) / pitch, ny.saturating_sub(t) / pitch);
        if mx == 0 || my == 0 {
            return Err(Error::param(
                if mx == 0 { "width" } else { "height" },
                format!(
                    "a maze needs room for one corridor and two walls ({} m)",
                    (pitch + t) as f64 * self.resolution
                ),
            ));
        }
        // The lattice's lower-left corner, so that the margins left and right (below and
        // above) differ by one cell at most.
        let (ox, oy) = ((nx - t - mx * pitch) / 2, (ny - t - my * pitch) / 2);
        let (t_x, t_y) = (ox + t, oy + t);
        let mut canvas = Canvas::new(nx, ny, ROCK);
        let open = |canvas: &mut Canvas, x0: usize, y0: usize, w: usize, h: usize| {
            for y in y0..y0 + h {
                for x in x0..x0 + w {
                    canvas.set(x, y, ROOM);
                }
            }
        };
        let mut draw = Draw(SplitMix64::new(seed));
        let mut visited = vec![false; mx * my];
        let first = draw.below(mx * my);
        visited[first] = true;
        let mut stack = vec![first];
        open(
            &mut canvas,
            t_x + (first % mx) * pitch,
            t_y + (first / mx) * pitch,
            c,
            c,
        );
        while let Some(&cell) = stack.last() {
            let (x, y) = (cell % mx, cell / mx);
            let mut options = [0usize; 4];
            let mut n = 0;
            for (dx, dy) in [(1i64, 0i64), (-1, 0), (0, 1), (0, -1)] {
                let (xx, yy) = (x as i64 + dx, y as i64 + dy);
                if xx >= 0 && yy >= 0 && (xx as usize) < mx && (yy as usize) < my {
                    let k = yy as usize * mx + xx as usize;
                    if !visited[k] {
                        options[n] = k;
                        n += 1;
                    }
                }
            }
            if n == 0 {
                stack.pop();
                continue;
            }
            let next = options[draw.below(n)];
            visited[next] = true;
            stack.push(next);
            let (ax, ay) = (x.min(next % mx), y.min(next / mx));
            let (bx, by) = (x.max(next % mx), y.max(next / mx));
            // The two cells and the wall between them: one rectangle.
            let (x0, y0) = (t_x + ax * pitch, t_y + ay * pitch);
            let w = (bx - ax) * pitch + c;
            let h = (by - ay) * pitch + c;
            open(&mut canvas, x0, y0, w, h);
        }
        canvas.finish(self.resolution, "width")
    }
}

// ------------------------------------------------------------------------------------------
// Random obstacles
// ------------------------------------------------------------------------------------------

impl RandomObstacles {
    /// The map from `seed`.
    pub fn generate(&self, seed: u64) -> Result<OccupancyMap> {
        let (nx, ny) = size(self.width, self.height, self.resolution, 3)?;
        let density = fraction("density", self.density, 0.8)?;
        let discs = threshold(fraction("discs", self.discs, 1.0)?);
        let smin = cells("min_size", self.min_size, self.resolution, 1)?;
        let smax = cells("max_size", self.max_size, self.resolution, 1)?;
        if smax < smin {
            return Err(Error::param(
                "max_size",
                format!("{} m is below min_size {} m", self.max_size, self.min_size),
            ));
        }
        let mut canvas = Canvas::new(nx, ny, ROOM);
        canvas.wall_in();
        let floor = (nx - 2) * (ny - 2);
        let target = (density * floor as f64).round() as usize;
        let mut covered = 0usize;
        let mut draw = Draw(SplitMix64::new(seed));
        // Each shape covers at least one new cell unless it lands on old ones: a bound on the
        // attempts keeps a full floor from looping.
        let mut attempts = 0usize;
        while covered < target && attempts < 16 * floor + 1000 {
            attempts += 1;
            let disc = draw.chance(discs);
            let cx = draw.range(1, nx - 2) as i64;
            let cy = draw.range(1, ny - 2) as i64;
            let (w, h) = if disc {
                let d = draw.range(smin, smax);
                (d, d)
            } else {
                (draw.range(smin, smax), draw.range(smin, smax))
            };
            let (w, h) = (w as i64, h as i64);
            let (x0, y0) = (cx - w / 2, cy - h / 2);
            for y in y0.max(1)..(y0 + h).min(ny as i64 - 1) {
                for x in x0.max(1)..(x0 + w).min(nx as i64 - 1) {
                    if disc {
                        // Centre at the middle of the w x w block: doubled coordinates.
                        let (dx, dy) = (2 * (x - x0) + 1 - w, 2 * (y - y0) + 1 - w);
                        if dx * dx + dy * dy > w * w {
                            continue;
                        }
                    }
                    let (x, y) = (x as usize, y as usize);
                    if canvas.get(x, y) != ROCK {
                        canvas.set(x, y, ROCK);
                        covered += 1;
                    }
                }
            }
        }
        canvas.finish(self.resolution, "density")
    }
}
