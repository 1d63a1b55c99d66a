//! `convergence`: the study of `sph convergence` (`sph_core::convergence`) from Python.

use std::panic::AssertUnwindSafe;
use std::path::{Path, PathBuf};

use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use sph_core::convergence::{Group, Study, StudyError, StudyResult, compare_groups, run_study};

use crate::errors::{CaseError, case_error, io_error, panic_message, with_source};
use crate::overrides::{toml_pairs, toml_text};

/// Runs the case file `case` at each of `spacings` (default: the case's spacing Δx₀ and two
/// coarser ones, as `sph convergence` picks them) and, if given, each fixed time step of `dts`;
/// returns a dict shaped like convergence.json: "case", "runs" (one dict per run, keyed as the
/// CSV's columns: group, spacing, dt (None for the case's rule), particles, steps, wall_seconds,
/// status and one l2_rel_t<time> or rms_<name> per error) and "orders" (group, column, over
/// ("spacing" or "dt"), at, order, runs). The order p is the least-squares slope of ln e against
/// ln Δx (or ln dt).
///
/// `overrides` apply to every run, as for Simulation.from_file. `compare` repeats the ladder per
/// value of one key: {"time.integrator": ["predictor_corrector", "rk4"]}, or the CLI's
/// "KEY=V1,V2,..." text; each value is a group named KEY=VALUE. With `out`, writes
/// convergence.csv and convergence.json there (as the CLI, without the plot). Unless `quiet`,
/// prints the CLI's progress lines to sys.stderr. The runs go without the GIL; Ctrl-C raises
/// KeyboardInterrupt after the run in progress.
///
/// Raises as Simulation.from_file does: CaseError for a case, an override or a spacing that does
/// not fit (the message names the file), OSError if the case cannot be read or the files cannot
/// be written, TypeError for an override with no TOML form.
#[pyfunction]
#[pyo3(signature = (case, spacings = None, dts = None, overrides = None, compare = None, out = None, quiet = true))]
#[allow(clippy::too_many_arguments)]
pub fn convergence<'py>(
    py: Python<'py>,
    case: PathBuf,
    spacings: Option<Vec<f64>>,
    dts: Option<Vec<f64>>,
    overrides: Option<&Bound<'py, PyDict>>,
    compare: Option<&Bound<'py, PyAny>>,
    out: Option<PathBuf>,
    quiet: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let source = case.display().to_string();
    let study = Study {
        spacings: spacings.unwrap_or_default(),
        dts: dts.unwrap_or_default(),
        overrides: toml_pairs(&source, overrides)?,
        groups: compare.map(|c| groups(&source, c)).transpose()?.unwrap_or_default(),
        case,
    };
    if let Some(out) = &out {
        std::fs::create_dir_all(out).map_err(|e| io_error(e.kind(), format!("{}: cannot create the output folder: {e}", out.display())))?;
    }
    let progress = |line: String| {
        if !quiet {
            Python::attach(|py| -> PyResult<()> {
                let stderr = py.import("sys")?.getattr("stderr")?;
                stderr.call_method1("write", (line + "\n",))?;
                stderr.call_method0("flush").map(drop)
            })
            .unwrap_or(());
        }
    };
    // Ctrl-C stops the study after the run in progress
    let mut interrupted = None;
    let on_row = |row: &sph_core::convergence::Row| {
        progress(row.to_string());
        interrupted = Python::attach(|py| py.check_signals()).err();
        interrupted.is_none()
    };
    let ran = py.detach(|| std::panic::catch_unwind(AssertUnwindSafe(|| run_study(&study, on_row))));
    let result = match ran {
        Ok(Ok(result)) => result,
        Ok(Err(StudyError::Case(e))) => return Err(case_error(&source, e)),
        Ok(Err(e @ StudyError::NoLadder)) => {
            return Err(CaseError::new_err(with_source(&source, format!("{e}; give spacings"))));
        }
        Ok(Err(StudyError::Stopped)) => return Err(interrupted.unwrap_or_else(|| PyRuntimeError::new_err("stopped"))),
        Err(panic) => {
            let reason = panic_message(&*panic);
            return Err(CaseError::new_err(with_source(&source, format!("the study stopped: {reason}"))));
        }
    };
    for o in &result.orders {
        progress(o.to_string());
    }
    if let Some(out) = &out {
        write(&result, out)?;
        progress(format!("wrote {}", out.display()));
    }
    py.import("json")?.call_method1("loads", (result.json().to_string(),))
}

/// The groups of `compare`: a dict of one key to a list of values, or "KEY=V1,V2,...".
fn groups(source: &str, compare: &Bound<'_, PyAny>) -> PyResult<Vec<Group>> {
    let expected = "compare: expected {KEY: [V1, V2, ...]} or \"KEY=V1,V2,...\"";
    if let Ok(spec) = compare.cast::<PyString>() {
        let spec = spec.to_string();
        return compare_groups(&spec).ok_or_else(|| PyValueError::new_err(format!("{expected}, not {spec:?}")));
    }
    let Ok(dict) = compare.cast::<PyDict>() else {
        return Err(PyTypeError::new_err(expected));
    };
    let (Some((key, values)), 1) = (dict.iter().next(), dict.len()) else {
        return Err(PyValueError::new_err(format!("{expected}: one key")));
    };
    let key: String = key.extract().map_err(|_| PyTypeError::new_err(expected))?;
    let values: Vec<Bound<'_, PyAny>> = values.extract().map_err(|_| PyTypeError::new_err(expected))?;
    values
        .iter()
        .map(|v| {
            let text = toml_text(source, &key, v)?;
            let shown = v.cast::<PyString>().map_or_else(|_| text.clone(), |s| s.to_string());
            Ok(Group {
                name: format!("{key}={shown}"),
                overrides: vec![(key.clone(), text)],
            })
        })
        .collect()
}

/// convergence.csv and convergence.json in `out`.
fn write(result: &StudyResult, out: &Path) -> PyResult<()> {
    let cannot = |path: &Path, e: std::io::Error| io_error(e.kind(), format!("{}: cannot write: {e}", path.display()));
    let (csv, json) = (out.join("convergence.csv"), out.join("convergence.json"));
    result.write_csv(&csv).map_err(|e| cannot(&csv, e))?;
    result.write_json(&json).map_err(|e| cannot(&json, e))
}
