//! The case format: serde types as close to the TOML file as possible. Every table rejects
//! keys it does not know. [`Case::validate`] checks ranges; the scene builder turns a checked
//! case into objects.

mod probes;
mod scene;

use serde::{Deserialize, Serialize};

pub use probes::*;
pub use scene::*;

use crate::error::{Error, Result};

/// A whole case file.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    /// Name used in outputs (default: the file's stem).
    #[serde(default)]
    pub name: Option<String>,
    /// Number of space dimensions: 2 or 3.
    #[serde(default = "default_dimension")]
    pub dimension: usize,
    pub fluid: Fluid,
    pub particles: ParticleSpacing,
    pub domain: DomainTable,
    /// The fluid, in name order.
    #[serde(default)]
    pub blocks: Named<Block>,
    /// The walls, in name order.
    #[serde(default)]
    pub boundaries: Boundaries,
    #[serde(default)]
    pub forces: Forces,
    /// The wall treatment of every boundary that sets none itself (default: fixed particles).
    #[serde(default, deserialize_with = "walls_value")]
    pub walls: Walls,
    pub time: Time,
    /// Compare with an analytic solution at given times.
    #[serde(default)]
    pub reference: Option<Reference>,
    /// The background grid of space and time averages.
    #[serde(default)]
    pub averaging: Option<Averaging>,
    #[serde(default)]
    pub stabilisation: Stabilisation,
    #[serde(default)]
    pub monitors: MonitorBounds,
    /// Snapshots of the particle fields; absent: none.
    #[serde(default)]
    pub output: Option<Output>,
    /// Sensors sampled during the run, in name order.
    #[serde(default)]
    pub probes: Named<ProbeTable>,
    /// The text the case was read from, so that errors found later (building the scene) name
    /// the line; not part of the format.
    #[serde(skip)]
    pub origin: Option<Origin>,
    /// The folder of the case file, which model files are relative to (none: the working
    /// directory); not part of the format.
    #[serde(skip)]
    pub dir: Option<std::path::PathBuf>,
}

/// `[output]`: snapshots of the particle fields (the `sph` command writes them to HDF5).
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Output {
    /// Simulated seconds between snapshots, taken at the first step at or after each multiple
    /// (the step is not shortened to land on it); absent: the final state only.
    #[serde(default)]
    pub snapshot_interval: Option<f64>,
    /// The fields each snapshot holds beside the positions (default: all).
    #[serde(default = "all_snapshot_fields")]
    pub fields: Vec<SnapshotField>,
}

/// A per-particle field a snapshot can hold.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum SnapshotField {
    Velocity,
    Rho,
    P,
    Mass,
    Kind,
}

fn all_snapshot_fields() -> Vec<SnapshotField> {
    use SnapshotField::*;
    vec![Velocity, Rho, P, Mass, Kind]
}

/// Where a case came from: its text and the dotted keys that overrides set.
#[derive(Clone, Debug, Default)]
pub struct Origin {
    pub text: std::sync::Arc<str>,
    pub overridden: Vec<String>,
}

/// `[monitors]`: the bounds the state is held to after each step (see [`crate::monitors`]);
/// `inf` turns a monitor off.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct MonitorBounds {
    /// Bound on max |ρ/ρ₀ − 1| over fluid particles (default 0.1: ten times the 1 % that
    /// c₀ = 10 × max_speed aims at; 0.3 with a free surface, see [`Profile`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub density_deviation: Option<f64>,
    /// Bound on max |v|/c₀ (default 0.5: five times the Mach number c₀ = 10 × max_speed aims at).
    #[serde(default = "default_mach")]
    pub mach: f64,
    /// Bound on the growth (E − E₀)/E_ref of the mechanical energy, in scenes with no body force
    /// and walls at rest (default 0.05).
    #[serde(default = "default_energy_growth")]
    pub energy_growth: f64,
    /// "stop" (default): end the run with a diagnosis, keeping the state of the step before;
    /// "warn": record a warning (once per monitor) and go on.
    #[serde(default)]
    pub action: MonitorAction,
    /// A fluid particle that leaves the domain (and its walls' margin): "remove" (default) it
    /// and go on, counting it in `particles_out`, or "stop" the run with a diagnosis.
    #[serde(default)]
    pub domain: DomainAction,
}

