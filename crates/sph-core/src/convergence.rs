//! Convergence studies: one case at several spacings (and fixed time steps), each run's errors
//! against the case's reference beside its wall time, and the observed orders of convergence.
//!
//! The runs are plain [`AnySimulation`] runs; the error columns are those of the summary:
//! `l2_rel_t<time>` per entry of `errors` and, where the case has an experimental reference,
//! `rms_<name>` per entry of `reference_errors`. The observed order p is the least-squares slope
//! of ln e against ln Δx (or ln dt): e ∝ Δx^p.
//!
//! `sph convergence` and `sph_py.convergence` run a [`Study`] with [`run_study`] and write its
//! [`StudyResult`] as `convergence.csv` and `convergence.json`.

use std::fmt::{self, Write as _};
use std::path::{Path, PathBuf};

use serde_json::{Value, json};

use crate::config::case_name;
use crate::{AnySimulation, Case, Error, Summary};

/// A set of overrides that the whole ladder is run with: one curve of the study.
#[derive(Clone, Debug, PartialEq)]
pub struct Group {
    /// The group's name in the rows (`KEY=VALUE` for a compared key).
    pub name: String,
    /// (dotted key, TOML value) pairs, applied after the study's overrides.
    pub overrides: Vec<(String, String)>,
}

/// What to run.
#[derive(Clone, Debug, Default)]
pub struct Study {
    /// The case file.
    pub case: PathBuf,
    /// Particle spacings; empty: the default ladder (see [`default_spacings`]).
    pub spacings: Vec<f64>,
    /// Fixed time steps to run each spacing with; empty: the case's rule.
    pub dts: Vec<f64>,
    /// (dotted key, TOML value) overrides for every run, as `sph run --set`.
    pub overrides: Vec<(String, String)>,
    /// The groups; empty: one, named after the case file's stem, without overrides.
    pub groups: Vec<Group>,
}

/// Why a study could not run.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// A run's case does not read, parse, check or build; the message does not name the file.
    #[error(transparent)]
    Case(#[from] Error),
    /// No spacings were given and the case builds at no coarser spacing than its own.
    #[error("no coarser spacings found that the geometry holds a whole number of times")]
    NoLadder,
    /// The progress callback asked to stop.
    #[error("stopped")]
    Stopped,
}

/// One run of a study.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    pub group: String,
    pub spacing: f64,
    /// The fixed time step, or None for the case's (adaptive) rule.
    pub dt: Option<f64>,
    /// Fluid and wall particles.
    pub particles: usize,
    pub steps: u64,
    pub wall_seconds: f64,
    /// The summary's status: "ok", or what went wrong.
    pub status: String,
    /// (column, error) in the order the summary lists them.
    pub errors: Vec<(String, f64)>,
}

/// An observed order of convergence: the slope p of ln e against ln Δx (or ln dt).
#[derive(Clone, Debug, PartialEq)]
pub struct Order {
    pub group: String,
    /// The error column.
    pub column: String,
    /// "spacing" or "dt".
    pub over: &'static str,
    /// The value of the other parameter (dt, or spacing), if fixed.
    pub at: Option<f64>,
    pub order: f64,
    /// The runs fitted.
    pub runs: usize,
}

/// A study's runs and observed orders.
#[derive(Clone, Debug, PartialEq)]
pub struct StudyResult {
    /// The case file, as the study named it.
    pub case: PathBuf,
    pub rows: Vec<Row>,
    /// Every row's error columns, in the order they first appear.
    pub columns: Vec<String>,
    pub orders: Vec<Order>,
}

