//! The dam break at coarse resolution (a/20) against Martin & Moyce's experiment.

mod common;

use common::{case, run};
use sph_core::AnySimulation;
use sph_core::physics::eos::Tait;

#[test]
fn front_and_height_follow_martin_and_moyce() {
    let sim = run(&case("dam_break.toml", &[("particles.spacing", "0.0028575")]));
    let s = sim.summary();
    assert_eq!(s.particles_lost, 0);
    assert!(s.time * (9.81f64 / 0.05715).sqrt() >= 10.0, "ran to t √(g/a) = 10");
    let rms = |name: &str| s.reference_errors.iter().find(|e| e.name == name).map(|e| e.rms).expect(name);
    assert!(rms("height") <= 0.03, "{:?}", s.reference_errors);
    let front = rms("front_t3");
    assert!(front <= 0.3, "front rms over T ≤ 3: {front}");
    // SPH fronts lead the experiment
    let series = sim.reference_series().expect("the Martin & Moyce series");
    let (big_t, z) = (series.column(0), series.column(1));
    let at = |t: f64| z[big_t.iter().position(|&s| s >= t).unwrap()];
    assert!(at(2.0) > 2.33 - 0.05, "front at T = 2: {}", at(2.0));
}

#[test]
fn a_hydrostatic_start_keeps_the_column_still() {
    // from ρ₀ the whole column falls freely until sound crosses it; from hydrostatic density its
    // upper back part barely moves (in 1 ms the collapse of the front face has travelled c₀ · 1 ms
    // = a/3 into the column, not yet to its back half)
    let settle = |pressure: &str| {
        let sim = run(&case(
            "dam_break.toml",
            &[
                ("particles.spacing", "0.0028575"),
                ("time.t_end", "0.001"),
                ("blocks.column.pressure", pressure),
            ],
        ));
        let f = sim.fields();
        let (mut sum, mut n) = (0.0, 0);
        for ((x, v), k) in f.positions.chunks(2).zip(f.velocities.chunks(2)).zip(&f.kind) {
            if *k == 0 && x[0] < 0.5 * 0.05715 && x[1] > 0.05715 {
                sum += v[1].abs();
                n += 1;
            }
        }
        sum / n as f64
    };
    let (still, falling) = (settle("\"hydrostatic\""), settle("0.0"));
    assert!(still < 0.2 * falling, "hydrostatic {still} m/s, from rest density {falling} m/s");
    // free fall for 1 ms
    assert!((falling - 9.81e-3).abs() < 2e-3, "{falling}");
}

#[test]
fn the_first_state_has_the_pressure_of_its_density() {
    let case = case("dam_break.toml", &[("particles.spacing", "0.0028575")]);
    let sim = AnySimulation::new(&case, "test").unwrap();
    let eos = Tait::new(case.fluid.density, sim.summary().sound_speed, case.fluid.gamma);
    let f = sim.fields();
    assert!(
        f.pressure.iter().any(|&p| p > 0.0),
        "a hydrostatic column is under pressure at t = 0"
    );
    for (p, rho) in f.pressure.iter().zip(&f.density) {
        assert_eq!(*p, eos.pressure(*rho), "ρ = {rho}");
    }
}

/// The largest ratio of a wall particle's pressure to the hydrostatic pressure of the fluid
/// above it, ρ₀ |g| (η − y_w), η the highest fluid particle within 3Δx across of the wall
/// particle's nearest fluid particle and the column taken no lower than one spacing, over the
/// wall particles within 3Δx of the fluid (as `scripts/wall_pressure.py` measures it).
fn worst_wall_pressure_ratio(f: &sph_core::Fields, dx: f64) -> f64 {
    let at = |i: usize| [f.positions[2 * i], f.positions[2 * i + 1]];
    let fluid: Vec<[f64; 2]> = (0..f.kind.len()).filter(|&i| f.kind[i] == 0).map(at).collect();
    let mut worst: f64 = 0.0;
    for w in (0..f.kind.len()).filter(|&i| f.kind[i] == 1) {
        let x = at(w);
        let r2 = |q: &[f64; 2]| (q[0] - x[0]).powi(2) + (q[1] - x[1]).powi(2);
        let nearest = fluid.iter().min_by(|a, b| r2(a).total_cmp(&r2(b))).unwrap();
        if r2(nearest) >= (3.0 * dx).powi(2) {
            continue;
        }
        let eta = fluid
            .iter()
            .filter(|q| (q[0] - nearest[0]).abs() <= 3.0 * dx)
            .map(|q| q[1])
            .fold(f64::NEG_INFINITY, f64::max);
        let hydrostatic = 1000.0 * 9.81 * (eta - x[1]).max(dx);
        worst = worst.max(f.pressure[w] / hydrostatic);
    }
    worst
}

#[test]
fn extrapolated_wall_pressure_follows_the_fluid_above_it() {
    // a/20 while the column collapses, before the front meets the far wall (t ≈ 0.17 s)
    let worst = |pressure: &str| {
        let case = case(
            "dam_break.toml",
            &[("particles.spacing", "0.0028575"), ("walls.pressure", pressure)],
        );
        let mut sim = AnySimulation::new(&case, "test").unwrap();
        let mut worst: f64 = 0.0;
        for t in [0.03, 0.06, 0.09, 0.12, 0.15] {
            sim.run(t, None, |_| true);
            worst = worst.max(worst_wall_pressure_ratio(&sim.fields(), 0.0028575));
        }
        assert_eq!(sim.summary().particles_lost, 0);
        worst
    };
    let (smooth, spiky) = (worst("\"extrapolated\""), worst("\"continuity\""));
    assert!(smooth <= 3.0, "extrapolated: p_w up to {smooth} × the hydrostatic pressure above");
    // the measure sees the continuity equation's spikes
    assert!(spiky > 5.0, "continuity: {spiky}");
}
