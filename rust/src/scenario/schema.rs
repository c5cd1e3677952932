//! The one schema of a scenario document: its keys, their types, the forms each accepts,
//! and (through [`Scenario::paper_defaults`]) every default.
//!
//! TOML files, Python dicts and Python keywords are all read by [`read`] through this serde
//! model, so one mistake gives one error naming one key path (`density.sigma`,
//! `robots.position`) whichever way the document came in; `to_toml` writes it and the Python
//! `to_dict` is the same document as a dict. A document that does not fit the schema (a key
//! missing, unknown or of the wrong type, a point of three numbers) and a value out of its
//! domain are both [`Error::InvalidParameter`], named by the key path; only text that is not
//! TOML at all is [`Error::InvalidScenario`].
//!
//! Forms accepted beyond the file layout shown in the `scenario` module docs:
//! - `robots`: a list whose entries are tables `{position = [x, y], heading = 0.0}` or points
//!   `[x, y]` (so an `(n, 2)` array);
//! - `headings`: one heading per robot, replacing the robots' own;
//! - `density`: a table with `kind`, the string `"uniform"`, or the rows of a grid of values.

use std::fmt;

use serde::de::value::{MapAccessDeserializer, SeqAccessDeserializer};
use serde::de::{self, DeserializeSeed, Deserializer, IgnoredAny, MapAccess, SeqAccess, Visitor};
use serde::{Deserialize, Serialize, Serializer};
use serde_path_to_error::{Path, Segment};

use super::walls::{CellKind, MapSource, PathSpace, ScenarioMap, SensorKind};
use super::{RobotStart, Scenario, DEFAULT_DENSITY_SCALE, DEFAULT_HEADING};
use crate::controller::ControllerParams;
use crate::density::Density;
use crate::error::{Error, Result};
use crate::geometry::Vec2;
use crate::grid::Neighbourhood;
use crate::objective::HeadingMode;
use crate::planners::{
    NearestFrontierParams, PlannerKind, PlannerParams, RandomWalkParams, UtilityParams,
};

/// Reads a scenario document from a serde deserializer (a TOML document, a Python dict) and
/// validates it. `describe` renders the deserializer's own error: its message, and where in
/// the input it is if the input knows (a TOML reader gives the line).
pub fn read<'de, D: Deserializer<'de>>(
    d: D,
    describe: impl Fn(&D::Error) -> (String, Option<String>),
) -> Result<Scenario> {
    read_in(d, describe, None)
}

/// [`read`], with relative map file paths taken from `base` (the scenario file's folder;
/// without one, from the working directory).
pub fn read_in<'de, D: Deserializer<'de>>(
    d: D,
    describe: impl Fn(&D::Error) -> (String, Option<String>),
    base: Option<&std::path::Path>,
) -> Result<Scenario> {
    let file: ScenarioFile = serde_path_to_error::deserialize(d)
        .map_err(|e| schema_error(None, e.path(), describe(e.inner())))?;
    let scenario = file.into_scenario(base)?;
    scenario.validate()?;
    Ok(scenario)
}

/// Reads the `density` value of a document on its own (the Python `Controller` takes one):
/// the same forms and errors as inside a scenario, named `density.…`. Not validated.
pub fn read_density<'de, D: Deserializer<'de>>(
    d: D,
    describe: impl Fn(&D::Error) -> (String, Option<String>),
) -> Result<Density> {
    let density: DensityFile = serde_path_to_error::deserialize(d)
        .map_err(|e| schema_error(Some("density"), e.path(), describe(e.inner())))?;
    Ok(density.0)
}

/// The document form of `s` (what `to_toml` writes and the Python `to_dict` returns).
/// Without `bulk`, `robots` is empty and a grid density's `values` has no rows, for a caller
/// that puts those in another way (the Python bindings, as numpy arrays).
pub fn to_value(s: &Scenario, bulk: bool) -> toml::Value {
    value_of(&ScenarioFile::from_scenario(s, bulk))
}

/// The defaults of every optional key, as a document (no `region`, no `robots`).
pub fn defaults() -> toml::Value {
    let mut v = value_of(&default::paper());
    if let toml::Value::Table(t) = &mut v {
        t.remove("region");
        t.remove("robots");
    }
    v
}

/// The density alone in its document form; without `bulk`, a grid has no rows.
pub fn density_value(d: &Density, bulk: bool) -> toml::Value {
    toml::Value::try_from(DensityFile(thin(d, bulk)))
        .unwrap_or_else(|_| toml::Value::Table(Default::default()))
}

fn thin(d: &Density, bulk: bool) -> Density {
    match (d, bulk) {
        (Density::Grid { .. }, false) => Density::Grid {
            values: Vec::new(),
            ny: 0,
            nx: 0,
        },
        (d, _) => d.clone(),
    }
}

