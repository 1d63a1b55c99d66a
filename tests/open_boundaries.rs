//! Open boundaries (`cases/channel_open.toml`, coarse): an inlet and an outlet that carry a
//! channel flow through the domain, their mass books, the same bits on any thread count and
//! after a resume, and the errors of bad open boundaries.

mod common;

use common::case;
use sph_core::{AnySimulation, Case};

fn channel(overrides: &[(&str, &str)]) -> Case {
    case("channel_open.toml", overrides)
}

/// The fluid mass inside the domain, and what the inlet let in and the outlet let out.
fn books(sim: &AnySimulation) -> (f64, f64, f64) {
    let s = sim.summary();
    let open = &s.open_boundaries;
    (s.fluid_mass.unwrap(), open[0].mass_in, open[1].mass_out)
}

#[test]
fn an_open_channel_carries_its_inflow_through_and_keeps_its_mass_books() {
    let c = channel(&[("particles.spacing", "0.1"), ("time.t_end", "6.0")]);
    let mut sim = AnySimulation::new(&c, "test").unwrap();
    let start = books(&sim).0;
    assert!(
        (start - 1000.0 * 2.0).abs() < 1e-9,
        "the block fills the domain, the buffers lie behind its faces: {start}"
    );
    sim.run(3.0, None, |_| true);
    let (_, in_a, out_a) = books(&sim);
    sim.run(f64::INFINITY, None, |_| true);
    let s = sim.summary();
    assert_eq!(s.status, sph_core::report::Status::Ok, "{:?}", s.diagnosis);
    let (held, mass_in, mass_out) = books(&sim);
    assert!(
        (held - (start + mass_in - mass_out)).abs() < 1e-9 * start,
        "held {held}, in {mass_in}, out {mass_out}"
    );
    assert_eq!((s.particles_lost, s.particles_out), (0, 0));
    // the second half of the run: what comes in goes out (the inflow 2/3 U H ρ per second),
    // counted in whole particles: each of the 10 rows across may be one particle (10 kg,
    // within the density's few per cent) ahead or behind
    let (q_in, q_out) = ((mass_in - in_a) / 3.0, (mass_out - out_a) / 3.0);
    let whole = 1.05 * 10.0 * 10.0 / 3.0;
    assert!((q_in - 1000.0 * 2.0 / 3.0).abs() < whole, "inflow {q_in} kg/s");
    assert!((q_out - q_in).abs() < 2.0 * whole, "outflow {q_out} against inflow {q_in} kg/s");
    // at mid-length, the parabola the inlet drives (H/10: a few per cent)
    let f = sim.fields();
    let (mut num, mut den) = (0.0f64, 0.0f64);
    for i in (0..f.kind.len()).filter(|&i| f.kind[i] == 0 && (f.positions[2 * i] - 1.0).abs() < 0.1) {
        let y = f.positions[2 * i + 1];
        let exact = 4.0 * y * (1.0 - y);
        num += (f.velocities[2 * i] - exact).powi(2);
        den += exact * exact;
    }
    let l2 = (num / den).sqrt();
    println!("H/10 at t = 6 s: l2_rel {l2:.3e}, inflow {q_in:.2} and outflow {q_out:.2} kg/s over the second half");
    assert!(l2 < 0.06, "l2_rel of the profile at mid-length {l2}");
}

#[test]
fn an_open_channel_gives_the_same_bits_on_any_thread_count_and_resumed() {
    let c = channel(&[("particles.spacing", "0.1"), ("time.t_end", "1e9")]);
    // by step 150 particles have entered and left (the ramp is over at step ~700)
    let steps = |threads: usize, split: Option<u64>| {
        let s = common::run_split(&c, 900, threads, split);
        assert!(s.open_boundaries[0].mass_in > 0.0 && s.open_boundaries[1].mass_out > 0.0);
        (s.state_checksum, serde_json::to_string(&s.open_boundaries).unwrap())
    };
    let one = steps(1, None);
    assert_eq!(one, steps(2, None), "2 threads");
    assert_eq!(one, steps(2, Some(611)), "resumed at step 611");
}

/// The reflection coefficient of the outlet for the pressure wave of a near-step start (the
/// inlet's mean speed rising to 1/15 m/s in 0.02 s), at H/20 with `relax` given or not: the
/// pressure at mid-length after the reflected wave has passed it (t = 0.33 to 0.45 s, before
/// the inlet sends it back), against the incident wave's (t = 0.18 to 0.27 s).
fn reflection(relax: Option<&str>) -> f64 {
    let mut o = vec![
        ("particles.spacing", "0.05"),
        ("time.t_end", "0.45"),
        ("boundaries.inflow.ramp", "0.02"),
        ("boundaries.inflow.velocity.amplitude", "0.1"),
        ("probes.mid.kind", "\"point\""),
        ("probes.mid.at", "[1.0, 0.5]"),
        ("probes.mid.fields", "[\"p\"]"),
    ];
    if let Some(r) = relax {
        o.push(("boundaries.outflow.relax", r));
    }
    let mut sim = AnySimulation::new(&channel(&o), "test").unwrap();
    sim.run(f64::INFINITY, None, |_| true);
    let series = sim.probes()[0].clone().into_owned();
    let mean = |a: f64, b: f64| {
        let p: Vec<f64> = (series.times.iter().zip(&series.values))
            .filter(|(t, _)| (a..=b).contains(*t))
            .map(|(_, p)| *p)
            .collect();
        p.iter().sum::<f64>() / p.len() as f64
    };
    let incident = mean(0.18, 0.27);
    // the incident wave is ρ₀ c₀ ū = 1000 × 10 × 0.1 × 2/3 Pa
    assert!(
        (incident / (1000.0 * 10.0 * 0.1 * 2.0 / 3.0) - 1.0).abs() < 0.1,
        "incident {incident} Pa"
    );
    (mean(0.33, 0.45) - incident) / incident
}

