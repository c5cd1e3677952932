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

use serde::{Deserialize, Serialize};

use crate::controller::{positive, validate_robots, ControllerParams};
use crate::density::Density;
use crate::error::{Error, Result};
use crate::geometry::{ConvexRegion, Vec2};
use crate::grid::{GridSpec, Neighbourhood};
use crate::objective::HeadingMode;
use crate::random::SplitMix64;

/// Where a robot starts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotStart {
    /// Position, metres.
    pub position: Vec2,
    /// Heading, radians.
    pub heading: f64,
}

/// Everything that defines one run.
#[derive(Clone, Debug, PartialEq)]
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
];

/// The most robots [`Scenario::with_random_starts`] places.
pub const MAX_RANDOM_ROBOTS: usize = 1_000_000;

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
    /// A scenario with the paper's parameters (Section IV) and no robots yet.
    pub fn paper_defaults(name: &str, region: &[[f64; 2]], density: Density) -> Scenario {
        Scenario {
            name: name.to_string(),
            region: region.to_vec(),
            density,
            robots: Vec::new(),
            resolution: 0.4,
            vision_radius: 2.0,
            controller: ControllerParams::default(),
            neighbourhood: Neighbourhood::Eight,
            max_iterations: 1000,
            stall_iterations: 100,
        }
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
                    heading: 0.0,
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

    /// Checks the whole scenario; returns the validated region and grid geometry.
    pub fn validate(&self) -> Result<(ConvexRegion, GridSpec)> {
        let region = ConvexRegion::new(&self.region)?;
        positive("vision_radius", self.vision_radius)?;
        self.controller.validate()?;
        let spec = GridSpec::covering(&region, self.resolution)?;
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
        if self.stall_iterations == 0 {
            return Err(Error::param("stall_iterations", "must be at least 1"));
        }
        Ok((region, spec))
    }

    /// The same scenario with `count` robots at random start positions drawn from `seed`:
    /// uniform in the region, at least `min_separation` metres apart, headings uniform in
    /// (-π, π]. The same seed gives the same positions on every machine.
    pub fn with_random_starts(
        &self,
        count: usize,
        seed: u64,
        min_separation: f64,
    ) -> Result<Scenario> {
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
        let (lo, hi) = region.bounding_box();
        let mut rng = SplitMix64::new(seed);
        let sep = min_separation.max(1e-9);
        // Placed robots by bucket of side `sep`: a new one need only be compared with the
        // robots in the 3 x 3 buckets around it (the same test as against all of them).
        let bucket = |p: Vec2| {
            (
                ((p.x - lo.x) / sep).floor() as i64,
                ((p.y - lo.y) / sep).floor() as i64,
            )
        };
        let mut buckets: std::collections::HashMap<(i64, i64), Vec<Vec2>> = Default::default();
        let mut robots: Vec<RobotStart> = Vec::new();
        let attempts = 1000 * count + 1000;
        for _ in 0..attempts {
            if robots.len() == count {
                break;
            }
            let p = Vec2::new(
                lo.x + rng.next_f64() * (hi.x - lo.x),
                lo.y + rng.next_f64() * (hi.y - lo.y),
            );
            let heading = std::f64::consts::PI * (1.0 - 2.0 * rng.next_f64());
            if !region.contains(p) {
                continue;
            }
            let (bx, by) = bucket(p);
            let apart = (-1..=1).all(|dx| {
                (-1..=1).all(|dy| {
                    buckets
                        .get(&(bx + dx, by + dy))
                        .is_none_or(|near| near.iter().all(|q| (q - p).norm() >= sep))
                })
            });
            if apart {
                buckets.entry((bx, by)).or_default().push(p);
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
                     (placed {})",
                    robots.len()
                ),
            ));
        }
        let mut s = self.clone();
        s.robots = robots;
        Ok(s)
    }

    /// Reads a scenario from TOML text and validates it.
    pub fn from_toml_str(text: &str) -> Result<Scenario> {
        let file: ScenarioFile = toml::from_str(text).map_err(|e| scenario_error(&e, text))?;
        let scenario = file.into_scenario()?;
        scenario.validate()?;
        Ok(scenario)
    }

    /// Reads and validates the scenario file at `path`.
    pub fn from_toml_file(path: &std::path::Path) -> Result<Scenario> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::Io {
            path: path.display().to_string(),
            reason: e.to_string(),
        })?;
        Scenario::from_toml_str(&text)
    }

    /// The scenario as TOML text; [`Scenario::from_toml_str`] reads it back identical.
    pub fn to_toml_string(&self) -> String {
        // Serialising plain numbers, strings and arrays cannot fail.
        toml::to_string(&ScenarioFile::from_scenario(self))
            .unwrap_or_else(|e| format!("# scenario could not be written: {e}\n"))
    }
}

