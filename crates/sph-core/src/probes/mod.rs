//! Probes: sensors a case places by name (`[probes.NAME]`), sampled at the end of a step.
//!
//! - `point`, `line`: pressure, density and velocity interpolated from the fluid
//!   ([`interpolate::fluid_at`]), NaN where the point is dry; a point within half a spacing of
//!   a wall at rest is a sensor on its surface, reading the fluid's pressure at the wall;
//! - `gauge`: the free-surface level along a segment sampled every Δx/4
//!   ([`interpolate::level`]);
//! - `front`, `column_height`: a block's surge front and residual height ([`Column`]), one
//!   probe or both ([`Probe::column`], what the Martin & Moyce reference samples);
//! - `force`: the force and moment of the fluid on a boundary or one of its faces
//!   ([`force::Loads`]).
//!
//! Each probe records a [`Series`]: the times of its samples and one column per field and
//! point (`p`, `u_x` at a point; `p_0`, `u_x_3` along a line). Samples are taken at the start
//! and at the first step at or after each multiple of `interval` (every step without one).
//! A point or line with `average` writes each sample averaged over a window centred on it
//! ([`Series::averaged`]); the samples themselves are what a checkpoint keeps.

pub mod compare;
pub mod force;
pub mod interpolate;

use std::borrow::Cow;

use serde::{Deserialize, Serialize};

pub use compare::{ProbeReference, Table};

use crate::column::Column;
use crate::config::{Case, ProbeField, ProbeKind, ProbeTable, axis_index};
use crate::error::{Error, Result};
use crate::grid::Grid;
use crate::kernel::{Kernel, Smoothing};
use crate::particles::{Particles, Vector};
use crate::scene::boundaries::Boundary;
use crate::scene::shapes::Shape;

const AXES: [&str; 3] = ["x", "y", "z"];

/// A probe's samples: `values` holds one row of `columns.len()` values per time.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Series {
    pub name: String,
    pub columns: Vec<String>,
    pub times: Vec<f64>,
    pub values: Vec<f64>,
}

impl Series {
    /// A series of `columns` without samples.
    pub fn new(name: &str, columns: Vec<String>) -> Self {
        Self {
            name: name.to_string(),
            columns,
            times: Vec::new(),
            values: Vec::new(),
        }
    }

    /// The values of column `k`, one per sample.
    pub fn column(&self, k: usize) -> Vec<f64> {
        self.values.iter().skip(k).step_by(self.columns.len()).copied().collect()
    }

    /// The last sample's row.
    pub fn last(&self) -> Option<&[f64]> {
        let n = self.columns.len();
        (!self.times.is_empty()).then(|| &self.values[self.values.len() - n..])
    }

    /// Each column averaged over the window `width` wide centred on each sample: the
    /// trapezoidal integral over the samples within it, divided by the time it spans, over the
    /// intervals between two wet samples only (dry samples are NaN); a sample whose window
    /// holds no such interval keeps its value. At the ends the window holds what there is.
    pub fn averaged(&self, width: f64) -> Series {
        let n = self.columns.len();
        let t = &self.times;
        let mut values = vec![f64::NAN; self.values.len()];
        for k in 0..n {
            let v = self.column(k);
            // running integral and wet time up to each sample
            let (mut integral, mut wet) = (vec![0.0; t.len()], vec![0.0; t.len()]);
            for i in 1..t.len() {
                let both = !v[i - 1].is_nan() && !v[i].is_nan();
                let dt = t[i] - t[i - 1];
                integral[i] = integral[i - 1] + if both { 0.5 * (v[i - 1] + v[i]) * dt } else { 0.0 };
                wet[i] = wet[i - 1] + if both { dt } else { 0.0 };
            }
            let (mut lo, mut hi) = (0, 0);
            for i in 0..t.len() {
                while t[lo] < t[i] - 0.5 * width {
                    lo += 1;
                }
                while hi + 1 < t.len() && t[hi + 1] <= t[i] + 0.5 * width {
                    hi += 1;
                }
                let span = wet[hi] - wet[lo];
                values[i * n + k] = if span > 0.0 { (integral[hi] - integral[lo]) / span } else { v[i] };
            }
        }
        Series { values, ..self.clone() }
    }

