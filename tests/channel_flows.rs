//! Couette and Poiseuille flow at coarse resolution against their series solutions
//! (sph_core::analytic, itself tested against the diffusion equation).

mod common;

use common::{case, run};
use sph_core::kernel::Shape;

/// Errors (l2_rel) at the case's reference times, with those times in units of L²/ν.
fn errors(file: &str, overrides: &[(&str, &str)]) -> Vec<(f64, f64)> {
    let sim = run(&case(file, overrides));
    let t_visc = sim.reference().unwrap().flow.viscous_time();
    sim.summary().errors.iter().map(|e| (e.time / t_visc, e.l2_rel)).collect()
}

/// L/20, to 1.5 L²/ν; times 0.05, 0.1, 0.3, 1, 1.5 L²/ν.
const COARSE: &[(&str, &str)] = &[
    ("particles.spacing", "0.05"),
    ("reference.times", "[2.5, 5.0, 15.0, 50.0, 75.0]"),
    ("averaging.t_start", "50.0"),
];

fn assert_floors(errs: &[(f64, f64)], transient: f64, steady: f64) {
    assert_eq!(errs.len(), 5);
    for &(tau, e) in errs {
        let bound = if tau >= 1.0 { steady } else { transient };
        assert!(e <= bound, "l2_rel {e:.3e} > {bound} at t = {tau} L²/ν ({errs:?})");
    }
}

#[test]
fn couette_at_l20_follows_the_series() {
    assert_floors(&errors("couette.toml", COARSE), 0.02, 0.01);
}

#[test]
fn poiseuille_at_l20_follows_the_series() {
    assert_floors(&errors("poiseuille.toml", COARSE), 0.02, 0.01);
}

#[test]
fn mirror_walls_carry_the_couette_shear() {
    let mut o = COARSE.to_vec();
    o.push(("walls", "{ model = \"mirror\" }"));
    assert_floors(&errors("couette.toml", &o), 0.02, 0.01);
}

#[test]
fn rk4_gives_the_same_poiseuille_flow() {
    let mut o = COARSE.to_vec();
    o.push(("time.integrator", "\"rk4\""));
    assert_floors(&errors("poiseuille.toml", &o), 0.02, 0.01);
}

#[test]
fn lennard_jones_walls_exert_no_shear() {
    // the known limitation: a moving Lennard-Jones wall cannot drag the fluid
    let mut o = COARSE.to_vec();
    o.push(("walls", "{ model = \"lennard_jones\" }"));
    o.push(("time.t_end", "15.0"));
    o.push(("reference.times", "[15.0]"));
    let sim = run(&case("couette.toml", &o));
    let f = sim.fields();
    let max_u = f
        .velocities
        .chunks(2)
        .zip(&f.kind)
        .filter(|(_, k)| **k == 0)
        .map(|(v, _)| v[0].abs())
        .fold(0.0, f64::max);
    assert!(max_u < 1e-6, "fluid moved: {max_u}");
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let c = case(
        "poiseuille.toml",
        &[("particles.spacing", "0.05"), ("time.t_end", "1.0"), ("reference.times", "[1.0]")],
    );
    let state = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| run(&c).fields())
    };
    let one = state(1);
    assert!(one == state(2), "the state with 2 threads differs from 1");
    assert!(one == state(3), "the state with 3 threads differs from 1");
}

#[test]
fn three_dimensional_poiseuille_matches_the_2d_run() {
    // the flow is uniform along z: at the same spacing the 3D run follows the series as the 2D one
    let common = [
        ("particles.spacing", "0.125"),
        ("time.t_end", "5.0"),
        ("reference.times", "[2.5, 5.0]"),
        ("averaging.t_start", "5.0"),
    ];
    let with = |dimension: usize| {
        let mut o: Vec<(String, String)> = common.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
        o.extend(common::channel_box(dimension, 1.5, &["plates"]));
        if dimension == 3 {
            o.push(("forces.body".into(), "[0.16, 0.0, 0.0]".into()));
        }
        o
    };
    let e2 = run(&common::case_with("poiseuille.toml", &with(2))).summary().errors;
    let e3 = run(&common::case_with("poiseuille.toml", &with(3))).summary().errors;
    for (a, b) in e2.iter().zip(&e3) {
        assert!(
            b.l2_rel < 0.05 && (b.l2_rel - a.l2_rel).abs() < 0.2 * a.l2_rel,
            "2D {a:?}, 3D {b:?}"
        );
    }
}

