//! Occupancy maps: constructors, the ground truth of an exploration, ROS map_server files,
//! images, the generators and the built-in maps.

use discoverage::grid::{state, GridMap, GridSpec, Neighbourhood};
use discoverage::map::generate::{generate, Cave, Maze, Office, RandomObstacles, KINDS};
use discoverage::map::ros::{decode_image, parse_yaml, ImageFormat, Interpretation, Mode};
use discoverage::sensing::{DiscSensor, Truth};
use discoverage::{
    ConvexRegion, EndLimits, Error, OccupancyMap, Polygon, Scenario, Simulation, Vec2, World, MAPS,
};

const F: u8 = state::FREE;
const O: u8 = state::OBSTACLE;
const U: u8 = state::UNKNOWN;

/// A map from rows written top row first (as one reads a picture), 1 m cells at the origin.
fn picture(rows: &[&str]) -> OccupancyMap {
    let ny = rows.len();
    let nx = rows[0].len();
    let mut states = vec![U; nx * ny];
    for (r, row) in rows.iter().enumerate() {
        for (x, c) in row.chars().enumerate() {
            states[(ny - 1 - r) * nx + x] = match c {
                '.' => F,
                '#' => O,
                _ => U,
            };
        }
    }
    OccupancyMap::from_states(GridSpec::new(Vec2::zeros(), 1.0, nx, ny).unwrap(), states).unwrap()
}

fn square_region(side: f64) -> ConvexRegion {
    ConvexRegion::new(&[[0.0, 0.0], [side, 0.0], [side, side], [0.0, side]]).unwrap()
}

fn reason(e: &Error) -> String {
    e.to_string()
}

fn key_of(e: &Error) -> &str {
    match e {
        Error::InvalidScenario { key, .. } => key,
        other => panic!("expected a map file error, got {other:?}"),
    }
}

