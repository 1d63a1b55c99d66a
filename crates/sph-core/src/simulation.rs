//! A running scene: particles, the passes the scene needs, the integrator and the monitors.
//!
//! One evaluation of the rates: equation of state → mirror particles (if any) → cell grid (or
//! the Verlet lists, where the scene keeps them) → pair loop → Lennard-Jones repulsion (if any)
//! → wall backstop (if any) → body forces (if any).

mod initial;
mod state;

pub use initial::FluidField;

use std::time::Instant;

use rayon::prelude::*;

use crate::analytic::ChannelFlow;
use crate::averaging::BackgroundGrid;
use crate::config::MonitorAction;
use crate::dam_break::{Probe, Sample};
use crate::domain::Domain;
use crate::grid::Grid;
use crate::integrate::{Limits, Tableau};
use crate::kernel::Quartic;
use crate::monitors::{Monitors, Peaks, hint};
use crate::neighbours::{NeighbourList, Neighbours};
use crate::particles::{Kind, Particles, Vector};
use crate::physics::eos::Tait;
use crate::physics::rates::Rates;
use crate::physics::walls::{Backstop, ExtrapolatedPressure, LennardJones, Mirrors, Plane};
use crate::report::{Counts, Crossing, ErrorRecord, MAX_CROSSINGS, Profile, ProfileRow, StepStats, Summary};

/// How dt is chosen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TimeStep {
    Fixed(f64),
    /// `cfl` × the smallest of the stability limits, each step.
    Adaptive {
        cfl: f64,
    },
}

/// Everything the scene builder decides; the simulation only runs it.
pub struct Parts<const D: usize> {
    pub name: String,
    pub particles: Particles<D>,
    pub n_fluid: usize,
    pub domain: Domain<D>,
    pub grid: Grid<D>,
    /// Verlet lists for the pair loop, where the scene can keep them; else the grid is swept
    /// at each evaluation.
    pub neighbours: Option<Box<NeighbourList<D>>>,
    pub eos: Tait,
    /// Whether wall particles may take negative pressure (and so pull fluid onto the wall).
    pub wall_suction: bool,
    /// Wall pressure from the fluid (Adami et al. 2012) instead of from continuity.
    pub extrapolated: Option<ExtrapolatedPressure<D, Quartic<D>>>,
    pub h: f64,
    pub spacing: f64,
    pub nu: f64,
    pub rates: Box<dyn Rates<D>>,
    pub mirrors: Option<Mirrors<D>>,
    pub lennard_jones: Option<LennardJones<D>>,
    pub backstop: Option<Backstop<D>>,
    pub body: Option<Vector<D>>,
    pub tableau: Tableau,
    pub integrator: String,
    pub walls: String,
    pub time_step: TimeStep,
    pub t_end: f64,
    pub averaging: Option<BackgroundGrid<D>>,
    /// The reference solution and the times to report at.
    pub reference: Option<(ChannelFlow, Vec<f64>)>,
    /// Front and height measurements (dam break).
    pub probe: Option<Probe>,
    /// The walls: a fluid particle behind one has passed it and counts as lost.
    pub planes: Vec<Plane<D>>,
    pub passes: Vec<String>,
    pub monitors: Monitors<D>,
}

/// A scene in time.
pub struct Simulation<const D: usize> {
    s: Parts<D>,
    n_real: usize,
    time: f64,
    steps: u64,
    drho: Vec<f64>,
    acc: Vec<Vector<D>>,
    x0: Vec<Vector<D>>,
    v0: Vec<Vector<D>>,
    rho0: Vec<f64>,
    sum_x: Vec<Vector<D>>,
    sum_v: Vec<Vector<D>>,
    sum_rho: Vec<f64>,
    interactions: u64,
    max_accel: f64,
    errors: Vec<ErrorRecord>,
    profiles: Vec<Profile>,
    next_report: usize,
    diagnosis: Option<String>,
    wall_seconds: f64,
    dt_min: f64,
    dt_max: f64,
    limited_by: &'static str,
    /// The last step's dt.
    last_dt: f64,
    /// Private grid for profiles when the scene has no background grid.
    profile_grid: Option<BackgroundGrid<D>>,
    /// By creation index: whether the fluid particle has ever been behind a wall.
    lost: Vec<bool>,
    crossings: Vec<Crossing>,
    peaks: Peaks,
    /// The monitor that stopped the run, if one did.
    tripped: Option<&'static str>,
    /// Monitors beyond their bounds in a run that only warns, the first time each was.
    warnings: Vec<String>,
}

