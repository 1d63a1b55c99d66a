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
            "blocks.column.max = [0.05715, 0.5]",
            "outside the domain",
        ),
        // a boundary outside the domain
        (
            dam.replacen("max = [0.3429, 0.2286]\nfaces", "max = [0.5, 0.2286]\nfaces", 1),
            "boundaries.tank.max = [0.5, 0.2286]",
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
        let steps = |threads: usize, split: Option<u64>| common::run_split(&c, 40, threads, split).state_checksum;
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

/// A user's first scene: a column in a tank open at the top, a rock half sunk in its floor.
const TANK: &str = r#"
dimension = 2
[fluid]
density = 1000.0
viscosity = 1.0e-6
max_speed = 3.5
[particles]
spacing = 0.02
[domain]
min = [0.0, 0.0]
max = [1.0, 0.6]
[blocks.water]
shape = "box"
min = [0.0, 0.0]
max = [0.3, 0.4]
pressure = "hydrostatic"
[boundaries.tank]
shape = "box"
min = [0.0, 0.0]
max = [1.0, 0.6]
faces = ["-x", "+x", "-y"]
[boundaries.rock]
shape = "sphere"
centre = [0.6, 0.0]
radius = 0.1
solid = true
[forces]
gravity = [0.0, -9.81]
[time]
t_end = 0.2
"#;

fn built(text: &str, overrides: &[(&str, &str)]) -> sph_core::Result<AnySimulation> {
    let o: Vec<(String, String)> = overrides.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
    AnySimulation::new(&Case::from_toml(text, &o)?, "tank")
}

#[test]
fn a_free_surface_gets_its_defaults_and_a_closed_flow_none() {
    let passes = |text: &str, o: &[(&str, &str)]| built(text, o).unwrap().summary().passes;
    let s = built(TANK, &[]).unwrap().summary();
    assert!(s.free_surface);
    for pass in ["density_diffusion", "riemann_dissipation", "wall_backstop"] {
        assert!(s.passes.iter().any(|p| p == pass), "{pass}: {:?}", s.passes);
    }
    assert!(
        !s.passes.iter().any(|p| p.ends_with("no_slip")),
        "the walls' own velocity: {:?}",
        s.passes
    );
    // what a case sets it keeps: artificial viscosity is its choice of dissipation
    let kept = passes(TANK, &[("stabilisation.artificial_viscosity", "0.02"), ("walls.backstop", "false")]);
    assert!(kept.iter().any(|p| p == "density_diffusion") && kept.iter().any(|p| p == "artificial_viscosity"));
    assert!(!kept.iter().any(|p| p == "riemann_dissipation" || p == "wall_backstop"), "{kept:?}");
    // a tank filled to its lid, a channel and a cavity have no free surface
    let full = [
        ("domain.max", "[1.0, 0.4]"),
        ("boundaries.tank.max", "[1.0, 0.4]"),
        ("boundaries.tank.faces", "[\"-x\", \"+x\", \"-y\", \"+y\"]"),
    ];
    for s in [
        built(TANK, &full).unwrap().summary(),
        AnySimulation::new(&case("poiseuille.toml", &[]), "x").unwrap().summary(),
        AnySimulation::new(&case("lid_driven_cavity.toml", &[]), "x").unwrap().summary(),
    ] {
        assert!(!s.free_surface, "{}", s.case);
        assert!(
            !s.passes.iter().any(|p| p == "density_diffusion" || p == "artificial_viscosity"),
            "{:?}",
            s.passes
        );
    }
}

#[test]
fn particles_that_leave_the_domain_are_removed_and_counted() {
    // the tank without its far wall: the front runs out of the domain at x = 1
    let open = [("boundaries.tank.faces", "[\"-x\", \"-y\"]"), ("time.t_end", "0.6")];
    let mut sim = built(TANK, &open).unwrap();
    let created = sim.counts().fluid;
    sim.run(f64::INFINITY, None, |_| true);
    let s = sim.summary();
    assert_eq!(s.status, sph_core::report::Status::Ok, "{:?}", s.diagnosis);
    assert!(s.particles_out > 0, "none left");
    assert_eq!(sim.counts().fluid as u64 + s.particles_out, created as u64);
    let warning = s.warnings.iter().find(|w| w.starts_with("domain:")).expect("a warning");
    assert!(
        warning.contains("left the domain") && warning.contains("particles_out"),
        "{warning}"
    );
    let f = sim.fields();
    assert!(
        f.positions.chunks(2).zip(&f.kind).all(|(x, &k)| k != 0 || x[0] < 1.1),
        "fluid beyond the domain"
    );
    // or the run stops
    let mut stop = built(TANK, &[&open[..], &[("monitors.domain", "\"stop\"")]].concat()).unwrap();
    stop.run(f64::INFINITY, None, |_| true);
    let s = stop.summary();
    assert_eq!(s.monitor, Some(sph_core::monitors::Monitor::Domain), "{:?}", s.diagnosis);
    assert_eq!(s.particles_out, 0);
}

#[test]
fn messages_name_the_key_at_fault() {
    let e = |o: &[(&str, &str)]| built(TANK, o).err().expect("refused").to_string();
    // a block beyond the domain: its max, with the value from the file
    let high = TANK.replace("max = [0.3, 0.4]", "max = [0.3, 0.8]");
    let msg = built(&high, &[]).err().expect("refused").to_string();
    assert!(
        msg.contains("blocks.water.max = [0.3, 0.8]: block water reaches from 0 to 0.8 along y"),
        "{msg}"
    );
    assert!(!msg.contains("(set)") && msg.starts_with("line "), "{msg}");
    // a solid may reach out of the domain, but not lie wholly outside it
    let msg = e(&[("boundaries.rock.centre", "[0.6, -0.2]")]);
    assert!(msg.contains("boundaries.rock.centre") && msg.contains("wholly outside"), "{msg}");
    // a boundary thinner than the spacing
    let msg = e(&[("boundaries.rock.radius", "0.005")]);
    assert!(
        msg.contains("boundaries.rock: is too thin") && msg.contains("at least one spacing (0.02 m)"),
        "{msg}"
    );
    // [walls] takes any subset of its keys: its model from them
    for (key, value, pass) in [
        ("walls.no_slip", "\"wall\"", "fixed_wall_particles"),
        ("walls.pressure", "\"extrapolated\"", "extrapolated_wall_pressure"),
        ("walls.strength", "100.0", "lennard_jones"),
    ] {
        let s = built(TANK, &[(key, value)]).unwrap().summary();
        assert!(s.passes.iter().any(|p| p == pass), "{key}: {:?}", s.passes);
    }
    // the backstop holds solids too, and walls that move
    for o in [
        &[][..],
        &[("boundaries.rock.motion", "{ kind = \"translate\", velocity = [0.1, 0.0] }")],
    ] {
        let s = built(TANK, &[&[("walls.backstop", "true")], o].concat()).unwrap().summary();
        assert!(s.passes.iter().any(|p| p == "wall_backstop"));
    }
}

#[test]
fn values_far_outside_a_liquid_s_range_are_warned_about() {
    let warnings = |o: &[(&str, &str)]| built(TANK, o).unwrap().warnings().to_vec();
    assert!(warnings(&[]).is_empty(), "{:?}", warnings(&[]));
    let w = warnings(&[("fluid.viscosity", "1000.0")]);
    assert!(w.len() == 1 && w[0].contains("fluid.viscosity = 1000 m²/s"), "{w:?}");
    let w = warnings(&[("fluid.density", "0.5")]);
    assert!(w.len() == 1 && w[0].contains("fluid.density = 0.5"), "{w:?}");
    // a first step that foretells a run of more than a day
    let mut sim = built(TANK, &[("fluid.viscosity", "1000.0"), ("time.t_end", "1e4")]).unwrap();
    sim.run(f64::INFINITY, Some(1), |_| true);
    let w = sim.warnings();
    assert!(
        w.len() == 2 && w[1].starts_with("time: the first step took") && w[1].contains("days"),
        "{w:?}"
    );
}
