//! `sph run` split among the processes of an MPI job (`mpirun -np N sph run CASE.toml`, with
//! the cargo feature `mpi`): every process builds the scene (or resumes the checkpoint) and
//! keeps its box's share ([`sph_core::decomposition`]); process 0 shows the progress and writes
//! the snapshots, checkpoints, summary and pictures from the state gathered from all.
//!
//! Every decision that ends the run is taken together: an error of any process before the
//! steps (its case, its checkpoint, the output folder) is every process's, with process 0's
//! message where it has one; an instability is found by all (the core reduces the monitors);
//! a signal or a failed write stops all after the step; a panic aborts the job.

use std::path::Path;
use std::process::ExitCode;

use anyhow::{Context, Result};
use mpi::Count;
use mpi::collective::Root as _;
use mpi::datatype::{Partition, PartitionMut};
use mpi::topology::{Communicator as _, SimpleCommunicator};
use mpi::traits::*;
use sph_core::config::case_name;
use sph_core::decomposition::{self, Communicator};
use sph_core::{AnySimulation, Case, Checkpoint};

use crate::observe::{Flow, Observer, Signals};
use crate::{RunArgs, clean, load_case, plots, progress, recording};

/// `MPI_COMM_WORLD`.
pub struct World;

fn world() -> SimpleCommunicator {
    SimpleCommunicator::world()
}

/// The offset of each part in a buffer of parts of these sizes.
fn offsets(counts: &[Count]) -> Vec<Count> {
    counts.iter().scan(0, |at, &c| Some(std::mem::replace(at, *at + c))).collect()
}

/// Cuts `buf` into parts of these sizes, each less its first byte.
fn parts(buf: &[u8], counts: &[Count]) -> Vec<Vec<u8>> {
    let mut at = 0;
    counts
        .iter()
        .map(|&c| {
            let part = buf[at + 1..at + c as usize].to_vec();
            at += c as usize;
            part
        })
        .collect()
}

/// `bytes` after one byte: Open MPI refuses a collective whose buffers are all empty.
fn padded(bytes: &[u8]) -> Vec<u8> {
    [&[0], bytes].concat()
}

impl Communicator for World {
    fn rank(&self) -> usize {
        world().rank() as usize
    }

    fn size(&self) -> usize {
        world().size() as usize
    }

    fn all_gather(&self, bytes: &[u8]) -> Vec<Vec<u8>> {
        let w = world();
        let bytes = padded(bytes);
        let mut counts = vec![0 as Count; w.size() as usize];
        w.all_gather_into(&(bytes.len() as Count), &mut counts[..]);
        let mut buf = vec![0u8; counts.iter().map(|&c| c as usize).sum()];
        let displs = offsets(&counts);
        w.all_gather_varcount_into(&bytes[..], &mut PartitionMut::new(&mut buf[..], &counts[..], &displs[..]));
        parts(&buf, &counts)
    }

    fn gather(&self, bytes: &[u8]) -> Vec<Vec<u8>> {
        let w = world();
        let root = w.process_at_rank(0);
        let bytes = padded(bytes);
        let count = bytes.len() as Count;
        if w.rank() != 0 {
            root.gather_into(&count);
            root.gather_varcount_into(&bytes[..]);
            return Vec::new();
        }
        let mut counts = vec![0 as Count; w.size() as usize];
        root.gather_into_root(&count, &mut counts[..]);
        let mut buf = vec![0u8; counts.iter().map(|&c| c as usize).sum()];
        let displs = offsets(&counts);
        root.gather_varcount_into_root(&bytes[..], &mut PartitionMut::new(&mut buf[..], &counts[..], &displs[..]));
        parts(&buf, &counts)
    }

    fn all_to_all(&self, outgoing: &[Vec<u8>]) -> Vec<Vec<u8>> {
        let w = world();
        let outgoing: Vec<Vec<u8>> = outgoing.iter().map(|o| padded(o)).collect();
        let sent: Vec<Count> = outgoing.iter().map(|o| o.len() as Count).collect();
        let mut got = vec![0 as Count; w.size() as usize];
        w.all_to_all_into(&sent[..], &mut got[..]);
        let send = outgoing.concat();
        let mut buf = vec![0u8; got.iter().map(|&c| c as usize).sum()];
        let (sent_at, got_at) = (offsets(&sent), offsets(&got));
        w.all_to_all_varcount_into(
            &Partition::new(&send[..], &sent[..], &sent_at[..]),
            &mut PartitionMut::new(&mut buf[..], &got[..], &got_at[..]),
        );
        parts(&buf, &got)
    }
}

/// Aborts the whole job when a process panics, so that none waits for it.
pub fn abort_on_panic() {
    let report = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        report(info);
        world().abort(101);
    }));
}

/// `result` where every process succeeded; else every process's error is the first failing
/// process's.
fn together<T>(result: Result<T>) -> Result<T> {
    let text = result.as_ref().err().map(|e| format!("{e:#}"));
    match decomposition::first(&World, text.as_deref()) {
        None => result,
        Some(first) => Err(anyhow::anyhow!(first)),
    }
}

/// When snapshots are due, by the rule of [`sph_core::output::Snapshots`].
struct Schedule {
    interval: Option<f64>,
    next: f64,
}

