//! The snapshot series `snapshots.h5` in the H5Part layout (one group `Step#N` per snapshot
//! with attributes `TimeValue` and `steps` and one 1-D dataset per particle field, fluid and
//! wall particles in creation order; `z` = 0 in 2D), the case as run in the root attribute
//! `case`, the background grid's final averages in group `grid`, the probes' samples in group
//! `probes` (a group per probe, its datasets `t` and one per column), the arrays only the XDMF
//! file reads in group `xdmf` (see [`xdmf`]), and `snapshots.xmf` beside it.
//!
//! Each snapshot is committed to the file as it is written ([`crate::output::hdf5`]), and
//! `snapshots.xmf` is rewritten (through a temporary file) after it, so that a run killed at
//! any moment leaves every snapshot before the kill readable.

use std::path::{Path, PathBuf};

use crate::averaging::CellAverage;
use crate::config::{Output, SnapshotField};
use crate::ordered::Ordered;
use crate::output::hdf5::{self, Array, Group, Object, Reader, Values, Writer};
use crate::output::xdmf::{self, Number};
use crate::scene::models::Surface;
use crate::{AnySimulation, Case, Error, GridShape, Result, View};

const AXES: [&str; 3] = ["x", "y", "z"];
const VELOCITY: [&str; 3] = ["vx", "vy", "vz"];
/// The cell datasets of the background grid beside the velocity components.
const CELL_SCALARS: [&str; 3] = ["rho", "p", "count"];

/// A dataset of a snapshot.
#[derive(Clone, Copy, Debug)]
enum Column {
    /// A component of the positions (z = 0 in 2D).
    Position(usize),
    Velocity(usize),
    Rho,
    P,
    Mass,
    Kind,
}

impl Column {
    fn name(self) -> &'static str {
        match self {
            Self::Position(k) => AXES[k],
            Self::Velocity(k) => VELOCITY[k],
            Self::Rho => "rho",
            Self::P => "p",
            Self::Mass => "mass",
            Self::Kind => "kind",
        }
    }

    fn number(self) -> Number {
        match self {
            Self::Kind => Number::U8,
            _ => Number::F64,
        }
    }

    /// Writes its values for the particles of `f`, in creation order, as a dataset of `file`.
    fn write(self, file: &mut Writer, f: &Ordered) -> Result<u64> {
        let (n, shape) = (f.len(), vec![f.len() as u64]);
        match self {
            Self::Position(k) => file.streamed(shape, (0..n).map(|j| f.position(j, k))),
            Self::Velocity(k) => file.streamed(shape, (0..n).map(|j| f.velocity(j, k))),
            Self::Rho => file.streamed(shape, (0..n).map(|j| f.density(j))),
            Self::P => file.streamed(shape, (0..n).map(|j| f.pressure(j))),
            Self::Mass => file.streamed(shape, (0..n).map(|j| f.mass(j))),
            Self::Kind => file.array(&Array::list(Values::U8((0..n).map(|j| f.kind(j)).collect::<Vec<u8>>().into()))),
        }
    }
}

/// A snapshot series being written.
pub struct Snapshots {
    file: Writer,
    path: PathBuf,
    interval: Option<f64>,
    /// The time from which the next snapshot is due.
    next: f64,
    fields: Vec<SnapshotField>,
    /// (time, steps, particles) of each `Step#N` written.
    written: Vec<(f64, u64, usize)>,
    /// The datasets of a step beside the positions, for the XDMF file.
    datasets: Vec<(&'static str, Number)>,
    /// The members of group `xdmf`: the vertex indices, then one group per `Step#N`.
    xdmf: Vec<(String, u64)>,
    /// The length of the vertex list `xdmf/vertices` (that of the first step written).
    vertices: usize,
    dimension: usize,
    /// The model boundaries' surfaces.
    surfaces: Vec<Surface>,
}

impl Snapshots {
    /// Creates `dir/snapshots.h5` if the case has an `[output]` section, with the case text
    /// and, if the case sets an interval, the initial state as `Step#0`.
    pub fn create(dir: &Path, case: &Case, case_text: &str, sim: &AnySimulation) -> Result<Option<Self>> {
        let Some(output) = &case.output else {
            return Ok(None);
        };
        let path = dir.join("snapshots.h5");
        let file = Writer::create(&path, &[("case", Array::scalar(Values::Text(case_text.into())))])?;
        let mut s = Self::series(file, path, output, sim);
        if s.interval.is_some() {
            s.write_step(sim.time(), sim.steps(), &sim.view().ordered())?;
        }
        Ok(Some(s))
    }

