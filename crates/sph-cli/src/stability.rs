//! `sph stability`: the largest stable factor `time.cfl` on the adaptive step, found by
//! bisection for each integrator and wall treatment, beside the theoretical limits the step
//! is a multiple of (Morris et al. 1997: acoustic 0.25h/c₀, viscous 0.125h²/ν, force
//! 0.25√(h/|f|), Lennard-Jones walls 0.25/ω).
//!
//! A factor is stable when a run of `--steps` steps (or to the case's `time.t_end`, if sooner)
//! ends with status "ok": no monitor tripped.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Result, bail};
use serde_json::{Value, json};
use sph_core::config::{IntegratorKind, WallModel, case_name};
use sph_core::integrate::Limit;
use sph_core::report::Status;
use sph_core::{AnySimulation, Summary};

use crate::chart::has_font;
use crate::load_case;
use sph_core::output::write;

#[derive(clap::Args)]
#[command(after_help = "\
For each integrator (predictor_corrector, adams_bashforth, rk4) and each wall treatment the case builds with \
(its own, with its settings, and fixed_particles, mirror, lennard_jones with their defaults), \
bisects time.cfl in (0, --max-cfl] down to --tolerance. Writes DIR/stability.csv and \
DIR/stability.json (one row per integrator and walls: limited_by, the smallest limit (s) and \
its coefficient, cfl_stable, cfl_unstable (empty where --max-cfl itself is stable), dt_stable, \
the stable coefficient cfl_stable × coefficient, runs) and DIR/stability.png (cfl_stable per \
row, the theoretical factor 1 as a line).")]
pub struct Args {
    /// The case file (its step must be adaptive: no time.dt).
    case: PathBuf,
    /// Output folder (default: out/<case file stem>_stability/).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Override a key of the case for every run, as `sph run --set`; repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Steps each trial runs.
    #[arg(long, default_value_t = 500)]
    steps: u64,
    /// Bisection tolerance on the factor.
    #[arg(long, default_value_t = 0.05)]
    tolerance: f64,
    /// Largest factor tried.
    #[arg(long, default_value_t = 16.0)]
    max_cfl: f64,
    /// Print nothing but errors.
    #[arg(long)]
    quiet: bool,
}

const WALLS: [WallModel; 3] = [WallModel::FixedParticles, WallModel::Mirror, WallModel::LennardJones];
const INTEGRATORS: [IntegratorKind; 3] = [
    IntegratorKind::PredictorCorrector,
    IntegratorKind::AdamsBashforth,
    IntegratorKind::Rk4,
];

/// The result for one integrator and wall treatment.
struct Row {
    integrator: &'static str,
    walls: WallModel,
    limited_by: Limit,
    limit: f64,
    coefficient: f64,
    cfl_stable: f64,
    cfl_unstable: Option<f64>,
    runs: usize,
}

/// The coefficient of a limit: dt = coefficient × (h/c₀, h²/ν, √(h/|f|) or 1/ω).
fn coefficient(limit: Limit) -> f64 {
    if limit == Limit::Viscous { 0.125 } else { 0.25 }
}

