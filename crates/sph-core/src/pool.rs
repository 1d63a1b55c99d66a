//! The rayon pool the steps run in.

use std::sync::OnceLock;

use rayon::iter::{IndexedParallelIterator, MinLen};

/// A per-particle loop of cheap work over at most this many particles runs as one rayon task:
/// splitting it costs more (waking a pool thread takes tens of microseconds) than it saves.
pub const MIN_LEN: usize = 8192;

/// The least task of a longer loop of cheap work: small enough that a thread woken late still
/// takes its share, and that the threads finish close together.
pub const GRAIN: usize = 2048;

/// How a per-particle loop of cheap work is split ([`MIN_LEN`], [`GRAIN`]).
pub trait Cheap: IndexedParallelIterator {
    fn cheap(self) -> MinLen<Self> {
        let least = if self.len() <= MIN_LEN { MIN_LEN } else { GRAIN };
        self.with_min_len(least)
    }
}

impl<I: IndexedParallelIterator> Cheap for I {}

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
