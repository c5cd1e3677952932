//! `Map`, `maps()` and `map_generators()`: occupancy maps from Python.

use std::path::{Path, PathBuf};

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes, PyDict, PyFloat, PyInt, PyList};

use crate::geometry::{ConvexRegion, Vec2};
use crate::grid::{state, GridSpec, Neighbourhood};
use crate::map::generate::{generate, KINDS};
use crate::map::ros::{ImageFormat, Interpretation, Mode};
use crate::map::{OccupancyMap, Polygon, MAPS};
use crate::sensing::Truth;

use super::convert::*;
use super::errors::*;

/// Two state arrays: the truth and the belief.
type StatePair<'py> = (Bound<'py, PyArray2<u8>>, Bound<'py, PyArray2<u8>>);

/// An occupancy map: free, obstacle and unknown cells with their geometry.
#[pyclass(name = "Map", module = "discoverage._core", frozen)]
pub(crate) struct PyMap {
    pub(crate) inner: OccupancyMap,
}

fn connectivity(py: Python<'_>, n: i64) -> PyResult<Neighbourhood> {
    Neighbourhood::from_size(n)
        .map_err(|_| param_error(py, "connectivity", format!("must be 4 or 8, got {n}")))
}

fn image_format(py: Python<'_>, name: Option<&str>) -> PyResult<Option<ImageFormat>> {
    match name {
        None => Ok(None),
        Some("pgm") => Ok(Some(ImageFormat::Pgm)),
        Some("png") => Ok(Some(ImageFormat::Png)),
        Some(other) => Err(param_error(
            py,
            "image_format",
            format!("must be \"pgm\" or \"png\", got {other:?}"),
        )),
    }
}

fn is_yaml(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("yaml") || e.eq_ignore_ascii_case("yml"))
}

/// A number (int or float, not bool) for `generate`'s keyword parameter `name`.
fn number(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<f64> {
    let py = obj.py();
    if obj.is_instance_of::<PyBool>()
        || !(obj.is_instance_of::<PyInt>() || obj.is_instance_of::<PyFloat>())
    {
        return Err(param_error(
            py,
            name,
            format!("must be a number, got {}", obj.repr()?),
        ));
    }
    obj.extract::<f64>()
        .map_err(|_| param_error(py, name, "must be a number"))
}

/// Rows of a 2-D array as `(ny, nx, values)` through numpy, as `dtype`.
fn array2<'py>(
    obj: &Bound<'py, PyAny>,
    dtype: &str,
    name: &str,
) -> PyResult<(usize, usize, Bound<'py, PyAny>)> {
    let py = obj.py();
    let arr = py
        .import("numpy")?
        .call_method1("ascontiguousarray", (obj, dtype))?;
    let shape: Vec<usize> = arr.getattr("shape")?.extract()?;
    if shape.len() != 2 {
        return Err(param_error(
            py,
            name,
            format!(
                "must be a 2-D array (ny, nx), got {} dimensions",
                shape.len()
            ),
        ));
    }
    Ok((shape[0], shape[1], arr))
}

#[pymethods]
impl PyMap {
    /// The built-in map `name` (see `discoverage.maps()`).
    #[staticmethod]
    fn builtin(py: Python<'_>, name: String) -> PyResult<Self> {
        let inner = guarded(py, move || OccupancyMap::builtin(&name))?.or_raise(py)?;
        Ok(PyMap { inner })
    }

