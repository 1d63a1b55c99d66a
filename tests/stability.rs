//! Stiff and extreme cases (`cases/stability/`), the stability monitors and the state checksum.

mod common;

use common::{case, run};

#[test]
fn the_state_checksum_does_not_depend_on_the_thread_count() {
    let c = case("dam_break.toml", &[("particles.spacing", "0.0057150"), ("time.t_end", "0.05")]);
    let checksum = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| run(&c).summary().state_checksum)
    };
    let one = checksum(1);
    assert_eq!(one.len(), 16);
    assert_eq!(one, checksum(2));
    // and it sees the state: a run one step shorter differs
    let mut sim = sph_core::AnySimulation::new(&c, "test").unwrap();
    sim.run(f64::INFINITY, Some(run(&c).steps() - 1), |_, _| true);
    assert_ne!(one, sim.summary().state_checksum);
}