/// The scenario as TOML text.
pub(super) fn to_toml_string(s: &Scenario) -> String {
    // Every float of a validated scenario is finite and every count fits an i64, so this
    // cannot fail; a scenario built by hand past validation says so in the text.
    toml::to_string(&ScenarioFile::from_scenario(s, true))
        .unwrap_or_else(|e| format!("# scenario could not be written: {e}\n"))
}

fn value_of(file: &ScenarioFile) -> toml::Value {
    toml::Value::try_from(file).unwrap_or_else(|_| toml::Value::Table(Default::default()))
}

/// serde's default of each optional key, each read from its one home: the paper's scenario
/// of [`Scenario::paper_defaults`] (whose decision parameters are
/// [`ControllerParams::default`]'s), read through [`ScenarioFile::from_scenario`] so that a
/// default is written exactly as the value it stands for.
mod default {
    use super::*;

    pub(super) fn paper() -> ScenarioFile {
        ScenarioFile::from_scenario(&Scenario::paper_defaults("", &[], Density::Uniform), true)
    }
    pub(super) fn name() -> String {
        paper().name
    }
    pub(super) fn resolution() -> f64 {
        paper().resolution.unwrap_or(0.0)
    }
    pub(super) fn vision_radius() -> f64 {
        paper().vision_radius
    }
    pub(super) fn speed() -> f64 {
        paper().speed
    }
    pub(super) fn theta() -> f64 {
        paper().theta
    }
    pub(super) fn sigma() -> f64 {
        paper().sigma
    }
    pub(super) fn heading_mode() -> String {
        paper().heading_mode
    }
    pub(super) fn neighbourhood() -> i64 {
        paper().neighbourhood
    }
    pub(super) fn stay_in_cell() -> bool {
        paper().stay_in_cell
    }
    pub(super) fn robot_radius() -> f64 {
        paper().robot_radius
    }
    pub(super) fn max_iterations() -> u64 {
        paper().max_iterations
    }
    pub(super) fn stall_iterations() -> u64 {
        paper().stall_iterations
    }
    pub(super) fn density() -> DensityFile {
        paper().density
    }
    pub(super) fn heading() -> f64 {
        DEFAULT_HEADING
    }
    pub(super) fn planner() -> String {
        paper().planner
    }
    pub(super) fn planner_params() -> PlannerParamsFile {
        paper().planner_params
    }
    // The planners' own keys, each from its planner's `Default`.
    pub(super) fn nearest_frontier() -> NearestFrontierFile {
        NearestFrontierFile::of(&NearestFrontierParams::default())
    }
    pub(super) fn potential_scale() -> f64 {
        nearest_frontier().potential_scale
    }
    pub(super) fn gain_scale() -> f64 {
        nearest_frontier().gain_scale
    }
    pub(super) fn min_frontier_size() -> f64 {
        nearest_frontier().min_frontier_size
    }
    pub(super) fn progress_iterations() -> u64 {
        nearest_frontier().progress_iterations
    }
    pub(super) fn utility() -> UtilityFile {
        UtilityFile::of(&UtilityParams::default())
    }
    pub(super) fn beta() -> f64 {
        utility().beta
    }
    pub(super) fn random_walk() -> RandomWalkFile {
        RandomWalkFile::of(&RandomWalkParams::default())
    }
    pub(super) fn seed() -> u64 {
        random_walk().seed
    }
    pub(super) fn min_hold() -> u64 {
        random_walk().min_hold
    }
    pub(super) fn max_hold() -> u64 {
        random_walk().max_hold
    }
}

