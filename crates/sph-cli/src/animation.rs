//! The particle animation `plots/particles.gif`, written frame by frame during the run: a
//! frame at the first step at or after each of [`FRAMES`] evenly spaced times over
//! [0, t_end] (the time step is left as it is), fluid coloured by speed on a scale fixed for
//! the whole animation. 3D cases are drawn projected on the x–y plane.
//!
//! Frames are drawn into an RGB buffer and stored with one global palette (viridis and a grey
//! ramp, which is every colour a frame holds), each pixel its nearest palette colour.

use std::collections::HashMap;
use std::fs::File;
use std::io::BufWriter;
use std::ops::Range;
use std::path::Path;

use anyhow::{Context, Result};
use plotters::prelude::*;
use sph_core::{AnySimulation, Fields, View};

use crate::observe::{Flow, Observer};
use crate::scatter::{Frame, Quantity};

/// Frames over [0, t_end].
pub const FRAMES: usize = 80;
/// Display time of a frame (hundredths of a second).
const DELAY_CS: u16 = 10;
/// Largest plot inside a frame (pixels): the frames stay under 800 px wide.
const MAX_PLOT: (u32, u32) = (560, 420);
/// Palette entries: viridis samples, then greys from black to white.
const VIRIDIS: usize = 192;
const GREYS: usize = 256 - VIRIDIS;

/// The GIF's palette and the index each RGB colour seen so far maps to.
struct Palette {
    rgb: Vec<[u8; 3]>,
    nearest: HashMap<[u8; 3], u8>,
}

impl Palette {
    fn new() -> Self {
        let viridis = (0..VIRIDIS).map(|k| {
            let c = ViridisRGB.get_color(k as f32 / (VIRIDIS - 1) as f32);
            [c.0, c.1, c.2]
        });
        let greys = (0..GREYS).map(|k| [(k * 255 / (GREYS - 1)) as u8; 3]);
        Self {
            rgb: viridis.chain(greys).collect(),
            nearest: HashMap::new(),
        }
    }

    /// The index of the palette colour nearest to `c`.
    fn index(&mut self, c: [u8; 3]) -> u8 {
        let rgb = &self.rgb;
        *self.nearest.entry(c).or_insert_with(|| {
            let d2 = |p: &[u8; 3]| (0..3).map(|k| (i32::from(p[k]) - i32::from(c[k])).pow(2)).sum::<i32>();
            (0..rgb.len()).min_by_key(|&i| d2(&rgb[i])).expect("a palette") as u8
        })
    }
}

/// Captures the frames of a run into a GIF.
pub struct Recorder {
    /// Taken when the GIF is closed.
    encoder: Option<gif::Encoder<BufWriter<File>>>,
    palette: Palette,
    /// The RGB picture of a frame.
    pixels: Vec<u8>,
    /// The case's name, in each frame's title.
    name: String,
    frame: Frame,
    scale: Range<f64>,
    t_end: f64,
    /// Index of the next frame time.
    next: usize,
    written: usize,
}

impl Recorder {
    /// Opens `path` for frames of case `name` laid out around the particles of `initial`
    /// (Δx `spacing`), speeds drawn on 0..`max_speed`.
    pub fn new(path: &Path, name: &str, initial: &Fields, spacing: f64, max_speed: f64, t_end: f64) -> Result<Self> {
        let frame = Frame::around(initial, spacing, MAX_PLOT);
        let (w, h) = frame.size;
        let palette = Palette::new();
        let file = File::create(path).with_context(|| format!("{}: cannot create", path.display()))?;
        let mut encoder = gif::Encoder::new(BufWriter::new(file), w as u16, h as u16, palette.rgb.as_flattened())?;
        encoder.set_repeat(gif::Repeat::Infinite)?;
        Ok(Self {
            encoder: Some(encoder),
            palette,
            pixels: vec![0; 3 * (w * h) as usize],
            name: name.into(),
            frame,
            scale: 0.0..max_speed,
            t_end,
            next: 0,
            written: 0,
        })
    }

    /// The time of frame `k`.
    fn target(&self, k: usize) -> f64 {
        self.t_end * k as f64 / (FRAMES - 1) as f64
    }