/// Per-particle updates are split into rayon tasks of at least this many particles: they are
/// cheap, and smaller tasks cost more to schedule than to run.
const MIN_LEN: usize = 8192;

/// Particles are sorted by cell every this many steps, so that neighbours sit close in memory.
const REORDER_EVERY: u64 = 25;

impl<const D: usize> Simulation<D> {
    pub fn new(parts: Parts<D>) -> Self {
        let n_real = parts.particles.len();
        let n_fluid = parts.n_fluid;
        let max_accel = parts.body.map_or(0.0, |b| b.norm());
        let profile_grid = match (&parts.reference, &parts.averaging) {
            (Some(_), None) => {
                let (lo, hi) = (parts.domain.lo, parts.domain.hi);
                Some(BackgroundGrid::new(lo, hi, parts.spacing, f64::INFINITY))
            }
            _ => None,
        };
        let mut sim = Self {
            n_real,
            time: 0.0,
            steps: 0,
            drho: vec![0.0; n_real],
            acc: vec![Vector::zeros(); n_fluid],
            x0: Vec::new(),
            v0: Vec::new(),
            rho0: Vec::new(),
            sum_x: vec![Vector::zeros(); n_real],
            sum_v: vec![Vector::zeros(); n_fluid],
            sum_rho: vec![0.0; n_real],
            interactions: 0,
            max_accel,
            errors: Vec::new(),
            profiles: Vec::new(),
            next_report: 0,
            diagnosis: None,
            wall_seconds: 0.0,
            dt_min: f64::INFINITY,
            dt_max: 0.0,
            limited_by: "none",
            last_dt: 0.0,
            profile_grid,
            lost: vec![false; n_fluid],
            crossings: Vec::new(),
            peaks: Peaks::default(),
            tripped: None,
            warnings: Vec::new(),
            s: parts,
        };
        // the initial state's pressure follows from its density, as every later state's does
        sim.pressures();
        sim
    }

    /// Simulated time.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The case's end time.
    pub fn t_end(&self) -> f64 {
        self.s.t_end
    }

    /// The last step's dt and the limit that set it.
    pub fn last_dt(&self) -> (f64, &'static str) {
        (self.last_dt, self.limited_by)
    }

    /// Whether the run has reached its end time or stopped on an instability.
    pub fn finished(&self) -> bool {
        self.diagnosis.is_some() || self.time >= self.s.t_end
    }

    /// Why the run stopped, if it went unstable.
    pub fn diagnosis(&self) -> Option<&str> {
        self.diagnosis.as_deref()
    }

    /// The fluid and wall particles (mirror particles, if any, follow them).
    pub fn particles(&self) -> &Particles<D> {
        &self.s.particles
    }

    /// Number of fluid and wall particles.
    pub fn counts(&self) -> Counts {
        Counts {
            fluid: self.s.n_fluid,
            wall: self.n_real - self.s.n_fluid,
        }
    }

    /// The background grid, if the case has one.
    pub fn averaging(&self) -> Option<&BackgroundGrid<D>> {
        self.s.averaging.as_ref()
    }

    /// Errors against the reference recorded so far.
    pub fn errors(&self) -> &[ErrorRecord] {
        &self.errors
    }

    /// Profiles recorded so far at the reference times.
    pub fn profiles(&self) -> &[Profile] {
        &self.profiles
    }

    /// The reference solution, if the case has one.
    pub fn reference(&self) -> Option<ChannelFlow> {
        self.s.reference.as_ref().map(|r| r.0)
    }

    /// The stability limits now.
    pub fn limits(&self) -> Limits {
        let wall = self.s.lennard_jones.as_ref().map_or(f64::INFINITY, |lj| lj.time_step_limit());
        Limits::new(self.s.h, self.s.eos.c0, self.s.nu, self.max_accel, wall)
    }

    /// The time step the next step would take, before it is clipped to an output time.
    pub fn next_dt(&mut self) -> f64 {
        match self.s.time_step {
            TimeStep::Fixed(dt) => dt,
            TimeStep::Adaptive { cfl } => {
                let (dt, by) = self.limits().min();
                self.limited_by = by;
                cfl * dt
            }
        }
    }

