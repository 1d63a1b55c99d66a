//! A running scene: particles, the passes the scene needs, the integrator and the monitors.
//!
//! One evaluation of the rates: equation of state → mirror particles (if any) → cell grid (or
//! the Verlet lists, where the scene keeps them) → pair loop → Lennard-Jones repulsion (if any)
//! → wall backstop (if any) → body forces (if any).

mod initial;
mod leave;
mod open;
mod state;
mod subdomain;

pub use initial::FluidField;
pub use open::OpenRecord;

use std::time::Instant;

use rayon::prelude::*;

use crate::averaging::BackgroundGrid;
use crate::column::ColumnReference;
use crate::config::{DomainAction, IntegratorKind, MonitorAction, WallModel};
use crate::decomposition;
use crate::domain::Domain;
use crate::grid::Grid;
use crate::integrate::{Limit, Limits, Tableau, adams_bashforth};
use crate::kernel::Smoothing;
use crate::monitors::{Measures, Monitor, Monitors, Peaks, hint};
use crate::neighbours::{NeighbourList, Neighbours};
use crate::particles::{Kind, NO_PLANE, Particles, Vector, permute};
use crate::physics::eos::Tait;
use crate::physics::quadratic_wall::QuadraticFit;
use crate::physics::rates::{Rates, Scratch};
use crate::physics::shifting::Shifting;
use crate::physics::walls::{Backstop, ExtrapolatedPressure, LennardJones, Mirrors};
use crate::pool::Cheap;
use crate::reference::{ChannelReference, DecayFit, TaylorGreenReference};
use crate::report::{
    Counts, Crossing, ErrorRecord, ErrorSums, MAX_CROSSINGS, ProbeSummary, Profile, ProfileRow, Status, StepStats, Summary,
};
use crate::scene::boundaries::{Boundary, Motion};
use crate::tiles::TileLayout;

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
    /// The particles `n_fluid..n_moving` are the walls that move; they are integrated, the
    /// walls after them stay.
    pub n_moving: usize,
    pub domain: Domain<D>,
    /// How far beyond the domain the grids reach (the walls' thickness and a spacing).
    pub margin: f64,
    pub grid: Grid<D>,
    /// Verlet lists for the pair loop, where the scene can keep them; else the grid is swept
    /// at each evaluation.
    pub neighbours: Option<Box<NeighbourList<D>>>,
    pub eos: Tait,
    /// Whether wall particles may take negative pressure (and so pull fluid onto the wall).
    pub wall_suction: bool,
    /// Wall pressure from the fluid (Adami et al. 2012) instead of from continuity.
    pub extrapolated: Option<ExtrapolatedPressure<D, Smoothing<D>>>,
    /// The fluid's quadratic wall fits and lattice moments for the viscous term.
    pub quadratic_fit: Option<QuadraticFit<D, Smoothing<D>>>,
    pub h: f64,
    /// The kernel's function.
    pub kernel: crate::kernel::Shape,
    pub spacing: f64,
    pub nu: f64,
    pub rates: Box<dyn Rates<D>>,
    pub mirrors: Option<Mirrors<D>>,
    pub lennard_jones: Option<LennardJones<D>>,
    pub backstop: Option<Backstop<D, crate::scene::boundaries::WallSurface<D>, Motion<D>>>,
    pub body: Option<Vector<D>>,
    pub tableau: Tableau,
    pub integrator: IntegratorKind,
    pub walls: WallModel,
    pub time_step: TimeStep,
    pub t_end: f64,
    pub averaging: Option<BackgroundGrid<D>>,
    /// The channel series and the times to report at.
    pub reference: Option<ChannelReference>,
    /// Martin & Moyce's collapsing column, sampled by one of the probes.
    pub column: Option<ColumnReference>,
    /// The case's probes.
    pub probes: crate::probes::Probes<D>,
    /// The decaying vortex and the times to report at.
    pub taylor_green: Option<TaylorGreenReference>,
    /// Particle shifting after each step.
    pub shifting: Option<Shifting<D>>,
    /// The walls: a fluid particle inside one's material has passed it and counts as lost.
    pub boundaries: Vec<Boundary<D>>,
    /// The open faces of the domain, whose buffers' particles are fluid set by them.
    pub open: Vec<crate::scene::open::Open<D>>,
    /// The boundary of each wall plane (the `plane` of a wall particle).
    pub plane_boundary: Vec<usize>,
    /// Fluid particles removed where they overlapped a wall.
    pub removed: usize,
    pub passes: Vec<String>,
    pub monitors: Monitors<D>,
    /// Whether the scene has a free surface, and so its defaults ([`crate::config::FREE_SURFACE`]).
    pub free_surface: bool,
    /// What looks wrong in the case, found as the scene was built.
    pub warnings: Vec<String>,
}

