//! Scenarios: the region, density, robots and parameters of one exploration run; the
//! paper's presets; TOML files.
//!
//! A scenario file (every key but `region` and `robots` is optional; defaults are the paper's):
//!
//! ```toml
//! name = "paper-fig7"
//! region = [[0, 0], [14, 0], [20, 10], [19, 12], [15, 14], [6, 15], [2, 8]]  # metres
//! resolution = 0.4        # cell side, metres
//! vision_radius = 2.0     # metres
//! speed = 0.4             # metres per iteration
//! theta = 0.5             # opening angle, radians
//! sigma = 2.0             # distance width, metres
//! heading_mode = "local"  # or "global"
//! neighbourhood = 8       # or 4
//! stay_in_cell = true
//! robot_radius = 0.0      # metres
//! max_iterations = 1000
//! stall_iterations = 100
//!
//! [density]               # kind = "uniform" | "gaussian_mixture" | "grid"
//! kind = "gaussian_mixture"
//! centres = [[6, 11], [3, 3], [8, 1], [15, 6]]
//! sigma = 3.0
//! scale = 3.0
//!
//! [[robots]]
//! position = [8, 7]
//! heading = 0.0
//! ```
//!
//! A scenario with walls names a map instead of a region (`map = "office-1"`, a map_server
//! YAML file, an image table, or explicit cells), or puts obstacle polygons inside its
//! region (`obstacles = [[[x, y], ...], ...]`); `sensor`, `partition` and `paths` choose the
//! sensor and cells ([`walls`], `docs/maps.md`).
//!
//! [`schema`] is the one definition of that document, read from TOML here and from Python
//! dicts and keywords by the bindings.

pub mod schema;
pub mod walls;

use std::hash::{Hash, Hasher};

use crate::controller::{positive, validate_robots, ControllerParams};
use crate::density::Density;
use crate::error::{Error, Result};
use crate::geometry::{lowest_index, ConvexRegion, Vec2};
use crate::grid::{GridSpec, Neighbourhood};
use crate::planners::{PlannerKind, PlannerParams};
use crate::random::SplitMix64;
pub use walls::{CellKind, MapSource, PathSpace, ScenarioMap, SensorKind};

/// Where a robot starts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotStart {
    /// Position, metres.
    pub position: Vec2,
    /// Heading, radians.
    pub heading: f64,
}

/// Everything that defines one run.
///
/// Two scenarios are equal when every field is, but for the region's corners, which may be
/// given in reverse order: the region is the same, and so is every run (the engine reverses
/// clockwise corners itself, [`ConvexRegion::new`]).
#[derive(Clone, Debug)]
pub struct Scenario {
    /// A label (presets use their name).
    pub name: String,
    /// Corners of the convex region Q, metres, as given (either orientation).
    pub region: Vec<[f64; 2]>,
    /// The density phi.
    pub density: Density,
    /// Start positions and headings.
    pub robots: Vec<RobotStart>,
    /// Cell side, metres.
    pub resolution: f64,
    /// Vision radius r, metres.
    pub vision_radius: f64,
    /// The decision parameters (theta, sigma, speed, heading mode, cell constraint, radius).
    pub controller: ControllerParams,
    /// The frontier rule's neighbourhood.
    pub neighbourhood: Neighbourhood,
    /// The run ends after this many iterations.
    pub max_iterations: u64,
    /// The run ends (stalled) after this many iterations in a row explored nothing new.
    pub stall_iterations: u64,
    /// The map explored, for a scenario with walls; `None` for the convex region alone (the
    /// paper's case). With a map of its own (not obstacle polygons), `region` is the map's
    /// rectangle and `resolution` its cell size.
    pub map: Option<ScenarioMap>,
    /// The sensor; `None`: line of sight with walls, the ideal disc without
    /// ([`Scenario::sensor_kind`]).
    pub sensor: Option<SensorKind>,
    /// The robots' cells; `None`: geodesic with walls, convex without
    /// ([`Scenario::cell_kind`]).
    pub partition: Option<CellKind>,
    /// Where geodesic paths run.
    pub paths: PathSpace,
    /// The planner that decides (`docs/planners.md`).
    pub planner: PlannerKind,
    /// Every planner's parameters.
    pub planner_params: PlannerParams,
    /// Keep the cells each robot sees, for the overlap figures of the run's summary
    /// (`docs/compare.md`; off by default: it costs a sensor footprint per robot and
    /// iteration, and memory that grows with the cells seen).
    pub record_overlap: bool,
    /// The shift of the cell lattice against the region, fractions of a cell in [0, 1)
    /// along x and y (`[0, 0]`: the lattice starts at the region's lower-left bounding-box
    /// corner, the paper's reading). Only for a region's own grid, not a map's.
    pub grid_offset: [f64; 2],
    /// Which cells the vision disc covers: centre inside (the default), whole cell inside,
    /// or any part inside (`docs/reproduction.md` measures each).
    pub sensing_rule: crate::sensing::SensingRule,
}

/// The preset names, with a line saying what each is.
pub const PRESETS: &[(&str, &str)] = &[
    (
        "paper-fig3",
        "Fig. 3: one robot at (2, 2), vision radius 1, two Gaussians at (1, 3) and (3, 1)",
    ),
    (
        "paper-fig6",
        "Fig. 6: one robot from (10, 9) in the 7-corner region, the density of eq. 11",
    ),
    (
        "paper-fig7",
        "Fig. 7: five robots in the 7-corner region, the density of eq. 11",
    ),
    ("paper-fig7f", "Fig. 7(f): the five-robot run with phi = 1"),
    (
        "explore-office-1",
        "the office-1 map (40 x 30 m): 6 robots from a corner, line of sight 3 m, geodesic cells",
    ),
    (
        "explore-office-2",
        "the office-2 map (60 x 40 m): 8 robots from the middle of the south side",
    ),
    (
        "explore-cave-1",
        "the cave-1 map (40 x 30 m): 6 robots from its middle",
    ),
    (
        "explore-cave-2",
        "the cave-2 map (60 x 45 m): 8 robots from its middle",
    ),
    (
        "explore-maze-1",
        "the maze-1 map (24 x 24 m): 4 robots from a corner",
    ),
    (
        "explore-obstacles-1",
        "the obstacles-1 map (30 x 30 m): 6 robots from its middle",
    ),
    (
        "explore-hall",
        "the hall laser map (28 x 26 m, 0.08 m cells): 4 robots, line of sight 4 m",
    ),
    (
        "explore-hall-full",
        "the hall at its own 0.04 m cells (28 x 26 m): 4 robots, line of sight 4 m",
    ),
    (
        "explore-campus",
        "the campus laser map (151 x 219 m, 0.16 m cells): 12 robots, line of sight 4 m",
    ),
    (
        "explore-campus-full",
        "the campus at its own 0.08 m cells (151 x 219 m): 12 robots, line of sight 4 m",
    ),
];

/// A preset on a built-in map.
struct MapPreset {
    name: &'static str,
    map: &'static str,
    robots: usize,
    /// Where the team starts, as a fraction of the map's width and height: it stands on the
    /// ground cells nearest that point, 3 cells apart.
    at: [f64; 2],
    vision_radius: f64,
    speed: f64,
    max_iterations: u64,
}

