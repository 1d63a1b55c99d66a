//! The HDF5 snapshot writer: `snapshots.h5` in the H5Part layout (one group `Step#N` per
//! snapshot with attribute `TimeValue` and one 1-D dataset per particle field, fluid and wall
//! particles in creation order), the case as run in the root attribute `case`, the background
//! grid's final averages in group `grid`, and `snapshots.xmf` beside it.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use hdf5::types::VarLenUnicode;
use hdf5_metno as hdf5;
use sph_core::averaging::CellAverage;
use sph_core::config::SnapshotField;
use sph_core::{AnySimulation, Case, Fields, View};

use crate::xdmf::{self, Number};

const AXES: [&str; 3] = ["x", "y", "z"];
const VELOCITY: [&str; 3] = ["vx", "vy", "vz"];
/// The cell datasets of the background grid beside the velocity components.
const CELL_SCALARS: [&str; 3] = ["rho", "p", "count"];

/// A snapshot series being written.
pub struct Snapshots {
    file: hdf5::File,
    path: PathBuf,
    interval: Option<f64>,
    /// The time from which the next snapshot is due.
    next: f64,
    fields: Vec<SnapshotField>,
    /// (time, steps) of each `Step#N` written.
    written: Vec<(f64, u64)>,
    /// The datasets of a step, for the XDMF file.
    datasets: Vec<(&'static str, Number)>,
    particles: usize,
    dimension: usize,
}

impl Snapshots {
    /// Creates `dir/snapshots.h5` if the case has an `[output]` section, with the case text
    /// and, if the case sets an interval, the initial state as `Step#0`.
    pub fn create(dir: &Path, case: &Case, case_text: &str, sim: &AnySimulation) -> Result<Option<Self>> {
        let Some(output) = &case.output else {
            return Ok(None);
        };
        let path = dir.join("snapshots.h5");
        let file = hdf5::File::create(&path).with_context(|| format!("{}: cannot create", path.display()))?;
        let text: VarLenUnicode = case_text
            .parse()
            .with_context(|| format!("{}: the case text has a NUL", path.display()))?;
        file.new_attr::<VarLenUnicode>()
            .shape(())
            .create("case")
            .and_then(|a| a.write_scalar(&text))
            .with_context(|| format!("{}: cannot write the attribute case", path.display()))?;
        let mut s = Self::series(file, path, output, sim);
        if s.interval.is_some() {
            s.write_step(sim.time(), sim.steps(), &sim.fields())?;
        }
        Ok(Some(s))
    }

    /// Goes on with `dir/snapshots.h5` for a run resumed from a checkpoint: the final state of
    /// the run that stopped (unless it fell on the snapshot interval), the snapshots of later
    /// steps (of a run that went on past the checkpoint) and the group `grid` are removed, and
    /// the series continues the `Step#N` numbering, as that of an uninterrupted run. Without the file, a new series starts
    /// as [`Self::create`] starts one.
    pub fn resume(dir: &Path, case: &Case, case_text: &str, sim: &AnySimulation) -> Result<Option<Self>> {
        let Some(output) = &case.output else {
            return Ok(None);
        };
        let path = dir.join("snapshots.h5");
        if !path.exists() {
            return Self::create(dir, case, case_text, sim);
        }
        let file = hdf5::File::open_rw(&path).with_context(|| format!("{}: cannot open", path.display()))?;
        let of_case = file.attr("case").and_then(|a| a.read_scalar::<VarLenUnicode>());
        if of_case.map_or(true, |t| t.as_str() != case_text) {
            anyhow::bail!("{}: the snapshots are not of this case", path.display());
        }
        let mut s = Self::series(file, path, output, sim);
        s.reopen(sim.steps())
            .with_context(|| format!("{}: cannot go on with the snapshots", s.path.display()))?;
        s.layout(&sim.fields());
        Ok(Some(s))
    }

