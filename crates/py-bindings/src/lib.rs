//! Thin PyO3 layer over dem-core: conversion of arguments and results, the GIL released while
//! stepping, Ctrl-C between chunks, and every core error (or panic) turned into a Python
//! exception with a one-line message. No physics here.

use std::panic::{catch_unwind, AssertUnwindSafe};

use dem_core::fluid::leakoff::{unit_conductance, OuterBoundary};
use dem_core::geometry::{clip, voronoi, Vec2};
use dem_core::model::Value;
use dem_core::pipeline::calibration;
use dem_core::{DemError, Params};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2};
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

create_exception!(_core, SimulationError, PyRuntimeError, "The simulation diverged or a solver failed.");
create_exception!(_core, ParameterError, PyValueError, "A parameter is out of its range; `.field` names it.");

/// Steps run at most between two looks at the clock.
const SIGNAL_CHECK_CHUNK: u64 = 200;
/// Wall time between two checks for Ctrl-C.
const SIGNAL_CHECK_INTERVAL: std::time::Duration = std::time::Duration::from_millis(200);

/// A `ParameterError` whose message starts with the field and whose `.field` names it.
fn param_error(field: &str, message: impl std::fmt::Display) -> PyErr {
    let err = ParameterError::new_err(format!("{field}: {message}"));
    Python::attach(|py| err.value(py).setattr("field", field).map(|_| err)).unwrap_or_else(|setattr_failed| setattr_failed)
}

fn to_py_err(e: DemError) -> PyErr {
    match e {
        DemError::InvalidParameter { field, message } => param_error(&field, message),
        DemError::Geometry(_) => PyValueError::new_err(e.to_string()),
        _ => SimulationError::new_err(e.to_string()),
    }
}

/// Runs core code, turning errors and panics into Python exceptions.
fn guarded<T>(f: impl FnOnce() -> dem_core::Result<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r.map_err(to_py_err),
        Err(panic) => {
            let msg = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "unknown".into());
            Err(SimulationError::new_err(format!("internal error in the core: {msg}")))
        }
    }
}

fn to_value(key: &str, v: &Bound<'_, PyAny>) -> PyResult<Value> {
    if v.is_none() {
        return Ok(Value::Null);
    }
    if let Ok(b) = v.cast::<pyo3::types::PyBool>() {
        return Ok(Value::Bool(b.is_true()));
    }
    if let Ok(i) = v.extract::<i64>() {
        return Ok(Value::Int(i));
    }
    if let Ok(x) = v.extract::<f64>() {
        return Ok(Value::Float(x));
    }
    if let Ok(s) = v.extract::<String>() {
        return Ok(Value::Str(s));
    }
    if let Ok(p) = v.extract::<(f64, f64)>() {
        return Ok(Value::Point([p.0, p.1]));
    }
    Err(param_error(key, format!("unsupported value type {}", v.get_type().name()?)))
}

/// Lattice settings that are not part of `Params`.
struct Lattice {
    nx: usize,
    ny: usize,
    cell: f64,
    seed: u64,
    jitter: f64,
}

fn parse_params(dict: &Bound<'_, PyDict>) -> PyResult<(Params, Lattice)> {
    let mut params = Params::default();
    let mut lattice = Lattice { nx: 25, ny: 25, cell: 4.8, seed: 1, jitter: 1.0 };
    for (k, v) in dict.iter() {
        let key: String = k.extract()?;
        let int = |name: &str| -> PyResult<i64> {
            v.extract::<i64>().map_err(|_| param_error(name, format!("must be an integer, got {v}")))
        };
        match key.as_str() {
            "nx" | "ny" => {
                let n = int(&key)?;
                if n < 1 {
                    return Err(param_error(&key, format!("must be >= 1, got {n}")));
                }
                if key == "nx" { lattice.nx = n as usize } else { lattice.ny = n as usize }
            }
            "seed" => {
                let s = int("seed")?;
                if s < 0 {
                    return Err(param_error("seed", format!("must be >= 0, got {s}")));
                }
                lattice.seed = s as u64;
                // The per-beam threshold factors follow the rock's seed unless given apart.
                if dict.get_item("threshold_seed")?.is_none_or(|t| t.is_none()) {
                    params.threshold_seed = s as u64;
                }
            }
            // None: the rock's seed, as if the key were left out (set by "seed" above).
            "threshold_seed" if v.is_none() => {}
            "cell" | "jitter" => {
                let x: f64 = v.extract().map_err(|_| param_error(&key, format!("must be a number, got {v}")))?;
                if key == "cell" { lattice.cell = x } else { lattice.jitter = x }
            }
            _ => params.set(&key, &to_value(&key, &v)?).map_err(to_py_err)?,
        }
    }
    params.validate().map_err(to_py_err)?;
    Ok((params, lattice))
}