/// The presets on built-in maps.
const MAP_PRESETS: &[MapPreset] = &[
    MapPreset {
        name: "explore-office-1",
        map: "office-1",
        robots: 6,
        at: [0.05, 0.05],
        vision_radius: 3.0,
        speed: 0.3,
        max_iterations: 3000,
    },
    MapPreset {
        name: "explore-office-2",
        map: "office-2",
        robots: 8,
        at: [0.5, 0.03],
        vision_radius: 3.0,
        speed: 0.3,
        max_iterations: 4000,
    },
    MapPreset {
        name: "explore-cave-1",
        map: "cave-1",
        robots: 6,
        at: [0.5, 0.5],
        vision_radius: 3.0,
        speed: 0.3,
        max_iterations: 3000,
    },
    MapPreset {
        name: "explore-cave-2",
        map: "cave-2",
        robots: 8,
        at: [0.5, 0.5],
        vision_radius: 3.0,
        speed: 0.3,
        max_iterations: 4000,
    },
    MapPreset {
        name: "explore-maze-1",
        map: "maze-1",
        robots: 4,
        at: [0.0, 0.0],
        vision_radius: 3.0,
        speed: 0.3,
        max_iterations: 3000,
    },
    MapPreset {
        name: "explore-obstacles-1",
        map: "obstacles-1",
        robots: 6,
        at: [0.5, 0.5],
        vision_radius: 3.0,
        speed: 0.3,
        max_iterations: 3000,
    },
    MapPreset {
        name: "explore-hall",
        map: "hall",
        robots: 4,
        at: [0.5, 0.5],
        vision_radius: 4.0,
        speed: 0.3,
        max_iterations: 3000,
    },
    MapPreset {
        name: "explore-hall-full",
        map: "hall-full",
        robots: 4,
        at: [0.5, 0.5],
        vision_radius: 4.0,
        speed: 0.3,
        max_iterations: 3000,
    },
    MapPreset {
        name: "explore-campus",
        map: "campus",
        robots: 12,
        at: [0.5, 0.5],
        vision_radius: 4.0,
        speed: 0.4,
        max_iterations: 6000,
    },
    MapPreset {
        name: "explore-campus-full",
        map: "campus-full",
        robots: 12,
        at: [0.5, 0.5],
        vision_radius: 4.0,
        speed: 0.4,
        max_iterations: 6000,
    },
];

/// Iterations in a row without news after which a preset on a map ends (stalled): a robot
/// may drive a long corridor before it sees anything new.
const MAP_STALL_ITERATIONS: u64 = 300;

/// The robots' radius in the presets on maps is a fifth of the map's cell (0.04 m on 0.2 m cells).
/// Point robots slide along wall faces, and from a face they never see the wall cells
/// beside them (the segment to such a cell's centre enters the wall cell in between):
/// those cells stay unknown, frontier cells next to free ones, and the robot that owns
/// them shuttles along the wall until the run stalls (`explore-office-1` stalled at 97.7 %
/// with point robots; with this radius every preset on a generated map completes,
/// `docs/algorithm.md` section 13). Half a cell is too much: robots jam at wall corners.
const RADII_PER_CELL: f64 = 5.0;

/// A robot's start heading when a document gives none, radians (the paper's runs start at 0).
pub const DEFAULT_HEADING: f64 = 0.0;

/// The factor in front of a Gaussian mixture density when a document gives none.
pub const DEFAULT_DENSITY_SCALE: f64 = 1.0;

/// The most robots [`Scenario::with_random_starts`] places.
pub const MAX_RANDOM_ROBOTS: usize = 1_000_000;

/// [`Scenario::with_random_starts_cancellable`] asks whether to stop every this many draws.
pub const RANDOM_STARTS_POLL: usize = 1 << 16;

/// The largest scenario file [`Scenario::from_toml_file`] reads, bytes (64 MiB). Larger
/// grid densities come as arrays through the Python API.
pub const MAX_SCENARIO_FILE_BYTES: u64 = 64 << 20;

/// Groemer's bound: at most `2 A / (sqrt(3) d^2) + P / (2 d) + 1` points of a convex region
/// of area `A` and perimeter `P` are pairwise at least `d` apart (H. Groemer, 1960); hexagonal
/// packing approaches it. Random placement, which jams near 55 % of it, cannot beat it.
pub fn max_points_apart(region: &ConvexRegion, d: f64) -> f64 {
    let corners = region.corners();
    let perimeter: f64 = corners
        .iter()
        .zip(corners.iter().cycle().skip(1))
        .map(|(a, b)| (*b - *a).norm())
        .sum();
    let bound = 2.0 * region.area() / (3f64.sqrt() * d * d) + perimeter / (2.0 * d) + 1.0;
    // A hair of room for rounding in the area and perimeter.
    bound * (1.0 + 1e-9) + 1e-9
}

/// The 7-corner region of the paper's Section IV.
pub const PAPER_REGION: [[f64; 2]; 7] = [
    [0.0, 0.0],
    [2.0, 8.0],
    [6.0, 15.0],
    [15.0, 14.0],
    [19.0, 12.0],
    [20.0, 10.0],
    [14.0, 0.0],
];

/// The four Gaussian means of eq. 11.
pub const PAPER_CENTRES: [[f64; 2]; 4] = [[6.0, 11.0], [3.0, 3.0], [8.0, 1.0], [15.0, 6.0]];

/// The five start positions of Fig. 7.
pub const PAPER_STARTS: [[f64; 2]; 5] = [
    [8.0, 7.0],
    [9.0, 6.0],
    [10.0, 9.0],
    [10.0, 10.0],
    [11.0, 9.0],
];

impl Scenario {
    /// A scenario with the paper's parameters (Section IV) and no robots yet: the one home of
    /// every scenario default (the decision parameters are [`ControllerParams::default`]'s,
    /// the frontier rule [`Neighbourhood::default`]'s),
    /// which scenario files, dicts and keywords fill in through [`schema`].
    pub fn paper_defaults(name: &str, region: &[[f64; 2]], density: Density) -> Scenario {
        Scenario {
            name: name.to_string(),
            region: region.to_vec(),
            density,
            robots: Vec::new(),
            resolution: 0.4,
            vision_radius: 2.0,
            controller: ControllerParams::default(),
            neighbourhood: Neighbourhood::default(),
            max_iterations: 1000,
            stall_iterations: 100,
            map: None,
            sensor: None,
            partition: None,
            paths: PathSpace::Freespace,
            planner: PlannerKind::DisCoverage,
            planner_params: PlannerParams::default(),
            record_overlap: false,
            grid_offset: [0.0, 0.0],
            sensing_rule: crate::sensing::SensingRule::Centre,
        }
    }

    /// The sensor the scenario uses: its own, else line of sight where it has walls and
    /// the ideal disc where it has none.
    pub fn sensor_kind(&self) -> SensorKind {
        self.sensor.unwrap_or(if self.map.is_some() {
            SensorKind::LineOfSight
        } else {
            SensorKind::Disc
        })
    }

    /// The cells the scenario uses: its own, else geodesic where it has walls and convex
    /// where it has none.
    pub fn cell_kind(&self) -> CellKind {
        self.partition.unwrap_or(if self.map.is_some() {
            CellKind::Geodesic
        } else {
            CellKind::Convex
        })
    }

    /// The preset called `name` (see [`PRESETS`]).
    pub fn preset(name: &str) -> Result<Scenario> {
        let paper_density = || Density::GaussianMixture {
            centres: PAPER_CENTRES
                .iter()
                .map(|c| Vec2::new(c[0], c[1]))
                .collect(),
            sigma: 3.0,
            scale: 3.0,
        };
        let starts = |points: &[[f64; 2]]| -> Vec<RobotStart> {
            points
                .iter()
                .map(|p| RobotStart {
                    position: Vec2::new(p[0], p[1]),
                    heading: DEFAULT_HEADING,
                })
                .collect()
        };
        let mut s = match name {
            "paper-fig3" => {
                let mut s = Scenario::paper_defaults(
                    name,
                    &[[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0]],
                    Density::GaussianMixture {
                        centres: vec![Vec2::new(1.0, 3.0), Vec2::new(3.0, 1.0)],
                        sigma: 1.0,
                        scale: 1.0,
                    },
                );
                s.resolution = 0.1;
                s.vision_radius = 1.0;
                s.controller.speed = 0.1;
                s.robots = starts(&[[2.0, 2.0]]);
                s
            }
            "paper-fig6" => {
                let mut s = Scenario::paper_defaults(name, &PAPER_REGION, paper_density());
                s.robots = starts(&[[10.0, 9.0]]);
                s
            }
            "paper-fig7" => {
                let mut s = Scenario::paper_defaults(name, &PAPER_REGION, paper_density());
                s.robots = starts(&PAPER_STARTS);
                s
            }
            "paper-fig7f" => {
                let mut s = Scenario::paper_defaults(name, &PAPER_REGION, Density::Uniform);
                s.robots = starts(&PAPER_STARTS);
                s
            }
            _ if MAP_PRESETS.iter().any(|p| p.name == name) => Scenario::map_preset(name)?,
            _ => {
                return Err(Error::UnknownPreset {
                    name: name.to_string(),
                    known: PRESETS.iter().map(|p| p.0).collect::<Vec<_>>().join(", "),
                })
            }
        };
        s.name = name.to_string();
        Ok(s)
    }

