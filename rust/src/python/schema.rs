//! Python objects in and out of the one scenario schema (`crate::scenario::schema`).
//!
//! [`PyDe`] lets serde read a Python dict (or any value) as it reads a TOML document, so
//! dicts and keywords get the same defaults, forms and key-named errors as files. numpy
//! arrays of numbers are read straight from their buffer (any layout, int or float dtype),
//! without a Python object per element. A key whose value is None is taken as absent: its
//! default applies. Out, [`value_to_py`] turns the document into plain dicts, lists, floats,
//! ints, bools and strings (JSON-ready); [`scenario_to_py`] can put the bulky arrays in as
//! numpy arrays instead, for pickling and `replace`.

use std::fmt;

use numpy::ndarray::{ArrayView1, ArrayViewD, Axis, Ix1};
use numpy::{AllowTypeChange, PyArray1, PyArrayLikeDyn, PyArrayMethods, PyUntypedArray};
use pyo3::prelude::*;
use pyo3::types::{
    PyBool, PyDict, PyFloat, PyInt, PyList, PyMapping, PySequence, PyString, PyTuple,
};
use serde::de::value::F64Deserializer;
use serde::de::{
    self, DeserializeSeed, Deserializer, IntoDeserializer, MapAccess, SeqAccess, Visitor,
};

use crate::density::Density;
use crate::map::OccupancyMap;
use crate::scenario::{schema, Scenario};

use super::convert::points_to_py;
use super::errors::{must_propagate, OrRaise};
use super::maps::PyMap;

/// Reads a scenario from its dict form (or the keywords of `Scenario(...)`).
pub(crate) fn scenario_from_py(obj: &Bound<'_, PyAny>) -> PyResult<Scenario> {
    let py = obj.py();
    let interrupt = std::cell::RefCell::new(None);
    let obj = with_map_as_table(obj)?;
    let read = schema::read(PyDe(&obj), |e| describe(py, e, &interrupt));
    keep_interrupt(py, read, interrupt)
}

/// The document with a `Map` object under `map` replaced by its table form (`states` as
/// an array, `resolution`, `origin`), which the schema reads.
fn with_map_as_table<'py>(obj: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    let Ok(d) = obj.cast::<PyDict>() else {
        return Ok(obj.clone());
    };
    let Some(value) = d.get_item("map")? else {
        return Ok(obj.clone());
    };
    let Ok(map) = value.cast::<PyMap>() else {
        return Ok(obj.clone());
    };
    let copy = d.copy()?;
    copy.set_item("map", map_table(obj.py(), &map.get().inner)?)?;
    Ok(copy.into_any())
}

/// A map's table form, its states as an (ny, nx) array.
fn map_table<'py>(py: Python<'py>, m: &OccupancyMap) -> PyResult<Bound<'py, PyDict>> {
    let spec = m.spec();
    let t = PyDict::new(py);
    let states = PyArray1::from_slice(py, m.states()).reshape([spec.ny, spec.nx])?;
    t.set_item("states", states)?;
    t.set_item("resolution", spec.resolution)?;
    t.set_item("origin", (spec.origin.x, spec.origin.y))?;
    Ok(t)
}

/// `read` as a Python result, unless reading met an interrupt (or `MemoryError`), which is
/// raised as it is: a Ctrl-C while a dict is read is not an input error.
fn keep_interrupt<T>(
    py: Python<'_>,
    read: crate::error::Result<T>,
    interrupt: std::cell::RefCell<Option<PyErr>>,
) -> PyResult<T> {
    match (read, interrupt.into_inner()) {
        (Err(_), Some(e)) => Err(e),
        (read, _) => read.or_raise(py),
    }
}

/// Reads a density given on its own (None, "uniform", a dict with "kind", or a 2-D array).
pub(crate) fn density_from_py(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Density> {
    match obj {
        None => Ok(Density::Uniform),
        Some(o) if o.is_none() => Ok(Density::Uniform),
        Some(o) => {
            let py = o.py();
            let interrupt = std::cell::RefCell::new(None);
            let read = schema::read_density(PyDe(o), |e| describe(py, e, &interrupt));
            keep_interrupt(py, read, interrupt)
        }
    }
}

/// The scenario as a dict: with `arrays`, `robots` as an (n, 2) array with `headings` (n,)
/// and a grid density's `values` as an (ny, nx) array (the schema reads both forms back);
/// without, plain values only (JSON-ready).
pub(crate) fn scenario_to_py<'py>(
    py: Python<'py>,
    s: &Scenario,
    arrays: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let d = value_to_py(py, &schema::to_value(s, !arrays))?.cast_into::<PyDict>()?;
    if arrays {
        let positions: Vec<_> = s.robots.iter().map(|r| r.position).collect();
        let headings: Vec<f64> = s.robots.iter().map(|r| r.heading).collect();
        d.set_item("robots", points_to_py(py, &positions))?;
        d.set_item("headings", PyArray1::from_vec(py, headings))?;
        d.set_item("density", density_to_py(py, &s.density, true)?)?;
        if let Some(m) = s
            .map
            .as_ref()
            .filter(|m| m.source == crate::scenario::MapSource::Inline)
        {
            d.set_item("map", map_table(py, &m.map)?)?;
        }
    }
    Ok(d)
}

