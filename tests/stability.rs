//! Stiff and extreme cases (`cases/stability/`), the stability monitors and the state checksum.

mod common;

use common::{case, run};

#[test]
fn the_state_checksum_does_not_depend_on_the_thread_count() {
    let c = case("dam_break.toml", &[("particles.spacing", "0.0057150"), ("time.t_end", "0.05")]);
    let checksum = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| run(&c).summary().state_checksum)
    };
    let one = checksum(1);
    assert_eq!(one.len(), 16);
    assert_eq!(one, checksum(2));
    // and it sees the state: a run one step shorter differs
    let mut sim = sph_core::AnySimulation::new(&c, "test").unwrap();
    sim.run(f64::INFINITY, Some(run(&c).steps() - 1), |_| true);
    assert_ne!(one, sim.summary().state_checksum);
}

#[test]
fn an_unstable_step_is_stopped_with_a_diagnosis_before_nan() {
    let c = case("stability/poiseuille_unstable.toml", &[]);
    let mut sim = sph_core::AnySimulation::new(&c, "test").unwrap();
    sim.run(f64::INFINITY, None, |_| true);
    let s = sim.summary();
    assert_eq!(s.status, "unstable");
    assert!(s.time < c.time.t_end, "stopped early: t = {}", s.time);
    assert!(matches!(s.monitor, Some("density" | "mach")), "{:?}", s.monitor);
    let d = s.diagnosis.unwrap();
    assert!(d.contains("exceeds the acoustic") && d.contains("fluid particle"), "{d}");
    let f = sim.fields();
    assert!(f.positions.iter().chain(&f.velocities).chain(&f.density).all(|x| x.is_finite()));
    // the kept state is within the bounds the monitors hold
    assert!(
        f.density
            .iter()
            .zip(&f.kind)
            .filter(|(_, k)| **k == 0)
            .all(|(r, _)| (r / 1000.0 - 1.0).abs() <= 0.1)
    );
    // warned only, the run goes on past the step that stopped it
    let stopped = s.steps;
    let warn = case("stability/poiseuille_unstable.toml", &[("monitors.action", "\"warn\"")]);
    let mut sim = sph_core::AnySimulation::new(&warn, "test").unwrap();
    sim.run(f64::INFINITY, None, |_| true);
    let s = sim.summary();
    assert!(!s.warnings.is_empty() && s.steps > stopped, "{s:?}");
}

#[test]
fn monitor_bounds_are_checked_and_named() {
    let text = std::fs::read_to_string(format!("{}/../../cases/couette.toml", env!("CARGO_MANIFEST_DIR"))).unwrap();
    let e = sph_core::Case::from_toml(&text, &[("monitors.mach".into(), "0".into())]).unwrap_err();
    assert!(e.to_string().contains("monitors.mach"), "{e}");
    let e = sph_core::Case::from_toml(&text, &[("monitors.mch".into(), "1".into())]).unwrap_err();
    assert!(e.to_string().contains("mch"), "{e}");
}

#[test]
fn a_very_viscous_couette_flow_is_stepped_by_the_viscous_limit() {
    let s = run(&case("stability/couette_viscous.toml", &[])).summary();
    assert_eq!(s.dt.limited_by, "viscous");
    assert_eq!(s.errors.len(), 2);
    for e in &s.errors {
        assert!(e.l2_rel < 0.02, "{:?}", s.errors);
    }
}
