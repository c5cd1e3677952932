//! The built-in named maps: generated ones (from fixed parameters and seeds, made when asked
//! for) and two real laser maps from MRPT, compiled into the crate (BSD-3-Clause, see
//! `rust/maps/LICENSE-MRPT`).

use crate::error::{Error, Result};

use super::generate::{Cave, Maze, Office, RandomObstacles};
use super::OccupancyMap;

/// The built-in maps: name and description.
pub const MAPS: &[(&str, &str)] = &[
    (
        "office-1",
        "generated office, 40 x 30 m, 0.2 m cells: rooms off a grid of corridors (seed 1)",
    ),
    (
        "office-2",
        "generated office, 60 x 40 m, 0.2 m cells, rooms up to 6 m (seed 2)",
    ),
    ("cave-1", "generated cave, 40 x 30 m, 0.2 m cells (seed 1)"),
    (
        "cave-2",
        "generated cave, 60 x 45 m, 0.2 m cells, wider passages (seed 2)",
    ),
    (
        "maze-1",
        "generated perfect maze, 24 x 24 m, 0.2 m cells, 1.6 m corridors (seed 1)",
    ),
    (
        "obstacles-1",
        "generated open floor with random boxes and discs, 30 x 30 m, 0.2 m cells (seed 1)",
    ),
    (
        "hall",
        "real laser map (MRPT): an indoor hall with two round pillars and a side room, \
         28 x 26 m, downsampled to 0.08 m cells",
    ),
    ("hall-full", "the hall at the laser map's own 0.04 m cells"),
    (
        "campus",
        "real laser map (MRPT, Malaga 2006): a university building, long corridors, offices, \
         a hall, 151 x 219 m, downsampled to 0.16 m cells",
    ),
    (
        "campus-full",
        "the campus at the laser map's own 0.08 m cells",
    ),
];

const HALL_YAML: &str = include_str!("../../maps/mrpt_uwb_demo.yaml");
const HALL_PNG: &[u8] = include_bytes!("../../maps/mrpt_uwb_demo.png");
const CAMPUS_YAML: &str = include_str!("../../maps/malaga_campus_2006.yaml");
const CAMPUS_PNG: &[u8] = include_bytes!("../../maps/malaga_campus_2006.png");

/// The built-in map `name`.
pub fn load(name: &str) -> Result<OccupancyMap> {
    match name {
        "office-1" => Office::default().generate(1),
        "office-2" => Office {
            width: 60.0,
            height: 40.0,
            room_size: 6.0,
            ..Office::default()
        }
        .generate(2),
        "cave-1" => Cave::default().generate(1),
        "cave-2" => Cave {
            width: 60.0,
            height: 45.0,
            feature_size: 0.6,
            fill: 0.45,
            steps: 4,
            ..Cave::default()
        }
        .generate(2),
        "maze-1" => Maze::default().generate(1),
        "obstacles-1" => RandomObstacles::default().generate(1),
        "hall" => real("mrpt_uwb_demo", HALL_YAML, HALL_PNG)?.downsample(2),
        "hall-full" => real("mrpt_uwb_demo", HALL_YAML, HALL_PNG),
        "campus" => real("malaga_campus_2006", CAMPUS_YAML, CAMPUS_PNG)?.downsample(2),
        "campus-full" => real("malaga_campus_2006", CAMPUS_YAML, CAMPUS_PNG),
        _ => Err(Error::param(
            "name",
            format!(
                "no built-in map {name:?}; the maps are {}",
                MAPS.iter().map(|m| m.0).collect::<Vec<_>>().join(", ")
            ),
        )),
    }
}

/// A map shipped as a map_server YAML file and its PNG.
fn real(stem: &str, yaml: &str, png: &'static [u8]) -> Result<OccupancyMap> {
    OccupancyMap::from_ros_yaml_str(yaml, &format!("{stem}.yaml"), |image| {
        if image == format!("{stem}.png") {
            Ok((png.to_vec(), image.to_string()))
        } else {
            Err(Error::Io {
                path: image.to_string(),
                reason: "not an image shipped with the crate".into(),
            })
        }
    })
}
