//! The cell grid and the Verlet lists on Poiseuille scenes of about 1e4, 1e5 and 1e6
//! particles: a rebuild of each, and a full neighbour sweep of each (every particle visits its
//! neighbours and sums 1/r²), in particles per second.

mod common;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use sph_core::domain::Domain;
use sph_core::grid::Grid;
use sph_core::kernel::{Kernel, Smoothing};
use sph_core::neighbours::NeighbourList;
use sph_core::particles::Vector;
use sph_core::scene;

/// The scene's fluid and wall positions, a grid and Verlet lists over its channel (periodic
/// along x).
fn setup(n: usize) -> (Vec<Vector<2>>, Grid<2>, NeighbourList<2>) {
    let case = common::poiseuille(n, &[]);
    let sim = scene::build::<2>(&case, "bench").unwrap();
    let pos = sim.particles().pos.clone();
    let dx = case.particles.spacing;
    let radius = Smoothing::<2>::new(case.particles.smoothing_ratio * dx).radius();
    // the channel's box: the fluid lattice's cell centres sit half a spacing inside it
    let fluid = &pos[..sim.counts().fluid];
    let (x_max, y_max) = fluid.iter().fold((0.0f64, 0.0f64), |(x, y), p| (x.max(p[0]), y.max(p[1])));
    let domain = Domain {
        lo: Vector::<2>::zeros(),
        hi: Vector::<2>::new(x_max + 0.5 * dx, y_max + 0.5 * dx),
        periodic: [true, false],
    };
    let skin = NeighbourList::skin_for(&domain, radius, scene::SKIN * radius);
    let lists = NeighbourList::new(domain, radius, skin, radius + dx, pos.len());
    (pos, Grid::new(domain, radius, radius + dx), lists)
}

fn grid(c: &mut Criterion) {
    let mut group = c.benchmark_group("grid");
    group.sample_size(10);
    for (label, n) in common::SIZES {
        let (pos, mut grid, mut lists) = setup(n);
        group.throughput(Throughput::Elements(pos.len() as u64));
        group.bench_function(BenchmarkId::new("build", label), |b| b.iter(|| grid.build(&pos)));
        grid.build(&pos);
        group.bench_function(BenchmarkId::new("sweep", label), |b| {
            b.iter(|| {
                pos.iter()
                    .map(|x| {
                        let mut sum = 0.0;
                        grid.for_each_neighbour(x, &pos, |_, _, r2| sum += 1.0 / (r2 + 1e-12));
                        sum
                    })
                    .sum::<f64>()
            })
        });
        group.bench_function(BenchmarkId::new("list_build", label), |b| {
            b.iter(|| {
                lists.invalidate();
                lists.update(&pos);
            })
        });
        group.bench_function(BenchmarkId::new("list_sweep", label), |b| {
            b.iter(|| {
                (0..pos.len())
                    .map(|a| {
                        let mut sum = 0.0;
                        lists.for_each_neighbour(a, &pos, |_, _, r2| sum += 1.0 / (r2 + 1e-12));
                        sum
                    })
                    .sum::<f64>()
            })
        });
    }
    group.finish();
}

criterion_group!(benches, grid);
criterion_main!(benches);