/// `planner_params`: one table per planner that has parameters, keyed by its name.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct PlannerParamsFile {
    #[serde(rename = "nearest-frontier", default = "default::nearest_frontier")]
    nearest_frontier: NearestFrontierFile,
    #[serde(default = "default::utility")]
    utility: UtilityFile,
    #[serde(rename = "random-walk", default = "default::random_walk")]
    random_walk: RandomWalkFile,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct NearestFrontierFile {
    #[serde(default = "default::potential_scale")]
    potential_scale: f64,
    #[serde(default = "default::gain_scale")]
    gain_scale: f64,
    #[serde(default = "default::min_frontier_size")]
    min_frontier_size: f64,
    #[serde(default = "default::progress_iterations")]
    progress_iterations: u64,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct UtilityFile {
    #[serde(default = "default::beta")]
    beta: f64,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RandomWalkFile {
    #[serde(default = "default::seed")]
    seed: u64,
    #[serde(default = "default::min_hold")]
    min_hold: u64,
    #[serde(default = "default::max_hold")]
    max_hold: u64,
}

impl NearestFrontierFile {
    fn of(p: &NearestFrontierParams) -> Self {
        NearestFrontierFile {
            potential_scale: p.potential_scale,
            gain_scale: p.gain_scale,
            min_frontier_size: p.min_frontier_size,
            progress_iterations: p.progress_iterations,
        }
    }
}

impl UtilityFile {
    fn of(p: &UtilityParams) -> Self {
        UtilityFile { beta: p.beta }
    }
}

impl RandomWalkFile {
    fn of(p: &RandomWalkParams) -> Self {
        RandomWalkFile {
            seed: p.seed,
            min_hold: p.min_hold,
            max_hold: p.max_hold,
        }
    }
}

impl PlannerParamsFile {
    fn of(p: &PlannerParams) -> Self {
        PlannerParamsFile {
            nearest_frontier: NearestFrontierFile::of(&p.nearest_frontier),
            utility: UtilityFile::of(&p.utility),
            random_walk: RandomWalkFile::of(&p.random_walk),
        }
    }

    fn params(&self) -> PlannerParams {
        let (nf, u, rw) = (&self.nearest_frontier, &self.utility, &self.random_walk);
        PlannerParams {
            nearest_frontier: NearestFrontierParams {
                potential_scale: nf.potential_scale,
                gain_scale: nf.gain_scale,
                min_frontier_size: nf.min_frontier_size,
                progress_iterations: nf.progress_iterations,
            },
            utility: UtilityParams { beta: u.beta },
            random_walk: RandomWalkParams {
                seed: rw.seed,
                min_hold: rw.min_hold,
                max_hold: rw.max_hold,
            },
        }
    }
}

/// The planners' parameters in their document form (the Python `planner_params`).
pub fn planner_params_value(p: &PlannerParams) -> toml::Value {
    toml::Value::try_from(PlannerParamsFile::of(p))
        .unwrap_or_else(|_| toml::Value::Table(Default::default()))
}

/// A scenario document. Field order is the order `to_toml` writes (plain values before the
/// `density` table and the `robots` array of tables, as TOML needs).
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    #[serde(default = "default::name")]
    name: String,
    /// Required, but for a scenario on a map of its own (whose rectangle it is).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    region: Option<Vec<Pair>>,
    /// The default's, but on a map of its own (whose cell size it is).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    resolution: Option<f64>,
    #[serde(default = "default::vision_radius")]
    vision_radius: f64,
    #[serde(default = "default::speed")]
    speed: f64,
    #[serde(default = "default::theta")]
    theta: f64,
    #[serde(default = "default::sigma")]
    sigma: f64,
    #[serde(default = "default::heading_mode")]
    heading_mode: String,
    #[serde(default = "default::neighbourhood", alias = "neighborhood")]
    neighbourhood: i64,
    #[serde(default = "default::stay_in_cell")]
    stay_in_cell: bool,
    #[serde(default = "default::robot_radius")]
    robot_radius: f64,
    #[serde(default = "default::max_iterations")]
    max_iterations: u64,
    #[serde(default = "default::stall_iterations")]
    stall_iterations: u64,
    #[serde(default = "default::planner")]
    planner: String,
    /// Written where it is on.
    #[serde(default, skip_serializing_if = "is_false")]
    record_overlap: bool,
    /// Written where it is not [0, 0].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    grid_offset: Option<[f64; 2]>,
    /// Written where it is not the centre rule.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    sensing_rule: Option<String>,
    /// Replaces every robot's heading (never written: the robots carry theirs).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    headings: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    sensor: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    partition: Option<String>,
    /// Written for scenarios with walls, and where it is not the default.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    paths: Option<String>,
    /// Obstacle polygons inside `region`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    obstacles: Option<Vec<Vec<Pair>>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    map: Option<MapFile>,
    #[serde(default = "default::density")]
    density: DensityFile,
    /// After `density`, so that `[density]` stays the document's first table.
    #[serde(default = "default::planner_params")]
    planner_params: PlannerParamsFile,
    robots: Vec<RobotEntry>,
}

impl ScenarioFile {
    fn into_scenario(self, base: Option<&std::path::Path>) -> Result<Scenario> {
        let sensor = self
            .sensor
            .as_deref()
            .map(SensorKind::from_name)
            .transpose()?;
        let partition = self
            .partition
            .as_deref()
            .map(CellKind::from_name)
            .transpose()?;
        let paths = match self.paths.as_deref() {
            Some(name) => PathSpace::from_name(name)?,
            None => PathSpace::default(),
        };
        let region_given: Option<Vec<[f64; 2]>> = self
            .region
            .as_ref()
            .map(|r| normalised_corners(r.iter().map(|p| p.0).collect()));
        let obstacles: Option<Vec<Vec<[f64; 2]>>> = self
            .obstacles
            .map(|o| o.iter().map(|p| p.iter().map(|c| c.0).collect()).collect());
        let (map, region, resolution) = match (self.map, obstacles) {
            (Some(_), Some(_)) => {
                return Err(Error::param(
                    "obstacles",
                    "go with a region, not with a map: put the walls into the map",
                ))
            }
            (Some(file), None) => {
                if region_given.is_some() {
                    return Err(Error::param(
                        "region",
                        "a scenario on a map takes the map's rectangle as its region: leave \
                         region out (or give obstacles to put walls inside a region)",
                    ));
                }
                let m = file.load(base)?;
                let resolution = self.resolution.unwrap_or(m.map.spec().resolution);
                let region = m.map_rectangle();
                (Some(m), region, resolution)
            }
            (None, obstacles) => {
                let region: Vec<[f64; 2]> = region_given.ok_or_else(|| {
                    Error::param(
                        "region",
                        "is required: the corners of a convex polygon, or give a map instead",
                    )
                })?;
                let resolution = self.resolution.unwrap_or_else(default::resolution);
                let map = match obstacles {
                    Some(o) if !o.is_empty() => {
                        let convex = crate::geometry::ConvexRegion::new(&region)?;
                        Some(ScenarioMap::obstacles(&convex, o, resolution)?)
                    }
                    _ => None,
                };
                (map, region, resolution)
            }
        };
        let mut robots: Vec<RobotStart> = self
            .robots
            .iter()
            .map(|r| RobotStart {
                position: r.0.position.vec(),
                heading: r.0.heading,
            })
            .collect();
        if let Some(headings) = self.headings {
            if headings.len() != robots.len() {
                return Err(Error::param(
                    "headings",
                    format!("has {} entries for {} robots", headings.len(), robots.len()),
                ));
            }
            for (r, h) in robots.iter_mut().zip(headings) {
                r.heading = h;
            }
        }
        Ok(Scenario {
            name: self.name,
            region,
            density: self.density.0,
            robots,
            resolution,
            vision_radius: self.vision_radius,
            controller: ControllerParams {
                theta: self.theta,
                sigma: self.sigma,
                speed: self.speed,
                heading_mode: HeadingMode::from_name(&self.heading_mode)?,
                stay_in_cell: self.stay_in_cell,
                robot_radius: self.robot_radius,
            },
            neighbourhood: Neighbourhood::from_size(self.neighbourhood)?,
            max_iterations: self.max_iterations,
            stall_iterations: self.stall_iterations,
            map,
            sensor,
            partition,
            paths,
            planner: PlannerKind::from_name(&self.planner)?,
            planner_params: self.planner_params.params(),
            record_overlap: self.record_overlap,
            grid_offset: self.grid_offset.unwrap_or([0.0, 0.0]),
            sensing_rule: match self.sensing_rule.as_deref() {
                Some(name) => crate::sensing::SensingRule::from_name(name)?,
                None => crate::sensing::SensingRule::Centre,
            },
        })
    }

    /// The document of `s`; without `bulk`, no robots and no grid values.
    fn from_scenario(s: &Scenario, bulk: bool) -> ScenarioFile {
        let c = &s.controller;
        let density = thin(&s.density, bulk);
        let robots = if bulk { &s.robots[..] } else { &[] };
        let own_map = s.map.as_ref().filter(|m| !m.in_region());
        let obstacles = match s.map.as_ref().map(|m| &m.source) {
            Some(MapSource::Obstacles(o)) => Some(
                o.iter()
                    .map(|p| p.iter().map(|&c| Pair(c)).collect())
                    .collect(),
            ),
            _ => None,
        };
        ScenarioFile {
            name: s.name.clone(),
            region: own_map
                .is_none()
                .then(|| s.region.iter().map(|&c| Pair(c)).collect()),
            resolution: own_map.is_none().then_some(s.resolution),
            sensor: s.sensor.map(|k| k.name().to_string()),
            partition: s.partition.map(|k| k.name().to_string()),
            paths: (s.map.is_some() || s.paths != PathSpace::default())
                .then(|| s.paths.name().to_string()),
            obstacles,
            map: own_map.map(|m| MapFile::of(m, bulk)),
            vision_radius: s.vision_radius,
            speed: c.speed,
            theta: c.theta,
            sigma: c.sigma,
            heading_mode: c.heading_mode.name().into(),
            neighbourhood: i64::from(s.neighbourhood.size()),
            stay_in_cell: c.stay_in_cell,
            robot_radius: c.robot_radius,
            max_iterations: s.max_iterations,
            stall_iterations: s.stall_iterations,
            planner: s.planner.name().to_string(),
            record_overlap: s.record_overlap,
            grid_offset: (s.grid_offset != [0.0, 0.0]).then_some(s.grid_offset),
            sensing_rule: (s.sensing_rule != crate::sensing::SensingRule::Centre)
                .then(|| s.sensing_rule.name().to_string()),
            planner_params: PlannerParamsFile::of(&s.planner_params),
            headings: None,
            density: DensityFile(density),
            robots: robots
                .iter()
                .map(|r| {
                    RobotEntry(RobotTable {
                        position: Pair([r.position.x, r.position.y]),
                        heading: r.heading,
                    })
                })
                .collect(),
        }
    }
}

/// The `map` of a document: a built-in map's name or a map_server YAML file's path, or a
/// table: an image with its cell size (`image`, `resolution`, `origin`), or the cells
/// themselves (`states`: rows from the lowest y, 0 unknown 1 free 2 obstacle, with
/// `resolution` and `origin`).
#[derive(Serialize)]
#[serde(untagged)]
enum MapFile {
    Name(String),
    Table(MapTable),
}

#[derive(Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct MapTable {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    image: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    resolution: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    origin: Option<Pair>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    states: Option<Vec<Vec<f64>>>,
}

