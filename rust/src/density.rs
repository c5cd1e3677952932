//! The density phi: how much an explored point is worth (paper eq. 2, 5 and 11).

use crate::error::{Error, Result};
use crate::geometry::Vec2;
use crate::grid::GridSpec;
use crate::math::exp_nonpositive;

/// The largest density value or scale accepted (so that sums of weights cannot overflow).
pub const MAX_DENSITY: f64 = 1e300;

/// The density function phi over the region.
#[derive(Clone, Debug, PartialEq)]
pub enum Density {
    /// phi = 1 everywhere.
    Uniform,
    /// `scale * sum_j exp(-|q - c_j|² / (2 sigma²))`: unnormalised isotropic Gaussians
    /// (paper eq. 11 has scale 3, sigma 3 m).
    GaussianMixture {
        /// Means c_j, metres.
        centres: Vec<Vec2>,
        /// Common standard deviation, metres.
        sigma: f64,
        /// Factor in front of the sum.
        scale: f64,
    },
    /// One value per map cell, row-major with shape `(ny, nx)` of the map grid.
    Grid {
        /// Values, `ny * nx`, finite and non-negative.
        values: Vec<f64>,
        /// Rows.
        ny: usize,
        /// Columns.
        nx: usize,
    },
}

impl Density {
    /// Checks the parameters on their own (finite, positive widths, non-negative values).
    pub fn validate(&self) -> Result<()> {
        match self {
            Density::Uniform => Ok(()),
            Density::GaussianMixture {
                centres,
                sigma,
                scale,
            } => {
                if centres.is_empty() {
                    return Err(Error::param("density.centres", "needs at least one centre"));
                }
                if let Some(j) = centres
                    .iter()
                    .position(|c| !(c.x.is_finite() && c.y.is_finite()))
                {
                    return Err(Error::param(
                        "density.centres",
                        format!("centre {j} is not finite"),
                    ));
                }
                if !(sigma.is_finite() && *sigma > 0.0) {
                    return Err(Error::param(
                        "density.sigma",
                        format!("must be positive and finite, got {sigma}"),
                    ));
                }
                if !(scale.is_finite() && *scale > 0.0 && *scale <= MAX_DENSITY) {
                    return Err(Error::param(
                        "density.scale",
                        format!("must be positive and at most {MAX_DENSITY:e}, got {scale}"),
                    ));
                }
                Ok(())
            }
            Density::Grid { values, ny, nx } => {
                if values.len() != ny * nx {
                    return Err(Error::param(
                        "density.values",
                        format!("has {} values for a {ny} x {nx} grid", values.len()),
                    ));
                }
                if let Some(i) = values
                    .iter()
                    .position(|v| !(v.is_finite() && *v >= 0.0 && *v <= MAX_DENSITY))
                {
                    return Err(Error::param(
                        "density.values",
                        format!(
                            "value at row {}, column {} is {}: values must be in [0, 1e300]",
                            i / nx.max(&1),
                            i % nx.max(&1),
                            values[i]
                        ),
                    ));
                }
                Ok(())
            }
        }
    }

    /// Checks that the density fits the map grid (a grid density must have its shape).
    pub fn validate_for(&self, spec: &GridSpec) -> Result<()> {
        self.validate()?;
        if let Density::Grid { ny, nx, .. } = self {
            if (*ny, *nx) != (spec.ny, spec.nx) {
                return Err(Error::param(
                    "density.values",
                    format!(
                        "has shape ({ny}, {nx}) but the map grid has shape ({}, {}): a grid \
                         density gives phi for each map cell and is not resampled when the \
                         grid changes (its resolution, region or offset): give values of the \
                         grid's shape (Scenario.cell_centres() has the cells' centres) or a \
                         gaussian_mixture density",
                        spec.ny, spec.nx
                    ),
                ));
            }
        }
        Ok(())
    }

    /// phi at the centre `q` of the map cell with linear index `cell`.
    #[inline]
    pub fn at_cell(&self, q: Vec2, cell: usize) -> f64 {
        match self {
            Density::Uniform => 1.0,
            Density::GaussianMixture { .. } => self.at_point(q),
            Density::Grid { values, .. } => values[cell],
        }
    }

