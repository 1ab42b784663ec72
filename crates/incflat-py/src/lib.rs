//! Python bindings of the `incflat` facade: numpy arrays in, the seamless
//! parametrization out (`import incflat; UV, FUV, info =
//! incflat.parametrize(V, F)`). The module adds no algorithm and no
//! validation of its own beyond array shapes and dtypes: the mesh goes
//! through `mesh-io`'s checks and repairs like a file, and every number
//! comes from the stage libraries. The computation runs with the GIL
//! released. Errors map to Python exceptions by class: invalid input
//! `ValueError`, unreadable or unwritable files `OSError`, our own bugs and
//! numerical failures `RuntimeError`; the message is the stage's.
//! `incflat.pyi` (beside Cargo.toml) is the type stub.

use std::path::PathBuf;

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2, PyArrayDescrMethods, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use facade::{ErrorKind, Options, Parametrization};

fn to_py(e: facade::Error) -> PyErr {
    let m = e.to_string();
    match e.kind() {
        ErrorKind::InvalidInput => PyValueError::new_err(m),
        ErrorKind::Io => PyOSError::new_err(m),
        ErrorKind::Internal | ErrorKind::Numerical => PyRuntimeError::new_err(m),
    }
}

/// `obj` as an (n, 3) numpy array of a dtype kind in `kinds` (`b"f"` float,
/// `b"i"`/`b"u"` integer), converted to `dtype`; ValueError naming `name`
/// otherwise.
fn rows<'py, T: numpy::Element + Copy>(
    obj: &Bound<'py, PyAny>,
    name: &str,
    kinds: &[u8],
    dtype: &str,
    what: &str,
) -> PyResult<Vec<[T; 3]>> {
    let py = obj.py();
    let arr = py.import("numpy")?.call_method1("asarray", (obj,))?;
    let untyped = arr
        .cast::<PyUntypedArray>()
        .map_err(|_| PyValueError::new_err(format!("{name} must be a numpy array of {what}")))?;
    let kind = untyped.dtype().kind();
    if !kinds.contains(&kind) {
        return Err(PyValueError::new_err(format!(
            "{name} must be an (n, 3) array of {what}, got dtype {}",
            untyped.dtype()
        )));
    }
    if untyped.ndim() != 2 || untyped.shape()[1] != 3 {
        return Err(PyValueError::new_err(format!(
            "{name} must be an (n, 3) array of {what}, got shape ({})",
            untyped
                .shape()
                .iter()
                .map(ToString::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
    if kind == b'u' && untyped.len() > 0 {
        // uint64 above i64::MAX would wrap to a negative index.
        let max: u64 = arr.call_method0("max")?.extract().unwrap_or(u64::MAX);
        if max > i64::MAX as u64 {
            return Err(PyValueError::new_err(format!(
                "{name} holds the index {max}, beyond any vertex"
            )));
        }
    }
    let converted = arr.call_method1("astype", (dtype,))?;
    let typed = converted
        .cast::<PyArray2<T>>()
        .map_err(|e| PyRuntimeError::new_err(format!("{name}: {e}")))?;
    let ro = typed.readonly();
    let view = ro.as_array();
    Ok(view.rows().into_iter().map(|r| [r[0], r[1], r[2]]).collect())
}

/// The keyword options as [`Options`]: `weld`, `strict`,
/// `reject_zero_area`, `cones` (a cone file's path), `grid`, `quads`,
/// `grid_quads`, `grid_edge`, `verbose`, and one dict per stage
/// configuration (`flatten`, `round`, `arap`, `integer_grid`: the keys of its
/// TOML file).
fn options(kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Options> {
    let mut o = Options::default();
    let Some(kwargs) = kwargs else { return Ok(o) };
    let (mut grid, mut quads_n, mut edge) = (false, None::<f64>, None::<f64>);
    let mut grid_config = None;
    for (k, v) in kwargs.iter() {
        let key: String = k.extract()?;
        if v.is_none() {
            continue; // the stub's defaults: None means "not given"
        }
        let section = || -> PyResult<String> { v.py().import("json")?.call_method1("dumps", (&v,))?.extract() };
        match key.as_str() {
            "weld" => o.clean.weld = v.extract()?,
            "strict" => o.clean.strict = v.extract()?,
            "reject_zero_area" => o.clean.reject_zero_area = v.extract()?,
            "verbose" => o.verbose = v.extract()?,
            "quads" => o.quads = v.extract()?,
            "grid" => grid = v.extract()?,
            "grid_quads" => quads_n = Some(v.extract()?),
            "grid_edge" => edge = Some(v.extract()?),
            "cones" => {
                let path: PathBuf = v.extract()?;
                o.cones = Some(facade::ExternalCones::read(&path).map_err(to_py)?);
            }
            "flatten" => o.configure("cone-flatten", &section()?).map_err(to_py)?,
            "round" => o.configure("cone-round", &section()?).map_err(to_py)?,
            "arap" => o.configure("arap-global", &section()?).map_err(to_py)?,
            "integer_grid" => grid_config = Some(section()?),
            _ => {
                return Err(PyTypeError::new_err(format!(
                    "unexpected keyword argument `{key}`: use weld, strict, reject_zero_area, cones, grid, quads, \
                     grid_quads, grid_edge, verbose, flatten, round, arap or integer_grid"
                )))
            }
        }
    }
    if let Some(json) = grid_config {
        o.configure("integer-grid", &json).map_err(to_py)?;
    }
    if grid || quads_n.is_some() || edge.is_some() || o.grid.is_some() {
        let density =
            facade::Density::from_options(quads_n, edge).map_err(|e| to_py(facade::Error::from_stage("options", e)))?;
        let mut g = o.grid.unwrap_or_default();
        g.density = density;
        o.grid = Some(g);
    }
    Ok(o)
}

fn array2<'py, T: numpy::Element + Copy, const N: usize>(
    py: Python<'py>,
    rows: &[[T; N]],
) -> PyResult<Bound<'py, PyArray2<T>>> {
    let flat: Vec<T> = rows.iter().flatten().copied().collect();
    let a = Array2::from_shape_vec((rows.len(), N), flat).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    Ok(a.into_pyarray(py))
}

fn widen<const N: usize>(rows: &[[u32; N]]) -> Vec<[i64; N]> {
    rows.iter().map(|r| r.map(i64::from)).collect()
}

type Triple<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<i64>>, Bound<'py, PyDict>);

/// A serde value of the facade as the Python object `json.loads` makes of
/// it (dicts, lists, numbers): one schema for stats.json and `info`.
fn to_object<'py>(py: Python<'py>, value: &impl serde::Serialize) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    py.import("json")?.call_method1("loads", (text,))
}

/// `(UV, FUV, info)` of a parametrization.
fn result<'py>(py: Python<'py>, p: &Parametrization, files: &[PathBuf]) -> PyResult<Triple<'py>> {
    let info = PyDict::new(py);
    info.set_item("vertices", array2(py, &p.vertices)?)?;
    info.set_item("faces", array2(py, &widen(&p.faces))?)?;
    info.set_item("distortion", numpy::PyArray1::from_slice(py, &p.distortion))?;
    info.set_item("cones", to_object(py, &p.cones)?)?;
    info.set_item("seams", array2(py, &widen(&p.seams))?)?;
    let stats = to_object(py, &p.stats)?;
    stats.del_item("seconds")?; // info["seconds"], as a dict
    info.set_item("stats", stats)?;
    let timings = PyDict::new(py);
    for (stage, t) in &p.stats.seconds {
        timings.set_item(stage, t)?;
    }
    info.set_item("seconds", timings)?;
    info.set_item("repairs", to_object(py, &p.repairs)?)?;
    info.set_item("diagnostics", p.diagnostics.clone())?;
    if let Some(g) = &p.grid {
        let d = PyDict::new(py);
        d.set_item("uv", array2(py, &g.uvs)?)?;
        d.set_item("fuv", array2(py, &widen(&g.face_uvs))?)?;
        d.set_item("cones", to_object(py, &g.cones)?)?;
        d.set_item("scale", g.scale)?;
        d.set_item("requested_quads", g.requested_quads)?;
        d.set_item("achieved_quads", g.achieved_quads)?;
        d.set_item("mean_distortion", g.mean_distortion)?;
        d.set_item("flipped", g.flipped)?;
        info.set_item("grid", d)?;
    }
    if let Some(q) = &p.quads {
        let d = PyDict::new(py);
        d.set_item("vertices", array2(py, &q.positions)?)?;
        d.set_item("quads", array2(py, &widen(&q.quads))?)?;
        d.set_item("irregular", q.irregular.clone())?;
        d.set_item("edge_length", q.edge_length)?;
        info.set_item("quads", d)?;
    }
    if !files.is_empty() {
        let names: Vec<String> = files.iter().map(|f| f.display().to_string()).collect();
        info.set_item("files", names)?;
    }
    Ok((array2(py, &p.uvs)?, array2(py, &widen(&p.face_uvs))?, info))
}

