//! `Simulation`: a case's scene, stepped from Python, its fields as numpy arrays.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use numpy::{AllowTypeChange, PyArray1, PyArray2, PyArrayLike1, PyArrayLike2, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use sph_core::config::case_name;
use sph_core::simulation::FluidField;
use sph_core::{AnySimulation, Case};

use crate::analytic::ChannelFlow;
use crate::errors::{CaseError, case_error, panic_message, with_source};
use crate::output::{Recording, os_error};
use crate::overrides::toml_pairs;

/// The solver runs without the GIL for about this long between checks for signals (Ctrl-C).
const CHUNK: Duration = Duration::from_millis(100);

/// A simulation of a case: build it with Simulation.from_file or Simulation.from_toml, advance
/// it with step or run, read its particle fields (numpy arrays, copies of the state), the
/// background grid's averages and the profiles and errors against the reference solution.
///
/// The solver runs with the GIL released, in chunks of steps, and checks for signals between
/// them: Ctrl-C raises KeyboardInterrupt and leaves the simulation at the step it had reached,
/// ready to go on.
#[pyclass(name = "Simulation", module = "sph_py")]
pub struct Simulation {
    sim: AnySimulation,
    /// The case it was built from, for the files it writes.
    case: Case,
    recording: Option<Recording>,
}

#[pymethods]
impl Simulation {
    /// Reads the case file at `path` and builds its scene. `overrides` maps dotted keys to
    /// values, as the CLI's --set KEY=VALUE does, e.g. {"particles.spacing": 0.05,
    /// "reference.times": [2.5, 5.0], "walls.model": "mirror"}; values are Python bools, ints,
    /// floats, strings, lists, dicts (inline tables) or numpy values. The case's name defaults
    /// to the file's stem.
    ///
    /// Raises FileNotFoundError (or another OSError) if the file cannot be read, CaseError (a
    /// ValueError) if the case or an override is invalid, TypeError for an override that has
    /// no TOML form; the message is the CLI's, "<path>: <error>".
    #[staticmethod]
    #[pyo3(signature = (path, overrides = None))]
    fn from_file(py: Python<'_>, path: PathBuf, overrides: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let source = path.display().to_string();
        let overrides = toml_pairs(&source, overrides)?;
        let case = Case::from_file(&path, &overrides).map_err(|e| case_error(&source, e))?;
        build(py, &source, &case, &case_name(&path))
    }

    /// Builds the scene of the case in the TOML `text`; `overrides` as for from_file; `name` is
    /// the case's name unless the text has one. Raises CaseError (a ValueError) or TypeError as
    /// from_file does, the message "<name>: <error>".
    #[staticmethod]
    #[pyo3(signature = (text, overrides = None, name = "case"))]
    fn from_toml(py: Python<'_>, text: &str, overrides: Option<&Bound<'_, PyDict>>, name: &str) -> PyResult<Self> {
        let case = Case::from_toml(text, &toml_pairs(name, overrides)?).map_err(|e| case_error(name, e))?;
        build(py, name, &case, name)
    }

    /// Takes up to `n` steps (fewer if the run reaches time.t_end or goes unstable); returns the
    /// number taken.
    #[pyo3(signature = (n = 1))]
    fn step(&mut self, py: Python<'_>, n: i64) -> PyResult<u64> {
        let n = u64::try_from(n).map_err(|_| PyValueError::new_err(format!("n = {n}: must be 0 or more")))?;
        self.advance(py, f64::INFINITY, Some(n))
    }

    /// Runs until the time `until` (default: the case's time.t_end, which it never passes), or
    /// for at most `max_steps` steps, or until the run goes unstable (see diagnosis); returns the
    /// number of steps taken. A time before the current one takes no step.
    #[pyo3(signature = (until = None, max_steps = None))]
    fn run(&mut self, py: Python<'_>, until: Option<f64>, max_steps: Option<i64>) -> PyResult<u64> {
        let until = until.unwrap_or(f64::INFINITY);
        if until.is_nan() {
            return Err(PyValueError::new_err("until = nan: must be a time"));
        }
        let max_steps = max_steps
            .map(|m| u64::try_from(m).map_err(|_| PyValueError::new_err(format!("max_steps = {m}: must be 0 or more"))))
            .transpose()?;
        self.advance(py, until, max_steps)
    }

