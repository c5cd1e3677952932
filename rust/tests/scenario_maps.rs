//! Scenarios with walls: the `map`, `obstacles`, `sensor`, `partition` and `paths` keys, the
//! presets on the built-in maps, and the runs they give.

use discoverage::grid::state;
use discoverage::scenario::{CellKind, MapSource, PathSpace, SensorKind};
use discoverage::{Error, Scenario, Simulation, Truth, Vec2, MAPS, PRESETS};

/// The key a scenario document's error names.
fn key_of(text: &str) -> String {
    match Scenario::from_toml_str(text) {
        Err(Error::InvalidParameter { name, .. }) => name,
        other => panic!("expected a parameter error, got {other:?}"),
    }
}

const WALLED: &str = r#"
region = [[0, 0], [20, 0], [20, 10], [0, 10]]
resolution = 0.5
obstacles = [[[10.0, 0], [10.5, 0], [10.5, 8], [10.0, 8]]]
vision_radius = 3.0
robots = [[2.0, 5.0], [18.0, 5.0]]
"#;

#[test]
fn obstacles_in_a_region_are_walls_seen_by_line_of_sight_with_geodesic_cells() {
    let s = Scenario::from_toml_str(WALLED).unwrap();
    assert_eq!(s.sensor_kind(), SensorKind::LineOfSight);
    assert_eq!(s.cell_kind(), CellKind::Geodesic);
    assert_eq!(s.paths, PathSpace::Freespace);
    let m = s.map.as_ref().unwrap();
    assert!(matches!(&m.source, MapSource::Obstacles(o) if o.len() == 1));
    // The wall: the column of cells with centre x = 10.25 (10 < x < 10.5), rows 0-15.
    assert_eq!(m.map.counts().obstacle, 16);
    assert_eq!(m.map.counts().free, 40 * 20 - 16);
    // Reads back equal from its own TOML.
    let text = s.to_toml_string();
    assert!(text.contains("obstacles = "), "{text}");
    assert_eq!(Scenario::from_toml_str(&text).unwrap(), s);
}

#[test]
fn a_run_with_a_wall_never_enters_it_and_explores_every_cell() {
    let s = Scenario::from_toml_str(WALLED).unwrap();
    let mut sim = Simulation::new(&s).unwrap();
    let end = sim.run().unwrap();
    assert_eq!(end.name(), "complete");
    let Truth::Map(truth) = sim.world().truth() else {
        panic!("a scenario with walls has a map as its truth")
    };
    let spec = *truth.spec();
    assert_eq!(sim.cells_in_region(), 40 * 20 - 16);
    for (k, positions) in sim.history().positions.iter().enumerate() {
        for (i, p) in positions.iter().enumerate() {
            let (ix, iy) = spec.clamped_cell_of(*p);
            assert_eq!(
                truth.states()[iy * spec.nx + ix],
                state::FREE,
                "robot {i} at iteration {k} is at ({}, {}), in a wall",
                p.x,
                p.y
            );
        }
    }
}

#[test]
fn the_paper_run_is_the_same_to_the_last_bit_with_geodesic_cells_and_line_of_sight() {
    let paper = Scenario::preset("paper-fig7").unwrap();
    let mut walls_model = paper.clone();
    walls_model.sensor = Some(SensorKind::LineOfSight);
    walls_model.partition = Some(CellKind::Geodesic);
    let (mut a, mut b) = (
        Simulation::new(&paper).unwrap(),
        Simulation::new(&walls_model).unwrap(),
    );
    a.run().unwrap();
    b.run().unwrap();
    assert_eq!(a.history().positions, b.history().positions);
    assert_eq!(a.history().headings, b.history().headings);
    assert_eq!(a.history().metrics, b.history().metrics);
    assert_eq!(a.summary().iterations, 53);
    // An empty list of obstacles is no wall at all.
    let text = paper
        .to_toml_string()
        .replacen("[density]", "obstacles = []\n\n[density]", 1);
    let with_none = Scenario::from_toml_str(&text).unwrap();
    assert_eq!(with_none, paper);
    assert!(with_none.map.is_none());
}