fn tmp_dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("discoverage-map-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

// ------------------------------------------------------------------------------------------
// Constructors
// ------------------------------------------------------------------------------------------

#[test]
fn a_region_map_frees_the_cells_of_for_region_and_leaves_the_rest_unknown() {
    let s = Scenario::preset("paper-fig7").unwrap();
    let region = ConvexRegion::new(&s.region).unwrap();
    let map = OccupancyMap::from_region(&region, 0.4).unwrap();
    let grid = GridMap::for_region(&region, 0.4).unwrap();
    assert_eq!(map.spec(), grid.spec());
    for (m, g) in map.states().iter().zip(grid.states()) {
        assert_eq!(*m == F, *g == U);
        assert_eq!(*m == U, *g == O);
    }
    let c = map.counts();
    assert_eq!(c.free, grid.count_states().unknown);
    assert_eq!(c.obstacle, 0);
    assert_eq!(c.free + c.unknown, map.spec().len());
}

#[test]
fn obstacle_polygons_take_the_cells_whose_centres_they_hold() {
    // 10 x 10 m of 1 m cells; a 2 x 3 box from (2, 2) and an L from (6, 5).
    let region = square_region(10.0);
    let boxed = Polygon::new(&[[2.0, 2.0], [4.0, 2.0], [4.0, 5.0], [2.0, 5.0]], "o").unwrap();
    let l = Polygon::new(
        &[
            [6.0, 5.0],
            [9.0, 5.0],
            [9.0, 6.0],
            [7.0, 6.0],
            [7.0, 8.0],
            [6.0, 8.0],
        ],
        "l",
    )
    .unwrap();
    let map = OccupancyMap::from_polygons(&region, &[boxed, l], 1.0).unwrap();
    let c = map.counts();
    // The box: columns 2..=3, rows 2..=4 (6 cells); the L: row 5 columns 6..=8 and column 6
    // rows 6..=7 (5 cells); its notch (7, 6), (8, 7) stays free.
    assert_eq!(c.obstacle, 11);
    assert_eq!(c.free, 89);
    let at = |x: usize, y: usize| map.states()[y * 10 + x];
    assert_eq!(at(2, 2), O);
    assert_eq!(at(3, 4), O);
    assert_eq!(at(4, 4), F);
    assert_eq!(at(8, 5), O);
    assert_eq!(at(6, 7), O);
    assert_eq!(at(7, 6), F);
    assert_eq!(at(8, 7), F);
}

#[test]
fn an_obstacle_outside_the_region_changes_nothing() {
    let region = ConvexRegion::new(&[[0.0, 0.0], [4.0, 0.0], [0.0, 4.0]]).unwrap();
    let far = Polygon::new(&[[3.0, 3.0], [9.0, 3.0], [9.0, 9.0], [3.0, 9.0]], "o").unwrap();
    let map = OccupancyMap::from_polygons(&region, &[far], 1.0).unwrap();
    assert_eq!(map, OccupancyMap::from_region(&region, 1.0).unwrap());
}

#[test]
fn states_other_than_unknown_free_obstacle_are_refused() {
    let spec = GridSpec::new(Vec2::zeros(), 1.0, 3, 2).unwrap();
    let e = OccupancyMap::from_states(spec, vec![F, F, state::FRONTIER, F, F, F]).unwrap_err();
    assert!(reason(&e).contains("column 2, row 0"), "{e}");
    let e = OccupancyMap::from_states(spec, vec![F; 5]).unwrap_err();
    assert!(
        reason(&e).contains("has 5 cells, expected 2 x 3 = 6"),
        "{e}"
    );
}

#[test]
fn cell_of_finds_the_cell_and_nothing_outside() {
    let map = picture(&["...", "..."]);
    assert_eq!(map.cell_of(Vec2::new(0.5, 0.5)), Some(0));
    assert_eq!(map.cell_of(Vec2::new(2.9, 1.9)), Some(5));
    assert_eq!(map.cell_of(Vec2::new(1.0, 1.0)), Some(4)); // on a line: the upper right
    assert_eq!(map.cell_of(Vec2::new(3.0, 0.5)), None);
    assert_eq!(map.cell_of(Vec2::new(-0.01, 0.5)), None);
    assert_eq!(map.cell_of(Vec2::new(f64::NAN, 0.5)), None);
}

// ------------------------------------------------------------------------------------------
// Reachability and the world's inputs
// ------------------------------------------------------------------------------------------

#[test]
fn reachability_crosses_a_diagonal_gap_with_8_neighbours_only() {
    let diagonal = picture(&[
        "..#", //
        "..#", "##.",
    ]);
    let r4 = diagonal
        .reachable_free(&[Vec2::new(0.5, 2.5)], Neighbourhood::Four)
        .unwrap();
    let r8 = diagonal
        .reachable_free(&[Vec2::new(0.5, 2.5)], Neighbourhood::Eight)
        .unwrap();
    assert_eq!(r4.iter().filter(|&&r| r).count(), 4);
    assert_eq!(r8.iter().filter(|&&r| r).count(), 5);
    assert!(r8[2] && !r4[2]); // (2, 0): the cell beyond the corner
}

#[test]
fn several_starts_reach_the_union_of_their_components() {
    let map = picture(&[
        "..#..", //
        "..#..",
    ]);
    let one = map
        .reachable_free(&[Vec2::new(0.5, 0.5)], Neighbourhood::Eight)
        .unwrap();
    let two = map
        .reachable_free(
            &[
                Vec2::new(0.5, 0.5),
                Vec2::new(4.5, 1.5),
                Vec2::new(1.5, 1.5),
            ],
            Neighbourhood::Eight,
        )
        .unwrap();
    assert_eq!(one.iter().filter(|&&r| r).count(), 4);
    assert_eq!(two.iter().filter(|&&r| r).count(), 8);
}

#[test]
fn a_start_outside_or_in_a_wall_is_an_error_naming_the_robot() {
    let map = picture(&[
        ".#x", //
        "...",
    ]);
    let starts = |p: Vec2| vec![Vec2::new(0.5, 0.5), p];
    let e = map
        .reachable_free(&starts(Vec2::new(5.0, 0.5)), Neighbourhood::Four)
        .unwrap_err();
    assert!(matches!(&e, Error::InvalidParameter { name, .. } if name == "starts"));
    assert!(
        reason(&e).contains("robot 1 at (5, 0.5) is outside the map"),
        "{e}"
    );
    let e = map
        .reachable_free(&starts(Vec2::new(1.5, 1.5)), Neighbourhood::Four)
        .unwrap_err();
    assert!(
        reason(&e).contains("robot 1 at (1.5, 1.5) is inside an obstacle cell (column 1, row 1)"),
        "{e}"
    );
    let e = map
        .reachable_free(&starts(Vec2::new(2.5, 1.5)), Neighbourhood::Four)
        .unwrap_err();
    assert!(reason(&e).contains("an unknown cell"), "{e}");
    let e = map.world_maps(&[], Neighbourhood::Four).unwrap_err();
    assert!(reason(&e).contains("at least one robot"), "{e}");
}

#[test]
fn world_maps_give_the_reachable_truth_and_a_belief_that_knows_only_the_unknown() {
    let map = picture(&[
        "xx....", //
        "x..#..", "...#..", "######", "..#...",
    ]);
    let w = map
        .world_maps(&[Vec2::new(1.5, 2.5)], Neighbourhood::Four)
        .unwrap();
    let Truth::Map(truth) = &w.truth else {
        panic!("a map's truth is a map")
    };
    // Reachable with 4 neighbours: the free cells above the long wall, round the short one.
    assert_eq!(w.ground_cells, 13);
    assert_eq!(truth.count_states().free, 13);
    let t = |x: usize, y: usize| truth.states()[y * 6 + x];
    assert_eq!(t(0, 2), F);
    assert_eq!(t(3, 3), O);
    assert_eq!(t(1, 0), O); // free in the map, below the wall: not ground
    assert_eq!(t(5, 4), F);
    assert_eq!(t(0, 4), O); // unknown in the map
    let b = w.belief.states();
    assert_eq!(w.belief.count_states().obstacle, 3);
    assert_eq!(b[4 * 6], O);
    assert_eq!(b[3 * 6], O);
    assert_eq!(b[3 * 6 + 3], U); // a wall is found by sensing
    assert_eq!(b[0], U); // and so is the free space beyond it
    assert_eq!(w.belief.spec(), map.spec());
}

#[test]
fn a_map_of_the_paper_region_runs_the_paper_run_to_the_last_digit() {
    let scenario = Scenario::preset("paper-fig7").unwrap();
    let region = ConvexRegion::new(&scenario.region).unwrap();
    let map = OccupancyMap::from_region(&region, scenario.resolution).unwrap();
    let starts: Vec<Vec2> = scenario.robots.iter().map(|r| r.position).collect();
    let w = map.world_maps(&starts, Neighbourhood::Four).unwrap();
    let sensor = DiscSensor::new(scenario.vision_radius);
    let world = World::new(
        w.truth,
        w.belief,
        scenario.density.clone(),
        scenario.neighbourhood,
        starts,
        scenario.robots.iter().map(|r| r.heading).collect(),
        EndLimits {
            max_iterations: scenario.max_iterations,
            stall_iterations: scenario.stall_iterations,
        },
        &sensor,
    )
    .unwrap();
    let mut on_map = Simulation::with_world(&scenario, world, Default::default()).unwrap();
    let mut paper = Simulation::new(&scenario).unwrap();
    on_map.run().unwrap();
    paper.run().unwrap();
    let (a, b) = (on_map.history(), paper.history());
    assert_eq!(a.metrics.len(), b.metrics.len());
    assert_eq!(a.positions, b.positions);
    assert_eq!(a.headings, b.headings);
    for (x, y) in a.metrics.iter().zip(&b.metrics) {
        assert_eq!(x, y);
    }
}

// ------------------------------------------------------------------------------------------
// Downsampling
// ------------------------------------------------------------------------------------------

#[test]
fn downsampling_keeps_any_obstacle_all_free_and_calls_the_rest_unknown() {
    let map = picture(&[
        "..x..", //
        ".....", "#....", ".....", "..x..",
    ]);
    let coarse = map.downsample(2).unwrap();
    assert_eq!((coarse.spec().nx, coarse.spec().ny), (3, 3));
    assert_eq!(coarse.spec().resolution, 2.0);
    assert_eq!(coarse.spec().origin, map.spec().origin);
    // Rows from the bottom: image rows 4,3 | 2,1 | 0 (+ a missing row).
    assert_eq!(
        coarse.states(),
        &[
            F, U, U, // bottom: (2, 0) unknown; the last column half outside
            O, F, U, // (0, 2) obstacle
            U, U, U, // the top row reaches past the map
        ]
    );
    assert_eq!(map.downsample(1).unwrap(), map);
    assert!(map.downsample(0).is_err());
}

// ------------------------------------------------------------------------------------------
// ROS map_server YAML
// ------------------------------------------------------------------------------------------

const YAML: &str = "\
# a map saved by map_saver
image: office.pgm
resolution: 0.050000
origin: [-10.000000, -4.5, 0.000000]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196

";

#[test]
fn a_map_saver_yaml_file_is_read() {
    let m = parse_yaml(YAML, "office.yaml").unwrap();
    assert_eq!(m.image, "office.pgm");
    assert_eq!(m.resolution, 0.05);
    assert_eq!(m.origin, Vec2::new(-10.0, -4.5));
    assert_eq!(m.interpretation, Interpretation::default());
    let m = parse_yaml(
        "---\nimage: \"my map.png\"  # quoted\nresolution: 1\norigin: [1, 2, 0]\nmode: raw\n\
         negate: true\nfree_thresh: 0.1\noccupied_thresh: 0.9\n",
        "m.yaml",
    )
    .unwrap();
    assert_eq!(m.image, "my map.png");
    assert_eq!(m.interpretation.mode, Mode::Raw);
    assert!(m.interpretation.negate);
    assert_eq!(m.interpretation.free_thresh, 0.1);
    assert_eq!(m.interpretation.occupied_thresh, 0.9);
}

#[test]
fn yaml_errors_name_the_key_and_the_file() {
    let cases: &[(&str, &str, &str)] = &[
        (
            "image: a.pgm\nresolution: 0.1\norigin: [0, 0, 0]\ncolour: red\n",
            "colour",
            "not a key",
        ),
        (
            "resolution: 0.1\norigin: [0, 0, 0]\n",
            "image",
            "required key `image` is missing",
        ),
        ("image: a.pgm\norigin: [0, 0, 0]\n", "resolution", "missing"),
        ("image: a.pgm\nresolution: 0.1\n", "origin", "missing"),
        (
            "image: a.pgm\nresolution: 0.1\norigin: [0, 0, 0.5]\n",
            "origin",
            "yaw is 0.5",
        ),
        (
            "image: a.pgm\nresolution: 0.1\norigin: [0, 0]\n",
            "origin",
            "[x, y, yaw]",
        ),
        (
            "image: a.pgm\nresolution: 0.1\norigin: [0, x, 0]\n",
            "origin",
            "\"x\" is not",
        ),
        (
            "image: a.pgm\nresolution: -1\norigin: [0, 0, 0]\n",
            "resolution",
            "positive",
        ),
        (
            "image: a.pgm\nresolution: .inf\norigin: [0, 0, 0]\n",
            "resolution",
            "finite",
        ),
        (
            "image: a.pgm\nresolution: 1\norigin: [0, 0, 0]\nmode: fancy\n",
            "mode",
            "trinary",
        ),
        (
            "image: a.pgm\nresolution: 1\norigin: [0, 0, 0]\nnegate: 2\n",
            "negate",
            "0 or 1",
        ),
        (
            "image: a.pgm\nresolution: 1\norigin: [0, 0, 0]\nfree_thresh: 0.8\n",
            "free_thresh",
            "above occupied_thresh",
        ),
        (
            "image: a.pgm\nresolution: 1\norigin: [0, 0, 0]\noccupied_thresh: 1.5\n",
            "occupied_thresh",
            "[0, 1]",
        ),
        ("image: a.pgm\nimage: b.pgm\n", "image", "given twice"),
        ("image: a.pgm\n  resolution: 1\n", "line 2", "indented"),
        ("image a.pgm\n", "line 1", "not `key: value`"),
        ("image:\n", "image", "no value"),
        (
            "image: a.pgm\nresolution: 1\norigin: [0, 0, 0\n",
            "origin",
            "close with `]`",
        ),
        ("image: {a: 1}\n", "image", "beyond"),
    ];
    for (text, key, words) in cases {
        let e = parse_yaml(text, "dir/map.yaml").unwrap_err();
        assert_eq!(key_of(&e), *key, "{text:?}: {e}");
        let r = reason(&e);
        assert!(r.contains("dir/map.yaml"), "{r}");
        assert!(r.contains(words), "{text:?}: {r}");
    }
}

// ------------------------------------------------------------------------------------------
// Pixel values
// ------------------------------------------------------------------------------------------

fn grey_states(values: &[u8], interpretation: &Interpretation) -> Vec<u8> {
    let mut pgm = format!("P5 {} 1 255\n", values.len()).into_bytes();
    pgm.extend_from_slice(values);
    let map =
        OccupancyMap::from_image_bytes(&pgm, "t.pgm", 1.0, Vec2::zeros(), interpretation).unwrap();
    map.into_states()
}

#[test]
fn trinary_thresholds_are_strict_as_in_map_server() {
    // p = (255 - v) / 255: occupied when p > 0.65 (v <= 89), free when p < 0.196 (v >= 206).
    let values = [0u8, 89, 90, 128, 205, 206, 254, 255];
    let t = Interpretation::default();
    assert_eq!(grey_states(&values, &t), [O, O, U, U, U, F, F, F]);
    let negated = Interpretation { negate: true, ..t };
    assert_eq!(grey_states(&values, &negated), [F, U, U, U, O, O, O, O]);
    // A threshold that a value meets exactly is not passed: 51 / 255 == 0.2.
    let exact = Interpretation {
        free_thresh: 0.2,
        ..t
    };
    assert_eq!(grey_states(&[204, 205], &exact), [U, F]);
}

#[test]
fn scale_mode_reads_graded_values_as_unknown_but_map_servers_zero_as_free() {
    let s = Interpretation {
        mode: Mode::Scale,
        ..Interpretation::default()
    };
    // 205: p just above free_thresh, 99 * ratio truncates to 0, which map_server calls free.
    // 150: p = 0.41, graded 47: unknown.
    assert_eq!(grey_states(&[0, 150, 205, 254], &s), [O, U, F, F]);
    assert_eq!(s.occupancy_value(&[150]), 47);
    assert_eq!(s.occupancy_value(&[205]), 0);
    // Transparency is unknown between the thresholds only.
    assert_eq!(s.occupancy_value(&[150, 0]), -1);
    assert_eq!(s.occupancy_value(&[150, 255]), 47);
    assert_eq!(s.occupancy_value(&[0, 0]), 100);
}

#[test]
fn raw_mode_takes_the_pixel_as_the_value() {
    let r = Interpretation {
        mode: Mode::Raw,
        ..Interpretation::default()
    };
    assert_eq!(grey_states(&[0, 100, 50, 255, 101], &r), [F, O, U, U, U]);
    let rn = Interpretation { negate: true, ..r };
    assert_eq!(grey_states(&[255, 155, 0], &rn), [F, O, U]);
}

#[test]
fn trinary_averages_alpha_in_as_map_server_does() {
    let t = Interpretation::default();
    // Grey + alpha: (0 + 255) / 2 = 127.5, p = 0.5: unknown, though the grey is black.
    assert_eq!(t.occupancy_value(&[0, 255]), -1);
    assert_eq!(t.occupancy_value(&[254, 255]), 0);
    assert_eq!(t.occupancy_value(&[0, 0, 0]), 100);
    assert_eq!(t.occupancy_value(&[0, 0, 0, 0]), 100);
    // RGBA black, opaque: (0 + 0 + 0 + 255) / 4 = 63.75, p = 0.75: still occupied.
    assert_eq!(t.occupancy_value(&[0, 0, 0, 255]), 100);
    assert_eq!(t.occupancy_value(&[100, 100, 100, 255]), -1);
}

// ------------------------------------------------------------------------------------------
// Images
// ------------------------------------------------------------------------------------------

fn png_of(
    width: u32,
    height: u32,
    colour: png::ColorType,
    depth: png::BitDepth,
    data: &[u8],
) -> Vec<u8> {
    let mut out = Vec::new();
    {
        let mut e = png::Encoder::new(&mut out, width, height);
        e.set_color(colour);
        e.set_depth(depth);
        let mut w = e.write_header().unwrap();
        w.write_image_data(data).unwrap();
    }
    out
}

#[test]
fn image_rows_are_flipped_so_the_bottom_row_is_row_0() {
    // Top row black (occupied), bottom row white (free).
    let pgm = b"P5\n2 2\n255\n\x00\x00\xfe\xfe";
    let m = OccupancyMap::from_image_bytes(
        pgm,
        "t",
        0.5,
        Vec2::new(1.0, 2.0),
        &Interpretation::default(),
    )
    .unwrap();
    assert_eq!(m.states(), &[F, F, O, O]);
    assert_eq!(m.spec().origin, Vec2::new(1.0, 2.0));
    assert_eq!(m.cell_of(Vec2::new(1.1, 2.1)), Some(0));
    let png = png_of(
        2,
        2,
        png::ColorType::Grayscale,
        png::BitDepth::Eight,
        &[0, 0, 254, 254],
    );
    let p = OccupancyMap::from_image_bytes(
        &png,
        "t.png",
        0.5,
        Vec2::new(1.0, 2.0),
        &Interpretation::default(),
    )
    .unwrap();
    assert_eq!(p, m);
}

#[test]
fn plain_pgm_with_comments_and_a_small_maxval_is_scaled_to_255() {
    let pgm = b"P2\n# a comment\n3 1 # width height\n1\n0 1\n# more\n 1\n";
    let img = decode_image(pgm, "t.pgm").unwrap();
    assert_eq!((img.width, img.height, img.channels), (3, 1, 1));
    assert_eq!(img.data, vec![0, 255, 255]);
    let p5 = b"P5 2 1 15\n\x00\x0f";
    assert_eq!(decode_image(p5, "t").unwrap().data, vec![0, 255]);
}

#[test]
fn bad_images_are_errors_naming_the_file() {
    let cases: &[(&[u8], &str)] = &[
        (b"P5\n2 2\n255\n\x00\x00\xfe", "truncated"),
        (b"P5\n2 2\n65535\n", "maxval is 65535"),
        (b"P5\n2 2\n0\n", "maxval is 0"),
        (b"P2\n2 1\n10\n3 11\n", "11, above maxval 10"),
        (b"P2\n2 1\n10\n3\n", "expected 2 numbers"),
        (b"P5\n0 2\n255\n", "no pixels"),
        (b"P5\nx 2\n255\n", "width"),
        (b"P6\n1 1\n255\nabc", "colour PPM"),
        (b"GIF89a", "not a PGM"),
        (b"\x89PNG\r\n\x1a\nbroken", "bad PNG"),
    ];
    for (bytes, words) in cases {
        let e = decode_image(bytes, "maps/bad.img").unwrap_err();
        assert_eq!(key_of(&e), "image");
        let r = reason(&e);
        assert!(
            r.contains("maps/bad.img") && r.contains(words),
            "{words}: {r}"
        );
    }
    let sixteen = png_of(
        1,
        1,
        png::ColorType::Grayscale,
        png::BitDepth::Sixteen,
        &[0, 0],
    );
    let e = decode_image(&sixteen, "deep.png").unwrap_err();
    assert!(reason(&e).contains("16-bit"), "{e}");
}

#[test]
fn a_colour_image_is_read_only_when_it_is_grey() {
    let t = Interpretation::default();
    let grey_rgb = png_of(
        2,
        1,
        png::ColorType::Rgb,
        png::BitDepth::Eight,
        &[0, 0, 0, 254, 254, 254],
    );
    let m = OccupancyMap::from_image_bytes(&grey_rgb, "g.png", 1.0, Vec2::zeros(), &t).unwrap();
    assert_eq!(m.states(), &[O, F]);
    let red = png_of(
        2,
        1,
        png::ColorType::Rgb,
        png::BitDepth::Eight,
        &[0, 0, 0, 255, 0, 0],
    );
    let e = OccupancyMap::from_image_bytes(&red, "red.png", 1.0, Vec2::zeros(), &t).unwrap_err();
    let r = reason(&e);
    assert!(r.contains("red.png") && r.contains("not greyscale"), "{r}");
    assert!(
        r.contains("column 1, row 0") && r.contains("(255, 0, 0)"),
        "{r}"
    );
    // A low-bit-depth grey PNG is expanded to 8 bits: 1-bit 0 and 1 are 0 and 255.
    let one_bit = png_of(
        8,
        1,
        png::ColorType::Grayscale,
        png::BitDepth::One,
        &[0b0101_0101],
    );
    let m = OccupancyMap::from_image_bytes(&one_bit, "b.png", 1.0, Vec2::zeros(), &t).unwrap();
    assert_eq!(m.states(), &[O, F, O, F, O, F, O, F]);
}

// ------------------------------------------------------------------------------------------
// Files: round trips and missing files
// ------------------------------------------------------------------------------------------

fn three_state_map() -> OccupancyMap {
    let spec = GridSpec::new(Vec2::new(-3.25, 7.5), 0.05, 7, 5).unwrap();
    let states = (0..35).map(|k| [F, O, U][(k * k + k / 3) % 3]).collect();
    OccupancyMap::from_states(spec, states).unwrap()
}

#[test]
fn writing_then_reading_a_ros_map_gives_the_same_map() {
    let dir = tmp_dir("roundtrip");
    let map = three_state_map();
    for format in [None, Some(ImageFormat::Png)] {
        let path = dir.join("office.yaml");
        map.write_file(&path, format).unwrap();
        let image = dir.join(format!(
            "office.{}",
            format.unwrap_or(ImageFormat::Pgm).extension()
        ));
        assert!(image.exists());
        let back = OccupancyMap::from_ros_file(&path).unwrap();
        assert_eq!(back, map);
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.contains("origin: [-3.25, 7.5, 0]"), "{text}");
    }
    // An image alone, with the resolution and origin given again.
    for name in ["alone.pgm", "alone.png"] {
        let path = dir.join(name);
        map.write_file(&path, None).unwrap();
        let back = OccupancyMap::from_image_file(
            &path,
            0.05,
            Vec2::new(-3.25, 7.5),
            &Interpretation::default(),
        )
        .unwrap();
        assert_eq!(back, map);
    }
    let e = map.write_file(&dir.join("map.bmp"), None).unwrap_err();
    assert!(reason(&e).contains(".yaml"), "{e}");
    let e = map
        .write_file(&dir.join("map.pgm"), Some(ImageFormat::Png))
        .unwrap_err();
    assert!(reason(&e).contains("image_format"), "{e}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn written_pixels_are_those_of_map_saver_top_row_first() {
    let map = picture(&[".#", "x."]);
    let pgm = map.to_pgm();
    assert!(pgm.starts_with(b"P5\n# CREATOR: discoverage "));
    assert!(pgm.ends_with(b"\n2 2\n255\n\xfe\x00\xcd\xfe"));
    let files = map.ros_files("small.yaml", ImageFormat::Pgm).unwrap();
    assert_eq!(files[0].0, "small.yaml");
    assert_eq!(files[1].0, "small.pgm");
    let yaml = String::from_utf8(files[0].1.clone()).unwrap();
    assert_eq!(
        yaml,
        "image: small.pgm\nmode: trinary\nresolution: 1\norigin: [0, 0, 0]\nnegate: 0\n\
         occupied_thresh: 0.65\nfree_thresh: 0.196\n"
    );
}

#[test]
fn a_missing_image_or_yaml_file_is_an_io_error_naming_its_path() {
    let dir = tmp_dir("missing");
    let yaml = dir.join("lost.yaml");
    std::fs::write(
        &yaml,
        "image: nowhere.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n",
    )
    .unwrap();
    let e = OccupancyMap::from_ros_file(&yaml).unwrap_err();
    match &e {
        Error::Io { path, reason } => {
            assert!(path.ends_with("nowhere.pgm"), "{path}");
            assert!(reason.contains("lost.yaml"), "{reason}");
        }
        other => panic!("{other:?}"),
    }
    let e = OccupancyMap::from_ros_file(&dir.join("absent.yaml")).unwrap_err();
    assert!(
        matches!(&e, Error::Io { path, .. } if path.ends_with("absent.yaml")),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(dir);
}

// ------------------------------------------------------------------------------------------
// Built-in maps
// ------------------------------------------------------------------------------------------

#[test]
fn the_real_maps_have_the_cells_of_their_images() {
    let hall = OccupancyMap::builtin("hall-full").unwrap();
    let s = hall.spec();
    assert_eq!((s.nx, s.ny, s.resolution), (700, 650, 0.04));
    assert_eq!(s.origin, Vec2::new(-10.0, -10.0));
    let c = hall.counts();
    // The histogram of mrpt_uwb_demo.png: 254 free, 0 occupied, 205 unknown.
    assert_eq!((c.free, c.obstacle, c.unknown), (96346, 4338, 354316));
    let campus = OccupancyMap::builtin("campus-full").unwrap();
    let s = campus.spec();
    assert_eq!((s.nx, s.ny, s.resolution), (1888, 2738, 0.08));
    assert_eq!(s.origin, Vec2::new(-10.0, -127.040001));
    let c = campus.counts();
    assert_eq!((c.free, c.obstacle, c.unknown), (1888269, 27656, 3253419));
}

#[test]
fn the_downsampled_real_maps_keep_every_wall() {
    let fine = OccupancyMap::builtin("campus-full").unwrap();
    let coarse = OccupancyMap::builtin("campus").unwrap();
    let s = coarse.spec();
    assert_eq!((s.nx, s.ny, s.resolution), (944, 1369, 0.16));
    let c = coarse.counts();
    assert_eq!((c.free, c.obstacle, c.unknown), (439382, 16702, 836252));
    // Every fine obstacle cell lies in a coarse obstacle cell.
    let fs = fine.spec();
    for (k, &v) in fine.states().iter().enumerate() {
        if v == O {
            let (x, y) = (k % fs.nx / 2, k / fs.nx / 2);
            assert_eq!(coarse.states()[y * s.nx + x], O);
        }
    }
    let hall = OccupancyMap::builtin("hall").unwrap();
    let s = hall.spec();
    assert_eq!((s.nx, s.ny, s.resolution), (350, 325, 0.08));
    let c = hall.counts();
    assert_eq!((c.free, c.obstacle, c.unknown), (23095, 1991, 88664));
}

#[test]
fn every_builtin_map_loads_and_an_unknown_name_lists_them() {
    for (name, description) in MAPS {
        let m = OccupancyMap::builtin(name).unwrap();
        assert!(m.counts().free > 1000, "{name}");
        assert!(!description.is_empty());
    }
    let e = OccupancyMap::builtin("atlantis").unwrap_err();
    let r = reason(&e);
    assert!(
        r.contains("atlantis") && r.contains("office-1") && r.contains("campus"),
        "{r}"
    );
}

// ------------------------------------------------------------------------------------------
// Generators
// ------------------------------------------------------------------------------------------

/// Free cells that one 4-connected flood fill from the first free cell does not reach.
fn unreached_free(map: &OccupancyMap) -> usize {
    let s = map.spec();
    let first = map.states().iter().position(|&v| v == F).unwrap();
    let p = s.centre(first);
    let reached = map.reachable_free(&[p], Neighbourhood::Four).unwrap();
    map.counts().free - reached.iter().filter(|&&r| r).count()
}

fn walled_in(map: &OccupancyMap) -> bool {
    let s = map.spec();
    let st = map.states();
    (0..s.nx).all(|x| st[x] == O && st[(s.ny - 1) * s.nx + x] == O)
        && (0..s.ny).all(|y| st[y * s.nx] == O && st[y * s.nx + s.nx - 1] == O)
}

#[test]
fn generators_give_the_same_map_for_the_same_seed_everywhere() {
    // Checksums of the states: a change means every seed's map changed, which breaks the
    // promise that a seed names one map on every machine. Change them only on purpose.
    let pinned: &[(&str, u64, (usize, usize), u64)] = &[
        ("office", 1, (200, 150), 0x6eec3009f8859ed6),
        ("cave", 1, (200, 150), 0x421d436209d7f877),
        ("maze", 1, (120, 120), 0x708aa260f9b88b65),
        ("random_obstacles", 1, (150, 150), 0xc37d7a04f50c9070),
    ];
    for &(kind, seed, shape, sum) in pinned {
        let m = generate(kind, seed, &[]).unwrap();
        assert_eq!((m.spec().nx, m.spec().ny), shape, "{kind}");
        assert_eq!(
            m.checksum(),
            sum,
            "{kind} seed {seed}: checksum {:#x}",
            m.checksum()
        );
        assert_eq!(generate(kind, seed, &[]).unwrap(), m);
        assert_ne!(generate(kind, seed + 1, &[]).unwrap(), m, "{kind}");
    }
}

#[test]
fn every_generated_map_is_walled_in_and_connected() {
    for kind in KINDS {
        for seed in 0..6 {
            let m = generate(kind.name, seed, &[]).unwrap();
            assert!(walled_in(&m), "{} {seed}", kind.name);
            assert_eq!(unreached_free(&m), 0, "{} {seed}", kind.name);
            assert_eq!(m.counts().unknown, 0);
            assert_eq!(m.spec().origin, Vec2::zeros());
        }
    }
}

#[test]
fn an_office_has_rooms_that_are_neither_tiny_nor_the_whole_floor() {
    let o = Office::default();
    for seed in 0..4 {
        let m = o.generate(seed).unwrap();
        let free = m.counts().free as f64 / m.spec().len() as f64;
        // Walls one cell thick every 2.5 to 5 m of 0.2 m cells: 85 to 95 % floor.
        assert!((0.85..0.95).contains(&free), "seed {seed}: {free}");
    }
    // Bigger rooms, fewer walls.
    let big = Office {
        room_size: 10.0,
        ..o
    }
    .generate(0)
    .unwrap();
    assert!(big.counts().obstacle < o.generate(0).unwrap().counts().obstacle);
}

#[test]
fn a_perfect_maze_has_exactly_the_cells_of_a_spanning_tree() {
    // 24 m of 0.2 m cells, 8-cell corridors, 2-cell walls: 11 x 11 lattice cells; a tree on
    // 121 lattice cells opens 120 walls of 8 x 2 cells.
    let m = Maze::default().generate(5).unwrap();
    assert_eq!(m.counts().free, 121 * 64 + 120 * 16);
    let narrow = Maze {
        corridor_width: 0.2,
        wall_thickness: 0.2,
        ..Maze::default()
    }
    .generate(5)
    .unwrap();
    // 119 / 2 = 59 lattice cells each way.
    assert_eq!(narrow.counts().free, 59 * 59 + (59 * 59 - 1));
}

#[test]
fn a_cave_is_about_half_open() {
    for seed in 0..6 {
        let m = Cave::default().generate(seed).unwrap();
        let free = m.counts().free as f64 / m.spec().len() as f64;
        assert!((0.35..0.7).contains(&free), "seed {seed}: {free}");
    }
    let dense = Cave {
        fill: 0.55,
        ..Cave::default()
    };
    let loose = Cave {
        fill: 0.35,
        ..Cave::default()
    };
    assert!(dense.generate(1).unwrap().counts().free < loose.generate(1).unwrap().counts().free);
}

#[test]
fn random_obstacles_cover_the_density_asked_for() {
    for density in [0.05, 0.15, 0.3] {
        for seed in 0..4 {
            let g = RandomObstacles {
                density,
                ..RandomObstacles::default()
            };
            let m = g.generate(seed).unwrap();
            let s = m.spec();
            let floor = ((s.nx - 2) * (s.ny - 2)) as f64;
            let border = (s.len() as f64) - floor;
            let covered = (m.counts().obstacle as f64 - border) / floor;
            // At least the density; above it by one last obstacle and the pockets at most.
            assert!(covered >= density, "{density} seed {seed}: {covered}");
            assert!(covered < density + 0.05, "{density} seed {seed}: {covered}");
        }
    }
    let empty = RandomObstacles {
        density: 0.0,
        ..RandomObstacles::default()
    }
    .generate(3)
    .unwrap();
    assert_eq!(empty.counts().obstacle, 150 * 4 - 4);
}

#[test]
fn generator_parameters_are_checked_by_name() {
    type Case<'a> = (&'a str, &'a [(&'a str, f64)], &'a str, &'a str);
    let cases: &[Case] = &[
        ("office", &[("colour", 1.0)], "colour", "room_size"),
        ("office", &[("resolution", 0.0)], "resolution", "positive"),
        (
            "office",
            &[("resolution", 0.001)],
            "resolution",
            "more than",
        ),
        ("office", &[("width", -3.0)], "width", "positive"),
        (
            "office",
            &[("room_size", 0.3)],
            "room_size",
            "at least 3 cells",
        ),
        ("cave", &[("fill", 0.9)], "fill", "[0, 0.75]"),
        ("cave", &[("steps", 2.5)], "steps", "whole number"),
        ("maze", &[("width", 1.0)], "width", "one corridor"),
        (
            "random_obstacles",
            &[("max_size", 0.2)],
            "max_size",
            "below min_size",
        ),
        (
            "random_obstacles",
            &[("density", 0.95)],
            "density",
            "[0, 0.8]",
        ),
        (
            "random_obstacles",
            &[("discs", f64::NAN)],
            "discs",
            "[0, 1]",
        ),
    ];
    for (kind, params, name, words) in cases {
        let e = generate(kind, 1, params).unwrap_err();
        match &e {
            Error::InvalidParameter { name: n, reason } => {
                assert_eq!(n, name, "{e}");
                assert!(reason.contains(words), "{e}");
            }
            other => panic!("{other:?}"),
        }
    }
    let e = generate("castle", 1, &[]).unwrap_err();
    assert!(
        reason(&e).contains("office, cave, maze, random_obstacles"),
        "{e}"
    );
}