impl<'de> Deserialize<'de> for MapFile {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        d.deserialize_any(MapVisitor)
    }
}

struct MapVisitor;

impl<'de> Visitor<'de> for MapVisitor {
    type Value = MapFile;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str(
            "a map: a built-in map's name, a map_server YAML file, or a table {image, \
             resolution, origin} or {states, resolution, origin}",
        )
    }

    fn visit_str<E: de::Error>(self, v: &str) -> std::result::Result<MapFile, E> {
        Ok(MapFile::Name(v.to_string()))
    }

    fn visit_map<A: MapAccess<'de>>(self, map: A) -> std::result::Result<MapFile, A::Error> {
        MapTable::deserialize(MapAccessDeserializer::new(map)).map(MapFile::Table)
    }
}

impl MapFile {
    /// The document form of a scenario's own map; without `bulk`, inline cells have no
    /// rows (the caller puts them in another way).
    fn of(m: &ScenarioMap, bulk: bool) -> MapFile {
        let spec = m.map.spec();
        match &m.source {
            MapSource::Builtin(name) => MapFile::Name(name.clone()),
            MapSource::Ros(path) => MapFile::Name(path.display().to_string()),
            MapSource::Image {
                path,
                resolution,
                origin,
            } => MapFile::Table(MapTable {
                image: Some(path.display().to_string()),
                resolution: Some(*resolution),
                origin: Some(Pair(*origin)),
                states: None,
            }),
            // Obstacles are written as `obstacles`, never as a map.
            MapSource::Inline | MapSource::Obstacles(_) => MapFile::Table(MapTable {
                image: None,
                resolution: Some(spec.resolution),
                origin: Some(Pair([spec.origin.x, spec.origin.y])),
                states: Some(if bulk {
                    m.map
                        .states()
                        .chunks_exact(spec.nx)
                        .map(|row| row.iter().map(|&v| f64::from(v)).collect())
                        .collect()
                } else {
                    Vec::new()
                }),
            }),
        }
    }

