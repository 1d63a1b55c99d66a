//! `sph_py`: the sph solver from Python. A thin layer over `sph-core`: `Simulation` runs a
//! TOML case and gives its fields as numpy arrays; `ChannelFlow`, `couette` and `poiseuille`
//! are the analytic series, vectorised over numpy arrays; `convergence` runs a convergence study;
//! `CaseError` is the error of a bad case.

mod analytic;
mod convergence;
mod errors;
mod output;
mod overrides;
mod simulation;

use pyo3::prelude::*;

/// The sph solver (weakly-compressible SPH) from Python.
///
/// Simulation runs a TOML case (from a file or text, with overrides as the CLI's --set) and
/// gives its particle fields as numpy arrays, the background grid's averages, the profiles and
/// the errors against the analytic series. ChannelFlow, couette and poiseuille are those series
/// (start-up Couette and Poiseuille flow) as vectorised functions. convergence runs a case at
/// several spacings, as `sph convergence` does. CaseError (a ValueError) is raised for a case
/// that does not parse or check.
#[pymodule]
fn sph_py(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<simulation::Simulation>()?;
    m.add_class::<analytic::ChannelFlow>()?;
    m.add_function(wrap_pyfunction!(analytic::couette, m)?)?;
    m.add_function(wrap_pyfunction!(analytic::poiseuille, m)?)?;
    m.add_function(wrap_pyfunction!(convergence::convergence, m)?)?;
    m.add("CaseError", m.py().get_type::<errors::CaseError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