impl Default for MonitorBounds {
    fn default() -> Self {
        Self {
            density_deviation: None,
            mach: default_mach(),
            energy_growth: default_energy_growth(),
            action: MonitorAction::default(),
            domain: DomainAction::default(),
        }
    }
}

fn default_mach() -> f64 {
    0.5
}
fn default_energy_growth() -> f64 {
    0.05
}

/// What a monitor beyond its bound does.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum MonitorAction {
    #[default]
    Stop,
    Warn,
}

/// The defaults of the keys a case leaves out that depend on the scene: those of a free
/// surface (the scene has gravity, and its fluid does not reach the top of the domain along it,
/// or no wall closes that top), [`FREE_SURFACE`], or those of a closed flow, [`CLOSED`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Profile {
    /// `stabilisation.density_diffusion`: δ.
    pub density_diffusion: f64,
    /// `stabilisation.artificial_viscosity`: α.
    pub artificial_viscosity: f64,
    /// `stabilisation.riemann_dissipation`: ζ.
    pub riemann_dissipation: f64,
    /// `monitors.density_deviation`.
    pub density_deviation: f64,
}

/// A free surface: density diffusion δ = 0.1 with the hydrostatic correction (Fourtakas et al.
/// 2019), as DualSPHysics runs by default, and the Riemann dissipation of Zhang, Hu & Adams
/// (2017) with their limiter ζ = 3, which damps an impact's pressure waves where artificial
/// viscosity would damp the whole flow (README: "Write your own scene"). The density
/// bound is 0.3: an impact compresses the fluid by about u/c₀ (the water hammer: 0.1 at
/// `fluid.max_speed`, up to 0.16 measured), and the thin sheets at the resolution's limit that a
/// splash leaves expand by up to 0.25; DualSPHysics drops particles beyond ±30 % (RhopOutMin =
/// 700, RhopOutMax = 1300).
pub const FREE_SURFACE: Profile = Profile {
    density_diffusion: 0.1,
    artificial_viscosity: 0.0,
    riemann_dissipation: 3.0,
    density_deviation: 0.3,
};

/// A closed flow (a channel, a cavity, a tank filled to its lid): no artificial dissipation,
/// which would spoil its accuracy, and the bound of a flow whose density departs from ρ₀ by
/// about Ma² = 1 %, ten times that.
pub const CLOSED: Profile = Profile {
    density_diffusion: 0.0,
    artificial_viscosity: 0.0,
    riemann_dissipation: 0.0,
    density_deviation: 0.1,
};

/// What a fluid particle that leaves the domain does to the run.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum DomainAction {
    /// The particle is removed and counted; the run goes on.
    #[default]
    Remove,
    /// The run stops with a diagnosis, keeping the state of the step before.
    Stop,
}

/// `[stabilisation]`: terms that keep violent flows clean; 0 leaves one out. Without a value,
/// a scene with a free surface gets those of [`FREE_SURFACE`], any other none ([`CLOSED`]).
#[derive(Clone, Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Stabilisation {
    /// α of Monaghan's artificial viscosity.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub artificial_viscosity: Option<f64>,
    /// δ of Molteni & Colagrossi's density diffusion.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub density_diffusion: Option<f64>,
    /// ζ, the limiter of the Riemann dissipation of Zhang, Hu & Adams (2017)
    /// ([`crate::physics::viscosity::Dissipation`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub riemann_dissipation: Option<f64>,
    /// A of the particle shifting δr = −A h U₀ Δt ∇C (Sun et al. 2017's δ⁺-SPH).
    #[serde(default)]
    pub shifting: f64,
}

fn default_dimension() -> usize {
    2
}

