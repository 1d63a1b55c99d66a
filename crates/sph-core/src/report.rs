//! What a run reports: summary.json's content and the profiles beside it.

use serde::{Deserialize, Serialize};

/// Particle counts.
#[derive(Clone, Copy, Debug, Serialize, PartialEq, Eq)]
pub struct Counts {
    /// In summary.json, the fluid particles the scene was built with (`particles_out` of them
    /// may have left the domain since); elsewhere, those there now.
    pub fluid: usize,
    pub wall: usize,
    /// Fluid particles of the blocks removed where they overlapped a wall.
    pub removed: usize,
}

/// How a run ended (or stands).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// It reached its end time.
    Ok,
    /// It stopped before its end time on a step limit (or has not reached it yet).
    Stopped,
    /// Ctrl-C stopped it.
    Interrupted,
    /// SIGTERM or SIGHUP stopped it.
    Terminated,
    /// A monitor stopped it.
    Unstable,
}

impl Status {
    /// The name used in summary.json.
    pub fn name(self) -> &'static str {
        match self {
            Self::Ok => "ok",
            Self::Stopped => "stopped",
            Self::Interrupted => "interrupted",
            Self::Terminated => "terminated",
            Self::Unstable => "unstable",
        }
    }
}

/// An error against the reference at one time:
/// l2_rel = ‖u − u_exact‖₂ / ‖u_exact‖₂ and linf_rel = max|u − u_exact| / max|u_exact| over
/// the fluid particles, u the velocity component along the channel (`field` "u"), or the
/// velocity vector's norm of the difference (`field` "velocity", Taylor-Green).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ErrorRecord {
    pub time: f64,
    pub field: String,
    pub l2_rel: f64,
    pub linf_rel: f64,
    /// The probe compared, for the references of probes (see [`crate::probes::compare`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub probe: Option<String>,
    /// The RMS difference over the probe's points, in the field's unit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rms: Option<f64>,
}

/// The sums behind an [`ErrorRecord`] over fluid particles: Σ e², Σ u_exact², max e and
/// max |u_exact|, which processes combine before the record is made.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ErrorSums {
    pub squared_error: f64,
    pub squared_exact: f64,
    pub max_error: f64,
    pub max_exact: f64,
}

impl ErrorSums {
    /// The sums of (|u − u_exact|, |u_exact|) pairs.
    pub fn of(pairs: impl Iterator<Item = (f64, f64)>) -> Self {
        let mut s = Self {
            squared_error: 0.0,
            squared_exact: 0.0,
            max_error: 0.0,
            max_exact: 0.0,
        };
        for (e, exact) in pairs {
            s.squared_error += e * e;
            s.squared_exact += exact * exact;
            s.max_error = s.max_error.max(e);
            s.max_exact = s.max_exact.max(exact);
        }
        s
    }

    /// The sums over the particles of every process of `comm`.
    pub fn reduced(self, comm: &dyn crate::decomposition::Communicator) -> Self {
        let [squared_error, squared_exact] = crate::decomposition::sum(comm, &[self.squared_error, self.squared_exact])[..] else {
            unreachable!("two sums")
        };
        Self {
            squared_error,
            squared_exact,
            max_error: crate::decomposition::max(comm, self.max_error),
            max_exact: crate::decomposition::max(comm, self.max_exact),
        }
    }

    /// The record of `field` at `time`: l2_rel = √(Σ e² / Σ u_exact²), linf_rel = max e / max |u_exact|.
    pub fn record(&self, time: f64, field: &str) -> ErrorRecord {
        ErrorRecord {
            time,
            field: field.into(),
            l2_rel: (self.squared_error / self.squared_exact).sqrt(),
            linf_rel: self.max_error / self.max_exact,
            probe: None,
            rms: None,
        }
    }
}

/// One row of a reported profile: the background grid's row average beside the reference.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct ProfileRow {
    /// The row's centre.
    pub y: f64,
    /// The mean y of the row's particles, where `u_exact` is taken.
    pub y_particles: f64,
    pub u_sph: f64,
    pub u_exact: f64,
    pub particles: f64,
}

/// A profile u(y) at a reported time.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Profile {
    pub time: f64,
    pub rows: Vec<ProfileRow>,
}

/// Time-step figures of a run.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct StepStats {
    /// "fixed" or "adaptive".
    pub rule: &'static str,
    pub min: f64,
    pub max: f64,
    /// Which limit set the last adaptive step.
    pub limited_by: crate::integrate::Limit,
    pub limits: crate::integrate::Limits,
}

/// What an open boundary has let through since the start (kg; per metre of depth in 2D).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct OpenSummary {
    pub name: String,
    pub kind: String,
    /// Fluid that entered the domain across the face (an inlet), less any that went back.
    pub mass_in: f64,
    /// Fluid that left the domain across the face (an outlet), less any that came back.
    pub mass_out: f64,
    /// The fluid in its buffer now.
    pub buffer_mass: f64,
}