    /// `ln(phi(q) A)` of the cell with linear index `cell` of `spec` (A the cell area; minus
    /// infinity where phi is 0): the weight of a frontier cell in the objective, in log form.
    #[inline]
    pub fn log_weight(&self, spec: &GridSpec, cell: u32) -> f64 {
        let q = spec.centre(cell as usize);
        // ln phi + ln A: the product itself could overflow for a huge phi or cell.
        self.at_cell(q, cell as usize).ln() + 2.0 * spec.resolution.ln()
    }

    /// phi at a point; a grid density answers with the value of the cell containing it.
    /// For the grid variant, `spec` is needed: use [`Density::at_cell`].
    #[inline]
    pub fn at_point(&self, q: Vec2) -> f64 {
        match self {
            Density::Uniform => 1.0,
            Density::GaussianMixture {
                centres,
                sigma,
                scale,
            } => {
                let k = 1.0 / (2.0 * sigma * sigma);
                let mut sum = 0.0;
                for c in centres {
                    let (dx, dy) = (q.x - c.x, q.y - c.y);
                    sum += exp_nonpositive(-(dx * dx + dy * dy) * k);
                }
                scale * sum
            }
            Density::Grid { .. } => f64::NAN,
        }
    }

    /// An upper bound of phi (1 for uniform, the scale times the number of centres for a
    /// mixture, the largest value of a grid): sums of weights divide by it, so they cannot
    /// overflow.
    pub fn upper_bound(&self) -> f64 {
        match self {
            Density::Uniform => 1.0,
            Density::GaussianMixture { centres, scale, .. } => scale * centres.len() as f64,
            Density::Grid { values, .. } => values.iter().fold(0.0, |m: f64, &v| m.max(v)),
        }
    }

    /// Name of the variant, as in scenario files.
    pub fn kind(&self) -> &'static str {
        match self {
            Density::Uniform => "uniform",
            Density::GaussianMixture { .. } => "gaussian_mixture",
            Density::Grid { .. } => "grid",
        }
    }
}

/// phi on a rectangular block of map cells, for sums over many cells: a Gaussian mixture
/// is separable, `exp(-(dx² + dy²)/(2s²)) = exp(-dx²/(2s²)) exp(-dy²/(2s²))`, so the block
/// needs one exponential per column and row and centre instead of one per cell and centre,
/// and (with prefix sums of the column factors) a sum over a run of cells of one row costs
/// one term per centre instead of one per cell.
pub struct DensityBlock<'a> {
    density: &'a Density,
    spec: GridSpec,
    x0: usize,
    y0: usize,
    cols: usize,
    rows: usize,
    /// Per centre j: the column factors, then (in `ey`) the row factors.
    ex: Vec<f64>,
    ey: Vec<f64>,
    /// Per centre j, `cols + 1` prefix sums of the column factors (`px`) and of the column
    /// factors times the column's centre x (`pxx`): entry `c` sums columns `x0..x0 + c`.
    px: Vec<f64>,
    pxx: Vec<f64>,
}

impl<'a> DensityBlock<'a> {
    /// The block of columns `x0..=x1` and rows `y0..=y1` of the grid `spec`.
    pub fn new(
        density: &'a Density,
        spec: &GridSpec,
        (x0, x1): (usize, usize),
        (y0, y1): (usize, usize),
    ) -> Self {
        let (cols, rows) = (x1 + 1 - x0, y1 + 1 - y0);
        let (mut ex, mut ey) = (Vec::new(), Vec::new());
        let (mut px, mut pxx) = (Vec::new(), Vec::new());
        if let Density::GaussianMixture { centres, sigma, .. } = density {
            let k = 1.0 / (2.0 * sigma * sigma);
            // Plain indexed loops over f64 counters, so that the exponentials vectorise.
            let factors = |out: &mut Vec<f64>, first: f64, n: usize, c: f64| {
                let start = out.len();
                out.resize(start + n, 0.0);
                for (m, e) in out[start..].iter_mut().enumerate() {
                    // (Through i32, which converts to f64 in vector registers; m < 2^31.)
                    let d = (first + m as i32 as f64 * spec.resolution) - c;
                    *e = exp_nonpositive(-d * d * k);
                }
            };
            let (cx0, cy0) = (spec.centre_of(x0, 0).x, spec.centre_of(0, y0).y);
            ex.reserve_exact(centres.len() * cols);
            ey.reserve_exact(centres.len() * rows);
            for c in centres {
                factors(&mut ex, cx0, cols, c.x);
                factors(&mut ey, cy0, rows, c.y);
            }
            px.resize(centres.len() * (cols + 1), 0.0);
            pxx.resize(centres.len() * (cols + 1), 0.0);
            for (j, factors) in ex.chunks_exact(cols).enumerate() {
                let (p, pq) = (&mut px[j * (cols + 1)..], &mut pxx[j * (cols + 1)..]);
                let (mut s, mut sx) = (0.0, 0.0);
                for (c, &f) in factors.iter().enumerate() {
                    s += f;
                    sx += f * (cx0 + c as f64 * spec.resolution);
                    p[c + 1] = s;
                    pq[c + 1] = sx;
                }
            }
        }
        DensityBlock {
            density,
            spec: *spec,
            x0,
            y0,
            cols,
            rows,
            ex,
            ey,
            px,
            pxx,
        }
    }