fn polygon_from_array(a: &PyReadonlyArray2<'_, f64>, what: &str) -> PyResult<Vec<Vec2>> {
    let view = a.as_array();
    if view.ncols() != 2 {
        return Err(PyValueError::new_err(format!("{what}: must have shape (k, 2), got {:?}", view.shape())));
    }
    let pts: Vec<Vec2> = view.rows().into_iter().map(|r| Vec2::new(r[0], r[1])).collect();
    if pts.iter().any(|p| !p.is_finite()) {
        return Err(PyValueError::new_err(format!("{what}: coordinates must be finite")));
    }
    Ok(pts)
}

fn points_to_array<'py>(py: Python<'py>, pts: &[Vec2]) -> Bound<'py, PyArray2<f64>> {
    let flat: Vec<f64> = pts.iter().flat_map(|p| [p.x, p.y]).collect();
    PyArray1::from_vec(py, flat).reshape([pts.len(), 2]).expect("shape")
}

fn rows_to_array<'py, const W: usize>(py: Python<'py>, rows: &[[f64; W]]) -> Bound<'py, PyArray2<f64>> {
    let flat: Vec<f64> = rows.iter().flatten().copied().collect();
    PyArray1::from_vec(py, flat).reshape([rows.len(), W]).expect("shape")
}

mod simulation;

/// Voronoi tessellation of the jittered lattice: (sites (N, 2), list of CCW (k, 2) cells).
/// Every core parameter by its config name, as Python values.
pub(crate) fn params_dict<'py>(py: Python<'py>, params: &Params) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (name, v) in params.values() {
        match v {
            Value::Float(x) => d.set_item(name, x)?,
            Value::Int(x) => d.set_item(name, x)?,
            Value::Bool(x) => d.set_item(name, x)?,
            Value::Str(s) => d.set_item(name, s)?,
            Value::Point(p) => d.set_item(name, (p[0], p[1]))?,
            Value::Null => d.set_item(name, py.None())?,
        }
    }
    Ok(d)
}

/// The parameter schema (`model::spec`): one dict per parameter with `name`, `unit`, `kind`
/// ("real", "integer", "flag", "choice", "point"), `optional`, `default`, `description` and, by
/// kind, `min`/`min_inclusive`/`max`/`max_inclusive` or `choices`.
#[pyfunction]
fn param_spec(py: Python<'_>) -> PyResult<Bound<'_, PyList>> {
    use dem_core::model::{Domain, PARAM_SPEC};
    let defaults = params_dict(py, &Params::default())?;
    let out = PyList::empty(py);
    for s in PARAM_SPEC {
        let d = PyDict::new(py);
        d.set_item("name", s.name)?;
        d.set_item("unit", s.unit)?;
        d.set_item("optional", s.optional)?;
        d.set_item("description", s.description)?;
        d.set_item("default", defaults.get_item(s.name)?)?;
        match s.domain {
            Domain::Real { min, min_inclusive, max, max_inclusive } => {
                d.set_item("kind", "real")?;
                d.set_item("min", min)?;
                d.set_item("min_inclusive", min_inclusive)?;
                d.set_item("max", max)?;
                d.set_item("max_inclusive", max_inclusive)?;
            }
            Domain::Integer { min, max } => {
                d.set_item("kind", "integer")?;
                d.set_item("min", min)?;
                d.set_item("min_inclusive", true)?;
                d.set_item("max", max)?;
                d.set_item("max_inclusive", true)?;
            }
            Domain::Flag => d.set_item("kind", "flag")?,
            Domain::Choice(names) => {
                d.set_item("kind", "choice")?;
                d.set_item("choices", names.to_vec())?;
            }
            Domain::Point => d.set_item("kind", "point")?,
        }
        out.append(d)?;
    }
    Ok(out)
}

/// The core's defaults (`Params::default()`), by config name: the one source the Python
/// Config's defaults are checked against.
#[pyfunction]
fn default_params(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    params_dict(py, &Params::default())
}

#[pyfunction]
#[pyo3(signature = (nx, ny, cell, seed, jitter = 1.0))]
fn tessellate<'py>(py: Python<'py>, nx: i64, ny: i64, cell: f64, seed: u64, jitter: f64) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyList>)> {
    for (name, n) in [("nx", nx), ("ny", ny)] {
        if n < 1 {
            return Err(PyValueError::new_err(format!("{name}: must be >= 1, got {n}")));
        }
    }
    let t = guarded(|| voronoi::tessellate(nx as usize, ny as usize, cell, jitter, seed))?;
    let cells = PyList::empty(py);
    for c in 0..t.n_cells() {
        cells.append(points_to_array(py, &t.cell_polygon(c)))?;
    }
    Ok((points_to_array(py, &t.sites), cells))
}