/// The density as a dict; with `arrays`, a grid's `values` as an (ny, nx) array.
pub(crate) fn density_to_py<'py>(
    py: Python<'py>,
    density: &Density,
    arrays: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let d = value_to_py(py, &schema::density_value(density, !arrays))?.cast_into::<PyDict>()?;
    if let (true, Density::Grid { values, ny, nx }) = (arrays, density) {
        let flat = PyArray1::from_slice(py, values);
        d.set_item("values", flat.reshape([*ny, *nx])?)?;
    }
    Ok(d)
}

/// A document value as plain Python objects.
pub(crate) fn value_to_py<'py>(py: Python<'py>, v: &toml::Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        toml::Value::String(s) => PyString::new(py, s).into_any(),
        toml::Value::Integer(i) => i.into_pyobject(py)?.into_any(),
        toml::Value::Float(f) => PyFloat::new(py, *f).into_any(),
        toml::Value::Boolean(b) => PyBool::new(py, *b).to_owned().into_any(),
        toml::Value::Datetime(t) => PyString::new(py, &t.to_string()).into_any(),
        toml::Value::Array(a) => {
            let items = a
                .iter()
                .map(|x| value_to_py(py, x))
                .collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any()
        }
        toml::Value::Table(t) => {
            let d = PyDict::new(py);
            for (k, x) in t {
                d.set_item(k, value_to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// A Python value has no place but its key path, which the schema adds. A Python error
/// that must reach Python as it is (see `unless_interrupt`) is kept in `interrupt`.
fn describe(
    py: Python<'_>,
    e: &DeError,
    interrupt: &std::cell::RefCell<Option<PyErr>>,
) -> (String, Option<String>) {
    if let Some(cause) = e.1.as_ref().filter(|c| must_propagate(py, c)) {
        *interrupt.borrow_mut() = Some(cause.clone_ref(py));
    }
    (e.0.clone(), None)
}

/// A serde error from reading Python objects: the message, and the Python error it came
/// from, if any.
#[derive(Debug)]
pub(crate) struct DeError(String, Option<PyErr>);

impl DeError {
    fn msg(message: impl Into<String>) -> Self {
        DeError(message.into(), None)
    }
}

impl fmt::Display for DeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for DeError {}

impl de::Error for DeError {
    fn custom<T: fmt::Display>(msg: T) -> Self {
        DeError::msg(msg.to_string())
    }
}

impl From<PyErr> for DeError {
    fn from(e: PyErr) -> Self {
        DeError(e.to_string(), Some(e))
    }
}

/// A Python object read by serde.
pub(crate) struct PyDe<'a, 'py>(pub(crate) &'a Bound<'py, PyAny>);

impl<'de> Deserializer<'de> for PyDe<'_, '_> {
    type Error = DeError;

    fn deserialize_any<V: Visitor<'de>>(self, v: V) -> Result<V::Value, DeError> {
        let obj = self.0;
        // The common types first, by exact checks; then numpy scalars and other protocols.
        if let Ok(x) = obj.cast::<PyFloat>() {
            return v.visit_f64(x.value());
        }
        if let Ok(b) = obj.cast::<PyBool>() {
            return v.visit_bool(b.is_true());
        }
        if obj.is_instance_of::<PyInt>() {
            return visit_int(obj, v);
        }
        if let Ok(s) = obj.cast::<PyString>() {
            return v.visit_str(&s.to_cow()?);
        }
        if let Ok(d) = obj.cast::<PyDict>() {
            return v.visit_map(DictAccess::new(d.iter().collect()));
        }
        if let Ok(l) = obj.cast::<PyList>() {
            return v.visit_seq(ListAccess::new(l.iter().collect()));
        }
        if let Ok(t) = obj.cast::<PyTuple>() {
            return v.visit_seq(ListAccess::new(t.iter().collect()));
        }
        if obj.is_none() {
            return v.visit_unit();
        }
        if obj.is_instance_of::<PyUntypedArray>() {
            return visit_array(obj, v);
        }
        if let Ok(b) = obj.extract::<bool>() {
            return v.visit_bool(b); // numpy.bool_
        }
        if obj.hasattr("__index__")? {
            return visit_int(obj, v); // numpy integers
        }
        if let Ok(x) = obj.extract::<f64>() {
            return v.visit_f64(x); // numpy floats of other widths, anything with __float__
        }
        if let Ok(m) = obj.cast::<PyMapping>() {
            return v.visit_map(DictAccess::new(
                m.items()?
                    .iter()
                    .map(|kv| kv.extract())
                    .collect::<PyResult<_>>()?,
            ));
        }
        if obj.hasattr("__array__")? {
            let np = obj.py().import("numpy")?;
            return visit_array(&np.call_method1("asarray", (obj,))?, v);
        }
        if let Ok(s) = obj.cast::<PySequence>() {
            if !obj.hasattr("decode")? {
                return v.visit_seq(ListAccess::new(
                    s.try_iter()?.collect::<PyResult<Vec<_>>>()?,
                ));
            }
        }
        Err(unexpected(obj, &v))
    }

    fn deserialize_option<V: Visitor<'de>>(self, v: V) -> Result<V::Value, DeError> {
        if self.0.is_none() {
            v.visit_none()
        } else {
            v.visit_some(self)
        }
    }

    fn deserialize_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        _fields: &'static [&'static str],
        v: V,
    ) -> Result<V::Value, DeError> {
        // A table, never a list of fields in order.
        let obj = self.0;
        if obj.cast::<PyDict>().is_ok() || obj.cast::<PyMapping>().is_ok() {
            self.deserialize_any(v)
        } else {
            Err(unexpected(obj, &v))
        }
    }

    fn deserialize_enum<V: Visitor<'de>>(
        self,
        _name: &'static str,
        _variants: &'static [&'static str],
        v: V,
    ) -> Result<V::Value, DeError> {
        // A variant without data, by name (`"gaussian_mixture"`).
        match self.0.cast::<PyString>() {
            Ok(s) => v.visit_enum(s.to_cow()?.into_owned().into_deserializer()),
            Err(_) => Err(unexpected(self.0, &v)),
        }
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf
        unit unit_struct newtype_struct seq tuple tuple_struct map identifier ignored_any
    }
}

