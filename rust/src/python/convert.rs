//! Array and point conversions between numpy / Python objects and the core's types.

use numpy::ndarray::{Array2, ArrayView2, Axis};
use numpy::{
    AllowTypeChange, IntoPyArray, PyArray2, PyArrayDescrMethods, PyArrayLike1, PyArrayLike2,
    PyReadonlyArray2, PyUntypedArray, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::PyList;

use crate::frontier::Frontier;
use crate::geometry::{ConvexRegion, Vec2};
use crate::grid::{GridMap, GridSpec, Neighbourhood};
use crate::occupancy::{read_with_frontier, OccupancyThresholds, OccupancyValue};
use crate::partition::Cell;

use super::errors::*;

/// The one rule for numbers, as for scenario keys (`docs/errors.md`): an int or a float,
/// Python's or numpy's, alone or in a list, tuple or array of an integer or float dtype;
/// a bool, a string (`"1"` too), bytes, a complex number or an array of another dtype is
/// a `ParameterError` naming `name`. Lists and tuples are looked at element by element
/// (nested up to four deep: deeper is the shape's error); other array-likes by the dtype
/// numpy gives them.
pub(crate) fn numbers_only(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<()> {
    numbers_within(obj, name, 4)
}

fn numbers_within(obj: &Bound<'_, PyAny>, name: &str, depth: usize) -> PyResult<()> {
    use pyo3::types::PyTuple;
    let py = obj.py();
    let refuse = |got: String| param_error(py, name, format!("must hold numbers, got {got}"));
    let shown = |o: &Bound<'_, PyAny>| -> PyResult<String> {
        Ok(format!("{} ({})", o.repr()?, o.get_type().name()?))
    };
    if let Ok(arr) = obj.cast::<PyUntypedArray>() {
        let kind = char::from(arr.dtype().kind());
        return match kind {
            'i' | 'u' | 'f' => Ok(()),
            _ => Err(refuse(format!("an array of dtype {}", arr.dtype()))),
        };
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        if depth == 0 {
            return Ok(());
        }
        for item in obj.try_iter()? {
            numbers_within(&item?, name, depth - 1)?;
        }
        return Ok(());
    }
    let is_bool = obj.is_instance_of::<pyo3::types::PyBool>() || obj.get_type().name()? == "bool_";
    if is_bool || obj.hasattr("encode")? || obj.hasattr("decode")? {
        return Err(refuse(shown(obj)?));
    }
    if obj.hasattr("__float__")? || obj.hasattr("__index__")? {
        return Ok(()); // a number; complex numbers have no __float__
    }
    if obj.hasattr("__array__")? || obj.hasattr("__array_interface__")? {
        // Another array-like: judged by the dtype numpy gives it (an interrupt raised in
        // its conversion reaches Python as it is).
        let np = py.import("numpy")?;
        let arr = np.call_method1("asarray", (obj,)).map_err(|e| {
            unless_interrupt(py, e, |e| {
                param_error(py, name, format!("must be an array of numbers: {e}"))
            })
        })?;
        return numbers_within(&arr, name, depth);
    }
    Err(refuse(shown(obj)?))
}

/// An `(n, 2)` array-like of finite-or-not floats (finiteness is the core's to judge).
pub(crate) fn points(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<Vec2>> {
    let py = obj.py();
    if obj.len().is_ok_and(|n| n == 0) {
        return Ok(Vec::new()); // an empty list or (0,)-shaped array: no points
    }
    numbers_only(obj, name)?;
    let arr: PyArrayLike2<'_, f64, AllowTypeChange> = obj.extract().map_err(|e| {
        unless_interrupt(py, e, |_| {
            param_error(
                py,
                name,
                "must be an array of shape (n, 2) of numbers (metres)",
            )
        })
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
    let mut out = try_vec(py, name, view.nrows())?;
    out.extend(view.rows().into_iter().map(|r| Vec2::new(r[0], r[1])));
    Ok(out)
}

/// An empty vector with room for `n` items, or an `InputError` naming `name` when the
/// memory cannot be had: a huge view (`numpy.broadcast_to` makes one of any size without
/// memory) must not abort the interpreter.
pub(crate) fn try_vec<T>(py: Python<'_>, name: &str, n: usize) -> PyResult<Vec<T>> {
    let mut v = Vec::new();
    v.try_reserve_exact(n)
        .map_err(|_| too_large(py, name, n, std::mem::size_of::<T>()))?;
    Ok(v)
}

/// Whether `n` items of `size` bytes can be had now: a probe allocation, given back at once,
/// before a conversion that grows its buffers step by step (serde's). The error says why.
pub(crate) fn room_for(n: usize, size: usize) -> Result<(), String> {
    let message = || {
        format!(
            "has {n} entries: {:.1} GB of memory that cannot be had",
            n as f64 * size as f64 / 1e9
        )
    };
    let bytes = n.checked_mul(size).ok_or_else(message)?;
    let mut probe: Vec<u8> = Vec::new();
    probe.try_reserve_exact(bytes).map_err(|_| message())
}

fn too_large(py: Python<'_>, name: &str, n: usize, size: usize) -> PyErr {
    param_error(
        py,
        name,
        format!(
            "has {n} entries: {:.1} GB of memory that cannot be had",
            n as f64 * size as f64 / 1e9
        ),
    )
}

/// A convex region from its corners, an `(n, 2)` array-like (metres).
pub(crate) fn region_from_py(obj: &Bound<'_, PyAny>) -> PyResult<ConvexRegion> {
    let corners: Vec<[f64; 2]> = points(obj, "region")?.iter().map(|p| [p.x, p.y]).collect();
    ConvexRegion::new(&corners).or_raise(obj.py())
}

pub(crate) fn values1(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
    let py = obj.py();
    numbers_only(obj, name)?;
    if let Ok(x) = obj.extract::<f64>() {
        return Ok(vec![x]);
    }
    let arr: PyArrayLike1<'_, f64, AllowTypeChange> = obj.extract().map_err(|e| {
        unless_interrupt(py, e, |_| {
            param_error(py, name, "must be a 1-D array of numbers")
        })
    })?;
    let view = arr.as_array();
    let mut out = try_vec(py, name, view.len())?;
    out.extend(view.iter().copied());
    Ok(out)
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

/// An integer occupancy grid borrowed from numpy in its own dtype (no copy).
pub(crate) enum OccupancyArray<'py> {
    I8(PyReadonlyArray2<'py, i8>),
    I16(PyReadonlyArray2<'py, i16>),
    I32(PyReadonlyArray2<'py, i32>),
    I64(PyReadonlyArray2<'py, i64>),
    U8(PyReadonlyArray2<'py, u8>),
    U16(PyReadonlyArray2<'py, u16>),
    U32(PyReadonlyArray2<'py, u32>),
    U64(PyReadonlyArray2<'py, u64>),
}

/// The data of an [`OccupancyArray`], which can cross into code that runs without the GIL.
pub(crate) enum OccupancyView<'a> {
    I8(ArrayView2<'a, i8>),
    I16(ArrayView2<'a, i16>),
    I32(ArrayView2<'a, i32>),
    I64(ArrayView2<'a, i64>),
    U8(ArrayView2<'a, u8>),
    U16(ArrayView2<'a, u16>),
    U32(ArrayView2<'a, u32>),
    U64(ArrayView2<'a, u64>),
}

/// Runs `$body` with `$a` bound to the array of whichever dtype `$e` holds.
macro_rules! each_dtype {
    ($t:ident, $e:expr, $a:ident => $body:expr) => {
        match $e {
            $t::I8($a) => $body,
            $t::I16($a) => $body,
            $t::I32($a) => $body,
            $t::I64($a) => $body,
            $t::U8($a) => $body,
            $t::U16($a) => $body,
            $t::U32($a) => $body,
            $t::U64($a) => $body,
        }
    };
}

impl<'py> OccupancyArray<'py> {
    /// (rows, columns).
    pub(crate) fn shape(&self) -> (usize, usize) {
        each_dtype!(OccupancyArray, self, a => (a.shape()[0], a.shape()[1]))
    }

    pub(crate) fn view(&self) -> OccupancyView<'_> {
        use OccupancyView as V;
        match self {
            OccupancyArray::I8(a) => V::I8(a.as_array()),
            OccupancyArray::I16(a) => V::I16(a.as_array()),
            OccupancyArray::I32(a) => V::I32(a.as_array()),
            OccupancyArray::I64(a) => V::I64(a.as_array()),
            OccupancyArray::U8(a) => V::U8(a.as_array()),
            OccupancyArray::U16(a) => V::U16(a.as_array()),
            OccupancyArray::U32(a) => V::U32(a.as_array()),
            OccupancyArray::U64(a) => V::U64(a.as_array()),
        }
    }

    fn extract(arr: &Bound<'py, PyUntypedArray>) -> Option<Self> {
        use OccupancyArray as A;
        None.or_else(|| arr.extract().ok().map(A::I8))
            .or_else(|| arr.extract().ok().map(A::I16))
            .or_else(|| arr.extract().ok().map(A::I32))
            .or_else(|| arr.extract().ok().map(A::I64))
            .or_else(|| arr.extract().ok().map(A::U8))
            .or_else(|| arr.extract().ok().map(A::U16))
            .or_else(|| arr.extract().ok().map(A::U32))
            .or_else(|| arr.extract().ok().map(A::U64))
    }
}

impl OccupancyView<'_> {
    /// The map of this grid and its frontier ([`crate::occupancy::read_with_frontier`]),
    /// read where it lies when its rows are contiguous (C order, also flipped or
    /// row-sliced: no copy); other layouts (a transposed array, a column step) are first
    /// copied to C order in their own dtype.
    pub(crate) fn read_with_frontier(
        &self,
        spec: GridSpec,
        region: &ConvexRegion,
        thresholds: OccupancyThresholds,
        neighbourhood: Neighbourhood,
    ) -> crate::error::Result<(GridMap, Frontier)> {
        each_dtype!(OccupancyView, self, v => {
            read_view(*v, spec, region, thresholds, neighbourhood)
        })
    }
}

fn read_view<T: OccupancyValue>(
    view: ArrayView2<'_, T>,
    spec: GridSpec,
    region: &ConvexRegion,
    thresholds: OccupancyThresholds,
    neighbourhood: Neighbourhood,
) -> crate::error::Result<(GridMap, Frontier)> {
    if view.strides()[1] == 1 || view.ncols() <= 1 {
        // `to_slice` cannot fail for a row of unit stride; an empty row would be reported.
        let row = |iy: usize| view.index_axis_move(Axis(0), iy).to_slice().unwrap_or(&[]);
        read_with_frontier(spec, region, row, thresholds, neighbourhood)
    } else {
        let c_order = view.as_standard_layout();
        let values = c_order.as_slice().unwrap_or(&[]);
        // A row past the values (which the shape rules out) would be reported, not read.
        let row = |iy: usize| values.get(iy * spec.nx..(iy + 1) * spec.nx).unwrap_or(&[]);
        read_with_frontier(spec, region, row, thresholds, neighbourhood)
    }
}

/// An occupancy grid from Python: any array-like of an integer dtype, 2-D. Native-endian
/// arrays are borrowed as they are; a byte-swapped one is converted to native order first.
pub(crate) fn occupancy_from_py<'py>(obj: &Bound<'py, PyAny>) -> PyResult<OccupancyArray<'py>> {
    let py = obj.py();
    let np = py.import("numpy")?;
    // A ragged list is numpy's ValueError: an input error naming the parameter.
    let arr = np.call_method1("asarray", (obj,)).map_err(|e| {
        unless_interrupt(py, e, |e| {
            param_error(
                py,
                "occupancy",
                format!("must be a 2-D integer array of shape (height, width): {e}"),
            )
        })
    })?;
    let arr = arr.cast_into::<PyUntypedArray>()?;
    let kind = char::from(arr.dtype().kind()).to_string();
    if kind != "i" && kind != "u" {
        return Err(param_error(
            py,
            "occupancy",
            format!("must be an integer array (ROS int8 convention), got dtype kind {kind:?}"),
        ));
    }
    if arr.ndim() != 2 {
        return Err(param_error(
            py,
            "occupancy",
            "must be a 2-D array of shape (height, width)",
        ));
    }
    if let Some(a) = OccupancyArray::extract(&arr) {
        return Ok(a);
    }
    let native = arr.dtype().call_method1("newbyteorder", ("=",))?;
    let arr = arr
        .call_method1("astype", (native,))?
        .cast_into::<PyUntypedArray>()?;
    OccupancyArray::extract(&arr).ok_or_else(|| {
        param_error(
            py,
            "occupancy",
            format!(
                "has the integer dtype {}, which is not one of int8..int64, uint8..uint64",
                arr.dtype()
            ),
        )
    })
}

/// `s` as Python writes a string literal in a repr: `'name'`.
pub(crate) fn py_quoted(s: &str) -> String {
    format!("'{}'", s.replace('\\', "\\\\").replace('\'', "\\'"))
}

/// An optional string as Python writes it in a repr: `'complete'` or `None`.
pub(crate) fn py_optional(s: Option<&str>) -> String {
    s.map_or_else(|| "None".to_string(), py_quoted)
}
