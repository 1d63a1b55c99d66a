//! # sph-core
//!
//! A weakly-compressible Smoothed Particle Hydrodynamics solver after Stamatelos &
//! Anagnostopoulos, "Simulation of Viscous Flows with a Gridless Particle Method": the quartic
//! kernel, continuity, the Tait equation of state, momentum with Monaghan's laminar viscosity,
//! three wall treatments, predictor-corrector and RK4 time stepping, and a background grid of
//! averages. Everything is generic over the dimension `D`.
//!
//! ```
//! use sph_core::{Case, AnySimulation};
//! let case = Case::from_toml(r#"
//!     [fluid]
//!     density = 1000.0
//!     viscosity = 1e-6
//!     max_speed = 0.05
//!     [particles]
//!     spacing = 1e-4
//!     [domain]
//!     min = [0.0, 0.0]
//!     max = [1.2e-3, 1e-3]
//!     periodic = [true, false]
//!     [blocks.fluid]
//!     shape = "box"
//!     min = [0.0, 0.0]
//!     max = [1.2e-3, 1e-3]
//!     [boundaries.floor]
//!     shape = "box"
//!     min = [0.0, 0.0]
//!     max = [1.2e-3, 1e-3]
//!     faces = ["-y"]
//!     [boundaries.lid]
//!     shape = "box"
//!     min = [0.0, 0.0]
//!     max = [1.2e-3, 1e-3]
//!     faces = ["+y"]
//!     velocity = [0.05, 0.0]
//!     [time]
//!     t_end = 1e-3
//! "#, &[]).unwrap();
//! let mut sim = AnySimulation::new(&case, "couette").unwrap();
//! sim.run(f64::INFINITY, None, |_| true);
//! assert_eq!(sim.summary().status.name(), "ok");
//! ```
#![forbid(unsafe_code)]

pub mod analytic;
pub mod averaging;
pub mod checkpoint;
pub mod column;
pub mod config;
pub mod convergence;
pub mod decomposition;
pub mod domain;
pub mod error;
pub mod grid;
pub mod integrate;
pub mod kernel;
pub mod monitors;
pub mod neighbours;
pub mod ordered;
pub mod output;
pub mod particles;
pub mod physics;
pub mod pool;
pub mod probes;
pub mod reference;
pub mod report;
pub mod scene;
pub mod simulation;
pub mod tiles;

pub use checkpoint::Checkpoint;
pub use config::Case;
pub use error::{Error, Result};
pub use report::Summary;
pub use simulation::Simulation;

/// Modes and statuses print as their names.
macro_rules! display_by_name {
    ($($t:ty),*) => {
        $(impl std::fmt::Display for $t {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.name())
            }
        })*
    };
}

display_by_name!(
    config::WallModel,
    config::IntegratorKind,
    config::ProbeKind,
    report::Status,
    monitors::Monitor,
    integrate::Limit
);

/// A simulation in 2 or 3 dimensions, as the case says.
pub enum AnySimulation {
    Two(Simulation<2>),
    Three(Simulation<3>),
}

/// Calls the same method on either dimension.
macro_rules! both {
    ($self:expr, $s:ident => $body:expr) => {
        match $self {
            AnySimulation::Two($s) => $body,
            AnySimulation::Three($s) => $body,
        }
    };
}

/// Particle fields flattened for export: fluid and wall particles in creation order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Fields {
    pub dimension: usize,
    /// N × dimension, row-major.
    pub positions: Vec<f64>,
    pub velocities: Vec<f64>,
    pub density: Vec<f64>,
    pub pressure: Vec<f64>,
    pub mass: Vec<f64>,
    /// 0 fluid, 1 wall.
    pub kind: Vec<u8>,
}

