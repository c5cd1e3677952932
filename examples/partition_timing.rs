//! Wall-clock timing of the Voronoi partition, for before/after comparisons.
//!
//! `cargo run --release --example partition_timing -- [robots] [runs]` (defaults 100000, 15):
//! `robots` seeded uniform positions in a square of 100 m² per robot (as in
//! `discoverage-bench`), `runs` timed calls of `voronoi_cells` after one warm-up (freeing the
//! cells is not timed, as in `time_partition`); prints the median and the spread in
//! milliseconds, and a checksum of the cells (vertex bits and neighbour lists) so that two
//! builds can be compared bit for bit.
//! `... -- [robots] [runs] line` puts the robots on a vertical line through a square of side
//! 10 m instead (spacing 10 m / robots), `... grid` on a square lattice of the same square:
//! the degenerate sets where every cell is a long strip or a square with many equidistant
//! neighbours.
//! Thread count: rayon's default, or `RAYON_NUM_THREADS`.
//!
//! `... -- fig7 [repetitions]` instead partitions the five start positions of the paper's
//! Fig. 7 in its 7-corner region `repetitions` times (default 10000) without timing, for
//! instruction counts under `valgrind --tool=callgrind`.

use std::hint::black_box;
use std::time::Instant;

use discoverage::geometry::{ConvexRegion, Vec2};
use discoverage::partition::voronoi_cells;
use discoverage::random::SplitMix64;
use discoverage::scenario::{PAPER_REGION, PAPER_STARTS};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().map(String::as_str) == Some("fig7") {
        let reps: usize = args
            .get(1)
            .map_or(10_000, |s| s.parse().expect("repetitions"));
        let region = ConvexRegion::new(&PAPER_REGION).expect("the paper region");
        let positions: Vec<Vec2> = PAPER_STARTS.iter().map(|p| Vec2::new(p[0], p[1])).collect();
        let mut vertices = 0;
        for _ in 0..reps {
            let cells = voronoi_cells(black_box(&region), black_box(&positions));
            vertices += cells
                .iter()
                .map(|c| c.polygon.vertices().len())
                .sum::<usize>();
        }
        println!("fig7: {reps} partitions of 5 robots, {vertices} vertices in all");
        return;
    }
    let n: usize = args.first().map_or(100_000, |s| s.parse().expect("robots"));
    let runs: usize = args.get(1).map_or(15, |s| s.parse().expect("runs"));
    let layout = args.get(2).map_or("random", String::as_str);
    let side = match layout {
        "line" | "grid" => 10.0,
        _ => 10.0 * (n as f64).sqrt(),
    };
    let region = ConvexRegion::new(&[[0.0, 0.0], [side, 0.0], [side, side], [0.0, side]])
        .expect("a square is a convex region");
    let mut rng = SplitMix64::new(42);
    let positions: Vec<Vec2> = match layout {
        "line" => (0..n)
            .map(|k| Vec2::new(5.0, side * (k as f64 + 0.5) / n as f64))
            .collect(),
        "grid" => {
            let m = (n as f64).sqrt().ceil() as usize;
            (0..n)
                .map(|k| {
                    let (a, b) = ((k % m) as f64 + 0.5, (k / m) as f64 + 0.5);
                    Vec2::new(side * a / m as f64, side * b / m as f64)
                })
                .collect()
        }
        _ => (0..n)
            .map(|_| Vec2::new(side * rng.next_f64(), side * rng.next_f64()))
            .collect(),
    };
    let cells = voronoi_cells(&region, &positions);
    let checksum = cells.iter().fold(0u64, |h, c| {
        let words = c
            .polygon
            .vertices()
            .iter()
            .flat_map(|v| [v.x.to_bits(), v.y.to_bits()]);
        let words = words.chain(c.neighbours.iter().map(|&j| j as u64));
        words
            .chain([u64::MAX])
            .fold(h, |h, w| (h ^ w).wrapping_mul(0x100_0000_01b3))
    });
    drop(cells);
    let mut ms: Vec<f64> = (0..runs)
        .map(|_| {
            let t = Instant::now();
            let cells = voronoi_cells(black_box(&region), black_box(&positions));
            let dt = t.elapsed().as_secs_f64() * 1e3;
            drop(black_box(cells));
            dt
        })
        .collect();
    ms.sort_by(f64::total_cmp);
    println!(
        "{n} robots ({layout}), {} threads: median {:.1} ms (min {:.1}, max {:.1}, {runs} runs), \
         checksum {checksum:016x}",
        rayon::current_num_threads(),
        ms[ms.len() / 2],
        ms[0],
        ms[ms.len() - 1]
    );
}