/// A scene in time.
pub struct Simulation<const D: usize> {
    s: Parts<D>,
    n_real: usize,
    time: f64,
    steps: u64,
    drho: Vec<f64>,
    acc: Vec<Vector<D>>,
    /// The rates of the last two steps, the latest first, which a multistep scheme reuses
    /// (fewer before its third step, none for the other schemes).
    earlier: Vec<Earlier<D>>,
    /// The pair loop's per-particle factors.
    scratch: Scratch,
    /// The state at the start of the step (put back when a monitor stops the run).
    x0: Vec<Vector<D>>,
    v0: Vec<Vector<D>>,
    rho0: Vec<f64>,
    /// A Runge-Kutta step's weighted sums of its stages' rates (empty with a multistep scheme).
    sum_x: Vec<Vector<D>>,
    sum_v: Vec<Vector<D>>,
    sum_rho: Vec<f64>,
    interactions: u64,
    /// Evaluations whose fluid particles gathered from all their neighbours.
    gathers: u64,
    max_accel: f64,
    errors: Vec<ErrorRecord>,
    profiles: Vec<Profile>,
    next_report: usize,
    /// The fit of the fluid's largest speed against time (Taylor-Green).
    decay: DecayFit,
    /// The shifting pass's surface normals and shifts of the fluid particles.
    normals: Vec<Vector<D>>,
    shifts: Vec<Vector<D>>,
    diagnosis: Option<String>,
    wall_seconds: f64,
    dt_min: f64,
    dt_max: f64,
    limited_by: Limit,
    /// The last step's dt.
    last_dt: f64,
    /// Private grid for profiles when the scene has no background grid.
    profile_grid: Option<BackgroundGrid<D>>,
    /// By creation index: whether the fluid particle has ever been behind a wall.
    lost: Vec<bool>,
    crossings: Vec<Crossing>,
    peaks: Peaks,
    /// The monitor that stopped the run, if one did.
    tripped: Option<Monitor>,
    /// Monitors beyond their bounds in a run that only warns, the first time each was, and the
    /// first fluid particle to leave the domain.
    warnings: Vec<String>,
    /// Fluid particles removed where they left the domain.
    particles_out: u64,
    /// This process's share where the run is split among processes.
    sub: Option<subdomain::Subdomain<D>>,
    /// What each open boundary has let through.
    open: Vec<open::OpenRecord>,
    /// The id the next particle that enters takes.
    next_id: u32,
    /// The fluid particles the scene was built with.
    built_fluid: usize,
}

/// Updates the Verlet lists for `pos`, where the scene keeps them, else builds the grid, and
/// returns the neighbours to visit from whichever it updated.
fn refresh<'a, const D: usize>(
    lists: &'a mut Option<Box<NeighbourList<D>>>,
    grid: &'a mut Grid<D>,
    pos: &[Vector<D>],
) -> Neighbours<'a, D> {
    match lists {
        Some(lists) => {
            lists.update(pos);
            Neighbours::Lists(lists)
        }
        None => {
            grid.build(pos);
            Neighbours::Cells(grid)
        }
    }
}

/// The rates at the start of an earlier step, and the size of that step.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct Earlier<const D: usize> {
    pub dt: f64,
    pub drho: Vec<f64>,
    pub acc: Vec<Vector<D>>,
}

/// The most earlier steps whose rates a multistep scheme keeps (Adams-Bashforth 3 uses two).
const EARLIER: usize = 2;

/// What the end-of-step check finds among the fluid particles: those behind a wall (index and
/// depth, in order), the first with a non-finite or non-positive state, those outside the
/// grids (in order), and the monitors' measures.
#[derive(Default)]
struct Found {
    behind: Vec<(usize, f64)>,
    bad: Option<usize>,
    outside: Vec<usize>,
    measures: Measures,
}

impl Found {
    /// The findings of a run of particles followed by those of the run after it.
    fn then(mut self, next: Self) -> Self {
        self.behind.extend(next.behind);
        self.bad = self.bad.or(next.bad);
        self.outside.extend(next.outside);
        self.measures = self.measures.then(next.measures);
        self
    }
}

/// Particles are sorted by cell every this many steps, so that neighbours sit close in memory.
const REORDER_EVERY: u64 = 25;

impl<const D: usize> Simulation<D> {
    pub fn new(mut parts: Parts<D>) -> Self {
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
            earlier: Vec::new(),
            scratch: Scratch::default(),
            x0: Vec::new(),
            v0: Vec::new(),
            rho0: Vec::new(),
            sum_x: Vec::new(),
            sum_v: Vec::new(),
            sum_rho: Vec::new(),
            interactions: 0,
            gathers: 0,
            max_accel,
            errors: Vec::new(),
            profiles: Vec::new(),
            next_report: 0,
            decay: DecayFit::default(),
            normals: vec![Vector::zeros(); if parts.shifting.is_some() { n_fluid } else { 0 }],
            shifts: vec![Vector::zeros(); if parts.shifting.is_some() { n_fluid } else { 0 }],
            diagnosis: None,
            wall_seconds: 0.0,
            dt_min: f64::INFINITY,
            dt_max: 0.0,
            limited_by: Limit::None,
            last_dt: 0.0,
            profile_grid,
            lost: vec![false; n_fluid],
            crossings: Vec::new(),
            peaks: Peaks::default(),
            tripped: None,
            warnings: std::mem::take(&mut parts.warnings),
            particles_out: 0,
            sub: None,
            open: vec![open::OpenRecord::default(); parts.open.len()],
            next_id: n_real as u32,
            built_fluid: n_fluid,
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
    pub fn last_dt(&self) -> (f64, Limit) {
        (self.last_dt, self.limited_by)
    }

    /// The warnings so far: what looked wrong in the case, monitors beyond their bounds in a
    /// run that only warns, the first particle to leave the domain.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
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
            removed: self.s.removed,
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

    /// The channel series, if the case compares with one.
    pub fn reference(&self) -> Option<&ChannelReference> {
        self.s.reference.as_ref()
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
            if self.steps == 1 {
                self.foresee(start.elapsed().as_secs_f64());
            }
            if !keep_going(self) {
                break;
            }
        }
        self.wall_seconds += start.elapsed().as_secs_f64();
        taken
    }

