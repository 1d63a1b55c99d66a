//! Scenes shared by the benchmarks, built from the cases with overrides.
#![allow(dead_code)]

use sph_core::Case;

/// About 1e4, 1e5 and 1e6 particles.
pub const SIZES: [(&str, usize); 3] = [("1e4", 10_000), ("1e5", 100_000), ("1e6", 1_000_000)];

/// Poiseuille spacing (L/500): the channel holds 500 particles across.
pub const POISEUILLE_SPACING: f64 = 0.002;

/// Reads `cases/<file>` with overrides.
pub fn case(file: &str, overrides: &[(&str, String)]) -> Case {
    let path = format!("{}/../../cases/{file}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    let overrides: Vec<(String, String)> = overrides.iter().map(|(k, v)| (k.to_string(), v.clone())).collect();
    Case::from_toml(&text, &overrides).unwrap()
}

/// Poiseuille flow with about `n` fluid particles: 500 across the channel, n / 500 along it.
pub fn poiseuille(n: usize, extra: &[(&str, String)]) -> Case {
    let length = format!("[{:?}, 1.0]", n as f64 / 500.0 * POISEUILLE_SPACING);
    let mut o = vec![
        ("particles.spacing", POISEUILLE_SPACING.to_string()),
        ("domain.max", length.clone()),
        ("blocks.fluid.max", length.clone()),
        ("boundaries.plates.max", length),
    ];
    o.extend_from_slice(extra);
    case("poiseuille.toml", &o)
}

/// The dam break with about `n` fluid particles (a column of m × 2m at spacing a/m), if
/// `cases/dam_break.toml` exists.
pub fn dam_break(n: usize) -> Option<Case> {
    let path = format!("{}/../../cases/dam_break.toml", env!("CARGO_MANIFEST_DIR"));
    let table: toml::Table = std::fs::read_to_string(path).ok()?.parse().unwrap();
    let a = table["blocks"]["column"]["max"][0].as_float().unwrap();
    let m = (n as f64 / 2.0).sqrt().round();
    Some(case("dam_break.toml", &[("particles.spacing", (a / m).to_string())]))
}
