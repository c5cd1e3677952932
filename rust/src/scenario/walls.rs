//! The walls of a scenario: the map it explores and the kinds of sensor and cells it uses.
//!
//! A scenario without walls is the paper's: a convex region, the ideal disc sensor and the
//! convex Voronoi cells. A scenario with walls names a map ([`ScenarioMap`]): a built-in
//! one, a map_server YAML file, an image with its resolution, obstacle polygons inside its
//! region, or explicit cell states. Its defaults are line-of-sight sensing and geodesic
//! cells (`docs/algorithm.md` sections 10-13); the ground to explore is the map's free
//! cells reachable from the robots' starts (4-connected, [`OccupancyMap::world_maps`]).

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, OnceLock};

use crate::error::{Error, Result};
use crate::geometry::{ConvexRegion, Vec2};
use crate::grid::{state, GridSpec, Neighbourhood};
use crate::map::ros::Interpretation;
use crate::map::{OccupancyMap, Polygon};

/// How the robots see.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SensorKind {
    /// Every cell within the vision radius (the paper's ideal sensor, no occlusion).
    Disc,
    /// The cells within the vision radius that a straight segment from the robot reaches
    /// without crossing an obstacle cell (`docs/algorithm.md` section 10).
    LineOfSight,
}

/// What the robots' cells are.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum CellKind {
    /// The Voronoi cells of the convex region (section 4): walls are ignored, so only a
    /// scenario without walls may use them.
    Convex,
    /// Cells by shortest paths around the known obstacles (section 11); on a map without
    /// obstacles, exactly the Voronoi cells.
    Geodesic,
}

/// Where geodesic paths may run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum PathSpace {
    /// Through every cell not known to be an obstacle: unknown space counts as free (the
    /// freespace assumption).
    #[default]
    Freespace,
    /// Through known free cells only (a frontier cell still ends a path).
    KnownFree,
}

macro_rules! named {
    ($t:ty, $key:literal, $($v:ident = $name:literal),+) => {
        impl $t {
            /// The name used in scenario documents.
            pub fn name(self) -> &'static str {
                match self { $(<$t>::$v => $name),+ }
            }
            /// The kind called `name`; an error names the key.
            pub fn from_name(name: &str) -> Result<Self> {
                match name {
                    $($name => Ok(<$t>::$v),)+
                    _ => Err(Error::param(
                        $key,
                        format!(
                            "must be {}, got {name:?}",
                            [$(concat!("\"", $name, "\"")),+].join(" or ")
                        ),
                    )),
                }
            }
        }
    };
}

named!(
    SensorKind,
    "sensor",
    Disc = "disc",
    LineOfSight = "line-of-sight"
);
named!(
    CellKind,
    "partition",
    Convex = "convex",
    Geodesic = "geodesic"
);
named!(
    PathSpace,
    "paths",
    Freespace = "freespace",
    KnownFree = "known-free"
);

/// Where a scenario's map comes from (what its document says).
#[derive(Clone, Debug, PartialEq)]
pub enum MapSource {
    /// A built-in map, by name (`discoverage maps`).
    Builtin(String),
    /// A map_server YAML file (an absolute path, or as given when it could not be made one).
    Ros(PathBuf),
    /// A PGM or PNG image with its cell size and the lower-left corner of its lower-left
    /// pixel (map_server's trinary reading with its default thresholds).
    Image {
        /// The image file.
        path: PathBuf,
        /// Cell side, metres.
        resolution: f64,
        /// Lower-left corner, metres.
        origin: [f64; 2],
    },
    /// Obstacle polygons inside the scenario's region, rasterised at its resolution.
    Obstacles(Vec<Vec<[f64; 2]>>),
    /// Cell states given explicitly (a numpy array, a `Map` object).
    Inline,
}

/// A scenario's map: where it came from, and the map itself (shared, read once).
#[derive(Clone, Debug)]
pub struct ScenarioMap {
    /// What the document says.
    pub source: MapSource,
    /// The map.
    pub map: Arc<OccupancyMap>,
}

