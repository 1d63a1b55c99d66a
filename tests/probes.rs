//! Probes: the sensors a case places, what they read in the hydrostatic tank against ρ₀ g d,
//! and the errors bad probes get (each naming the key).

mod common;

use common::{case, run};
use sph_core::{AnySimulation, Case};

/// The error `file` with `overrides` gets, reading it or building its scene.
fn refused(file: &str, overrides: &[(&str, &str)]) -> String {
    let text = std::fs::read_to_string(format!("{}/../../cases/{file}", env!("CARGO_MANIFEST_DIR"))).unwrap();
    let o: Vec<(String, String)> = overrides.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
    match Case::from_toml(&text, &o).and_then(|c| AnySimulation::new(&c, "x").map(|_| ())) {
        Ok(()) => panic!("{file} with {overrides:?} was accepted"),
        Err(e) => e.to_string(),
    }
}

/// What a bad probe is, its overrides, and the key and words its error names.
type BadProbe = (&'static str, Vec<(&'static str, &'static str)>, &'static str, &'static str);

#[test]
fn bad_probes_are_refused_naming_the_key() {
    let tank = "hydrostatic_tank.toml";
    let cases: Vec<BadProbe> = vec![
        (
            "outside the domain",
            vec![("probes.half.at", "[0.2, 0.7]")],
            "probes.half.at",
            "outside the domain",
        ),
        (
            "a line of one point",
            vec![
                ("probes.l.kind", "\"line\""),
                ("probes.l.from", "[0.1, 0.1]"),
                ("probes.l.to", "[0.3, 0.1]"),
                ("probes.l.points", "1"),
            ],
            "probes.l.points",
            "at least 2 points",
        ),
        (
            "a line of too many points",
            vec![
                ("probes.l.kind", "\"line\""),
                ("probes.l.from", "[0.1, 0.1]"),
                ("probes.l.to", "[0.3, 0.1]"),
                ("probes.l.points", "1000000000000"),
            ],
            "probes.l.points",
            "at most 1000000",
        ),
        (
            "a field a gauge lacks",
            vec![("probes.surface.fields", "[\"p\"]")],
            "probes.surface.fields",
            "a gauge probe has level",
        ),
        (
            "a key a point lacks",
            vec![("probes.half.points", "3")],
            "probes.half.points",
            "a point probe takes at",
        ),
        (
            "a key no probe has",
            vec![("probes.half.spot", "3")],
            "probes",
            "unknown field `spot`",
        ),
        (
            "a block that is not there",
            vec![("probes.f.kind", "\"front\""), ("probes.f.block", "\"ice\"")],
            "probes.f.block",
            "names no block",
        ),
        (
            "an average over samples taken at intervals",
            vec![("probes.half.average", "0.01"), ("probes.half.interval", "0.1")],
            "probes.half.average",
            "leave interval out",
        ),
        (
            "an average of a gauge",
            vec![("probes.surface.average", "0.01")],
            "probes.surface.average",
            "not a gauge probe",
        ),
        (
            "a hydrostatic probe in the air",
            vec![("probes.half.at", "[0.2, 0.5]")],
            "reference.solution",
            "under no hydrostatic block",
        ),
        (
            "a force on no boundary",
            vec![
                ("probes.half.kind", "\"force\""),
                ("probes.half.at", "[0.2, 0.2]"),
                ("probes.half.boundary", "\"lid\""),
            ],
            "probes.half.at",
            "a force probe takes boundary, face, about, not at",
        ),
        (
            "a force on a boundary the case lacks",
            vec![("probes.load.kind", "\"force\""), ("probes.load.boundary", "\"lid\"")],
            "probes.load.boundary",
            "names no boundary; the case's are tank",
        ),
        (
            "a force on a face the tank lacks",
            vec![
                ("probes.load.kind", "\"force\""),
                ("probes.load.boundary", "\"tank\""),
                ("probes.load.face", "\"-z\""),
            ],
            "probes.load.face",
            "is not a walled face of boundary tank",
        ),
    ];
    for (what, overrides, key, message) in cases {
        let e = refused(tank, &overrides);
        assert!(e.contains(key) && e.contains(message), "{what}: {e}");
    }
    let e = refused(
        "poiseuille.toml",
        &[
            ("walls.model", "\"mirror\""),
            ("probes.drag.kind", "\"force\""),
            ("probes.drag.boundary", "\"plates\""),
        ],
    );
    assert!(
        e.contains("probes.drag.kind") && e.contains("walls.model = \"fixed_particles\""),
        "{e}"
    );
    let e = refused(
        "dam_break_3d.toml",
        &[("probes.inside.kind", "\"point\""), ("probes.inside.at", "[0.75, 0.05, 0.2]")],
    );
    assert!(
        e.contains("probes.inside.at") && e.contains("inside the wall of boundary obstacle"),
        "{e}"
    );
    let e = refused(
        "dam_break.toml",
        &[
            ("probes.martin_moyce.kind", "\"point\""),
            ("probes.martin_moyce.at", "[0.01, 0.01]"),
        ],
    );
    assert!(e.contains("probes.martin_moyce") && e.contains("name it otherwise"), "{e}");
}

#[test]
fn a_bad_reference_file_is_refused_naming_the_key() {
    let e = refused("lid_driven_cavity.toml", &[("reference.file", "\"validation/cavity/none.csv\"")]);
    assert!(e.contains("reference.file") && e.contains("cannot read"), "{e}");
    let file = format!("\"{}/../../validation/cavity/ghia_1982_re100.csv\"", env!("CARGO_MANIFEST_DIR"));
    let e = refused(
        "lid_driven_cavity.toml",
        &[("reference.file", &file), ("reference.profiles.vertical.value", "\"w\"")],
    );
    assert!(
        e.contains("reference.profiles.vertical.value") && e.contains("no such column"),
        "{e}"
    );
}

#[test]
fn an_error_names_the_line_of_the_probe() {
    let path = format!("{}/../../cases/hydrostatic_tank.toml", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(path)
        .unwrap()
        .replace("at = [0.2, 0.2]", "at = [0.2, -0.1]");
    let line = 1 + text.lines().position(|l| l == "at = [0.2, -0.1]").unwrap();
    let e = Case::from_toml(&text, &[]).unwrap_err().to_string();
    assert!(e.starts_with(&format!("line {line}: probes.half.at")), "{e}");
}

/// The shipped tank, 40 spacings deep (1600 fluid particles), for 5 √(H/g): the floor of the
/// hydrostatic check.
#[test]
fn the_tank_at_rest_reads_rho0_g_d_and_carries_the_weight_of_its_water() {
    // the load on the whole tank and on its floor, each averaged over 0.75 s
    let c = case(
        "hydrostatic_tank.toml",
        &[
            ("probes.load.kind", "\"force\""),
            ("probes.load.boundary", "\"tank\""),
            ("probes.load.average", "0.75"),
            ("probes.load.about", "[0.2, 0.0]"),
            ("probes.floor_load.kind", "\"force\""),
            ("probes.floor_load.boundary", "\"tank\""),
            ("probes.floor_load.face", "\"-y\""),
            ("probes.floor_load.average", "0.75"),
        ],
    );
    let sim = run(&c);
    let s = sim.summary();
    assert_eq!(s.particles_lost, 0);
    let (g, h) = (9.81f64, 0.4f64);
    let errors: Vec<_> = s.errors.iter().filter(|e| e.field == "p").collect();
    assert_eq!(errors.len(), 5, "{:?}", s.errors);
    for e in errors {
        let probe = e.probe.as_deref().unwrap();
        let bound = if matches!(probe, "floor" | "side") { 0.03 } else { 0.01 };
        assert!(e.l2_rel <= bound, "probe {probe}: {e:?}");
    }
    let f = sim.fields();
    let fastest = (0..f.kind.len())
        .filter(|&i| f.kind[i] == 0)
        .map(|i| f.velocities[2 * i].hypot(f.velocities[2 * i + 1]))
        .fold(0.0, f64::max);
    assert!(fastest < 0.005 * (g * h).sqrt(), "largest speed {fastest} m/s");
    let level = sim.probes().into_iter().find(|p| p.name == "surface").unwrap();
    let last = level.last().unwrap()[0];
    assert!((last - h).abs() < 0.5 * 0.01, "the gauge reads {last}");
    let summary = &s.probes;
    assert_eq!(summary.len(), 8);
    assert!(summary.iter().all(|p| p.file == format!("probes/{}.csv", p.name) && p.samples > 1));
    // the mean over 0.25 s to 1 s of the force on the tank: the water's weight, straight down,
    // without a moment about the floor's middle
    let weight: f64 = (0..f.kind.len()).filter(|&i| f.kind[i] == 0).map(|i| f.mass[i] * g).sum();
    let probes = sim.probes();
    let mean = |name: &str, column: &str| {
        let p = probes.iter().find(|p| p.name == name).unwrap();
        let (k, values) = (p.columns.iter().position(|c| c == column).unwrap(), p.column(0));
        let i = values.iter().zip(&p.times).position(|(_, t)| *t >= 0.625).unwrap();
        p.column(k)[i]
    };
    assert_eq!(
        probes.iter().find(|p| p.name == "load").unwrap().columns,
        ["f_x", "f_y", "fp_x", "fp_y", "fv_x", "fv_y", "m_z"]
    );
    let load = mean("load", "f_y");
    assert!(
        (load / weight + 1.0).abs() < 0.005,
        "the tank carries {load} N/m of a weight {weight} N/m"
    );
    assert!(mean("load", "f_x").abs() < 1e-6 * weight && mean("load", "m_z").abs() < 1e-6 * weight);
    assert!((mean("load", "fp_y") / load - 1.0).abs() < 1e-3, "the load is the pressure's");
    // the floor alone: the walls beside it carry a little through the corners
    let floor = mean("floor_load", "f_y");
    assert!(floor > load && floor < 0.98 * load, "the floor carries {floor} of {load}");
}

#[test]
fn a_probe_on_any_face_of_an_obstacle_is_a_sensor_on_it() {
    // the 3D dam break's box on the floor, [0.7, 0.8] × [0, 0.1] × [0.15, 0.25], spacing 0.04
    let faces = [
        ("upstream", "[0.7, 0.05, 0.2]"),
        ("downstream", "[0.8, 0.05, 0.2]"),
        ("top", "[0.75, 0.1, 0.2]"),
        ("side", "[0.75, 0.05, 0.15]"),
        ("just_inside", "[0.715, 0.05, 0.2]"),
        ("just_outside", "[0.685, 0.05, 0.2]"),
    ];
    let mut o = vec![
        ("particles.spacing".to_string(), "0.04".to_string()),
        ("time.t_end".into(), "0.02".into()),
    ];
    for (name, at) in faces {
        o.push((format!("probes.{name}.kind"), "\"point\"".into()));
        o.push((format!("probes.{name}.at"), at.into()));
        o.push((format!("probes.{name}.fields"), "[\"p\"]".into()));
    }
    let sim = run(&common::case_with("dam_break_3d.toml", &o));
    let probes = sim.summary().probes;
    assert!(faces.iter().all(|(name, _)| probes.iter().any(|p| p.name == *name)), "{probes:?}");
    // deeper than half a spacing inside, refused
    let e = refused(
        "dam_break_3d.toml",
        &[
            ("particles.spacing", "0.04"),
            ("probes.deep.kind", "\"point\""),
            ("probes.deep.at", "[0.73, 0.05, 0.2]"),
        ],
    );
    assert!(e.contains("probes.deep.at") && e.contains("deeper than half a spacing"), "{e}");
}

#[test]
fn a_probe_in_the_air_writes_empty_values_and_counts_them() {
    // high on the far wall of the dam break, where the water does not reach before t = 0.05 s
    let c = case(
        "dam_break.toml",
        &[
            ("particles.spacing", "0.005715"),
            ("time.t_end", "0.05"),
            ("probes.high.kind", "\"point\""),
            ("probes.high.at", "[0.3429, 0.2]"),
        ],
    );
    let sim = run(&c);
    let s = sim.summary();
    let high = s.probes.iter().find(|p| p.name == "high").unwrap();
    assert!(high.samples > 1 && high.dry_samples == high.samples, "{high:?}");
    assert!(
        s.warnings.iter().any(|w| w.starts_with("probe high: starts outside the fluid")),
        "{:?}",
        s.warnings
    );
    let csv = sim.probes().into_iter().find(|p| p.name == "high").unwrap().csv();
    let row = csv.lines().nth(1).unwrap();
    assert!(row.ends_with(",,,,") && !row.contains("NaN"), "{row}");
}

#[test]
fn an_averaged_sensor_reads_the_impact_without_suction_below_rho_g_h() {
    // the tutorial's column (H = 0.6 m) into the rock, the sensor on its upstream face
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/robustness/column_into_rock.toml");
    let text = std::fs::read_to_string(path).unwrap();
    let sensor = |average: Option<&str>| {
        let mut o = vec![
            ("particles.spacing".to_string(), "0.02".to_string()),
            ("time.t_end".into(), "0.6".into()),
            ("probes.rock.kind".into(), "\"point\"".into()),
            ("probes.rock.at".into(), "[1.06, 0.05]".into()),
            ("probes.rock.fields".into(), "[\"p\"]".into()),
        ];
        if let Some(w) = average {
            o.push(("probes.rock.average".into(), w.into()));
        }
        let mut sim = AnySimulation::new(&Case::from_toml(&text, &o).unwrap(), "rock").unwrap();
        sim.run(f64::INFINITY, None, |_| true);
        let p = sim.probes()[0].column(0);
        let wet: Vec<f64> = p.into_iter().filter(|v| !v.is_nan()).collect();
        (
            wet.iter().copied().fold(f64::INFINITY, f64::min),
            wet.iter().copied().fold(0.0, f64::max),
        )
    };
    let rho_g_h = 1000.0 * 9.81 * 0.6;
    let (raw_low, raw_peak) = sensor(None);
    let (low, peak) = sensor(Some("0.005"));
    // the samples as taken ring with the acoustic waves of the impact; over 5 ms they do not
    assert!(raw_low < -rho_g_h, "the raw signal dips to {raw_low} Pa");
    assert!(low > -rho_g_h, "averaged over 5 ms: {low} Pa");
    assert!(peak > rho_g_h && peak < raw_peak, "the impact's peak, {peak} Pa (raw {raw_peak})");
}

#[test]
fn a_submerged_disc_at_rest_carries_its_buoyancy() {
    // a disc of radius 10 Δx at mid-depth in a tank 0.2 m wide, its force averaged over 1 s
    let (radius, rho, g) = (0.05, 1000.0, 9.81);
    let text = format!(
        "dimension = 2\n[fluid]\ndensity = {rho}\nviscosity = 1.0e-6\nmax_speed = 1.0\n[particles]\nspacing = 0.005\n\
         [domain]\nmin = [0.0, 0.0]\nmax = [0.2, 0.3]\n\
         [blocks.water]\nshape = \"box\"\nmin = [0.0, 0.0]\nmax = [0.2, 0.25]\npressure = \"hydrostatic\"\n\
         [boundaries.tank]\nshape = \"box\"\nmin = [0.0, 0.0]\nmax = [0.2, 0.3]\nfaces = [\"-x\", \"+x\", \"-y\"]\n\
         [boundaries.body]\nshape = \"sphere\"\ncentre = [0.1, 0.12]\nradius = {radius}\nsolid = true\n\
         [forces]\ngravity = [0.0, -{g}]\n[walls]\nmodel = \"fixed_particles\"\npressure = \"extrapolated\"\n\
         [time]\nt_end = 1.5\n[probes.lift]\nkind = \"force\"\nboundary = \"body\"\naverage = 1.0\n"
    );
    let sim = run(&Case::from_toml(&text, &[]).unwrap());
    let lift = sim.probes().into_iter().find(|p| p.name == "lift").unwrap();
    let i = lift.times.iter().position(|t| *t >= 1.0).unwrap();
    let (fx, fy) = (lift.column(0)[i], lift.column(1)[i]);
    let buoyancy = rho * g * std::f64::consts::PI * radius * radius;
    // the lattice cells the disc displaces: 316, where πR²/Δx² = 314.2
    let displaced = sim.summary().particles.removed as f64 * 0.005 * 0.005 * rho * g;
    assert!((fy / buoyancy - 1.0).abs() < 0.01, "{fy} N/m against ρ g V = {buoyancy} N/m");
    assert!(
        (fy / displaced - 1.0).abs() < 0.005,
        "{fy} N/m against the displaced lattice's {displaced} N/m"
    );
    assert!(fx.abs() < 1e-3 * buoyancy, "{fx}");
}