#[test]
fn every_preset_on_a_map_validates_and_reads_back_equal() {
    let on_maps: Vec<&str> = PRESETS
        .iter()
        .map(|p| p.0)
        .filter(|n| n.starts_with("explore-"))
        .collect();
    assert_eq!(on_maps.len(), 10);
    // Every built-in map has its preset (`discoverage compare --maps NAME` takes it).
    for (map, _) in MAPS {
        let preset = format!("explore-{map}");
        assert!(on_maps.contains(&preset.as_str()), "{map} has no preset");
        assert_eq!(
            Scenario::preset(&preset).unwrap().map.unwrap().source,
            MapSource::Builtin(map.to_string())
        );
    }
    for name in on_maps {
        let s = Scenario::preset(name).unwrap();
        s.validate().unwrap();
        let m = s.map.as_ref().unwrap();
        assert!(matches!(m.source, MapSource::Builtin(_)), "{name}");
        assert_eq!(s.resolution, m.map.spec().resolution, "{name}");
        let text = s.to_toml_string();
        assert!(
            !text.contains("region"),
            "{name}: a map's rectangle is not written"
        );
        assert_eq!(Scenario::from_toml_str(&text).unwrap(), s, "{name}");
        // The team stands on free cells, 3 cells apart.
        let starts: Vec<Vec2> = s.robots.iter().map(|r| r.position).collect();
        m.check_starts(&starts).unwrap();
        for (i, p) in starts.iter().enumerate() {
            for q in &starts[i + 1..] {
                assert!((p - q).norm() >= 3.0 * s.resolution - 1e-9, "{name}");
            }
        }
    }
}

#[test]
fn an_inline_map_reads_back_equal_and_explores_its_room() {
    // A 6 x 4 room: a ring of walls around 4 x 2 free cells.
    let text = r#"
map = { resolution = 0.5, origin = [1.0, 2.0], states = [
    [2, 2, 2, 2, 2, 2],
    [2, 1, 1, 1, 1, 2],
    [2, 1, 1, 1, 1, 2],
    [2, 2, 2, 2, 2, 2],
] }
vision_radius = 1.0
speed = 0.25
robots = [[1.75, 2.75]]
"#;
    let s = Scenario::from_toml_str(text).unwrap();
    assert_eq!(
        s.region,
        vec![[1.0, 2.0], [4.0, 2.0], [4.0, 4.0], [1.0, 4.0]]
    );
    assert_eq!(s.resolution, 0.5);
    assert_eq!(Scenario::from_toml_str(&s.to_toml_string()).unwrap(), s);
    let mut sim = Simulation::new(&s).unwrap();
    assert_eq!(sim.cells_in_region(), 8);
    assert_eq!(sim.run().unwrap().name(), "complete");
}