/// The error for a value the schema has no reading of (a complex number, an object).
fn unexpected(obj: &Bound<'_, PyAny>, expected: &dyn de::Expected) -> DeError {
    let type_name = obj
        .get_type()
        .name()
        .map_or_else(|_| "object".to_string(), |n| n.to_string());
    let repr = obj.repr().map_or_else(|_| String::new(), |r| r.to_string());
    let shown: String = repr.chars().take(40).collect();
    de::Error::invalid_type(
        de::Unexpected::Other(&format!("{type_name} {shown}")),
        expected,
    )
}

fn visit_int<'de, V: Visitor<'de>>(obj: &Bound<'_, PyAny>, v: V) -> Result<V::Value, DeError> {
    if let Ok(i) = obj.extract::<i64>() {
        v.visit_i64(i)
    } else if let Ok(u) = obj.extract::<u64>() {
        v.visit_u64(u)
    } else {
        Err(de::Error::invalid_value(
            de::Unexpected::Other("an integer beyond 64 bits"),
            &v,
        ))
    }
}

/// A numpy array: numbers straight from the buffer; 0-d arrays as their scalar; arrays of
/// other dtypes (bool, object, complex, strings) element by element as Python objects.
fn visit_array<'de, V: Visitor<'de>>(obj: &Bound<'_, PyAny>, v: V) -> Result<V::Value, DeError> {
    let ndim: usize = obj.getattr("ndim")?.extract()?;
    if ndim == 0 {
        return PyDe(&obj.call_method0("item")?).deserialize_any(v);
    }
    let kind: String = obj.getattr("dtype")?.getattr("kind")?.extract()?;
    if !matches!(kind.as_str(), "i" | "u" | "f") {
        return PyDe(&obj.call_method0("tolist")?).deserialize_any(v);
    }
    // The conversion below grows buffers of about 16 bytes per number (values, or points of
    // two): make sure that memory is there, so a huge view fails with an error, not abort.
    let size: usize = obj.getattr("size")?.extract()?;
    super::convert::room_for(size, 16).map_err(DeError::msg)?;
    let arr: PyArrayLikeDyn<'_, f64, AllowTypeChange> = obj.extract()?;
    let view = arr.as_array();
    match view.clone().into_dimensionality::<Ix1>() {
        Ok(row) => v.visit_seq(ValuesAccess { row, at: 0 }),
        Err(_) => v.visit_seq(RowsAccess { view, at: 0 }),
    }
}