/// Splits `a,b,c` at commas outside brackets, braces and quotes.
pub fn split_values(s: &str) -> Vec<String> {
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

/// The groups of `KEY=V1,V2,...` (values split by [`split_values`]), one per value, each named
/// `KEY=V`; None without a `=` or a key.
pub fn compare_groups(spec: &str) -> Option<Vec<Group>> {
    let (key, values) = spec.split_once('=')?;
    let key = key.trim();
    if key.is_empty() {
        return None;
    }
    Some(
        split_values(values)
            .into_iter()
            .map(|v| Group {
                name: format!("{key}={v}"),
                overrides: vec![(key.to_string(), v)],
            })
            .collect(),
    )
}

/// The error columns of a summary: `l2_rel_t<time>` per reference time, `rms_<name>` per
/// experimental measure; values that are not finite are left out.
pub fn error_columns(summary: &Summary) -> Vec<(String, f64)> {
    let l2 = summary.errors.iter().map(|e| (format!("l2_rel_t{}", e.time), e.l2_rel));
    let rms = summary.reference_errors.iter().map(|e| (format!("rms_{}", e.name), e.rms));
    l2.chain(rms).filter(|(_, v)| v.is_finite()).collect()
}

/// The case file at `path` with `overrides`, then `extra`.
fn load(path: &Path, overrides: &[(String, String)], extra: &[(String, String)]) -> Result<Case, Error> {
    Case::from_file(path, &[overrides, extra].concat())
}

/// Whether the case builds at spacing `dx` (its geometry holds a whole number of spacings).
pub fn builds(study: &Study, extra: &[(String, String)], dx: f64) -> bool {
    let spacing = [("particles.spacing".to_string(), dx.to_string())];
    load(&study.case, &study.overrides, &[extra, &spacing].concat()).is_ok_and(|case| AnySimulation::new(&case, "probe").is_ok())
}

/// The default ladder, coarsest first: f₂·Δx₀, f₁·Δx₀, Δx₀, with Δx₀ the case's spacing, f₁ the
/// smallest whole factor ≥ 2 (up to 16) at which the case builds with the group's overrides
/// `extra`, and f₂ the smallest whole factor from 2f₁ to 8f₁ that builds.
pub fn default_spacings(study: &Study, extra: &[(String, String)]) -> Result<Vec<f64>, StudyError> {
    let dx0 = load(&study.case, &study.overrides, &[])?.particles.spacing;
    let first = (2..=16).find(|&f| builds(study, extra, f as f64 * dx0));
    let second = first.and_then(|f1| (2 * f1..=8 * f1).find(|&f| builds(study, extra, f as f64 * dx0)));
    match (first, second) {
        (Some(f1), Some(f2)) => Ok(vec![f2 as f64 * dx0, f1 as f64 * dx0, dx0]),
        _ => Err(StudyError::NoLadder),
    }
}

/// The least-squares slope of ln y against ln x over the points with x > 0 and finite y > 0:
/// Σ(ln x − m_x)(ln y − m_y) / Σ(ln x − m_x)²; None for fewer than two such points or one x.
pub fn log_slope(points: &[(f64, f64)]) -> Option<f64> {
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

/// The observed orders of the rows with status "ok": per group and column, over spacing at
/// each dt (fixed or adaptive), and over dt at each spacing run with fixed steps.
pub fn orders(rows: &[Row], columns: &[String]) -> Vec<Order> {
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

/// Runs every group's ladder at every dt (dt outermost within a group, spacings in order),
/// calling `on_row` after each run (false stops the study: [`StudyError::Stopped`]), then fits
/// the orders.
pub fn run_study(study: &Study, mut on_row: impl FnMut(&Row) -> bool) -> Result<StudyResult, StudyError> {
    let name = case_name(&study.case);
    let groups = match study.groups.is_empty() {
        true => vec![Group {
            name: name.clone(),
            overrides: Vec::new(),
        }],
        false => study.groups.clone(),
    };
    let dts: Vec<Option<f64>> = match study.dts.is_empty() {
        true => vec![None],
        false => study.dts.iter().map(|&d| Some(d)).collect(),
    };
    let mut rows = Vec::new();
    for group in &groups {
        let spacings = match study.spacings.is_empty() {
            true => default_spacings(study, &group.overrides)?,
            false => study.spacings.clone(),
        };
        for &dt in &dts {
            for &dx in &spacings {
                let mut extra = group.overrides.clone();
                extra.push(("particles.spacing".into(), dx.to_string()));
                if let Some(dt) = dt {
                    extra.push(("time.dt".into(), dt.to_string()));
                }
                let case = load(&study.case, &study.overrides, &extra)?;
                let mut sim = AnySimulation::new(&case, &name)?;
                sim.run(f64::INFINITY, None, |_| true);
                let summary = sim.summary();
                let row = Row {
                    group: group.name.clone(),
                    spacing: dx,
                    dt,
                    particles: summary.particles.fluid + summary.particles.wall,
                    steps: summary.steps,
                    wall_seconds: summary.wall_seconds,
                    errors: error_columns(&summary),
                    status: summary.status.name().to_string(),
                };
                if !on_row(&row) {
                    return Err(StudyError::Stopped);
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
    Ok(StudyResult {
        case: study.case.clone(),
        rows,
        columns,
        orders,
    })
}

fn dt_text(dt: Option<f64>) -> String {
    dt.map_or_else(|| "adaptive".to_string(), |d| format!("{d:e}"))
}

/// The progress line of a run: `GROUP: dx DX, dt DT: N particles, S steps, W s, STATUS: errors`.
impl fmt::Display for Row {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let errs: Vec<String> = self.errors.iter().map(|(c, v)| format!("{c} {v:.3e}")).collect();
        write!(
            f,
            "{}: dx {:e}, dt {}: {} particles, {} steps, {:.2} s, {}: {}",
            self.group,
            self.spacing,
            dt_text(self.dt),
            self.particles,
            self.steps,
            self.wall_seconds,
            self.status,
            errs.join(", ")
        )
    }
}

/// `GROUP: COLUMN observed order in OVER [at OTHER V]: P (N runs)`.
impl fmt::Display for Order {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let at = self.at.map_or(String::new(), |v| {
            format!(" at {} {v:e}", if self.over == "dt" { "spacing" } else { "dt" })
        });
        write!(
            f,
            "{}: {} observed order in {}{at}: {:.2} ({} runs)",
            self.group, self.column, self.over, self.order, self.runs
        )
    }
}

impl StudyResult {
    /// Whether every run ended with status "ok".
    pub fn ok(&self) -> bool {
        self.rows.iter().all(|r| r.status == "ok")
    }

    /// convergence.csv: `group,spacing,dt,particles,steps,wall_seconds,status` and the error
    /// columns, one line per run (dt "adaptive" for the case's rule, an empty cell for an error
    /// the run lacks).
    pub fn csv(&self) -> String {
        let mut csv = format!("group,spacing,dt,particles,steps,wall_seconds,status,{}\n", self.columns.join(","));
        for r in &self.rows {
            let _ = write!(
                csv,
                "\"{}\",{:e},{},{},{},{:.6},{}",
                r.group.replace('"', "\"\""),
                r.spacing,
                dt_text(r.dt),
                r.particles,
                r.steps,
                r.wall_seconds,
                r.status
            );
            for c in &self.columns {
                let v = r
                    .errors
                    .iter()
                    .find(|(name, _)| name == c)
                    .map_or(String::new(), |e| format!("{:.6e}", e.1));
                let _ = write!(csv, ",{v}");
            }
            csv.push('\n');
        }
        csv
    }

    /// convergence.json: `{"case", "runs": [row with the CSV's keys, dt null for the case's
    /// rule], "orders": [{"group", "column", "over", "at", "order", "runs"}]}`.
    pub fn json(&self) -> Value {
        let runs: Vec<Value> = self
            .rows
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
        let orders: Vec<Value> = self
            .orders
            .iter()
            .map(|o| json!({"group": o.group, "column": o.column, "over": o.over, "at": o.at, "order": o.order, "runs": o.runs}))
            .collect();
        json!({"case": self.case.display().to_string(), "runs": runs, "orders": orders})
    }

    /// Writes [`StudyResult::csv`] to `path`.
    pub fn write_csv(&self, path: &Path) -> std::io::Result<()> {
        std::fs::write(path, self.csv())
    }

    /// Writes [`StudyResult::json`] to `path`, pretty-printed.
    pub fn write_json(&self, path: &Path) -> std::io::Result<()> {
        std::fs::write(path, serde_json::to_string_pretty(&self.json())?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(group: &str, spacing: f64, dt: Option<f64>, error: f64) -> Row {
        Row {
            group: group.into(),
            spacing,
            dt,
            particles: 10,
            steps: 5,
            wall_seconds: 0.25,
            status: "ok".into(),
            errors: vec![("l2_rel_t1".into(), error)],
        }
    }

    #[test]
    fn values_split_outside_brackets_and_quotes() {
        assert_eq!(split_values("a, b ,c"), ["a", "b", "c"]);
        assert_eq!(
            split_values("[1, 2],{ x = 1, y = 2 },'p,q'"),
            ["[1, 2]", "{ x = 1, y = 2 }", "'p,q'"]
        );
        let groups = compare_groups("time.integrator=predictor_corrector,rk4").unwrap();
        assert_eq!(groups[1].name, "time.integrator=rk4");
        assert_eq!(groups[1].overrides, [("time.integrator".to_string(), "rk4".to_string())]);
        assert_eq!(compare_groups("bad"), None);
    }

    #[test]
    fn the_slope_is_the_power_of_a_power_law() {
        let pts: Vec<(f64, f64)> = [0.1, 0.05, 0.025].iter().map(|&x| (x, 3.0 * x * x)).collect();
        assert!((log_slope(&pts).unwrap() - 2.0).abs() < 1e-12);
        // points without a positive, finite error are left out
        assert_eq!(log_slope(&[(0.1, 1.0), (0.05, 0.0), (0.02, f64::NAN)]), None);
        assert_eq!(log_slope(&[(0.1, 1.0), (0.1, 0.5)]), None);
    }

    #[test]
    fn orders_fit_each_dt_and_each_fixed_spacing() {
        let rows: Vec<Row> = [(0.2, 1e-3), (0.1, 1e-3), (0.2, 5e-4), (0.1, 5e-4)]
            .iter()
            .map(|&(dx, dt)| row("g", dx, Some(dt), dx * dx * (1.0 + dt)))
            .collect();
        let found = orders(&rows, &["l2_rel_t1".into()]);
        let over: Vec<(&str, Option<f64>, usize)> = found.iter().map(|o| (o.over, o.at, o.runs)).collect();
        assert_eq!(
            over,
            [
                ("spacing", Some(1e-3), 2),
                ("spacing", Some(5e-4), 2),
                ("dt", Some(0.1), 2),
                ("dt", Some(0.2), 2)
            ]
        );
        assert!((found[0].order - 2.0).abs() < 1e-12);
        // an unstable run is left out of the fit
        let mut rows = vec![row("g", 0.2, None, 0.04), row("g", 0.1, None, 0.01), row("g", 0.05, None, 1.0)];
        rows[2].status = "unstable".into();
        let found = orders(&rows, &["l2_rel_t1".into()]);
        assert_eq!((found.len(), found[0].runs, found[0].at), (1, 2, None));
        assert!((found[0].order - 2.0).abs() < 1e-12);
    }

    #[test]
    fn csv_json_and_progress_lines() {
        let mut second = row("a \"b\"", 0.05, None, 0.01);
        second.errors.push(("rms_front".into(), 0.5));
        let result = StudyResult {
            case: "cases/x.toml".into(),
            rows: vec![row("a \"b\"", 0.1, Some(1e-3), 0.04), second],
            columns: vec!["l2_rel_t1".into(), "rms_front".into()],
            orders: vec![],
        };
        assert_eq!(
            result.csv(),
            "group,spacing,dt,particles,steps,wall_seconds,status,l2_rel_t1,rms_front\n\
             \"a \"\"b\"\"\",1e-1,1e-3,10,5,0.250000,ok,4.000000e-2,\n\
             \"a \"\"b\"\"\",5e-2,adaptive,10,5,0.250000,ok,1.000000e-2,5.000000e-1\n"
        );
        let json = result.json();
        assert_eq!(json["case"], "cases/x.toml");
        assert_eq!(json["runs"][1]["dt"], Value::Null);
        assert_eq!(json["runs"][1]["rms_front"], 0.5);
        assert!(json["runs"][0].get("rms_front").is_none());
        assert_eq!(
            result.rows[1].to_string(),
            "a \"b\": dx 5e-2, dt adaptive: 10 particles, 5 steps, 0.25 s, ok: l2_rel_t1 1.000e-2, rms_front 5.000e-1"
        );
        let order = Order {
            group: "g".into(),
            column: "l2_rel_t1".into(),
            over: "dt",
            at: Some(0.1),
            order: 1.234,
            runs: 3,
        };
        assert_eq!(
            order.to_string(),
            "g: l2_rel_t1 observed order in dt at spacing 1e-1: 1.23 (3 runs)"
        );
    }
}
