//! The `sph` command: runs TOML-described SPH cases and writes their reports.

mod convergence;
mod output;
mod stability;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use sph_core::config::parse_assignment;
use sph_core::{AnySimulation, Case};

#[derive(Parser)]
#[command(name = "sph", version, about = "Weakly-compressible SPH solver")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a case (also: `sph CASE.toml`).
    Run(RunArgs),
    /// Run a case at several resolutions: errors against wall time, observed order, plot.
    Convergence(convergence::Args),
    /// Bisect the largest stable time.cfl per integrator and wall treatment.
    Stability(stability::Args),
}

#[derive(clap::Args)]
struct RunArgs {
    /// The case file.
    case: PathBuf,
    /// Output folder (default: out/<case file stem>/).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Override a key of the case by its dotted path, the value in TOML syntax
    /// (e.g. --set particles.spacing=0.02); repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Stop after N steps.
    #[arg(long)]
    max_steps: Option<u64>,
    /// Print nothing but errors.
    #[arg(long)]
    quiet: bool,
}

/// Reads and checks a case file with overrides; errors name the file.
pub fn load_case(path: &Path, set: &[String]) -> Result<Case> {
    let text = std::fs::read_to_string(path).with_context(|| format!("{}: cannot read the case file", path.display()))?;
    let overrides = set
        .iter()
        .map(|s| parse_assignment(s))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    Case::from_toml(&text, &overrides).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
}

fn stem(path: &Path) -> String {
    path.file_stem().map_or_else(|| "case".into(), |s| s.to_string_lossy().into_owned())
}

fn run(args: RunArgs) -> Result<bool> {
    let case = load_case(&args.case, &args.set)?;
    let name = stem(&args.case);
    let out = args.out.clone().unwrap_or_else(|| Path::new("out").join(&name));
    std::fs::create_dir_all(&out).with_context(|| format!("{}: cannot create the output folder", out.display()))?;
    let mut sim = AnySimulation::new(&case, &name).map_err(|e| anyhow::anyhow!("{}: {e}", args.case.display()))?;
    let summary = sim.summary();
    if !args.quiet {
        eprintln!(
            "{}: {} fluid + {} wall particles, {}D, walls {}, {}, t_end {} s",
            summary.case,
            summary.particles.fluid,
            summary.particles.wall,
            summary.dimension,
            summary.walls,
            summary.integrator,
            summary.t_end
        );
    }
    let quiet = args.quiet;
    let mut last_print = std::time::Instant::now();
    let t_end = sim.t_end();
    sim.run(f64::INFINITY, args.max_steps, |s| {
        if !quiet && last_print.elapsed().as_secs_f64() > 5.0 {
            let (t, steps) = (s.time(), s.steps());
            eprintln!("  t = {t:.4e} s ({:.0} %), {steps} steps", 100.0 * t / t_end);
            last_print = std::time::Instant::now();
        }
        true
    });
    let summary = sim.summary();
    if !quiet {
        for e in &summary.errors {
            eprintln!(
                "  t = {:.4e} s: {} l2_rel {:.3e}, linf_rel {:.3e}",
                e.time, e.field, e.l2_rel, e.linf_rel
            );
        }
    }
    output::write_all(&out, &case, &sim, &summary)?;
    if !quiet {
        eprintln!(
            "{}: {} after {} steps, t = {:.4e} s, {:.2} s wall, {:.3e} particle-steps/s; wrote {}",
            summary.case,
            summary.status,
            summary.steps,
            summary.time,
            summary.wall_seconds,
            summary.particle_steps_per_second,
            out.display()
        );
    }
    if let Some(d) = &summary.diagnosis {
        eprintln!("error: {}: {d}", args.case.display());
        return Ok(false);
    }
    Ok(true)
}

fn main() -> ExitCode {
    // `sph CASE.toml ...` is `sph run CASE.toml ...`
    let mut argv: Vec<String> = std::env::args().collect();
    if argv.len() > 1 && !argv[1].starts_with('-') && !["run", "convergence", "stability", "help"].contains(&argv[1].as_str()) {
        argv.insert(1, "run".into());
    }
    let cli = Cli::parse_from(argv);
    let result = match cli.command {
        Command::Run(args) => run(args),
        Command::Convergence(args) => convergence::run(args),
        Command::Stability(args) => stability::run(args),
    };
    match result {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::from(2),
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
