//! The Controller on a robot stack's occupancy grid: the grid and its frontier read in one
//! call are those of a per-cell reading and scan (also on grids large enough for parallel
//! bands); geodesic cells where the region holds a wall, never a robot sent into one; the
//! convex decision unchanged without walls.

use discoverage::controller::{CellModel, Controller, PathModel};
use discoverage::error::Error;
use discoverage::frontier::Frontier;
use discoverage::grid::{state, GridMap, GridSpec, Neighbourhood};
use discoverage::occupancy::{read_with_frontier, OccupancyThresholds};
use discoverage::random::SplitMix64;
use discoverage::{ConvexRegion, Density, Vec2};

/// The frontier by its definition: unknown cells (`UNKNOWN` or `FRONTIER`) with a `FREE`
/// neighbour on the grid.
fn frontier_by_definition(states: &[u8], nx: usize, ny: usize, nb: Neighbourhood) -> Vec<u32> {
    let mut out = Vec::new();
    for iy in 0..ny as i64 {
        for ix in 0..nx as i64 {
            let s = states[(iy * nx as i64 + ix) as usize];
            if s != state::UNKNOWN && s != state::FRONTIER {
                continue;
            }
            let touches = nb.offsets().iter().any(|&(dx, dy)| {
                let (x, y) = (ix + dx as i64, iy + dy as i64);
                x >= 0
                    && y >= 0
                    && x < nx as i64
                    && y < ny as i64
                    && states[(y * nx as i64 + x) as usize] == state::FREE
            });
            if touches {
                out.push((iy * nx as i64 + ix) as u32);
            }
        }
    }
    out
}

/// Random occupancy values: runs of -1, free, occupied and uncertain values.
fn random_occupancy(len: usize, rng: &mut SplitMix64) -> Vec<i8> {
    let mut values = Vec::with_capacity(len);
    while values.len() < len {
        let v = match (rng.next_f64() * 4.0) as u32 {
            0 => -1,
            1 => (rng.next_f64() * 20.0) as i8,
            2 => 100,
            _ => 50,
        };
        let run = 1 + (rng.next_f64() * 12.0) as usize;
        values.extend(std::iter::repeat_n(v, run.min(len - values.len())));
    }
    values
}

#[test]
fn grid_and_frontier_in_one_call_are_the_per_cell_reading_and_scan() {
    let mut rng = SplitMix64::new(5);
    // Small grids read on one thread; 700 x 600 in parallel bands of rows.
    for (nx, ny) in [(1, 1), (7, 3), (33, 40), (700, 600)] {
        let spec = GridSpec::new(Vec2::new(-1.0, 2.0), 0.1, nx, ny).unwrap();
        let (w, h) = (nx as f64 * 0.1, ny as f64 * 0.1);
        // A region cutting the grid on the diagonal: candidates at both ends of the rows.
        let region = ConvexRegion::new(&[
            [-1.0 + 0.1 * w, 2.0],
            [-1.0 + w, 2.0 + 0.2 * h],
            [-1.0 + 0.8 * w, 2.0 + h],
            [-1.0, 2.0 + 0.7 * h],
        ])
        .unwrap();
        let values = random_occupancy(spec.len(), &mut rng);
        let thresholds = OccupancyThresholds::default();
        for nb in [Neighbourhood::Four, Neighbourhood::Eight] {
            let row = |iy: usize| &values[iy * nx..(iy + 1) * nx];
            let (map, frontier) = read_with_frontier(spec, &region, row, thresholds, nb).unwrap();
            let mut plain = GridMap::from_occupancy(spec, &region, &values, thresholds).unwrap();
            let expected = frontier_by_definition(plain.states(), nx, ny, nb);
            assert_eq!(frontier.cells(), &expected[..], "{nx} x {ny}, {nb:?}");
            let scanned = Frontier::scan(&mut plain, nb);
            assert_eq!(scanned.cells(), &expected[..]);
            assert_eq!(map.states(), plain.states(), "{nx} x {ny}, {nb:?}");
            if nx * ny > 1000 {
                assert!(frontier.len() > 100, "{nx} x {ny}: {}", frontier.len());
            }
        }
    }
}