/// `[fluid]`: material constants and the equation of state.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Fluid {
    /// Rest density ρ₀ (kg/m³).
    pub density: f64,
    /// Kinematic viscosity ν (m²/s); 0 leaves the laminar viscous term out.
    #[serde(default)]
    pub viscosity: f64,
    /// Artificial sound speed c₀ (m/s). Give this or `max_speed`.
    #[serde(default)]
    pub sound_speed: Option<f64>,
    /// Expected maximum flow speed (m/s): c₀ = 10 × max_speed.
    #[serde(default)]
    pub max_speed: Option<f64>,
    /// Tait exponent γ (default 7).
    #[serde(default = "default_gamma")]
    pub gamma: f64,
    /// The laminar viscous term: "morris" (Morris et al. 1997; default), "monaghan" (eq. 10 with
    /// the coefficient that reproduces ν on the particle lattice) or "monaghan_continuum" (eq. 10
    /// with the continuum coefficient K = 2(d+2)).
    #[serde(default)]
    pub viscous_term: ViscousTerm,
}

/// The laminar viscous term.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum ViscousTerm {
    Monaghan,
    MonaghanContinuum,
    #[default]
    Morris,
}

fn default_gamma() -> f64 {
    7.0
}

/// `[particles]`: resolution.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ParticleSpacing {
    /// Initial particle spacing Δx (m).
    pub spacing: f64,
    /// Smoothing length over spacing, h/Δx (default 1.2: support 2.5h = 3Δx).
    #[serde(default = "default_smoothing_ratio")]
    pub smoothing_ratio: f64,
    /// The kernel's function: `"quartic"` (eq. 5, the default) or `"wendland_c4"`, both of
    /// support 2.5h ([`crate::kernel`]).
    #[serde(default)]
    pub kernel: crate::kernel::Shape,
}

fn default_smoothing_ratio() -> f64 {
    1.2
}

/// `[forces]`: body forces per unit mass (m/s²), one component per dimension.
#[derive(Clone, Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Forces {
    /// A driving body force (the F of Poiseuille flow).
    #[serde(default)]
    pub body: Option<Vec<f64>>,
    /// Gravity.
    #[serde(default)]
    pub gravity: Option<Vec<f64>>,
}