    /// Reads the map the document names (files relative to `base`).
    fn load(self, base: Option<&std::path::Path>) -> Result<ScenarioMap> {
        match self {
            MapFile::Name(name) => {
                let lower = name.to_ascii_lowercase();
                if crate::map::MAPS.iter().any(|m| m.0 == name) {
                    ScenarioMap::builtin(&name)
                } else if lower.ends_with(".yaml") || lower.ends_with(".yml") {
                    ScenarioMap::ros_file(std::path::Path::new(&name), base)
                } else if [".png", ".pgm"].iter().any(|e| lower.ends_with(e)) {
                    Err(Error::param(
                        "map",
                        format!(
                            "an image needs its cell size: map = {{ image = {name:?}, \
                             resolution = 0.05 }} (metres), or name its map_server YAML file"
                        ),
                    ))
                } else {
                    Err(Error::param(
                        "map",
                        format!(
                            "{name:?} is no built-in map (the maps are {}) and no map_server \
                             YAML file (.yaml)",
                            crate::map::MAPS
                                .iter()
                                .map(|m| m.0)
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    ))
                }
            }
            MapFile::Table(t) => {
                let resolution = t.resolution.ok_or_else(|| {
                    Error::param("map.resolution", "is required: the cell side, metres")
                })?;
                let origin = t.origin.map_or([0.0, 0.0], |p| p.0);
                match (t.image, t.states) {
                    (Some(image), None) => {
                        ScenarioMap::image(std::path::Path::new(&image), base, resolution, origin)
                    }
                    (None, Some(rows)) => inline_map(&rows, resolution, origin),
                    (Some(_), Some(_)) => Err(Error::param(
                        "map",
                        "has both image and states: give one of them",
                    )),
                    (None, None) => Err(Error::param(
                        "map",
                        "needs image (a PNG or PGM file) or states (rows of cell states)",
                    )),
                }
            }
        }
    }
}

/// A map of explicit rows of states (row 0 the lowest y).
fn inline_map(rows: &[Vec<f64>], resolution: f64, origin: [f64; 2]) -> Result<ScenarioMap> {
    let ny = rows.len();
    let nx = rows.first().map_or(0, Vec::len);
    if ny == 0 || nx == 0 {
        return Err(Error::param("map.states", "has no cells"));
    }
    let mut states = Vec::with_capacity(nx * ny);
    for (iy, row) in rows.iter().enumerate() {
        if row.len() != nx {
            return Err(Error::param(
                "map.states",
                format!("row {iy} has {} cells, row 0 has {nx}", row.len()),
            ));
        }
        for (ix, &v) in row.iter().enumerate() {
            if !(v == 0.0 || v == 1.0 || v == 2.0) {
                return Err(Error::param(
                    "map.states",
                    format!(
                        "cell (column {ix}, row {iy}) holds {v}; a map's states are 0 unknown, \
                         1 free, 2 obstacle"
                    ),
                ));
            }
            states.push(v as u8);
        }
    }
    let spec = crate::grid::GridSpec::new(Vec2::new(origin[0], origin[1]), resolution, nx, ny)
        .map_err(|e| match e {
            Error::InvalidParameter { name, reason } => Error::InvalidParameter {
                name: format!("map.{name}"),
                reason,
            },
            other => other,
        })?;
    Ok(ScenarioMap::inline(crate::map::OccupancyMap::from_states(
        spec, states,
    )?))
}

/// The corners of a region as users write them: a closed ring (the first corner repeated
/// last, as GeoJSON and shapely write it) loses its last corner.
fn normalised_corners(mut corners: Vec<[f64; 2]>) -> Vec<[f64; 2]> {
    if corners.len() > 3 && corners.first() == corners.last() {
        corners.pop();
    }
    corners
}

/// A point `[x, y]`: exactly two numbers (serde's `[f64; 2]` would accept and drop extra
/// elements).
#[derive(Clone, Copy)]
struct Pair([f64; 2]);

impl Pair {
    fn vec(self) -> Vec2 {
        Vec2::new(self.0[0], self.0[1])
    }
}

impl Serialize for Pair {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        self.0.serialize(s)
    }
}