    /// Runs until `until` (or the end time, or `max_steps` more steps, or an instability, or
    /// `keep_going` says stop). Returns the number of steps taken.
    pub fn run(&mut self, until: f64, max_steps: Option<u64>, mut keep_going: impl FnMut(&Self) -> bool) -> u64 {
        let until = until.min(self.s.t_end);
        let start = Instant::now();
        let mut taken = 0;
        while self.time < until && self.diagnosis.is_none() && max_steps.is_none_or(|m| taken < m) {
            self.step_to(until);
            taken += 1;
            if !keep_going(self) {
                break;
            }
        }
        self.wall_seconds += start.elapsed().as_secs_f64();
        taken
    }

    /// One step, not past `until` nor the next reference time.
    fn step_to(&mut self, until: f64) {
        if self.steps == 0 {
            self.probe();
        }
        let mut target = until;
        if let Some(&t) = self.s.reference.as_ref().and_then(|(_, times)| times.get(self.next_report)) {
            target = target.min(t);
        }
        let mut dt = self.next_dt();
        let landing = self.time + dt >= target - 1e-9 * dt;
        if landing {
            dt = target - self.time;
        }
        self.advance(dt);
        let before = self.time;
        self.time = if landing { target } else { self.time + dt };
        self.steps += 1;
        self.last_dt = dt;
        self.dt_min = self.dt_min.min(dt);
        self.dt_max = self.dt_max.max(dt);
        let (hint, steps, time) = (hint(dt, &self.limits(), self.s.eos.c0), self.steps, self.time);
        let stop = |monitor: &str, problem: &str| {
            format!("{monitor} monitor: {problem} at step {steps} (t = {time:.6e} s, dt = {dt:.3e} s); {hint}")
        };
        let mut diagnosis = None;
        if let Some(problem) = self.non_finite() {
            diagnosis = Some(("non_finite", stop("non_finite", &problem)));
        } else {
            for trip in self.s.monitors.check(&self.s.particles, self.s.n_fluid, &mut self.peaks) {
                let text = stop(
                    trip.monitor,
                    &format!(
                        "{} = {:.4e} exceeds monitors.{} = {}",
                        trip.what,
                        trip.value,
                        key(trip.monitor),
                        trip.bound
                    ),
                );
                match self.s.monitors.action {
                    MonitorAction::Stop => {
                        diagnosis = Some((trip.monitor, text));
                        break;
                    }
                    MonitorAction::Warn => {
                        if !self.warnings.iter().any(|w| w.starts_with(trip.monitor)) {
                            self.warnings.push(text);
                        }
                    }
                }
            }
        }
        if let Some((monitor, text)) = diagnosis {
            self.restore();
            self.time = before;
            self.steps -= 1;
            self.tripped = Some(monitor);
            self.diagnosis = Some(format!(
                "{text}; the state kept is that of step {} (t = {before:.6e} s)",
                self.steps
            ));
            return;
        }
        if self.steps.is_multiple_of(REORDER_EVERY) {
            self.reorder();
        }
        if let Some(avg) = &mut self.s.averaging {
            avg.sample(&self.s.particles, self.time);
        }
        self.report();
        self.probe();
    }

    /// Measures front and height if the scene has a probe and a sample is due.
    fn probe(&mut self) {
        if let Some(probe) = &mut self.s.probe
            && probe.due(self.time)
        {
            self.s.particles.truncate(self.n_real);
            self.s.grid.build(&self.s.particles.pos);
            probe.sample(&self.s.particles, &self.s.grid, self.s.n_fluid, self.time);
        }
    }

    /// Front and height measurements so far (dam break).
    pub fn probe_samples(&self) -> &[Sample] {
        self.s.probe.as_ref().map_or(&[], |p| &p.samples)
    }

    /// Fluid particles that have been behind a wall at the end of some step.
    pub fn particles_lost(&self) -> usize {
        self.lost.iter().filter(|&&l| l).count()
    }