    /// An empty series in `file`.
    fn series(file: hdf5::File, path: PathBuf, output: &sph_core::config::Output, sim: &AnySimulation) -> Self {
        Self {
            file,
            path,
            interval: output.snapshot_interval,
            next: 0.0,
            fields: output.fields.clone(),
            written: Vec::new(),
            datasets: Vec::new(),
            particles: 0,
            dimension: sim.dimension(),
        }
    }

    /// Takes the file's snapshots on the interval up to step `steps` as written, and removes
    /// the rest.
    fn reopen(&mut self, steps: u64) -> hdf5::Result<()> {
        if self.file.link_exists("grid") {
            self.file.unlink("grid")?;
        }
        let mut k = 0;
        while self.file.link_exists(&format!("Step#{k}")) {
            let name = format!("Step#{k}");
            let g = self.file.group(&name)?;
            let at: u64 = g.attr("steps")?.read_scalar()?;
            let time = g.attr("TimeValue")?.read_scalar()?;
            let due = self.interval.is_some_and(|i| time >= self.next - 1e-9 * i);
            if at > steps || !due {
                self.file.unlink(&name)?;
            } else {
                self.written.push((time, at));
                self.schedule(time);
            }
            k += 1;
        }
        Ok(())
    }

    /// The next snapshot is due at the first multiple of the interval after `time`.
    fn schedule(&mut self, time: f64) {
        if let Some(interval) = self.interval {
            self.next = ((time / interval + 1e-9).floor() + 1.0) * interval;
        }
    }

    /// Writes a snapshot if one is due after this step; returns whether it wrote one.
    pub fn observe(&mut self, view: &dyn View) -> Result<bool> {
        let Some(interval) = self.interval else {
            return Ok(false);
        };
        let t = view.time();
        let due = t >= self.next - 1e-9 * interval && self.written.last().is_none_or(|w| w.1 != view.steps());
        if due {
            self.write_step(t, view.steps(), &view.fields())?;
        }
        Ok(due)
    }

    /// Writes the final state (unless the last snapshot is of it), the background grid's
    /// averages, and `snapshots.xmf`.
    pub fn finish(mut self, sim: &AnySimulation) -> Result<()> {
        if self.written.last().is_none_or(|w| w.1 != sim.steps()) {
            self.write_step(sim.time(), sim.steps(), &sim.fields())?;
        }
        let grid = sim.averaging_grid();
        let mut groups = Vec::new();
        if let Some(shape) = &grid {
            self.write_grid(sim, shape, &mut groups)
                .with_context(|| format!("{}: cannot write the group grid", self.path.display()))?;
        }
        let cell_datasets: Vec<&str> = VELOCITY[..self.dimension].iter().chain(&CELL_SCALARS).copied().collect();
        let times: Vec<f64> = self.written.iter().map(|w| w.0).collect();
        let text = xdmf::text(&xdmf::Description {
            h5: "snapshots.h5",
            dimension: self.dimension,
            particles: self.particles,
            times: &times,
            datasets: &self.datasets,
            grid: grid.as_ref().map(|shape| xdmf::Grid {
                shape,
                groups: &groups,
                datasets: &cell_datasets,
            }),
        });
        self.file
            .close()
            .with_context(|| format!("{}: cannot close", self.path.display()))?;
        let xmf = self.path.with_extension("xmf");
        std::fs::write(&xmf, text).with_context(|| format!("{}: cannot write", xmf.display()))
    }

    fn write_step(&mut self, time: f64, steps: u64, f: &Fields) -> Result<()> {
        let name = format!("Step#{}", self.written.len());
        self.write_fields(&name, time, steps, f)
            .with_context(|| format!("{}: cannot write the group {name}", self.path.display()))?;
        self.written.push((time, steps));
        self.schedule(time);
        Ok(())
    }

