//! The density phi: how much an explored point is worth (paper eq. 2, 5 and 11).

use crate::error::{Error, Result};
use crate::geometry::Vec2;
use crate::grid::GridSpec;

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
                if !(scale.is_finite() && *scale > 0.0) {
                    return Err(Error::param(
                        "density.scale",
                        format!("must be positive and finite, got {scale}"),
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
                if let Some(i) = values.iter().position(|v| !(v.is_finite() && *v >= 0.0)) {
                    return Err(Error::param(
                        "density.values",
                        format!(
                            "value at row {}, column {} is {}: values must be finite and >= 0",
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
                        "has shape ({ny}, {nx}) but the map grid has shape ({}, {})",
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
                    sum += (-(dx * dx + dy * dy) * k).exp();
                }
                scale * sum
            }
            Density::Grid { .. } => f64::NAN,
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