    /// Marks fluid particles behind a wall as lost, and returns the first non-finite or
    /// non-positive field of a fluid particle.
    fn non_finite(&mut self) -> Option<String> {
        let p = &self.s.particles;
        let planes = &self.s.planes;
        let behind: Vec<(usize, f64)> = (0..self.s.n_fluid)
            .into_par_iter()
            .with_min_len(MIN_LEN)
            .filter_map(|i| {
                let depth = planes.iter().map(|w| -w.distance(&p.pos[i])).fold(f64::NEG_INFINITY, f64::max);
                (depth > 0.0).then_some((i, depth))
            })
            .collect();
        for (i, depth) in behind {
            let id = p.id[i];
            if !std::mem::replace(&mut self.lost[id as usize], true) && self.crossings.len() < MAX_CROSSINGS {
                self.crossings.push(Crossing {
                    particle: id,
                    step: self.steps,
                    time: self.time,
                    position: p.pos[i].as_slice().to_vec(),
                    velocity: p.vel[i].as_slice().to_vec(),
                    depth,
                });
            }
        }
        (0..self.s.n_fluid)
            .into_par_iter()
            .with_min_len(MIN_LEN)
            .find_first(|&i| {
                !(p.pos[i].iter().all(|x| x.is_finite())
                    && p.vel[i].iter().all(|x| x.is_finite())
                    && p.rho[i].is_finite()
                    && p.rho[i] > 0.0)
            })
            .map(|i| {
                format!(
                    "non-finite or non-positive state of fluid particle {} (position {:?}, velocity {:?}, density {:e})",
                    p.id[i],
                    p.pos[i].as_slice(),
                    p.vel[i].as_slice(),
                    p.rho[i]
                )
            })
    }

    /// Puts back the state at the start of the last step.
    fn restore(&mut self) {
        let p = &mut self.s.particles;
        p.pos[..self.n_real].copy_from_slice(&self.x0);
        p.vel[..self.s.n_fluid].copy_from_slice(&self.v0);
        p.rho[..self.n_real].copy_from_slice(&self.rho0);
        p.truncate(self.n_real);
        self.pressures();
    }

    /// Records errors and profiles at reference times reached.
    fn report(&mut self) {
        let Some((flow, times)) = &self.s.reference else { return };
        let flow = *flow;
        while let Some(&t) = times.get(self.next_report) {
            if self.time < t {
                break;
            }
            self.next_report += 1;
            let p = &self.s.particles;
            let (mut num, mut den, mut max_err, mut max_ref) = (0.0, 0.0, 0.0f64, 0.0f64);
            for i in 0..self.s.n_fluid {
                let exact = flow.velocity(p.pos[i][1], self.time);
                let e = p.vel[i][0] - exact;
                num += e * e;
                den += exact * exact;
                max_err = max_err.max(e.abs());
                max_ref = max_ref.max(exact.abs());
            }
            self.errors.push(ErrorRecord {
                time: self.time,
                field: "u".into(),
                l2_rel: (num / den).sqrt(),
                linf_rel: max_err / max_ref,
            });
            let grid = match (&mut self.s.averaging, &mut self.profile_grid) {
                (Some(g), _) => g,
                (None, Some(g)) => {
                    g.sample(&self.s.particles, self.time);
                    g
                }
                (None, None) => unreachable!("a reference always has a grid for its profiles"),
            };
            let rows = grid
                .profile(1, false)
                .iter()
                .map(|r| ProfileRow {
                    y: r.coord,
                    u_sph: r.u,
                    u_exact: flow.velocity(r.coord, self.time),
                    particles: r.count,
                })
                .collect();
            self.profiles.push(Profile { time: self.time, rows });
        }
    }