/// The sub-arrays along the first axis of an array of two or more dimensions.
struct RowsAccess<'a> {
    view: ArrayViewD<'a, f64>,
    at: usize,
}

impl<'de> SeqAccess<'de> for RowsAccess<'_> {
    type Error = DeError;

    fn next_element_seed<T: DeserializeSeed<'de>>(
        &mut self,
        seed: T,
    ) -> Result<Option<T::Value>, DeError> {
        if self.at >= self.view.len_of(Axis(0)) {
            return Ok(None);
        }
        let sub = self.view.clone().index_axis_move(Axis(0), self.at);
        self.at += 1;
        seed.deserialize(ArrayDe(sub)).map(Some)
    }

    fn size_hint(&self) -> Option<usize> {
        Some(self.view.len_of(Axis(0)) - self.at)
    }
}

/// The numbers of a one-dimensional array.
struct ValuesAccess<'a> {
    row: ArrayView1<'a, f64>,
    at: usize,
}

impl<'de> SeqAccess<'de> for ValuesAccess<'_> {
    type Error = DeError;

    fn next_element_seed<T: DeserializeSeed<'de>>(
        &mut self,
        seed: T,
    ) -> Result<Option<T::Value>, DeError> {
        let Some(&x) = self.row.get(self.at) else {
            return Ok(None);
        };
        self.at += 1;
        seed.deserialize(F64Deserializer::<DeError>::new(x))
            .map(Some)
    }

    fn size_hint(&self) -> Option<usize> {
        Some(self.row.len() - self.at)
    }
}

/// A sub-array of a numpy array.
struct ArrayDe<'a>(ArrayViewD<'a, f64>);

impl<'de> Deserializer<'de> for ArrayDe<'_> {
    type Error = DeError;

    fn deserialize_any<V: Visitor<'de>>(self, v: V) -> Result<V::Value, DeError> {
        match self.0.clone().into_dimensionality::<Ix1>() {
            Ok(row) => v.visit_seq(ValuesAccess { row, at: 0 }),
            Err(_) => v.visit_seq(RowsAccess {
                view: self.0,
                at: 0,
            }),
        }
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf
        option unit unit_struct newtype_struct seq tuple tuple_struct map struct enum
        identifier ignored_any
    }
}

/// The items of a Python list, tuple or other sequence.
struct ListAccess<'py> {
    items: std::vec::IntoIter<Bound<'py, PyAny>>,
    left: usize,
}

impl<'py> ListAccess<'py> {
    fn new(items: Vec<Bound<'py, PyAny>>) -> Self {
        let left = items.len();
        ListAccess {
            items: items.into_iter(),
            left,
        }
    }
}

impl<'de> SeqAccess<'de> for ListAccess<'_> {
    type Error = DeError;

    fn next_element_seed<T: DeserializeSeed<'de>>(
        &mut self,
        seed: T,
    ) -> Result<Option<T::Value>, DeError> {
        match self.items.next() {
            Some(x) => {
                self.left -= 1;
                seed.deserialize(PyDe(&x)).map(Some)
            }
            None => Ok(None),
        }
    }

    fn size_hint(&self) -> Option<usize> {
        Some(self.left)
    }
}

/// The items of a dict whose value is not None (None stands for "the default").
struct DictAccess<'py> {
    items: std::vec::IntoIter<(Bound<'py, PyAny>, Bound<'py, PyAny>)>,
    value: Option<Bound<'py, PyAny>>,
}

impl<'py> DictAccess<'py> {
    fn new(items: Vec<(Bound<'py, PyAny>, Bound<'py, PyAny>)>) -> Self {
        let kept: Vec<_> = items.into_iter().filter(|(_, v)| !v.is_none()).collect();
        DictAccess {
            items: kept.into_iter(),
            value: None,
        }
    }
}

impl<'de> MapAccess<'de> for DictAccess<'_> {
    type Error = DeError;

    fn next_key_seed<K: DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> Result<Option<K::Value>, DeError> {
        let Some((key, value)) = self.items.next() else {
            return Ok(None);
        };
        self.value = Some(value);
        let Ok(key) = key.cast::<PyString>() else {
            let repr = key.repr().map_or_else(|_| "?".into(), |r| r.to_string());
            return Err(DeError::msg(format!("keys must be strings, got {repr}")));
        };
        let key: String = key.to_cow()?.into_owned();
        seed.deserialize(IntoDeserializer::<DeError>::into_deserializer(key))
            .map(Some)
    }

    fn next_value_seed<T: DeserializeSeed<'de>>(&mut self, seed: T) -> Result<T::Value, DeError> {
        match self.value.take() {
            Some(v) => seed.deserialize(PyDe(&v)),
            None => Err(DeError::msg("a value without its key")),
        }
    }
}