    /// Simulated time (s).
    #[getter]
    fn time(&self) -> f64 {
        self.sim.time()
    }

    /// Steps taken.
    #[getter]
    fn steps(&self) -> u64 {
        self.sim.steps()
    }

    /// The case's end time time.t_end (s).
    #[getter]
    fn t_end(&self) -> f64 {
        self.sim.t_end()
    }

    /// Whether the run has reached time.t_end or stopped on an instability.
    #[getter]
    fn finished(&self) -> bool {
        self.sim.finished()
    }

    /// Why the run stopped early (an instability), or None.
    #[getter]
    fn diagnosis(&self) -> Option<String> {
        self.sim.summary().diagnosis
    }

    /// 2 or 3.
    #[getter]
    fn dimension(&self) -> usize {
        self.sim.dimension()
    }

    /// Positions (m), N x dimension: fluid then wall particles, in the order they were made.
    /// Before the first step, assigning an array of the fluid's rows (n_fluid x dimension,
    /// inside the domain) moves the fluid particles.
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let f = self.sim.fields();
        rows(py, f.positions, f.dimension)
    }

    #[setter]
    fn set_positions(&mut self, values: PyArrayLike2<'_, f64, AllowTypeChange>) -> PyResult<()> {
        self.set_fluid(FluidField::Positions, values.shape(), values.as_array().iter().copied().collect())
    }

    /// Velocities (m/s), N x dimension, in the order of positions. Before the first step,
    /// assigning an array of the fluid's rows (n_fluid x dimension) sets the fluid's velocities.
    #[getter]
    fn velocities<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let f = self.sim.fields();
        rows(py, f.velocities, f.dimension)
    }

    #[setter]
    fn set_velocities(&mut self, values: PyArrayLike2<'_, f64, AllowTypeChange>) -> PyResult<()> {
        self.set_fluid(FluidField::Velocities, values.shape(), values.as_array().iter().copied().collect())
    }

    /// Densities (kg/m³), N, in the order of positions. Before the first step, assigning an
    /// array of the fluid's n_fluid densities (positive) sets them, and the pressure follows.
    #[getter]
    fn density<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.sim.fields().density)
    }

    #[setter]
    fn set_density(&mut self, values: PyArrayLike1<'_, f64, AllowTypeChange>) -> PyResult<()> {
        self.set_fluid(FluidField::Density, values.shape(), values.as_array().iter().copied().collect())
    }

    /// Pressures (Pa), N, in the order of positions.
    #[getter]
    fn pressure<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.sim.fields().pressure)
    }

    /// Masses (kg), N, in the order of positions.
    #[getter]
    fn mass<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.sim.fields().mass)
    }

    /// Particle kinds, N (uint8): 0 fluid, 1 wall.
    #[getter]
    fn kind<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u8>> {
        PyArray1::from_vec(py, self.sim.fields().kind)
    }

    /// The case's reference solution (a ChannelFlow), or None.
    #[getter]
    fn reference(&self) -> Option<ChannelFlow> {
        self.sim.reference().map(|r| ChannelFlow(r.flow))
    }

    /// What summary.json holds, as a dict: case, dimension, particles, steps, t_end, time,
    /// status ("ok" or "unstable", with a diagnosis), errors (one {"time", "field", "l2_rel",
    /// "linf_rel"} per reference time reached), the time step's figures and the run's speed.
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let json = serde_json::to_string(&self.sim.summary()).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        py.import("json")?.call_method1("loads", (json,))
    }

    /// The profiles recorded at the reference times reached so far: a list of dicts with the
    /// time (s) and arrays y (row centre, m), y_particles (the mean y of the row's particles, m),
    /// u_sph (the background grid's row average of the x-velocity, m/s), u_exact (the series at
    /// y_particles) and particles (fluid particles in the row).
    fn profiles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let list = PyList::empty(py);
        for p in self.sim.profiles() {
            let d = PyDict::new(py);
            d.set_item("time", p.time)?;
            d.set_item("y", column(py, &p.rows, |r| r.y))?;
            d.set_item("y_particles", column(py, &p.rows, |r| r.y_particles))?;
            d.set_item("u_sph", column(py, &p.rows, |r| r.u_sph))?;
            d.set_item("u_exact", column(py, &p.rows, |r| r.u_exact))?;
            d.set_item("particles", column(py, &p.rows, |r| r.particles))?;
            list.append(d)?;
        }
        Ok(list)
    }

    /// The probes' samples so far: a dict keyed by probe name, each a dict of arrays, t (the
    /// sample times, s) and one per column of the probe's CSV file (p, rho, u_x, … at a point;
    /// p_0, u_x_3, … along a line; level, front or height); NaN where a point is dry.
    fn probes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let all = PyDict::new(py);
        for s in self.sim.probes() {
            let d = PyDict::new(py);
            d.set_item("t", PyArray1::from_vec(py, s.times.clone()))?;
            for (k, c) in s.columns.iter().enumerate() {
                d.set_item(c, PyArray1::from_vec(py, s.column(k)))?;
            }
            all.set_item(&s.name, d)?;
        }
        Ok(all)
    }

    /// The background grid's cells (cases with [averaging]; None otherwise): a dict of arrays,
    /// centre (M x dimension, m), count (fluid particles, per sample for a time average), x (the
    /// particles' mean position, M x dimension, m), u (M x dimension, m/s), rho, p; the latest
    /// space averages, or with time_average the averages over the steps from averaging.t_start
    /// on (None before then), each over the particles the cell held in those steps. Cells are in
    /// order, axis 0 fastest.
    #[pyo3(signature = (time_average = false))]
    fn averages<'py>(&self, py: Python<'py>, time_average: bool) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(cells) = self.sim.averages(time_average) else {
            return Ok(None);
        };
        let dim = self.sim.dimension();
        let d = PyDict::new(py);
        d.set_item(
            "centre",
            rows(py, cells.iter().flat_map(|(x, _)| x.iter().copied()).collect(), dim)?,
        )?;
        d.set_item("count", column(py, &cells, |(_, c)| c.count))?;
        d.set_item("x", rows(py, cells.iter().flat_map(|(_, c)| c.x[..dim].to_vec()).collect(), dim)?)?;
        d.set_item("u", rows(py, cells.iter().flat_map(|(_, c)| c.u[..dim].to_vec()).collect(), dim)?)?;
        d.set_item("rho", column(py, &cells, |(_, c)| c.rho))?;
        d.set_item("p", column(py, &cells, |(_, c)| c.p))?;
        Ok(Some(d))
    }

    /// The background grid's profile along y (cases with [averaging]; None otherwise): a dict of
    /// arrays y (row centre, m), y_particles (the particles' mean y, m), u (mean x-velocity,
    /// m/s), rho, p and count (fluid particles, per sample for a time average), each row the mean
    /// over its non-empty cells; the latest space averages, or with time_average those averaged
    /// in time (None before averaging.t_start).
    #[pyo3(signature = (time_average = false))]
    fn averaged_profile<'py>(&self, py: Python<'py>, time_average: bool) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(points) = self.sim.averaged_profile(time_average) else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        d.set_item("y", column(py, &points, |r| r.coord))?;
        d.set_item("y_particles", column(py, &points, |r| r.mean))?;
        d.set_item("u", column(py, &points, |r| r.u))?;
        d.set_item("rho", column(py, &points, |r| r.rho))?;
        d.set_item("p", column(py, &points, |r| r.p))?;
        d.set_item("count", column(py, &points, |r| r.count))?;
        Ok(Some(d))
    }

    /// Starts the snapshot series `out_dir/snapshots.h5` (and `snapshots.xmf`) of a case with
    /// [output], the current state as its first snapshot: from then on step and run write a
    /// snapshot whenever one is due at output.snapshot_interval, and write(out_dir) ends the
    /// series as `sph run` does (the final state and the background grid's averages). Raises
    /// ValueError for a case without [output], OSError if the files cannot be written.
    fn record(&mut self, out_dir: PathBuf) -> PyResult<()> {
        self.recording = Some(Recording::start(&out_dir, &self.case, &self.sim)?);
        Ok(())
    }

    /// Writes into `out_dir` (created if missing) what `sph run` writes there: summary.json,
    /// case.toml, the profiles, particles.csv (the current state), dam_break.csv for a dam break,
    /// and for a case with [output] snapshots.h5 and snapshots.xmf: the series that record
    /// started in `out_dir`, ended with the current state, or else a series of the current state
    /// alone. Raises OSError if a file cannot be written.
    fn write(&mut self, out_dir: PathBuf) -> PyResult<()> {
        crate::output::write(&out_dir, &self.case, &self.sim, self.recording.take())
    }

    fn __repr__(&self) -> String {
        let s = self.sim.summary();
        format!(
            "<Simulation {:?}: {}D, {} fluid + {} wall particles, t = {} of {} s, {} steps, {}>",
            s.case, s.dimension, s.particles.fluid, s.particles.wall, s.time, s.t_end, s.steps, s.status
        )
    }
}