    fn write_fields(&mut self, name: &str, time: f64, steps: u64, f: &Fields) -> hdf5::Result<()> {
        let g = self.file.create_group(name)?;
        g.new_attr::<f64>().shape(()).create("TimeValue")?.write_scalar(&time)?;
        g.new_attr::<u64>().shape(()).create("steps")?.write_scalar(&steps)?;
        let (columns, kind) = self.columns(f);
        for (name, data) in &columns {
            g.new_dataset_builder().with_data(data).create(*name)?;
        }
        if kind {
            g.new_dataset_builder().with_data(&f.kind).create("kind")?;
        }
        self.set_layout(&columns, kind, f.density.len());
        Ok(())
    }

    /// The f64 datasets of a snapshot of `f`, as `output.fields` asks, and whether it has `kind`.
    fn columns(&self, f: &Fields) -> (Vec<(&'static str, Vec<f64>)>, bool) {
        let d = f.dimension;
        let components = |names: &[&'static str], flat: &[f64]| -> Vec<(&'static str, Vec<f64>)> {
            (0..d)
                .map(|k| (names[k], flat.iter().skip(k).step_by(d).copied().collect()))
                .collect()
        };
        let mut columns = components(&AXES, &f.positions);
        let mut kind = false;
        for field in &self.fields {
            match field {
                SnapshotField::Velocity => columns.extend(components(&VELOCITY, &f.velocities)),
                SnapshotField::Rho => columns.push(("rho", f.density.clone())),
                SnapshotField::P => columns.push(("p", f.pressure.clone())),
                SnapshotField::Mass => columns.push(("mass", f.mass.clone())),
                SnapshotField::Kind => kind = true,
            }
        }
        (columns, kind)
    }

    /// Records the datasets of a step, for the XDMF file.
    fn set_layout(&mut self, columns: &[(&'static str, Vec<f64>)], kind: bool, particles: usize) {
        let f64s = columns.iter().map(|c| (c.0, Number::F64));
        self.datasets = f64s.chain(kind.then_some(("kind", Number::U8))).collect();
        self.particles = particles;
    }

    /// Records the datasets a step of `f` would have.
    fn layout(&mut self, f: &Fields) {
        let (columns, kind) = self.columns(f);
        self.set_layout(&columns, kind, f.density.len());
    }

    fn write_grid(&self, sim: &AnySimulation, shape: &sph_core::GridShape, groups: &mut Vec<&'static str>) -> hdf5::Result<()> {
        let g = self.file.create_group("grid")?;
        let spacing = vec![shape.cell_size; shape.dims.len()];
        let dims: Vec<u64> = shape.dims.iter().map(|&n| n as u64).collect();
        g.new_attr_builder().with_data(&shape.origin).create("origin")?;
        g.new_attr_builder().with_data(&spacing).create("spacing")?;
        g.new_attr_builder().with_data(&dims).create("dims")?;
        let extents: Vec<usize> = shape.dims.iter().rev().copied().collect();
        for (group, time_average) in [("space", false), ("time", true)] {
            let cells = sim.averages(time_average).unwrap_or_default();
            if cells.is_empty() {
                continue;
            }
            let sg = g.create_group(group)?;
            let d = shape.dims.len();
            let scalars: [fn(&CellAverage) -> f64; 3] = [|c| c.rho, |c| c.p, |c| c.count];
            for (k, name) in VELOCITY[..d].iter().enumerate() {
                let data: Vec<f64> = cells.iter().map(|(_, c)| c.u[k]).collect();
                sg.new_dataset::<f64>().shape(extents.clone()).create(*name)?.write_raw(&data)?;
            }
            for (name, value) in CELL_SCALARS.iter().zip(scalars) {
                let data: Vec<f64> = cells.iter().map(|(_, c)| value(c)).collect();
                sg.new_dataset::<f64>().shape(extents.clone()).create(*name)?.write_raw(&data)?;
            }
            groups.push(group);
        }
        Ok(())
    }
}