impl<'de> Deserialize<'de> for Pair {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        d.deserialize_seq(PairVisitor)
    }
}

struct PairVisitor;

impl<'de> Visitor<'de> for PairVisitor {
    type Value = Pair;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a point [x, y] of two numbers")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> std::result::Result<Pair, A::Error> {
        let x = seq
            .next_element::<f64>()?
            .ok_or_else(|| de::Error::invalid_length(0, &self))?;
        let y = seq
            .next_element::<f64>()?
            .ok_or_else(|| de::Error::invalid_length(1, &self))?;
        let mut n = 2;
        while seq.next_element::<IgnoredAny>()?.is_some() {
            n += 1;
        }
        if n != 2 {
            return Err(de::Error::invalid_length(n, &self));
        }
        Ok(Pair([x, y]))
    }
}

/// A robot as a table.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RobotTable {
    position: Pair,
    #[serde(default = "default::heading")]
    heading: f64,
}

/// One entry of `robots`: a table, or a point (its heading the default).
#[derive(Serialize)]
#[serde(transparent)]
struct RobotEntry(RobotTable);

impl<'de> Deserialize<'de> for RobotEntry {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        d.deserialize_any(RobotVisitor)
    }
}

struct RobotVisitor;

impl<'de> Visitor<'de> for RobotVisitor {
    type Value = RobotEntry;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a robot: a point [x, y] or a table {position = [x, y], heading}")
    }

    fn visit_map<A: MapAccess<'de>>(self, map: A) -> std::result::Result<RobotEntry, A::Error> {
        RobotTable::deserialize(MapAccessDeserializer::new(map)).map(RobotEntry)
    }

    fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> std::result::Result<RobotEntry, A::Error> {
        let position = Pair::deserialize(SeqAccessDeserializer::new(seq))?;
        Ok(RobotEntry(RobotTable {
            position,
            heading: default::heading(),
        }))
    }
}

/// The density of a document.
#[derive(Clone)]
struct DensityFile(Density);

#[derive(Serialize, Deserialize, Clone, Copy)]
#[serde(rename_all = "snake_case")]
enum DensityKind {
    Uniform,
    GaussianMixture,
    Grid,
}

/// A density as a table: `kind` and the keys of that kind.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct DensityTable {
    kind: DensityKind,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    centres: Option<Vec<Pair>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    sigma: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    scale: Option<f64>,
    /// Rows of values, row 0 at the bottom (y = origin), shape (ny, nx) of the map grid.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    values: Option<GridValues>,
}