    /// phi at the centre of cell `(ix, iy)` (inside the block).
    #[inline]
    pub fn at(&self, ix: usize, iy: usize) -> f64 {
        match self.density {
            Density::Uniform => 1.0,
            Density::GaussianMixture { scale, .. } => {
                let (cx, cy) = (ix - self.x0, iy - self.y0);
                let centres = self.ex.len() / self.cols.max(1);
                let mut sum = 0.0;
                for j in 0..centres {
                    sum += self.ex[j * self.cols + cx] * self.ey[j * self.rows + cy];
                }
                scale * sum
            }
            Density::Grid { values, .. } => values[iy * self.spec.nx + ix],
        }
    }

    /// `(factor · Σ phi(q), factor · Σ phi(q) q.x)` over the cells `a..=b` of row `iy`
    /// (inside the block), with `factor` applied before the sums so that they stay finite
    /// when `factor` is `1 / upper_bound`. For a Gaussian mixture this takes one difference
    /// of prefix sums per centre; it agrees with summing [`DensityBlock::at`] to rounding
    /// of the sum over the whole row of the block (which bounds the centroid's error).
    pub fn row_sums(&self, iy: usize, a: usize, b: usize, factor: f64) -> (f64, f64) {
        debug_assert!(self.x0 <= a && a <= b && b < self.x0 + self.cols);
        match self.density {
            Density::Uniform => {
                // In closed form: the centres are origin + (ix + 1/2) r, and the sum of the
                // n half-integers ix + 1/2 over a..=b is n (a + b + 1) / 2, exact in f64
                // (both factors are integers far below 2^26). Two roundings where a sum in
                // order takes n: at least as accurate, and O(1) per row, which is what makes
                // a centroid cost O(rows) (Lloyd's decision, the fallback). A grid density
                // of ones sums in order: the same centroid to rounding, not to the bit.
                let n = (b + 1 - a) as f64;
                let halves = n * (a + b + 1) as f64 * 0.5;
                let sx = n * self.spec.origin.x + halves * self.spec.resolution;
                (factor * n, factor * sx)
            }
            Density::GaussianMixture { scale, .. } => {
                let (ca, cb, cy) = (a - self.x0, b + 1 - self.x0, iy - self.y0);
                let stride = self.cols + 1;
                let (mut s, mut sx) = (0.0, 0.0);
                for (j, row) in self.ey.chunks_exact(self.rows).enumerate() {
                    let f = row[cy];
                    let base = j * stride;
                    s += f * (self.px[base + cb] - self.px[base + ca]);
                    sx += f * (self.pxx[base + cb] - self.pxx[base + ca]);
                }
                let k = scale * factor;
                (k * s, k * sx)
            }
            Density::Grid { values, .. } => {
                let row = &values[iy * self.spec.nx..];
                (a..=b).fold((0.0, 0.0), |(s, sx), ix| {
                    let w = factor * row[ix];
                    (s + w, sx + w * self.spec.centre_of(ix, 0).x)
                })
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_density_at_a_mean_is_three_plus_tails() {
        let d = Density::GaussianMixture {
            centres: vec![Vec2::new(6.0, 11.0), Vec2::new(3.0, 3.0)],
            sigma: 3.0,
            scale: 3.0,
        };
        let tail = (-(9.0f64 + 64.0) / 18.0).exp();
        assert!((d.at_point(Vec2::new(6.0, 11.0)) - 3.0 * (1.0 + tail)).abs() < 1e-12);
    }

    #[test]
    fn density_block_equals_pointwise_density() {
        let d = Density::GaussianMixture {
            centres: vec![
                Vec2::new(6.0, 11.0),
                Vec2::new(3.0, 3.0),
                Vec2::new(8.0, 1.0),
            ],
            sigma: 3.0,
            scale: 3.0,
        };
        let spec = GridSpec::new(Vec2::new(-1.0, 0.5), 0.4, 40, 30).unwrap();
        let block = DensityBlock::new(&d, &spec, (3, 25), (2, 17));
        for iy in 2..=17 {
            for ix in 3..=25 {
                let exact = d.at_cell(spec.centre_of(ix, iy), iy * 40 + ix);
                assert!(
                    (block.at(ix, iy) - exact).abs() <= 1e-14 * exact,
                    "{ix} {iy}"
                );
            }
        }
    }

    #[test]
    fn density_block_row_sums_equal_sums_of_pointwise_values() {
        let spec = GridSpec::new(Vec2::new(-1.0, 0.5), 0.4, 40, 30).unwrap();
        let mixture = Density::GaussianMixture {
            centres: vec![Vec2::new(6.0, 11.0), Vec2::new(3.0, 3.0)],
            sigma: 1.5,
            scale: 3.0,
        };
        let values: Vec<f64> = (0..1200).map(|k| (k % 7) as f64 * 0.25).collect();
        let grid = Density::Grid {
            values,
            ny: 30,
            nx: 40,
        };
        for d in [Density::Uniform, mixture, grid] {
            let block = DensityBlock::new(&d, &spec, (3, 25), (2, 17));
            for iy in [2, 9, 17] {
                for (a, b) in [(3, 3), (3, 25), (10, 20), (25, 25)] {
                    let factor = 0.125;
                    let (s, sx) = block.row_sums(iy, a, b, factor);
                    let (mut es, mut esx) = (0.0, 0.0);
                    for ix in a..=b {
                        let w = factor * d.at_cell(spec.centre_of(ix, iy), iy * 40 + ix);
                        es += w;
                        esx += w * spec.centre_of(ix, iy).x;
                    }
                    // Differences of prefix sums: exact to rounding of the block row's sum.
                    let (whole, whole_x) = block.row_sums(iy, 3, 25, factor);
                    let kind = d.kind();
                    assert!((s - es).abs() <= 1e-14 * whole, "{kind} {iy} {a} {b}");
                    assert!(
                        (sx - esx).abs() <= 1e-14 * whole_x.abs(),
                        "{kind} {iy} {a} {b}"
                    );
                }
            }
        }
    }

    /// The uniform row sum is in closed form: on a grid whose centres are exact binary
    /// fractions it is the exact sum, where a sum in order is not.
    #[test]
    fn uniform_row_sums_are_exact_on_binary_grids() {
        let spec = GridSpec::new(Vec2::new(-3.0, 0.0), 0.125, 5000, 1).unwrap();
        let block = DensityBlock::new(&Density::Uniform, &spec, (0, 4999), (0, 0));
        // Columns 17..=4711: centres -3 + (ix + 1/2) / 8, exactly representable.
        let (a, b) = (17usize, 4711usize);
        let n = (b + 1 - a) as i64;
        let eighths: i64 = (a as i64..=b as i64).map(|ix| -24 + ix).sum::<i64>() * 2 + n;
        let exact = eighths as f64 / 16.0; // the centres are (2 (ix - 24) + 1) / 16
        assert_eq!(block.row_sums(0, a, b, 1.0), (n as f64, exact));
    }

    #[test]
    fn grid_density_of_wrong_shape_is_rejected() {
        let d = Density::Grid {
            values: vec![1.0; 6],
            ny: 2,
            nx: 3,
        };
        let spec = GridSpec::new(Vec2::zeros(), 1.0, 2, 3).unwrap();
        let err = d.validate_for(&spec).unwrap_err();
        assert!(err.to_string().contains("density.values"), "{err}");
        let negative = Density::Grid {
            values: vec![1.0, -1.0],
            ny: 1,
            nx: 2,
        };
        assert!(negative.validate().is_err());
    }
}