/// `[walls]`: the wall treatment (paper section 2.5).
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(tag = "model", rename_all = "snake_case", deny_unknown_fields)]
pub enum Walls {
    /// Layers of fixed wall particles whose density follows the continuity equation.
    FixedParticles {
        /// Number of layers (default: enough to fill the kernel support).
        #[serde(default)]
        layers: Option<usize>,
        /// Velocity the viscous term sees at wall particles: "quadratic" (each fluid particle's
        /// quadratic fit of its neighbours' velocity continued through the wall, with the
        /// viscous sum normalised by its lattice moment, see [`crate::physics::quadratic_wall`];
        /// containers' flat faces only), "morris" (extrapolated linearly through the wall,
        /// Morris et al. 1997) or "wall" (the wall's own velocity). Default: "quadratic" where
        /// it serves (a viscous fluid with the Morris term, walls that are containers' faces
        /// keeping their place), else "morris".
        #[serde(default)]
        no_slip: Option<NoSlipModel>,
        /// Upper bound of Morris's extrapolation factor β (default 6: exact on the initial lattice).
        #[serde(default = "default_beta_max")]
        beta_max: f64,
        /// Let wall particles take negative pressure. Default: yes in a closed channel, where the
        /// pressure oscillates about zero; no with a free surface (dam break), where the wall
        /// pressure is clamped at zero, so a wall pushes fluid away but never holds it and a
        /// receding surface leaves no film hanging on the wall.
        #[serde(default)]
        suction: Option<bool>,
        /// How wall particles get their pressure: "continuity" (their density follows the
        /// continuity equation, as in the paper; the default of a closed scene) or
        /// "extrapolated" (from the fluid around them, with the hydrostatic term, Adami et al.
        /// 2012; the default with open boundaries, where fluid streams past a wall's ends and
        /// a continuity density there drifts without bound).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pressure: Option<WallPressure>,
        /// A last-resort repulsion from the walls within a quarter spacing of them, where the
        /// wall particles' pressure normally keeps the fluid out (for violent impacts, see
        /// [`crate::physics::walls::Backstop`]): walls whose particles stay. Default: with a
        /// free surface or open boundaries, on the walls whose particles stay; else none.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        backstop: Option<bool>,
        /// In the density diffusion, take a wall particle's density as at least ρ₀, the density
        /// of the zero pressure its clamp leaves it (else its own density). Where the fluid
        /// leaves a wall its continuity density stays low and draws the fluid's down (see
        /// [`crate::physics::diffusion::MolteniColagrossi`]). With `pressure = "continuity"`
        /// and no suction only.
        #[serde(default)]
        diffusion_floor: bool,
    },
    /// Mirror (ghost) particles, rebuilt from the fluid at each evaluation.
    Mirror {
        /// Free slip, as the paper describes (the viscous term sees the image's velocity, whose
        /// normal component is reversed); default false: no slip (the viscous term sees the
        /// velocity relative to the wall reversed).
        #[serde(default)]
        free_slip: bool,
    },
    /// Lennard-Jones repulsion from points on the walls (eq. 12).
    LennardJones {
        /// D (m²/s²) (default (c₀/10)², the square of the expected maximum speed).
        #[serde(default)]
        strength: Option<f64>,
        /// r₀ (m) (default half a spacing: no force on the initial lattice).
        #[serde(default)]
        r0: Option<f64>,
        /// Exponent p₁ (default 12).
        #[serde(default = "default_p1")]
        p1: i32,
        /// Exponent p₂ (default 4).
        #[serde(default = "default_p2")]
        p2: i32,
    },
}

/// The options of each wall model, by which a `[walls]` table without `model` names its model.
const WALL_OPTIONS: [(&str, &[&str]); 3] = [
    (
        "fixed_particles",
        &[
            "layers",
            "no_slip",
            "beta_max",
            "suction",
            "pressure",
            "backstop",
            "diffusion_floor",
        ],
    ),
    ("mirror", &["free_slip"]),
    ("lennard_jones", &["strength", "r0", "p1", "p2"]),
];

/// A wall table as the case writes it: `model` may be left out, and is then the model whose
/// options the table sets (fixed particles for none, or for options of no model, which the
/// model's own keys then refuse by name).
fn walls_value<'de, D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Walls, D::Error> {
    use serde::de::Error as _;
    let mut value = toml::Value::deserialize(d)?;
    if let toml::Value::Table(t) = &mut value
        && !t.contains_key("model")
    {
        let model = WALL_OPTIONS
            .iter()
            .find(|(_, keys)| t.keys().all(|k| keys.contains(&k.as_str())))
            .map_or("fixed_particles", |(m, _)| m);
        t.insert("model".into(), toml::Value::String(model.into()));
    }
    value.try_into().map_err(D::Error::custom)
}

/// A boundary's own `walls` table: see [`walls_value`].
pub(crate) fn boundary_walls<'de, D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Option<Walls>, D::Error> {
    walls_value(d).map(Some)
}

impl Default for Walls {
    fn default() -> Self {
        Self::FixedParticles {
            layers: None,
            no_slip: None,
            beta_max: default_beta_max(),
            suction: None,
            pressure: None,
            backstop: None,
            diffusion_floor: false,
        }
    }
}

/// The wall models, without their options.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum WallModel {
    FixedParticles,
    Mirror,
    LennardJones,
}

impl WallModel {
    /// The name used in case files and outputs.
    pub fn name(self) -> &'static str {
        match self {
            Self::FixedParticles => "fixed_particles",
            Self::Mirror => "mirror",
            Self::LennardJones => "lennard_jones",
        }
    }
}

