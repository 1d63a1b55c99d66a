//! Files a run writes: summary.json, profiles and the final particle state as CSV.

use std::fmt::Write as _;
use std::fs::File;
use std::io::{BufWriter, Write as _};
use std::path::Path;

use crate::{AnySimulation, Case, Error, Result, Summary};

/// Writes `text` to `path`; the error names the path.
pub fn write(path: &Path, text: &str) -> Result<()> {
    std::fs::write(path, text).map_err(io_error(path))
}

/// The error of a failed write to `path`.
fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> Error + '_ {
    |source| Error::Io {
        path: path.display().to_string(),
        source,
    }
}

/// Writes summary.json, `case.toml` (the case as run), `profile_t<time>.csv` at each reference
/// time, `particles.csv` (final state), with a background grid its time-averaged profile, and
/// for a dam break `dam_break.csv` (front Z against T, height η against τ), and each probe's
/// `probes/NAME.csv`.
pub fn write_all(dir: &Path, case: &Case, sim: &AnySimulation, summary: &Summary) -> Result<()> {
    let json = serde_json::to_string_pretty(summary).expect("a summary has no map keys that JSON cannot hold");
    write(&dir.join("summary.json"), &json)?;
    write(&dir.join("case.toml"), &crate::checkpoint::case_text(case)?)?;
    for profile in sim.profiles() {
        let mut csv = String::from("y,u_sph,u_exact,particles,y_particles\n");
        for r in &profile.rows {
            let _ = writeln!(
                csv,
                "{:.9e},{:.9e},{:.9e},{},{:.9e}",
                r.y, r.u_sph, r.u_exact, r.particles, r.y_particles
            );
        }
        write(&dir.join(format!("profile_t{}.csv", profile.time)), &csv)?;
    }
    if let Some(rows) = sim.averaged_profile(true) {
        let mut csv = String::from("y,u,rho,p,particles_per_sample,y_particles\n");
        for r in rows {
            let _ = writeln!(
                csv,
                "{:.9e},{:.9e},{:.9e},{:.9e},{},{:.9e}",
                r.coord, r.u, r.rho, r.p, r.count, r.mean
            );
        }
        write(&dir.join("profile_time_average.csv"), &csv)?;
    }
    if let Some(series) = sim.reference_series() {
        write(&dir.join(format!("{}.csv", series.name)), &series.csv())?;
    }
    let probes = sim.probes();
    if !probes.is_empty() {
        let folder = dir.join("probes");
        std::fs::create_dir_all(&folder).map_err(io_error(&folder))?;
        for s in probes {
            write(&folder.join(format!("{}.csv", s.name)), &s.csv())?;
        }
    }
    particles_csv(&dir.join("particles.csv"), sim)
}

/// Writes the final particle state, a line per particle streamed to the file (a text of the
/// whole state would double the run's peak memory at the end).
fn particles_csv(path: &Path, sim: &AnySimulation) -> Result<()> {
    let f = sim.view().ordered();
    let d = f.dimension();
    let axes = ["x", "y", "z"];
    let names: Vec<String> = axes[..d]
        .iter()
        .map(|a| a.to_string())
        .chain(axes[..d].iter().map(|a| format!("v{a}")))
        .collect();
    let lines = || -> std::io::Result<()> {
        let mut csv = BufWriter::with_capacity(1 << 20, File::create(path)?);
        writeln!(csv, "{},rho,p,kind", names.join(","))?;
        for j in 0..f.len() {
            for k in 0..d {
                write!(csv, "{:.9e},", f.position(j, k))?;
            }
            for k in 0..d {
                write!(csv, "{:.9e},", f.velocity(j, k))?;
            }
            writeln!(csv, "{:.9e},{:.9e},{}", f.density(j), f.pressure(j), f.kind(j))?;
        }
        csv.flush()
    };
    lines().map_err(io_error(path))
}
