//! Reading a robot stack's occupancy grid: the row rasteriser gives exactly the map of a
//! per-cell inside test, and bad values are reported as before.

use discoverage::error::Error;
use discoverage::grid::{state, GridMap, GridSpec};
use discoverage::occupancy::{OccupancyThresholds, OccupancyValue};
use discoverage::{ConvexRegion, Vec2};
use proptest::prelude::*;

/// The conversion as the bindings did it: every cell tested with `contains`, row-major, the
/// first bad value of a cell in the region reported.
fn per_cell<T: OccupancyValue + Into<i64>>(
    spec: &GridSpec,
    region: &ConvexRegion,
    values: &[T],
    free: i64,
    occupied: i64,
) -> Result<Vec<u8>, Error> {
    let mut states = Vec::with_capacity(spec.len());
    for iy in 0..spec.ny {
        for ix in 0..spec.nx {
            let v: i64 = values[iy * spec.nx + ix].into();
            let s = match v {
                _ if !region.contains(spec.centre_of(ix, iy)) => state::OBSTACLE,
                -1 => state::UNKNOWN,
                v if (0..=free).contains(&v) => state::FREE,
                v if (occupied..=100).contains(&v) => state::OBSTACLE,
                v if (0..=100).contains(&v) => state::UNKNOWN,
                v => {
                    return Err(Error::param(
                        "occupancy",
                        format!("value {v} at row {iy}, column {ix}: values must be -1 or 0..=100"),
                    ))
                }
            };
            states.push(s);
        }
    }
    Ok(states)
}

fn fast<T: OccupancyValue>(
    spec: GridSpec,
    region: &ConvexRegion,
    values: &[T],
    free: i64,
    occupied: i64,
) -> Result<Vec<u8>, Error> {
    let thresholds = OccupancyThresholds::new(free, occupied)?;
    GridMap::from_occupancy(spec, region, values, thresholds).map(|m| m.states().to_vec())
}

fn square(side: f64) -> ConvexRegion {
    ConvexRegion::new(&[[0.0, 0.0], [side, 0.0], [side, side], [0.0, side]]).unwrap()
}

/// A convex polygon: `n` points on an ellipse (in convex position), optionally snapped to
/// the cell centres of `spec` so that edges pass exactly through centres.
fn ellipse_region(
    centre: (f64, f64),
    radii: (f64, f64),
    turn: f64,
    angles: &[f64],
    snap: Option<&GridSpec>,
) -> Option<ConvexRegion> {
    let mut a = angles.to_vec();
    a.sort_by(f64::total_cmp);
    let corners: Vec<[f64; 2]> = a
        .iter()
        .map(|t| {
            let (x, y) = (radii.0 * t.cos(), radii.1 * t.sin());
            let p = [
                centre.0 + x * turn.cos() - y * turn.sin(),
                centre.1 + x * turn.sin() + y * turn.cos(),
            ];
            match snap {
                Some(s) => {
                    let (ix, iy) = s.clamped_cell_of(Vec2::new(p[0], p[1]));
                    let c = s.centre_of(ix, iy);
                    [c.x, c.y]
                }
                None => p,
            }
        })
        .collect();
    ConvexRegion::new(&corners).ok()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn row_rasteriser_reads_the_same_map_as_a_per_cell_inside_test(
        origin in (-20.0f64..20.0, -20.0f64..20.0),
        resolution in prop_oneof![Just(0.4), Just(0.1), 0.05f64..1.5],
        nx in 1usize..70,
        ny in 1usize..70,
        centre in (-25.0f64..45.0, -25.0f64..45.0),
        radii in (0.2f64..40.0, 0.2f64..40.0),
        turn in 0.0f64..std::f64::consts::PI,
        angles in prop::collection::vec(0.0f64..std::f64::consts::TAU, 3..9),
        snap in any::<bool>(),
        thresholds in (0i64..100).prop_flat_map(|f| (Just(f), (f + 1)..=100)),
        seed in any::<u64>(),
        bad_every in prop_oneof![Just(0u64), 1u64..2000],
    ) {
        let spec = GridSpec::new(Vec2::new(origin.0, origin.1), resolution, nx, ny).unwrap();
        let region = ellipse_region(centre, radii, turn, &angles, snap.then_some(&spec));
        prop_assume!(region.is_some());
        let region = region.unwrap();
        // Values -1..=100, and now and then one outside (which only counts in the region).
        let mut rng = seed | 1;
        let values: Vec<i16> = (0..spec.len())
            .map(|_| {
                rng ^= rng << 13;
                rng ^= rng >> 7;
                rng ^= rng << 17;
                if bad_every > 0 && rng % bad_every == 0 {
                    [-2, 101, -128, 127][(rng >> 32) as usize % 4]
                } else {
                    (rng >> 20) as i16 % 102 - 1
                }
            })
            .collect();
        let (free, occupied) = thresholds;
        let expected = per_cell(&spec, &region, &values, free, occupied);
        prop_assert_eq!(fast(spec, &region, &values, free, occupied), expected.clone());
        let wide: Vec<i64> = values.iter().map(|&v| v.into()).collect();
        prop_assert_eq!(fast(spec, &region, &wide, free, occupied), expected.clone());
        let narrow: Vec<i8> = values.iter().map(|&v| v as i8).collect();
        let expected_narrow = per_cell(&spec, &region, &narrow, free, occupied);
        prop_assert_eq!(fast(spec, &region, &narrow, free, occupied), expected_narrow);
        // Rows in any layout: here bottom-up in memory (a flipped array).
        let flipped: Vec<i16> = values.chunks(nx).rev().flatten().copied().collect();
        let thr = OccupancyThresholds::new(free, occupied).unwrap();
        let row = |iy: usize| &flipped[(ny - 1 - iy) * nx..(ny - iy) * nx];
        let by_rows = GridMap::from_occupancy_rows(spec, &region, row, thr)
            .map(|m| m.states().to_vec());
        prop_assert_eq!(by_rows, expected);
    }

    #[test]
    fn an_unknown_grid_over_the_region_is_the_simulation_grid(
        resolution in 0.05f64..1.0,
        radii in (0.3f64..30.0, 0.3f64..30.0),
        turn in 0.0f64..std::f64::consts::PI,
        angles in prop::collection::vec(0.0f64..std::f64::consts::TAU, 3..9),
    ) {
        let region = ellipse_region((3.0, -7.0), radii, turn, &angles, None);
        prop_assume!(region.is_some());
        let region = region.unwrap();
        let sim = GridMap::for_region(&region, resolution).unwrap();
        let unknown = vec![-1i8; sim.spec().len()];
        let thresholds = OccupancyThresholds::default();
        let read = GridMap::from_occupancy(*sim.spec(), &region, &unknown, thresholds).unwrap();
        prop_assert_eq!(read.states(), sim.states());
    }
}

