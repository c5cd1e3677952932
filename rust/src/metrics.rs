//! What a run measures beyond the explored fraction: the cells each robot saw (overlap),
//! contacts with walls and between robots. `docs/compare.md` defines every figure and its
//! source; the [`crate::World`] records them per iteration.

use crate::geometry::{ConvexRegion, Vec2};
use crate::grid::{state, GridSpec};
use crate::sensing::Truth;

/// Side of a tile of [`SeenByRobot`], cells (a tile is 64 x 64 cells, 512 bytes).
const TILE: usize = 64;

/// The cells each robot has seen, whatever another robot saw: one sparse bitset per robot,
/// in tiles of 64 x 64 cells allocated where the robot looked, so memory follows what the
/// robots saw (about `(1 + overlap) x seen cells / 8` bytes) rather than robots x cells.
#[derive(Clone, Debug)]
pub struct SeenByRobot {
    nx: usize,
    tiles_x: usize,
    tiles: usize,
    robots: Vec<RobotTiles>,
    union: Vec<u64>,
    union_cells: usize,
}

#[derive(Clone, Debug, Default)]
struct RobotTiles {
    tiles: Vec<Option<Box<[u64; TILE * TILE / 64]>>>,
    cells: usize,
}

impl SeenByRobot {
    /// Nothing seen yet, for `robots` robots on the grid `spec`.
    pub fn new(spec: &GridSpec, robots: usize) -> SeenByRobot {
        let tiles_x = spec.nx.div_ceil(TILE);
        let tiles = tiles_x * spec.ny.div_ceil(TILE);
        SeenByRobot {
            nx: spec.nx,
            tiles_x,
            tiles,
            robots: (0..robots).map(|_| RobotTiles::default()).collect(),
            union: vec![0; (spec.nx * spec.ny).div_ceil(64)],
            union_cells: 0,
        }
    }

    /// Robot `robot` saw `cells` (linear indices of the grid).
    pub fn add(&mut self, robot: usize, cells: &[u32]) {
        let (nx, tiles_x, tiles) = (self.nx, self.tiles_x, self.tiles);
        let r = &mut self.robots[robot];
        if r.tiles.is_empty() {
            r.tiles.resize_with(tiles, || None);
        }
        for &c in cells {
            let c = c as usize;
            let (x, y) = (c % nx, c / nx);
            let tile = r.tiles[(y / TILE) * tiles_x + x / TILE]
                .get_or_insert_with(|| Box::new([0; TILE * TILE / 64]));
            let bit = (y % TILE) * TILE + x % TILE;
            let (word, mask) = (bit / 64, 1u64 << (bit % 64));
            if tile[word] & mask == 0 {
                tile[word] |= mask;
                r.cells += 1;
                let (uw, um) = (c / 64, 1u64 << (c % 64));
                if self.union[uw] & um == 0 {
                    self.union[uw] |= um;
                    self.union_cells += 1;
                }
            }
        }
    }

    /// Cells each robot has seen.
    pub fn cells_by_robot(&self) -> Vec<usize> {
        self.robots.iter().map(|r| r.cells).collect()
    }

    /// Cells seen by at least one robot.
    pub fn union_cells(&self) -> usize {
        self.union_cells
    }

    /// Explore-Bench's overlap: the cells each robot saw, summed, over the cells any robot
    /// saw, minus 1 (0: no cell seen twice; 1: every cell seen by two robots on average).
    /// 0 while nothing was seen.
    pub fn overlap(&self) -> f64 {
        if self.union_cells == 0 {
            return 0.0;
        }
        let sum: usize = self.robots.iter().map(|r| r.cells).sum();
        sum as f64 / self.union_cells as f64 - 1.0
    }
}

/// The robots that touch a wall: whose disc of radius `radius` (metres; 0 for point robots)
/// overlaps an obstacle cell of the truth (for a point robot: lies in one, its closed
/// square), or whose centre lies outside `region` shrunk by `radius` (by more than
/// `1e-9` m: the outline of a convex region is a wall too). With [`Truth::KnownBorder`] the
/// outline is the only wall (the cells outside it are not walls a robot can touch).
pub fn wall_contacts(
    truth: &Truth,
    spec: &GridSpec,
    region: Option<&ConvexRegion>,
    positions: &[Vec2],
    radius: f64,
) -> usize {
    positions
        .iter()
        .filter(|&&p| {
            let outside = region.is_some_and(|q| {
                q.half_planes().iter().any(|h| {
                    let d = h.signed_distance(p);
                    d.is_nan() || d > 1e-9 - radius
                })
            });
            outside
                || match truth {
                    Truth::KnownBorder => false,
                    Truth::Map(map) => {
                        touches_obstacle(spec, p, radius, |c| map.state(c) == state::OBSTACLE)
                    }
                }
        })
        .count()
}

/// Whether the disc of `radius` metres at `p` overlaps a cell for which `obstacle` holds
/// (a point: lies in one's closed square); outside the grid counts as obstacle.
fn touches_obstacle(
    spec: &GridSpec,
    p: Vec2,
    radius: f64,
    obstacle: impl Fn(usize) -> bool,
) -> bool {
    let res = spec.resolution;
    let q = Vec2::new((p.x - spec.origin.x) / res, (p.y - spec.origin.y) / res);
    let rho = radius / res;
    if !(q.x.is_finite() && q.y.is_finite()) {
        return true;
    }
    let (x0, x1) = ((q.x - rho).floor() as i64, (q.x + rho).floor() as i64);
    let (y0, y1) = ((q.y - rho).floor() as i64, (q.y + rho).floor() as i64);
    let (nx, ny) = (spec.nx as i64, spec.ny as i64);
    for y in y0..=y1 {
        for x in x0..=x1 {
            // The distance from q to the cell's closed square (0 inside).
            let dx = (x as f64 - q.x).max(q.x - (x as f64 + 1.0)).max(0.0);
            let dy = (y as f64 - q.y).max(q.y - (y as f64 + 1.0)).max(0.0);
            let d2 = dx * dx + dy * dy;
            let touching = if rho > 0.0 { d2 < rho * rho } else { d2 == 0.0 };
            if !touching {
                continue;
            }
            if x < 0 || y < 0 || x >= nx || y >= ny || obstacle((y * nx + x) as usize) {
                return true;
            }
        }
    }
    false
}

