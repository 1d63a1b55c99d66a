//! What a run does beside stepping: the progress display, snapshots, checkpoints, and Ctrl-C
//! (the first stops stepping, so that the final state and summary are still written; a second
//! exits).

use std::path::{Path, PathBuf};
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
    /// The case as run, which checkpoints record.
    case_text: String,
    /// `OUT/checkpoint.json`, written at each snapshot and at the end.
    checkpoint: PathBuf,
    interrupted: Arc<AtomicBool>,
    failure: Option<anyhow::Error>,
}

impl Recording {
    /// Starts recording `sim` (built from `case`, read from `case_path`) into `out`; a run
    /// `resumed` from a checkpoint goes on with the snapshots in `out`.
    pub fn start(out: &Path, case_path: &Path, case: &Case, sim: &AnySimulation, quiet: bool, resumed: bool) -> Result<Self> {
        let text = crate::output::toml_text(case)?;
        let snapshots = match resumed {
            true => Snapshots::resume(out, case, &text, sim),
            false => Snapshots::create(out, case, &text, sim),
        }
        .with_context(|| case_path.display().to_string())?;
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
            case_text: text,
            checkpoint: out.join("checkpoint.json"),
            interrupted,
            failure: None,
        })
    }

    /// Sees the state after a step; false stops the run (Ctrl-C, or a snapshot or checkpoint
    /// that failed).
    pub fn step(&mut self, view: &dyn View) -> bool {
        self.progress.update(view);
        let Some(s) = &mut self.snapshots else {
            return !self.interrupted();
        };
        let saved = s.observe(view).and_then(|wrote| match wrote {
            true => Ok(view.checkpoint(&self.case_text).write(&self.checkpoint)?),
            false => Ok(()),
        });
        if let Err(e) = saved {
            self.failure = Some(e);
            return false;
        }
        !self.interrupted()
    }

    /// Whether Ctrl-C stopped the run.
    pub fn interrupted(&self) -> bool {
        self.interrupted.load(Ordering::SeqCst)
    }

    /// Clears the progress display and writes the final checkpoint and snapshot.
    pub fn finish(self, sim: &AnySimulation) -> Result<()> {
        self.progress.finish();
        sim.checkpoint(&self.case_text).write(&self.checkpoint)?;
        if let Some(e) = self.failure {
            return Err(e);
        }
        self.snapshots.map_or(Ok(()), |s| s.finish(sim))
    }
}
