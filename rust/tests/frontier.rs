//! The incremental frontier equals a full recomputation after every reveal.

use discoverage::frontier::Frontier;
use discoverage::grid::{GridMap, Neighbourhood};
use discoverage::sensing::DiscSensor;
use discoverage::{ConvexRegion, Vec2};
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn incremental_frontier_equals_full_scan(
        width in 2.0f64..12.0,
        height in 2.0f64..12.0,
        resolution in 0.15f64..0.8,
        four in any::<bool>(),
        reveals in prop::collection::vec((0.0f64..1.0, 0.0f64..1.0, 0.05f64..2.5), 1..25),
    ) {
        let region = ConvexRegion::new(&[[0.0, 0.0], [width, 0.0], [width * 0.8, height], [0.0, height * 0.9]]).unwrap();
        let nb = if four { Neighbourhood::Four } else { Neighbourhood::Eight };
        let mut grid = GridMap::for_region(&region, resolution).unwrap();
        let mut frontier = Frontier::scan(&mut grid, nb);
        let mut revealed = Vec::new();
        let mut free_before = grid.count_states().free;
        for (u, v, r) in reveals {
            revealed.clear();
            DiscSensor::new(r).reveal(&mut grid, Vec2::new(u * width, v * height), &mut revealed);
            frontier.update(&mut grid, &revealed);
            let mut fresh = grid.clone();
            let full = Frontier::scan(&mut fresh, nb);
            prop_assert_eq!(frontier.cells(), full.cells());
            prop_assert_eq!(grid.states(), fresh.states());
            let free = grid.count_states().free;
            prop_assert_eq!(free, free_before + revealed.len());
            free_before = free;
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// `update_with` keeps each payload entry next to its cell through every drop and merge:
    /// the payload is a function of the cell, so after each update it must equal that
    /// function of the (scan-checked) cell list, and `make` ran once per new cell.
    #[test]
    fn update_with_keeps_the_payload_aligned(
        side in 3.0f64..10.0,
        resolution in 0.2f64..0.7,
        reveals in prop::collection::vec((0.0f64..1.0, 0.0f64..1.0, 0.05f64..2.0), 1..20),
    ) {
        let region = ConvexRegion::new(&[[0.0, 0.0], [side, 0.0], [side, side], [0.0, side]]).unwrap();
        let mut grid = GridMap::for_region(&region, resolution).unwrap();
        let mut frontier = Frontier::empty(Neighbourhood::Eight);
        let mut payload: Vec<(u32, u64)> = Vec::new();
        let value = |c: u32| (c, u64::from(c).wrapping_mul(0x9E37_79B9_7F4A_7C15));
        let mut revealed = Vec::new();
        for (u, v, r) in reveals {
            revealed.clear();
            DiscSensor::new(r).reveal(&mut grid, Vec2::new(u * side, v * side), &mut revealed);
            let before: std::collections::BTreeSet<u32> = frontier.cells().iter().copied().collect();
            let made = std::cell::Cell::new(0usize);
            frontier.update_with(&mut grid, &revealed, &mut payload, &|c| {
                made.set(made.get() + 1);
                value(c)
            });
            let expected: Vec<(u32, u64)> = frontier.cells().iter().map(|&c| value(c)).collect();
            prop_assert_eq!(&payload, &expected);
            let new = frontier.cells().iter().filter(|c| !before.contains(c)).count();
            prop_assert_eq!(made.get(), new);
            let full = Frontier::scan(&mut grid.clone(), Neighbourhood::Eight);
            prop_assert_eq!(frontier.cells(), full.cells());
        }
    }
}