#[test]
fn occupancy_values_map_to_states_by_the_thresholds() {
    let spec = GridSpec::new(Vec2::new(0.0, 0.0), 1.0, 6, 1).unwrap();
    let region = ConvexRegion::new(&[[0.0, 0.0], [6.0, 0.0], [6.0, 1.0], [0.0, 1.0]]).unwrap();
    let values: [i8; 6] = [-1, 0, 25, 26, 64, 65];
    let map =
        GridMap::from_occupancy(spec, &region, &values, OccupancyThresholds::default()).unwrap();
    use state::{FREE, OBSTACLE, UNKNOWN};
    assert_eq!(
        map.states(),
        &[UNKNOWN, FREE, FREE, UNKNOWN, UNKNOWN, OBSTACLE]
    );
    let strict = OccupancyThresholds::new(0, 1).unwrap();
    let map = GridMap::from_occupancy(spec, &region, &values, strict).unwrap();
    assert_eq!(
        map.states(),
        &[UNKNOWN, FREE, OBSTACLE, OBSTACLE, OBSTACLE, OBSTACLE]
    );
}

#[test]
fn cells_outside_the_region_are_obstacles_and_their_values_unread() {
    // The region covers the left half of a 4 x 2 grid; the right half holds bad values.
    let spec = GridSpec::new(Vec2::new(0.0, 0.0), 1.0, 4, 2).unwrap();
    let region = ConvexRegion::new(&[[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]]).unwrap();
    let values: [i16; 8] = [0, -1, 500, -7, 100, 0, 101, 1000];
    let map =
        GridMap::from_occupancy(spec, &region, &values, OccupancyThresholds::default()).unwrap();
    use state::{FREE, OBSTACLE, UNKNOWN};
    assert_eq!(
        map.states(),
        &[FREE, UNKNOWN, OBSTACLE, OBSTACLE, OBSTACLE, FREE, OBSTACLE, OBSTACLE]
    );
}

#[test]
fn the_first_bad_value_in_the_region_is_reported_with_its_row_and_column() {
    let spec = GridSpec::new(Vec2::new(0.0, 0.0), 1.0, 5, 5).unwrap();
    let mut values = vec![0u64; 25];
    values[3 * 5 + 4] = u64::MAX; // row 3, column 4
    values[4 * 5] = 101; // row 4, column 0: later in row-major order
    let err = GridMap::from_occupancy(spec, &square(5.0), &values, OccupancyThresholds::default())
        .unwrap_err();
    assert_eq!(
        err,
        Error::param(
            "occupancy",
            format!(
                "value {} at row 3, column 4: values must be -1 or 0..=100",
                u64::MAX
            )
        )
    );
}

