//! `sph convergence`: one case at several resolutions (and time steps), each run's errors
//! against the case's reference beside the wall time it took, the observed order of
//! convergence, and a log-log plot of error against wall time.
//!
//! The study itself (runs, error columns, orders, convergence.csv and convergence.json) is
//! [`sph_core::convergence`]; this adds the arguments, the progress lines and the plot.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use sph_core::config::case_name;
use sph_core::convergence::{Row, Study, StudyError, compare_groups, run_study};

use crate::chart::{self, Axes, Curve, Mark};
use crate::parse_set;

#[derive(clap::Args)]
#[command(after_help = "\
Without --spacings, the ladder is the case's spacing Δx₀ and two coarser ones, f·Δx₀ for the \
smallest whole factor f ≥ 2 at which the case still builds (a channel's width, a dam break's \
column and tank must hold a whole number of spacings), and the smallest whole factor ≥ 2f that \
builds. --compare KEY=V1,V2 repeats the ladder once per value (commas inside [..], {..} or \
quotes do not split), e.g. --compare time.integrator=predictor_corrector,rk4 or \
--compare 'walls={ model = \"fixed_particles\" },{ model = \"mirror\" }'; each value is one \
curve of the plot. Writes DIR/convergence.csv and DIR/convergence.json (one row per run: group, \
spacing, dt, particles, steps, wall_seconds, status and one column per error) with the observed \
orders, and DIR/convergence.png: the last error column against wall time, log-log, one curve per \
group and time step.")]
pub struct Args {
    /// The case file.
    case: PathBuf,
    /// Output folder (default: out/<case file stem>_convergence/).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Particle spacings to run, comma-separated (default: a ladder of three, see below).
    #[arg(long, value_delimiter = ',', value_name = "DX,...")]
    spacings: Vec<f64>,
    /// Fixed time steps to run each spacing with, comma-separated (default: the case's rule).
    #[arg(long, value_delimiter = ',', value_name = "DT,...")]
    dts: Vec<f64>,
    /// Override a key of the case for every run, as `sph run --set`; repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Repeat the ladder for each value of a key (TOML values, comma-separated).
    #[arg(long, value_name = "KEY=V1,V2,...")]
    compare: Option<String>,
    /// Print nothing but errors.
    #[arg(long)]
    quiet: bool,
}

/// Error (the last column) against wall time, log-log, one curve per group and time step;
/// nothing is written if no run has a positive error.
fn plot(path: &Path, rows: &[Row], column: &str) -> Result<()> {
    use plotters::prelude::SeriesLabelPosition;
    let mut curves: Vec<Curve> = Vec::new();
    for r in rows.iter().filter(|r| r.status == "ok") {
        let Some(&(_, e)) = r.errors.iter().find(|(c, _)| c == column) else {
            continue;
        };
        if r.wall_seconds <= 0.0 || e <= 0.0 {
            continue;
        }
        let label = match r.dt {
            Some(dt) => format!("{} dt={dt:e}", r.group),
            None => r.group.clone(),
        };
        match curves.iter_mut().find(|c| c.label.as_ref() == Some(&label)) {
            Some(c) => c.points.push((r.wall_seconds, e)),
            None => curves.push(Curve {
                color: chart::colour(curves.len()),
                label: Some(label),
                points: vec![(r.wall_seconds, e)],
                mark: Mark::LineDots,
            }),
        }
    }
    if curves.is_empty() {
        return Ok(());
    }
    for c in &mut curves {
        c.points.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    let axes = Axes {
        title: format!("{column} against wall time"),
        x_desc: "wall time (s)".into(),
        y_desc: column.into(),
        x_log: true,
        y_log: true,
        legend: SeriesLabelPosition::UpperRight,
    };
    chart::write_png(path, &axes, &curves)
}

/// Runs the study; false if any run went unstable.
pub fn run(args: Args) -> Result<bool> {
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| Path::new("out").join(format!("{}_convergence", case_name(&args.case))));
    std::fs::create_dir_all(&out).with_context(|| format!("{}: cannot create the output folder", out.display()))?;
    let groups = match &args.compare {
        None => Vec::new(),
        Some(spec) => compare_groups(spec).with_context(|| format!("--compare {spec}: expected KEY=V1,V2,..."))?,
    };
    let named = |e: StudyError| match e {
        StudyError::NoLadder => anyhow::anyhow!("{}: {e}; give --spacings", args.case.display()),
        e => anyhow::anyhow!("{}: {e}", args.case.display()),
    };
    let study = Study {
        case: args.case.clone(),
        spacings: args.spacings.clone(),
        dts: args.dts.clone(),
        overrides: parse_set(&args.set).map_err(|e| named(e.into()))?,
        groups,
    };
    let result = run_study(&study, |row| {
        if !args.quiet {
            eprintln!("{row}");
        }
        true
    })
    .map_err(named)?;
    if !args.quiet {
        for o in &result.orders {
            eprintln!("{o}");
        }
    }
    let cannot_write = |path: &Path| format!("{}: cannot write", path.display());
    let (csv, json) = (out.join("convergence.csv"), out.join("convergence.json"));
    result.write_csv(&csv).with_context(|| cannot_write(&csv))?;
    result.write_json(&json).with_context(|| cannot_write(&json))?;
    if let Some(last) = result.columns.last() {
        plot(&out.join("convergence.png"), &result.rows, last)?;
    }
    if !args.quiet {
        eprintln!("wrote {}", out.display());
    }
    Ok(result.ok())
}