#[test]
fn a_rescan_clears_old_frontier_marks_on_a_large_grid() {
    let mut rng = SplitMix64::new(9);
    let (nx, ny) = (640, 512);
    let spec = GridSpec::new(Vec2::zeros(), 1.0, nx, ny).unwrap();
    let states: Vec<u8> = (0..spec.len())
        .map(|_| match (rng.next_f64() * 10.0) as u32 {
            0..=5 => state::UNKNOWN,
            6..=8 => state::FREE,
            _ => state::OBSTACLE,
        })
        .collect();
    let mut grid = GridMap::from_states(spec, states).unwrap();
    let first = Frontier::scan(&mut grid, Neighbourhood::Eight);
    // The 4-neighbourhood's frontier is a subset: every mark of the 8 that is not one of
    // the 4 must go back to UNKNOWN.
    let four = Frontier::scan(&mut grid, Neighbourhood::Four);
    let expected = frontier_by_definition(grid.states(), nx, ny, Neighbourhood::Four);
    assert_eq!(four.cells(), &expected[..]);
    assert!(four.len() < first.len());
    let marked = grid
        .states()
        .iter()
        .filter(|&&s| s == state::FRONTIER)
        .count();
    assert_eq!(marked, four.len());
}

#[test]
fn a_bad_value_is_reported_at_the_first_bad_cell_in_row_major_order() {
    let (nx, ny) = (600, 600); // parallel bands
    let spec = GridSpec::new(Vec2::zeros(), 0.1, nx, ny).unwrap();
    let region = ConvexRegion::new(&[[0.0, 0.0], [60.0, 0.0], [60.0, 60.0], [0.0, 60.0]]).unwrap();
    let mut values = vec![0i16; spec.len()];
    values[590 * nx + 3] = 300; // a later band
    values[200 * nx + 599] = -7;
    values[200 * nx + 598] = 101; // the first, one cell before
    let row = |iy: usize| &values[iy * nx..(iy + 1) * nx];
    let err = read_with_frontier(
        spec,
        &region,
        row,
        OccupancyThresholds::default(),
        Neighbourhood::Eight,
    )
    .unwrap_err();
    match err {
        Error::InvalidParameter { name, reason } => {
            assert_eq!(name, "occupancy");
            assert!(
                reason.starts_with("value 101 at row 200, column 598"),
                "{reason}"
            );
        }
        other => panic!("{other:?}"),
    }
}

/// A 10 m x 8 m room of 0.2 m cells with a wall at x in [4, 4.2) open for y >= 6.4; the
/// left part known free, the right part unknown.
fn walled_room() -> (ConvexRegion, GridMap, Frontier) {
    let region = ConvexRegion::new(&[[0.0, 0.0], [10.0, 0.0], [10.0, 8.0], [0.0, 8.0]]).unwrap();
    let spec = GridSpec::new(Vec2::zeros(), 0.2, 50, 40).unwrap();
    let mut values = vec![-1i8; spec.len()];
    for iy in 0..40 {
        for ix in 0..28 {
            values[iy * 50 + ix] = if ix == 20 && iy < 32 { 100 } else { 0 };
        }
    }
    let row = |iy: usize| &values[iy * 50..(iy + 1) * 50];
    let thresholds = OccupancyThresholds::default();
    let (map, frontier) =
        read_with_frontier(spec, &region, row, thresholds, Neighbourhood::Eight).unwrap();
    (region, map, frontier)
}

