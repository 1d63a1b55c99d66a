//! The `sph` command end to end.

mod common;

use common::{sph, tmp};

#[test]
fn run_writes_summary_and_profiles() {
    let out = tmp("run");
    let status = sph()
        .args([
            "run",
            "cases/poiseuille.toml",
            "--quiet",
            "--set",
            "particles.spacing=0.05",
            "--set",
            "time.t_end=0.3",
            "--set",
            "reference.times=[0.15, 0.3]",
            "--out",
        ])
        .arg(&out)
        .status()
        .unwrap();
    assert!(status.success());
    let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for key in [
        "case",
        "dimension",
        "particles",
        "steps",
        "t_end",
        "wall_seconds",
        "status",
        "passes",
        "interactions",
        "errors",
    ] {
        assert!(s.get(key).is_some(), "summary.json lacks {key}");
    }
    assert_eq!(s["status"], "ok");
    assert_eq!(s["case"], "poiseuille");
    assert_eq!(s["particles"]["fluid"], 20 * 12);
    assert_eq!(s["errors"].as_array().unwrap().len(), 2);
    assert_eq!(s["errors"][0]["field"], "u");
    let passes: Vec<&str> = s["passes"].as_array().unwrap().iter().map(|p| p.as_str().unwrap()).collect();
    assert!(passes.contains(&"body_force") && !passes.contains(&"gravity") && !passes.contains(&"lennard_jones"));
    let profile = std::fs::read_to_string(out.join("profile_t0.3.csv")).unwrap();
    assert!(profile.starts_with("y,u_sph,u_exact"));
    assert_eq!(profile.lines().count(), 21);
    assert!(out.join("particles.csv").exists() && out.join("case.toml").exists());
}

#[test]
fn bare_case_argument_runs_and_max_steps_stops() {
    let out = tmp("bare");
    let status = sph()
        .args(["cases/couette.toml", "--quiet", "--max-steps", "5", "--out"])
        .arg(&out)
        .status()
        .unwrap();
    assert!(status.success());
    let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["steps"], 5);
    let passes = s["passes"].to_string();
    assert!(
        !passes.contains("body_force") && !passes.contains("gravity") && !passes.contains("lennard_jones"),
        "{passes}"
    );
}

#[test]
fn bad_input_fails_naming_file_and_key() {
    let out = sph()
        .args(["run", "cases/couette.toml", "--set", "particles.spacing=-1", "--max-steps", "1"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("cases/couette.toml") && err.contains("particles.spacing") && err.contains("-1"),
        "{err}"
    );

    let out = sph()
        .args(["run", "cases/couette.toml", "--set", "walls.colour=2"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("walls.colour") && err.contains("colour"), "{err}");

    let out = sph().args(["run", "cases/missing.toml"]).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("cases/missing.toml"));

    let out = sph().args(["run", "cases/couette.toml", "--set", "nonsense"]).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("KEY=VALUE"));
}

#[cfg(not(feature = "hdf5"))]
#[test]
fn snapshots_are_refused_without_hdf5() {
    let out = sph()
        .args([
            "run",
            "cases/couette.toml",
            "--max-steps",
            "1",
            "--set",
            "output.snapshot_interval=1.0",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("cases/couette.toml") && err.contains("output") && err.contains("HDF5"),
        "{err}"
    );
}
