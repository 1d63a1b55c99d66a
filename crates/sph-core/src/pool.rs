//! The rayon pool the steps run in.

use std::sync::OnceLock;

/// Per-particle loops of cheap work are split into rayon tasks of at least this many
/// particles: smaller tasks cost more to schedule (waking a pool thread takes tens of
/// microseconds) than to run.
pub const MIN_LEN: usize = 8192;

/// Runs `f` on a thread of the process's rayon pool (of `RAYON_NUM_THREADS` threads, else one
/// a core, made at the first call), so that each parallel loop of a step starts inside the
/// pool: started from a thread outside it, the caller wakes a pool thread and sleeps until it
/// is done, two context switches per loop (a tenth of a small case's time on one thread).
/// Without a pool, `f` runs on the calling thread.
pub fn in_pool<T: Send>(f: impl FnOnce() -> T + Send) -> T {
    static POOL: OnceLock<Option<rayon::ThreadPool>> = OnceLock::new();
    match POOL.get_or_init(|| rayon::ThreadPoolBuilder::new().build().ok()) {
        Some(pool) => pool.install(f),
        None => f(),
    }
}