    /// One step of size `dt` with the scene's tableau.
    fn advance(&mut self, dt: f64) {
        let (nf, nr) = (self.s.n_fluid, self.n_real);
        {
            let p = &self.s.particles;
            self.x0.clear();
            self.x0.extend_from_slice(&p.pos[..nr]);
            self.v0.clear();
            self.v0.extend_from_slice(&p.vel[..nf]);
            self.rho0.clear();
            self.rho0.extend_from_slice(&p.rho[..nr]);
        }
        self.sum_x.iter_mut().for_each(|x| *x = Vector::zeros());
        self.sum_v.iter_mut().for_each(|x| *x = Vector::zeros());
        self.sum_rho.iter_mut().for_each(|x| *x = 0.0);
        let tableau = self.s.tableau.clone();
        let stages = tableau.stages();
        for s in 0..stages {
            self.evaluate();
            let b = tableau.b[s];
            let p = &mut self.s.particles;
            if b != 0.0 {
                self.sum_x
                    .par_iter_mut()
                    .zip(&p.vel[..nr])
                    .with_min_len(MIN_LEN)
                    .for_each(|(sx, v)| *sx += v * b);
                self.sum_v
                    .par_iter_mut()
                    .zip(&self.acc)
                    .with_min_len(MIN_LEN)
                    .for_each(|(sv, a)| *sv += a * b);
                self.sum_rho
                    .par_iter_mut()
                    .zip(&self.drho)
                    .with_min_len(MIN_LEN)
                    .for_each(|(sr, d)| *sr += d * b);
            }
            if s + 1 < stages {
                let h = tableau.a[s + 1] * dt;
                let domain = &self.s.domain;
                p.pos[..nr]
                    .par_iter_mut()
                    .zip(&self.x0)
                    .zip(&p.vel[..nr])
                    .with_min_len(MIN_LEN)
                    .for_each(|((x, x0), v)| {
                        *x = x0 + v * h;
                        domain.wrap(x);
                    });
                p.vel[..nf]
                    .par_iter_mut()
                    .zip(&self.v0)
                    .zip(&self.acc)
                    .with_min_len(MIN_LEN)
                    .for_each(|((v, v0), a)| *v = v0 + a * h);
                p.rho[..nr]
                    .par_iter_mut()
                    .zip(&self.rho0)
                    .zip(&self.drho)
                    .with_min_len(MIN_LEN)
                    .for_each(|((r, r0), d)| *r = r0 + d * h);
            }
        }
        let p = &mut self.s.particles;
        let domain = &self.s.domain;
        p.pos[..nr]
            .par_iter_mut()
            .zip(&self.x0)
            .zip(&self.sum_x)
            .with_min_len(MIN_LEN)
            .for_each(|((x, x0), s)| {
                *x = x0 + s * dt;
                domain.wrap(x);
            });
        p.vel[..nf]
            .par_iter_mut()
            .zip(&self.v0)
            .zip(&self.sum_v)
            .with_min_len(MIN_LEN)
            .for_each(|((v, v0), s)| *v = v0 + s * dt);
        p.rho[..nr]
            .par_iter_mut()
            .zip(&self.rho0)
            .zip(&self.sum_rho)
            .with_min_len(MIN_LEN)
            .for_each(|((r, r0), s)| *r = r0 + s * dt);
        // the adaptive step's force limit, and the hint of a diagnosis with a fixed one
        let body = self.s.body.map_or(0.0, |b| b.norm());
        self.max_accel = self
            .acc
            .par_iter()
            .with_min_len(MIN_LEN)
            .map(|a| a.norm())
            .reduce(|| body, f64::max);
    }

    /// Fills `drho` and `acc` from the current state.
    fn evaluate(&mut self) {
        let floor = self.pressures();
        let eos = self.s.eos;
        let p = &mut self.s.particles;
        let (nf, nr) = (self.s.n_fluid, self.n_real);
        if let Some(m) = &self.s.mirrors {
            m.rebuild(p, nr, &self.s.domain);
        }
        let neighbours = match &mut self.s.neighbours {
            Some(lists) => {
                lists.update(&p.pos);
                Neighbours::Lists(lists)
            }
            None => {
                self.s.grid.build(&p.pos);
                Neighbours::Cells(&self.s.grid)
            }
        };
        if let Some(e) = &self.s.extrapolated {
            e.apply(p, &self.s.grid, nf, nr, &eos, floor);
        }
        self.interactions += self.s.rates.compute(p, neighbours, self.s.n_fluid, &mut self.drho, &mut self.acc);
        if let Some(lj) = &self.s.lennard_jones {
            lj.apply(p, &mut self.acc, self.s.n_fluid);
        }
        if let Some(b) = &self.s.backstop {
            b.apply(p, &mut self.acc, self.s.n_fluid);
        }
        if let Some(g) = self.s.body {
            self.acc.par_iter_mut().with_min_len(MIN_LEN).for_each(|a| *a += g);
        }
    }

    /// The equation of state for the fluid and wall particles; returns the floor on wall
    /// pressure.
    fn pressures(&mut self) -> f64 {
        let (nf, nr) = (self.s.n_fluid, self.n_real);
        let eos = self.s.eos;
        let p = &mut self.s.particles;
        p.p[..nf]
            .par_iter_mut()
            .zip(&p.rho[..nf])
            .with_min_len(MIN_LEN)
            .for_each(|(pr, r)| *pr = eos.pressure(*r));
        let floor = if self.s.wall_suction { f64::NEG_INFINITY } else { 0.0 };
        p.p[nf..nr]
            .par_iter_mut()
            .zip(&p.rho[nf..nr])
            .with_min_len(MIN_LEN)
            .for_each(|(pr, r)| *pr = eos.pressure(*r).max(floor));
        floor
    }