    /// Warns where the first step, which took `seconds`, foretells a run of more than a day to
    /// the end time at its dt.
    fn foresee(&mut self, seconds: f64) {
        let steps = (self.s.t_end - self.time) / self.last_dt;
        let days = steps * seconds / 86400.0;
        if days > 1.0 {
            self.warnings.push(format!(
                "time: the first step took {seconds:.3e} s; at its dt = {:.3e} s the {steps:.3e} steps to time.t_end = {} s \
                 would take about {days:.1} days: check the units of the case (fluid.viscosity, particles.spacing, \
                 fluid.max_speed), or coarsen it",
                self.last_dt, self.s.t_end
            ));
        }
    }

    /// One step, not past `until` nor the next reference time.
    fn step_to(&mut self, until: f64) {
        if self.steps == 0 {
            if D == 3 && self.sub.is_none() && self.s.neighbours.as_ref().is_some_and(|l| l.tiles().is_none()) {
                // the pair-once sum takes tiles from the first step on
                self.reorder();
            }
            self.probe();
            self.warn_dry_probes();
            self.report_taylor_green();
            self.initial_force_limit();
        }
        let mut target = until;
        if let Some(&t) = self.reference_times().get(self.next_report) {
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
        if !self.s.open.is_empty() {
            // the buffers' state as the step leaves it is the one they are set to
            self.pressures();
            self.set_buffers(self.time);
        }
        self.steps += 1;
        self.last_dt = dt;
        self.dt_min = self.dt_min.min(dt);
        self.dt_max = self.dt_max.max(dt);
        let (limits, c0, steps, time) = (self.limits(), self.s.eos.c0, self.steps, self.time);
        let stop = |monitor: Monitor, problem: &str| {
            let (name, hint) = (monitor.name(), hint(dt, &limits, c0, monitor));
            format!("{name} monitor: {problem} at step {steps} (t = {time:.6e} s, dt = {dt:.3e} s); {hint}")
        };
        let mut diagnosis = None;
        let (fault, measures, outside) = self.inspect();
        if let Some((monitor, problem)) = self.first_fault(fault) {
            diagnosis = Some((monitor, stop(monitor, &problem)));
        } else {
            let comm = subdomain::comm_of(&self.sub);
            let trips = self.s.monitors.check(measures, &self.s.particles, &mut self.peaks, comm);
            for trip in self.global_trips(trips) {
                let text = stop(
                    trip.monitor,
                    &format!(
                        "{} = {:.4e} exceeds monitors.{} = {}",
                        trip.what,
                        trip.value,
                        trip.monitor.key(),
                        trip.bound
                    ),
                );
                match self.s.monitors.action {
                    MonitorAction::Stop => {
                        diagnosis = Some((trip.monitor, text));
                        break;
                    }
                    MonitorAction::Warn => {
                        if !self.warnings.iter().any(|w| w.starts_with(trip.monitor.name())) {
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
        let (gone, arrivals) = self.cross_open(dt);
        let outside: Vec<usize> = outside.into_iter().filter(|i| gone.binary_search(i).is_err()).collect();
        if self.leave(&outside, &gone, &arrivals) {
            // the particles are numbered anew: sorted as at a reorder (or the sets rebuilt)
        } else if self.sub.is_some() {
            if self.steps.is_multiple_of(REORDER_EVERY) || self.rebuild_due() {
                self.rebuild();
            }
        } else if self.steps.is_multiple_of(REORDER_EVERY) {
            self.reorder();
        }
        if self.s.averaging.is_some() {
            let time = self.time;
            self.with_all(|sim, p, _| sim.s.averaging.as_mut().map(|avg| avg.sample(p, time)));
        }
        self.report();
        self.report_taylor_green();
        self.probe();
    }

    /// The times of the scene's reference, if it has one.
    fn reference_times(&self) -> &[f64] {
        match (&self.s.reference, &self.s.taylor_green) {
            (Some(r), _) => &r.times,
            (None, Some(r)) => &r.times,
            (None, None) => &[],
        }
    }

    /// Adds the largest fluid speed to the decay fit, and records the velocity errors against
    /// the decaying vortex at the reference times reached:
    /// l2_rel = (Σ|v − v_exact|² / Σ|v_exact|²)^½, linf_rel = max|v − v_exact| / max|v_exact|.
    fn report_taylor_green(&mut self) {
        let Some(reference) = &self.s.taylor_green else { return };
        let p = &self.s.particles;
        let fluid = &p.vel[..self.own_fluid()];
        let comm = subdomain::comm_of(&self.sub);
        let fastest = decomposition::max(comm, fluid.iter().map(|v| v.norm()).fold(0.0, f64::max));
        self.decay.add(self.time, fastest);
        while let Some(&t) = reference.times.get(self.next_report) {
            if self.time < t {
                break;
            }
            self.next_report += 1;
            let pairs = p.pos.iter().zip(fluid).map(|(x, v)| {
                let exact = reference.velocity(x, self.time);
                ((v - exact).norm(), exact.norm())
            });
            self.errors.push(ErrorSums::of(pairs).reduced(comm).record(self.time, "velocity"));
        }
    }

    /// The fitted exponent of the largest fluid speed over the run (Taylor-Green).
    pub fn decay_rate(&self) -> Option<f64> {
        self.s.taylor_green.as_ref().and(self.decay.rate())
    }

    /// Samples the probes that are due.
    fn probe(&mut self) {
        if !self.s.probes.due(self.time) {
            return;
        }
        let time = self.time;
        self.s.particles.truncate(self.n_real);
        self.with_all(|sim, p, n_fluid| {
            sim.s.grid.build(&p.pos);
            let loads = sim.s.probes.weighs(time).then(|| sim.loads(p, n_fluid, time));
            let s = &mut sim.s;
            s.probes.sample(p, &s.grid, n_fluid, loads.as_ref(), time);
        });
        self.release_grid();
    }

    /// The loads of the fluid on the boundaries in the state `p` of time `t` (all the
    /// particles, `grid` built on them): the pair forces from the pressures of this state, as
    /// the next evaluation will have them, and the backstop's pushes.
    fn loads(&self, p: &Particles<D>, n_fluid: usize, t: f64) -> crate::probes::force::Loads<D> {
        let s = &self.s;
        let mut q = p.clone();
        let eos = s.eos;
        let floor = if s.wall_suction { f64::NEG_INFINITY } else { 0.0 };
        for (i, (pr, r)) in q.p.iter_mut().zip(&q.rho).enumerate() {
            *pr = if i < n_fluid {
                eos.pressure(*r)
            } else {
                eos.pressure(*r).max(floor)
            };
        }
        let neighbours = Neighbours::Cells(&s.grid);
        if let Some(e) = &s.extrapolated {
            let n = q.len();
            e.apply(&mut q, neighbours, n_fluid, n, &eos, floor);
        }
        let pairs = s.rates.wall_pair_forces(&q, neighbours, n_fluid);
        let mut pushes = Vec::new();
        if let Some(b) = &s.backstop {
            let solids: Vec<usize> = (0..s.boundaries.len()).filter(|&i| !s.boundaries[i].flat()).collect();
            for a in 0..n_fluid {
                b.each(&q.pos[a], t, |k, acc| {
                    let (boundary, plane) = match k.checked_sub(b.planes.len()) {
                        None => (s.plane_boundary[k], k as u32),
                        Some(j) => (solids[j], NO_PLANE),
                    };
                    pushes.push((a, boundary, plane, acc));
                });
            }
        }
        crate::probes::force::Loads::new(&q, &pairs, &s.plane_boundary, &pushes)
    }

    /// Warns of each probe whose first sample is dry: a sensor placed outside the fluid.
    fn warn_dry_probes(&mut self) {
        for p in self
            .s
            .probes
            .list
            .iter()
            .filter(|p| p.started_dry() && p.kind != crate::config::ProbeKind::Front)
        {
            self.warnings.push(format!(
                "probe {}: starts outside the fluid (no water within its kernel support); it writes empty values while \
                 dry, counted in summary.json's probes[].dry_samples",
                p.series.name
            ));
        }
    }

    /// Frees the cell grid's buffers where the Verlet lists serve the pair loop: the grid is
    /// then built only to sort the particles and sample the probes.
    pub(crate) fn release_grid(&mut self) {
        if self.s.neighbours.is_some() {
            self.s.grid.release();
        }
    }

    /// The scene's boundaries, in name order.
    pub fn boundaries(&self) -> &[crate::scene::boundaries::Boundary<D>] {
        &self.s.boundaries
    }

    /// The case's probes.
    pub fn probes(&self) -> &crate::probes::Probes<D> {
        &self.s.probes
    }

    /// The reference's dimensionless series of the probe it compares (Martin & Moyce's column:
    /// T, Z, τ, η), if it has one.
    pub fn reference_series(&self) -> Option<crate::probes::Series> {
        self.s.column.as_ref().map(|c| c.series(&self.s.probes.list[c.probe].series))
    }

    /// Fluid particles that have been behind a wall at the end of some step.
    pub fn particles_lost(&self) -> usize {
        self.lost.iter().filter(|&&l| l).count()
    }

    /// Marks fluid particles inside a wall as lost, and returns the first fluid particle with
    /// a non-finite or non-positive field, or (where `monitors.domain = "stop"`) outside the
    /// grids (beyond the domain and its walls' margin along a non-periodic axis), with the
    /// monitor that names the fault; the monitors' measures of the fluid, taken in the same
    /// pass; and the fluid particles outside the grids, in order.
    fn inspect(&mut self) -> (Option<(Monitor, String)>, Measures, Vec<usize>) {
        let own = self.own_fluid();
        let p = &self.s.particles;
        let (boundaries, time) = (&self.s.boundaries, self.time);
        let (domain, margin, monitors) = (&self.s.domain, self.s.margin, &self.s.monitors);
        let outside = |x: &Vector<D>| (0..D).any(|k| !domain.periodic[k] && (x[k] < domain.lo[k] - margin || x[k] > domain.hi[k] + margin));
        // one pass over the particles
        let found = (0..own)
            .into_par_iter()
            .cheap()
            .fold(Found::default, |mut found, i| {
                let (x, v, rho) = (&p.pos[i], &p.vel[i], p.rho[i]);
                let depth = boundaries
                    .iter()
                    .filter_map(|b| b.depth_inside(x, time))
                    .fold(f64::NEG_INFINITY, f64::max);
                if depth > 0.0 {
                    found.behind.push((i, depth));
                }
                if found.bad.is_none() && !(x.iter().chain(v.iter()).all(|c| c.is_finite()) && rho.is_finite() && rho > 0.0) {
                    found.bad = Some(i);
                }
                if outside(x) {
                    found.outside.push(i);
                }
                monitors.measure(p, i, &mut found.measures);
                found
            })
            .reduce(Found::default, Found::then);
        let Found {
            behind,
            bad,
            outside,
            measures,
        } = found;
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
        let describe = |i: usize, what: &str| {
            format!(
                "fluid particle {} {what} (position {:?}, velocity {:?}, density {:e})",
                p.id[i],
                p.pos[i].as_slice(),
                p.vel[i].as_slice(),
                p.rho[i]
            )
        };
        if let Some(i) = bad {
            return (
                Some((Monitor::NonFinite, describe(i, "has a non-finite or non-positive state"))),
                measures,
                outside,
            );
        }
        let stop = monitors.domain == DomainAction::Stop;
        let fault = outside
            .first()
            .filter(|_| stop)
            .map(|&i| (Monitor::Domain, describe(i, &self.left(i))));
        (fault, measures, outside)
    }

    /// What a fluid particle outside the grids has done: left the domain and its margin.
    fn left(&self, i: usize) -> String {
        let d = &self.s.domain;
        format!(
            "left the domain {:?} to {:?} and its walls' margin of {:.4e} m at speed {:.4e} m/s",
            d.lo.as_slice(),
            d.hi.as_slice(),
            self.s.margin,
            self.s.particles.vel[i].norm()
        )
    }

    /// Sets the velocity of the moving walls that oscillate to their motion's at time `t`
    /// (translating walls keep theirs).
    fn move_walls(&mut self, t: f64) {
        let (nf, nm) = (self.s.n_fluid, self.s.n_moving);
        let (boundaries, owner) = (&self.s.boundaries, &self.s.plane_boundary);
        let p = &mut self.s.particles;
        for i in nf..nm {
            if let Some(m @ Motion::Oscillate { .. }) = boundaries[owner[p.plane[i] as usize]].motion {
                p.vel[i] = m.velocity(t);
            }
        }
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
        let Some(reference) = self.s.reference.take() else { return };
        while let Some(&t) = reference.times.get(self.next_report) {
            if self.time < t {
                break;
            }
            self.next_report += 1;
            let p = &self.s.particles;
            let pairs = (0..self.own_fluid()).map(|i| {
                let exact = reference.velocity(&p.pos[i], self.time);
                ((p.vel[i][reference.axis] - exact).abs(), exact.abs())
            });
            let sums = ErrorSums::of(pairs).reduced(subdomain::comm_of(&self.sub));
            self.errors.push(sums.record(self.time, "u"));
            if self.s.averaging.is_none() {
                let time = self.time;
                self.with_all(|sim, p, _| sim.profile_grid.as_mut().map(|g| g.sample(p, time)));
            }
            let grid = match (&self.s.averaging, &self.profile_grid) {
                (Some(g), _) | (None, Some(g)) => g,
                (None, None) => unreachable!("a reference always has a grid for its profiles"),
            };
            let rows = grid
                .profile(reference.across, reference.axis, false)
                .iter()
                .map(|r| ProfileRow {
                    y: r.coord,
                    y_particles: r.mean,
                    u_sph: r.u,
                    u_exact: reference.across_at(r.mean, self.time),
                    particles: r.count,
                })
                .collect();
            self.profiles.push(Profile { time: self.time, rows });
        }
        self.s.reference = Some(reference);
    }

    /// One step of size `dt` with the scene's tableau.
    fn advance(&mut self, dt: f64) {
        let largest = if self.s.tableau.multistep {
            self.adams_bashforth(dt)
        } else {
            self.keep(0);
            self.runge_kutta(dt);
            self.largest_acceleration()
        };
        self.shift(dt);
        // the adaptive step's force limit, and the hint of a diagnosis with a fixed one
        self.max_accel = decomposition::max(subdomain::comm_of(&self.sub), largest);
        if self.s.tableau.multistep {
            // the oldest entry's buffers take the newest rates; the rates' buffers, the oldest
            // entry's (the next evaluation overwrites them)
            if self.earlier.len() < EARLIER {
                self.earlier.push(Earlier::default());
            }
            self.earlier.rotate_right(1);
            let latest = &mut self.earlier[0];
            latest.dt = dt;
            std::mem::swap(&mut latest.drho, &mut self.drho);
            std::mem::swap(&mut latest.acc, &mut self.acc);
            self.drho.resize(latest.drho.len(), 0.0);
            self.acc.resize(latest.acc.len(), Vector::zeros());
        }
    }

    /// Keeps the state of the particles from index `from` on at the start of the step, for
    /// [`Self::restore`].
    fn keep(&mut self, from: usize) {
        let (nf, nr) = (self.s.n_fluid, self.n_real);
        let p = &self.s.particles;
        self.x0.resize(nr, Vector::zeros());
        self.v0.resize(nf, Vector::zeros());
        self.rho0.resize(nr, 0.0);
        self.x0[from..]
            .par_iter_mut()
            .zip(&mut self.rho0[from..])
            .zip(p.pos[from..nr].par_iter().zip(&p.rho[from..nr]))
            .cheap()
            .for_each(|((x0, r0), (x, r))| (*x0, *r0) = (*x, *r));
        if from < nf {
            self.v0[from..]
                .par_iter_mut()
                .zip(&p.vel[from..nf])
                .cheap()
                .for_each(|(v0, v)| *v0 = *v);
        }
    }

    /// The largest of the fluid's accelerations and the body force.
    /// The first step's force limit from the accelerations at the start (a fluid particle
    /// placed within the backstop's range of a curved wall is pushed at once): the state is
    /// evaluated once more, and the evaluation not counted.
    fn initial_force_limit(&mut self) {
        if !matches!(self.s.time_step, TimeStep::Adaptive { .. }) {
            return;
        }
        let (interactions, gathers) = (self.interactions, self.gathers);
        self.evaluate(self.time);
        self.max_accel = decomposition::max(subdomain::comm_of(&self.sub), self.largest_acceleration());
        (self.interactions, self.gathers) = (interactions, gathers);
    }

    fn largest_acceleration(&self) -> f64 {
        let body = self.s.body.map_or(0.0, |b| b.norm());
        self.acc[..self.own_fluid()]
            .par_iter()
            .cheap()
            .map(|a| a.norm())
            .reduce(|| body, f64::max)
    }

    /// The Adams-Bashforth step ([`adams_bashforth`]) for the densities and velocities,
    /// vⁿ⁺¹ = vⁿ + Δv, and the trapezoidal rule for the positions,
    /// xⁿ⁺¹ = xⁿ + dt (vⁿ + vⁿ⁺¹)/2 = xⁿ + dt (vⁿ + Δv/2): one evaluation.
    /// Moving walls take the velocity of their motion at t + dt/2 for their step. The fluid's
    /// state is kept for [`Self::restore`] in the same pass that updates it; returns the
    /// largest of the fluid's accelerations and the body force.
    fn adams_bashforth(&mut self, dt: f64) -> f64 {
        let (nf, nr, nm) = (self.s.n_fluid, self.n_real, self.s.n_moving);
        self.keep(nf);
        if nm > nf {
            self.move_walls(self.time);
        }
        self.evaluate(self.time);
        if nm > nf {
            self.move_walls(self.time + 0.5 * dt);
        }
        // a missing earlier step has weight 0: the current rates stand in for it
        let rates = |k: usize| {
            self.earlier
                .get(k)
                .map_or((0.0, &self.drho, &self.acc), |e| (e.dt, &e.drho, &e.acc))
        };
        let ((h1, drho1, acc1), (h2, drho2, acc2)) = (rates(0), rates(1));
        let (w0, w1, w2) = adams_bashforth(dt, h1, h2);
        let (body, own) = (self.s.body.map_or(0.0, |b| b.norm()), self.own_fluid());
        let p = &mut self.s.particles;
        let domain = &self.s.domain;
        let (pos_fluid, pos_wall) = p.pos[..nm].split_at_mut(nf);
        let (vel_fluid, vel_wall) = p.vel[..nm].split_at_mut(nf);
        let (rho_fluid, rho_wall) = p.rho[..nr].split_at_mut(nf);
        let drho_new = |r: &mut f64, (d0, (d1, d2)): (&f64, (&f64, &f64))| *r += d0 * w0 + d1 * w1 + d2 * w2;
        let largest = pos_fluid
            .par_iter_mut()
            .zip(vel_fluid)
            .zip(rho_fluid)
            .zip(self.x0[..nf].par_iter_mut().zip(&mut self.v0).zip(&mut self.rho0[..nf]))
            .zip(self.acc.par_iter().zip(acc1.par_iter().zip(acc2)))
            .zip(self.drho[..nf].par_iter().zip(drho1[..nf].par_iter().zip(&drho2[..nf])))
            .enumerate()
            .cheap()
            .map(|(i, (((((x, v), r), ((x0, v0), r0)), (a0, (a1, a2))), d))| {
                (*x0, *v0, *r0) = (*x, *v, *r);
                let dv = a0 * w0 + a1 * w1 + a2 * w2;
                *x += (*v + dv * 0.5) * dt;
                domain.wrap(x);
                *v += dv;
                drho_new(r, d);
                // a split run's halo takes its owners' rates
                if i < own { a0.norm() } else { 0.0 }
            })
            .reduce(|| body, f64::max);
        pos_wall.par_iter_mut().zip(&*vel_wall).cheap().for_each(|(x, v)| {
            *x += v * dt;
            domain.wrap(x);
        });
        rho_wall
            .par_iter_mut()
            .zip(self.drho[nf..].par_iter().zip(drho1[nf..].par_iter().zip(&drho2[nf..])))
            .cheap()
            .for_each(|(r, d)| drho_new(r, d));
        largest
    }

    /// A Runge-Kutta step: the stages of the tableau, each from the one before.
    fn runge_kutta(&mut self, dt: f64) {
        let (nf, nr, nm) = (self.s.n_fluid, self.n_real, self.s.n_moving);
        // sized here, so that a one-evaluation scheme holds none of them
        self.sum_x.clear();
        self.sum_x.resize(nr, Vector::zeros());
        self.sum_v.clear();
        self.sum_v.resize(nf, Vector::zeros());
        self.sum_rho.clear();
        self.sum_rho.resize(nr, 0.0);
        let tableau = self.s.tableau.clone();
        let stages = tableau.stages();
        for s in 0..stages {
            if nm > nf {
                self.move_walls(self.time + tableau.a[s] * dt);
            }
            self.evaluate(self.time + tableau.a[s] * dt);
            let b = tableau.b[s];
            let p = &mut self.s.particles;
            if b != 0.0 {
                self.sum_x[..nm]
                    .par_iter_mut()
                    .zip(&p.vel[..nm])
                    .cheap()
                    .for_each(|(sx, v)| *sx += v * b);
                self.sum_v.par_iter_mut().zip(&self.acc).cheap().for_each(|(sv, a)| *sv += a * b);
                self.sum_rho.par_iter_mut().zip(&self.drho).cheap().for_each(|(sr, d)| *sr += d * b);
            }
            if s + 1 < stages {
                let h = tableau.a[s + 1] * dt;
                let domain = &self.s.domain;
                p.pos[..nm]
                    .par_iter_mut()
                    .zip(&self.x0)
                    .zip(&p.vel[..nm])
                    .cheap()
                    .for_each(|((x, x0), v)| {
                        *x = x0 + v * h;
                        domain.wrap(x);
                    });
                p.vel[..nf]
                    .par_iter_mut()
                    .zip(&self.v0)
                    .zip(&self.acc)
                    .cheap()
                    .for_each(|((v, v0), a)| *v = v0 + a * h);
                p.rho[..nr]
                    .par_iter_mut()
                    .zip(&self.rho0)
                    .zip(&self.drho)
                    .cheap()
                    .for_each(|((r, r0), d)| *r = r0 + d * h);
            }
        }
        let p = &mut self.s.particles;
        let domain = &self.s.domain;
        p.pos[..nm]
            .par_iter_mut()
            .zip(&self.x0)
            .zip(&self.sum_x)
            .cheap()
            .for_each(|((x, x0), s)| {
                *x = x0 + s * dt;
                domain.wrap(x);
            });
        p.vel[..nf]
            .par_iter_mut()
            .zip(&self.v0)
            .zip(&self.sum_v)
            .cheap()
            .for_each(|((v, v0), s)| *v = v0 + s * dt);
        p.rho[..nr]
            .par_iter_mut()
            .zip(&self.rho0)
            .zip(&self.sum_rho)
            .cheap()
            .for_each(|((r, r0), s)| *r = r0 + s * dt);
    }

    /// Moves the fluid particles by the shifting pass's δr for a step of `dt` (none without the pass).
    fn shift(&mut self, dt: f64) {
        if self.s.shifting.is_none() {
            return;
        }
        // the shift of a particle reads its neighbours' surface normals, which read theirs: the
        // halo takes its owners' state first, as the step left it (a halo particle far from the
        // box moved without all its neighbours); a split run's share of the fluid (its own and
        // its halo) changes from step to step
        self.refresh_halo();
        self.normals.resize(self.s.n_fluid, Vector::zeros());
        self.shifts.resize(self.s.n_fluid, Vector::zeros());
        let Some(shifting) = &self.s.shifting else { return };
        let p = &mut self.s.particles;
        p.truncate(self.n_real);
        let neighbours = refresh(&mut self.s.neighbours, &mut self.s.grid, &p.pos);
        shifting.shifts(p, neighbours, dt, &mut self.normals, &mut self.shifts);
        for (d, x) in self.shifts.iter_mut().zip(&p.pos) {
            if crate::scene::open::behind(&self.s.open, x) {
                *d = Vector::zeros();
            }
        }
        let domain = &self.s.domain;
        p.pos[..self.s.n_fluid].par_iter_mut().zip(&self.shifts).cheap().for_each(|(x, d)| {
            *x += d;
            domain.wrap(x);
        });
    }

    /// Fills `drho` and `acc` from the current state, that of time `t`.
    fn evaluate(&mut self, t: f64) {
        self.refresh_halo();
        let floor = self.pressures();
        self.set_buffers(t);
        let eos = self.s.eos;
        let p = &mut self.s.particles;
        let (nf, nr) = (self.s.n_fluid, self.n_real);
        if let Some(m) = &self.s.mirrors {
            m.rebuild(p, nr, &self.s.domain);
        }
        let neighbours = refresh(&mut self.s.neighbours, &mut self.s.grid, &p.pos);
        if let Some(e) = &self.s.extrapolated {
            e.apply(p, neighbours, nf, nr, &eos, floor);
        }
        if let Some(q) = &self.s.quadratic_fit {
            q.apply(p, neighbours, nf);
        }
        let e = self
            .s
            .rates
            .compute(p, neighbours, nf, &mut self.scratch, &mut self.drho, &mut self.acc);
        self.interactions += e.interactions;
        self.gathers += u64::from(e.gathered);
        // the Lennard-Jones walls search a grid for each particle: not cheap work
        if let Some(lj) = &self.s.lennard_jones {
            self.acc[..nf].par_iter_mut().zip(&p.pos[..nf]).for_each(|(a, x)| lj.add(x, a));
        }
        // the backstop, the body force and the quadratic fit's viscous correction, in one pass
        let (backstop, body) = (&self.s.backstop, self.s.body);
        let fits = self.s.quadratic_fit.as_ref().map(|_| &p.wall_fit[..nf]);
        if backstop.is_some() || body.is_some() || fits.is_some() {
            self.acc[..nf]
                .par_iter_mut()
                .zip(&p.pos[..nf])
                .enumerate()
                .cheap()
                .for_each(|(i, (a, x))| {
                    if let Some(b) = backstop {
                        b.add(x, t, a);
                    }
                    if let Some(g) = body {
                        *a += g;
                    }
                    if let Some(f) = fits {
                        *a += f[i].viscous;
                    }
                });
        }
        self.hold_buffers();
    }

    /// The equation of state for the fluid and wall particles; returns the floor on wall
    /// pressure.
    fn pressures(&mut self) -> f64 {
        let (nf, nr) = (self.s.n_fluid, self.n_real);
        let eos = self.s.eos;
        let p = &mut self.s.particles;
        let floor = if self.s.wall_suction { f64::NEG_INFINITY } else { 0.0 };
        p.p[..nr]
            .par_iter_mut()
            .zip(&p.rho[..nr])
            .enumerate()
            .cheap()
            .for_each(|(i, (pr, r))| *pr = if i < nf { eos.pressure(*r) } else { eos.pressure(*r).max(floor) });
        floor
    }

    /// Sorts the fluid, the moving walls and the walls that stay, each group on its own, by
    /// their cell; in 3D with Verlet lists the fluid by its tile first ([`crate::tiles`]).
    fn reorder(&mut self) {
        let (nf, nm, nr) = (self.s.n_fluid, self.s.n_moving, self.n_real);
        self.s.particles.truncate(nr);
        self.s.grid.build(&self.s.particles.pos);
        let cells = self.s.grid.cell_of();
        let layout = (self.s.neighbours.as_ref())
            .filter(|_| D == 3)
            .map(|lists| TileLayout::new(&self.s.domain, self.s.margin, lists.radius()));
        let tile_of: Vec<u32> = layout.map_or_else(Vec::new, |l| self.s.particles.pos[..nf].iter().map(|x| l.tile(x)).collect());
        let mut sorted_tiles = Vec::new();
        for (start, end) in [(0, nf), (nf, nm), (nm, nr)] {
            let mut order: Vec<usize> = (start..end).collect();
            if start == 0 && layout.is_some() {
                order.sort_by_key(|&i| (tile_of[i], cells[i]));
                sorted_tiles = order.iter().map(|&i| tile_of[i]).collect();
            } else {
                order.sort_by_key(|&i| cells[i]);
            }
            self.s.particles.permute(start, &order);
            for e in &mut self.earlier {
                permute(&mut e.drho, start, &order);
                if start < nf {
                    permute(&mut e.acc, start, &order);
                }
            }
        }
        let tiles = layout.map(|l| l.tiles(&sorted_tiles));
        if let Some(lists) = &mut self.s.neighbours {
            lists.set_tiles(tiles);
        }
        self.release_grid();
    }

    /// What summary.json holds now.
    pub fn summary(&self) -> Summary {
        let secs = self.wall_seconds.max(1e-12);
        Summary {
            case: self.s.name.clone(),
            dimension: D,
            // the fluid the scene was built with: particles_out of them have left since
            particles: Counts {
                fluid: self.built_fluid,
                ..self.counts()
            },
            steps: self.steps,
            t_end: self.s.t_end,
            time: self.time,
            wall_seconds: self.wall_seconds,
            status: if self.diagnosis.is_some() {
                Status::Unstable
            } else if self.time < self.s.t_end {
                Status::Stopped
            } else {
                Status::Ok
            },
            diagnosis: self.diagnosis.clone(),
            monitor: self.tripped,
            warnings: self.warnings.clone(),
            monitors: self.peaks,
            passes: self.s.passes.clone(),
            free_surface: self.s.free_surface,
            interactions: self.interactions,
            gathers: self.gathers,
            integrator: self.s.integrator,
            walls: self.s.walls,
            spacing: self.s.spacing,
            smoothing_length: self.s.h,
            kernel: self.s.kernel,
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
            errors: self.errors.iter().cloned().chain(self.probe_errors()).collect(),
            time_average_error: self.time_average_error(),
            particles_lost: self.particles_lost(),
            particles_out: self.particles_out,
            open_boundaries: self.open_summaries(),
            fluid_mass: (!self.s.open.is_empty()).then(|| self.fluid_mass()),
            wall_crossings: self.crossings.clone(),
            reference_errors: self
                .s
                .column
                .as_ref()
                .map_or_else(Vec::new, |c| c.errors(&self.s.probes.list[c.probe].series)),
            probes: self
                .s
                .probes
                .samples()
                .into_iter()
                .zip(&self.s.probes.list)
                .map(|(s, p)| ProbeSummary {
                    name: s.name.clone(),
                    kind: p.kind,
                    file: format!("probes/{}.csv", s.name),
                    samples: s.times.len(),
                    dry_samples: p.dry_samples(),
                })
                .collect(),
            decay_rate: self.decay_rate(),
            decay_rate_error: self
                .s
                .taylor_green
                .as_ref()
                .zip(self.decay_rate())
                .map(|(r, rate)| (rate - r.decay_rate()).abs() / r.decay_rate().abs()),
            state_checksum: format!("{:016x}", self.state_checksum()),
            decomposition: None,
        }
    }

    /// The background grid's time-averaged profile against the channel series averaged over the
    /// same times, each row's at its particles' mean position (see
    /// [`Summary::time_average_error`]).
    fn time_average_error(&self) -> Option<ErrorRecord> {
        let (reference, grid) = (self.s.reference.as_ref()?, self.s.averaging.as_ref()?);
        (grid.samples() > 0).then(|| {
            let rows = grid.profile(reference.across, reference.axis, true);
            let pairs = rows.iter().map(|r| {
                let exact = reference.mean_across_at(r.mean, grid.t_start, self.time);
                ((r.u - exact).abs(), exact.abs())
            });
            ErrorSums::of(pairs).record(self.time, "u_time_average")
        })
    }

    /// The probes' errors against the case's reference, if it compares them with one.
    fn probe_errors(&self) -> Vec<ErrorRecord> {
        let p = &self.s.probes;
        p.reference.as_ref().map_or_else(Vec::new, |r| r.errors(&p.list))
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