fn scenario_error(e: &toml::de::Error, text: &str) -> Error {
    let message = e.message().to_string();
    let reason = match e.span() {
        Some(span) => format!("{message} (at byte {})", span.start),
        None => message.clone(),
    };
    Error::InvalidScenario {
        key: error_key(&message, e.span().map(|s| s.start), text),
        reason,
    }
}

/// The key an error is about: the field serde names for a missing or unknown field, else
/// the key of the line the error points at, prefixed with its table (`robots.position`).
fn error_key(message: &str, at: Option<usize>, text: &str) -> String {
    let key = error_key_raw(message, at, text);
    if key.is_empty() {
        "<document>".to_string()
    } else {
        key
    }
}

fn error_key_raw(message: &str, at: Option<usize>, text: &str) -> String {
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
    if message.starts_with("missing field") || message.starts_with("unknown field") {
        if let Some(field) = message.split('`').nth(1) {
            return prefixed(field);
        }
    }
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

fn default_resolution() -> f64 {
    0.4
}
fn default_vision_radius() -> f64 {
    2.0
}
fn default_speed() -> f64 {
    0.4
}
fn default_theta() -> f64 {
    0.5
}
fn default_sigma() -> f64 {
    2.0
}
fn default_heading_mode() -> String {
    "local".into()
}
fn default_neighbourhood() -> i64 {
    8
}
fn default_true() -> bool {
    true
}
fn default_max_iterations() -> u64 {
    1000
}
fn default_stall_iterations() -> u64 {
    100
}
fn default_scale() -> f64 {
    1.0
}

/// The file form of a scenario (serde), kept apart from [`Scenario`] so the file format
/// can name things as users do.
/// A point `[x, y]` of a scenario file: exactly two numbers (serde's `[f64; 2]` would accept
/// and drop extra elements).
#[derive(Clone, Copy)]
struct Pair([f64; 2]);

impl Serialize for Pair {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        self.0.serialize(s)
    }
}

impl<'de> Deserialize<'de> for Pair {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        let v = Vec::<f64>::deserialize(d)?;
        match v.as_slice() {
            [x, y] => Ok(Pair([*x, *y])),
            _ => Err(serde::de::Error::invalid_length(
                v.len(),
                &"a point [x, y] of two numbers",
            )),
        }
    }
}

fn pairs(v: &[Pair]) -> Vec<[f64; 2]> {
    v.iter().map(|p| p.0).collect()
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    #[serde(default)]
    name: String,
    region: Vec<Pair>,
    #[serde(default = "default_resolution")]
    resolution: f64,
    #[serde(default = "default_vision_radius")]
    vision_radius: f64,
    #[serde(default = "default_speed")]
    speed: f64,
    #[serde(default = "default_theta")]
    theta: f64,
    #[serde(default = "default_sigma")]
    sigma: f64,
    #[serde(default = "default_heading_mode")]
    heading_mode: String,
    #[serde(default = "default_neighbourhood")]
    neighbourhood: i64,
    #[serde(default = "default_true")]
    stay_in_cell: bool,
    #[serde(default)]
    robot_radius: f64,
    #[serde(default = "default_max_iterations")]
    max_iterations: u64,
    #[serde(default = "default_stall_iterations")]
    stall_iterations: u64,
    #[serde(default)]
    density: DensityFile,
    robots: Vec<RobotFile>,
}