/// Overlap of two convex CCW polygons (None when they do not overlap).
#[pyfunction]
#[pyo3(signature = (a, b, chord = "farthest_pair"))]
fn overlap<'py>(
    py: Python<'py>,
    a: PyReadonlyArray2<'py, f64>,
    b: PyReadonlyArray2<'py, f64>,
    chord: &str,
) -> PyResult<Option<Bound<'py, PyDict>>> {
    let rule = dem_core::model::ChordRule::parse(chord)
        .map_err(|_| PyValueError::new_err(format!("chord: must be farthest_pair or area_gradient; got {chord:?}")))?;
    let pa = polygon_from_array(&a, "a")?;
    let pb = polygon_from_array(&b, "b")?;
    for (name, p) in [("a", &pa), ("b", &pb)] {
        if p.len() < 3 || p.len() > clip::MAX_VERTICES || !dem_core::geometry::polygon::is_convex_ccw(p) {
            return Err(PyValueError::new_err(format!(
                "{name}: must be a convex counter-clockwise polygon with 3..={} vertices",
                clip::MAX_VERTICES
            )));
        }
    }
    let ca = dem_core::geometry::polygon::mass_properties(&pa).centroid;
    let cb = dem_core::geometry::polygon::mass_properties(&pb).centroid;
    let Some(ov) = guarded(|| Ok(clip::overlap_with(&pa, ca, &pb, cb, rule)))? else { return Ok(None) };
    let d = PyDict::new(py);
    d.set_item("area", ov.area)?;
    d.set_item("centroid", [ov.centroid.x, ov.centroid.y])?;
    d.set_item("contact_point", [ov.contact_point.x, ov.contact_point.y])?;
    d.set_item("normal", [ov.normal.x, ov.normal.y])?;
    match ov.chord {
        Some((p, q)) => d.set_item("chord", [[p.x, p.y], [q.x, q.y]])?,
        None => d.set_item("chord", py.None())?,
    }
    Ok(Some(d))
}

/// The unit leak-off problem for a closed fluid region.
#[pyfunction]
#[pyo3(signature = (fracture_xy, domain, spacing, outer_radius = None))]
fn leakoff_conductance<'py>(
    py: Python<'py>,
    fracture_xy: PyReadonlyArray2<'py, f64>,
    domain: (f64, f64, f64, f64),
    spacing: f64,
    outer_radius: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let loop_pts = polygon_from_array(&fracture_xy, "fracture_xy")?;
    let dom = [domain.0, domain.1, domain.2, domain.3];
    let outer = match outer_radius {
        Some(radius) => OuterBoundary::Circle { center: Vec2::new(0.5 * (dom[0] + dom[2]), 0.5 * (dom[1] + dom[3])), radius },
        None => OuterBoundary::Rectangle,
    };
    let sol = py.detach(|| guarded(|| unit_conductance(&loop_pts, dom, spacing, outer)))?;
    let g = sol.grid;
    let d = PyDict::new(py);
    d.set_item("conductance", sol.conductance)?;
    d.set_item("outer_flux", sol.outer_flux)?;
    d.set_item("field", PyArray1::from_vec(py, sol.field).reshape([g.ny, g.nx])?)?;
    let mask: Vec<bool> = sol.fluid;
    d.set_item("mask", PyArray1::from_vec(py, mask).reshape([g.ny, g.nx])?)?;
    let x1 = g.x0 + g.spacing * (g.nx - 1) as f64;
    let y1 = g.y0 + g.spacing * (g.ny - 1) as f64;
    d.set_item("extent", (g.x0, g.y0, x1, y1))?;
    Ok(d)
}

/// Restitution coefficient of a frontal two-grain collision with damping C at `speed`.
#[pyfunction]
fn restitution(damping: f64, speed: f64, params: &Bound<'_, PyDict>) -> PyResult<f64> {
    let (p, lattice) = parse_params(params)?;
    guarded(|| calibration::restitution(&p, lattice.cell, damping, speed))
}

/// The damping C that gives restitution `e` at `speed`.
#[pyfunction]
fn damping_for_restitution(e: f64, speed: f64, params: &Bound<'_, PyDict>) -> PyResult<f64> {
    let (p, lattice) = parse_params(params)?;
    guarded(|| calibration::damping_for_restitution(&p, lattice.cell, e, speed))
}

/// Critical time step estimate of the tessellated rock of `params`.
#[pyfunction]
fn critical_dt(params: &Bound<'_, PyDict>) -> PyResult<f64> {
    let (mut p, l) = parse_params(params)?;
    p.force_dt = true;
    let sim = guarded(|| dem_core::Simulation::from_lattice(p, l.nx, l.ny, l.cell, l.jitter, l.seed))?;
    Ok(sim.critical_dt)
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("SimulationError", m.py().get_type::<SimulationError>())?;
    m.add("ParameterError", m.py().get_type::<ParameterError>())?;
    m.add_class::<simulation::PySimulation>()?;
    m.add_function(wrap_pyfunction!(tessellate, m)?)?;
    m.add_function(wrap_pyfunction!(overlap, m)?)?;
    m.add_function(wrap_pyfunction!(leakoff_conductance, m)?)?;
    m.add_function(wrap_pyfunction!(restitution, m)?)?;
    m.add_function(wrap_pyfunction!(damping_for_restitution, m)?)?;
    m.add_function(wrap_pyfunction!(critical_dt, m)?)?;
    m.add_function(wrap_pyfunction!(default_params, m)?)?;
    m.add_function(wrap_pyfunction!(param_spec, m)?)?;
    Ok(())
}