    /// A preset of [`MAP_PRESETS`].
    fn map_preset(name: &str) -> Result<Scenario> {
        let p = MAP_PRESETS
            .iter()
            .find(|p| p.name == name)
            .ok_or_else(|| Error::param("name", format!("no map preset {name:?}")))?;
        let map = ScenarioMap::builtin(p.map)?;
        let (lo, hi) = map.map.bounds();
        let anchor = Vec2::new(
            lo.x + p.at[0] * (hi.x - lo.x),
            lo.y + p.at[1] * (hi.y - lo.y),
        );
        let ground = map.largest_free_component();
        let team = walls::team_near(&map.map, &ground, anchor, p.robots, 3.0)?;
        let resolution = map.map.spec().resolution;
        let mut s = Scenario::on_map(name, map);
        s.vision_radius = p.vision_radius;
        s.controller.speed = p.speed;
        s.max_iterations = p.max_iterations;
        s.stall_iterations = MAP_STALL_ITERATIONS;
        s.controller.robot_radius = resolution / RADII_PER_CELL;
        s.robots = team
            .into_iter()
            .map(|position| RobotStart {
                position,
                heading: DEFAULT_HEADING,
            })
            .collect();
        Ok(s)
    }

    /// Checks the whole scenario; returns the validated region and grid geometry.
    pub fn validate(&self) -> Result<(ConvexRegion, GridSpec)> {
        let region = ConvexRegion::new(&self.region)?;
        positive("vision_radius", self.vision_radius)?;
        self.controller.validate()?;
        self.planner_params.validate()?;
        crate::grid::check_offset(self.grid_offset)?;
        let spec = match &self.map {
            None => GridSpec::covering_shifted(&region, self.resolution, self.grid_offset)?,
            Some(_) if self.grid_offset != [0.0, 0.0] => {
                return Err(Error::param(
                    "grid_offset",
                    "shifts a region's own grid; a map or obstacle polygons bring theirs: \
                     leave grid_offset out",
                ))
            }
            Some(m) => self.validate_map(m)?,
        };
        self.density.validate_for(&spec)?;
        if self.robots.is_empty() {
            return Err(Error::param("robots", "needs at least one robot"));
        }
        let positions: Vec<Vec2> = self.robots.iter().map(|r| r.position).collect();
        let headings: Vec<f64> = self.robots.iter().map(|r| r.heading).collect();
        validate_robots(&region, &positions, &headings).map_err(|e| match e {
            Error::InvalidParameter { name, reason } => Error::InvalidParameter {
                name: if name == "positions" {
                    "robots.position".into()
                } else {
                    "robots.heading".into()
                },
                reason,
            },
            other => other,
        })?;
        if let Some(m) = &self.map {
            m.check_starts(&positions)?;
        }
        if self.stall_iterations == 0 {
            return Err(Error::param("stall_iterations", "must be at least 1"));
        }
        // A document stores counts as TOML integers (i64).
        for (name, value) in [
            ("max_iterations", self.max_iterations),
            ("stall_iterations", self.stall_iterations),
        ] {
            if i64::try_from(value).is_err() {
                return Err(Error::param(
                    name,
                    format!("must be at most 2**63 - 1, got {value}"),
                ));
            }
        }
        Ok((region, spec))
    }

    /// A scenario on `map` with the paper's parameters and no robots yet: region the map's
    /// rectangle, resolution its cell size (for obstacle polygons, use
    /// [`ScenarioMap::obstacles`] and set `region` and `resolution` to theirs).
    pub fn on_map(name: &str, map: ScenarioMap) -> Scenario {
        let mut s = Scenario::paper_defaults(name, &map.map_rectangle(), Density::Uniform);
        s.resolution = map.map.spec().resolution;
        s.map = Some(map);
        s
    }

    /// Checks the map against the region, resolution and cell kind; returns its grid.
    fn validate_map(&self, m: &ScenarioMap) -> Result<GridSpec> {
        if self.partition == Some(CellKind::Convex) {
            return Err(Error::param(
                "partition",
                "\"convex\" cells ignore walls, and this scenario has a map: use \"geodesic\" \
                 (its cells are the convex ones where nothing is in the way)",
            ));
        }
        let spec = *m.map.spec();
        if m.in_region() {
            let covering = GridSpec::covering(&ConvexRegion::new(&self.region)?, self.resolution)?;
            if covering != spec {
                return Err(Error::param(
                    "obstacles",
                    "were rasterised for another region or resolution",
                ));
            }
            return Ok(spec);
        }
        if self.resolution != spec.resolution {
            return Err(Error::param(
                "resolution",
                format!(
                    "the map has {} m cells, not {} m: leave resolution out (a map sets it), or \
                     downsample the map (Map.downsample) to coarser cells",
                    spec.resolution, self.resolution
                ),
            ));
        }
        if self.region != m.map_rectangle() {
            return Err(Error::param(
                "region",
                "a scenario on a map of its own has the map's rectangle as its region: leave \
                 region out (or give obstacles to put walls inside a region)",
            ));
        }
        Ok(spec)
    }

    /// The density phi at each of `points` (metres), exactly as the engine weighs a frontier
    /// cell whose centre is that point. A grid density answers with the value of the map
    /// cell containing the point (a point on the grid's far edge belongs to the last cell);
    /// a point outside the map grid, or not finite, is an error naming `points`.
    pub fn density_at(&self, points: &[Vec2]) -> Result<Vec<f64>> {
        if let Some(k) = points
            .iter()
            .position(|p| !(p.x.is_finite() && p.y.is_finite()))
        {
            return Err(Error::param("points", format!("point {k} is not finite")));
        }
        let Density::Grid { .. } = self.density else {
            return Ok(points.iter().map(|&q| self.density.at_point(q)).collect());
        };
        let (_, spec) = self.validate()?;
        let cell = |v: f64, n: usize| -> Option<usize> {
            // The far edge (v == n) belongs to the last cell.
            (v >= 0.0 && v <= n as f64).then(|| (v as usize).min(n - 1))
        };
        points
            .iter()
            .enumerate()
            .map(|(k, &q)| {
                let ix = cell((q.x - spec.origin.x) / spec.resolution, spec.nx);
                let iy = cell((q.y - spec.origin.y) / spec.resolution, spec.ny);
                match (ix, iy) {
                    (Some(ix), Some(iy)) => Ok(self.density.at_cell(q, iy * spec.nx + ix)),
                    _ => Err(Error::param(
                        "points",
                        format!(
                            "point {k} ({}, {}) lies outside the map grid [{}, {}] x [{}, {}] \
                             of the grid density",
                            q.x,
                            q.y,
                            spec.origin.x,
                            spec.origin.x + spec.nx as f64 * spec.resolution,
                            spec.origin.y,
                            spec.origin.y + spec.ny as f64 * spec.resolution
                        ),
                    )),
                }
            })
            .collect()
    }