impl Simulation {
    /// Sets `field` of the fluid particles from an array of `shape` holding `values`
    /// (row-major): one row per fluid particle, as the first rows of the field's getter.
    fn set_fluid(&mut self, field: FluidField, shape: &[usize], values: Vec<f64>) -> PyResult<()> {
        let (fluid, dim) = (self.sim.summary().particles.fluid, self.sim.dimension());
        let want: Vec<usize> = match field {
            FluidField::Density => vec![fluid],
            _ => vec![fluid, dim],
        };
        if shape != want.as_slice() {
            return Err(PyValueError::new_err(format!(
                "{}: an array of shape {shape:?} where the fluid's {fluid} particles need {want:?} \
                 (the fluid's rows, which come first)",
                field.name()
            )));
        }
        self.sim.set_fluid(field, &values).map_err(|e| PyValueError::new_err(e.to_string()))
    }

    /// Runs to `until` or for `max_steps` steps, in chunks of about CHUNK without the GIL,
    /// checking for signals between them.
    fn advance(&mut self, py: Python<'_>, until: f64, max_steps: Option<u64>) -> PyResult<u64> {
        let mut taken = 0;
        loop {
            let left = max_steps.map(|m| m - taken);
            if left == Some(0) {
                return Ok(taken);
            }
            let (sim, recording) = (&mut self.sim, &mut self.recording);
            let mut failure = None;
            let chunk = py.detach(|| {
                let start = Instant::now();
                sph_core::pool::in_pool(|| {
                    sim.run(until, left, |view| {
                        if let Some(Err(e)) = recording.as_mut().map(|r| r.observe(view)) {
                            failure = Some(e);
                            return false;
                        }
                        start.elapsed() < CHUNK
                    })
                })
            });
            taken += chunk;
            if let Some(e) = failure {
                return Err(os_error(e));
            }
            if chunk == 0 {
                return Ok(taken);
            }
            py.check_signals()?;
        }
    }
}

/// Builds the scene of a checked case without the GIL. A case that passes the checks but cannot
/// be built (the core panics) is a CaseError too.
fn build(py: Python<'_>, source: &str, case: &Case, name: &str) -> PyResult<Simulation> {
    match py.detach(|| std::panic::catch_unwind(|| AnySimulation::new(case, name))) {
        Ok(built) => Ok(Simulation {
            sim: built.map_err(|e| case_error(source, e))?,
            case: case.clone(),
            recording: None,
        }),
        Err(panic) => Err(CaseError::new_err(with_source(
            source,
            format!("the scene cannot be built: {}", panic_message(&*panic)),
        ))),
    }
}

/// A flat row-major buffer as an array of `dim` columns.
fn rows(py: Python<'_>, flat: Vec<f64>, dim: usize) -> PyResult<Bound<'_, PyArray2<f64>>> {
    let n = flat.len() / dim.max(1);
    PyArray1::from_vec(py, flat).reshape([n, dim])
}

/// One field of each item as an array.
fn column<'py, T>(py: Python<'py>, items: &[T], field: impl Fn(&T) -> f64) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_iter(py, items.iter().map(field))
}