    /// Sorts fluid and wall particles, each group on its own, by their cell.
    fn reorder(&mut self) {
        let (nf, nr) = (self.s.n_fluid, self.n_real);
        self.s.particles.truncate(nr);
        self.s.grid.build(&self.s.particles.pos);
        let cells = self.s.grid.cell_of();
        for (start, end) in [(0, nf), (nf, nr)] {
            let mut order: Vec<usize> = (start..end).collect();
            order.sort_by_key(|&i| cells[i]);
            self.s.particles.permute(start, &order);
        }
        if let Some(lists) = &mut self.s.neighbours {
            lists.invalidate();
        }
    }

    /// What summary.json holds now.
    pub fn summary(&self) -> Summary {
        let secs = self.wall_seconds.max(1e-12);
        Summary {
            case: self.s.name.clone(),
            dimension: D,
            particles: self.counts(),
            steps: self.steps,
            t_end: self.s.t_end,
            time: self.time,
            wall_seconds: self.wall_seconds,
            status: if self.diagnosis.is_some() { "unstable".into() } else { "ok".into() },
            diagnosis: self.diagnosis.clone(),
            monitor: self.tripped,
            warnings: self.warnings.clone(),
            monitors: self.peaks,
            passes: self.s.passes.clone(),
            interactions: self.interactions,
            integrator: self.s.integrator.clone(),
            walls: self.s.walls.clone(),
            spacing: self.s.spacing,
            smoothing_length: self.s.h,
            sound_speed: self.s.eos.c0,
            dt: StepStats {
                rule: match self.s.time_step {
                    TimeStep::Fixed(_) => "fixed",
                    TimeStep::Adaptive { .. } => "adaptive",
                },
                min: if self.steps > 0 { self.dt_min } else { 0.0 },
                max: self.dt_max,
                limited_by: self.limited_by,
                limits: self.limits(),
            },
            particle_steps_per_second: (self.counts().fluid + self.counts().wall) as f64 * self.steps as f64 / secs,
            interactions_per_second: self.interactions as f64 / secs,
            threads: rayon::current_num_threads(),
            errors: self.errors.clone(),
            particles_lost: self.particles_lost(),
            wall_crossings: self.crossings.clone(),
            reference_errors: self.s.probe.as_ref().map_or_else(Vec::new, |p| p.reference_errors()),
            front_rms_t3: self.s.probe.as_ref().and_then(|p| p.front_rms_upto(3.0)),
            state_checksum: format!("{:016x}", self.state_checksum()),
        }
    }

    /// Indices of the fluid and wall particles in creation order (outputs list them so).
    pub fn creation_order(&self) -> Vec<usize> {
        let mut order: Vec<usize> = (0..self.n_real).collect();
        order.sort_by_key(|&i| self.s.particles.id[i]);
        order
    }

    /// A 64-bit FNV-1a hash of the bit patterns of the positions, velocities and densities of
    /// the fluid and wall particles in creation order: equal checksums mean the same state, bit
    /// for bit.
    pub fn state_checksum(&self) -> u64 {
        const PRIME: u64 = 0x0100_0000_01b3;
        let p = &self.s.particles;
        let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
        let mut eat = |x: f64| {
            for byte in x.to_bits().to_le_bytes() {
                hash = (hash ^ u64::from(byte)).wrapping_mul(PRIME);
            }
        };
        for i in self.creation_order() {
            p.pos[i].iter().chain(p.vel[i].iter()).for_each(|&x| eat(x));
            eat(p.rho[i]);
        }
        hash
    }

    /// Whether particle `i` is a fluid particle.
    pub fn is_fluid(&self, i: usize) -> bool {
        self.s.particles.kind[i] == Kind::Fluid
    }
}

/// The `[monitors]` key of a monitor's bound.
fn key(monitor: &str) -> &'static str {
    match monitor {
        "density" => "density_deviation",
        "mach" => "mach",
        _ => "energy_growth",
    }
}