/// Pairs of robots closer than `contact` metres, less a relative 1e-9 (or coinciding): for
/// robots of radius r,
/// `contact` is `2 r`, and never less than the partition's least separation
/// ([`crate::partition::contact_distance`]). `min_distance` is the smallest pairwise
/// distance, already known: nothing is counted, at no cost, when it rules every pair out.
pub fn robot_contacts(positions: &[Vec2], contact: f64, min_distance: f64) -> usize {
    // Less a relative 1e-9: the motion law holds robots at exactly the gap, which rounding
    // can put a few ulps inside it.
    let limit = contact * (1.0 - 1e-9);
    let touching = |d: f64| d < limit || d == 0.0;
    if !touching(min_distance) {
        return 0;
    }
    // A sweep over the positions sorted by x: pairs within `contact` in x only.
    let mut order: Vec<usize> = (0..positions.len()).collect();
    order.sort_by(|&a, &b| positions[a].x.total_cmp(&positions[b].x));
    let mut count = 0;
    for (k, &i) in order.iter().enumerate() {
        for &j in &order[k + 1..] {
            if positions[j].x - positions[i].x > contact {
                break;
            }
            if touching((positions[j] - positions[i]).norm()) {
                count += 1;
            }
        }
    }
    count
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::GridMap;

    fn spec(n: usize) -> GridSpec {
        GridSpec::new(Vec2::new(0.0, 0.0), 1.0, n, n).unwrap()
    }

    #[test]
    fn overlap_counts_cells_seen_by_two_robots_once_in_the_union() {
        let mut seen = SeenByRobot::new(&spec(100), 2);
        seen.add(0, &[0, 1, 2, 3]);
        seen.add(1, &[2, 3, 4, 5, 9999]);
        seen.add(1, &[2, 3]); // seen again by the same robot: counted once
        assert_eq!(seen.cells_by_robot(), vec![4, 5]);
        assert_eq!(seen.union_cells(), 7);
        assert!((seen.overlap() - (9.0 / 7.0 - 1.0)).abs() < 1e-15);
    }

    #[test]
    fn overlap_is_zero_before_anything_is_seen() {
        assert_eq!(SeenByRobot::new(&spec(3), 4).overlap(), 0.0);
    }

    #[test]
    fn a_disc_touching_an_obstacle_cell_is_a_wall_contact() {
        let mut states = vec![state::FREE; 100];
        states[5 * 10 + 5] = state::OBSTACLE; // the square [5, 6] x [5, 6]
        let truth = Truth::Map(GridMap::from_states(spec(10), states).unwrap());
        let s = spec(10);
        let at = |x: f64, y: f64, r: f64| wall_contacts(&truth, &s, None, &[Vec2::new(x, y)], r);
        assert_eq!(at(4.7, 5.5, 0.25), 0); // 0.3 m off the face
        assert_eq!(at(4.7, 5.5, 0.35), 1);
        assert_eq!(at(5.5, 5.5, 0.0), 1); // a point robot inside
        assert_eq!(at(4.99, 5.5, 0.0), 0);
        assert_eq!(at(0.1, 5.0, 0.2), 1); // its disc leaves the grid
    }

    #[test]
    fn leaving_the_region_shrunk_by_the_radius_is_a_wall_contact() {
        let region =
            ConvexRegion::new(&[[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]]).unwrap();
        let s = spec(10);
        let at = |x: f64, r: f64| {
            wall_contacts(
                &Truth::KnownBorder,
                &s,
                Some(&region),
                &[Vec2::new(x, 5.0)],
                r,
            )
        };
        assert_eq!(at(0.5, 0.5), 0);
        assert_eq!(at(0.49, 0.5), 1);
        assert_eq!(at(-0.1, 0.0), 1);
    }

    #[test]
    fn robot_contacts_count_overlapping_pairs() {
        let p = [
            Vec2::new(0.0, 0.0),
            Vec2::new(0.5, 0.0),
            Vec2::new(0.9, 0.0),
            Vec2::new(5.0, 0.0),
        ];
        let min = crate::world::min_pairwise_distance(&p);
        assert_eq!(robot_contacts(&p, 0.6, min), 2); // (0, 1) at 0.5 and (1, 2) at 0.4
        assert_eq!(robot_contacts(&p, 0.2, min), 0);
        assert_eq!(robot_contacts(&p, 0.0, min), 0);
        let same = [Vec2::new(1.0, 1.0), Vec2::new(1.0, 1.0)];
        assert_eq!(robot_contacts(&same, 0.0, 0.0), 1);
        // Held at the gap, a few ulps inside it by rounding: not touching.
        let held = [Vec2::new(0.0, 0.0), Vec2::new(5e-5 * (1.0 - 1e-15), 0.0)];
        let min = crate::world::min_pairwise_distance(&held);
        assert_eq!(robot_contacts(&held, 5e-5, min), 0);
        assert_eq!(robot_contacts(&held, 5e-5 * (1.0 + 1e-6), min), 1);
    }
}
