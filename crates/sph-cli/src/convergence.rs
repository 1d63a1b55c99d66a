//! `sph convergence`: one case at several resolutions (and time steps), each run's errors
//! against the case's reference beside the wall time it took, the observed order of
//! convergence, and a log-log plot of error against wall time.
//!
//! The runs are plain [`AnySimulation`] runs; the errors are those the core reports in the
//! summary: `errors` (`l2_rel` per reference time, column `l2_rel_t<time>`) and, where the
//! case has an experimental reference, `reference_errors` (`rms` per measure, column
//! `rms_<name>`). The observed order p is the least-squares slope of ln e against ln Δx (or
//! ln dt), e ∝ Δx^p.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use serde_json::{Value, json};
use sph_core::AnySimulation;

use crate::{load_case, stem};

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

/// One run of the study.
struct Row {
    group: String,
    spacing: f64,
    dt: Option<f64>,
    particles: usize,
    steps: u64,
    wall_seconds: f64,
    status: String,
    /// (column, error) in the order the summary lists them.
    errors: Vec<(String, f64)>,
}

/// An observed order of convergence.
struct Order {
    group: String,
    column: String,
    /// "spacing" or "dt".
    over: &'static str,
    /// The value of the other parameter (dt, or spacing), if fixed.
    at: Option<f64>,
    order: f64,
    runs: usize,
}

/// Splits `a,b,c` at commas outside brackets, braces and quotes.
fn split_values(s: &str) -> Vec<String> {
    let (mut out, mut cur, mut depth, mut quote) = (Vec::new(), String::new(), 0i32, None);
    for ch in s.chars() {
        match (ch, quote) {
            ('"' | '\'', None) => quote = Some(ch),
            (c, Some(q)) if c == q => quote = None,
            ('[' | '{', None) => depth += 1,
            (']' | '}', None) => depth -= 1,
            (',', None) if depth == 0 => {
                out.push(cur.trim().to_string());
                cur.clear();
                continue;
            }
            _ => {}
        }
        cur.push(ch);
    }
    out.push(cur.trim().to_string());
    out
}

/// The error columns of a summary: `l2_rel_t<time>` per reference time, `rms_<name>` per
/// experimental measure (read from the JSON, so either kind may be absent).
fn error_columns(summary: &Value) -> Vec<(String, f64)> {
    let list = |key: &str| summary.get(key).and_then(Value::as_array).cloned().unwrap_or_default();
    let mut out = Vec::new();
    for e in list("errors") {
        if let (Some(t), Some(v)) = (e["time"].as_f64(), e["l2_rel"].as_f64()) {
            out.push((format!("l2_rel_t{t}"), v));
        }
    }
    for e in list("reference_errors") {
        if let (Some(name), Some(v)) = (e["name"].as_str(), e["rms"].as_f64()) {
            out.push((format!("rms_{name}"), v));
        }
    }
    out
}

/// Whether the case builds at spacing `dx` (its geometry holds a whole number of spacings).
fn builds(args: &Args, extra: &[String], dx: f64) -> bool {
    let mut set = args.set.clone();
    set.extend_from_slice(extra);
    set.push(format!("particles.spacing={dx}"));
    load_case(&args.case, &set).is_ok_and(|case| AnySimulation::new(&case, "probe").is_ok())
}

/// The default ladder, coarsest first: f₂·Δx₀, f₁·Δx₀, Δx₀ (see the command's help).
fn default_spacings(args: &Args, extra: &[String]) -> Result<Vec<f64>> {
    let dx0 = load_case(&args.case, &args.set)?.particles.spacing;
    let first = (2..=16).find(|&f| builds(args, extra, f as f64 * dx0));
    let second = first.and_then(|f1| (2 * f1..=8 * f1).find(|&f| builds(args, extra, f as f64 * dx0)));
    match (first, second) {
        (Some(f1), Some(f2)) => Ok(vec![f2 as f64 * dx0, f1 as f64 * dx0, dx0]),
        _ => bail!(
            "{}: no coarser spacings found that the geometry holds a whole number of times; give --spacings",
            args.case.display()
        ),
    }
}

/// Least-squares slope of ln y against ln x over the points with x, y > 0.
fn log_slope(points: &[(f64, f64)]) -> Option<f64> {
    let pts: Vec<(f64, f64)> = points
        .iter()
        .filter(|(x, y)| *x > 0.0 && *y > 0.0 && y.is_finite())
        .map(|(x, y)| (x.ln(), y.ln()))
        .collect();
    let n = pts.len() as f64;
    let (mx, my) = (pts.iter().map(|p| p.0).sum::<f64>() / n, pts.iter().map(|p| p.1).sum::<f64>() / n);
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    (pts.len() >= 2 && sxx > 0.0).then(|| pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum::<f64>() / sxx)
}