    /// The CSV text: a header `t,` and the columns, then one line per sample, a dry value
    /// (NaN) empty.
    pub fn csv(&self) -> String {
        use std::fmt::Write as _;
        let mut csv = format!("t,{}\n", self.columns.join(","));
        for (t, row) in self.times.iter().zip(self.values.chunks(self.columns.len())) {
            let _ = write!(csv, "{t:.9e}");
            for v in row {
                match v.is_nan() {
                    true => csv.push(','),
                    false => drop(write!(csv, ",{v:.9e}")),
                }
            }
            csv.push('\n');
        }
        csv
    }
}

/// What a probe measures at its points.
#[derive(Clone, Debug)]
enum Measure<const D: usize> {
    /// The fluid's fields at each point.
    Fields,
    /// The fluid's fields at a point of a wall's surface, read from the fluid a spacing from
    /// each wall the point lies on (`from`, in the first row of particles), the pressure carried
    /// to the wall with the hydrostatic term of `gravity`.
    Wall { from: Vector<D>, gravity: Vector<D> },
    /// The level along the points, as a coordinate on `axis`.
    Level { axis: usize },
    /// A block's front and height, as `fields` lists them.
    Column(Column),
    /// The load on a boundary.
    Force(force::Target<D>),
}

/// A built probe.
#[derive(Clone, Debug)]
pub struct Probe<const D: usize> {
    pub kind: ProbeKind,
    pub fields: Vec<ProbeField>,
    /// The points sampled: one for a point, the line's, the gauge's samples; none for a column.
    pub points: Vec<Vector<D>>,
    measure: Measure<D>,
    interval: Option<f64>,
    /// The integration time `average`, if any.
    average: Option<f64>,
    /// The samples, as taken.
    pub series: Series,
}

impl<const D: usize> Probe<D> {
    /// The column names of `fields` at `n` points (unsuffixed for a single point).
    fn columns(fields: &[ProbeField], n: usize, suffixed: bool) -> Vec<String> {
        let suffix = |i: usize| if suffixed { format!("_{i}") } else { String::new() };
        let mut columns = Vec::new();
        for f in fields {
            match f {
                ProbeField::U => {
                    for axis in AXES.iter().take(D) {
                        columns.extend((0..n).map(|i| format!("u_{axis}{}", suffix(i))));
                    }
                }
                ProbeField::Force | ProbeField::PressureForce | ProbeField::ViscousForce => {
                    let stem = ["f", "fp", "fv"][[ProbeField::Force, ProbeField::PressureForce, ProbeField::ViscousForce]
                        .iter()
                        .position(|g| g == f)
                        .unwrap_or(0)];
                    columns.extend(AXES.iter().take(D).map(|axis| format!("{stem}_{axis}")));
                }
                ProbeField::Moment => columns.extend(AXES[if D == 3 { 0 } else { 2 }..].iter().map(|axis| format!("m_{axis}"))),
                _ => columns.extend((0..n).map(|i| format!("{}{}", f.name(), suffix(i)))),
            }
        }
        columns
    }

    /// A probe `name` that follows `column`'s front and height every `interval` seconds.
    pub fn column(name: &str, column: Column, interval: f64) -> Self {
        let fields = vec![ProbeField::Front, ProbeField::Height];
        Self {
            kind: ProbeKind::Front,
            series: Series::new(name, fields.iter().map(|f| f.name().to_string()).collect()),
            fields,
            points: Vec::new(),
            measure: Measure::Column(column),
            interval: Some(interval),
            average: None,
        }
    }