#[test]
fn an_outlet_lets_a_pressure_wave_out_where_a_held_pressure_sends_it_back() {
    let open = reflection(None);
    assert!(open.abs() < 0.03, "reflected {open} of the incident wave");
    let held = reflection(Some("1e-6"));
    assert!(held < -0.4, "a held pressure reflects {held}");
    println!("reflection coefficient: {open:.4} (relax = 4 L/c0), {held:.4} (pressure held, relax = 1e-6 s)");
}

#[test]
fn a_three_dimensional_open_duct_keeps_its_books() {
    let c = channel(&[
        ("dimension", "3"),
        ("particles.spacing", "0.1"),
        ("domain.min", "[0.0, 0.0, 0.0]"),
        ("domain.max", "[1.0, 1.0, 0.5]"),
        ("blocks.water.min", "[0.0, 0.0, 0.0]"),
        ("blocks.water.max", "[1.0, 1.0, 0.5]"),
        ("boundaries.plates.min", "[0.0, 0.0, 0.0]"),
        ("boundaries.plates.max", "[1.0, 1.0, 0.5]"),
        ("boundaries.plates.faces", "[\"-y\", \"+y\", \"-z\", \"+z\"]"),
        ("boundaries.inflow.velocity", "[0.5, 0.0, 0.0]"),
        ("boundaries.inflow.ramp", "0.3"),
        ("time.t_end", "0.6"),
    ]);
    let mut sim = AnySimulation::new(&c, "test").unwrap();
    let start = books(&sim).0;
    sim.run(f64::INFINITY, None, |_| true);
    let s = sim.summary();
    assert_eq!(s.status, sph_core::report::Status::Ok, "{:?}", s.diagnosis);
    let (held, mass_in, mass_out) = books(&sim);
    assert!(mass_in > 0.0 && mass_out > 0.0, "in {mass_in}, out {mass_out}");
    assert!((held - (start + mass_in - mass_out)).abs() < 1e-9 * start);
    assert_eq!(s.particles_lost, 0);
}

#[test]
fn bad_open_boundaries_are_refused_with_the_key_at_fault() {
    let text = std::fs::read_to_string(format!("{}/../../cases/channel_open.toml", env!("CARGO_MANIFEST_DIR"))).unwrap();
    let fails = |overrides: &[(&str, &str)], key: &str, says: &str| {
        let o: Vec<(String, String)> = overrides.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
        let e = match Case::from_toml(&text, &o) {
            Err(e) => e.to_string(),
            Ok(c) => AnySimulation::new(&c, "x")
                .err()
                .unwrap_or_else(|| panic!("{overrides:?} accepted"))
                .to_string(),
        };
        assert!(e.contains(key) && e.contains(says), "{overrides:?}: {e}");
    };
    fails(
        &[("domain.periodic", "[true, false]")],
        "boundaries.inflow.face",
        "periodic along x",
    );
    fails(
        &[("boundaries.inflow.velocity", "[-1.0, 0.0]")],
        "boundaries.inflow.velocity",
        "point into the domain",
    );
    fails(
        &[("boundaries.inflow.velocity", "[1.0, 0.5]")],
        "boundaries.inflow.velocity",
        "normal to face -x",
    );
    fails(
        &[("boundaries.outflow.face", "\"-x\"")],
        "boundaries.outflow.face",
        "open on that face already",
    );
    fails(
        &[
            ("boundaries.outflow.kind", "\"inlet\""),
            ("boundaries.outflow.velocity", "[-1.0, 0.0]"),
        ],
        "boundaries.inflow.kind",
        "needs an outlet",
    );
    fails(
        &[("boundaries.outflow.face", "\"+z\"")],
        "boundaries.outflow.face",
        "must be one of",
    );
    fails(
        &[("boundaries.inflow.pressure", "5.0")],
        "boundaries.inflow.pressure",
        "takes its pressure from the fluid",
    );
    fails(
        &[("boundaries.outflow.velocity", "[1.0, 0.0]")],
        "boundaries.outflow.velocity",
        "takes its velocity from the fluid",
    );
    fails(
        &[
            ("boundaries.inflow.velocity.direction", "\"y\""),
            ("boundaries.inflow.velocity.across", "\"x\""),
        ],
        "boundaries.inflow.velocity.direction",
        "drives the flow along x",
    );
    fails(&[("boundaries.inflow.speed", "1.0")], "boundaries.inflow.speed", "unknown key");
    fails(
        &[("boundaries.plates.faces", "[\"-x\", \"-y\", \"+y\"]")],
        "boundaries.plates.faces",
        "where boundaries.inflow is open",
    );
    fails(
        &[
            ("boundaries.pier.shape", "\"sphere\""),
            ("boundaries.pier.centre", "[-0.05, 0.5]"),
            ("boundaries.pier.radius", "0.1"),
            ("boundaries.pier.solid", "true"),
        ],
        "boundaries.inflow",
        "holds wall particles of boundaries.pier",
    );
}