impl DensityTable {
    fn into_density<E: de::Error>(self) -> std::result::Result<Density, E> {
        let (name, keys): (&str, &[&str]) = match self.kind {
            DensityKind::Uniform => ("uniform", &["kind"]),
            DensityKind::GaussianMixture => {
                ("gaussian_mixture", &["kind", "centres", "sigma", "scale"])
            }
            DensityKind::Grid => ("grid", &["kind", "values"]),
        };
        let given = [
            ("centres", self.centres.is_some()),
            ("sigma", self.sigma.is_some()),
            ("scale", self.scale.is_some()),
            ("values", self.values.is_some()),
        ];
        if let Some((key, _)) = given.iter().find(|(k, g)| *g && !keys.contains(k)) {
            // Worded as serde words it, so that the key path names the key.
            return Err(E::custom(format!(
                "unknown field `{key}`: a {name} density has the keys {}",
                keys.join(", ")
            )));
        }
        Ok(match self.kind {
            DensityKind::Uniform => Density::Uniform,
            DensityKind::GaussianMixture => Density::GaussianMixture {
                centres: self
                    .centres
                    .ok_or_else(|| E::missing_field("centres"))?
                    .iter()
                    .map(|c| c.vec())
                    .collect(),
                sigma: self.sigma.ok_or_else(|| E::missing_field("sigma"))?,
                scale: self.scale.unwrap_or(DEFAULT_DENSITY_SCALE),
            },
            DensityKind::Grid => {
                let g = self.values.ok_or_else(|| E::missing_field("values"))?;
                Density::Grid {
                    values: g.values,
                    ny: g.ny,
                    nx: g.nx,
                }
            }
        })
    }
}

impl Serialize for DensityFile {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        let empty = DensityTable {
            kind: DensityKind::Uniform,
            centres: None,
            sigma: None,
            scale: None,
            values: None,
        };
        let table = match &self.0 {
            Density::Uniform => empty,
            Density::GaussianMixture {
                centres,
                sigma,
                scale,
            } => DensityTable {
                kind: DensityKind::GaussianMixture,
                centres: Some(centres.iter().map(|c| Pair([c.x, c.y])).collect()),
                sigma: Some(*sigma),
                scale: Some(*scale),
                ..empty
            },
            Density::Grid { values, ny, nx } => DensityTable {
                kind: DensityKind::Grid,
                values: Some(GridValues {
                    values: values.clone(),
                    ny: *ny,
                    nx: *nx,
                }),
                ..empty
            },
        };
        table.serialize(s)
    }
}

impl<'de> Deserialize<'de> for DensityFile {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        d.deserialize_any(DensityVisitor).map(DensityFile)
    }
}

struct DensityVisitor;

impl<'de> Visitor<'de> for DensityVisitor {
    type Value = Density;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str(
            "a density: a table with `kind` (\"uniform\", \"gaussian_mixture\", \"grid\"), \
             \"uniform\", or the rows of a grid of values",
        )
    }

    fn visit_str<E: de::Error>(self, v: &str) -> std::result::Result<Density, E> {
        match v {
            "uniform" => Ok(Density::Uniform),
            _ => Err(E::invalid_value(de::Unexpected::Str(v), &self)),
        }
    }

    fn visit_map<A: MapAccess<'de>>(self, map: A) -> std::result::Result<Density, A::Error> {
        DensityTable::deserialize(MapAccessDeserializer::new(map))?.into_density()
    }

    fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> std::result::Result<Density, A::Error> {
        let g = GridValues::deserialize(SeqAccessDeserializer::new(seq))?;
        Ok(Density::Grid {
            values: g.values,
            ny: g.ny,
            nx: g.nx,
        })
    }
}

/// The rows of a grid density, kept flat (row-major) as the core holds them.
struct GridValues {
    values: Vec<f64>,
    ny: usize,
    nx: usize,
}

impl Serialize for GridValues {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        let rows = if self.nx == 0 { 0 } else { self.ny };
        s.collect_seq(self.values.chunks(self.nx.max(1)).take(rows))
    }
}

impl<'de> Deserialize<'de> for GridValues {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        d.deserialize_seq(GridVisitor)
    }
}

struct GridVisitor;

impl<'de> Visitor<'de> for GridVisitor {
    type Value = GridValues;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("the rows of a grid of values, shape (ny, nx)")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> std::result::Result<GridValues, A::Error> {
        let mut values = Vec::new();
        let mut nx = None;
        let mut ny = 0;
        while let Some(len) = seq.next_element_seed(Row(&mut values))? {
            match nx {
                None => {
                    nx = Some(len);
                    values.reserve(len * seq.size_hint().unwrap_or(0));
                }
                Some(n) if n != len => {
                    return Err(de::Error::custom(format!(
                        "row {ny} has {len} values, row 0 has {n}: rows must be equally long"
                    )))
                }
                Some(_) => {}
            }
            ny += 1;
        }
        Ok(GridValues {
            values,
            ny,
            nx: nx.unwrap_or(0),
        })
    }
}

