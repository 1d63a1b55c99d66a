//! What a run does beside stepping: the progress display, snapshots, and Ctrl-C (the first
//! stops stepping, so that the final state and summary are still written; a second exits).

use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::{Context, Result};
use sph_core::{AnySimulation, Case, View};

use crate::progress::Progress;
use crate::snapshots::Snapshots;

/// Exit status of a run stopped by Ctrl-C.
pub const INTERRUPTED: u8 = 130;

/// The observer of one run.
pub struct Recording {
    progress: Progress,
    snapshots: Option<Snapshots>,
    interrupted: Arc<AtomicBool>,
    failure: Option<anyhow::Error>,
}

impl Recording {
    /// Starts recording `sim` (built from `case`, read from `case_path`) into `out`.
    pub fn start(out: &Path, case_path: &Path, case: &Case, sim: &AnySimulation, quiet: bool) -> Result<Self> {
        let text = crate::output::toml_text(case)?;
        let snapshots = Snapshots::create(out, case, &text, sim).with_context(|| case_path.display().to_string())?;
        let interrupted = Arc::new(AtomicBool::new(false));
        let flag = interrupted.clone();
        ctrlc::set_handler(move || {
            if flag.swap(true, Ordering::SeqCst) {
                std::process::exit(INTERRUPTED.into());
            }
        })
        .context("cannot catch Ctrl-C")?;
        Ok(Self {
            progress: Progress::new(quiet, sim.steps()),
            snapshots,
            interrupted,
            failure: None,
        })
    }

    /// Sees the state after a step; false stops the run (Ctrl-C, or a snapshot that failed).
    pub fn step(&mut self, view: &dyn View) -> bool {
        self.progress.update(view);
        if let Some(s) = &mut self.snapshots
            && let Err(e) = s.observe(view)
        {
            self.failure = Some(e);
            return false;
        }
        !self.interrupted()
    }

    /// Whether Ctrl-C stopped the run.
    pub fn interrupted(&self) -> bool {
        self.interrupted.load(Ordering::SeqCst)
    }

    /// Clears the progress display and writes the final snapshot.
    pub fn finish(self, sim: &AnySimulation) -> Result<()> {
        self.progress.finish();
        if let Some(e) = self.failure {
            return Err(e);
        }
        self.snapshots.map_or(Ok(()), |s| s.finish(sim))
    }
}
