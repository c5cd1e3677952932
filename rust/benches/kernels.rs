//! Criterion benchmarks of the hot kernels of one iteration.
//!
//! `cargo bench --bench kernels` (add `-- --quick` for a short run; a name after `--`
//! filters, e.g. `-- voronoi`). What each group measures:
//!
//! - `heading_search`: one robot's objective over a ring of F frontier points
//!   (`RobotObjective::push` for every point, then `best_heading`), local and global mode;
//! - `voronoi_cells`: the partition of N robots at seeded uniform positions in a square;
//! - `frontier`: a sensing step at the edge of an explored blob on a 1024 x 1024 grid, then
//!   `Frontier::update` with the revealed cells (both, and the update alone);
//! - `simulation_step`: one full `Simulation::step` of `paper-fig7` at iteration 10.
//!
//! Inputs are built outside the timed part (`iter_batched`), so the numbers are the kernels
//! alone. Timings are measured here and in `discoverage-bench`, never asserted in tests.

use std::f64::consts::TAU;
use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BatchSize, BenchmarkId, Criterion, Throughput};
use discoverage::frontier::Frontier;
use discoverage::geometry::{ConvexRegion, Vec2};
use discoverage::grid::GridMap;
use discoverage::objective::{HeadingMode, RobotObjective};
use discoverage::partition::voronoi_cells;
use discoverage::random::SplitMix64;
use discoverage::sensing::DiscSensor;
use discoverage::{Scenario, Simulation};

/// The paper's parameters (theta, sigma) and cell area (0.4 m cells).
const THETA: f64 = 0.5;
const SIGMA: f64 = 2.0;
const CELL_AREA: f64 = 0.4 * 0.4;

fn square(side: f64) -> ConvexRegion {
    ConvexRegion::new(&[[0.0, 0.0], [side, 0.0], [side, side], [0.0, side]])
        .expect("a square is a convex region")
}

/// `count` frontier points on a ring of radii 2-4 m around `centre`, weighted so that H has
/// one clear basin (towards +1 rad) among smaller bumps, like a robot inside its blob.
fn ring(centre: Vec2, count: usize) -> Vec<(Vec2, f64)> {
    let mut rng = SplitMix64::new(7);
    (0..count)
        .map(|k| {
            let a = TAU * (k as f64 + rng.next_f64()) / count as f64;
            let r = 2.0 + 2.0 * rng.next_f64();
            let w = CELL_AREA * (1.0 + 0.5 * (a - 1.0).cos() + 0.2 * (5.0 * a).sin());
            (centre + r * Vec2::new(a.cos(), a.sin()), w)
        })
        .collect()
}

fn heading_search(c: &mut Criterion) {
    let mut group = c.benchmark_group("heading_search");
    let p = Vec2::new(10.0, 10.0);
    let cases = [
        (HeadingMode::Local, 100),
        (HeadingMode::Local, 1000),
        (HeadingMode::Local, 10_000),
        (HeadingMode::Global, 1000),
    ];
    for (mode, count) in cases {
        let points = ring(p, count);
        let mut objective = RobotObjective::default();
        group.throughput(Throughput::Elements(count as u64));
        group.bench_with_input(
            BenchmarkId::new(mode.name(), count),
            &points,
            |b, points| {
                b.iter(|| {
                    objective.reset(THETA);
                    for &(q, w) in points {
                        objective.push(p, q, w, SIGMA);
                    }
                    black_box(objective.best_heading(mode, black_box(0.0)))
                })
            },
        );
    }
    group.finish();
}

/// `count` seeded uniform positions in a square of side `10 sqrt(count)` m (about 100 m²
/// per robot), and that square.
fn robots(count: usize) -> (ConvexRegion, Vec<Vec2>) {
    let side = 10.0 * (count as f64).sqrt();
    let mut rng = SplitMix64::new(11);
    let positions = (0..count)
        .map(|_| Vec2::new(side * rng.next_f64(), side * rng.next_f64()))
        .collect();
    (square(side), positions)
}

fn partition(c: &mut Criterion) {
    let mut group = c.benchmark_group("voronoi_cells");
    for count in [100, 10_000] {
        let (region, positions) = robots(count);
        group.throughput(Throughput::Elements(count as u64));
        if count >= 10_000 {
            group.sample_size(20);
        }
        group.bench_with_input(BenchmarkId::from_parameter(count), &positions, |b, pos| {
            b.iter(|| black_box(voronoi_cells(&region, black_box(pos))))
        });
    }
    group.finish();
}

/// A 1024 x 1024 grid (0.4 m cells) with an explored disc of radius 20 m around `centre`,
/// and its frontier.
fn explored_blob(centre: Vec2) -> (GridMap, Frontier) {
    let scenario = Scenario {
        region: vec![[0.0, 0.0], [409.6, 0.0], [409.6, 409.6], [0.0, 409.6]],
        robots: vec![discoverage::RobotStart {
            position: centre,
            heading: 0.0,
        }],
        ..Scenario::preset("paper-fig7").expect("preset")
    };
    let mut sim = Simulation::new(&scenario).expect("a valid scenario");
    sim.reveal(&[centre], Some(20.0)).expect("finite points");
    (sim.grid().clone(), sim.frontier().clone())
}

fn frontier(c: &mut Criterion) {
    let mut group = c.benchmark_group("frontier");
    let centre = Vec2::new(200.0, 200.0);
    let (grid, frontier) = explored_blob(centre);
    let sensor = DiscSensor::new(2.0);
    // A robot at the blob's edge, one step (0.4 m) further out than the edge.
    let at = centre + Vec2::new(20.4, 0.0);
    group.bench_function("sense_and_update", |b| {
        b.iter_batched_ref(
            || (grid.clone(), frontier.clone(), Vec::with_capacity(128)),
            |(grid, frontier, revealed)| {
                sensor.reveal(grid, at, revealed);
                frontier.update(grid, revealed);
                black_box(frontier.len())
            },
            BatchSize::LargeInput,
        )
    });
    group.bench_function("update", |b| {
        b.iter_batched_ref(
            || {
                let (mut grid, frontier) = (grid.clone(), frontier.clone());
                let mut revealed = Vec::with_capacity(128);
                sensor.reveal(&mut grid, at, &mut revealed);
                (grid, frontier, revealed)
            },
            |(grid, frontier, revealed)| {
                frontier.update(grid, revealed);
                black_box(frontier.len())
            },
            BatchSize::LargeInput,
        )
    });
    group.finish();
}

fn simulation_step(c: &mut Criterion) {
    let scenario = Scenario::preset("paper-fig7").expect("preset");
    c.bench_function("simulation_step/paper-fig7", |b| {
        b.iter_batched_ref(
            || {
                let mut sim = Simulation::new(&scenario).expect("a valid scenario");
                sim.run_for(10).unwrap();
                sim
            },
            |sim| black_box(sim.step().unwrap()),
            BatchSize::SmallInput,
        )
    });
}

criterion_group!(
    benches,
    heading_search,
    partition,
    frontier,
    simulation_step
);
criterion_main!(benches);
