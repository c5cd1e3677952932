//! Frontier cells grouped into connected frontiers (explore_lite's `FrontierSearch`: a
//! frontier is an 8-connected set of frontier cells).

use crate::geometry::Vec2;
use crate::grid::GridSpec;

/// One connected frontier.
#[derive(Clone, Debug, PartialEq)]
pub struct FrontierGroup {
    /// Its cells, as positions in the view's frontier list, increasing.
    pub cells: Vec<usize>,
    /// The mean of its cell centres, metres.
    pub centroid: Vec2,
    /// The cell (a position in the frontier list) nearest to the centroid, ties to the
    /// lowest: the point a robot is sent to (explore_lite sends it to the centroid, which
    /// need not be a frontier cell, nor reachable).
    pub goal: usize,
}

impl FrontierGroup {
    /// Its size, metres: cells times the cell side (explore_lite's `size * resolution`).
    pub fn size(&self, spec: &GridSpec) -> f64 {
        self.cells.len() as f64 * spec.resolution
    }
}

/// The connected frontiers of `frontier` (linear indices of `spec`, increasing): cells
/// 8-connected to each other are one frontier. Frontiers come in the order of their lowest
/// cell; O(F) for F frontier cells. `lookup` is scratch memory kept between calls (a
/// position per grid cell, allocated once, reset cell by cell after use).
pub fn frontier_groups(
    spec: &GridSpec,
    frontier: &[u32],
    lookup: &mut Vec<u32>,
) -> Vec<FrontierGroup> {
    let (nx, ny) = (spec.nx as i64, spec.ny as i64);
    if lookup.len() != spec.len() {
        lookup.clear();
        lookup.resize(spec.len(), u32::MAX);
    }
    for (k, &c) in frontier.iter().enumerate() {
        lookup[c as usize] = k as u32;
    }
    let position = |ix: i64, iy: i64| -> Option<usize> {
        if ix < 0 || iy < 0 || ix >= nx || iy >= ny {
            return None;
        }
        match lookup[(iy * nx + ix) as usize] {
            u32::MAX => None,
            k => Some(k as usize),
        }
    };
    let mut seen = vec![false; frontier.len()];
    let mut groups = Vec::new();
    let mut stack = Vec::new();
    for start in 0..frontier.len() {
        if seen[start] {
            continue;
        }
        seen[start] = true;
        stack.push(start);
        let mut cells = Vec::new();
        while let Some(k) = stack.pop() {
            cells.push(k);
            let c = frontier[k] as i64;
            let (ix, iy) = (c % nx, c / nx);
            for dy in -1..=1 {
                for dx in -1..=1 {
                    if let Some(j) = position(ix + dx, iy + dy) {
                        if !seen[j] {
                            seen[j] = true;
                            stack.push(j);
                        }
                    }
                }
            }
        }
        cells.sort_unstable();
        let mut sum = Vec2::new(0.0, 0.0);
        for &k in &cells {
            sum += spec.centre(frontier[k] as usize);
        }
        let centroid = sum / cells.len() as f64;
        let mut goal = cells[0];
        let mut best = f64::INFINITY;
        for &k in &cells {
            let d = (spec.centre(frontier[k] as usize) - centroid).norm_squared();
            if d < best {
                best = d;
                goal = k;
            }
        }
        groups.push(FrontierGroup {
            cells,
            centroid,
            goal,
        });
    }
    for &c in frontier {
        lookup[c as usize] = u32::MAX;
    }
    groups
}