    /// The same scenario with `count` robots at random start positions drawn from `seed`:
    /// uniform in the region, at least `min_separation` metres apart, headings uniform in
    /// (-π, π]. The same seed gives the same positions on every machine.
    ///
    /// A count that cannot fit `min_separation` apart (more than Groemer's bound for the
    /// region, [`max_points_apart`]) is refused at once; otherwise the draws stop, with an
    /// error, after `1000 * count + 1000` of them, or sooner when the rate of success of
    /// the last [`RANDOM_STARTS_POLL`] draws shows that the draws left cannot place the
    /// robots still missing.
    pub fn with_random_starts(
        &self,
        count: usize,
        seed: u64,
        min_separation: f64,
    ) -> Result<Scenario> {
        let placed =
            self.with_random_starts_cancellable(count, seed, min_separation, &mut || false)?;
        // Never cancelled, so always placed.
        placed.ok_or_else(|| Error::param("count", "random placement cancelled"))
    }

    /// [`Scenario::with_random_starts`], asking `cancelled` every
    /// [`RANDOM_STARTS_POLL`] draws whether to stop: `Ok(None)` when it said yes.
    pub fn with_random_starts_cancellable(
        &self,
        count: usize,
        seed: u64,
        min_separation: f64,
        cancelled: &mut dyn FnMut() -> bool,
    ) -> Result<Option<Scenario>> {
        if count == 0 {
            return Err(Error::param("robots", "needs at least one robot"));
        }
        if !(min_separation.is_finite() && min_separation >= 0.0) {
            return Err(Error::param(
                "min_separation",
                format!("must be finite and >= 0, got {min_separation}"),
            ));
        }
        if count > MAX_RANDOM_ROBOTS {
            return Err(Error::param(
                "count",
                format!("at most {MAX_RANDOM_ROBOTS} random robots, got {count}"),
            ));
        }
        let region = ConvexRegion::new(&self.region)?;
        // On a map: uniform over the ground cells (the free cells reachable from the
        // current starts, or the largest free component without any), a disc of the robot
        // radius clear of every other cell.
        let ground = match &self.map {
            Some(m) => Some(GroundSampler::new(
                m,
                &self.robots,
                self.controller.robot_radius,
            )?),
            None => None,
        };
        if min_separation > 0.0 && ground.is_none() {
            let most = max_points_apart(&region, min_separation);
            if count as f64 > most {
                return Err(Error::param(
                    "min_separation",
                    format!(
                        "{count} robots cannot be {min_separation} m apart in the region: at \
                         most {} points fit that far apart in it",
                        most.floor()
                    ),
                ));
            }
        }
        let (lo, hi) = region.bounding_box();
        let mut rng = SplitMix64::new(seed);
        // Never closer than the partition accepts (crate::partition::MIN_SEPARATION).
        let sep = min_separation
            .max(crate::partition::MIN_SEPARATION * (hi - lo).norm())
            .max(1e-9);
        let mut placed = Buckets::new(lo, hi, sep, count);
        let mut robots: Vec<RobotStart> = Vec::new();
        let attempts = 1000 * count + 1000;
        let mut used = 0usize;
        let mut placed_at_poll = 0usize;
        while robots.len() < count && used < attempts {
            if used % RANDOM_STARTS_POLL == 0 && used > 0 {
                if cancelled() {
                    return Ok(None);
                }
                if !can_still_place(
                    robots.len() - placed_at_poll,
                    count - robots.len(),
                    attempts - used,
                ) {
                    break; // the same failure as at the end of the draws, sooner
                }
                placed_at_poll = robots.len();
            }
            used += 1;
            let (u, v) = (rng.next_f64(), rng.next_f64());
            let p = match &ground {
                None => Vec2::new(lo.x + u * (hi.x - lo.x), lo.y + v * (hi.y - lo.y)),
                Some(g) => g.point(u, v),
            };
            let heading = std::f64::consts::PI * (1.0 - 2.0 * rng.next_f64());
            let inside = match &ground {
                None => region.contains(p),
                Some(g) => g.clear(p),
            };
            if !inside {
                continue;
            }
            if placed.clear_of(p) {
                placed.insert(p);
                robots.push(RobotStart {
                    position: p,
                    heading,
                });
            }
        }
        if robots.len() < count {
            return Err(Error::param(
                "min_separation",
                format!(
                    "could not place {count} robots {min_separation} m apart in the region \
                     (placed {} in {used} random draws)",
                    robots.len()
                ),
            ));
        }
        let mut s = self.clone();
        s.robots = robots;
        Ok(Some(s))
    }

    /// Reads a scenario from TOML text and validates it.
    ///
    /// Text that is not TOML is [`Error::InvalidScenario`]; a document that does not fit the
    /// schema, or a value out of its domain, is [`Error::InvalidParameter`] named by its key
    /// path (`robots.position`), as from every other entry point (see [`schema`]).
    pub fn from_toml_str(text: &str) -> Result<Scenario> {
        Scenario::from_toml_str_in(text, None)
    }

    /// [`Scenario::from_toml_str`], with a relative map file path taken from `base` (the
    /// scenario file's folder) rather than the working directory.
    pub fn from_toml_str_in(text: &str, base: Option<&std::path::Path>) -> Result<Scenario> {
        Scenario::from_toml_text(text, base, None)
    }

    /// Reads TOML `text`; a mistake is placed at `file:line:column` when the text came from
    /// `file`, else at `line L, column C`.
    fn from_toml_text(
        text: &str,
        base: Option<&std::path::Path>,
        file: Option<&std::path::Path>,
    ) -> Result<Scenario> {
        let place = |at: usize| place_of(text, at, file);
        let document =
            toml::Deserializer::parse(text).map_err(|e| scenario_error(&e, text, &place))?;
        schema::read_in(
            document,
            |e: &toml::de::Error| (e.message().to_string(), e.span().map(|s| place(s.start))),
            base,
        )
    }

    /// Reads and validates the scenario file at `path`: a regular file (a folder, a pipe
    /// or a device is refused before it is opened, so reading never blocks) of at most
    /// [`MAX_SCENARIO_FILE_BYTES`].
    pub fn from_toml_file(path: &std::path::Path) -> Result<Scenario> {
        let io = |reason: String| Error::Io {
            path: path.display().to_string(),
            reason,
        };
        let bytes =
            read_regular_file(path, MAX_SCENARIO_FILE_BYTES, "a scenario file").map_err(io)?;
        let text = String::from_utf8(bytes).map_err(|e| io(format!("is not UTF-8 text ({e})")))?;
        Scenario::from_toml_text(&text, path.parent(), Some(path))
    }

    /// The scenario as TOML text; [`Scenario::from_toml_str`] reads it back identical.
    pub fn to_toml_string(&self) -> String {
        schema::to_toml_string(self)
    }

    /// The corners in one order for every listing of the same polygon: counter-clockwise
    /// (reversed where they wind clockwise, by the shoelace sign, as [`ConvexRegion::new`]
    /// takes them), starting at the lowest corner (least x, then least y). A region listed
    /// clockwise, or from another corner, is the same region.
    fn corners_canonical(&self) -> Vec<[f64; 2]> {
        let mut corners = self.corners_ccw();
        let first = lowest_index(corners.iter().map(|c| (c[0], c[1])));
        corners.rotate_left(first);
        corners
    }

    /// The corners in counter-clockwise order: as given, or reversed where they wind
    /// clockwise (shoelace sign), as [`ConvexRegion::new`] takes them.
    fn corners_ccw(&self) -> Vec<[f64; 2]> {
        let n = self.region.len();
        let twice_area: f64 = (0..n)
            .map(|k| {
                let (a, b) = (self.region[k], self.region[(k + 1) % n]);
                a[0] * b[1] - b[0] * a[1]
            })
            .sum();
        let mut corners = self.region.clone();
        if twice_area < 0.0 {
            corners.reverse();
        }
        corners
    }

