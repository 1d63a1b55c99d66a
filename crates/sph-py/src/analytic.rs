//! The series solutions of start-up Couette and Poiseuille flow (`sph_core::analytic`) as
//! numpy-vectorised functions.

use numpy::ndarray::{ArrayD, ArrayViewD, IxDyn, Zip};
use numpy::{AllowTypeChange, IntoPyArray, PyArrayLikeDyn};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyFloat;
use sph_core::analytic;

/// The velocity u_x(y, t) of a start-up channel flow between plates at y = 0 and y = width, as a
/// series (Morris, Fox & Zhu 1997; the paper's eqs. 13 and 14, the sign of eq. 14 corrected),
/// summed until the terms left out are below 1e-15 of the velocity scale.
///
/// Build one with ChannelFlow.couette or ChannelFlow.poiseuille, or take a simulation's own
/// from Simulation.reference.
#[pyclass(name = "ChannelFlow", module = "sph_py", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct ChannelFlow(pub analytic::ChannelFlow);

#[pymethods]
impl ChannelFlow {
    /// Couette flow: the upper plate started at t = 0 with velocity u0 (m/s); kinematic
    /// viscosity nu (m²/s); plate separation width (m).
    #[staticmethod]
    #[pyo3(signature = (*, width, u0, nu))]
    fn couette(width: f64, u0: f64, nu: f64) -> PyResult<Self> {
        check_flow(width, nu)?;
        Ok(Self(analytic::ChannelFlow::Couette { width, u0, nu }))
    }

    /// Poiseuille flow: a body force per unit mass `force` (m/s²) along x from t = 0 between
    /// resting plates; kinematic viscosity nu (m²/s); plate separation width (m).
    #[staticmethod]
    #[pyo3(signature = (*, width, force, nu))]
    fn poiseuille(width: f64, force: f64, nu: f64) -> PyResult<Self> {
        check_flow(width, nu)?;
        Ok(Self(analytic::ChannelFlow::Poiseuille { width, force, nu }))
    }

    /// The flow: "couette" or "poiseuille".
    #[getter]
    fn kind(&self) -> &'static str {
        match self.0 {
            analytic::ChannelFlow::Couette { .. } => "couette",
            analytic::ChannelFlow::Poiseuille { .. } => "poiseuille",
        }
    }

    /// The plate separation L (m).
    #[getter]
    fn width(&self) -> f64 {
        match self.0 {
            analytic::ChannelFlow::Couette { width, .. } | analytic::ChannelFlow::Poiseuille { width, .. } => width,
        }
    }

    /// The velocity scale U₀ (m/s): the plate speed (Couette), the steady peak speed FL²/(8ν)
    /// (Poiseuille).
    #[getter]
    fn scale(&self) -> f64 {
        self.0.scale()
    }

    /// The viscous time L²/ν (s).
    #[getter]
    fn viscous_time(&self) -> f64 {
        self.0.viscous_time()
    }

    /// u_x(y, t) (m/s) for 0 ≤ y ≤ width and t ≥ 0 (at rest for t ≤ 0). y and t are numbers or
    /// arrays, broadcast together as numpy does; the result has their common shape (a float
    /// for two scalars).
    fn velocity<'py>(
        &self,
        py: Python<'py>,
        y: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
        t: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (y, t) = (y.as_array(), t.as_array());
        let shape = broadcast_shape(y.shape(), t.shape())?;
        let (y, t) = (broadcast(&y, &shape)?, broadcast(&t, &shape)?);
        let flow = self.0;
        let u: ArrayD<f64> = py.detach(|| Zip::from(&y).and(&t).map_collect(|&y, &t| flow.velocity(y, t)));
        scalar_or_array(py, u)
    }

    /// The steady profile u_x(y, ∞) (m/s); y a number or an array.
    fn steady<'py>(&self, py: Python<'py>, y: PyArrayLikeDyn<'py, f64, AllowTypeChange>) -> PyResult<Bound<'py, PyAny>> {
        scalar_or_array(py, y.as_array().mapv(|y| self.0.steady(y)))
    }

    fn __repr__(&self) -> String {
        match self.0 {
            analytic::ChannelFlow::Couette { width, u0, nu } => {
                format!("ChannelFlow.couette(width={width:?}, u0={u0:?}, nu={nu:?})")
            }
            analytic::ChannelFlow::Poiseuille { width, force, nu } => {
                format!("ChannelFlow.poiseuille(width={width:?}, force={force:?}, nu={nu:?})")
            }
        }
    }
}

/// The series need a positive width and viscosity (they divide by both).
fn check_flow(width: f64, nu: f64) -> PyResult<()> {
    for (name, v) in [("width", width), ("nu", nu)] {
        if !(v > 0.0 && v.is_finite()) {
            return Err(PyValueError::new_err(format!("{name} = {v}: must be positive")));
        }
    }
    Ok(())
}

/// The common shape of two arrays under numpy's broadcasting rules.
fn broadcast_shape(a: &[usize], b: &[usize]) -> PyResult<Vec<usize>> {
    let n = a.len().max(b.len());
    let axis = |s: &[usize], i: usize| if i + s.len() < n { 1 } else { s[i + s.len() - n] };
    (0..n)
        .map(|i| match (axis(a, i), axis(b, i)) {
            (x, y) if x == y || y == 1 => Ok(x),
            (1, y) => Ok(y),
            _ => Err(PyValueError::new_err(format!(
                "y and t cannot be broadcast together: shapes {a:?} and {b:?}"
            ))),
        })
        .collect()
}

fn broadcast<'a>(a: &'a ArrayViewD<'_, f64>, shape: &[usize]) -> PyResult<ArrayViewD<'a, f64>> {
    a.broadcast(IxDyn(shape))
        .ok_or_else(|| PyValueError::new_err(format!("cannot broadcast shape {:?} to {shape:?}", a.shape())))
}

/// A 0-dimensional result as a Python float, any other as a numpy array.
fn scalar_or_array(py: Python<'_>, u: ArrayD<f64>) -> PyResult<Bound<'_, PyAny>> {
    match (u.ndim(), u.first()) {
        (0, Some(&v)) => Ok(PyFloat::new(py, v).into_any()),
        _ => Ok(u.into_pyarray(py).into_any()),
    }
}

/// Couette flow's u_x(y, t) (m/s): the upper plate started at t = 0 with velocity u0. The same as
/// ChannelFlow.couette(width=width, u0=u0, nu=nu).velocity(y, t).
#[pyfunction]
#[pyo3(signature = (y, t, *, width, u0, nu))]
pub fn couette<'py>(
    py: Python<'py>,
    y: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
    t: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
    width: f64,
    u0: f64,
    nu: f64,
) -> PyResult<Bound<'py, PyAny>> {
    ChannelFlow::couette(width, u0, nu)?.velocity(py, y, t)
}

/// Poiseuille flow's u_x(y, t) (m/s): a body force per unit mass `force` from t = 0. The same as
/// ChannelFlow.poiseuille(width=width, force=force, nu=nu).velocity(y, t).
#[pyfunction]
#[pyo3(signature = (y, t, *, width, force, nu))]
pub fn poiseuille<'py>(
    py: Python<'py>,
    y: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
    t: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
    width: f64,
    force: f64,
    nu: f64,
) -> PyResult<Bound<'py, PyAny>> {
    ChannelFlow::poiseuille(width, force, nu)?.velocity(py, y, t)
}
