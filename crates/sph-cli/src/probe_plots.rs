//! The probes' pictures of `sph run --plots`, `OUT/plots/probe_NAME.png`: a point, gauge, front
//! or column height against time (its first field's columns), a line's profile at its last
//! sample along the line's main axis; with the case's reference where it has one for the probe
//! (the hydrostatic pressure as a line, a tabulated profile as dots).

use std::path::Path;

use anyhow::Result;
use plotters::prelude::*;
use sph_core::AnySimulation;
use sph_core::config::ProbeKind;
use sph_core::probes::{ProbeReference, Series};

use crate::chart::{self, Axes, Curve, Mark};

const AXES: [&str; 3] = ["x", "y", "z"];

/// Draws every probe of `sim` into `dir`.
pub fn write_all(dir: &Path, sim: &AnySimulation, case: &str) -> Result<()> {
    let d = sim.dimension();
    for (k, (s, (kind, points))) in sim.probes().iter().zip(sim.probe_layout()).enumerate() {
        let stem = first_field(s);
        let picked: Vec<usize> = (0..s.columns.len()).filter(|&c| stem_of(&s.columns[c]) == stem).collect();
        let mut curves = Vec::new();
        let (x_desc, title);
        if kind == ProbeKind::Line {
            let points: Vec<&[f64]> = points.chunks(d).collect();
            let axis = (0..d)
                .max_by(|&a, &b| {
                    let span = |k: usize| (points[points.len() - 1][k] - points[0][k]).abs();
                    span(a).total_cmp(&span(b))
                })
                .unwrap_or(0);
            let row = s.last().unwrap_or(&[]);
            let t = s.times.last().copied().unwrap_or(0.0);
            for (j, component) in components(s, &picked).into_iter().enumerate() {
                let profile = component.iter().map(|&c| (points[index_of(&s.columns[c])][axis], row[c])).collect();
                curves.push(curve(
                    Some(format!("SPH {}", stem_of_component(&s.columns[component[0]]))),
                    finite(profile),
                    Mark::LineDots,
                    j,
                ));
            }
            if let Some(ProbeReference::Tabulated { profiles, .. }) = sim.probe_reference() {
                for p in profiles.iter().filter(|p| p.probe == k) {
                    let dots = p.positions.iter().copied().zip(p.values.iter().copied()).collect();
                    curves.push(Curve {
                        label: Some(format!("reference {}", p.field)),
                        points: dots,
                        mark: Mark::Dots,
                        color: BLACK.to_rgba(),
                    });
                }
            }
            x_desc = format!("{} (m)", AXES[axis]);
            title = format!("{case}: probe {} at t = {t:.4} s", s.name);
        } else {
            for (j, &c) in picked.iter().enumerate() {
                let series = s.times.iter().copied().zip(s.column(c)).collect();
                curves.push(curve(Some(format!("SPH {}", s.columns[c])), finite(series), Mark::Line, j));
            }
            if let Some(ProbeReference::Hydrostatic { pressures, .. }) = sim.probe_reference()
                && stem == "p"
                && let Some(&(_, p)) = pressures.iter().find(|(j, _)| *j == k)
            {
                let (t0, t1) = (s.times.first().copied().unwrap_or(0.0), s.times.last().copied().unwrap_or(0.0));
                curves.push(Curve {
                    label: Some("ρ₀ g d".into()),
                    points: vec![(t0, p), (t1, p)],
                    mark: Mark::Line,
                    color: BLACK.to_rgba(),
                });
            }
            x_desc = "simulated time t (s)".into();
            title = format!("{case}: probe {} ({})", s.name, kind.name());
        }
        let axes = Axes {
            title,
            x_desc,
            y_desc: unit(&stem, d),
            x_log: false,
            y_log: false,
            legend: SeriesLabelPosition::UpperRight,
        };
        chart::write_png(&dir.join(format!("probe_{}.png", s.name)), &axes, &curves)?;
    }
    Ok(())
}

fn curve(label: Option<String>, points: Vec<(f64, f64)>, mark: Mark, k: usize) -> Curve {
    Curve {
        label,
        points,
        mark,
        color: chart::colour(k),
    }
}

/// The points with finite values (a dry sensor's NaN is left out).
fn finite(points: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    points.into_iter().filter(|(x, y)| x.is_finite() && y.is_finite()).collect()
}

/// A column's field: `p_3` → `p`, `u_x_3` and `u_x` → `u`.
fn stem_of(column: &str) -> String {
    column.split('_').next().unwrap_or(column).to_string()
}

/// A column's component without its point index: `u_x_3` → `u_x`, `p_3` → `p`.
fn stem_of_component(column: &str) -> String {
    match column.rsplit_once('_') {
        Some((head, tail)) if tail.parse::<usize>().is_ok() => head.to_string(),
        _ => column.to_string(),
    }
}

/// A line column's point index.
fn index_of(column: &str) -> usize {
    column.rsplit_once('_').and_then(|(_, i)| i.parse().ok()).unwrap_or(0)
}

/// The first field a probe records.
fn first_field(s: &Series) -> String {
    s.columns.first().map_or_else(String::new, |c| stem_of(c))
}

/// The columns `picked` grouped by component (`u_x_*`, then `u_y_*`), in order.
fn components(s: &Series, picked: &[usize]) -> Vec<Vec<usize>> {
    let mut groups: Vec<(String, Vec<usize>)> = Vec::new();
    for &c in picked {
        let name = stem_of_component(&s.columns[c]);
        match groups.iter_mut().find(|g| g.0 == name) {
            Some(g) => g.1.push(c),
            None => groups.push((name, vec![c])),
        }
    }
    groups.into_iter().map(|g| g.1).collect()
}

/// The axis description of a field in `d` dimensions (a 2D force is per metre of depth).
fn unit(stem: &str, d: usize) -> String {
    match stem {
        "p" => "p (Pa)".into(),
        "rho" => "ρ (kg/m³)".into(),
        "u" => "velocity (m/s)".into(),
        "f" if d == 2 => "force (N/m)".into(),
        "f" => "force (N)".into(),
        other => format!("{other} (m)"),
    }
}
