//! The `Simulation` class: a handle on `dem_core::Simulation`.

use dem_core::geometry::voronoi;
use dem_core::pipeline::Phase;
use dem_core::Simulation;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};

use super::{guarded, parse_params, points_to_array, polygon_from_array, rows_to_array, SimulationError, SIGNAL_CHECK_CHUNK, SIGNAL_CHECK_INTERVAL};
use std::time::Instant;

/// The core simulation (see `_core.pyi`).
#[pyclass(name = "Simulation", module = "hydrofrac._core")]
pub struct PySimulation {
    sim: Simulation,
    /// Set when a step failed part-way: the state is then not a valid step boundary.
    failed: Option<String>,
}

impl PySimulation {
    /// Refuses to act on a state that a failed step left part-way (stepping, checkpointing,
    /// cutting, assigning): only a restore gives a usable state again.
    fn check_usable(&self) -> PyResult<()> {
        match &self.failed {
            Some(why) => Err(SimulationError::new_err(format!(
                "a previous step failed ({why}); the state is not usable: restore a checkpoint"
            ))),
            None => Ok(()),
        }
    }

    fn check_index(&self, i: i64) -> PyResult<usize> {
        let n = self.sim.model.bodies.len() as i64;
        if (0..n).contains(&i) {
            Ok(i as usize)
        } else {
            Err(PyValueError::new_err(format!("polygon index: must be in 0..{n}, got {i}")))
        }
    }

    fn state_array<'py>(&self, py: Python<'py>, velocities: bool) -> Bound<'py, PyArray2<f64>> {
        let b = &self.sim.model.bodies;
        let rows: Vec<[f64; 3]> = (0..b.len())
            .map(|i| {
                if velocities {
                    [b.velocity[i].x, b.velocity[i].y, b.angular_velocity[i]]
                } else {
                    [b.position[i].x, b.position[i].y, b.angle[i]]
                }
            })
            .collect();
        rows_to_array(py, &rows)
    }

    fn assign_state(&mut self, value: PyReadonlyArray2<'_, f64>, velocities: bool) -> PyResult<()> {
        self.check_usable()?;
        let a = value.as_array();
        let n = self.sim.model.bodies.len();
        let what = if velocities { "velocities" } else { "positions" };
        if a.shape() != [n, 3] {
            return Err(PyValueError::new_err(format!("{what}: must have shape ({n}, 3), got {:?}", a.shape())));
        }
        if a.iter().any(|x| !x.is_finite()) {
            return Err(PyValueError::new_err(format!("{what}: values must be finite")));
        }
        let b = &mut self.sim.model.bodies;
        for i in 0..n {
            let (x, y, t) = (a[[i, 0]], a[[i, 1]], a[[i, 2]]);
            if velocities {
                b.velocity[i] = dem_core::geometry::Vec2::new(x, y);
                b.angular_velocity[i] = t;
            } else {
                b.position[i] = dem_core::geometry::Vec2::new(x, y);
                b.angle[i] = t;
            }
        }
        self.sim.invalidate_forces();
        Ok(())
    }
}

/// A (N, 3) float64 array, or a ValueError naming the field.
fn as_state_array<'py>(value: &Bound<'py, PyAny>, what: &str) -> PyResult<PyReadonlyArray2<'py, f64>> {
    value.extract().map_err(|_| PyValueError::new_err(format!("{what}: must be a float64 array of shape (N, 3)")))
}

#[pymethods]
impl PySimulation {
    #[new]
    #[pyo3(signature = (params, polygons = None))]
    fn new(py: Python<'_>, params: &Bound<'_, PyDict>, polygons: Option<&Bound<'_, PyList>>) -> PyResult<Self> {
        let (p, l) = parse_params(params)?;
        let tess = match polygons {
            Some(list) => {
                let mut polys = Vec::with_capacity(list.len());
                for (k, item) in list.iter().enumerate() {
                    let a: PyReadonlyArray2<'_, f64> = item
                        .extract()
                        .map_err(|_| PyValueError::new_err(format!("polygons[{k}]: must be a (k, 2) float array")))?;
                    polys.push(polygon_from_array(&a, &format!("polygons[{k}]"))?);
                }
                let size = polys.iter().flatten().map(|v| v.x.abs().max(v.y.abs())).fold(1.0, f64::max);
                Some(guarded(|| voronoi::from_polygons(&polys, 1e-9 * size))?)
            }
            None => None,
        };
        let sim = py.detach(|| {
            guarded(|| match tess {
                Some(t) => Simulation::new(p, t),
                None => Simulation::from_lattice(p, l.nx, l.ny, l.cell, l.jitter, l.seed),
            })
        })?;
        Ok(PySimulation { sim, failed: None })
    }

