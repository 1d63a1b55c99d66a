//! `scene::build` of each shipped case (`cases/*.toml`, read from the case file so that models
//! resolve against it): the time from a checked case to a simulation ready to step.

use criterion::{Criterion, criterion_group, criterion_main};
use sph_core::{AnySimulation, Case};

fn build(c: &mut Criterion) {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../cases");
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    let mut group = c.benchmark_group("build");
    group.sample_size(10);
    for path in files {
        let case = Case::from_file(&path, &[]).unwrap();
        let name = path.file_stem().unwrap().to_string_lossy().to_string();
        group.bench_function(&name, |b| b.iter(|| AnySimulation::new(&case, &name).unwrap()));
    }
    group.finish();
}

criterion_group!(benches, build);
criterion_main!(benches);