    /// A map from a ROS map_server YAML file, or from a PGM or PNG image with the
    /// `resolution` (metres per pixel) and `origin` (lower-left corner, default (0, 0)) given
    /// here, read with `mode`, `negate` and the thresholds as map_server would.
    #[staticmethod]
    #[pyo3(signature = (path, *, resolution=None, origin=None, negate=false,
        occupied_thresh=Real::from(0.65), free_thresh=Real::from(0.196), mode="trinary"),
        text_signature = "(path, *, resolution=None, origin=None, negate=False, \
            occupied_thresh=0.65, free_thresh=0.196, mode=\"trinary\")")]
    #[allow(clippy::too_many_arguments)]
    fn from_file(
        py: Python<'_>,
        path: PathBuf,
        resolution: Option<Real>,
        origin: Option<Bound<'_, PyAny>>,
        negate: bool,
        occupied_thresh: Real,
        free_thresh: Real,
        mode: &str,
    ) -> PyResult<Self> {
        let resolution = resolution.map(|r| r.get(py, "resolution")).transpose()?;
        let occupied_thresh = occupied_thresh.get(py, "occupied_thresh")?;
        let free_thresh = free_thresh.get(py, "free_thresh")?;
        if is_yaml(&path) {
            for (given, name) in [
                (resolution.is_some(), "resolution"),
                (origin.is_some(), "origin"),
            ] {
                if given {
                    return Err(param_error(
                        py,
                        name,
                        format!(
                            "{} gives its own; pass it only with an image",
                            path.display()
                        ),
                    ));
                }
            }
            let inner = guarded(py, move || OccupancyMap::from_ros_file(&path))?.or_raise(py)?;
            return Ok(PyMap { inner });
        }
        let Some(resolution) = resolution else {
            return Err(param_error(
                py,
                "resolution",
                format!(
                    "{}: an image needs its resolution (metres per pixel); a .yaml map file \
                     carries its own",
                    path.display()
                ),
            ));
        };
        let origin = match origin {
            Some(o) => point(&o, "origin")?,
            None => Vec2::zeros(),
        };
        let mode = Mode::from_name(mode).ok_or_else(|| {
            param_error(
                py,
                "mode",
                format!("must be \"trinary\", \"scale\" or \"raw\", got {mode:?}"),
            )
        })?;
        for (name, v) in [
            ("occupied_thresh", occupied_thresh),
            ("free_thresh", free_thresh),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return Err(param_error(py, name, format!("must be in [0, 1], got {v}")));
            }
        }
        if free_thresh > occupied_thresh {
            return Err(param_error(
                py,
                "free_thresh",
                format!("{free_thresh} is above occupied_thresh {occupied_thresh}"),
            ));
        }
        let how = Interpretation {
            mode,
            negate,
            occupied_thresh,
            free_thresh,
        };
        let inner = guarded(py, move || {
            OccupancyMap::from_image_file(&path, resolution, origin, &how)
        })?
        .or_raise(py)?;
        Ok(PyMap { inner })
    }

    /// A map from a 2-D array (ny, nx), row 0 the lowest y (as `states` and ROS
    /// `nav_msgs/OccupancyGrid` data): bool (True obstacle), uint8 states (0 unknown, 1 free,
    /// 2 obstacle), or any other integer type as ROS occupancy (-1 unknown, 0..=100: at most
    /// `free_threshold` free, at least `occupied_threshold` obstacle, between unknown).
    #[staticmethod]
    #[pyo3(signature = (array, resolution, origin=None, *, free_threshold=Whole::from(25),
        occupied_threshold=Whole::from(65)),
        text_signature = "(array, resolution, origin=None, *, free_threshold=25, \
            occupied_threshold=65)")]
    fn from_array(
        py: Python<'_>,
        array: Bound<'_, PyAny>,
        resolution: Real,
        origin: Option<Bound<'_, PyAny>>,
        free_threshold: Whole,
        occupied_threshold: Whole,
    ) -> PyResult<Self> {
        let resolution = resolution.get(py, "resolution")?;
        let free_threshold = free_threshold.i64(py, "free_threshold")?;
        let occupied_threshold = occupied_threshold.i64(py, "occupied_threshold")?;
        let origin = match origin {
            Some(o) => point(&o, "origin")?,
            None => Vec2::zeros(),
        };
        let np = py.import("numpy")?;
        let kind: String = np
            .call_method1("asarray", (&array,))?
            .getattr("dtype")?
            .getattr("kind")?
            .extract()?;
        let dtype: String = np
            .call_method1("asarray", (&array,))?
            .getattr("dtype")?
            .getattr("name")?
            .extract()?;
        let (ny, nx, states) = match (kind.as_str(), dtype.as_str()) {
            ("b", _) => {
                let (ny, nx, arr) = array2(&array, "bool", "array")?;
                let a = arr.cast_into::<numpy::PyArray2<bool>>()?;
                let v: Vec<u8> = a
                    .readonly()
                    .as_slice()?
                    .iter()
                    .map(|&o| if o { state::OBSTACLE } else { state::FREE })
                    .collect();
                (ny, nx, v)
            }
            (_, "uint8") => {
                let (ny, nx, arr) = array2(&array, "uint8", "array")?;
                let a = arr.cast_into::<numpy::PyArray2<u8>>()?;
                let v = a.readonly().as_slice()?.to_vec();
                (ny, nx, v)
            }
            ("i" | "u", _) => {
                if !(0..=100).contains(&free_threshold) {
                    return Err(param_error(py, "free_threshold", "must be in 0..=100"));
                }
                if !(free_threshold < occupied_threshold && occupied_threshold <= 100) {
                    return Err(param_error(
                        py,
                        "occupied_threshold",
                        "must be in free_threshold+1..=100",
                    ));
                }
                let (ny, nx, arr) = array2(&array, "int64", "array")?;
                let a = arr.cast_into::<numpy::PyArray2<i64>>()?;
                let ro = a.readonly();
                let mut v = Vec::with_capacity(ny * nx);
                for (k, &x) in ro.as_slice()?.iter().enumerate() {
                    v.push(match x {
                        -1 => state::UNKNOWN,
                        x if (0..=free_threshold).contains(&x) => state::FREE,
                        x if (occupied_threshold..=100).contains(&x) => state::OBSTACLE,
                        x if (0..=100).contains(&x) => state::UNKNOWN,
                        x => {
                            return Err(param_error(
                                py,
                                "array",
                                format!(
                                    "occupancy {x} at row {}, column {}: values must be -1 or \
                                     0..=100",
                                    k / nx.max(1),
                                    k % nx.max(1)
                                ),
                            ))
                        }
                    });
                }
                (ny, nx, v)
            }
            _ => {
                return Err(param_error(
                    py,
                    "array",
                    format!("must be bool, uint8 states or integer occupancy, got dtype {dtype}"),
                ))
            }
        };
        let spec = GridSpec::new(origin, resolution, nx, ny).or_raise(py)?;
        let inner = OccupancyMap::from_states(spec, states)
            .map_err(|e| match e {
                crate::error::Error::InvalidParameter { reason, .. } => {
                    crate::error::Error::param("array", reason)
                }
                other => other,
            })
            .or_raise(py)?;
        Ok(PyMap { inner })
    }

    /// The map of a convex `region` (k, 2) at `resolution`: cells whose centre lies in the
    /// region are free, the others unknown; cells whose centre lies in one of `obstacles`
    /// (polygons (m, 2), convex or not) are obstacles.
    #[staticmethod]
    #[pyo3(signature = (region, resolution, obstacles=None))]
    fn from_polygon(
        py: Python<'_>,
        region: Bound<'_, PyAny>,
        resolution: Real,
        obstacles: Option<Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let resolution = resolution.get(py, "resolution")?;
        let corners: Vec<[f64; 2]> = points(&region, "region")?
            .iter()
            .map(|p| [p.x, p.y])
            .collect();
        let region = ConvexRegion::new(&corners).or_raise(py)?;
        let mut polygons = Vec::new();
        if let Some(obs) = obstacles {
            let items = obs.try_iter().map_err(|_| {
                param_error(py, "obstacles", "must be a list of polygons, each (m, 2)")
            })?;
            for (k, item) in items.enumerate() {
                let name = format!("obstacles[{k}]");
                let c: Vec<[f64; 2]> = points(&item?, &name)?.iter().map(|p| [p.x, p.y]).collect();
                polygons.push(Polygon::new(&c, &name).or_raise(py)?);
            }
        }
        let inner = guarded(py, move || {
            OccupancyMap::from_polygons(&region, &polygons, resolution)
        })?
        .or_raise(py)?;
        Ok(PyMap { inner })
    }

    /// A generated map of `kind` ("office", "cave", "maze", "random_obstacles") from `seed`;
    /// the keywords are the kind's parameters (see `discoverage.map_generators()`).
    #[staticmethod]
    #[pyo3(signature = (kind, seed=None, **params))]
    fn generate(
        py: Python<'_>,
        kind: String,
        seed: Option<Bound<'_, PyAny>>,
        params: Option<Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let seed = match seed {
            None => 0,
            Some(s) if s.is_instance_of::<PyInt>() && !s.is_instance_of::<PyBool>() => s
                .extract::<u64>()
                .map_err(|_| param_error(py, "seed", format!("must be in 0..=2**64-1, got {s}")))?,
            Some(s) => {
                return Err(param_error(
                    py,
                    "seed",
                    format!("must be an integer, got {}", s.repr()?),
                ))
            }
        };
        let mut values: Vec<(String, f64)> = Vec::new();
        if let Some(d) = params {
            for (k, v) in d.iter() {
                let name: String = k.extract()?;
                let x = number(&v, &name)?;
                values.push((name, x));
            }
        }
        let inner = guarded(py, move || {
            let pairs: Vec<(&str, f64)> = values.iter().map(|(k, v)| (k.as_str(), *v)).collect();
            generate(&kind, seed, &pairs)
        })?
        .or_raise(py)?;
        Ok(PyMap { inner })
    }

    /// The states, (ny, nx) uint8, row 0 the lowest y: 0 unknown, 1 free, 2 obstacle.
    #[getter]
    fn states<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<u8>> {
        let s = self.inner.spec();
        Array2::from_shape_vec((s.ny, s.nx), self.inner.states().to_vec())
            .map(|a| a.into_pyarray(py))
            .unwrap_or_else(|_| PyArray2::zeros(py, [0, 0], false))
    }

    /// Lower-left corner of cell (0, 0), metres.
    #[getter]
    fn origin(&self) -> (f64, f64) {
        let o = self.inner.spec().origin;
        (o.x, o.y)
    }

    /// Cell side, metres.
    #[getter]
    fn resolution(&self) -> f64 {
        self.inner.spec().resolution
    }

    /// (ny, nx).
    #[getter]
    fn shape(&self) -> (usize, usize) {
        let s = self.inner.spec();
        (s.ny, s.nx)
    }

    /// The lower-left and upper-right corners of the map, ((x0, y0), (x1, y1)), metres.
    #[getter]
    fn bounds(&self) -> ((f64, f64), (f64, f64)) {
        let (lo, hi) = self.inner.bounds();
        ((lo.x, lo.y), (hi.x, hi.y))
    }

    /// Cells per state: {"free": .., "obstacle": .., "unknown": ..}.
    #[getter]
    fn counts<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let c = self.inner.counts();
        let d = PyDict::new(py);
        d.set_item("free", c.free)?;
        d.set_item("obstacle", c.obstacle)?;
        d.set_item("unknown", c.unknown)?;
        Ok(d)
    }

    /// A 64-bit checksum of the shape and the states.
    #[getter]
    fn checksum(&self) -> u64 {
        self.inner.checksum()
    }

    /// The free cells reachable from the cells of `starts` (n, 2) through free cells, with
    /// 4 (side) or 8 neighbours: a (ny, nx) bool mask. A start outside the map or not in a
    /// free cell raises ParameterError naming the robot.
    #[pyo3(signature = (starts, connectivity=4))]
    fn reachable<'py>(
        &self,
        py: Python<'py>,
        starts: Bound<'py, PyAny>,
        connectivity: i64,
    ) -> PyResult<Bound<'py, PyArray2<bool>>> {
        let starts = points(&starts, "starts")?;
        let conn = self::connectivity(py, connectivity)?;
        let map = &self.inner;
        let mask = guarded(py, move || map.reachable_free(&starts, conn))?.or_raise(py)?;
        let s = map.spec();
        Array2::from_shape_vec((s.ny, s.nx), mask)
            .map(|a| a.into_pyarray(py))
            .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))
    }

    /// The ground truth and initial belief of an exploration from `starts`, two (ny, nx)
    /// uint8 state arrays: the truth frees the reachable free cells and walls everything
    /// else; the belief knows the map's unknown cells as obstacles and nothing more.
    #[pyo3(signature = (starts, connectivity=4))]
    fn world_states<'py>(
        &self,
        py: Python<'py>,
        starts: Bound<'py, PyAny>,
        connectivity: i64,
    ) -> PyResult<StatePair<'py>> {
        let starts = points(&starts, "starts")?;
        let conn = self::connectivity(py, connectivity)?;
        let map = &self.inner;
        let w = guarded(py, move || map.world_maps(&starts, conn))?.or_raise(py)?;
        let truth = match &w.truth {
            Truth::Map(t) => states_to_py(py, t),
            Truth::KnownBorder => states_to_py(py, &w.belief),
        };
        Ok((truth, states_to_py(py, &w.belief)))
    }

    /// The map with cells `factor` times larger: a coarse cell is an obstacle when any of its
    /// cells is, free when all are, unknown otherwise.
    fn downsample(&self, py: Python<'_>, factor: i64) -> PyResult<Self> {
        let f = usize::try_from(factor)
            .map_err(|_| param_error(py, "factor", format!("must be at least 1, got {factor}")))?;
        let map = &self.inner;
        let inner = guarded(py, move || map.downsample(f))?.or_raise(py)?;
        Ok(PyMap { inner })
    }

    /// The files of the map named `name`, as {file name: bytes}: a .yaml/.yml name gives the
    /// YAML file and its image (`image_format` "pgm", the default, or "png"); a .pgm or
    /// .png name the image alone. For writers that stage their files.
    #[pyo3(signature = (name, image_format=None))]
    fn encode<'py>(
        &self,
        py: Python<'py>,
        name: &str,
        image_format: Option<&str>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let format = self::image_format(py, image_format)?;
        let path = Path::new(name);
        let files: Vec<(String, Vec<u8>)> = if is_yaml(path) {
            let mut f = self
                .inner
                .ros_files(name, format.unwrap_or(ImageFormat::Pgm))
                .or_raise(py)?;
            f[0].0 = path
                .file_name()
                .and_then(|n| n.to_str())
                .unwrap_or(name)
                .to_string();
            f
        } else {
            let ext = ImageFormat::of_path(path).ok_or_else(|| {
                param_error(
                    py,
                    "name",
                    format!("{name}: a map is written as .yaml (with its image), .pgm or .png"),
                )
            })?;
            if format.is_some_and(|f| f != ext) {
                return Err(param_error(
                    py,
                    "image_format",
                    format!("does not match the extension of {name}"),
                ));
            }
            vec![(name.to_string(), self.inner.to_image(ext).or_raise(py)?)]
        };
        let d = PyDict::new(py);
        for (n, bytes) in files {
            d.set_item(n, PyBytes::new(py, &bytes))?;
        }
        Ok(d)
    }

    /// Writes the map to `path`: .yaml/.yml (with its image beside it, `image_format` "pgm"
    /// or "png"), .pgm or .png. Each file goes to a temporary file first and is renamed.
    #[pyo3(signature = (path, image_format=None))]
    fn to_file(&self, py: Python<'_>, path: PathBuf, image_format: Option<&str>) -> PyResult<()> {
        let format = self::image_format(py, image_format)?;
        let map = &self.inner;
        guarded(py, move || map.write_file(&path, format))?.or_raise(py)
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<PyMap>()
            .is_ok_and(|o| o.get().inner == self.inner)
    }

    fn __repr__(&self) -> String {
        let s = self.inner.spec();
        let c = self.inner.counts();
        format!(
            "Map(nx={}, ny={}, resolution={}, origin=({}, {}); free {}, obstacle {}, unknown {})",
            s.nx, s.ny, s.resolution, s.origin.x, s.origin.y, c.free, c.obstacle, c.unknown
        )
    }
}

/// The built-in maps: a list of (name, description).
#[pyfunction]
pub(crate) fn maps() -> Vec<(&'static str, &'static str)> {
    MAPS.to_vec()
}

/// The map generators: a list of (kind, description, [(parameter, default, help), ...]).
#[pyfunction]
pub(crate) fn map_generators<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
    let out = PyList::empty(py);
    for k in KINDS {
        let params: Vec<(&str, f64, &str)> = k
            .params
            .iter()
            .map(|p| (p.name, p.default, p.help))
            .collect();
        out.append((k.name, k.description, params))?;
    }
    Ok(out)
}
