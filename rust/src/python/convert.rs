//! Array and point conversions between numpy / Python objects and the core's types.

use numpy::ndarray::Array2;
use numpy::{AllowTypeChange, IntoPyArray, PyArray2, PyArrayLike1, PyArrayLike2};
use pyo3::prelude::*;
use pyo3::types::PyList;

use crate::geometry::Vec2;
use crate::grid::GridMap;
use crate::partition::Cell;

use super::errors::*;

/// An `(n, 2)` array-like of finite-or-not floats (finiteness is the core's to judge).
pub(crate) fn points(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<Vec2>> {
    let py = obj.py();
    if obj.len().is_ok_and(|n| n == 0) {
        return Ok(Vec::new()); // an empty list or (0,)-shaped array: no points
    }
    let arr: PyArrayLike2<'_, f64, AllowTypeChange> = obj.extract().map_err(|_| {
        param_error(
            py,
            name,
            "must be an array of shape (n, 2) of numbers (metres)",
        )
    })?;
    let view = arr.as_array();
    if view.ncols() != 2 {
        return Err(param_error(
            py,
            name,
            format!(
                "must have shape (n, 2), got ({}, {})",
                view.nrows(),
                view.ncols()
            ),
        ));
    }
    Ok(view
        .rows()
        .into_iter()
        .map(|r| Vec2::new(r[0], r[1]))
        .collect())
}

pub(crate) fn values1(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
    let py = obj.py();
    if let Ok(x) = obj.extract::<f64>() {
        return Ok(vec![x]);
    }
    let arr: PyArrayLike1<'_, f64, AllowTypeChange> = obj
        .extract()
        .map_err(|_| param_error(py, name, "must be a 1-D array of numbers"))?;
    Ok(arr.as_array().iter().copied().collect())
}

pub(crate) fn point(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec2> {
    let py = obj.py();
    let v = values1(obj, name)?;
    if v.len() != 2 {
        return Err(param_error(
            py,
            name,
            format!("must be a pair (x, y), got {} values", v.len()),
        ));
    }
    Ok(Vec2::new(v[0], v[1]))
}

pub(crate) fn points_to_py<'py>(py: Python<'py>, pts: &[Vec2]) -> Bound<'py, PyArray2<f64>> {
    let flat: Vec<f64> = pts.iter().flat_map(|p| [p.x, p.y]).collect();
    Array2::from_shape_vec((pts.len(), 2), flat)
        .map(|a| a.into_pyarray(py))
        .unwrap_or_else(|_| PyArray2::zeros(py, [0, 2], false))
}

pub(crate) fn cells_to_py<'py>(py: Python<'py>, cells: &[Cell]) -> PyResult<Bound<'py, PyList>> {
    PyList::new(
        py,
        cells.iter().map(|c| points_to_py(py, c.polygon.vertices())),
    )
}

pub(crate) fn states_to_py<'py>(py: Python<'py>, grid: &GridMap) -> Bound<'py, PyArray2<u8>> {
    let spec = grid.spec();
    Array2::from_shape_vec((spec.ny, spec.nx), grid.states().to_vec())
        .map(|a| a.into_pyarray(py))
        .unwrap_or_else(|_| PyArray2::zeros(py, [0, 0], false))
}