    /// Feeds every field to `state`, consistently with `==`: equal scenarios hash alike (the
    /// two zeros of a float hash as one, as they compare equal; a region hashes in its
    /// canonical order, [`Scenario::corners_canonical`]).
    pub fn hash_into<H: Hasher>(&self, state: &mut H) {
        // Destructured, so that a new field cannot be forgotten here.
        let Scenario {
            name,
            region,
            density,
            robots,
            resolution,
            vision_radius,
            controller,
            neighbourhood,
            max_iterations,
            stall_iterations,
            map,
            sensor,
            partition,
            paths,
            planner,
            planner_params,
            record_overlap,
            grid_offset,
            sensing_rule,
        } = self;
        let ControllerParams {
            theta,
            sigma,
            speed,
            heading_mode,
            stay_in_cell,
            robot_radius,
        } = controller;
        let f = |x: f64| if x == 0.0 { 0u64 } else { x.to_bits() };
        name.hash(state);
        region.len().hash(state);
        for c in self.corners_canonical() {
            (f(c[0]), f(c[1])).hash(state);
        }
        density.kind().hash(state);
        match density {
            Density::Uniform => {}
            Density::GaussianMixture {
                centres,
                sigma,
                scale,
            } => {
                centres.len().hash(state);
                for c in centres {
                    (f(c.x), f(c.y)).hash(state);
                }
                (f(*sigma), f(*scale)).hash(state);
            }
            Density::Grid { values, ny, nx } => {
                (ny, nx).hash(state);
                for &v in values {
                    f(v).hash(state);
                }
            }
        }
        robots.len().hash(state);
        for r in robots {
            (f(r.position.x), f(r.position.y), f(r.heading)).hash(state);
        }
        for x in [
            *resolution,
            *vision_radius,
            *theta,
            *sigma,
            *speed,
            *robot_radius,
        ] {
            f(x).hash(state);
        }
        heading_mode.name().hash(state);
        stay_in_cell.hash(state);
        neighbourhood.size().hash(state);
        (max_iterations, stall_iterations).hash(state);
        sensor.hash(state);
        partition.hash(state);
        paths.hash(state);
        planner.hash(state);
        record_overlap.hash(state);
        for x in grid_offset {
            f(*x).hash(state);
        }
        sensing_rule.hash(state);
        let PlannerParams {
            nearest_frontier: nf,
            utility,
            random_walk: rw,
        } = planner_params;
        for x in [
            nf.potential_scale,
            nf.gain_scale,
            nf.min_frontier_size,
            utility.beta,
        ] {
            f(x).hash(state);
        }
        (nf.progress_iterations, rw.seed, rw.min_hold, rw.max_hold).hash(state);
        if let Some(m) = map {
            match &m.source {
                MapSource::Builtin(name) => ("builtin", name).hash(state),
                MapSource::Ros(path) => ("ros", path).hash(state),
                MapSource::Image {
                    path,
                    resolution,
                    origin,
                } => ("image", path, f(*resolution), f(origin[0]), f(origin[1])).hash(state),
                MapSource::Obstacles(polygons) => {
                    ("obstacles", polygons.len()).hash(state);
                    for p in polygons {
                        p.len().hash(state);
                        for c in p {
                            (f(c[0]), f(c[1])).hash(state);
                        }
                    }
                }
                MapSource::Inline => "inline".hash(state),
            }
            let spec = m.map.spec();
            (f(spec.origin.x), f(spec.origin.y), m.map.checksum()).hash(state);
        }
    }
}

/// Random points on the ground of a map (see [`Scenario::with_random_starts`]).
struct GroundSampler {
    spec: GridSpec,
    cells: Vec<u32>,
    ground: Vec<bool>,
    radius: f64,
}

impl GroundSampler {
    fn new(m: &ScenarioMap, robots: &[RobotStart], radius: f64) -> Result<GroundSampler> {
        let starts: Vec<Vec2> = robots.iter().map(|r| r.position).collect();
        let cells = if starts.is_empty() {
            m.largest_free_component()
        } else {
            m.ground(&starts)?
        };
        if cells.is_empty() {
            return Err(Error::param("map", "has no free cell to start in"));
        }
        let spec = *m.map.spec();
        let mut ground = vec![false; spec.len()];
        for &k in &cells {
            ground[k as usize] = true;
        }
        Ok(GroundSampler {
            spec,
            cells,
            ground,
            radius,
        })
    }

    /// The point of the ground that `u` and `v` in [0, 1) pick: `u` the cell (its integer
    /// part of `u * cells`) and the x within it (the fraction), `v` the y.
    fn point(&self, u: f64, v: f64) -> Vec2 {
        let scaled = u * self.cells.len() as f64;
        let k = (scaled as usize).min(self.cells.len() - 1);
        let fx = (scaled - k as f64).clamp(0.0, 1.0);
        let cell = self.cells[k] as usize;
        let s = &self.spec;
        let (ix, iy) = (cell % s.nx, cell / s.nx);
        Vec2::new(
            s.origin.x + (ix as f64 + fx) * s.resolution,
            s.origin.y + (iy as f64 + v) * s.resolution,
        )
    }

    /// Whether the robot's disc at `p` covers ground cells only (its own cell is one).
    fn clear(&self, p: Vec2) -> bool {
        let s = &self.spec;
        let r = self.radius;
        if r == 0.0 {
            return true;
        }
        let span = |v: f64, o: f64| ((v - o) / s.resolution).floor();
        let (x0, x1) = (span(p.x - r, s.origin.x), span(p.x + r, s.origin.x));
        let (y0, y1) = (span(p.y - r, s.origin.y), span(p.y + r, s.origin.y));
        for iy in y0 as i64..=y1 as i64 {
            for ix in x0 as i64..=x1 as i64 {
                let lo = s.origin + Vec2::new(ix as f64, iy as f64) * s.resolution;
                let q = Vec2::new(
                    p.x.clamp(lo.x, lo.x + s.resolution),
                    p.y.clamp(lo.y, lo.y + s.resolution),
                );
                if (q - p).norm_squared() >= r * r {
                    continue; // the disc misses this cell
                }
                let inside = ix >= 0 && iy >= 0 && (ix as usize) < s.nx && (iy as usize) < s.ny;
                if !inside || !self.ground[iy as usize * s.nx + ix as usize] {
                    return false;
                }
            }
        }
        true
    }
}

impl PartialEq for Scenario {
    fn eq(&self, other: &Self) -> bool {
        // Destructured, so that a new field cannot be forgotten here.
        let Scenario {
            name,
            region,
            density,
            robots,
            resolution,
            vision_radius,
            controller,
            neighbourhood,
            max_iterations,
            stall_iterations,
            map,
            sensor,
            partition,
            paths,
            planner,
            planner_params,
            record_overlap,
            grid_offset,
            sensing_rule,
        } = self;
        let same_region =
            *region == other.region || self.corners_canonical() == other.corners_canonical();
        same_region
            && *name == other.name
            && *density == other.density
            && *robots == other.robots
            && *resolution == other.resolution
            && *vision_radius == other.vision_radius
            && *controller == other.controller
            && *neighbourhood == other.neighbourhood
            && *max_iterations == other.max_iterations
            && *stall_iterations == other.stall_iterations
            && *map == other.map
            && *sensor == other.sensor
            && *partition == other.partition
            && *paths == other.paths
            && *planner == other.planner
            && *planner_params == other.planner_params
            && *record_overlap == other.record_overlap
            && *grid_offset == other.grid_offset
            && *sensing_rule == other.sensing_rule
    }
}

/// Why reading a file failed, in words (the system's message without its "(os error N)").
fn io_reason(e: &std::io::Error) -> String {
    match e.kind() {
        std::io::ErrorKind::NotFound => "no such file".to_string(),
        std::io::ErrorKind::PermissionDenied => "permission denied".to_string(),
        _ => {
            let text = e.to_string();
            match text.rfind(" (os error ") {
                Some(k) if text.ends_with(')') => text[..k].to_string(),
                _ => text,
            }
        }
    }
}

/// What a file that is not a regular file is, for a message.
fn file_kind(meta: &std::fs::Metadata) -> &'static str {
    let t = meta.file_type();
    if t.is_dir() {
        return "a folder";
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a named pipe";
        }
        if t.is_char_device() || t.is_block_device() {
            return "a device";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    "something other than a regular file"
}