    /// The series it writes: its samples, averaged over `average` if it has one.
    pub fn output(&self) -> Cow<'_, Series> {
        match self.average {
            Some(width) => Cow::Owned(self.series.averaged(width)),
            None => Cow::Borrowed(&self.series),
        }
    }

    /// Whether a sample is due at time `t`: at the first step at or after the next multiple of
    /// the interval (so that the samples do not drift behind it), or at every step.
    pub fn due(&self, t: f64) -> bool {
        match (self.series.times.last(), self.interval) {
            (Some(&last), Some(i)) => t >= ((last / i + 1e-9).floor() + 1.0) * i - 1e-9 * i,
            (Some(&last), None) => t > last,
            (None, _) => true,
        }
    }

    /// Samples now; `grid` must hold the particles' cells, `loads` the boundaries' loads if
    /// it weighs one.
    fn sample(
        &mut self,
        kernel: &Smoothing<D>,
        particles: &Particles<D>,
        grid: &Grid<D>,
        n_fluid: usize,
        loads: Option<&force::Loads<D>>,
        t: f64,
    ) {
        let row: Vec<f64> = match &self.measure {
            Measure::Force(target) => {
                let (f, fp, fv, m) = loads.map_or_else(force::Loads::none, |l| l.on(target));
                self.fields
                    .iter()
                    .flat_map(|field| match field {
                        ProbeField::Force => f.as_slice().to_vec(),
                        ProbeField::PressureForce => fp.as_slice().to_vec(),
                        ProbeField::ViscousForce => fv.as_slice().to_vec(),
                        _ => m.clone(),
                    })
                    .collect()
            }
            Measure::Fields | Measure::Wall { .. } => {
                let readings: Vec<_> = match &self.measure {
                    Measure::Wall { from, gravity } => {
                        vec![interpolate::fluid_at(
                            kernel,
                            particles,
                            grid,
                            from,
                            Some((&self.points[0], gravity)),
                        )]
                    }
                    _ => self
                        .points
                        .iter()
                        .map(|x| interpolate::fluid_at(kernel, particles, grid, x, None))
                        .collect(),
                };
                let mut row = Vec::with_capacity(self.series.columns.len());
                for f in &self.fields {
                    match f {
                        ProbeField::P => row.extend(readings.iter().map(|r| r.p)),
                        ProbeField::Rho => row.extend(readings.iter().map(|r| r.rho)),
                        _ => (0..D).for_each(|k| row.extend(readings.iter().map(|r| r.u[k]))),
                    }
                }
                row
            }
            Measure::Level { axis } => {
                vec![interpolate::level(
                    &self.points,
                    |x| interpolate::fraction_at(kernel, particles, grid, x),
                    *axis,
                    kernel.radius(),
                )]
            }
            Measure::Column(c) => self
                .fields
                .iter()
                .map(|f| match f {
                    ProbeField::Height => c.height(particles, grid, n_fluid),
                    _ => c.front(particles, grid, n_fluid),
                })
                .collect(),
        };
        self.series.times.push(t);
        self.series.values.extend(row);
    }

    /// Whether a sample's `row` is dry: a point or line with no reading at some point, a gauge
    /// with no water standing at its foot.
    fn dry(&self, row: &[f64]) -> bool {
        match self.measure {
            Measure::Fields | Measure::Wall { .. } => row.iter().any(|v| v.is_nan()),
            Measure::Level { axis } => row[0] == self.points[0][axis],
            Measure::Column(_) | Measure::Force(_) => false,
        }
    }

    /// How many samples were dry.
    pub fn dry_samples(&self) -> usize {
        let n = self.series.columns.len().max(1);
        self.series.values.chunks(n).filter(|r| self.dry(r)).count()
    }

    /// Whether its first sample was dry.
    pub fn started_dry(&self) -> bool {
        let n = self.series.columns.len().max(1);
        self.series.values.chunks(n).next().is_some_and(|r| self.dry(r))
    }

    /// Whether it is a sensor on a wall's surface.
    pub fn on_wall(&self) -> bool {
        matches!(self.measure, Measure::Wall { .. })
    }
}

/// The probes of a scene, in name order, and the reference they are compared with.
#[derive(Clone, Debug)]
pub struct Probes<const D: usize> {
    pub list: Vec<Probe<D>>,
    pub reference: Option<ProbeReference>,
    kernel: Smoothing<D>,
}

impl<const D: usize> Probes<D> {
    /// Whether any probe is due at `t`.
    pub fn due(&self, t: f64) -> bool {
        self.list.iter().any(|p| p.due(t))
    }

    /// Samples the probes that are due at `t`; `grid` must hold the particles' cells, `loads`
    /// the boundaries' loads where [`Self::weighs`] says a probe needs them.
    pub fn sample(&mut self, particles: &Particles<D>, grid: &Grid<D>, n_fluid: usize, loads: Option<&force::Loads<D>>, t: f64) {
        for p in self.list.iter_mut().filter(|p| p.due(t)) {
            p.sample(&self.kernel, particles, grid, n_fluid, loads, t);
        }
    }

    /// Whether a force probe is due at `t`.
    pub fn weighs(&self, t: f64) -> bool {
        self.list.iter().any(|p| matches!(p.measure, Measure::Force(_)) && p.due(t))
    }

