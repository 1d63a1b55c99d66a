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

/// Runs a case to its end and returns the simulation.
pub fn run(case: &Case) -> AnySimulation {
    let mut sim = AnySimulation::new(case, "test").unwrap();
    sim.run(f64::INFINITY, None, |_| true);
    assert_eq!(sim.summary().status, "ok", "{:?}", sim.summary().diagnosis);
    sim
}