impl PartialEq for ScenarioMap {
    fn eq(&self, other: &Self) -> bool {
        self.source == other.source
            && (Arc::ptr_eq(&self.map, &other.map) || *self.map == *other.map)
    }
}

impl ScenarioMap {
    /// The built-in map `name`, made or decoded once per process.
    pub fn builtin(name: &str) -> Result<ScenarioMap> {
        static CACHE: OnceLock<Mutex<HashMap<String, Arc<OccupancyMap>>>> = OnceLock::new();
        let cache = CACHE.get_or_init(Default::default);
        let known = cache
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .get(name)
            .cloned();
        let map = match known {
            Some(m) => m,
            None => {
                let m =
                    Arc::new(OccupancyMap::builtin(name).map_err(|e| e.renamed("name", "map"))?);
                cache
                    .lock()
                    .unwrap_or_else(|e| e.into_inner())
                    .insert(name.to_string(), m.clone());
                m
            }
        };
        Ok(ScenarioMap {
            source: MapSource::Builtin(name.to_string()),
            map,
        })
    }

    /// The map_server YAML file at `path` (relative paths from `base`, the scenario file's
    /// folder, when given).
    pub fn ros_file(path: &Path, base: Option<&Path>) -> Result<ScenarioMap> {
        let path = absolute(path, base);
        let map = OccupancyMap::from_ros_file(&path)?;
        Ok(ScenarioMap {
            source: MapSource::Ros(path),
            map: Arc::new(map),
        })
    }

    /// The image at `path` with cells of `resolution` metres, its lower-left corner at
    /// `origin`.
    pub fn image(
        path: &Path,
        base: Option<&Path>,
        resolution: f64,
        origin: [f64; 2],
    ) -> Result<ScenarioMap> {
        let path = absolute(path, base);
        let map = OccupancyMap::from_image_file(
            &path,
            resolution,
            Vec2::new(origin[0], origin[1]),
            &Interpretation::default(),
        )
        .map_err(|e| e.renamed("resolution", "map.resolution"))?;
        Ok(ScenarioMap {
            source: MapSource::Image {
                path,
                resolution,
                origin,
            },
            map: Arc::new(map),
        })
    }

    /// The cells of `region` at `resolution`, the centres inside one of `obstacles`
    /// obstacle cells ([`OccupancyMap::from_polygons`]).
    pub fn obstacles(
        region: &ConvexRegion,
        obstacles: Vec<Vec<[f64; 2]>>,
        resolution: f64,
    ) -> Result<ScenarioMap> {
        let polygons = obstacles
            .iter()
            .enumerate()
            .map(|(k, corners)| Polygon::new(corners, &format!("obstacles[{k}]")))
            .collect::<Result<Vec<_>>>()
            .map_err(|e| rename_prefix(e, "obstacles"))?;
        let map = OccupancyMap::from_polygons(region, &polygons, resolution)?;
        Ok(ScenarioMap {
            source: MapSource::Obstacles(obstacles),
            map: Arc::new(map),
        })
    }

    /// A map given as its cells.
    pub fn inline(map: OccupancyMap) -> ScenarioMap {
        ScenarioMap {
            source: MapSource::Inline,
            map: Arc::new(map),
        }
    }

    /// The map's rectangle, corners counter-clockwise from the lower left: the region of a
    /// scenario on a map of its own.
    pub fn map_rectangle(&self) -> Vec<[f64; 2]> {
        let (lo, hi) = self.map.bounds();
        vec![[lo.x, lo.y], [hi.x, lo.y], [hi.x, hi.y], [lo.x, hi.y]]
    }

    /// Whether the map stands inside the scenario's region (obstacle polygons) rather
    /// than in its own rectangle.
    pub fn in_region(&self) -> bool {
        matches!(self.source, MapSource::Obstacles(_))
    }

    /// Checks the robots' starts: each in a free cell of the map (errors name
    /// `robots.position` and the robot).
    pub fn check_starts(&self, starts: &[Vec2]) -> Result<()> {
        self.ground(starts).map(|_| ())
    }