#[test]
fn poiseuille_at_re_001_follows_the_series_at_l20() {
    // Re = U₀L/ν = 0.01 (ν = 0.01, F = 8νU₀, U₀ = 10⁻⁴), L/20, to L²/ν and 2 L²/ν, where the
    // particles stay near their lattice, with the default (quadratic) no-slip: 1.363e-6 and
    // 4.30e-9 (Morris's linear continuation: 3.0e-3 at L²/ν; without the first-moment
    // correction of the viscous sum, as the rows slide: 1.389e-6 and 2.52e-6)
    let o = [
        ("particles.spacing", "0.05"),
        ("fluid.viscosity", "0.01"),
        ("forces.body", "[8.0e-6, 0.0]"),
        ("fluid.max_speed", "1.0e-4"),
        ("time.t_end", "200.0"),
        ("reference.times", "[100.0, 200.0]"),
        ("averaging.t_start", "200.0"),
    ];
    let errs = errors("poiseuille.toml", &o);
    assert_eq!(errs.len(), 2);
    assert!(errs[0].1 < 1.42e-6, "l2_rel {:.3e} at t = L²/ν", errs[0].1);
    assert!(errs[1].1 < 5e-9, "l2_rel {:.3e} at t = 2 L²/ν", errs[1].1);
}

/// The case's Re = 50 at L/20 with `extra`, averaged over 85–100 s (the transient is down to
/// 1e-7 of the peak at 85 s): (time-averaged l2_rel at the rows, l2_rel at 100 s, kernel).
fn re_50_at_l20(extra: &[(&str, &str)]) -> (f64, f64, Shape) {
    let mut o = vec![
        ("particles.spacing", "0.05"),
        ("time.t_end", "100.0"),
        ("reference.times", "[100.0]"),
        ("averaging.t_start", "85.0"),
    ];
    o.extend_from_slice(extra);
    let s = run(&case("poiseuille.toml", &o)).summary();
    let mean = s
        .time_average_error
        .expect("a channel with a background grid reports its time average");
    assert_eq!(mean.field, "u_time_average");
    (mean.l2_rel, s.errors[0].l2_rel, s.kernel)
}

#[test]
fn poiseuille_at_re_50_holds_its_time_average_at_l20() {
    // The rows slide many spacings past each other and each instant's error is dominated by
    // that lattice noise (l2_rel 1.9e-5); the time average at the rows' particles is 1.93e-6.
    // Against the cell centres it would be 1.9e-5: the rows sit off them by up to 1.6e-4
    // spacings, alternately.
    let (mean, instant, kernel) = re_50_at_l20(&[]);
    assert_eq!(kernel, Shape::Quartic);
    assert!(mean < 2.5e-6, "time-averaged l2_rel {mean:.3e}");
    assert!(instant < 3e-5, "l2_rel {instant:.3e} at t = 100 s");
}

#[test]
fn wendland_kernel_holds_the_re_50_channel_ten_times_closer() {
    // Wendland's C4 kernel on the support 2.5h = 3.75Δx: its sums vary less with the sliding
    // rows' phase, and the time average is 1.64e-7 (the quartic's 1.93e-6), an instant
    // 3.78e-6 (1.9e-5)
    let (mean, instant, kernel) = re_50_at_l20(&[("particles.kernel", "\"wendland_c4\""), ("particles.smoothing_ratio", "1.5")]);
    assert_eq!(kernel, Shape::WendlandC4);
    assert!(mean < 3e-7, "time-averaged l2_rel {mean:.3e}");
    assert!(instant < 6e-6, "l2_rel {instant:.3e} at t = 100 s");
}