    /// The series the probes write ([`Probe::output`]).
    pub fn series(&self) -> Vec<Cow<'_, Series>> {
        self.list.iter().map(|p| p.output()).collect()
    }

    /// The probes' samples, as taken (what a checkpoint keeps).
    pub fn samples(&self) -> Vec<&Series> {
        self.list.iter().map(|p| &p.series).collect()
    }

    /// Replaces the samples by a checkpoint's, which must be of the same probes.
    pub fn set_series(&mut self, series: Vec<Series>) -> std::result::Result<(), String> {
        if series.len() != self.list.len() {
            return Err(format!("{} probes where the scene has {}", series.len(), self.list.len()));
        }
        for (p, s) in self.list.iter_mut().zip(series) {
            if s.name != p.series.name || s.columns != p.series.columns || s.values.len() != s.times.len() * s.columns.len() {
                return Err(format!("probe {} is not the scene's probe {}", s.name, p.series.name));
            }
            p.series = s;
        }
        Ok(())
    }
}

/// The probes of `case`. A point probe within half a spacing of the surface of a wall at rest,
/// on either side, is a sensor on that surface (moved onto it); a point deeper inside a wall's
/// material is refused. `boundaries` are the scene's, `gravity` its gravity.
pub fn build<const D: usize>(
    case: &Case,
    kernel: Smoothing<D>,
    boundaries: &[Boundary<D>],
    gravity: Option<Vector<D>>,
) -> Result<Probes<D>> {
    let dx = case.particles.spacing;
    let vector = |v: &Option<Vec<f64>>| Vector::<D>::from_iterator(v.as_deref().unwrap_or(&[]).iter().copied());
    let mut list = Vec::new();
    for (name, t) in &case.probes {
        let at = format!("probes.{name}");
        let fields = t.fields();
        let (points, measure) = match t.kind {
            ProbeKind::Point => {
                let x = vector(&t.at);
                match wall_sensor(&x, boundaries, dx) {
                    Some((on, from)) => (
                        vec![on],
                        Measure::Wall {
                            from,
                            gravity: gravity.unwrap_or_else(Vector::zeros),
                        },
                    ),
                    None => (vec![x], Measure::Fields),
                }
            }
            ProbeKind::Line => {
                let (a, b, n) = (vector(&t.from), vector(&t.to), t.points.unwrap_or(2));
                (segment(a, b, n), Measure::Fields)
            }
            ProbeKind::Gauge => {
                let (a, b) = (vector(&t.from), vector(&t.to));
                let n = ((b - a).norm() / (0.25 * dx)).ceil() as usize + 1;
                (segment(a, b, n), Measure::Level { axis: (b - a).iamax() })
            }
            ProbeKind::Front | ProbeKind::ColumnHeight => (Vec::new(), Measure::Column(column(case, name, t, boundaries, gravity)?)),
            ProbeKind::Force => (Vec::new(), Measure::Force(target(t, boundaries))),
        };
        let key = if t.kind == ProbeKind::Point { "at" } else { "from" };
        for x in &points {
            if let Some(b) = boundaries.iter().find(|b| b.depth_inside(x, 0.0).is_some_and(|d| d > 0.5 * dx)) {
                return Err(Error::invalid(
                    &format!("{at}.{key}"),
                    format!("{:?}", x.as_slice()),
                    format!(
                        "{} lies inside the wall of boundary {}, deeper than half a spacing ({}) below its surface",
                        if t.kind == ProbeKind::Point {
                            "the point"
                        } else {
                            "a point of the probe"
                        },
                        b.name,
                        0.5 * dx
                    ),
                ));
            }
        }
        let columns = match t.kind {
            ProbeKind::Point | ProbeKind::Force => Probe::<D>::columns(&fields, 1, false),
            ProbeKind::Line => Probe::<D>::columns(&fields, points.len(), true),
            _ => fields.iter().map(|f| f.name().to_string()).collect(),
        };
        list.push(Probe {
            kind: t.kind,
            fields,
            points,
            measure,
            interval: t.interval,
            average: t.average,
            series: Series::new(name, columns),
        });
    }
    Ok(Probes {
        list,
        reference: None,
        kernel,
    })
}