impl Walls {
    /// The model.
    pub fn model(&self) -> WallModel {
        match self {
            Self::FixedParticles { .. } => WallModel::FixedParticles,
            Self::Mirror { .. } => WallModel::Mirror,
            Self::LennardJones { .. } => WallModel::LennardJones,
        }
    }

    /// The model's name.
    pub fn name(&self) -> &'static str {
        self.model().name()
    }
}

fn default_beta_max() -> f64 {
    6.0
}
fn default_p1() -> i32 {
    12
}
fn default_p2() -> i32 {
    4
}

impl Walls {
    /// Range checks; `at` is the table's dotted name.
    pub fn check(&self, at: &str) -> Result<()> {
        match self {
            Walls::FixedParticles { layers, beta_max, .. } => {
                if *layers == Some(0) {
                    return Err(Error::invalid(&format!("{at}.layers"), 0, "needs at least one layer"));
                }
                if beta_max.is_nan() || *beta_max < 1.0 {
                    return Err(Error::invalid(&format!("{at}.beta_max"), beta_max, "must be ≥ 1"));
                }
            }
            Walls::Mirror { .. } => {}
            Walls::LennardJones { strength, r0, p1, p2 } => {
                if let Some(s) = strength {
                    positive(&format!("{at}.strength"), *s)?;
                }
                if let Some(r) = r0 {
                    positive(&format!("{at}.r0"), *r)?;
                }
                if p1 <= p2 || *p2 < 1 {
                    return Err(Error::invalid(&format!("{at}.p1"), p1, format!("needs p1 > p2 ≥ 1 (p2 = {p2})")));
                }
            }
        }
        Ok(())
    }
}

/// How fixed wall particles get their pressure.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum WallPressure {
    #[default]
    Continuity,
    Extrapolated,
}

/// How fixed wall particles enter the viscous term.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum NoSlipModel {
    Quadratic,
    Morris,
    Wall,
}

/// `[time]`: integration.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Time {
    /// End time (s).
    pub t_end: f64,
    /// Fixed time step (s); leave it out for an adaptive one.
    #[serde(default)]
    pub dt: Option<f64>,
    /// Factor on the stability limits for the adaptive step (default 1).
    #[serde(default = "default_cfl")]
    pub cfl: f64,
    /// "predictor_corrector" (default), "adams_bashforth" or "rk4".
    #[serde(default)]
    pub integrator: IntegratorKind,
    /// Accept a fixed `dt` above the stability limits (default false: refused).
    #[serde(default)]
    pub allow_unstable_dt: bool,
}

fn default_cfl() -> f64 {
    1.0
}

/// The time integration scheme.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum IntegratorKind {
    /// Monaghan's predictor-corrector (two evaluations per step; the explicit midpoint rule).
    #[default]
    PredictorCorrector,
    /// Second-order Adams-Bashforth (one evaluation per step, the last step's rates reused).
    AdamsBashforth,
    /// Classical fourth-order Runge-Kutta (four evaluations per step).
    Rk4,
}

impl IntegratorKind {
    /// The name used in case files and outputs.
    pub fn name(self) -> &'static str {
        match self {
            Self::PredictorCorrector => "predictor_corrector",
            Self::AdamsBashforth => "adams_bashforth",
            Self::Rk4 => "rk4",
        }
    }
}

/// `[reference]`: an analytic solution or an experiment to compare with.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Reference {
    /// "couette", "poiseuille", "martin_moyce" or "taylor_green".
    pub solution: Solution,
    /// Martin & Moyce: the block that is the collapsing column.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub column: Option<String>,
    /// Times (s) at which errors (and, for channel flows, profiles) are reported.
    #[serde(default)]
    pub times: Vec<f64>,
    /// Seconds between measurements of front and height (dam break; default √(a/g)/50).
    #[serde(default)]
    pub sample_interval: Option<f64>,
    /// Tabulated: the CSV file of reference profiles (a header of column names, `#` comments),
    /// relative to the directory the run starts in.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
    /// Tabulated: the line probes compared with the file, by probe name.
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub profiles: Named<ProfileColumns>,
}

