//! Helpers of the command's end-to-end tests.

use std::path::PathBuf;
use std::process::Command;

/// The `sph` binary, run from the repository root.
pub fn sph() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_sph"));
    c.current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."));
    c
}

/// An empty temporary folder name for test `name`.
pub fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sph-cli-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// `--set` arguments that make `cases/poiseuille.toml` a coarse channel: L/10, 12 spacings long.
#[allow(dead_code)]
pub const POISEUILLE_L10: [&str; 8] = [
    "--set",
    "particles.spacing=0.1",
    "--set",
    "domain.max=[1.2, 1.0]",
    "--set",
    "blocks.fluid.max=[1.2, 1.0]",
    "--set",
    "boundaries.plates.max=[1.2, 1.0]",
];
