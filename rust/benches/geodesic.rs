//! Criterion benchmarks of the geodesic model on office-like maps.
//!
//! `cargo bench --bench geodesic` (a name after `--` filters, e.g. `-- labelling/1024`).
//! The map: a square grid of rooms (64 cells, walls 2 cells thick, a door of 12 cells in
//! every wall segment), half explored (the left half of the belief known, the right half
//! unknown, so the freespace assumption labels it too), N robots at seeded free cells of
//! the known half. Groups:
//!
//! - `labelling`: `GeodesicPartition::update` (owners, any-angle lengths, first waypoints of
//!   every passable cell) against `dijkstra8`, a binary-heap 8-connected multi-source
//!   Dijkstra labelling (owner and grid length) of the same passable cells, written here as
//!   the baseline;
//! - `iteration`: one `Simulation::step` with DisCoverage, line-of-sight sensing and the
//!   geodesic partition on the same map, and (`discoverage_los_geodesic_campus/12`) on the
//!   built-in `campus` map (0.16 m cells, 944 x 1369): 12 robots exploring it from seeded
//!   free cells, vision radius 4 m, speed 0.3 m per iteration (each sample goes on from the
//!   last, a new run when one ends);
//! - `decide`: what `Controller.decide` with geodesic cells costs on a 2000 x 2000 office
//!   half known with 10 robots: `GeodesicPartition::update` and `assign` of the frontier
//!   cells;
//! - `paths`: a target planner's paths from one robot on the 512² office:
//!   `GeodesicPartition::label_from` (every cell) against `path_from` (one cell, the search
//!   stopped there) for cells whose path is longer than 5 %, 25 % and 50 % of the others.
//!
//! Inputs are built outside the timed part. Timings are measured, never asserted in tests.

use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, SamplingMode};
use discoverage::frontier::Frontier;
use discoverage::grid::{state, GridMap, GridSpec, Neighbourhood};
use discoverage::random::SplitMix64;
use discoverage::sensing::Truth;
use discoverage::{
    Density, EndLimits, GeodesicOptions, GeodesicPartition, LosSensor, OccupancyMap, Partition,
    Parts, RobotStart, Scenario, Simulation, Vec2, World,
};

/// Cell side of the office maps, metres.
const RES: f64 = 0.05;

/// An office of `n` x `n` cells: rooms of 64 cells, walls 2 thick, a 12-cell door in every
/// wall segment (at a seeded place).
fn office(n: usize, rng: &mut SplitMix64) -> GridMap {
    let spec = GridSpec::new(Vec2::zeros(), RES, n, n).unwrap();
    let mut s = vec![state::FREE; spec.len()];
    let room = 64;
    let mut wall = |x: usize, y: usize| s[y * n + x] = state::OBSTACLE;
    for k in 0..n {
        for t in 0..2 {
            wall(k, t);
            wall(k, n - 1 - t);
            wall(t, k);
            wall(n - 1 - t, k);
        }
    }
    let lines: Vec<usize> = (1..).map(|k| k * room).take_while(|&l| l + 2 < n).collect();
    for &l in &lines {
        for k in 0..n {
            for t in 0..2 {
                wall(l + t, k);
                wall(k, l + t);
            }
        }
    }
    let mut cuts = vec![0];
    cuts.extend(&lines);
    cuts.push(n - 2);
    for &l in &lines {
        for w in cuts.windows(2) {
            let (a, b) = (w[0] + 2, w[1]);
            if b > a + 14 {
                let at = a + 1 + (rng.next_f64() * (b - a - 14) as f64) as usize;
                for k in at..at + 12 {
                    for t in 0..2 {
                        s[k * n + l + t] = state::FREE; // door in the vertical wall
                        s[(l + t) * n + k] = state::FREE; // and in the horizontal one
                    }
                }
            }
        }
    }
    GridMap::from_states(spec, s).unwrap()
}

/// The belief with the left half of `truth` known.
fn half_known(truth: &GridMap) -> GridMap {
    let spec = *truth.spec();
    let states = truth
        .states()
        .iter()
        .enumerate()
        .map(|(c, &s)| {
            if c % spec.nx < spec.nx / 2 {
                s
            } else {
                state::UNKNOWN
            }
        })
        .collect();
    GridMap::from_states(spec, states).unwrap()
}

