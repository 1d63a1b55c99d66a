//! The case format: overrides, and errors that name the key.

mod common;

use sph_core::{AnySimulation, Case, Error};

fn text() -> String {
    std::fs::read_to_string(format!("{}/../../cases/couette.toml", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

fn err(text: &str, overrides: &[(&str, &str)]) -> String {
    let o: Vec<(String, String)> = overrides.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
    match Case::from_toml(text, &o).and_then(|c| AnySimulation::new(&c, "x").map(|_| ())) {
        Ok(()) => panic!("accepted"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn overrides_set_nested_keys_and_switch_models() {
    let o = vec![
        ("particles.spacing".to_string(), "0.05".to_string()),
        ("walls.model".to_string(), "mirror".to_string()),
    ];
    let c = Case::from_toml(&text(), &o).unwrap();
    assert_eq!(c.particles.spacing, 0.05);
    assert!(matches!(c.walls, sph_core::config::Walls::Mirror { .. }));
}

#[test]
fn unknown_keys_are_named() {
    let e = err(&format!("{}\n[extra]\nfoo = 1\n", text()), &[]);
    assert!(e.contains("extra"), "{e}");
    let e = err(&text().replace("spacing = 0.02", "spacing = 0.02\nspaceing = 1"), &[]);
    assert!(e.contains("spaceing") && e.contains("line"), "{e}");
    let e = err(&text(), &[("particles.spaceing", "0.1")]);
    assert!(e.contains("particles.spaceing") && e.contains("spaceing"), "{e}");
}

#[test]
fn wrong_types_and_missing_keys_are_named() {
    let e = err(&text().replace("spacing = 0.02", "spacing = \"fine\""), &[]);
    assert!(e.contains("spacing") && e.contains("line"), "{e}");
    let e = err(&text().replace("t_end = 75.0", ""), &[]);
    assert!(e.contains("t_end"), "{e}");
}

#[test]
fn bad_values_name_key_and_value() {
    for (key, value, needle) in [
        ("particles.spacing", "-0.02", "particles.spacing = -0.02"),
        ("particles.spacing", "0.03", "whole number"),
        ("time.t_end", "nan", "time.t_end"),
        ("fluid.density", "0.0", "fluid.density"),
        ("time.dt", "0.01", "acoustic"),
        ("reference.times", "[100.0]", "reference.times"),
        ("particles.smoothing_ratio", "0.5", "smoothing_ratio"),
        ("geometry.length", "0.05", "geometry.length"),
        ("averaging.cell_size", "1e-9", "averaging.cell_size"),
        ("particles.spacing", "1e-7", "memory"),
        ("output.snapshot_interval", "-1.0", "output.snapshot_interval = -1"),
        ("output.fields", "[\"rho\", \"rho\"]", "output.fields"),
        ("output.fields", "[\"colour\"]", "colour"),
    ] {
        let e = err(&text(), &[(key, value)]);
        assert!(e.contains(needle), "{key}={value}: {e}");
    }
    let e = err(&text(), &[("fluid.sound_speed", "10.0")]);
    assert!(e.contains("not both"), "{e}");
}

#[test]
fn an_unstable_dt_can_be_allowed_explicitly() {
    let o = vec![
        ("time.dt".to_string(), "0.01".to_string()),
        ("time.allow_unstable_dt".to_string(), "true".to_string()),
    ];
    assert!(AnySimulation::new(&Case::from_toml(&text(), &o).unwrap(), "x").is_ok());
}

#[test]
fn malformed_toml_is_a_parse_error_with_a_line() {
    match Case::from_toml("[fluid\ndensity = 1", &[]) {
        Err(Error::Parse(m)) => assert!(m.contains("line 1"), "{m}"),
        other => panic!("{:?}", other.err()),
    }
}