/// `[reference.profiles.PROBE]`: which of the file's columns a line probe is compared with.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ProfileColumns {
    /// The column of positions: the coordinate along the line's main axis.
    pub position: String,
    /// The column of the reference values.
    pub value: String,
    /// The probe's column stem compared: "p", "rho", "u_x", "u_y" or "u_z".
    pub field: String,
}

/// The references.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Solution {
    /// Eq. 13.
    Couette,
    /// Eq. 14.
    Poiseuille,
    /// Martin & Moyce's (1952) collapsing column, n² = 2.
    MartinMoyce,
    /// The decaying Taylor-Green vortex (2D, periodic).
    TaylorGreen,
    /// Fluid at rest: each point probe's pressure against ρ₀ |g| d, d its depth below the
    /// initial free surface.
    Hydrostatic,
    /// Line probes' profiles against the columns of `reference.file`.
    Tabulated,
}

impl Solution {
    /// The name used in case files.
    pub fn name(self) -> &'static str {
        match self {
            Self::Couette => "couette",
            Self::Poiseuille => "poiseuille",
            Self::MartinMoyce => "martin_moyce",
            Self::Hydrostatic => "hydrostatic",
            Self::Tabulated => "tabulated",
            Self::TaylorGreen => "taylor_green",
        }
    }
}

/// `[averaging]`: the background grid.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Averaging {
    /// Cell edge (m) (default: one particle spacing).
    #[serde(default)]
    pub cell_size: Option<f64>,
    /// Time (s) from which space averages are summed into time averages (default 0).
    #[serde(default)]
    pub t_start: f64,
}

/// A number as an error message shows it: plain, or in scientific notation when very large or
/// very small (1e-300 is not three hundred zeros).
pub fn show(x: f64) -> String {
    if x == 0.0 || !x.is_finite() || (1e-4..1e15).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// Checks that `value` is finite and positive.
pub fn positive(key: &str, value: f64) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(Error::invalid(key, show(value), "must be a finite positive number"))
    }
}

/// Checks that `value` is finite and not negative.
pub fn non_negative(key: &str, value: f64) -> Result<f64> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(Error::invalid(key, show(value), "must be a finite number ≥ 0"))
    }
}