/// The largest factor in (0, max] such that `stable` holds, by bisection to `tol`: (stable,
/// unstable or None if `max` is stable, trials).
fn bisect(max: f64, tol: f64, mut stable: impl FnMut(f64) -> Result<bool>) -> Result<(f64, Option<f64>, usize)> {
    if stable(max)? {
        return Ok((max, None, 1));
    }
    let (mut lo, mut hi, mut runs) = (0.0, max, 1);
    while hi - lo > tol {
        let mid = 0.5 * (lo + hi);
        runs += 1;
        if stable(mid)? {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok((lo, Some(hi), runs))
}

/// Builds the case with `set` and runs it for `steps` steps.
fn trial(case: &Path, set: &[String], steps: u64) -> Result<Summary> {
    let mut sim = build(case, set)?;
    sim.run(f64::INFINITY, Some(steps), |_| true);
    Ok(sim.summary())
}

/// Builds the case with `set`; errors name the file.
fn build(case: &Path, set: &[String]) -> Result<AnySimulation> {
    AnySimulation::new(&load_case(case, set)?, &case_name(case)).map_err(|e| anyhow::anyhow!("{}: {e}", case.display()))
}

fn write_csv(path: &Path, rows: &[Row]) -> Result<()> {
    let mut csv = String::from("integrator,walls,limited_by,limit,coefficient,cfl_stable,cfl_unstable,dt_stable,coefficient_stable,runs\n");
    for r in rows {
        let unstable = r.cfl_unstable.map_or(String::new(), |c| format!("{c:.6}"));
        writeln!(
            csv,
            "{},{},{},{:.6e},{},{:.6},{unstable},{:.6e},{:.6},{}",
            r.integrator,
            r.walls,
            r.limited_by,
            r.limit,
            r.coefficient,
            r.cfl_stable,
            r.cfl_stable * r.limit,
            r.cfl_stable * r.coefficient,
            r.runs
        )?;
    }
    Ok(write(path, &csv)?)
}

fn write_json(path: &Path, args: &Args, rows: &[Row]) -> Result<()> {
    let rows: Vec<Value> = rows
        .iter()
        .map(|r| {
            json!({
                "integrator": r.integrator, "walls": r.walls.name(), "limited_by": r.limited_by.name(),
                "limit": r.limit, "coefficient": r.coefficient, "cfl_stable": r.cfl_stable,
                "cfl_unstable": r.cfl_unstable, "dt_stable": r.cfl_stable * r.limit,
                "coefficient_stable": r.cfl_stable * r.coefficient, "runs": r.runs,
            })
        })
        .collect();
    let doc = json!({
        "case": args.case.display().to_string(), "steps": args.steps, "tolerance": args.tolerance,
        "max_cfl": args.max_cfl, "rows": rows,
    });
    Ok(write(path, &serde_json::to_string_pretty(&doc)?)?)
}

/// The largest stable factor per row as points with the bracket up to the unstable one, and
/// the theoretical factor 1 as a dashed line; labels where a system font is found.
fn plot(path: &Path, rows: &[Row], max_cfl: f64) -> Result<()> {
    use plotters::prelude::*;
    let text = has_font();
    let root = BitMapBackend::new(path, (900, 500)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut builder = ChartBuilder::on(&root);
    builder.margin(20);
    if text {
        builder
            .caption(
                "largest stable time.cfl (p-c: predictor-corrector, a-b: Adams-Bashforth; dashed: the limits)",
                ("sans-serif", 20),
            )
            .x_label_area_size(60)
            .y_label_area_size(60);
    }
    let n = rows.len();
    let mut chart = builder.build_cartesian_2d(-0.5..n as f64 - 0.5, 0.0..max_cfl * 1.1)?;
    let mut mesh = chart.configure_mesh();
    mesh.light_line_style(WHITE).x_labels(n.max(1));
    let label = |x: &f64| {
        let i = x.round();
        match rows.get(i as usize) {
            Some(r) if (x - i).abs() < 1e-9 && i >= 0.0 => {
                let integrator = match r.integrator {
                    "predictor_corrector" => "p-c",
                    "adams_bashforth" => "a-b",
                    other => other,
                };
                format!("{integrator} / {}", r.walls.name().replace("fixed_particles", "fixed"))
            }
            _ => String::new(),
        }
    };
    if text {
        mesh.y_desc("cfl").x_label_formatter(&label);
    } else {
        mesh.x_labels(0).y_labels(0);
    }
    mesh.draw()?;
    let theory = DashedLineSeries::new([(-0.5, 1.0), (n as f64 - 0.5, 1.0)], 8, 6, BLACK.stroke_width(1));
    chart.draw_series(theory)?;
    for (i, r) in rows.iter().enumerate() {
        let color = Palette99::pick(i).to_rgba();
        let x = i as f64;
        chart.draw_series([Rectangle::new([(x - 0.3, 0.0), (x + 0.3, r.cfl_stable)], color.filled())])?;
        if let Some(u) = r.cfl_unstable {
            chart.draw_series([PathElement::new(vec![(x, r.cfl_stable), (x, u)], BLACK.stroke_width(2))])?;
        }
    }
    root.present()?;
    Ok(())
}

/// Runs the study; false if no factor was stable for some row.
pub fn run(args: Args) -> Result<bool> {
    if !(args.tolerance > 0.0 && args.max_cfl > args.tolerance && args.steps > 0) {
        bail!(
            "--tolerance {} must be > 0, --max-cfl {} above it and --steps {} > 0",
            args.tolerance,
            args.max_cfl,
            args.steps
        );
    }
    let base = load_case(&args.case, &args.set)?;
    if let Some(dt) = base.time.dt {
        bail!(
            "{}: time.dt = {dt} fixes the step; the study varies time.cfl of the adaptive step: leave time.dt out",
            args.case.display()
        );
    }
    let own = build(&args.case, &args.set)?.summary().walls;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| Path::new("out").join(format!("{}_stability", case_name(&args.case))));
    std::fs::create_dir_all(&out).map_err(|e| anyhow::anyhow!("{}: cannot create the output folder: {e}", out.display()))?;
    let mut rows = Vec::new();
    for integrator in INTEGRATORS {
        for walls in WALLS {
            let mut set = args.set.clone();
            if walls != own {
                set.push(format!("walls={{ model = \"{walls}\" }}"));
            }
            set.push(format!("time.integrator={}", integrator.name()));
            let Ok(sim) = build(&args.case, &set) else {
                if !args.quiet {
                    eprintln!("{}: {walls} walls do not build for this case; skipped", integrator.name());
                }
                continue;
            };
            let (limit, limited_by) = sim.summary().dt.limits.min();
            let (cfl_stable, cfl_unstable, runs) = bisect(args.max_cfl, args.tolerance, |cfl| {
                let mut trial_set = set.clone();
                trial_set.push(format!("time.cfl={cfl}"));
                Ok(matches!(
                    trial(&args.case, &trial_set, args.steps)?.status,
                    Status::Ok | Status::Stopped
                ))
            })?;
            let row = Row {
                integrator: integrator.name(),
                walls,
                limited_by,
                limit,
                coefficient: coefficient(limited_by),
                cfl_stable,
                cfl_unstable,
                runs,
            };
            if !args.quiet {
                eprintln!(
                    "{} / {}: {} limit {:.3e} s ({} ×): stable up to cfl {:.3}{} ({} runs of {} steps)",
                    row.integrator,
                    row.walls,
                    row.limited_by,
                    row.limit,
                    row.coefficient,
                    row.cfl_stable,
                    row.cfl_unstable
                        .map_or(" (the largest tried)".into(), |u| format!(", unstable at {u:.3}")),
                    row.runs,
                    args.steps
                );
            }
            rows.push(row);
        }
    }
    write_csv(&out.join("stability.csv"), &rows)?;
    write_json(&out.join("stability.json"), &args, &rows)?;
    plot(&out.join("stability.png"), &rows, args.max_cfl)?;
    if !args.quiet {
        eprintln!("wrote {}", out.display());
    }
    Ok(rows.iter().all(|r| r.cfl_stable > 0.0))
}