    /// Goes on with `dir/snapshots.h5` for a run resumed from a checkpoint: the final state of
    /// the run that stopped (unless it fell on the snapshot interval), the snapshots of later
    /// steps (of a run that went on past the checkpoint, or was killed after its last
    /// checkpoint) and the group `grid` are removed, and the series continues the `Step#N`
    /// numbering, as that of an uninterrupted run. Without the file, a new series starts as
    /// [`Self::create`] starts one.
    pub fn resume(dir: &Path, case: &Case, case_text: &str, sim: &AnySimulation) -> Result<Option<Self>> {
        let Some(output) = &case.output else {
            return Ok(None);
        };
        let path = dir.join("snapshots.h5");
        if !path.exists() {
            return Self::create(dir, case, case_text, sim);
        }
        let reader = Reader::open(&path)?;
        let root = reader.root()?;
        let bad = |message: String| Error::Format {
            path: path.display().to_string(),
            message,
        };
        if root.attribute("case").map(|a| &a.values) != Some(&Values::Text(case_text.into())) {
            return Err(bad("the snapshots are not of this case".into()));
        }
        let series = step_groups(&path, &reader)?;
        let mut s = Self::series(Writer::append(&path)?, path.clone(), output, sim);
        if root.member(xdmf::GROUP).is_some() {
            let group = reader.child(&root, xdmf::GROUP)?;
            s.vertices = reader.values(&reader.child(&group, xdmf::VERTICES)?)?.values.len();
            s.xdmf = group.links;
        }
        for (name, group, time, at) in series {
            let due = s.interval.is_some_and(|i| time >= s.next - 1e-9 * i);
            if at > sim.steps() || !due {
                s.file.remove(&name);
                s.xdmf.retain(|l| l.0 != name);
            } else {
                let particles = reader.values(&reader.child(&group, AXES[0])?)?.values.len();
                s.written.push((time, at, particles));
                s.schedule(time);
            }
        }
        s.file.remove("grid");
        s.file.remove("probes");
        s.link_xdmf()?;
        s.file.commit()?;
        s.write_xmf(None)?;
        Ok(Some(s))
    }

    /// An empty series in `file`, with the datasets a step has beside the positions (for the
    /// XDMF file).
    fn series(file: Writer, path: PathBuf, output: &Output, sim: &AnySimulation) -> Self {
        let mut s = Self {
            file,
            path,
            interval: output.snapshot_interval,
            next: 0.0,
            fields: output.fields.clone(),
            written: Vec::new(),
            datasets: Vec::new(),
            xdmf: Vec::new(),
            vertices: 0,
            dimension: sim.dimension(),
            surfaces: sim.surfaces(),
        };
        let beside = s.columns(s.dimension).into_iter().filter(|c| !matches!(c, Column::Position(_)));
        s.datasets = beside.map(|c| (c.name(), c.number())).collect();
        s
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
            self.write_step(t, view.steps(), &view.ordered())?;
        }
        Ok(due)
    }

    /// Writes the final state (unless the last snapshot is of it), the probes' samples, the
    /// background grid's averages, and `snapshots.xmf`.
    pub fn finish(mut self, sim: &AnySimulation) -> Result<()> {
        if self.written.last().is_none_or(|w| w.1 != sim.steps()) {
            self.write_step(sim.time(), sim.steps(), &sim.view().ordered())?;
        }
        self.write_probes(sim)?;
        let Some(shape) = sim.averaging_grid() else {
            return Ok(());
        };
        let groups = self.write_grid(sim, &shape)?;
        self.write_xmf(Some((&shape, &groups)))
    }

    /// Writes step `f` as `Step#N`, one dataset at a time, each value read out of `f` as it is
    /// written (no copy of a field is held).
    fn write_step(&mut self, time: f64, steps: u64, f: &Ordered) -> Result<()> {
        let name = format!("Step#{}", self.written.len());
        let mut links = Vec::new();
        for column in self.columns(f.dimension()) {
            links.push((column.name(), column.write(&mut self.file, f)?));
        }
        let group = Group {
            attributes: vec![("TimeValue", Array::scalar(vec![time])), ("steps", Array::scalar(vec![steps]))],
            ..Group::default()
        };
        let address = self.file.object(&group, &links)?;
        self.file.link(&name, address);
        self.add_xdmf_arrays(&name, time, f)?;
        self.file.commit()?;
        self.written.push((time, steps, f.len()));
        self.schedule(time);
        self.write_xmf(None)
    }

