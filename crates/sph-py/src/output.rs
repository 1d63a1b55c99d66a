//! The files of `Simulation.write` and the snapshots of `Simulation.record`: the writers of
//! `sph_core::output`, as the `sph` command uses them.

use std::path::{Path, PathBuf};

use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use sph_core::output::Snapshots;
use sph_core::{AnySimulation, Case, View};

/// A snapshot series being recorded into a folder.
pub struct Recording {
    dir: PathBuf,
    snapshots: Snapshots,
}

impl Recording {
    /// Starts `dir/snapshots.h5` (creating `dir`) with the current state as `Step#0`.
    pub fn start(dir: &Path, case: &Case, sim: &AnySimulation) -> PyResult<Self> {
        if case.output.is_none() {
            return Err(PyValueError::new_err(
                "output: the case has no [output] section, so it takes no snapshots (set output.snapshot_interval)",
            ));
        }
        create_dir(dir)?;
        let snapshots = Snapshots::create(dir, case, &case_text(case)?, sim)
            .map_err(os_error)?
            .expect("a case with [output] has a series");
        Ok(Self {
            dir: dir.into(),
            snapshots,
        })
    }

    /// Writes a snapshot if one is due after this step.
    pub fn observe(&mut self, view: &dyn View) -> sph_core::Result<()> {
        self.snapshots.observe(view).map(|_| ())
    }
}

/// Writes what `sph run` writes into `dir`: summary.json, case.toml, profiles, particles.csv
/// and, for a case with [output], the snapshots: `recording`'s series if it records into
/// `dir`, else a series of the current state alone.
pub fn write(dir: &Path, case: &Case, sim: &AnySimulation, recording: Option<Recording>) -> PyResult<()> {
    create_dir(dir)?;
    sph_core::output::write_all(dir, case, sim, &sim.summary()).map_err(os_error)?;
    let series = match recording {
        Some(r) if same_dir(&r.dir, dir) => Some(r.snapshots),
        _ => Snapshots::create(dir, case, &case_text(case)?, sim).map_err(os_error)?,
    };
    series.map_or(Ok(()), |s| s.finish(sim).map_err(os_error))
}

fn same_dir(a: &Path, b: &Path) -> bool {
    a == b || matches!((a.canonicalize(), b.canonicalize()), (Ok(x), Ok(y)) if x == y)
}

fn create_dir(dir: &Path) -> PyResult<()> {
    std::fs::create_dir_all(dir).map_err(|e| PyOSError::new_err(format!("{}: cannot create the folder: {e}", dir.display())))
}

fn case_text(case: &Case) -> PyResult<String> {
    sph_core::checkpoint::case_text(case).map_err(os_error)
}

pub fn os_error(e: sph_core::Error) -> PyErr {
    PyOSError::new_err(e.to_string())
}