impl Case {
    /// Reads the case file at `path`, then as [`Case::from_toml`]; errors do not name the file
    /// (one that cannot be read is [`Error::CaseFile`]).
    pub fn from_file(path: &std::path::Path, overrides: &[(String, String)]) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(Error::CaseFile)?;
        let mut case = Self::from_toml(&text, overrides)?;
        case.dir = path.parent().map(std::path::Path::to_path_buf);
        Ok(case)
    }

    /// Reads a case from TOML text, then applies `overrides` (dotted key, TOML value) in order.
    pub fn from_toml(text: &str, overrides: &[(String, String)]) -> Result<Self> {
        let mut table: toml::Table = text.parse().map_err(|e: toml::de::Error| Error::Parse(e.to_string()))?;
        check_keys(&table).map_err(|e| e.located(text, &[]))?;
        // the file alone first, so that its errors point at its lines
        let mut case: Case = toml::from_str(text).map_err(|e| Error::Parse(e.to_string()))?;
        let origin = Origin {
            text: text.into(),
            overridden: overrides.iter().map(|(k, _)| k.clone()).collect(),
        };
        if overrides.is_empty() {
            case.origin = Some(origin);
            case.validate().map_err(|e| case.locate(e))?;
            return Ok(case);
        }
        for (key, value) in overrides {
            set_dotted(&mut table, key, value)?;
        }
        check_keys(&table)?;
        let mut case: Case = toml::Value::Table(table).try_into().map_err(|e: toml::de::Error| {
            let keys: Vec<&str> = overrides.iter().map(|(k, _)| k.as_str()).collect();
            Error::Override {
                key: keys.join(", "),
                message: e.to_string().trim().to_string(),
            }
        })?;
        case.origin = Some(origin);
        case.validate().map_err(|e| case.locate(e))?;
        Ok(case)
    }

    /// `e` with the line of the case's text that sets its key (see [`Error::located`]).
    pub fn locate(&self, e: Error) -> Error {
        match &self.origin {
            Some(o) => e.located(&o.text, &o.overridden.iter().map(String::as_str).collect::<Vec<_>>()),
            None => e,
        }
    }

    /// Range and consistency checks that the types cannot express.
    pub fn validate(&self) -> Result<()> {
        if self.dimension != 2 && self.dimension != 3 {
            return Err(Error::invalid("dimension", self.dimension, "must be 2 or 3"));
        }
        let f = &self.fluid;
        positive("fluid.density", f.density)?;
        non_negative("fluid.viscosity", f.viscosity)?;
        positive("fluid.gamma", f.gamma)?;
        match (f.sound_speed, f.max_speed) {
            (Some(c), None) => drop(positive("fluid.sound_speed", c)?),
            (None, Some(u)) => drop(positive("fluid.max_speed", u)?),
            (Some(c), Some(_)) => {
                return Err(Error::invalid(
                    "fluid.sound_speed",
                    c,
                    "give either sound_speed or max_speed, not both",
                ));
            }
            (None, None) => {
                return Err(Error::invalid(
                    "fluid.sound_speed",
                    "(missing)",
                    "give sound_speed (c₀) or max_speed (c₀ = 10 × max_speed)",
                ));
            }
        }
        positive("particles.spacing", self.particles.spacing)?;
        positive("particles.smoothing_ratio", self.particles.smoothing_ratio)?;
        if self.particles.smoothing_ratio < 1.0 {
            return Err(Error::invalid(
                "particles.smoothing_ratio",
                self.particles.smoothing_ratio,
                "h must be at least the spacing (ratio ≥ 1), or particles lose their neighbours",
            ));
        }
        self.check_scene()?;
        for (key, v) in [("forces.body", &self.forces.body), ("forces.gravity", &self.forces.gravity)] {
            if let Some(v) = v {
                vector(key, v, self.dimension)?;
            }
        }
        self.walls.check("walls")?;
        let st = &self.stabilisation;
        for (key, value) in [
            ("stabilisation.artificial_viscosity", st.artificial_viscosity),
            ("stabilisation.density_diffusion", st.density_diffusion),
            ("stabilisation.riemann_dissipation", st.riemann_dissipation),
            ("stabilisation.shifting", Some(st.shifting)),
        ] {
            value.map(|v| non_negative(key, v)).transpose()?;
        }
        let m = &self.monitors;
        for (key, bound) in [
            ("monitors.density_deviation", m.density_deviation.unwrap_or(1.0)),
            ("monitors.mach", m.mach),
            ("monitors.energy_growth", m.energy_growth),
        ] {
            if bound.is_nan() || bound <= 0.0 {
                return Err(Error::invalid(key, bound, "must be > 0 (inf turns the monitor off)"));
            }
        }
        let t = &self.time;
        positive("time.t_end", t.t_end)?;
        if let Some(dt) = t.dt {
            positive("time.dt", dt)?;
        }
        positive("time.cfl", t.cfl)?;
        if let Some(r) = &self.reference {
            let dam = r.solution == Solution::MartinMoyce;
            match (&r.column, dam) {
                (Some(c), false) => {
                    return Err(Error::invalid(
                        "reference.column",
                        format!("\"{c}\""),
                        "only martin_moyce takes a column",
                    ));
                }
                (None, true) => {
                    return Err(Error::invalid(
                        "reference.column",
                        "(missing)",
                        "martin_moyce needs the block that is the column",
                    ));
                }
                (Some(c), true) if !self.blocks.contains_key(c) => {
                    return Err(Error::invalid("reference.column", format!("\"{c}\""), "names no block"));
                }
                _ => {}
            }
            if let Some(i) = r.sample_interval {
                positive("reference.sample_interval", i)?;
            }
            let at_end = matches!(r.solution, Solution::Hydrostatic | Solution::Tabulated);
            if !dam && !at_end && r.times.is_empty() {
                return Err(Error::invalid("reference.times", "[]", "name at least one time"));
            }
            for &time in &r.times {
                if !(time.is_finite() && time > 0.0 && time <= t.t_end) {
                    return Err(Error::invalid(
                        "reference.times",
                        time,
                        format!("each time must lie in (0, time.t_end = {}]", t.t_end),
                    ));
                }
            }
            if r.times.windows(2).any(|w| w[1] <= w[0]) {
                return Err(Error::invalid("reference.times", format!("{:?}", r.times), "times must increase"));
            }
            self.check_tabulated(r)?;
        }
        if let Some(a) = &self.averaging {
            if let Some(c) = a.cell_size {
                positive("averaging.cell_size", c)?;
            }
            non_negative("averaging.t_start", a.t_start)?;
        }
        for (name, probe) in &self.probes {
            probe.check(name, self)?;
        }
        if let Some(o) = &self.output {
            if let Some(i) = o.snapshot_interval {
                positive("output.snapshot_interval", i)?;
            }
            for (k, f) in o.fields.iter().enumerate() {
                if o.fields[..k].contains(f) {
                    return Err(Error::invalid("output.fields", format!("{:?}", o.fields), "names a field twice"));
                }
            }
        }
        Ok(())
    }
}