    /// Writes the positions (and velocities) of step `name` at `time` as N × 3 arrays into
    /// group `xdmf`, with the vertices of the model surfaces that move; the vertex indices and
    /// the surfaces' cells (and the vertices of those that keep their place) with the first
    /// step (and the indices with a step of another particle count).
    fn add_xdmf_arrays(&mut self, name: &str, time: f64, f: &Ordered) -> Result<()> {
        let n = f.len();
        let indices = |file: &mut Writer| file.array(&Array::list((0..n as u32).collect::<Vec<_>>()));
        if self.xdmf.is_empty() {
            let vertices = indices(&mut self.file)?;
            self.xdmf.push((xdmf::VERTICES.into(), vertices));
            self.vertices = n;
            for s in &self.surfaces {
                let cells = s.cells.len() / s.nodes;
                let at = self.file.array(&Array {
                    shape: vec![cells as u64, s.nodes as u64],
                    values: s.cells.clone().into(),
                })?;
                self.xdmf.push((xdmf::surface_cells(&s.name), at));
                if s.motion.is_none() {
                    let at = self.file.streamed(vec![s.vertices.len() as u64, 3], s.coordinates_at(0.0))?;
                    self.xdmf.push((xdmf::surface_vertices(&s.name, false), at));
                }
            }
        }
        let mut arrays = vec![(xdmf::POSITION, false)];
        if self.fields.contains(&SnapshotField::Velocity) {
            arrays.push((xdmf::VELOCITY, true));
        }
        let mut links = Vec::new();
        if n != self.vertices {
            links.push((xdmf::VERTICES, indices(&mut self.file)?));
        }
        for (field, velocity) in arrays {
            let value = |j, k| if velocity { f.velocity(j, k) } else { f.position(j, k) };
            let rows = (0..n).flat_map(|j| (0..3).map(move |k| value(j, k)));
            links.push((field, self.file.streamed(vec![n as u64, 3], rows)?));
        }
        let moving: Vec<&Surface> = self.surfaces.iter().filter(|s| s.motion.is_some()).collect();
        let names: Vec<String> = moving.iter().map(|s| xdmf::surface_vertices(&s.name, true)).collect();
        for (s, name) in moving.iter().zip(&names) {
            let at = self.file.streamed(vec![s.vertices.len() as u64, 3], s.coordinates_at(time))?;
            links.push((name.as_str(), at));
        }
        let step = self.file.object(&Group::default(), &links)?;
        self.xdmf.push((name.into(), step));
        self.link_xdmf()
    }

    /// Writes group `xdmf` with its members and links it from the root (unless it has none).
    fn link_xdmf(&mut self) -> Result<()> {
        if self.xdmf.is_empty() {
            return Ok(());
        }
        let links: Vec<(&str, u64)> = self.xdmf.iter().map(|l| (l.0.as_str(), l.1)).collect();
        let group = self.file.object(&Group::default(), &links)?;
        self.file.link(xdmf::GROUP, group);
        Ok(())
    }

    /// The datasets of a snapshot in `dimension` dimensions, as `output.fields` asks: the
    /// positions' components, the f64 fields in the order given, then `kind`.
    fn columns(&self, dimension: usize) -> Vec<Column> {
        let mut columns: Vec<Column> = (0..3).map(Column::Position).collect();
        for field in &self.fields {
            match field {
                SnapshotField::Velocity => columns.extend((0..dimension).map(Column::Velocity)),
                SnapshotField::Rho => columns.push(Column::Rho),
                SnapshotField::P => columns.push(Column::P),
                SnapshotField::Mass => columns.push(Column::Mass),
                SnapshotField::Kind => {}
            }
        }
        if self.fields.contains(&SnapshotField::Kind) {
            columns.push(Column::Kind);
        }
        columns
    }