/// `count` robots at seeded free cells of the known half.
fn robots(truth: &GridMap, count: usize, rng: &mut SplitMix64) -> Vec<Vec2> {
    let spec = truth.spec();
    let mut out = Vec::new();
    while out.len() < count {
        let (x, y) = (
            (rng.next_f64() * (spec.nx / 2) as f64) as usize,
            (rng.next_f64() * spec.ny as f64) as usize,
        );
        let q = spec.centre_of(x, y) + Vec2::new(0.013, -0.007);
        if truth.state(y * spec.nx + x) == state::FREE && !out.contains(&q) {
            out.push(q);
        }
    }
    out
}

/// The baseline: multi-source Dijkstra on the 8-connected grid (steps 1 and sqrt 2, no
/// diagonal step between two blocked cells), a binary heap, from the robots' cells; owner
/// and length of every cell not an obstacle (unknown cells passable).
fn dijkstra8(belief: &GridMap, positions: &[Vec2], owner: &mut Vec<u32>, dist: &mut Vec<f64>) {
    let spec = belief.spec();
    let (nx, ny) = (spec.nx as i64, spec.ny as i64);
    let states = belief.states();
    owner.clear();
    owner.resize(spec.len(), u32::MAX);
    dist.clear();
    dist.resize(spec.len(), f64::INFINITY);
    let mut heap = BinaryHeap::new();
    for (i, p) in positions.iter().enumerate() {
        let (x, y) = spec.clamped_cell_of(*p);
        let c = y * spec.nx + x;
        if dist[c] > 0.0 {
            dist[c] = 0.0;
            owner[c] = i as u32;
            heap.push(Reverse((0u64, c as u32)));
        }
    }
    let open = |x: i64, y: i64| {
        x >= 0 && y >= 0 && x < nx && y < ny && states[(y * nx + x) as usize] != state::OBSTACLE
    };
    const STEPS: [(i64, i64, f64); 8] = [
        (1, 0, 1.0),
        (-1, 0, 1.0),
        (0, 1, 1.0),
        (0, -1, 1.0),
        (1, 1, std::f64::consts::SQRT_2),
        (1, -1, std::f64::consts::SQRT_2),
        (-1, 1, std::f64::consts::SQRT_2),
        (-1, -1, std::f64::consts::SQRT_2),
    ];
    while let Some(Reverse((key, c))) = heap.pop() {
        let c = c as usize;
        let d = f64::from_bits(key);
        if d > dist[c] {
            continue;
        }
        let (x, y) = ((c % spec.nx) as i64, (c / spec.nx) as i64);
        for (dx, dy, w) in STEPS {
            let (u, v) = (x + dx, y + dy);
            if !open(u, v) || (dx != 0 && dy != 0 && !open(x + dx, y) && !open(x, y + dy)) {
                continue;
            }
            let m = (v * nx + u) as usize;
            let nd = d + w * spec.resolution;
            if nd < dist[m] {
                dist[m] = nd;
                owner[m] = owner[c];
                // Non-negative f64 keys order like their bits.
                heap.push(Reverse((nd.to_bits(), m as u32)));
            }
        }
    }
}

fn bench_labelling(c: &mut Criterion) {
    let mut group = c.benchmark_group("labelling");
    group.sample_size(10);
    for (n, robots_count) in [(256, 16), (512, 50), (1024, 100)] {
        let mut rng = SplitMix64::new(7);
        let truth = office(n, &mut rng);
        let belief = half_known(&truth);
        let positions = robots(&truth, robots_count, &mut rng);
        let label = format!("{n}/{robots_count}");
        let mut geodesic = GeodesicPartition::new(GeodesicOptions::default());
        group.bench_function(BenchmarkId::new("geodesic", &label), |b| {
            b.iter(|| geodesic.update(black_box(&belief), black_box(&positions)))
        });
        let (mut owner, mut dist) = (Vec::new(), Vec::new());
        group.bench_function(BenchmarkId::new("dijkstra8_binary_heap", &label), |b| {
            b.iter(|| {
                dijkstra8(
                    black_box(&belief),
                    black_box(&positions),
                    &mut owner,
                    &mut dist,
                )
            })
        });
    }
    group.finish();
}