/// The content of summary.json.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    pub case: String,
    pub dimension: usize,
    pub particles: Counts,
    pub steps: u64,
    /// The case's end time.
    pub t_end: f64,
    /// The time reached.
    pub time: f64,
    pub wall_seconds: f64,
    pub status: Status,
    /// Why a run stopped early, if it did.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub diagnosis: Option<String>,
    /// The monitor that stopped the run.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub monitor: Option<crate::monitors::Monitor>,
    /// Monitors beyond their bounds in a run with `monitors.action = "warn"`, the first fluid
    /// particle that left the domain, and what looked wrong in the case before the run.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
    /// The largest values the monitors saw.
    pub monitors: crate::monitors::Peaks,
    pub passes: Vec<String>,
    /// Whether the scene has a free surface (gravity, and fluid below the top of the domain),
    /// which sets the defaults of the keys its case leaves out ([`crate::config::FREE_SURFACE`]).
    pub free_surface: bool,
    /// Particle-pair evaluations in the run.
    pub interactions: u64,
    /// Evaluations of the rates whose fluid particles gathered from all their neighbours (a
    /// cell sweep, or Verlet lists whose pairs reach a block of the symmetric sum) instead of
    /// taking each pair once.
    pub gathers: u64,
    pub integrator: crate::config::IntegratorKind,
    pub walls: crate::config::WallModel,
    pub spacing: f64,
    pub smoothing_length: f64,
    /// The kernel's function (`particles.kernel`).
    pub kernel: crate::kernel::Shape,
    pub sound_speed: f64,
    pub dt: StepStats,
    pub particle_steps_per_second: f64,
    pub interactions_per_second: f64,
    pub threads: usize,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub errors: Vec<ErrorRecord>,
    /// A channel with a background grid: its time-averaged profile (from `averaging.t_start` to
    /// the time reached, field "u_time_average") against the series at the rows' mean particle
    /// positions averaged over the same times. The error with the lattice's fluctuations
    /// averaged out, free of the transient the window still holds.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub time_average_error: Option<ErrorRecord>,
    /// Fluid particles that passed a wall (0 expected).
    pub particles_lost: usize,
    /// Fluid particles removed where they left the domain and its walls' margin (the first
    /// is named in `warnings`).
    pub particles_out: u64,
    /// The open boundaries: what each let in or out.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub open_boundaries: Vec<OpenSummary>,
    /// With open boundaries, the mass of the fluid inside the domain (kg; per metre in 2D).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fluid_mass: Option<f64>,
    /// The first crossings (at most [`MAX_CROSSINGS`]): which particle, when and where.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub wall_crossings: Vec<Crossing>,
    /// RMS differences from an experiment over its range (a collapsing column: "front",
    /// "front_t3" for T ≤ 3, "height").
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub reference_errors: Vec<crate::column::ReferenceError>,
    /// The probes and their files, in name order.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub probes: Vec<ProbeSummary>,
    /// Taylor-Green: the least-squares slope of ln max|v| of the fluid against t over every
    /// step (1/s), and its relative difference from the exact −8π²/Re.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub decay_rate: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub decay_rate_error: Option<f64>,
    /// 16 hex digits: FNV-1a (64 bit) of the final positions, velocities and densities of the
    /// fluid and wall particles in creation order ([`crate::Simulation::state_checksum`]).
    pub state_checksum: String,
    /// How a run split among processes shared its particles (absent without a split).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub decomposition: Option<Decomposition>,
}

/// A split run's shares, each process's in rank order ([`crate::decomposition`]).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Decomposition {
    pub processes: usize,
    /// Each process's own fluid and wall particles at the end.
    pub own: Vec<usize>,
    /// Each process's halo (copies of other processes' particles) at the end.
    pub halo: Vec<usize>,
    /// Each process's wall seconds in the exchanges: sending and receiving the halo before an
    /// evaluation, and migrating particles and building the halo anew, waits for the other
    /// processes included.
    pub exchange_seconds: Vec<f64>,
}

/// At most this many wall crossings are recorded.
pub const MAX_CROSSINGS: usize = 20;

/// A fluid particle found behind a wall at the end of a step.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Crossing {
    pub particle: u32,
    pub step: u64,
    pub time: f64,
    pub position: Vec<f64>,
    pub velocity: Vec<f64>,
    /// Distance behind the wall's plane.
    pub depth: f64,
}

/// A probe in summary.json.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ProbeSummary {
    pub name: String,
    pub kind: crate::config::ProbeKind,
    /// Its CSV file, relative to the output folder.
    pub file: String,
    pub samples: usize,
    /// Samples with no reading (a point in the air, a gauge with no water at its foot): empty
    /// values in the CSV file.
    pub dry_samples: usize,
}