/// The bytes of the file at `path`, `what` (e.g. "a scenario file"): a regular file (a
/// folder, a pipe or a device is refused before it is opened, so reading never blocks nor
/// runs on without end) of at most `limit` bytes. The error is the reason, for the
/// caller's [`Error::Io`].
pub(crate) fn read_regular_file(
    path: &std::path::Path,
    limit: u64,
    what: &str,
) -> std::result::Result<Vec<u8>, String> {
    use std::io::Read;
    let too_large = |bytes: u64| {
        if limit >= 1 << 30 {
            format!(
                "has {bytes} bytes, more than the {} GiB {what} may have",
                limit >> 30
            )
        } else {
            format!(
                "has {bytes} bytes, more than the {} MiB {what} may have",
                limit >> 20
            )
        }
    };
    let regular = |meta: &std::fs::Metadata| -> std::result::Result<(), String> {
        if !meta.is_file() {
            return Err(format!(
                "is {}, not {what} (a regular file)",
                file_kind(meta)
            ));
        }
        if meta.len() > limit {
            return Err(too_large(meta.len()));
        }
        Ok(())
    };
    regular(&std::fs::metadata(path).map_err(|e| io_reason(&e))?)?;
    let file = std::fs::File::open(path).map_err(|e| io_reason(&e))?;
    // What was opened, in case the path changed since it was looked at.
    regular(&file.metadata().map_err(|e| io_reason(&e))?)?;
    let mut bytes = Vec::new();
    file.take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| io_reason(&e))?;
    if bytes.len() as u64 > limit {
        return Err(too_large(bytes.len() as u64));
    }
    Ok(bytes)
}

/// The robots placed so far by [`Scenario::with_random_starts`], by square bucket of side
/// `sep`: a new one need only be compared with the robots in the 3 x 3 buckets around it
/// (the same test as against all of them). The buckets are a flat grid over the region's
/// bounding box when it has few enough of them, a hash map otherwise (a tiny separation).
struct Buckets {
    lo: Vec2,
    sep: f64,
    /// Columns, rows and the first robot of each bucket of the flat grid (or none).
    flat: Option<(i64, i64, Vec<u32>)>,
    /// The first robot of each bucket outside the flat grid.
    map: std::collections::HashMap<(i64, i64), u32>,
    /// The next robot in the same bucket, by robot.
    next: Vec<u32>,
    points: Vec<Vec2>,
}

const NO_ROBOT: u32 = u32::MAX;

impl Buckets {
    fn new(lo: Vec2, hi: Vec2, sep: f64, count: usize) -> Buckets {
        let nx = ((hi.x - lo.x) / sep).floor() + 1.0;
        let ny = ((hi.y - lo.y) / sep).floor() + 1.0;
        let most = (4.0 * count as f64).clamp(65_536.0, 16_777_216.0);
        let flat = (nx * ny <= most).then(|| {
            let (nx, ny) = (nx as i64, ny as i64);
            (nx, ny, vec![NO_ROBOT; (nx * ny) as usize])
        });
        Buckets {
            lo,
            sep,
            flat,
            map: Default::default(),
            next: Vec::new(),
            points: Vec::new(),
        }
    }

    fn key(&self, p: Vec2) -> (i64, i64) {
        (
            ((p.x - self.lo.x) / self.sep).floor() as i64,
            ((p.y - self.lo.y) / self.sep).floor() as i64,
        )
    }

    /// Where the flat grid holds bucket (bx, by), if it does.
    fn cell(&self, bx: i64, by: i64) -> Option<usize> {
        let (nx, ny, _) = self.flat.as_ref()?;
        ((0..*nx).contains(&bx) && (0..*ny).contains(&by)).then(|| (by * nx + bx) as usize)
    }

    fn first(&self, bx: i64, by: i64) -> u32 {
        match (self.cell(bx, by), &self.flat) {
            (Some(k), Some((_, _, heads))) => heads[k],
            _ => self.map.get(&(bx, by)).copied().unwrap_or(NO_ROBOT),
        }
    }

    /// Whether `p` is at least `sep` from every robot placed.
    fn clear_of(&self, p: Vec2) -> bool {
        let (bx, by) = self.key(p);
        (-1..=1).all(|dx| {
            (-1..=1).all(|dy| {
                let mut k = self.first(bx + dx, by + dy);
                while k != NO_ROBOT {
                    if (self.points[k as usize] - p).norm() < self.sep {
                        return false;
                    }
                    k = self.next[k as usize];
                }
                true
            })
        })
    }

    fn insert(&mut self, p: Vec2) {
        let index = self.points.len() as u32; // at most MAX_RANDOM_ROBOTS
        let (bx, by) = self.key(p);
        let head = match (self.cell(bx, by), self.flat.as_mut()) {
            (Some(k), Some((_, _, heads))) => &mut heads[k],
            _ => self.map.entry((bx, by)).or_insert(NO_ROBOT),
        };
        self.next.push(*head);
        *head = index;
        self.points.push(p);
    }
}

/// Whether random draws can still place `missing` robots in `left` draws, after `placed`
/// of the last [`RANDOM_STARTS_POLL`] succeeded. A draw succeeds when it falls in the
/// region, clear of the robots placed: that room only shrinks as robots are added, so the
/// chance of success never rises above its rate in the last draws. Judged generously (an
/// upper bound of that rate, three standard deviations of luck), so that a placement the
/// draws left could finish is never given up on.
fn can_still_place(placed: usize, missing: usize, left: usize) -> bool {
    let placed = placed as f64;
    let rate = (placed + 1.0 + 3.0 * (placed + 1.0).sqrt()) / RANDOM_STARTS_POLL as f64;
    let expected = rate.min(1.0) * left as f64;
    missing as f64 <= expected + 3.0 * expected.sqrt() + 1.0
}

/// The 1-based line and column (in characters) of byte `at` of `text`.
fn line_and_column(text: &str, at: usize) -> (usize, usize) {
    let at = (0..=at.min(text.len()))
        .rev()
        .find(|&k| text.is_char_boundary(k))
        .unwrap_or(0);
    let before = &text[..at];
    let line_start = before.rfind('\n').map_or(0, |k| k + 1);
    (
        before.matches('\n').count() + 1,
        before[line_start..].chars().count() + 1,
    )
}

/// Where byte `at` of `text` is, for a message: `file:line:column` (the form editors and
/// terminals jump to) when the text came from `file`, else `line L, column C`.
fn place_of(text: &str, at: usize, file: Option<&std::path::Path>) -> String {
    let (line, column) = line_and_column(text, at);
    match file {
        Some(f) => format!("{}:{line}:{column}", f.display()),
        None => format!("line {line}, column {column}"),
    }
}

/// A TOML syntax error: text that is not a TOML document at all.
fn scenario_error(e: &toml::de::Error, text: &str, place: &dyn Fn(usize) -> String) -> Error {
    let reason = match e.span() {
        Some(span) => format!("{} ({})", e.message(), place(span.start)),
        None => e.message().to_string(),
    };
    Error::InvalidScenario {
        key: error_key(e.span().map(|s| s.start), text),
        reason,
    }
}

/// The key a TOML syntax error is about: the key of the line the error points at, prefixed
/// with its table (`robots.position`).
fn error_key(at: Option<usize>, text: &str) -> String {
    let key = error_key_raw(at, text);
    if key.is_empty() {
        "<document>".to_string()
    } else {
        key
    }
}

