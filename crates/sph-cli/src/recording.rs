//! The snapshots and checkpoints of a run: a snapshot whenever one is due, the checkpoint
//! `OUT/checkpoint.bin` after each snapshot and at the end; and the time spent writing them.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use sph_core::output::Snapshots;
use sph_core::{AnySimulation, Case, View};

use crate::observe::{Flow, Observer};

/// The checkpoint's file name in the output folder.
pub const CHECKPOINT: &str = "checkpoint.bin";

/// The snapshots and checkpoints of one run.
pub struct Recording {
    snapshots: Option<Snapshots>,
    /// The case as run, which checkpoints record.
    case_text: String,
    checkpoint: PathBuf,
    /// Time spent writing snapshots and checkpoints.
    writing: Duration,
}

impl Recording {
    /// Starts recording `sim` (built from `case`, read from `case_path`) into `out`; a run
    /// `resumed` from a checkpoint goes on with the snapshots in `out`.
    pub fn start(out: &Path, case_path: &Path, case: &Case, sim: &AnySimulation, resumed: bool) -> Result<Self> {
        let started = Instant::now();
        let text = sph_core::checkpoint::case_text(case)?;
        let snapshots = match resumed {
            true => Snapshots::resume(out, case, &text, sim),
            false => Snapshots::create(out, case, &text, sim),
        }
        .with_context(|| case_path.display().to_string())?;
        Ok(Self {
            snapshots,
            case_text: text,
            checkpoint: out.join(CHECKPOINT),
            writing: started.elapsed(),
        })
    }

    /// The time spent writing snapshots and checkpoints so far.
    pub fn writing(&self) -> Duration {
        self.writing
    }
}

impl Observer for Recording {
    fn step(&mut self, view: &dyn View) -> Result<Flow> {
        let started = Instant::now();
        if let Some(s) = &mut self.snapshots
            && s.observe(view)?
        {
            view.write_checkpoint(&self.case_text, &self.checkpoint)?;
        }
        self.writing += started.elapsed();
        Ok(Flow::Continue)
    }

    /// Writes the final checkpoint and snapshot.
    fn finish(&mut self, sim: &AnySimulation) -> Result<()> {
        let started = Instant::now();
        sim.write_checkpoint(&self.case_text, &self.checkpoint)?;
        if let Some(s) = self.snapshots.take() {
            s.finish(sim)?;
        }
        self.writing += started.elapsed();
        Ok(())
    }
}
