//! A term the scene leaves out costs nothing. One Poiseuille step at about 1e5 particles with
//! density diffusion and artificial viscosity
//! - absent: the case has no `[stabilisation]` keys;
//! - off: both set to 0 in the config, which builds the same pair loop as absent (the terms are
//!   zero-sized types compiled out, not an `if` per pair), so it must time the same;
//! - on: both at a negligible 1e-9, which changes nothing in the flow but runs the terms: what
//!   they would cost if "off" still evaluated them.

mod common;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use sph_core::AnySimulation;

fn disabled_terms(c: &mut Criterion) {
    let mut group = c.benchmark_group("disabled_terms");
    group.sample_size(10);
    let variants = [("absent", None), ("off", Some("0.0")), ("on", Some("1e-9"))];
    for (label, value) in variants {
        let extra: Vec<(&str, String)> = value
            .map(|v| {
                vec![
                    ("stabilisation.density_diffusion", v.to_string()),
                    ("stabilisation.artificial_viscosity", v.to_string()),
                ]
            })
            .unwrap_or_default();
        let case = common::poiseuille(100_000, &extra);
        let mut sim = AnySimulation::new(&case, "bench").unwrap();
        let counts = sim.summary().particles;
        group.throughput(Throughput::Elements((counts.fluid + counts.wall) as u64));
        group.bench_function(label, |b| b.iter(|| sim.run(f64::INFINITY, Some(1), |_| true)));
    }
    group.finish();
}

criterion_group!(benches, disabled_terms);
criterion_main!(benches);