    /// Captures a frame if `view` is at or past the next frame time (once, however many
    /// frame times the last step passed).
    fn observe(&mut self, view: &dyn View) -> Result<()> {
        let t = view.time();
        if self.next >= FRAMES || t < self.target(self.next) {
            return Ok(());
        }
        while self.next < FRAMES && self.target(self.next) <= t {
            self.next += 1;
        }
        let title = format!("{}: speed, t = {t:.4} s, step {}", self.name, view.steps());
        self.write(&view.fields(), &title).context("particles.gif")?;
        self.written += 1;
        Ok(())
    }

    /// Draws and appends one frame.
    fn write(&mut self, fields: &Fields, title: &str) -> Result<()> {
        let (w, h) = self.frame.size;
        {
            let area = BitMapBackend::with_buffer(&mut self.pixels, (w, h)).into_drawing_area();
            self.frame.draw(&area, fields, Quantity::Speed, &self.scale, title)?;
            area.present()?;
        }
        let indices: Vec<u8> = self
            .pixels
            .chunks_exact(3)
            .map(|c| self.palette.index([c[0], c[1], c[2]]))
            .collect();
        let frame = gif::Frame {
            width: w as u16,
            height: h as u16,
            delay: DELAY_CS,
            buffer: indices.into(),
            ..gif::Frame::default()
        };
        let encoder = self.encoder.as_mut().context("the GIF is closed")?;
        Ok(encoder.write_frame(&frame)?)
    }
}

impl Observer for Recorder {
    fn step(&mut self, view: &dyn View) -> Result<Flow> {
        self.observe(view)?;
        Ok(Flow::Continue)
    }

    /// Closes the GIF.
    fn finish(&mut self, _sim: &AnySimulation) -> Result<()> {
        if let Some(encoder) = self.encoder.take() {
            let mut out = encoder.into_inner().context("particles.gif")?;
            std::io::Write::flush(&mut out).context("particles.gif")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A run seen at time `t`: four fluid particles, one of them moving, and a wall particle.
    struct At {
        t: f64,
        steps: u64,
    }

    impl View for At {
        fn time(&self) -> f64 {
            self.t
        }
        fn steps(&self) -> u64 {
            self.steps
        }
        fn t_end(&self) -> f64 {
            1.0
        }
        fn last_dt(&self) -> (f64, sph_core::integrate::Limit) {
            (0.0, sph_core::integrate::Limit::None)
        }
        fn checkpoint(&self, _: &str) -> sph_core::Checkpoint {
            unreachable!("the animation takes no checkpoints")
        }
        fn fields(&self) -> Fields {
            Fields {
                dimension: 2,
                positions: vec![0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0, 1.0, 0.5, -0.5],
                velocities: vec![self.t, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                density: vec![1.0; 5],
                pressure: vec![0.0; 5],
                mass: vec![1.0; 5],
                kind: vec![0, 0, 0, 0, 1],
            }
        }
    }

    /// Frames written for steps of `dt` over [0, 1], and the frames the GIF holds.
    fn record(name: &str, dt: f64) -> (usize, usize) {
        let path = std::env::temp_dir().join(format!("sph-animation-{}-{name}.gif", std::process::id()));
        let first = At { t: 0.0, steps: 0 };
        let mut r = Recorder::new(&path, "test", &first.fields(), 0.5, 1.0, 1.0).unwrap();
        let steps = (1.0 / dt).round() as u64;
        for k in 1..=steps {
            r.observe(&At {
                t: k as f64 * dt,
                steps: k,
            })
            .unwrap();
        }
        let written = r.written;
        r.encoder.take().unwrap().into_inner().unwrap();
        let mut decoder = gif::DecodeOptions::new().read_info(std::fs::File::open(&path).unwrap()).unwrap();
        let mut frames = 0;
        while decoder.read_next_frame().unwrap().is_some() {
            frames += 1;
        }
        std::fs::remove_file(&path).unwrap();
        (written, frames)
    }

    #[test]
    fn one_frame_per_frame_time_when_steps_are_short() {
        assert_eq!(record("short", 1e-3), (FRAMES, FRAMES));
    }

    #[test]
    fn one_frame_per_step_when_steps_pass_several_frame_times() {
        assert_eq!(record("long", 0.1), (10, 10));
    }
}