/// A sensor on a wall's surface, where `x` lies within half a spacing of the surface of a wall
/// at rest: the nearest point of that surface, and the point a spacing `dx` from every wall
/// surface within half a spacing of it, along their normals into the fluid (one spacing into
/// the fluid from a flat wall; out of a corner, where the first particles sit, in both
/// directions), from which the fluid is read.
fn wall_sensor<const D: usize>(x: &Vector<D>, boundaries: &[Boundary<D>], dx: f64) -> Option<(Vector<D>, Vector<D>)> {
    let near = |x: &Vector<D>| {
        let still = boundaries.iter().filter(|b| b.motion.is_none());
        still.flat_map(|b| b.surfaces_near(x, 0.5 * dx)).collect::<Vec<_>>()
    };
    let (on, _) = near(x).into_iter().min_by(|a, b| (a.0 - x).norm().total_cmp(&(b.0 - x).norm()))?;
    let mut from = on;
    for (at, normal) in near(&on) {
        from += normal * (dx - (on - at).dot(&normal));
    }
    Some((on, from))
}

/// What a checked force probe weighs: its boundary's index, the plane of its face (a
/// container's face planes come first, in boundary order, then in face order), its point.
fn target<const D: usize>(t: &ProbeTable, boundaries: &[Boundary<D>]) -> force::Target<D> {
    let name = t.boundary.as_deref().unwrap_or_default();
    let boundary = boundaries.iter().position(|b| b.name == name).unwrap_or(0);
    let offset: usize = boundaries[..boundary].iter().map(|b| b.faces.len()).sum();
    let plane = t.face.as_deref().and_then(|f| {
        let i = crate::config::FACES.iter().position(|n| *n == f)?;
        let at = boundaries[boundary]
            .faces
            .iter()
            .position(|g| g.axis == i / 2 && g.upper == (i % 2 == 1))?;
        Some((offset + at) as u32)
    });
    let about = t
        .about
        .as_deref()
        .map_or_else(Vector::zeros, |c| Vector::<D>::from_iterator(c.iter().copied()));
    force::Target { boundary, plane, about }
}

/// `n` points evenly spaced from `a` to `b`, both included.
fn segment<const D: usize>(a: Vector<D>, b: Vector<D>, n: usize) -> Vec<Vector<D>> {
    (0..n).map(|i| a + (b - a) * (i as f64 / (n - 1).max(1) as f64)).collect()
}

/// The column a front or column-height probe follows.
fn column<const D: usize>(
    case: &Case,
    name: &str,
    t: &ProbeTable,
    boundaries: &[Boundary<D>],
    gravity: Option<Vector<D>>,
) -> Result<Column> {
    let at = format!("probes.{name}");
    let block = t.block.clone().unwrap_or_default();
    let Some(Shape::Box { lo, hi }) = Shape::<D>::from_keys(&case.blocks[&block].shape) else {
        return Err(Error::invalid(
            &format!("{at}.block"),
            format!("\"{block}\""),
            "a column must be a box",
        ));
    };
    let axis = t.axis.as_deref().map(|a| axis_index(&format!("{at}.axis"), a, D)).transpose()?;
    let fail = |why: String| Error::invalid(&format!("{at}.block"), format!("\"{block}\""), why);
    Column::standing(&block, (lo, hi), boundaries, gravity, axis, case.particles.spacing, fail)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn series(times: &[f64], values: &[f64]) -> Series {
        Series {
            times: times.to_vec(),
            values: values.to_vec(),
            ..Series::new("s", vec!["p".into()])
        }
    }

    #[test]
    fn an_average_keeps_a_constant_spreads_a_spike_and_skips_dry_samples() {
        let times: Vec<f64> = (0..=100).map(|i| i as f64 * 0.01).collect();
        let flat = series(&times, &vec![2.0; 101]).averaged(0.1);
        assert!(flat.values.iter().all(|v| (v - 2.0).abs() < 1e-12), "{:?}", flat.values);
        // a spike of one sample: its integral 0.01 over the window of 0.1
        let mut spike = vec![0.0; 101];
        spike[50] = 1.0;
        let a = series(&times, &spike).averaged(0.1);
        assert!(
            (a.values[50] - 0.1).abs() < 1e-12 && (a.values[46] - 0.1).abs() < 1e-12,
            "{:?}",
            a.values
        );
        assert_eq!(a.values[40], 0.0);
        // dry samples count for nothing; a window of dry samples stays dry
        let mut dry = vec![3.0; 101];
        dry[20..40].iter_mut().for_each(|v| *v = f64::NAN);
        let a = series(&times, &dry).averaged(0.05);
        assert!((a.values[18] - 3.0).abs() < 1e-12 && a.values[30].is_nan());
    }
}
