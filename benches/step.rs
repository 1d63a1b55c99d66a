//! One full time step (predictor-corrector: two rate evaluations, the grid rebuilt for each)
//! of Poiseuille flow and of the dam break, at about 1e4, 1e5 and 1e6 particles, in particles
//! per second. The scene advances from one iteration to the next.

mod common;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use sph_core::{AnySimulation, Case};

fn bench_case(c: &mut Criterion, name: &str, case: impl Fn(usize) -> Option<Case>) {
    let mut group = c.benchmark_group(format!("step/{name}"));
    group.sample_size(10);
    for (label, n) in common::SIZES {
        let Some(case) = case(n) else { return };
        let mut sim = AnySimulation::new(&case, name).unwrap();
        let counts = sim.summary().particles;
        group.throughput(Throughput::Elements((counts.fluid + counts.wall) as u64));
        group.bench_function(BenchmarkId::from_parameter(label), |b| {
            b.iter(|| sim.run(f64::INFINITY, Some(1), |_| true))
        });
    }
    group.finish();
}

fn step(c: &mut Criterion) {
    bench_case(c, "poiseuille", |n| Some(common::poiseuille(n, &[])));
    bench_case(c, "dam_break", common::dam_break);
}

criterion_group!(benches, step);
criterion_main!(benches);