#[test]
fn map_mistakes_name_their_key() {
    let robots = "robots = [[1.0, 1.0]]\n";
    // A map and a region: the region is the map's.
    assert_eq!(
        key_of(&format!(
            "map = \"maze-1\"\nregion = [[0, 0], [1, 0], [0, 1]]\n{robots}"
        )),
        "region"
    );
    // A map and obstacles.
    assert_eq!(
        key_of(&format!(
            "map = \"maze-1\"\nobstacles = [[[0, 0], [1, 0], [0, 1]]]\n{robots}"
        )),
        "obstacles"
    );
    // No such map; an image without its cell size; an image that is not there.
    assert_eq!(key_of(&format!("map = \"no-such-map\"\n{robots}")), "map");
    assert_eq!(key_of(&format!("map = \"floor.png\"\n{robots}")), "map");
    assert_eq!(
        key_of(&format!("map = {{ image = \"floor.png\" }}\n{robots}")),
        "map.resolution"
    );
    assert!(matches!(
        Scenario::from_toml_str(&format!(
            "map = {{ image = \"/no/such/floor.png\", resolution = 0.1 }}\n{robots}"
        )),
        Err(Error::Io { .. })
    ));
    // A resolution other than the map's.
    assert_eq!(
        key_of(&format!("map = \"maze-1\"\nresolution = 0.1\n{robots}")),
        "resolution"
    );
    // Convex cells with walls; unknown kinds.
    assert_eq!(
        key_of(&format!(
            "map = \"maze-1\"\npartition = \"convex\"\n{robots}"
        )),
        "partition"
    );
    assert_eq!(
        key_of(&format!("map = \"maze-1\"\nsensor = \"sonar\"\n{robots}")),
        "sensor"
    );
    assert_eq!(
        key_of(&format!("map = \"maze-1\"\npaths = \"straight\"\n{robots}")),
        "paths"
    );
    // An inline map with a bad state, or rows of different lengths.
    assert_eq!(
        key_of(&format!(
            "map = {{ resolution = 1.0, states = [[1, 7]] }}\n{robots}"
        )),
        "map.states"
    );
    assert_eq!(
        key_of(&format!(
            "map = {{ resolution = 1.0, states = [[1, 1], [1]] }}\n{robots}"
        )),
        "map.states"
    );
    // No region and no map.
    assert_eq!(key_of(robots), "region");
}

#[test]
fn a_start_inside_a_wall_is_refused_naming_the_robot() {
    let s = Scenario::from_toml_str(&WALLED.replace("[18.0, 5.0]", "[10.0, 5.0]"));
    match s {
        Err(Error::InvalidParameter { name, reason }) => {
            assert_eq!(name, "robots.position");
            assert!(reason.contains("robot 1 at (10, 5)"), "{reason}");
            assert!(reason.contains("obstacle"), "{reason}");
        }
        other => panic!("expected a parameter error, got {other:?}"),
    }
}

#[test]
fn random_starts_on_a_map_stand_on_its_ground_clear_of_walls() {
    let mut s = Scenario::preset("explore-office-1").unwrap();
    s.controller.robot_radius = 0.15;
    let r = s.with_random_starts(40, 9, 0.5).unwrap();
    assert_eq!(r.robots.len(), 40);
    assert_eq!(r, s.with_random_starts(40, 9, 0.5).unwrap(), "seeded");
    let m = s.map.as_ref().unwrap();
    let starts: Vec<Vec2> = s.robots.iter().map(|r| r.position).collect();
    let ground = m.ground(&starts).unwrap();
    let spec = *m.map.spec();
    let mut is_ground = vec![false; spec.len()];
    for &k in &ground {
        is_ground[k as usize] = true;
    }
    for (i, robot) in r.robots.iter().enumerate() {
        let p = robot.position;
        // Every cell the disc of radius 0.15 m touches is ground.
        for (dx, dy) in [
            (0.0, 0.0),
            (0.15, 0.0),
            (-0.15, 0.0),
            (0.0, 0.15),
            (0.0, -0.15),
        ] {
            let (ix, iy) = spec.clamped_cell_of(p + Vec2::new(dx, dy));
            assert!(is_ground[iy * spec.nx + ix], "robot {i} at {p:?}");
        }
        for q in &r.robots[i + 1..] {
            assert!((p - q.position).norm() >= 0.5);
        }
    }
    Simulation::new(&r).unwrap();
}

/// The Rust names are the Python ones (`cells_in_region`, `ControlDecision`); the old names
/// stay for one release as deprecated aliases of the same things.
#[test]
#[allow(deprecated)]
fn old_names_are_aliases_of_the_python_names() {
    let s = Scenario::preset("paper-fig7").unwrap();
    let sim = Simulation::new(&s).unwrap();
    assert_eq!(sim.region_cells(), sim.cells_in_region());
    let d: discoverage::Decision = discoverage::ControlDecision::default();
    assert!(d.headings.is_empty() && !d.geodesic);
}
