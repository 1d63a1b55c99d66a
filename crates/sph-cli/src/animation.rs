//! The particle animation `plots/particles.gif`, written frame by frame during the run: a
//! frame at the first step at or after each of [`FRAMES`] evenly spaced times over
//! [0, t_end] (the time step is left as it is), fluid coloured by speed on a scale fixed for
//! the whole animation. 3D cases are drawn projected on the x–y plane.

use std::ops::Range;
use std::path::Path;

use anyhow::{Context, Result};
use plotters::prelude::*;
use sph_core::{Fields, View};

use crate::chart::Area;
use crate::scatter::{Frame, Quantity};

/// Frames over [0, t_end].
pub const FRAMES: usize = 80;
/// Display time of a frame (ms).
const DELAY_MS: u32 = 100;
/// Largest plot inside a frame (pixels): the frames stay under 800 px wide.
const MAX_PLOT: (u32, u32) = (560, 420);

/// Captures the frames of a run into a GIF.
pub struct Recorder {
    area: Area<'static>,
    /// The case's name, in each frame's title.
    name: String,
    frame: Frame,
    scale: Range<f64>,
    t_end: f64,
    /// Index of the next frame time.
    next: usize,
    written: usize,
    /// The first drawing error; capture stops there.
    error: Option<anyhow::Error>,
}

impl Recorder {
    /// Opens `path` for frames of case `name` laid out around the particles of `initial`
    /// (Δx `spacing`), speeds drawn on 0..`max_speed`.
    pub fn new(path: &Path, name: &str, initial: &Fields, spacing: f64, max_speed: f64, t_end: f64) -> Result<Self> {
        let frame = Frame::around(initial, spacing, MAX_PLOT);
        let backend = BitMapBackend::gif(path, frame.size, DELAY_MS).with_context(|| format!("{}: cannot create", path.display()))?;
        Ok(Self {
            area: backend.into_drawing_area(),
            name: name.into(),
            frame,
            scale: 0.0..max_speed,
            t_end,
            next: 0,
            written: 0,
            error: None,
        })
    }

    /// The time of frame `k`.
    fn target(&self, k: usize) -> f64 {
        self.t_end * k as f64 / (FRAMES - 1) as f64
    }

    /// Captures a frame if `view` is at or past the next frame time (once, however many
    /// frame times the last step passed).
    pub fn observe(&mut self, view: &dyn View) {
        let t = view.time();
        if self.error.is_some() || self.next >= FRAMES || t < self.target(self.next) {
            return;
        }
        while self.next < FRAMES && self.target(self.next) <= t {
            self.next += 1;
        }
        let title = format!("{}: speed, t = {t:.4} s, step {}", self.name, view.steps());
        let drawn = self
            .frame
            .draw(&self.area, &view.fields(), Quantity::Speed, &self.scale, &title)
            .and_then(|()| Ok(self.area.present()?));
        match drawn {
            Ok(()) => self.written += 1,
            Err(e) => self.error = Some(e),
        }
    }

    /// Closes the GIF; the number of frames written.
    pub fn finish(self) -> Result<usize> {
        match self.error {
            Some(e) => Err(e.context("particles.gif")),
            None => Ok(self.written),
        }
    }
}