    /// The ground cells of an exploration from `starts`: the free cells reachable from
    /// them (4-connected), as linear indices.
    pub fn ground(&self, starts: &[Vec2]) -> Result<Vec<u32>> {
        let reached = self
            .map
            .reachable_free(starts, Neighbourhood::Four)
            .map_err(|e| e.renamed("starts", "robots.position"))?;
        Ok(reached
            .iter()
            .enumerate()
            .filter(|(_, &r)| r)
            .map(|(k, _)| k as u32)
            .collect())
    }

    /// The largest 4-connected set of free cells (the first in row order among equals).
    pub fn largest_free_component(&self) -> Vec<u32> {
        let spec = *self.map.spec();
        let states = self.map.states();
        let mut label = vec![u32::MAX; states.len()];
        let mut best: Vec<u32> = Vec::new();
        let mut stack: Vec<u32> = Vec::new();
        for start in 0..states.len() {
            if states[start] != state::FREE || label[start] != u32::MAX {
                continue;
            }
            let mut component = vec![start as u32];
            label[start] = start as u32;
            stack.push(start as u32);
            while let Some(c) = stack.pop() {
                for k in side_neighbours(&spec, c as usize) {
                    if states[k] == state::FREE && label[k] == u32::MAX {
                        label[k] = start as u32;
                        component.push(k as u32);
                        stack.push(k as u32);
                    }
                }
            }
            if component.len() > best.len() {
                best = component;
            }
        }
        best.sort_unstable();
        best
    }
}

/// The side neighbours of cell `k` inside the grid.
fn side_neighbours(spec: &GridSpec, k: usize) -> impl Iterator<Item = usize> {
    let (nx, ny) = (spec.nx, spec.ny);
    let (x, y) = (k % nx, k / nx);
    [
        (x > 0).then(|| k - 1),
        (x + 1 < nx).then(|| k + 1),
        (y > 0).then(|| k - nx),
        (y + 1 < ny).then(|| k + nx),
    ]
    .into_iter()
    .flatten()
}

/// `path` made absolute: joined to `base` when relative and a base is given, else to the
/// working directory (as given when there is none).
fn absolute(path: &Path, base: Option<&Path>) -> PathBuf {
    let joined = match base {
        Some(b) if path.is_relative() => b.join(path),
        _ => path.to_path_buf(),
    };
    std::path::absolute(&joined).unwrap_or(joined)
}

/// A polygon error (named `obstacles[k]…`) keeps its name; any other parameter error is
/// put under `prefix`.
fn rename_prefix(e: Error, prefix: &str) -> Error {
    match e {
        Error::InvalidParameter { name, reason } if !name.starts_with(prefix) => {
            Error::InvalidParameter {
                name: format!("{prefix}.{name}"),
                reason,
            }
        }
        other => other,
    }
}

/// Places `count` robots at `spacing` cells apart or more on the ground cells nearest to
/// `anchor` (metres): the cell of the ground nearest to it first, then greedily outward.
/// Deterministic; the presets on maps use it.
pub fn team_near(
    map: &OccupancyMap,
    ground: &[u32],
    anchor: Vec2,
    count: usize,
    spacing: f64,
) -> Result<Vec<Vec2>> {
    let spec = map.spec();
    let mut cells: Vec<(f64, u32)> = ground
        .iter()
        .map(|&k| {
            let c = spec.centre(k as usize);
            ((c - anchor).norm_squared(), k)
        })
        .collect();
    cells.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let gap = spacing * spec.resolution;
    let mut team: Vec<Vec2> = Vec::with_capacity(count);
    for &(_, k) in &cells {
        if team.len() == count {
            break;
        }
        let c = spec.centre(k as usize);
        if team.iter().all(|t| (t - c).norm() >= gap) {
            team.push(c);
        }
    }
    if team.len() < count {
        return Err(Error::param(
            "robots",
            format!(
                "only {} robots fit {spacing} cells apart on the ground",
                team.len()
            ),
        ));
    }
    Ok(team)
}