#[test]
fn a_robot_behind_a_wall_goes_around_it_and_never_into_it() {
    let (region, map, frontier) = walled_room();
    let spec = *map.spec();
    let controller = Controller::new(region.clone(), Density::Uniform, Default::default())
        .unwrap()
        .with_cells(CellModel::Auto);
    assert!(controller.is_geodesic_on(&map));
    let convex = Controller::new(region, Density::Uniform, Default::default())
        .unwrap()
        .with_cells(CellModel::Convex);
    let mut rng = SplitMix64::new(3);
    let mut moved = 0;
    for _ in 0..60 {
        let positions: Vec<Vec2> = (0..3)
            .map(|_| Vec2::new(0.3 + 3.5 * rng.next_f64(), 0.3 + 7.4 * rng.next_f64()))
            .collect();
        let d = controller
            .decide(&map, frontier.cells(), &positions, &[0.0; 3])
            .unwrap();
        assert!(d.geodesic && d.cells.is_empty());
        for (i, (p, q)) in positions.iter().zip(&d.next_positions).enumerate() {
            // Sampled finely: the whole step lies in known free cells, as the target does.
            for k in 0..=400 {
                let s = p + (q - p) * (k as f64 / 400.0);
                let (ix, iy) = spec.clamped_cell_of(s);
                assert_eq!(
                    map.state(iy * 50 + ix),
                    state::FREE,
                    "robot {i}: {p} -> {q}"
                );
            }
            let (tx, ty) = spec.clamped_cell_of(d.targets[i]);
            assert_eq!(map.state(ty * 50 + tx), state::FREE, "target of robot {i}");
            moved += usize::from((q - p).norm() > 1e-6);
        }
        let c = convex
            .decide(&map, frontier.cells(), &positions, &[0.0; 3])
            .unwrap();
        assert!(!c.geodesic && c.cells.len() == 3);
    }
    assert!(moved > 150, "{moved} of 180 robots moved");
}

#[test]
fn without_a_wall_auto_cells_are_the_convex_decision_bit_for_bit() {
    let (region, mut map, _) = walled_room();
    for s in map.states_mut() {
        if *s == state::OBSTACLE {
            *s = state::FREE;
        }
    }
    // The border (cells outside the region) is no wall: there is none here either way.
    let frontier = Frontier::scan(&mut map, Neighbourhood::Eight);
    let make = |cells| {
        Controller::new(region.clone(), Density::Uniform, Default::default())
            .unwrap()
            .with_cells(cells)
    };
    let (auto, convex) = (make(CellModel::Auto), make(CellModel::Convex));
    assert!(!auto.is_geodesic_on(&map));
    assert!(make(CellModel::Auto)
        .with_paths(PathModel::KnownFree)
        .is_geodesic_on(&map));
    let positions = [
        Vec2::new(1.0, 1.0),
        Vec2::new(3.0, 6.1),
        Vec2::new(5.5, 4.0),
    ];
    let a = auto
        .decide(&map, frontier.cells(), &positions, &[0.1, 0.2, 0.3])
        .unwrap();
    let b = convex
        .decide(&map, frontier.cells(), &positions, &[0.1, 0.2, 0.3])
        .unwrap();
    let bits = |v: &[Vec2]| {
        v.iter()
            .map(|p| (p.x.to_bits(), p.y.to_bits()))
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(&a.next_positions), bits(&b.next_positions));
    assert_eq!(bits(&a.targets), bits(&b.targets));
    assert_eq!(a.headings, b.headings);
    assert_eq!(a.owners, b.owners);
    assert_eq!(a.cells.len(), 3);
}

#[test]
fn a_robot_in_a_wall_or_unknown_cell_is_an_error_naming_it() {
    let (region, map, frontier) = walled_room();
    let controller = Controller::new(region, Density::Uniform, Default::default()).unwrap();
    for (p, what) in [
        (
            Vec2::new(4.1, 1.0),
            "in an occupied cell (column 20, row 5)",
        ),
        (Vec2::new(7.0, 1.0), "in an unknown cell (column 35, row 5)"),
    ] {
        let err = controller
            .decide(
                &map,
                frontier.cells(),
                &[Vec2::new(1.0, 1.0), p],
                &[0.0, 0.0],
            )
            .unwrap_err();
        match err {
            Error::InvalidParameter { name, reason } => {
                assert_eq!(name, "positions");
                assert!(reason.starts_with("robot 1 at ("), "{reason}");
                assert!(reason.contains(what), "{reason}");
            }
            other => panic!("{other:?}"),
        }
    }
}