/// Parametrizes the mesh `(V, F)`; see `incflat.pyi`.
#[pyfunction]
#[pyo3(signature = (v, f, **kwargs))]
fn parametrize<'py>(
    py: Python<'py>,
    v: &Bound<'py, PyAny>,
    f: &Bound<'py, PyAny>,
    kwargs: Option<&Bound<'py, PyDict>>,
) -> PyResult<Triple<'py>> {
    let positions: Vec<[f64; 3]> = rows(v, "V", b"fiu", "float64", "vertex positions (float)")?;
    let triangles: Vec<[i64; 3]> = rows(f, "F", b"iu", "int64", "triangle vertex indices (integer)")?;
    let o = options(kwargs)?;
    let p = py
        .detach(|| facade::parametrize(&positions, &triangles, &o))
        .map_err(to_py)?;
    result(py, &p, &[])
}

/// Parametrizes a mesh file and, with `out_dir`, writes its exports there;
/// see `incflat.pyi`.
#[pyfunction]
#[pyo3(signature = (path, out_dir = None, **kwargs))]
fn parametrize_file<'py>(
    py: Python<'py>,
    path: PathBuf,
    out_dir: Option<PathBuf>,
    kwargs: Option<&Bound<'py, PyDict>>,
) -> PyResult<Triple<'py>> {
    let o = options(kwargs)?;
    let (p, files) = py
        .detach(|| -> Result<_, facade::Error> {
            let p = facade::parametrize_file(&path, &o)?;
            let files = match &out_dir {
                Some(dir) => facade::stage::write_outputs(&p, dir)?,
                None => Vec::new(),
            };
            Ok((p, files))
        })
        .map_err(to_py)?;
    result(py, &p, &files)
}

/// Seamless global parametrization by incremental flattening (Myles and Zorin).
#[pymodule]
fn incflat(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(parametrize, m)?)?;
    m.add_function(wrap_pyfunction!(parametrize_file, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