/// CRC-32 (IEEE) of PNG chunks, bit by bit.
fn crc32(data: &[u8]) -> u32 {
    let mut c = !0u32;
    for &b in data {
        c ^= b as u32;
        for _ in 0..8 {
            c = if c & 1 != 0 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
    }
    !c
}

/// A PNG whose header claims `width` x `height` grey pixels, with almost no data.
fn png_header_only(width: u32, height: u32) -> Vec<u8> {
    let mut ihdr = b"IHDR".to_vec();
    ihdr.extend(width.to_be_bytes());
    ihdr.extend(height.to_be_bytes());
    ihdr.extend([8, 0, 0, 0, 0]);
    let mut out = b"\x89PNG\r\n\x1a\n".to_vec();
    out.extend(13u32.to_be_bytes());
    out.extend(&ihdr);
    out.extend(crc32(&ihdr).to_be_bytes());
    let idat = b"IDAT\x78\x9c\x03\x00";
    out.extend(4u32.to_be_bytes());
    out.extend(idat);
    out.extend(crc32(idat).to_be_bytes());
    out
}

#[test]
fn a_header_that_claims_a_huge_image_fails_without_allocating_it() {
    let start = std::time::Instant::now();
    let cases: Vec<(Vec<u8>, &str)> = vec![
        (
            b"P2 30000 30000 255\n1 2 3".to_vec(),
            "expected 900000000 numbers",
        ),
        (b"P5 30000 30000 255\n\x00".to_vec(), "truncated"),
        (b"P5 40000 40000 255\n\x00".to_vec(), "more than the limit"),
        (png_header_only(100000, 100000), "more than the limit"),
        (png_header_only(3, 2), "bad PNG"),
    ];
    for (bytes, words) in cases {
        let e = decode_image(&bytes, "huge").unwrap_err();
        assert!(reason(&e).contains(words), "{words}: {e}");
    }
    assert!(start.elapsed().as_secs_f64() < 5.0);
}