/// The 1-based line of `text` that sets the dotted `key`: its `name = …` line under its
/// `[table]` header (or the line of an inline table holding it), or the header of a table key.
pub fn line_of(text: &str, key: &str) -> Option<usize> {
    let mut table = String::new();
    for (i, raw) in text.lines().enumerate() {
        let line = raw.trim();
        let full = if let Some(header) = line.strip_prefix('[').and_then(|l| l.split(']').next()) {
            table = header.trim().to_string();
            table.clone()
        } else if let Some((name, _)) = line.split_once('=').filter(|_| !line.starts_with('#')) {
            let name = name.trim().trim_matches('"');
            if table.is_empty() {
                name.to_string()
            } else {
                format!("{table}.{name}")
            }
        } else {
            continue;
        };
        if key == full || key.starts_with(&format!("{full}.")) && !line.starts_with('[') {
            return Some(i + 1);
        }
    }
    None
}

/// Sets `key` (dotted path) in `table` to `value`, parsed as a TOML value; a value that is not
/// valid TOML is taken as a string (`--set walls.model=mirror`).
pub fn set_dotted(table: &mut toml::Table, key: &str, value: &str) -> Result<()> {
    let err = |message: String| Error::Override {
        key: key.to_string(),
        message,
    };
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(err("a key is a dotted path such as particles.spacing".into()));
    }
    let parsed: toml::Value = match format!("v = {value}").parse::<toml::Table>() {
        Ok(mut t) => t.remove("v").expect("the key just parsed"),
        Err(_) => toml::Value::String(value.to_string()),
    };
    let mut node = table;
    for (i, part) in parts[..parts.len() - 1].iter().enumerate() {
        let entry = node
            .entry(part.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        node = match entry {
            toml::Value::Table(t) => t,
            _ => return Err(err(format!("{} is a value, not a table", parts[..=i].join(".")))),
        };
    }
    node.insert(parts[parts.len() - 1].to_string(), parsed);
    Ok(())
}

/// The name a case file's runs take unless the case sets one: the file's stem ("case" if none).
pub fn case_name(path: &std::path::Path) -> String {
    path.file_stem().map_or_else(|| "case".into(), |s| s.to_string_lossy().into_owned())
}

/// Splits `KEY=VALUE`.
pub fn parse_assignment(s: &str) -> Result<(String, String)> {
    match s.split_once('=') {
        Some((k, v)) if !k.trim().is_empty() => Ok((k.trim().to_string(), v.trim().to_string())),
        _ => Err(Error::Override {
            key: s.to_string(),
            message: "expected KEY=VALUE, e.g. particles.spacing=0.02".into(),
        }),
    }
}