/// One row of a grid, appended to the flat values; its length comes back.
struct Row<'a>(&'a mut Vec<f64>);

impl<'de> DeserializeSeed<'de> for Row<'_> {
    type Value = usize;

    fn deserialize<D: Deserializer<'de>>(self, d: D) -> std::result::Result<usize, D::Error> {
        d.deserialize_seq(self)
    }
}

impl<'de> Visitor<'de> for Row<'_> {
    type Value = usize;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a row of numbers")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> std::result::Result<usize, A::Error> {
        let mut n = 0;
        while let Some(v) = seq.next_element::<f64>()? {
            self.0.push(v);
            n += 1;
        }
        Ok(n)
    }
}

/// The error of a document that does not fit the schema, named by its key path: the map
/// keys on the way down (`robots.position`; list indices go into the reason), plus the
/// field that serde names for a missing or unknown one.
fn schema_error(prefix: Option<&str>, path: &Path, described: (String, Option<String>)) -> Error {
    let (message, place) = described;
    let message = message.as_str();
    let mut keys: Vec<String> = prefix.into_iter().map(String::from).collect();
    let mut indexed = false;
    for segment in path.iter() {
        match segment {
            Segment::Map { key } => keys.push(key.clone()),
            Segment::Seq { .. } => indexed = true,
            Segment::Enum { .. } | Segment::Unknown => {}
        }
    }
    let missing = message.starts_with("missing field");
    if missing || message.starts_with("unknown field") {
        if let Some(field) = message.split('`').nth(1) {
            if keys.last().map(String::as_str) != Some(field) {
                keys.push(field.to_string());
            }
        }
    }
    let key = match keys.join(".").as_str() {
        "" => "scenario".to_string(),
        // A grid given as the density itself: its rows are `density.values`, as in the
        // table form (and as the shape check after reading names them).
        "density" if !message.contains("expected a density") => "density.values".to_string(),
        key => key.to_string(),
    };
    let mut reason = if missing {
        "is required".to_string()
    } else {
        plain(message)
    };
    if let Some(form) = form_of(&key).filter(|_| !missing) {
        reason = format!("must be {form}: {reason}");
    }
    // A top-level key written after `[[robots]]` in a TOML file lands in the last robot's
    // table: say where it belongs.
    if let Some(field) = key.strip_prefix("robots.") {
        if message.starts_with("unknown field") && is_top_level_key(field) {
            reason = format!(
                "{reason}; `{field}` is a top-level key: in a TOML file, write it before the \
                 first [[robots]] table"
            );
        }
    }
    let at = indexed.then(|| match prefix {
        Some(p) => format!("at {p}.{path}"),
        None => format!("at {path}"),
    });
    // A missing key has no place of its own (a file points at the whole table).
    let place = place.filter(|_| !missing);
    let places: Vec<String> = at.into_iter().chain(place).collect();
    if !places.is_empty() {
        reason = format!("{reason} ({})", places.join(", "));
    }
    Error::InvalidParameter { name: key, reason }
}

/// Whether `field` is a key of the document's top level.
fn is_top_level_key(field: &str) -> bool {
    to_value(&Scenario::paper_defaults("", &[], Density::Uniform), false)
        .as_table()
        .is_some_and(|t| t.contains_key(field))
        || [
            "map",
            "obstacles",
            "sensor",
            "partition",
            "paths",
            "headings",
            "region",
            "record_overlap",
            "grid_offset",
            "sensing_rule",
        ]
        .contains(&field)
}

/// What an array-valued key must look like, for errors about its entries.
fn form_of(key: &str) -> Option<&'static str> {
    match key {
        "region" => Some("an array of shape (k, 2): the corners, metres"),
        "robots" => Some(
            "an array of shape (n, 2) of start positions, metres, or a list of tables \
             {position, heading}",
        ),
        "density.centres" => Some("an array of shape (m, 2): the means, metres"),
        "headings" => Some("a list of n numbers: one heading per robot, radians"),
        _ => None,
    }
}

/// serde's wording with Rust type names put as a user would say them.
fn plain(message: &str) -> String {
    message
        .replace("expected f64", "expected a number")
        .replace("expected u64", "expected a whole number >= 0")
        .replace("expected i64", "expected a whole number")
        .replace("expected a sequence", "expected a list")
        .replace(
            "expected struct ScenarioFile",
            "expected a table (dict) of scenario keys",
        )
}

/// For `skip_serializing_if`: a switch written only where it is on.
fn is_false(b: &bool) -> bool {
    !*b
}