    /// Advance up to n steps with the GIL released; Ctrl-C is honoured between chunks.
    /// With `until` (s): return early when the fluid time reaches it or settling ends.
    #[pyo3(signature = (n, until = None))]
    fn step(&mut self, py: Python<'_>, n: i64, until: Option<f64>) -> PyResult<u64> {
        if n < 0 {
            return Err(PyValueError::new_err(format!("n: must be >= 0, got {n}")));
        }
        if until.is_some_and(|t| t.is_nan()) {
            return Err(PyValueError::new_err("until: must be a number or None, got nan"));
        }
        self.check_usable()?;
        let mut done = 0u64;
        let total = n as u64;
        while done < total {
            let sim = &mut self.sim;
            let budget_end = Instant::now() + SIGNAL_CHECK_INTERVAL;
            let result = py.detach(|| {
                guarded(|| {
                    // Small slices until the wall-time budget is spent, so that Ctrl-C lands fast
                    // at any system size. `early`: the core returned before the slice was done.
                    let (mut did, mut early) = (0u64, false);
                    while done + did < total && !early {
                        let slice = SIGNAL_CHECK_CHUNK.min(total - done - did);
                        let d = match until {
                            Some(t) => sim.advance(slice, t)?,
                            None => sim.step(slice)?,
                        };
                        did += d;
                        early = d < slice;
                        if Instant::now() >= budget_end {
                            break;
                        }
                    }
                    Ok((did, early))
                })
            });
            let (did, early) = match result {
                Ok(out) => out,
                Err(e) => {
                    self.failed = Some(e.to_string());
                    return Err(e);
                }
            };
            done += did;
            if early || self.sim.state.phase == Phase::Stopped {
                break;
            }
            py.check_signals()?;
        }
        Ok(done)
    }