/// The layout of the background grid: cell `c` spans `origin + c × cell_size` to
/// `origin + (c + 1) × cell_size`; [`AnySimulation::averages`] lists cells axis 0 fastest.
#[derive(Clone, Debug, PartialEq)]
pub struct GridShape {
    /// The lower corner of the first cell.
    pub origin: Vec<f64>,
    /// Edge length of a cell.
    pub cell_size: f64,
    /// Cells along each axis.
    pub dims: Vec<usize>,
}

impl AnySimulation {
    /// Builds the case's scene; an error names the line of the case text that sets its key.
    pub fn new(case: &Case, default_name: &str) -> Result<Self> {
        let built = match case.dimension {
            2 => scene::build::<2>(case, default_name).map(Self::Two),
            _ => scene::build::<3>(case, default_name).map(Self::Three),
        };
        built.map_err(|e| case.locate(e))
    }

    /// See [`Simulation::run`]; `keep_going` sees the state after each step.
    pub fn run(&mut self, until: f64, max_steps: Option<u64>, mut keep_going: impl FnMut(&dyn View) -> bool) -> u64 {
        both!(self, s => s.run(until, max_steps, |s| keep_going(s)))
    }

    /// Splits the run among the processes of `comm` (collective: every process holds the whole
    /// scene and keeps its share; see [`decomposition`]).
    pub fn distribute(&mut self, comm: Box<dyn decomposition::Communicator>) {
        both!(self, s => s.distribute(comm))
    }

    /// Each process's share of a split run (collective), `None` without a split.
    pub fn decomposition(&self) -> Option<report::Decomposition> {
        both!(self, s => s.decomposition())
    }

    /// Why the run stopped, if it went unstable.
    pub fn diagnosis(&self) -> Option<&str> {
        both!(self, s => s.diagnosis())
    }

    /// The state as an observer sees it after a step.
    pub fn view(&self) -> &dyn View {
        both!(self, s => s)
    }

    pub fn time(&self) -> f64 {
        both!(self, s => s.time())
    }

    /// The warnings so far ([`Simulation::warnings`]).
    pub fn warnings(&self) -> &[String] {
        both!(self, s => s.warnings())
    }

    pub fn steps(&self) -> u64 {
        both!(self, s => s.steps())
    }

    pub fn t_end(&self) -> f64 {
        both!(self, s => s.t_end())
    }

    pub fn finished(&self) -> bool {
        both!(self, s => s.finished())
    }

    pub fn summary(&self) -> Summary {
        both!(self, s => s.summary())
    }

    /// The numbers of fluid and wall particles (those of [`Self::fields`]).
    pub fn counts(&self) -> report::Counts {
        both!(self, s => s.counts())
    }

    pub fn profiles(&self) -> &[report::Profile] {
        both!(self, s => s.profiles())
    }

    pub fn dimension(&self) -> usize {
        both!(self, s => s.particles().pos.first().map_or(0, |x| x.len()))
    }

    /// The background grid's space or time averages: (cell centre, average) per cell; `None`
    /// without a background grid, or for the time averages before sampling starts.
    pub fn averages(&self, time_average: bool) -> Option<Vec<(Vec<f64>, averaging::CellAverage)>> {
        both!(self, s => s.averaging().filter(|g| !time_average || g.samples() > 0).map(|g| {
            let cells = if time_average { g.time_averages() } else { g.space_averages() };
            cells.into_iter().map(|(x, c)| (x.as_slice().to_vec(), c)).collect()
        }))
    }

    /// The background grid's layout, if the case has one.
    pub fn averaging_grid(&self) -> Option<GridShape> {
        both!(self, s => s.averaging().map(|g| {
            let corner = g.centre(&g.dims().map(|_| 0)).add_scalar(-0.5 * g.cell_size());
            GridShape {
                origin: corner.as_slice().to_vec(),
                cell_size: g.cell_size(),
                dims: g.dims().to_vec(),
            }
        }))
    }

    /// A profile along y of the background grid's averages; `None` as for [`Self::averages`].
    pub fn averaged_profile(&self, time_average: bool) -> Option<Vec<averaging::ProfilePoint>> {
        both!(self, s => s.averaging().filter(|g| !time_average || g.samples() > 0).map(|g| g.profile(1, 0, time_average)))
    }

