//! What watches a run implements [`Observer`]: it sees the state after every step and the
//! final state, and may stop the run, by returning [`Flow::Stop`] or an error (the one way to
//! report a failure: stepping stops, every observer still finishes, and the first error is the
//! run's). `()` watches nothing. The observers of `sph run`: the progress display, the
//! snapshots and checkpoints ([`crate::recording`]), the animation ([`crate::animation`]) and
//! the signals ([`Signals`]).

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use anyhow::{Context, Result};
use signal_hook::consts::{SIGINT, SIGTERM};
use sph_core::report::Status;
use sph_core::{AnySimulation, View};

use crate::progress::Progress;

/// Whether the run goes on after a step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Flow {
    Continue,
    Stop,
}

/// Something that watches a run; every method has a default that does nothing.
pub trait Observer {
    /// Sees the state after a step; [`Flow::Stop`] or an error stops the run.
    fn step(&mut self, _view: &dyn View) -> Result<Flow> {
        Ok(Flow::Continue)
    }

    /// Sees the final state once stepping has stopped, however it stopped.
    fn finish(&mut self, _sim: &AnySimulation) -> Result<()> {
        Ok(())
    }
}

impl Observer for () {}

impl<O: Observer> Observer for Option<O> {
    fn step(&mut self, view: &dyn View) -> Result<Flow> {
        self.as_mut().map_or(Ok(Flow::Continue), |o| o.step(view))
    }

    fn finish(&mut self, sim: &AnySimulation) -> Result<()> {
        self.as_mut().map_or(Ok(()), |o| o.finish(sim))
    }
}

/// Runs `sim` until its end, `max_steps` more steps, or an observer stops it, showing every
/// step to every observer; then lets each finish. The first error of any of them is returned.
pub fn run(sim: &mut AnySimulation, max_steps: Option<u64>, observers: &mut [&mut dyn Observer]) -> Result<()> {
    let mut failure = None;
    sim.run(f64::INFINITY, max_steps, |view| {
        let mut go = true;
        for o in observers.iter_mut() {
            match o.step(view) {
                Ok(flow) => go &= flow == Flow::Continue,
                Err(e) => {
                    failure.get_or_insert(e);
                    go = false;
                }
            }
        }
        go
    });
    for o in observers.iter_mut() {
        if let Err(e) = o.finish(sim) {
            failure.get_or_insert(e);
        }
    }
    failure.map_or(Ok(()), Err)
}

impl Observer for Progress {
    fn step(&mut self, view: &dyn View) -> Result<Flow> {
        self.update(view);
        Ok(Flow::Continue)
    }

    fn finish(&mut self, _sim: &AnySimulation) -> Result<()> {
        Progress::finish(self);
        Ok(())
    }
}

/// A signal that stops a run: the final state, checkpoint and summary are still written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stopped {
    /// SIGINT (Ctrl-C).
    Interrupted,
    /// SIGTERM (what a batch scheduler sends at the end of a job's time).
    Terminated,
    /// SIGHUP (the terminal went away).
    HungUp,
}

impl Stopped {
    /// summary.json's `status`.
    pub fn status(self) -> Status {
        match self {
            Self::Interrupted => Status::Interrupted,
            Self::Terminated | Self::HungUp => Status::Terminated,
        }
    }

    /// The exit status: 128 + the signal's number (2, 15, 1).
    pub fn exit_code(self) -> u8 {
        match self {
            Self::Interrupted => 130,
            Self::Terminated => 143,
            Self::HungUp => 129,
        }
    }
}

#[cfg(unix)]
fn hangup() -> Option<i32> {
    Some(signal_hook::consts::SIGHUP)
}

#[cfg(not(unix))]
fn hangup() -> Option<i32> {
    None
}

/// Catches SIGINT, SIGTERM and SIGHUP: the first stops the run after the step under way; a
/// second exits at once with 128 + its number.
pub struct Signals {
    /// The number of the last signal caught, 0 before one.
    caught: Arc<AtomicUsize>,
}

impl Signals {
    pub fn catch() -> Result<Self> {
        let caught = Arc::new(AtomicUsize::new(0));
        let armed = Arc::new(AtomicBool::new(false));
        for signal in [SIGINT, SIGTERM].into_iter().chain(hangup()) {
            // in this order: the second signal exits, the first only arms that exit
            signal_hook::flag::register_conditional_shutdown(signal, 128 + signal, armed.clone())
                .and_then(|_| signal_hook::flag::register(signal, armed.clone()))
                .and_then(|_| signal_hook::flag::register_usize(signal, caught.clone(), signal as usize))
                .with_context(|| format!("cannot catch signal {signal}"))?;
        }
        Ok(Self { caught })
    }

    /// The signal that stopped the run, if one did.
    pub fn stopped(&self) -> Option<Stopped> {
        match self.caught.load(Ordering::SeqCst) as i32 {
            0 => None,
            SIGINT => Some(Stopped::Interrupted),
            SIGTERM => Some(Stopped::Terminated),
            _ => Some(Stopped::HungUp),
        }
    }
}

impl Observer for Signals {
    fn step(&mut self, _view: &dyn View) -> Result<Flow> {
        Ok(match self.stopped() {
            Some(_) => Flow::Stop,
            None => Flow::Continue,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Counts the steps it sees and stops or fails at a given one.
    struct Until {
        seen: u64,
        stop_at: u64,
        fail: bool,
        finished: bool,
    }

    impl Observer for Until {
        fn step(&mut self, _view: &dyn View) -> Result<Flow> {
            self.seen += 1;
            match (self.seen == self.stop_at, self.fail) {
                (true, true) => anyhow::bail!("failed at step {}", self.seen),
                (true, false) => Ok(Flow::Stop),
                _ => Ok(Flow::Continue),
            }
        }

        fn finish(&mut self, _sim: &AnySimulation) -> Result<()> {
            self.finished = true;
            Ok(())
        }
    }

    fn sim() -> AnySimulation {
        let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../cases/poiseuille.toml")).unwrap();
        let case = sph_core::Case::from_toml(&text, &[("particles.spacing".into(), "0.05".into())]).unwrap();
        AnySimulation::new(&case, "poiseuille").unwrap()
    }

    #[test]
    fn a_stop_or_an_error_ends_the_run_and_every_observer_finishes() {
        for fail in [false, true] {
            let mut sim = sim();
            let mut a = Until {
                seen: 0,
                stop_at: 3,
                fail,
                finished: false,
            };
            let mut b = Until {
                seen: 0,
                stop_at: 0,
                fail: false,
                finished: false,
            };
            let result = run(&mut sim, Some(10), &mut [&mut a, &mut (), &mut b]);
            assert_eq!(result.is_err(), fail);
            assert_eq!((sim.steps(), a.seen, b.seen), (3, 3, 3), "every observer sees the last step");
            assert!(a.finished && b.finished);
        }
    }
}