fn error_key_raw(at: Option<usize>, text: &str) -> String {
    let table_and_line = at.filter(|&a| a <= text.len()).map(|a| {
        let before = &text[..a];
        let line_start = before.rfind('\n').map_or(0, |k| k + 1);
        let line_end = text[a..].find('\n').map_or(text.len(), |k| a + k);
        let line = text[line_start..line_end].trim();
        let table = before[..line_start]
            .lines()
            .rev()
            .map(str::trim)
            .find(|l| l.starts_with('['))
            .map(|l| l.trim_matches(|c| c == '[' || c == ']').trim().to_string());
        (table, line.to_string())
    });
    let prefixed = |key: &str| match table_and_line.as_ref().and_then(|t| t.0.as_ref()) {
        Some(table) if !table.is_empty() => format!("{table}.{key}"),
        _ => key.to_string(),
    };
    match &table_and_line {
        Some((_, line)) if line.contains('=') && !line.starts_with('=') => {
            let key = line
                .split('=')
                .next()
                .unwrap_or("")
                .trim()
                .trim_matches('"');
            prefixed(key)
        }
        Some((_, line)) if line.starts_with('[') => line
            .trim_matches(|c| c == '[' || c == ']')
            .trim()
            .to_string(),
        _ => "<document>".to_string(),
    }
}

