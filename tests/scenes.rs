//! Scenes a case describes: blocks, boundaries, obstacles, moving walls and initial fields, and
//! the errors that bad scenes get (each naming the line and the key).

mod common;

use common::{case, case_with, run};
use sph_core::{AnySimulation, Case};

fn text(file: &str) -> String {
    std::fs::read_to_string(format!("{}/../../cases/{file}", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

/// The error a case text gets, reading it or building its scene.
fn err(text: &str, overrides: &[(&str, &str)]) -> String {
    let o: Vec<(String, String)> = overrides.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
    match Case::from_toml(text, &o).and_then(|c| AnySimulation::new(&c, "x").map(|_| ())) {
        Ok(()) => panic!("accepted"),
        Err(e) => e.to_string(),
    }
}

/// The 1-based line of `text` that starts with `needle` after the line `after`.
fn line(text: &str, after: &str, needle: &str) -> usize {
    let start = text.lines().position(|l| l.starts_with(after)).unwrap();
    1 + start + text.lines().skip(start).position(|l| l.starts_with(needle)).unwrap()
}

#[test]
fn bad_scenes_are_refused_naming_line_and_key() {
    let dam = text("dam_break.toml");
    let cases = [
        // a block outside the domain
        (
            dam.replace("max = [0.05715, 0.1143]", "max = [0.05715, 0.5]"),
            "blocks.column.shape",
            "outside the domain",
        ),
        // a boundary outside the domain
        (
            dam.replacen("max = [0.3429, 0.2286]\nfaces", "max = [0.5, 0.2286]\nfaces", 1),
            "boundaries.tank.shape",
            "outside the domain",
        ),
        // a vector of the wrong length
        (
            dam.replace("min = [0.0, 0.0]\nmax = [0.05715", "min = [0.0, 0.0, 0.0]\nmax = [0.05715"),
            "blocks.column.min",
            "needs 2 components",
        ),
        // a face that does not exist
        (
            dam.replace("faces = [\"-y\", \"-x\", \"+x\"]", "faces = [\"-y\", \"-x\", \"+w\"]"),
            "boundaries.tank.faces",
            "is not a face",
        ),
        // a field that does not exist
        (
            dam.replace(
                "pressure = \"hydrostatic\"",
                "pressure = \"hydrostatic\"\nvelocity = { field = \"vortex\" }",
            ),
            "velocity",
            "no field named `vortex`",
        ),
        // a sphere of negative radius
        (
            format!("{dam}\n[boundaries.rock]\nshape = \"sphere\"\ncentre = [0.2, 0.02]\nradius = -0.01\nsolid = true\n"),
            "boundaries.rock.radius",
            "positive",
        ),
    ];
    for (text, key, message) in cases {
        let e = err(&text, &[]);
        assert!(e.contains(key) && e.contains(message) && e.contains("line "), "{key}: {e}");
    }
    // the line is that of the key
    let e = err(
        &dam.replace("faces = [\"-y\", \"-x\", \"+x\"]", "faces = [\"-y\", \"-x\", \"+w\"]"),
        &[],
    );
    assert!(e.starts_with(&format!("line {}:", line(&dam, "[boundaries.tank]", "faces"))), "{e}");
    // blocks that overlap
    let two = format!("{dam}\n[blocks.second]\nshape = \"box\"\nmin = [0.04, 0.0]\nmax = [0.1, 0.05]\n");
    let e = err(&two, &[]);
    assert!(e.contains("blocks.second") && e.contains("overlaps block column"), "{e}");
    // a wall face on a periodic axis
    let channel = text("poiseuille.toml");
    let e = err(
        &channel.replace("faces = [\"-y\", \"+y\"]", "faces = [\"-y\", \"+y\", \"-x\"]"),
        &[],
    );
    assert!(e.contains("boundaries.plates.faces") && e.contains("periodic axis"), "{e}");
    // no fluid left once the fluid overlapping a wall is removed
    let buried = format!("{dam}\n[boundaries.rock]\nshape = \"box\"\nmin = [0.0, 0.0]\nmax = [0.06, 0.12]\nsolid = true\n");
    let e = err(&buried, &[("walls.backstop", "false")]);
    assert!(e.contains("no fluid is left"), "{e}");
    // a periodic length shorter than twice the kernel support
    let e = err(&channel, &[("domain.max", "[0.05, 1.0]")]);
    assert!(e.contains("domain.max") && e.contains("kernel support"), "{e}");
    // a treatment that cannot serve a boundary
    let disc = format!("{dam}\n[boundaries.rock]\nshape = \"sphere\"\ncentre = [0.2, 0.02]\nradius = 0.01\nsolid = true\n");
    let e = err(&disc, &[("walls", "{ model = \"mirror\" }")]);
    assert!(e.contains("walls.model") && e.contains("solid sphere"), "{e}");
    // a reference that does not fit the scene
    let e = err(&dam, &[("blocks.column.max", "[0.05715, 0.2286]")]);
    assert!(e.contains("reference.solution") && e.contains("twice as high as wide"), "{e}");
    let e = err(&channel, &[("forces.body", "[0.0, 0.16]")]);
    assert!(e.contains("reference.solution") && e.contains("periodic axis"), "{e}");
}

#[test]
fn fluid_overlapping_a_wall_is_removed_and_counted() {
    // the cylinder case: the disc of radius 0.1 m takes the particles within half a spacing
    let c = case("cylinder.toml", &[("particles.spacing", "0.05"), ("time.t_end", "0.05")]);
    let sim = run(&c);
    let s = sim.summary();
    assert!(
        s.particles.removed > 0 && s.particles.fluid + s.particles.removed == 40 * 20,
        "{:?}",
        s.particles
    );
    let f = sim.fields();
    for (x, k) in f.positions.chunks(2).zip(&f.kind) {
        let r = ((x[0] - 1.0).powi(2) + (x[1] - 0.5).powi(2)).sqrt();
        assert!(*k != 0 || r > 0.1, "fluid at r = {r} inside the disc");
    }
    assert_eq!(s.particles_lost, 0);
}

#[test]
fn a_sliding_lid_drives_the_cavity_and_its_particles_stay() {
    let c = case("lid_driven_cavity.toml", &[("particles.spacing", "0.05"), ("time.t_end", "0.5")]);
    let before = AnySimulation::new(&c, "x").unwrap().fields();
    let sim = run(&c);
    let after = sim.fields();
    let walls = |f: &sph_core::Fields| -> Vec<f64> {
        f.positions
            .chunks(2)
            .zip(&f.kind)
            .filter(|(_, k)| **k == 1)
            .flat_map(|(x, _)| x.to_vec())
            .collect()
    };
    assert_eq!(walls(&before), walls(&after), "the wall particles moved");
    // the fluid under the lid moves with it, the fluid at the bottom barely
    let mean_u = |lo: f64, hi: f64| {
        let u: Vec<f64> = after
            .positions
            .chunks(2)
            .zip(after.velocities.chunks(2))
            .zip(&after.kind)
            .filter(|((x, _), k)| **k == 0 && x[1] > lo && x[1] < hi)
            .map(|((_, v), _)| v[0])
            .collect();
        u.iter().sum::<f64>() / u.len() as f64
    };
    assert!(
        mean_u(0.9, 1.0) > 0.3 && mean_u(0.0, 0.3).abs() < 0.05,
        "{} {}",
        mean_u(0.9, 1.0),
        mean_u(0.0, 0.3)
    );
}

#[test]
fn an_oscillating_wall_follows_its_motion() {
    // a piston: the far wall of the dam break moves as 5 mm sin(2π t / 0.1 s)
    let piston = text("dam_break.toml").replace(
        "faces = [\"-y\", \"-x\", \"+x\"]",
        "faces = [\"-y\", \"-x\"]\n\n[boundaries.piston]\nshape = \"box\"\nmin = [0.0, 0.0]\nmax = [0.3429, 0.2286]\nfaces = [\"+x\"]\nmotion = { kind = \"oscillate\", amplitude = [0.005, 0.0], period = 0.1 }",
    );
    let o = [
        ("particles.spacing", "0.005715"),
        ("time.t_end", "0.025"),
        ("walls.backstop", "false"),
    ]
    .map(|(k, v)| (k.to_string(), v.to_string()));
    let c = Case::from_toml(&piston, &o).unwrap();
    let x0 = AnySimulation::new(&c, "x").unwrap().fields();
    let sim = run(&c);
    assert!(sim.summary().passes.iter().any(|p| p == "wall_motion"));
    let f = sim.fields();
    // a quarter period: every piston particle has moved by the amplitude
    let moved: Vec<f64> = (0..f.kind.len())
        .filter(|&i| f.kind[i] == 1 && x0.positions[2 * i] > 0.3429)
        .map(|i| f.positions[2 * i] - x0.positions[2 * i])
        .collect();
    assert!(!moved.is_empty());
    for d in moved {
        assert!((d - 0.005).abs() < 1e-6, "moved {d}");
    }
}

#[test]
fn the_new_cases_build_and_step() {
    for (file, spacing) in [
        ("hydrostatic_tank.toml", "0.02"),
        ("lid_driven_cavity.toml", "0.05"),
        ("taylor_green.toml", "0.05"),
        ("dam_break_3d.toml", "0.05"),
        ("cylinder.toml", "0.05"),
    ] {
        let c = case(file, &[("particles.spacing", spacing)]);
        let mut sim = AnySimulation::new(&c, "x").unwrap();
        sim.run(f64::INFINITY, Some(20), |_| true);
        let s = sim.summary();
        assert!(
            s.diagnosis.is_none() && s.steps == 20 && s.particles_lost == 0,
            "{file}: {:?}",
            s.diagnosis
        );
    }
}

#[test]
fn a_tank_at_rest_stays_at_rest() {
    let c = case("hydrostatic_tank.toml", &[("particles.spacing", "0.02"), ("time.t_end", "0.4")]);
    let sim = run(&c);
    let s = sim.summary();
    // |v| / c₀ below 1e-3: |v| below 2 cm/s, 1 % of √(gH)
    assert!(s.monitors.max_mach < 1e-3, "{:?}", s.monitors);
    assert_eq!(s.particles_lost, 0);
}

#[test]
fn the_new_cases_give_the_same_bits_on_any_thread_count_and_resumed() {
    for (file, spacing) in [
        ("lid_driven_cavity.toml", "0.05"),
        ("taylor_green.toml", "0.05"),
        ("cylinder.toml", "0.05"),
        ("dam_break_3d.toml", "0.05"),
    ] {
        let c = case_with(
            file,
            &[("particles.spacing".into(), spacing.into()), ("time.t_end".into(), "1e9".into())],
        );
        let steps = |threads: usize, split: Option<u64>| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| {
                let mut sim = AnySimulation::new(&c, "x").unwrap();
                if let Some(k) = split {
                    sim.run(f64::INFINITY, Some(k), |_| true);
                    let text = sph_core::checkpoint::case_text(&c).unwrap();
                    let bytes = sim.checkpoint(&text).to_bytes();
                    sim = AnySimulation::new(&c, "x").unwrap();
                    sim.resume(&c, sph_core::Checkpoint::from_bytes(&bytes).unwrap()).unwrap();
                    sim.run(f64::INFINITY, Some(40 - k), |_| true);
                } else {
                    sim.run(f64::INFINITY, Some(40), |_| true);
                }
                sim.summary().state_checksum
            })
        };
        let one = steps(1, None);
        assert_eq!(one, steps(2, None), "{file}: 2 threads");
        assert_eq!(one, steps(3, Some(27)), "{file}: resumed at step 27 on 3 threads");
    }
}

#[test]
fn fixed_walls_take_the_quadratic_no_slip_where_it_serves() {
    let passes = |file: &str, o: &[(&str, &str)]| AnySimulation::new(&case(file, o), "x").unwrap().summary().passes;
    let has = |passes: Vec<String>, name: &str| passes.iter().any(|p| p == name);
    // a channel between two faces of a container, a cavity under a sliding lid
    assert!(has(passes("poiseuille.toml", &[]), "quadratic_no_slip"));
    assert!(has(passes("lid_driven_cavity.toml", &[]), "quadratic_no_slip"));
    // beside a solid, with the Monaghan term or without viscosity: Morris's continuation
    assert!(has(passes("cylinder.toml", &[]), "morris_no_slip"));
    assert!(has(
        passes("poiseuille.toml", &[("fluid.viscous_term", "\"monaghan\"")]),
        "morris_no_slip"
    ));
    assert!(has(
        passes("lid_driven_cavity.toml", &[("fluid.viscosity", "0.0")]),
        "morris_no_slip"
    ));
}

#[test]
fn the_diffusion_floor_serves_walls_clamped_at_zero_pressure() {
    let build = |o: &[(&str, &str)]| AnySimulation::new(&case("dam_break.toml", o), "x");
    let floored = build(&[("walls.diffusion_floor", "true")]).unwrap().summary().passes;
    assert!(floored.iter().any(|p| p == "wall_diffusion_floor"));
    assert!(!build(&[]).unwrap().summary().passes.iter().any(|p| p == "wall_diffusion_floor"));
    for other in [("walls.pressure", "\"extrapolated\""), ("walls.suction", "true")] {
        let e = build(&[("walls.diffusion_floor", "true"), other])
            .err()
            .expect("refused")
            .to_string();
        assert!(e.contains("walls.diffusion_floor") && e.contains("clamped at zero"), "{e}");
    }
}