    #[getter]
    fn time(&self) -> f64 {
        self.sim.state.time
    }
    #[getter]
    fn settle_time(&self) -> f64 {
        self.sim.state.settle_time
    }
    #[getter]
    fn step_count(&self) -> u64 {
        self.sim.state.step
    }
    #[getter]
    fn phase(&self) -> &'static str {
        match self.sim.state.phase {
            Phase::Settling => "settling",
            Phase::Running => "running",
            Phase::Stopped => "stopped",
        }
    }
    #[getter]
    fn stop_reason(&self) -> Option<&'static str> {
        self.sim.state.stop_reason.map(|r| r.name())
    }
    #[getter]
    fn dt(&self) -> f64 {
        self.sim.params().dt
    }
    #[getter]
    fn critical_dt(&self) -> f64 {
        self.sim.critical_dt
    }
    #[getter]
    fn n_polygons(&self) -> usize {
        self.sim.model.bodies.len()
    }
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.state_array(py, false)
    }
    #[setter]
    fn set_positions(&mut self, value: &Bound<'_, PyAny>) -> PyResult<()> {
        self.assign_state(as_state_array(value, "positions")?, false)
    }
    #[getter]
    fn velocities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.state_array(py, true)
    }
    #[setter]
    fn set_velocities(&mut self, value: &Bound<'_, PyAny>) -> PyResult<()> {
        self.assign_state(as_state_array(value, "velocities")?, true)
    }
    #[getter]
    fn active<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        PyArray1::from_slice(py, &self.sim.model.bodies.active)
    }
    #[getter]
    fn masses<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.sim.model.bodies.mass)
    }
    #[getter]
    fn inertias<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.sim.model.bodies.inertia)
    }
    #[getter]
    fn domain(&self) -> (f64, f64, f64, f64) {
        let d = self.sim.model.tessellation.domain;
        (d[0], d[1], d[2], d[3])
    }

    /// Current vertices of every active polygon.
    fn polygons<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let b = &self.sim.model.bodies;
        let out = PyList::empty(py);
        for i in (0..b.len()).filter(|&i| b.active[i]) {
            out.append(points_to_array(py, b.vertices(i)))?;
        }
        Ok(out)
    }

    fn polygon<'py>(&self, py: Python<'py>, i: i64) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let i = self.check_index(i)?;
        Ok(points_to_array(py, self.sim.model.bodies.vertices(i)))
    }

    /// Arrays per beam.
    fn beams<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let (b, bodies) = (&self.sim.model.beams, &self.sim.model.bodies);
        let d = PyDict::new(py);
        let idx = |v: &[usize]| v.iter().map(|&x| x as i64).collect::<Vec<_>>();
        d.set_item("i", PyArray1::from_vec(py, idx(&b.body_i)))?;
        d.set_item("j", PyArray1::from_vec(py, idx(&b.body_j)))?;
        d.set_item("intact", PyArray1::from_slice(py, &b.intact))?;
        d.set_item("removed", PyArray1::from_slice(py, &b.removed))?;
        d.set_item("rest_length", PyArray1::from_slice(py, &b.rest_length))?;
        d.set_item("side_length", PyArray1::from_slice(py, &b.side_length))?;
        d.set_item("strain_tensile", PyArray1::from_slice(py, &b.strain_tensile))?;
        d.set_item("strain_shear", PyArray1::from_slice(py, &b.strain_shear))?;
        d.set_item("end_rotation", PyArray1::from_slice(py, &b.end_rotation))?;
        d.set_item("energy", PyArray1::from_slice(py, &b.energy))?;
        d.set_item("threshold_factor", PyArray1::from_slice(py, &b.threshold_factor))?;
        d.set_item("fatigue_damage", PyArray1::from_slice(py, &b.fatigue_damage))?;
        let mut segs = Vec::with_capacity(b.len());
        for k in 0..b.len() {
            let i = b.body_i[k];
            let s = b.side_i[k];
            let p = bodies.vertex(i, s);
            let q = bodies.vertex(i, (s + 1) % bodies.n_vertices(i));
            segs.push([p.x, p.y, q.x, q.y]);
        }
        d.set_item("side", rows_to_array(py, &segs))?;
        Ok(d)
    }

    /// Beam breaks so far.
    fn events<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let (ev, beams) = (&self.sim.state.events, &self.sim.model.beams);
        let d = PyDict::new(py);
        d.set_item("time", PyArray1::from_vec(py, ev.iter().map(|e| e.time).collect()))?;
        d.set_item("step", PyArray1::from_vec(py, ev.iter().map(|e| e.step as i64).collect()))?;
        d.set_item("beam", PyArray1::from_vec(py, ev.iter().map(|e| e.beam as i64).collect()))?;
        d.set_item("i", PyArray1::from_vec(py, ev.iter().map(|e| beams.body_i[e.beam] as i64).collect()))?;
        d.set_item("j", PyArray1::from_vec(py, ev.iter().map(|e| beams.body_j[e.beam] as i64).collect()))?;
        d.set_item("mode", ev.iter().map(|e| e.mode.name()).collect::<Vec<_>>())?;
        d.set_item("x", PyArray1::from_vec(py, ev.iter().map(|e| e.position.x).collect()))?;
        d.set_item("y", PyArray1::from_vec(py, ev.iter().map(|e| e.position.y).collect()))?;
        d.set_item("energy", PyArray1::from_vec(py, ev.iter().map(|e| e.energy).collect()))?;
        Ok(d)
    }

    #[getter]
    fn n_broken(&self) -> usize {
        self.sim.model.beams.n_broken()
    }
    #[getter]
    fn n_beams(&self) -> usize {
        self.sim.model.beams.len()
    }
    #[getter]
    fn kinetic_energy(&self) -> f64 {
        self.sim.kinetic_energy()
    }
    #[getter]
    fn elastic_energy(&mut self) -> PyResult<f64> {
        let sim = &mut self.sim;
        guarded(|| sim.elastic_energy())
    }
    #[getter]
    fn beam_energy(&mut self) -> PyResult<f64> {
        let sim = &mut self.sim;
        guarded(|| sim.elastic_energy())?;
        Ok(self.sim.state.beam_energy)
    }
    #[getter]
    fn dissipated_energy(&self) -> f64 {
        self.sim.state.dissipated_energy
    }
    #[getter]
    fn pressure(&self) -> f64 {
        self.sim.state.pressure
    }
    #[getter]
    fn fracture_area(&self) -> f64 {
        self.sim.region.area
    }
    #[getter]
    fn initial_fracture_area(&self) -> f64 {
        self.sim.region.initial_area
    }
    #[getter]
    fn fracture_perimeter(&self) -> f64 {
        self.sim.region.perimeter
    }
    #[getter]
    fn fracture_volume(&self) -> f64 {
        self.sim.state.fracture_volume
    }
    #[getter]
    fn lost_volume(&self) -> f64 {
        self.sim.state.lost_volume
    }
    #[getter]
    fn q_lost(&self) -> f64 {
        self.sim.state.q_lost
    }
    #[getter]
    fn leakoff_conductance(&self) -> f64 {
        self.sim.state.conductance
    }
    #[getter]
    fn leakoff_factorizations(&self) -> usize {
        self.sim.leakoff_factorizations()
    }
    #[getter]
    fn injected_volume(&self) -> f64 {
        self.sim.injected_volume()
    }
    #[getter]
    fn breakdown(&self) -> Option<(f64, f64)> {
        self.sim.state.breakdown.map(|e| (e.time, e.pressure))
    }
    #[getter]
    fn pump_start_time(&self) -> Option<f64> {
        self.sim.state.pump_start
    }
    #[getter]
    fn breakthrough(&self) -> bool {
        self.sim.region.breakthrough
    }
    #[getter]
    fn hole(&self) -> Option<usize> {
        self.sim.region.hole
    }
    #[getter]
    fn n_wet_sides(&self) -> usize {
        self.sim.region.boundary_half_edges(&self.sim.model.topology, &self.sim.model.bodies).count()
    }
    /// Fluid-boundary walks that did not close (0 unless the topology is broken).
    #[getter]
    fn open_fluid_loops(&self) -> usize {
        self.sim.region.open_loops
    }

    /// (M, 2) closed walk of the main fluid loop.
    fn fracture_boundary<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let loops = self.sim.fracture_loops();
        let main = loops
            .iter()
            .max_by(|a, b| a.len().cmp(&b.len()))
            .cloned()
            .unwrap_or_default();
        points_to_array(py, &main)
    }

    fn fracture_loops<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let out = PyList::empty(py);
        for l in self.sim.fracture_loops() {
            out.append(points_to_array(py, &l))?;
        }
        Ok(out)
    }

    /// (W, 4) segments of the wet sides of present polygons.
    fn wet_sides<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let (t, b) = (&self.sim.model.topology, &self.sim.model.bodies);
        let rows: Vec<[f64; 4]> = self
            .sim
            .region
            .boundary_half_edges(t, b)
            .map(|h| {
                let p = b.world_vertices[h];
                let q = b.world_vertices[t.next(b, h)];
                [p.x, p.y, q.x, q.y]
            })
            .collect();
        rows_to_array(py, &rows)
    }

    /// Pore pressure (ny, nx) in Pa and the grid extent; None without leak-off.
    fn pore_pressure<'py>(&self, py: Python<'py>) -> PyResult<Option<(Bound<'py, PyArray2<f64>>, (f64, f64, f64, f64))>> {
        let Some((field, g)) = self.sim.pore_pressure() else { return Ok(None) };
        let arr = PyArray1::from_vec(py, field).reshape([g.ny, g.nx])?;
        let extent = (g.x0, g.y0, g.x0 + g.spacing * (g.nx - 1) as f64, g.y0 + g.spacing * (g.ny - 1) as f64);
        Ok(Some((arr, extent)))
    }

    /// (4, 3): inner-face coordinate, inward displacement and net force of the left, right,
    /// bottom and top border elements (NaN for absent ones).
    fn border_state<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let br = &self.sim.model.borders;
        let rows: Vec<[f64; 3]> = (0..4)
            .map(|s| {
                if br.active[s] {
                    [br.face_coordinate(s), br.displacement[s], br.force[s]]
                } else {
                    [f64::NAN; 3]
                }
            })
            .collect();
        rows_to_array(py, &rows)
    }

    fn border_polygons<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let br = &self.sim.model.borders;
        let out = PyList::empty(py);
        for s in (0..4).filter(|&s| br.active[s]) {
            out.append(points_to_array(py, &br.polygon(s)))?;
        }
        Ok(out)
    }

    /// Fluid-time step of the last step in units of dt (1 in dynamic loading).
    #[getter]
    fn fluid_speedup(&self) -> u64 {
        self.sim.state.clock.speedup
    }

    /// What the quasi-static clock judges "at rest" on (docs/MODEL.md §11), at the last step:
    /// imbalance (polygons' and borders'), criticality, the strain lag the clock compares with
    /// `quasi_static_force_tolerance`, and where the largest imbalance sits.
    fn rest_measures<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let m = self.sim.rest_measures();
        let d = PyDict::new(py);
        d.set_item("imbalance", m.imbalance)?;
        d.set_item("polygon_imbalance", m.polygon_imbalance)?;
        d.set_item("worst_polygon", m.worst_polygon)?;
        d.set_item("border_imbalance", m.border_imbalance)?;
        d.set_item("worst_border", m.worst_border.map(|s| ["left", "right", "bottom", "top"][s]))?;
        d.set_item("criticality", m.criticality)?;
        d.set_item("strain_lag", m.strain_lag)?;
        d.set_item("lagging_polygon", m.lagging_polygon)?;
        Ok(d)
    }

    /// Seconds spent in each named stage.
    fn stage_times<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (name, s) in self.sim.stage_times() {
            d.set_item(name, s)?;
        }
        Ok(d)
    }

    /// Energy of each force stage's last evaluation (J), by name.
    fn stage_energies<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let sim = &mut self.sim;
        guarded(|| sim.elastic_energy())?;
        let d = PyDict::new(py);
        for (name, e) in self.sim.stage_energies() {
            d.set_item(name, e)?;
        }
        Ok(d)
    }

    /// Clamp polygon i (it no longer moves).
    fn set_fixed(&mut self, i: i64, fixed: bool) -> PyResult<()> {
        self.check_usable()?;
        let i = self.check_index(i)?;
        let b = &mut self.sim.model.bodies;
        b.fixed[i] = fixed;
        b.velocity[i] = dem_core::geometry::Vec2::ZERO;
        b.angular_velocity[i] = 0.0;
        Ok(())
    }

    /// A constant external force (N) and torque (N m) on polygon i.
    fn set_external_load(&mut self, i: i64, fx: f64, fy: f64, torque: f64) -> PyResult<()> {
        self.check_usable()?;
        let i = self.check_index(i)?;
        if !(fx.is_finite() && fy.is_finite() && torque.is_finite()) {
            return Err(PyValueError::new_err("load: must be finite"));
        }
        let b = &mut self.sim.model.bodies;
        b.external_force[i] = dem_core::geometry::Vec2::new(fx, fy);
        b.external_torque[i] = torque;
        self.sim.state.forces_stale = true;
        Ok(())
    }

    /// Pre-cut a crack along the segment (x0, y0)-(x1, y1): every intact beam whose side
    /// crosses it is removed (not logged as a break); the fluid enters where it touches.
    fn cut(&mut self, x0: f64, y0: f64, x1: f64, y1: f64) -> PyResult<usize> {
        self.check_usable()?;
        if ![x0, y0, x1, y1].iter().all(|v| v.is_finite()) {
            return Err(PyValueError::new_err("cut: segment coordinates must be finite"));
        }
        let v = dem_core::geometry::Vec2::new;
        Ok(self.sim.cut(v(x0, y0), v(x1, y1)))
    }

    fn checkpoint_bytes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        self.check_usable()?;
        Ok(PyBytes::new(py, &self.sim.checkpoint()))
    }

    #[staticmethod]
    fn from_checkpoint_bytes(py: Python<'_>, data: &[u8]) -> PyResult<Self> {
        let sim = py.detach(|| guarded(|| Simulation::restore(data)))?;
        Ok(PySimulation { sim, failed: None })
    }

    /// Changes the stop rules of a run (t_end, the equilibrium rule, target_volume,
    /// stop_at_breakthrough), e.g. to extend a finished run; any other key is refused. A run
    /// stopped by a rule that changed is running again (the rules are applied at the next step).
    fn update_stop_rules(&mut self, changes: &Bound<'_, PyDict>) -> PyResult<()> {
        use dem_core::pipeline::StopReason;
        const ALLOWED: [&str; 6] =
            ["t_end", "stop_at_equilibrium", "equilibrium_window", "equilibrium_tolerance", "target_volume", "stop_at_breakthrough"];
        self.check_usable()?;
        let mut params = self.sim.params().clone();
        let mut keys = Vec::new();
        for (k, v) in changes.iter() {
            let key: String = k.extract()?;
            if !ALLOWED.contains(&key.as_str()) {
                return Err(PyValueError::new_err(format!(
                    "{key}: cannot change in a running simulation (allowed: {})",
                    ALLOWED.join(", ")
                )));
            }
            params.set(&key, &super::to_value(&key, &v)?).map_err(super::to_py_err)?;
            keys.push(key);
        }
        params.validate().map_err(super::to_py_err)?;
        self.sim.model.params = params;
        let st = &mut self.sim.state;
        let reopened = match st.stop_reason {
            Some(StopReason::EndTime) => keys.iter().any(|k| k == "t_end"),
            Some(StopReason::Equilibrium) => keys.iter().any(|k| k.starts_with("equilibrium") || k == "stop_at_equilibrium"),
            Some(StopReason::TargetVolume) => keys.iter().any(|k| k == "target_volume"),
            Some(StopReason::Breakthrough) => keys.iter().any(|k| k == "stop_at_breakthrough"),
            None => false,
        };
        if reopened {
            st.phase = Phase::Running;
            st.stop_reason = None;
            st.equilibrium_samples.clear();
        }
        Ok(())
    }

    /// The parameters as a dict (core names).
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        crate::params_dict(py, self.sim.params())
    }
}