impl Scenario {
    /// The paper's time-optimal exploration rate `2 N v r / A`, cells per iteration: N
    /// robots each sweeping a fresh strip of width `2 r` (vision radius) a distance `v`
    /// (speed) per iteration, over cells of area `A` (resolution squared). 50 for Fig. 7.
    pub fn time_optimal_rate(&self) -> f64 {
        // In cells: a strip `2 r / res` cells wide advancing `v / res` cells. Dividing each
        // length by the resolution (not the product by its square) keeps decimal settings
        // exact: 50.0 for Fig. 7, not 49.99999999999999.
        let cells = |metres: f64| metres / self.resolution;
        2.0 * self.robots.len() as f64 * cells(self.controller.speed) * cells(self.vision_radius)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_preset_round_trips_through_toml() {
        for (name, _) in PRESETS {
            let s = Scenario::preset(name).unwrap();
            s.validate().unwrap();
            let text = s.to_toml_string();
            let back = Scenario::from_toml_str(&text).unwrap();
            assert_eq!(back, s, "{name}:\n{text}");
        }
    }

    /// The key path of a schema error (a parameter error) or of a syntax error.
    fn key_of(text: &str) -> String {
        match Scenario::from_toml_str(text).unwrap_err() {
            Error::InvalidParameter { name, .. } => name,
            Error::InvalidScenario { key, .. } => format!("syntax: {key}"),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn missing_key_is_a_parameter_error_named_by_the_key() {
        let err = Scenario::from_toml_str("region = [[0,0],[1,0],[0,1]]\n").unwrap_err();
        assert_eq!(
            err,
            Error::param("robots", "is required"),
            "the same error as a dict without robots"
        );
    }

    #[test]
    fn text_that_is_not_toml_is_a_scenario_error_naming_its_line_key() {
        assert_eq!(key_of("theta = \nregion = []\n"), "syntax: theta");
        assert_eq!(key_of("region = [[0, 0], [1, 0]\n"), "syntax: region");
    }

    #[test]
    fn omitted_keys_take_the_paper_defaults() {
        let s =
            Scenario::from_toml_str("region = [[0,0],[4,0],[0,4]]\nrobots = [[1, 1]]\n").unwrap();
        let mut expected =
            Scenario::paper_defaults("", &[[0.0, 0.0], [4.0, 0.0], [0.0, 4.0]], Density::Uniform);
        expected.robots = vec![RobotStart {
            position: Vec2::new(1.0, 1.0),
            heading: DEFAULT_HEADING,
        }];
        assert_eq!(s, expected);
        assert_eq!(s.controller, ControllerParams::default());
        let d = schema::defaults();
        assert_eq!(d["theta"].as_float(), Some(0.5));
        assert_eq!(d["max_iterations"].as_integer(), Some(1000));
        assert_eq!(d["density"]["kind"].as_str(), Some("uniform"));
        assert!(d.get("region").is_none() && d.get("robots").is_none());
    }

    #[test]
    fn robots_as_points_headings_and_density_shorthands_are_read() {
        let text = "region = [[0,0],[4,0],[4,4],[0,4]]\nrobots = [[1, 1], [3, 3]]\n\
                    headings = [0.5, -0.5]\nresolution = 2.0\ndensity = [[1, 2], [3, 4]]\n";
        let s = Scenario::from_toml_str(text).unwrap();
        assert_eq!(s.robots[1].position, Vec2::new(3.0, 3.0));
        assert_eq!((s.robots[0].heading, s.robots[1].heading), (0.5, -0.5));
        assert_eq!(
            s.density,
            Density::Grid {
                values: vec![1.0, 2.0, 3.0, 4.0],
                ny: 2,
                nx: 2
            }
        );
        let back = Scenario::from_toml_str(&s.to_toml_string()).unwrap();
        assert_eq!(back, s);
        let uniform = text.replace("density = [[1, 2], [3, 4]]", "density = \"uniform\"");
        assert_eq!(
            Scenario::from_toml_str(&uniform).unwrap().density,
            Density::Uniform
        );
        assert_eq!(
            key_of(&text.replace("[0.5, -0.5]", "[0.5]")),
            "headings",
            "one heading for two robots"
        );
        assert_eq!(
            key_of(&text.replace("[[1, 2], [3, 4]]", "[[1, 2], [3]]")),
            "density.values",
            "ragged rows"
        );
    }

    #[test]
    fn density_keys_are_checked_per_kind() {
        let base = "region = [[0,0],[4,0],[0,4]]\nrobots = [[1, 1]]\n[density]\n";
        let mixture = format!("{base}kind = \"gaussian_mixture\"\ncentres = [[1, 1]]\n");
        assert_eq!(key_of(&mixture), "density.sigma");
        assert_eq!(
            key_of(&format!("{mixture}sigma = 1\nvalues = [[1]]\n")),
            "density.values"
        );
        assert_eq!(
            key_of(&format!("{base}kind = \"uniform\"\nsigma = 1\n")),
            "density.sigma"
        );
        assert_eq!(key_of(&format!("{base}sigma = 1\n")), "density.kind");
        assert_eq!(
            key_of(&format!("{base}kind = \"grid\"\n")),
            "density.values"
        );
        let s = Scenario::from_toml_str(&format!("{mixture}sigma = 2\n")).unwrap();
        assert_eq!(
            s.density,
            Density::GaussianMixture {
                centres: vec![Vec2::new(1.0, 1.0)],
                sigma: 2.0,
                scale: DEFAULT_DENSITY_SCALE
            }
        );
    }

    #[test]
    fn density_at_is_the_engines_weight_of_a_cell_centre() {
        let s = Scenario::preset("paper-fig7").unwrap();
        let (_, spec) = s.validate().unwrap();
        let cells = [0, 17, 600, spec.len() - 1];
        let centres: Vec<Vec2> = cells.iter().map(|&c| spec.centre(c)).collect();
        let phi = s.density_at(&centres).unwrap();
        for (k, &c) in cells.iter().enumerate() {
            assert_eq!(phi[k].to_bits(), s.density.at_cell(centres[k], c).to_bits());
        }
        let values: Vec<f64> = (0..spec.len()).map(|k| k as f64).collect();
        let mut grid = s.clone();
        grid.density = Density::Grid {
            values,
            ny: spec.ny,
            nx: spec.nx,
        };
        let phi = grid.density_at(&centres).unwrap();
        assert_eq!(phi, cells.iter().map(|&c| c as f64).collect::<Vec<_>>());
        let far = spec.origin + Vec2::new(spec.nx as f64, spec.ny as f64) * spec.resolution;
        assert_eq!(grid.density_at(&[far]).unwrap(), [(spec.len() - 1) as f64]);
        let outside = grid.density_at(&[far + Vec2::new(0.1, 0.0)]).unwrap_err();
        assert!(matches!(outside, Error::InvalidParameter { ref name, .. } if name == "points"));
        let nan = s.density_at(&[Vec2::new(f64::NAN, 0.0)]).unwrap_err();
        assert!(matches!(nan, Error::InvalidParameter { ref name, .. } if name == "points"));
    }

    #[test]
    fn equal_scenarios_hash_alike_including_signed_zeros() {
        use std::collections::hash_map::DefaultHasher;
        let hash = |s: &Scenario| {
            let mut h = DefaultHasher::new();
            s.hash_into(&mut h);
            h.finish()
        };
        let a = Scenario::preset("paper-fig7").unwrap();
        let mut b = a.clone();
        b.robots[0].heading = -0.0;
        assert_eq!(a, b);
        assert_eq!(hash(&a), hash(&b));
        let mut c = a.clone();
        c.controller.theta = 0.6;
        assert_ne!(hash(&a), hash(&c));
    }

    #[test]
    fn counts_beyond_a_toml_integer_are_rejected() {
        let mut s = Scenario::preset("paper-fig6").unwrap();
        s.max_iterations = u64::MAX;
        assert!(
            matches!(s.validate(), Err(Error::InvalidParameter { ref name, .. }) if name == "max_iterations")
        );
    }

    #[test]
    fn unknown_key_and_bad_values_are_named() {
        let base = "region = [[0,0],[4,0],[0,4]]\n[[robots]]\nposition = [1, 1]\n";
        let err = Scenario::from_toml_str(&format!("thetaa = 1\n{base}")).unwrap_err();
        assert!(err.to_string().contains("thetaa"), "{err}");
        let err = Scenario::from_toml_str(&format!("theta = -1\n{base}")).unwrap_err();
        assert!(err.to_string().contains("`theta`"), "{err}");
        let err = Scenario::from_toml_str(&format!("heading_mode = \"best\"\n{base}")).unwrap_err();
        assert!(err.to_string().contains("heading_mode"), "{err}");
        let ok = Scenario::from_toml_str(base).unwrap();
        assert_eq!(ok.resolution, 0.4);
        assert_eq!(ok.density, Density::Uniform);
    }

    #[test]
    fn random_starts_are_seeded_inside_and_apart() {
        let base = Scenario::preset("paper-fig7").unwrap();
        let a = base.with_random_starts(5, 42, 0.4).unwrap();
        let b = base.with_random_starts(5, 42, 0.4).unwrap();
        let c = base.with_random_starts(5, 43, 0.4).unwrap();
        assert_eq!(a, b);
        assert_ne!(a.robots, c.robots);
        a.validate().unwrap();
        for (i, r) in a.robots.iter().enumerate() {
            for q in &a.robots[i + 1..] {
                assert!((r.position - q.position).norm() >= 0.4);
            }
        }
        assert!(base.with_random_starts(1000, 1, 5.0).is_err());
    }

    #[test]
    fn random_starts_that_cannot_fit_are_refused_before_any_draw() {
        let base = Scenario::preset("paper-fig7").unwrap();
        let mut draws = 0;
        let err = base
            .with_random_starts_cancellable(MAX_RANDOM_ROBOTS, 1, 0.4, &mut || {
                draws += 1;
                false
            })
            .unwrap_err();
        assert!(
            matches!(err, Error::InvalidParameter { ref name, ref reason }
                if name == "min_separation" && reason.contains("at most")),
            "{err}"
        );
        assert_eq!(draws, 0, "refused before the first poll");
        // Groemer's bound is tight enough for a hexagonal packing to reach most of it.
        let square = Scenario::paper_defaults(
            "",
            &[[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]],
            Density::Uniform,
        );
        let region = ConvexRegion::new(&square.region).unwrap();
        let bound = max_points_apart(&region, 1.0);
        assert!((135.0..137.0).contains(&bound), "{bound}");
    }

    #[test]
    fn jammed_random_starts_give_up_long_before_the_attempt_limit() {
        // 1800 robots 0.25 m apart fit in a 10 m square (Groemer: 1928) but random
        // placement jams near 1200: the draws stop once the failures in a row show that
        // the rest of the 1.8 million attempts cannot place the 600 missing.
        let mut square = Scenario::paper_defaults(
            "",
            &[[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]],
            Density::Uniform,
        );
        square.robots = vec![RobotStart {
            position: Vec2::new(5.0, 5.0),
            heading: 0.0,
        }];
        let count = 1800;
        let mut polls = 0;
        let err = square
            .with_random_starts_cancellable(count, 7, 0.25, &mut || {
                polls += 1;
                false
            })
            .unwrap_err();
        assert!(err.to_string().contains("could not place 1800"), "{err}");
        let limit = (1000 * count + 1000) / RANDOM_STARTS_POLL;
        assert!(polls < limit / 2, "{polls} polls of at most {limit}");
        // Well below the jam, the same seed places them all, as before.
        let placed = square.with_random_starts(600, 7, 0.25).unwrap();
        assert_eq!(placed.robots.len(), 600);
        placed.validate().unwrap();
    }

    #[test]
    fn random_starts_stop_when_cancelled() {
        let mut square = Scenario::paper_defaults(
            "",
            &[[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]],
            Density::Uniform,
        );
        square.robots = vec![RobotStart {
            position: Vec2::new(5.0, 5.0),
            heading: 0.0,
        }];
        let mut polls = 0;
        let placed = square
            .with_random_starts_cancellable(MAX_RANDOM_ROBOTS, 7, 0.0, &mut || {
                polls += 1;
                true
            })
            .unwrap();
        assert!(placed.is_none());
        assert_eq!(polls, 1);
    }

    #[test]
    fn scenario_files_must_be_regular_files_of_bounded_size() {
        let dir = std::env::temp_dir().join(format!("discoverage-scenario-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let io_reason = |path: &std::path::Path| match Scenario::from_toml_file(path) {
            Err(Error::Io { reason, .. }) => reason,
            other => panic!("{other:?}"),
        };
        assert!(io_reason(&dir).contains("is a folder"));
        let big = dir.join("big.toml");
        let f = std::fs::File::create(&big).unwrap();
        f.set_len(MAX_SCENARIO_FILE_BYTES + 1).unwrap(); // sparse: no disk space
        drop(f);
        assert!(io_reason(&big).contains("64 MiB"), "{}", io_reason(&big));
        let latin1 = dir.join("latin1.toml");
        std::fs::write(&latin1, b"name = \"caf\xe9\"\n").unwrap();
        assert!(io_reason(&latin1).contains("UTF-8"));
        let good = dir.join("good.toml");
        let s = Scenario::preset("paper-fig7").unwrap();
        std::fs::write(&good, s.to_toml_string()).unwrap();
        assert_eq!(Scenario::from_toml_file(&good).unwrap(), s);
        #[cfg(target_os = "linux")]
        {
            // A device that never ends and a named pipe that never opens are refused
            // without being read.
            assert!(io_reason(std::path::Path::new("/dev/zero")).contains("a device"));
            let fifo = dir.join("pipe.toml");
            let made = std::process::Command::new("mkfifo").arg(&fifo).status();
            if made.is_ok_and(|s| s.success()) {
                assert!(io_reason(&fifo).contains("a named pipe"));
            }
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn scenario_file_errors_name_the_key_they_are_about() {
        let base = "region = [[0,0],[4,0],[0,4]]\n[[robots]]\nposition = [1, 1]\n";
        let key = key_of;
        assert_eq!(
            key(&format!("max_iterations = -1\n{base}")),
            "max_iterations"
        );
        assert_eq!(key(&format!("theta = \"a\"\n{base}")), "theta");
        assert_eq!(key(&format!("thetaa = 1\n{base}")), "thetaa");
        assert_eq!(
            key("region = [[0,0],[4,0],[0,4]]\n[[robots]]\nposition = [1]\n"),
            "robots.position"
        );
        assert_eq!(
            key("region = [[0,0,7],[4,0],[0,4]]\n[[robots]]\nposition = [1, 1]\n"),
            "region"
        );
        assert_eq!(
            key(&format!("{base}[density]\nkind = \"cubic\"\n")),
            "density.kind"
        );
        assert_eq!(key("region = [[0,0],[4,0],[0,4]]\n"), "robots");
    }

    #[test]
    fn unknown_preset_lists_the_known_ones() {
        let err = Scenario::preset("fig8").unwrap_err();
        assert!(err.to_string().contains("paper-fig7f"), "{err}");
    }
}