#[test]
fn occupancy_of_the_wrong_length_is_an_error() {
    let spec = GridSpec::new(Vec2::new(0.0, 0.0), 1.0, 3, 2).unwrap();
    let err = GridMap::from_occupancy(
        spec,
        &square(3.0),
        &[0i8; 5],
        OccupancyThresholds::default(),
    )
    .unwrap_err();
    assert_eq!(
        err,
        Error::param("occupancy", "has 5 values, expected 2 x 3 = 6")
    );
    let row = [0i8; 2];
    let err = GridMap::from_occupancy_rows(spec, &square(3.0), |_| &row[..], Default::default())
        .unwrap_err();
    assert_eq!(
        err,
        Error::param("occupancy", "row 0 has 2 values, expected 3")
    );
}

#[test]
fn thresholds_must_be_ordered_within_0_to_100() {
    let name = |r: Result<OccupancyThresholds, Error>| match r {
        Err(Error::InvalidParameter { name, .. }) => name,
        other => panic!("{other:?}"),
    };
    assert_eq!(name(OccupancyThresholds::new(-1, 65)), "free_threshold");
    assert_eq!(name(OccupancyThresholds::new(101, 102)), "free_threshold");
    assert_eq!(name(OccupancyThresholds::new(50, 50)), "occupied_threshold");
    assert_eq!(
        name(OccupancyThresholds::new(50, 101)),
        "occupied_threshold"
    );
    let t = OccupancyThresholds::new(0, 100).unwrap();
    assert_eq!((t.free(), t.occupied()), (0, 100));
    assert_eq!(
        OccupancyThresholds::default(),
        OccupancyThresholds::new(25, 65).unwrap()
    );
}

#[test]
fn a_grid_far_beyond_the_region_or_at_huge_coordinates_reads_as_per_cell() {
    // Far away: every cell outside. Huge origin and resolution: centres overflow to infinity
    // in the last columns, where the rasteriser must still agree with the inside test.
    let cases = [
        (Vec2::new(1e6, 1e6), 1.0),
        (Vec2::new(-1e300, -1e300), 1e299),
        (Vec2::new(0.0, 0.0), 1e307),
        (Vec2::new(-3.0, -3.0), 1e-3),
    ];
    let region = square(4.0);
    for (origin, resolution) in cases {
        let spec = GridSpec::new(origin, resolution, 40, 30).unwrap();
        let values = vec![0i32; spec.len()];
        assert_eq!(
            fast(spec, &region, &values, 25, 65),
            per_cell(&spec, &region, &values, 25, 65),
            "origin {origin:?}, resolution {resolution}"
        );
    }
}

#[test]
fn cells_within_rounding_of_the_boundary_tolerance_read_as_per_cell() {
    // Edges through rows and columns of centres, moved by about the inside tolerance
    // (EPS_INSIDE = 1e-9 m) in steps finer than its rounding: the cells there sit in the
    // rasteriser's uncertain band, on either side of the test, and must come out as the
    // inside test says.
    let spec = GridSpec::new(Vec2::new(0.0, 0.0), 1.0, 12, 12).unwrap();
    let values = vec![0i8; spec.len()];
    for k in -300i32..=300 {
        let d = 1e-9 + f64::from(k) * 2e-16;
        let shapes: [&[[f64; 2]]; 3] = [
            &[
                [1.5 + d, 1.5 + d],
                [9.5 - d, 1.5 + d],
                [9.5 - d, 8.5 - d],
                [1.5 + d, 8.5 - d],
            ],
            &[
                [0.5 + d, 5.5],
                [5.5, 0.5 + d],
                [10.5 - d, 5.5],
                [5.5, 10.5 - d],
            ],
            &[[2.5 + d, 2.5], [10.5, 2.5 + d], [2.5 + d, 10.5 - d]],
        ];
        for corners in shapes {
            let region = ConvexRegion::new(corners).unwrap();
            let expected = per_cell(&spec, &region, &values, 25, 65).unwrap();
            assert_eq!(
                fast(spec, &region, &values, 25, 65).unwrap(),
                expected,
                "offset {d:e}, corners {corners:?}"
            );
        }
    }
    // The offsets straddle the tolerance: the boundary cells are in for some, out for others.
    let count = |d: f64| {
        let region =
            ConvexRegion::new(&[[1.5 + d, 1.5], [9.5, 1.5], [9.5, 8.5], [1.5 + d, 8.5]]).unwrap();
        per_cell(&spec, &region, &values, 25, 65)
            .unwrap()
            .iter()
            .filter(|&&s| s == state::FREE)
            .count()
    };
    assert_eq!(count(0.9e-9), 9 * 8);
    assert_eq!(count(1.1e-9), 8 * 8);
}
