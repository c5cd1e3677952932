//! The incremental frontier equals a full recomputation after every reveal.

use discoverage::frontier::Frontier;
use discoverage::grid::{GridMap, Neighbourhood};
use discoverage::sensing::{DiscSensor, Sensor};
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
            DiscSensor { radius: r }.sense(&mut grid, Vec2::new(u * width, v * height), &mut revealed);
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