fn bench_iteration(c: &mut Criterion) {
    let mut group = c.benchmark_group("iteration");
    group.sample_size(10);
    for (n, robots_count) in [(256, 16), (1024, 100)] {
        let mut rng = SplitMix64::new(7);
        let truth = office(n, &mut rng);
        let positions = robots(&truth, robots_count, &mut rng);
        let side = n as f64 * RES;
        let mut scenario = Scenario::preset("paper-fig7").unwrap();
        scenario.region = vec![[0.0, 0.0], [side, 0.0], [side, side], [0.0, side]];
        scenario.density = Density::Uniform;
        scenario.resolution = RES;
        scenario.vision_radius = 2.0;
        scenario.robots = positions
            .iter()
            .map(|&p| RobotStart {
                position: p,
                heading: 0.0,
            })
            .collect();
        let sensor = LosSensor::new(2.0);
        let world = || {
            let spec = *truth.spec();
            let belief = GridMap::from_states(spec, vec![state::UNKNOWN; spec.len()]).unwrap();
            let mut w = World::new(
                Truth::Map(truth.clone()),
                belief,
                Density::Uniform,
                Neighbourhood::Eight,
                positions.clone(),
                vec![0.0; positions.len()],
                EndLimits {
                    max_iterations: 1_000_000,
                    stall_iterations: 1_000_000,
                },
                &sensor,
            )
            .unwrap();
            // The left half explored, as in `labelling`.
            let known: Vec<u32> = (0..spec.len() as u32)
                .filter(|&c| (c as usize) % spec.nx < spec.nx / 2)
                .collect();
            w.reveal_cells(&known).unwrap();
            w
        };
        let parts = || Parts {
            partition: Some(Box::new(GeodesicPartition::new(GeodesicOptions::default()))),
            sensor: Some(Box::new(sensor)),
            ..Parts::default()
        };
        let mut sim = Simulation::with_world(&scenario, world(), parts()).unwrap();
        group.bench_function(
            BenchmarkId::new("discoverage_los_geodesic", format!("{n}/{robots_count}")),
            |b| {
                b.iter(|| {
                    if sim.end_reason().is_some() {
                        sim = Simulation::with_world(&scenario, world(), parts()).unwrap();
                    }
                    sim.step().unwrap()
                })
            },
        );
    }
    group.finish();
}

/// 12 robots exploring the built-in `campus` map with line-of-sight sensing (4 m) and the
/// geodesic partition of the map: one iteration per sample, the run going on.
fn bench_campus(c: &mut Criterion) {
    let mut group = c.benchmark_group("iteration");
    // One step per sample: a step of this map costs about a second.
    group.sample_size(10).sampling_mode(SamplingMode::Flat);
    let map = OccupancyMap::builtin("campus").unwrap();
    let spec = *map.spec();
    // Seeded free cells of the map's largest part (the first start's component).
    let mut rng = SplitMix64::new(11);
    let mut starts: Vec<Vec2> = Vec::new();
    let first = loop {
        let c = (rng.next_f64() * spec.len() as f64) as usize;
        if map.states()[c] == state::FREE {
            break spec.centre(c) + Vec2::new(0.011, -0.009);
        }
    };
    let reach = map.world_maps(&[first], Neighbourhood::Four).unwrap();
    let Truth::Map(ground) = &reach.truth else {
        unreachable!("a map's truth is a map")
    };
    starts.push(first);
    while starts.len() < 12 {
        let c = (rng.next_f64() * spec.len() as f64) as usize;
        let q = spec.centre(c) + Vec2::new(0.011, -0.009);
        if ground.state(c) == state::FREE && !starts.contains(&q) {
            starts.push(q);
        }
    }
    let (lo, hi) = map.bounds();
    let mut scenario = Scenario::preset("paper-fig7").unwrap();
    scenario.region = vec![[lo.x, lo.y], [hi.x, lo.y], [hi.x, hi.y], [lo.x, hi.y]];
    scenario.density = Density::Uniform;
    scenario.resolution = spec.resolution;
    scenario.vision_radius = 4.0;
    scenario.controller.speed = 0.3;
    scenario.robots = starts
        .iter()
        .map(|&p| RobotStart {
            position: p,
            heading: 0.0,
        })
        .collect();
    let sensor = LosSensor::new(4.0);
    let world = || {
        let w = map.world_maps(&starts, Neighbourhood::Four).unwrap();
        World::new(
            w.truth,
            w.belief,
            Density::Uniform,
            Neighbourhood::Eight,
            starts.clone(),
            vec![0.0; starts.len()],
            EndLimits {
                max_iterations: 1_000_000,
                stall_iterations: 1_000_000,
            },
            &sensor,
        )
        .unwrap()
    };
    let parts = || Parts {
        partition: Some(Box::new(GeodesicPartition::new(GeodesicOptions::default()))),
        sensor: Some(Box::new(sensor)),
        ..Parts::default()
    };
    let mut sim = Simulation::with_world(&scenario, world(), parts()).unwrap();
    group.bench_function(
        BenchmarkId::new("discoverage_los_geodesic_campus", 12),
        |b| {
            b.iter(|| {
                if sim.end_reason().is_some() {
                    sim = Simulation::with_world(&scenario, world(), parts()).unwrap();
                }
                sim.step().unwrap()
            })
        },
    );
    group.finish();
}

