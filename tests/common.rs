//! Helpers shared by the integration tests.
#![allow(dead_code)]

use sph_core::{AnySimulation, Case};

/// Reads a case from `cases/` with overrides.
pub fn case(file: &str, overrides: &[(&str, &str)]) -> Case {
    let path = format!("{}/../../cases/{file}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    let overrides: Vec<(String, String)> = overrides.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
    Case::from_toml(&text, &overrides).unwrap()
}

/// Overrides that make the channel of `cases/poiseuille.toml` (`plates`) or
/// `cases/couette.toml` (`lower_plate`, `upper_plate`) `length` long along x, and as deep along
/// z in 3D.
pub fn channel_box(dimension: usize, length: f64, boundaries: &[&str]) -> Vec<(String, String)> {
    let (lo, hi) = match dimension {
        3 => ("[0.0, 0.0, 0.0]".to_string(), format!("[{length:?}, 1.0, {length:?}]")),
        _ => ("[0.0, 0.0]".to_string(), format!("[{length:?}, 1.0]")),
    };
    let mut o = vec![("dimension".to_string(), dimension.to_string())];
    for table in ["domain".to_string(), "blocks.fluid".to_string()]
        .into_iter()
        .chain(boundaries.iter().map(|b| format!("boundaries.{b}")))
    {
        o.push((format!("{table}.min"), lo.clone()));
        o.push((format!("{table}.max"), hi.clone()));
    }
    if dimension == 3 {
        o.push(("domain.periodic".into(), "[true, false, true]".into()));
    }
    o
}

/// Reads a case from `cases/` with owned overrides.
pub fn case_with(file: &str, overrides: &[(String, String)]) -> Case {
    let o: Vec<(&str, &str)> = overrides.iter().map(|(k, v)| (k.as_str(), v.as_str())).collect();
    case(file, &o)
}

/// Runs a case to its end and returns the simulation.
pub fn run(case: &Case) -> AnySimulation {
    let mut sim = AnySimulation::new(case, "test").unwrap();
    sim.run(f64::INFINITY, None, |_| true);
    assert_eq!(sim.summary().status, sph_core::report::Status::Ok, "{:?}", sim.summary().diagnosis);
    sim
}

/// The summary at the end of `steps` steps of `case` on `threads` threads; where `split` is
/// given, the run stops at that step, its checkpoint is resumed in a fresh simulation, and it
/// goes on from there.
pub fn run_split(case: &Case, steps: u64, threads: usize, split: Option<u64>) -> sph_core::report::Summary {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let mut sim = AnySimulation::new(case, "x").unwrap();
        if let Some(k) = split {
            sim.run(f64::INFINITY, Some(k), |_| true);
            let text = sph_core::checkpoint::case_text(case).unwrap();
            let bytes = sim.checkpoint(&text).to_bytes();
            sim = AnySimulation::new(case, "x").unwrap();
            sim.resume(case, sph_core::Checkpoint::from_bytes(&bytes).unwrap()).unwrap();
            sim.run(f64::INFINITY, Some(steps - k), |_| true);
        } else {
            sim.run(f64::INFINITY, Some(steps), |_| true);
        }
        sim.summary()
    })
}