    /// The reference's dimensionless series (Martin & Moyce's column: T, Z, τ, η), if any.
    pub fn reference_series(&self) -> Option<probes::Series> {
        both!(self, s => s.reference_series())
    }

    /// The probes' series as they are written (averaged where a probe has `average`), in name
    /// order.
    pub fn probes(&self) -> Vec<std::borrow::Cow<'_, probes::Series>> {
        both!(self, s => s.probes().series())
    }

    /// The surfaces of the model boundaries (meshes, polygons), in name order.
    pub fn surfaces(&self) -> Vec<scene::models::Surface> {
        both!(self, s => s.boundaries().iter().filter_map(scene::models::Surface::of).collect())
    }

    /// The probes' kinds and points, in name order: (kind, points flattened, N × dimension).
    pub fn probe_layout(&self) -> Vec<(config::ProbeKind, Vec<f64>)> {
        both!(self, s => s.probes().list.iter().map(|p| (p.kind, p.points.iter().flat_map(|x| x.iter().copied()).collect())).collect())
    }

    /// What the probes are compared with, if the case compares them.
    pub fn probe_reference(&self) -> Option<&probes::ProbeReference> {
        both!(self, s => s.probes().reference.as_ref())
    }

    /// The channel series, if the case compares with one.
    pub fn reference(&self) -> Option<&reference::ChannelReference> {
        both!(self, s => s.reference())
    }

    /// The particle fields, fluid and wall, in creation order.
    pub fn fields(&self) -> Fields {
        both!(self, s => View::fields(s))
    }

    /// See [`Simulation::set_fluid`].
    pub fn set_fluid(&mut self, field: simulation::FluidField, values: &[f64]) -> Result<()> {
        both!(self, s => s.set_fluid(field, values))
    }
}

/// What an observer of a run sees after each step.
pub trait View {
    /// Simulated time.
    fn time(&self) -> f64;
    /// Steps taken.
    fn steps(&self) -> u64;
    /// The case's end time.
    fn t_end(&self) -> f64;
    /// The last step's dt and the limit that set it.
    fn last_dt(&self) -> (f64, integrate::Limit);
    /// The particle fields, fluid and wall, in creation order.
    fn fields(&self) -> Fields;
    /// The same, read in place where the view can (a run's particles), else from [`Self::fields`].
    fn ordered(&self) -> ordered::Ordered<'_> {
        ordered::Ordered::of(self.fields())
    }
    /// A checkpoint of the run now; `case` is the [`checkpoint::case_text`] of its case.
    fn checkpoint(&self, case: &str) -> Checkpoint;
    /// Writes that checkpoint to `path` (a run writes it with no copy of its state).
    fn write_checkpoint(&self, case: &str, path: &std::path::Path) -> Result<()> {
        self.checkpoint(case).write(path)
    }
    /// The run's warnings so far (summary.json's `warnings`), the latest last.
    fn warnings(&self) -> &[String] {
        &[]
    }
}

impl<const D: usize> View for Simulation<D> {
    fn time(&self) -> f64 {
        self.time()
    }

    fn steps(&self) -> u64 {
        self.steps()
    }

    fn t_end(&self) -> f64 {
        self.t_end()
    }

    fn last_dt(&self) -> (f64, integrate::Limit) {
        self.last_dt()
    }

    fn checkpoint(&self, case: &str) -> Checkpoint {
        self.checkpoint(case)
    }

    fn write_checkpoint(&self, case: &str, path: &std::path::Path) -> Result<()> {
        self.write_checkpoint(case, path)
    }

    fn fields(&self) -> Fields {
        self.ordered().fields()
    }

    fn ordered(&self) -> ordered::Ordered<'_> {
        ordered::Ordered::new(self.particles(), self.creation_order())
    }

    fn warnings(&self) -> &[String] {
        self.warnings()
    }
}