impl Schedule {
    fn new(case: &Case, time: f64) -> Self {
        let mut s = Self {
            interval: case.output.as_ref().and_then(|o| o.snapshot_interval),
            next: 0.0,
        };
        s.after(time);
        s
    }

    fn after(&mut self, time: f64) {
        if let Some(interval) = self.interval {
            self.next = ((time / interval + 1e-9).floor() + 1.0) * interval;
        }
    }

    fn due(&mut self, time: f64) -> bool {
        let due = self.interval.is_some_and(|i| time >= self.next - 1e-9 * i);
        if due {
            self.after(time);
        }
        due
    }
}

/// What process 0 keeps: the whole scene, which takes the gathered states, and its observers.
struct Root {
    whole: AnySimulation,
    case: Case,
    progress: progress::Progress,
    recording: recording::Recording,
}

impl Root {
    /// Puts the gathered `state` into the whole scene.
    fn take(&mut self, state: Checkpoint) -> Result<()> {
        self.whole.resume(&self.case, state).context("the gathered state")
    }
}

/// Runs the case of `args` split among the processes of the MPI job.
pub fn run(args: RunArgs) -> Result<ExitCode> {
    let rank = World.rank();
    let root = rank == 0;
    let quiet = args.quiet || !root;
    let case = together(load_case(&args.case, &args.set))?;
    if let Some(open) = case.boundaries.open.keys().next().filter(|_| World.size() > 1) {
        anyhow::bail!(
            "{}: boundaries.{open}: open boundaries (inlets and outlets) run on one process only, not split among {} (run without mpirun)",
            args.case.display(),
            World.size()
        );
    }
    let name = case_name(&args.case);
    let out = args.out.clone().unwrap_or_else(|| Path::new("out").join(&name));
    let build = || -> Result<AnySimulation> {
        let mut sim = AnySimulation::new(&case, &name).map_err(|e| anyhow::anyhow!("{}: {e}", args.case.display()))?;
        if let Some(path) = &args.resume {
            let checkpoint = Checkpoint::read(path)?;
            sim.resume(&case, checkpoint)
                .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        }
        Ok(sim)
    };
    let mut sim = together(build())?;
    let text = sph_core::checkpoint::case_text(&case)?;
    let start = || -> Result<Option<Root>> {
        if !root {
            return Ok(None);
        }
        if args.resume.is_none() {
            let removed = clean::clear(&out)?;
            if !quiet && !removed.is_empty() {
                eprintln!("{}: removed the {} outputs of an earlier run", out.display(), removed.len());
            }
        }
        std::fs::create_dir_all(&out).with_context(|| format!("{}: cannot create the output folder", out.display()))?;
        let whole = build()?;
        let recording = recording::Recording::start(&out, &args.case, &case, &whole, args.resume.is_some())?;
        Ok(Some(Root {
            whole,
            case: case.clone(),
            progress: progress::Progress::new(quiet, sim.steps(), sim.warnings().len()),
            recording,
        }))
    };
    let mut root_part = together(start())?;
    if let Some(r) = &root_part {
        let s = r.whole.summary();
        if !quiet {
            crate::starting(&s, &format!(", {} processes", World.size()));
        }
    }
    sim.distribute(Box::new(World));
    let mut signals = Signals::catch()?;
    let mut schedule = Schedule::new(&case, sim.time());
    let mut failure: Option<anyhow::Error> = None;
    sim.run(f64::INFINITY, args.max_steps, |view| {
        let mut stop = !matches!(signals.step(view), Ok(Flow::Continue));
        let due = schedule.due(view.time());
        let state = due.then(|| view.checkpoint(&text));
        if let Some(r) = &mut root_part {
            r.progress.update(view);
            let written = match state {
                Some(state) => r.take(state).and_then(|()| r.recording.step(r.whole.view())),
                None => Ok(Flow::Continue),
            };
            if let Err(e) = written {
                failure.get_or_insert(e);
                stop = true;
            }
        }
        !decomposition::any(&World, stop)
    });
    let state = sim.checkpoint(&text);
    let shares = sim.decomposition();
    let Some(mut r) = root_part else {
        return Ok(crate::ending(&args.case, sim.diagnosis(), signals.stopped(), false));
    };
    r.progress.finish();
    r.take(state)?;
    r.recording.finish(&r.whole)?;
    if let Some(e) = failure {
        return Err(e);
    }
    let mut summary = r.whole.summary();
    summary.decomposition = shares;
    let stopped = signals.stopped();
    if let Some(s) = stopped {
        summary.status = s.status();
    }
    sph_core::output::write_all(&out, &case, &r.whole, &summary)?;
    if args.plots {
        plots::write_all(&out.join("plots"), &r.whole, &summary)?;
    }
    if !quiet {
        for e in &summary.errors {
            eprintln!(
                "  t = {:.4e} s: {} l2_rel {:.3e}, linf_rel {:.3e}",
                e.time, e.field, e.l2_rel, e.linf_rel
            );
        }
        eprintln!(
            "{}: {} after {} steps on {} processes, t = {:.4e} s, {:.2} s wall, {:.3e} particle-steps/s; wrote {}",
            summary.case,
            summary.status,
            summary.steps,
            World.size(),
            summary.time,
            summary.wall_seconds,
            summary.particle_steps_per_second,
            out.display()
        );
    }
    Ok(crate::ending(&args.case, summary.diagnosis.as_deref(), stopped, true))
}