    /// Writes `snapshots.xmf` through a temporary file renamed over it.
    fn write_xmf(&self, grid: Option<(&GridShape, &[&'static str])>) -> Result<()> {
        let cell_datasets: Vec<&str> = VELOCITY[..self.dimension].iter().chain(&CELL_SCALARS).copied().collect();
        let steps: Vec<(f64, usize)> = self.written.iter().map(|w| (w.0, w.2)).collect();
        let surfaces: Vec<xdmf::Surface> = self
            .surfaces
            .iter()
            .map(|s| xdmf::Surface {
                name: &s.name,
                nodes: s.nodes,
                cells: s.cells.len() / s.nodes,
                vertices: s.vertices.len(),
                moves: s.motion.is_some(),
            })
            .collect();
        let text = xdmf::text(&xdmf::Description {
            h5: "snapshots.h5",
            steps: &steps,
            vertices: self.vertices,
            datasets: &self.datasets,
            surfaces: &surfaces,
            grid: grid.map(|(shape, groups)| xdmf::Grid {
                shape,
                groups,
                datasets: &cell_datasets,
            }),
        });
        let xmf = self.path.with_extension("xmf");
        let tmp = self.path.with_extension("xmf.tmp");
        let io = |source| Error::Io {
            path: xmf.display().to_string(),
            source,
        };
        std::fs::write(&tmp, text).map_err(io)?;
        std::fs::rename(&tmp, &xmf).map_err(io)
    }

    /// Writes the group `probes`, if the case has probes.
    fn write_probes(&mut self, sim: &AnySimulation) -> Result<()> {
        let series = sim.probes();
        if series.is_empty() {
            return Ok(());
        }
        let groups = series
            .iter()
            .map(|s| {
                let columns = s.columns.iter().enumerate().map(|(k, c)| (c.as_str(), Array::list(s.column(k))));
                let datasets = std::iter::once(("t", Array::list(s.times.clone()))).chain(columns).collect();
                (
                    s.name.as_str(),
                    Group {
                        datasets,
                        ..Group::default()
                    },
                )
            })
            .collect();
        self.file.add(
            "probes",
            &Group {
                groups,
                ..Group::default()
            },
        )?;
        self.file.commit()
    }

    /// Writes the group `grid`; the names of its subgroups.
    fn write_grid(&mut self, sim: &AnySimulation, shape: &GridShape) -> Result<Vec<&'static str>> {
        let d = shape.dims.len();
        let extents: Vec<u64> = shape.dims.iter().rev().map(|&n| n as u64).collect();
        let mut grid = Group {
            attributes: vec![
                ("origin", Array::list(shape.origin.clone())),
                ("spacing", Array::list(vec![shape.cell_size; d])),
                ("dims", Array::list(shape.dims.iter().map(|&n| n as u64).collect::<Vec<_>>())),
            ],
            ..Group::default()
        };
        let mut names = Vec::new();
        for (group, time_average) in [("space", false), ("time", true)] {
            let cells = sim.averages(time_average).unwrap_or_default();
            if cells.is_empty() {
                continue;
            }
            let scalars: [fn(&CellAverage) -> f64; 3] = [|c| c.rho, |c| c.p, |c| c.count];
            let velocity = (0..d).map(|k| (VELOCITY[k], cells.iter().map(|(_, c)| c.u[k]).collect::<Vec<_>>()));
            let rest = CELL_SCALARS
                .iter()
                .zip(scalars)
                .map(|(name, value)| (*name, cells.iter().map(|(_, c)| value(c)).collect::<Vec<_>>()));
            let datasets = velocity
                .chain(rest)
                .map(|(name, data)| (name, Array::shaped(extents.clone(), data)))
                .collect();
            grid.groups.push((
                group,
                Group {
                    datasets,
                    ..Group::default()
                },
            ));
            names.push(group);
        }
        self.file.add("grid", &grid)?;
        self.file.commit()?;
        Ok(names)
    }
}

/// The snapshots' files read back: `Step#N` groups in order, as (time, steps, datasets).
pub type Steps = Vec<(f64, u64, Vec<(String, hdf5::Array<'static>)>)>;

/// Reads every `Step#N` of `path` (for checks and tests).
pub fn read_steps(path: &Path) -> Result<Steps> {
    let r = Reader::open(path)?;
    let mut steps = Vec::new();
    for (_, g, time, at) in step_groups(path, &r)? {
        let mut datasets = Vec::new();
        for (field, _) in &g.links {
            datasets.push((field.clone(), r.values(&r.child(&g, field)?)?));
        }
        steps.push((time, at, datasets));
    }
    Ok(steps)
}

/// The `Step#N` groups of `r` (the file at `path`) in order: name, group, `TimeValue`, `steps`.
fn step_groups(path: &Path, r: &Reader) -> Result<Vec<(String, Object, f64, u64)>> {
    let root = r.root()?;
    let mut groups = Vec::new();
    for k in 0.. {
        let name = format!("Step#{k}");
        if root.member(&name).is_none() {
            break;
        }
        let g = r.child(&root, &name)?;
        let scalar = |attribute: &str| match g.attribute(attribute).and_then(|a| a.values.to_f64()).as_deref() {
            Some([x]) => Ok(*x),
            _ => Err(Error::Format {
                path: path.display().to_string(),
                message: format!("{name} has no scalar attribute {attribute}"),
            }),
        };
        let (time, at) = (scalar("TimeValue")?, scalar("steps")? as u64);
        groups.push((name, g, time, at));
    }
    Ok(groups)
}
