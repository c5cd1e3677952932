//! Geometry queries on a convex region: the engine's own inside test, for figures and
//! checks that must agree with the engine on every point.

use numpy::PyArray1;
use pyo3::prelude::*;

use crate::geometry::{ConvexRegion, Vec2};

use super::convert::*;
use super::errors::*;

/// Whether each of `points` (n, 2) lies in the convex `region` (corners, either
/// orientation), by the engine's rule: on the boundary and within 1e-9 m outside it counts
/// as inside (`docs/algorithm.md` section 1).
#[pyfunction]
pub(crate) fn region_contains<'py>(
    py: Python<'py>,
    region: Bound<'py, PyAny>,
    points: Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<bool>>> {
    let corners: Vec<[f64; 2]> = self::points(&region, "region")?
        .iter()
        .map(|p| [p.x, p.y])
        .collect();
    let region = ConvexRegion::new(&corners).or_raise(py)?;
    let pts: Vec<Vec2> = self::points(&points, "points")?;
    let inside = guarded(py, move || {
        pts.iter().map(|&q| region.contains(q)).collect()
    })?;
    Ok(PyArray1::from_vec(py, inside))
}