/// `Controller.decide`'s partition work with geodesic cells: `update` and `assign` of the
/// frontier cells on a 2000 x 2000 office, the left half known, 10 robots.
fn bench_decide(c: &mut Criterion) {
    let mut group = c.benchmark_group("decide");
    group.sample_size(10).sampling_mode(SamplingMode::Flat);
    let (n, robots_count) = (2000, 10);
    let mut rng = SplitMix64::new(7);
    let truth = office(n, &mut rng);
    let mut belief = half_known(&truth);
    let frontier = Frontier::scan(&mut belief, Neighbourhood::Eight);
    let positions = robots(&truth, robots_count, &mut rng);
    let mut geodesic = GeodesicPartition::new(GeodesicOptions::default());
    group.bench_function(
        BenchmarkId::new("geodesic_update_assign", format!("{n}/{robots_count}")),
        |b| {
            b.iter(|| {
                geodesic.update(black_box(&belief), black_box(&positions));
                geodesic.assign(belief.spec(), black_box(frontier.cells()), None)
            })
        },
    );
    let (mut owner, mut dist) = (Vec::new(), Vec::new());
    group.bench_function(
        BenchmarkId::new("dijkstra8_binary_heap", format!("{n}/{robots_count}")),
        |b| {
            b.iter(|| {
                dijkstra8(
                    black_box(&belief),
                    black_box(&positions),
                    &mut owner,
                    &mut dist,
                )
            })
        },
    );
    group.finish();
}

fn bench_paths(c: &mut Criterion) {
    let mut group = c.benchmark_group("paths");
    group.sample_size(10);
    let mut rng = SplitMix64::new(7);
    let truth = office(512, &mut rng);
    let belief = half_known(&truth);
    let robot = robots(&truth, 1, &mut rng)[0];
    let mut g = GeodesicPartition::new(GeodesicOptions::default());
    group.bench_function(BenchmarkId::new("label_from", "512"), |b| {
        b.iter(|| g.label_from(black_box(&belief), black_box(robot)))
    });
    // Cells around corners (not in straight sight), by path length.
    let spec = *belief.spec();
    let mut bent: Vec<(f64, usize)> = (0..spec.len())
        .filter(|&c| g.first_waypoint(c).is_some_and(|w| w != spec.centre(c)))
        .filter_map(|c| g.path_length(c).map(|l| (l, c)))
        .collect();
    bent.sort_by(|a, b| a.0.total_cmp(&b.0));
    for q in [5, 25, 50] {
        let cell = bent[bent.len() * q / 100].1;
        let mut one = GeodesicPartition::new(GeodesicOptions::default());
        group.bench_function(BenchmarkId::new("path_from", format!("512/p{q}")), |b| {
            b.iter(|| one.path_from(black_box(&belief), black_box(robot), cell))
        });
    }
    group.finish();
}

criterion_group!(
    benches,
    bench_labelling,
    bench_iteration,
    bench_campus,
    bench_decide,
    bench_paths
);
criterion_main!(benches);