/// The observed orders: over spacing at each (group, dt), and over dt at each (group, spacing).
fn orders(rows: &[Row], columns: &[String]) -> Vec<Order> {
    let mut out = Vec::new();
    let mut groups: Vec<&str> = rows.iter().map(|r| r.group.as_str()).collect();
    groups.dedup();
    for group in groups {
        let mine: Vec<&Row> = rows.iter().filter(|r| r.group == group && r.status == "ok").collect();
        for column in columns {
            let value = |r: &Row| r.errors.iter().find(|(c, _)| c == column).map(|e| e.1);
            let mut fit = |over: &'static str, at: Option<f64>, pts: Vec<(f64, f64)>| {
                if let Some(order) = log_slope(&pts) {
                    out.push(Order {
                        group: group.to_string(),
                        column: column.clone(),
                        over,
                        at,
                        order,
                        runs: pts.len(),
                    });
                }
            };
            let mut dts: Vec<Option<f64>> = mine.iter().map(|r| r.dt).collect();
            dts.dedup();
            for dt in dts {
                fit(
                    "spacing",
                    dt,
                    mine.iter()
                        .filter(|r| r.dt == dt)
                        .filter_map(|r| Some((r.spacing, value(r)?)))
                        .collect(),
                );
            }
            let mut spacings: Vec<f64> = mine.iter().filter(|r| r.dt.is_some()).map(|r| r.spacing).collect();
            spacings.sort_by(f64::total_cmp);
            spacings.dedup();
            for dx in spacings {
                let pts = mine
                    .iter()
                    .filter(|r| r.spacing == dx)
                    .filter_map(|r| Some((r.dt?, value(r)?)))
                    .collect();
                fit("dt", Some(dx), pts);
            }
        }
    }
    out
}

fn write_csv(path: &Path, rows: &[Row], columns: &[String]) -> Result<()> {
    let mut csv = format!("group,spacing,dt,particles,steps,wall_seconds,status,{}\n", columns.join(","));
    for r in rows {
        let dt = r.dt.map_or_else(|| "adaptive".to_string(), |d| format!("{d:e}"));
        write!(
            csv,
            "\"{}\",{:e},{dt},{},{},{:.6},{}",
            r.group.replace('"', "\"\""),
            r.spacing,
            r.particles,
            r.steps,
            r.wall_seconds,
            r.status
        )?;
        for c in columns {
            let v = r
                .errors
                .iter()
                .find(|(name, _)| name == c)
                .map_or(String::new(), |e| format!("{:.6e}", e.1));
            write!(csv, ",{v}")?;
        }
        csv.push('\n');
    }
    std::fs::write(path, csv).with_context(|| format!("{}: cannot write", path.display()))
}

fn write_json(path: &Path, case: &Path, rows: &[Row], orders: &[Order]) -> Result<()> {
    let runs: Vec<Value> = rows
        .iter()
        .map(|r| {
            let mut row = json!({
                "group": r.group, "spacing": r.spacing, "dt": r.dt, "particles": r.particles,
                "steps": r.steps, "wall_seconds": r.wall_seconds, "status": r.status,
            });
            for (c, v) in &r.errors {
                row[c] = json!(v);
            }
            row
        })
        .collect();
    let orders: Vec<Value> = orders
        .iter()
        .map(|o| json!({"group": o.group, "column": o.column, "over": o.over, "at": o.at, "order": o.order, "runs": o.runs}))
        .collect();
    let doc = json!({"case": case.display().to_string(), "runs": runs, "orders": orders});
    std::fs::write(path, serde_json::to_string_pretty(&doc)?).with_context(|| format!("{}: cannot write", path.display()))
}