#[derive(Serialize, Deserialize, Default)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
enum DensityFile {
    #[default]
    Uniform,
    GaussianMixture {
        centres: Vec<Pair>,
        sigma: f64,
        #[serde(default = "default_scale")]
        scale: f64,
    },
    Grid {
        /// Rows of values, row 0 at the bottom (y = origin), shape (ny, nx).
        values: Vec<Vec<f64>>,
    },
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RobotFile {
    position: Pair,
    #[serde(default)]
    heading: f64,
}

impl ScenarioFile {
    fn into_scenario(self) -> Result<Scenario> {
        let density = match self.density {
            DensityFile::Uniform => Density::Uniform,
            DensityFile::GaussianMixture {
                centres,
                sigma,
                scale,
            } => Density::GaussianMixture {
                centres: centres.iter().map(|c| Vec2::new(c.0[0], c.0[1])).collect(),
                sigma,
                scale,
            },
            DensityFile::Grid { values } => {
                let ny = values.len();
                let nx = values.first().map_or(0, Vec::len);
                if let Some(r) = values.iter().position(|row| row.len() != nx) {
                    return Err(Error::InvalidScenario {
                        key: "density.values".into(),
                        reason: format!(
                            "row {r} has {} values, row 0 has {nx}: rows must be equally long",
                            values[r].len()
                        ),
                    });
                }
                Density::Grid {
                    values: values.into_iter().flatten().collect(),
                    ny,
                    nx,
                }
            }
        };
        Ok(Scenario {
            name: self.name,
            region: pairs(&self.region),
            density,
            robots: self
                .robots
                .iter()
                .map(|r| RobotStart {
                    position: Vec2::new(r.position.0[0], r.position.0[1]),
                    heading: r.heading,
                })
                .collect(),
            resolution: self.resolution,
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
        })
    }

    fn from_scenario(s: &Scenario) -> ScenarioFile {
        let density = match &s.density {
            Density::Uniform => DensityFile::Uniform,
            Density::GaussianMixture {
                centres,
                sigma,
                scale,
            } => DensityFile::GaussianMixture {
                centres: centres.iter().map(|c| Pair([c.x, c.y])).collect(),
                sigma: *sigma,
                scale: *scale,
            },
            Density::Grid { values, nx, .. } => DensityFile::Grid {
                values: values.chunks((*nx).max(1)).map(<[f64]>::to_vec).collect(),
            },
        };
        let c = &s.controller;
        ScenarioFile {
            name: s.name.clone(),
            region: s.region.iter().map(|&c| Pair(c)).collect(),
            resolution: s.resolution,
            vision_radius: s.vision_radius,
            speed: c.speed,
            theta: c.theta,
            sigma: c.sigma,
            heading_mode: c.heading_mode.name().into(),
            neighbourhood: s.neighbourhood.size() as i64,
            stay_in_cell: c.stay_in_cell,
            robot_radius: c.robot_radius,
            max_iterations: s.max_iterations,
            stall_iterations: s.stall_iterations,
            density,
            robots: s
                .robots
                .iter()
                .map(|r| RobotFile {
                    position: Pair([r.position.x, r.position.y]),
                    heading: r.heading,
                })
                .collect(),
        }
    }
}

impl Scenario {
    /// The paper's time-optimal exploration rate `2 N v r / A`, cells per iteration: N
    /// robots each sweeping a fresh strip of width `2 r` (vision radius) a distance `v`
    /// (speed) per iteration, over cells of area `A` (resolution squared). 50 for Fig. 7.
    pub fn time_optimal_rate(&self) -> f64 {
        2.0 * self.robots.len() as f64 * self.controller.speed * self.vision_radius
            / (self.resolution * self.resolution)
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

    #[test]
    fn missing_key_is_named() {
        let err = Scenario::from_toml_str("region = [[0,0],[1,0],[0,1]]\n").unwrap_err();
        match err {
            Error::InvalidScenario { key, .. } => assert_eq!(key, "robots"),
            other => panic!("{other:?}"),
        }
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
    fn scenario_file_errors_name_the_key_they_are_about() {
        let base = "region = [[0,0],[4,0],[0,4]]\n[[robots]]\nposition = [1, 1]\n";
        let key = |text: &str| match Scenario::from_toml_str(text).unwrap_err() {
            Error::InvalidScenario { key, .. } => key,
            other => panic!("{other:?}"),
        };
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