/// Registers a system sans-serif font for the plot's text, if one is found.
pub fn register_font() -> bool {
    const FONTS: [&str; 3] = [
        "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
        "/usr/share/fonts/TTF/DejaVuSans.ttf",
        "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    ];
    FONTS.iter().find_map(|p| std::fs::read(p).ok()).is_some_and(|bytes| {
        plotters::style::register_font(
            "sans-serif",
            plotters::style::FontStyle::Normal,
            Box::leak(bytes.into_boxed_slice()),
        )
        .is_ok()
    })
}

/// Error (the last column) against wall time, log-log, one curve per group and time step;
/// axis labels and a legend where a system font is found, the bare curves otherwise.
fn plot(path: &Path, rows: &[Row], column: &str) -> Result<()> {
    use plotters::prelude::*;
    let mut curves: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
    for r in rows.iter().filter(|r| r.status == "ok") {
        let Some(&(_, e)) = r.errors.iter().find(|(c, _)| c == column) else {
            continue;
        };
        let label = match r.dt {
            Some(dt) => format!("{} dt={dt:e}", r.group),
            None => r.group.clone(),
        };
        match curves.iter_mut().find(|c| c.0 == label) {
            Some(c) => c.1.push((r.wall_seconds, e)),
            None => curves.push((label, vec![(r.wall_seconds, e)])),
        }
    }
    let points: Vec<(f64, f64)> = curves
        .iter()
        .flat_map(|c| c.1.iter().copied())
        .filter(|p| p.0 > 0.0 && p.1 > 0.0)
        .collect();
    if points.is_empty() {
        return Ok(());
    }
    let span = |v: Vec<f64>| {
        let (lo, hi) = v.iter().fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
        (lo / 1.5)..(hi * 1.5)
    };
    let xs = span(points.iter().map(|p| p.0).collect());
    let ys = span(points.iter().map(|p| p.1).collect());
    let text = register_font();
    let root = BitMapBackend::new(path, (800, 600)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut builder = ChartBuilder::on(&root);
    builder.margin(20);
    if text {
        builder
            .caption(format!("{column} against wall time"), ("sans-serif", 22))
            .x_label_area_size(45)
            .y_label_area_size(70);
    }
    let mut chart = builder.build_cartesian_2d(xs.log_scale(), ys.log_scale())?;
    let mut mesh = chart.configure_mesh();
    mesh.light_line_style(WHITE);
    if text {
        mesh.x_desc("wall time (s)")
            .y_desc(column)
            .x_label_formatter(&|x| format!("{x:.1e}"))
            .y_label_formatter(&|y| format!("{y:.1e}"));
    } else {
        mesh.x_labels(0).y_labels(0);
    }
    mesh.draw()?;
    for (i, (label, pts)) in curves.iter().enumerate() {
        let color = Palette99::pick(i).to_rgba();
        let mut pts = pts.clone();
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        let series = chart.draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))?;
        if text {
            series
                .label(label.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
        }
        chart.draw_series(pts.iter().map(|&p| Circle::new(p, 4, color.filled())))?;
    }
    if text {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()?;
    }
    root.present()?;
    Ok(())
}

/// Runs the study; false if any run went unstable.
pub fn run(args: Args) -> Result<bool> {
    let name = stem(&args.case);
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| Path::new("out").join(format!("{name}_convergence")));
    std::fs::create_dir_all(&out).with_context(|| format!("{}: cannot create the output folder", out.display()))?;
    let groups: Vec<(String, Vec<String>)> = match &args.compare {
        None => vec![(name.clone(), Vec::new())],
        Some(spec) => {
            let Some((key, values)) = spec.split_once('=') else {
                bail!("--compare {spec}: expected KEY=V1,V2,...");
            };
            split_values(values)
                .into_iter()
                .map(|v| (format!("{key}={v}"), vec![format!("{key}={v}")]))
                .collect()
        }
    };
    let dts: Vec<Option<f64>> = if args.dts.is_empty() {
        vec![None]
    } else {
        args.dts.iter().map(|&d| Some(d)).collect()
    };
    let mut rows = Vec::new();
    for (group, extra) in &groups {
        let spacings = if args.spacings.is_empty() {
            default_spacings(&args, extra)?
        } else {
            args.spacings.clone()
        };
        for &dt in &dts {
            for &dx in &spacings {
                let mut set = args.set.clone();
                set.extend_from_slice(extra);
                set.push(format!("particles.spacing={dx}"));
                if let Some(dt) = dt {
                    set.push(format!("time.dt={dt}"));
                }
                let case = load_case(&args.case, &set)?;
                let mut sim = AnySimulation::new(&case, &name).map_err(|e| anyhow::anyhow!("{}: {e}", args.case.display()))?;
                sim.run(f64::INFINITY, None, |_| true);
                let summary = sim.summary();
                let value = serde_json::to_value(&summary)?;
                let row = Row {
                    group: group.clone(),
                    spacing: dx,
                    dt,
                    particles: summary.particles.fluid + summary.particles.wall,
                    steps: summary.steps,
                    wall_seconds: summary.wall_seconds,
                    status: summary.status.clone(),
                    errors: error_columns(&value),
                };
                if !args.quiet {
                    let errs: Vec<String> = row.errors.iter().map(|(c, v)| format!("{c} {v:.3e}")).collect();
                    eprintln!(
                        "{group}: dx {dx:e}, dt {}: {} particles, {} steps, {:.2} s, {}: {}",
                        dt.map_or("adaptive".into(), |d| format!("{d:e}")),
                        row.particles,
                        row.steps,
                        row.wall_seconds,
                        row.status,
                        errs.join(", ")
                    );
                }
                rows.push(row);
            }
        }
    }
    let mut columns: Vec<String> = Vec::new();
    for (c, _) in rows.iter().flat_map(|r| &r.errors) {
        if !columns.contains(c) {
            columns.push(c.clone());
        }
    }
    let orders = orders(&rows, &columns);
    if !args.quiet {
        for o in &orders {
            let at = o.at.map_or(String::new(), |v| {
                format!(" at {} {v:e}", if o.over == "dt" { "spacing" } else { "dt" })
            });
            eprintln!(
                "{}: {} observed order in {}{at}: {:.2} ({} runs)",
                o.group, o.column, o.over, o.order, o.runs
            );
        }
    }
    write_csv(&out.join("convergence.csv"), &rows, &columns)?;
    write_json(&out.join("convergence.json"), &args.case, &rows, &orders)?;
    if let Some(last) = columns.last() {
        plot(&out.join("convergence.png"), &rows, last)?;
    }
    if !args.quiet {
        eprintln!("wrote {}", out.display());
    }
    Ok(rows.iter().all(|r| r.status == "ok"))
}
