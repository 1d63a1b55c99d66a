//! Turns a checked [`Case`] into a [`Simulation`]: the case's tables become a scene (shapes,
//! fluid blocks, boundaries with finite faces), the particles, and only the passes the scene's
//! physics needs, decided once before the first step.
//!
//! Order of the particles: the fluid of each block in name order, then the wall particles of
//! each boundary in name order (that is their creation order, which outputs keep); in the
//! arrays the walls that move come before those that stay, so that only they are integrated.

pub mod boundaries;
pub mod fields;
pub mod fill;
pub mod mesh;
pub mod model_file;
pub mod models;
pub mod open;
mod passes;
pub mod shapes;

use boundaries::{Boundary, WallPlane, WallSurface};
use fields::BlockFields;
use models::Fit;
use open::Open;
use passes::{LaminarTerm, NoSlipKind, pair_rates};
use shapes::Shape;

use crate::averaging::BackgroundGrid;
use crate::config::{CLOSED, Case, FREE_SURFACE, NoSlipModel, OpenKind, Solution, ViscousTerm, WallPressure, Walls};
use crate::domain::Domain;
use crate::error::{Error, Result};
use crate::grid::Grid;
use crate::integrate::{Limits, Tableau};
use crate::kernel::{Kernel, Smoothing};
use crate::monitors::{EnergyBudget, Monitors};
use crate::neighbours::NeighbourList;
use crate::particles::{Kind, NO_PLANE, Particles, Vector};
use crate::physics::diffusion::MolteniColagrossi;
use crate::physics::eos::Tait;
use crate::physics::quadratic_wall::{QuadraticFit, QuadraticNoSlip};
use crate::physics::shifting::Shifting;
use crate::physics::viscosity::{Dissipation, Laminar, MorrisViscosity};
use crate::physics::walls::{Backstop, ExtrapolatedPressure, LennardJones, MirrorNoSlip, Mirrors, Morris, Plane, SlidingWalls};
use crate::probes::ProbeReference;
use crate::reference::{channel_reference, column_reference, taylor_green_reference};
use crate::simulation::{Parts, Simulation, TimeStep};

/// The Verlet lists' skin as a fraction of the kernel support: lists about 20 % longer than
/// the neighbours they hold (2D), rebuilt once a particle has moved 5 % of the support.
pub const SKIN: f64 = 0.1;

/// Most particles a case may ask for: about 200 bytes each stay well inside a 24 GiB machine.
pub const MAX_PARTICLES: f64 = 5e7;

/// Most neighbour-search cells a domain may span: two grids of 8 bytes a cell in 3.2 GB.
pub const MAX_CELLS: f64 = 2e8;

/// Most cells a background grid may have.
const MAX_AVERAGING_CELLS: f64 = 1e8;

fn vector<const D: usize>(v: &Option<Vec<f64>>) -> Option<Vector<D>> {
    v.as_ref()
        .map(|v| Vector::<D>::from_iterator(v.iter().copied()))
        .filter(|v| v.norm() > 0.0)
}

/// The fluid of the scene: positions, velocities, pressures, and how many were removed where
/// they overlapped a wall.
struct Fluid<const D: usize> {
    particles: Vec<(Vector<D>, Vector<D>, f64)>,
    removed: usize,
}

/// Fills the blocks in name order, refusing blocks that overlap, and removes the fluid that
/// overlaps a wall ([`fill::overlaps_wall`], `cells` the solids' wall particles).
fn fill_blocks<const D: usize>(
    case: &Case,
    boundaries: &[Boundary<D>],
    cells: &[Option<fill::WallCells<D>>],
    fields: &[(String, Shape<D>, BlockFields<D>)],
    origin: &Vector<D>,
) -> Result<Fluid<D>> {
    let dx = case.particles.spacing;
    let mut fluid = Fluid {
        particles: Vec::new(),
        removed: 0,
    };
    let mut clearances = fill::Clearances::new(boundaries.len(), *origin, dx);
    for (i, (name, shape, f)) in fields.iter().enumerate() {
        let points = fill::block_points(shape, dx, origin);
        if points.is_empty() {
            return Err(Error::invalid(
                &format!("blocks.{name}"),
                "",
                format!("holds no particle on the lattice of particles.spacing = {dx}"),
            ));
        }
        for x in points {
            if let Some((other, _, _)) = fields[..i].iter().find(|(_, s, _)| s.contains(&x)) {
                return Err(Error::invalid(
                    &format!("blocks.{name}"),
                    "",
                    format!("overlaps block {other} (at {:?}): blocks may touch, not overlap", x.as_slice()),
                ));
            }
            if fill::overlaps_wall(&x, boundaries, cells, &mut clearances, dx) {
                fluid.removed += 1;
            } else {
                let x = fill::clear_of_solids(x, boundaries, cells, &mut clearances, dx);
                fluid.particles.push((x, f.velocity(&x), f.pressure(&x)));
            }
        }
    }
    if fluid.particles.is_empty() {
        return Err(Error::invalid(
            "blocks",
            "",
            format!("no fluid is left: all {} particles of the blocks overlap a wall", fluid.removed),
        ));
    }
    Ok(fluid)
}

/// The initial pressure of a wall particle: that of a hydrostatic block whose extent across
/// gravity holds it, the block's sides that rest on a wall extended through that wall (so the
/// walls a column stands on and leans against carry its weight); else 0.
fn wall_pressure<const D: usize>(
    x: &Vector<D>,
    blocks: &[(String, Shape<D>, BlockFields<D>)],
    boundaries: &[Boundary<D>],
    up: Option<usize>,
    dx: f64,
) -> f64 {
    let Some(up) = up else { return 0.0 };
    let on_wall = |k: usize, at: f64, upper: bool| boundaries::walled_at(boundaries, k, at, upper, 0.5 * dx);
    for (_, shape, f) in blocks.iter().filter(|b| b.2.hydrostatic()) {
        let (lo, hi) = shape.bounds();
        let within = (0..D)
            .filter(|&k| k != up)
            .all(|k| (x[k] >= lo[k] || on_wall(k, lo[k], false)) && (x[k] <= hi[k] || on_wall(k, hi[k], true)));
        if within {
            return f.pressure(x);
        }
    }
    0.0
}

/// The wall treatment of a boundary: its own, which must be the scene's model (one model per
/// scene), or the scene's.
fn treatment<'a>(case: &'a Case, name: &str) -> Result<&'a Walls> {
    let b = &case.boundaries[name];
    match &b.walls {
        Some(w) if std::mem::discriminant(w) != std::mem::discriminant(&case.walls) => Err(Error::invalid(
            &format!("boundaries.{name}.walls.model"),
            format!("\"{}\"", w.name()),
            format!(
                "a scene has one wall model ([walls] model = \"{}\"); a boundary may change its options only",
                case.walls.name()
            ),
        )),
        Some(w) => Ok(w),
        None => Ok(&case.walls),
    }
}

/// The layers of fixed wall particles a treatment asks for (default: fill the support).
fn layers(walls: &Walls, radius: f64, dx: f64) -> Option<usize> {
    match walls {
        Walls::FixedParticles { layers, .. } => Some(layers.unwrap_or((radius / dx - 1e-9).ceil() as usize)),
        _ => None,
    }
}

/// Whether a boundary moves other than along its own faces (a piston, a solid that moves).
fn moves_across<const D: usize>(b: &Boundary<D>) -> bool {
    b.motion
        .is_some_and(|m| !b.flat() || b.planes().iter().any(|p| p.normal.dot(&m.direction()).abs() > 0.0))
}

/// The no-slip model of fixed wall particles where the case leaves `walls.no_slip` out: the
/// quadratic fit where it serves (a viscous fluid with the Morris term, and every boundary a
/// container's faces that keep their place), else Morris's continuation where every wall keeps
/// its place, else the walls' own velocity.
fn default_no_slip<const D: usize>(case: &Case, boundaries: &[Boundary<D>]) -> NoSlipModel {
    let still = boundaries.iter().all(|b| !moves_across(b));
    let serves =
        case.fluid.viscosity > 0.0 && case.fluid.viscous_term == ViscousTerm::Morris && still && boundaries.iter().all(|b| b.flat());
    match (serves, still) {
        (true, _) => NoSlipModel::Quadratic,
        (false, true) => NoSlipModel::Morris,
        (false, false) => NoSlipModel::Wall,
    }
}

/// Refuses a wall treatment that cannot serve a boundary, naming the key.
fn check_treatment<const D: usize>(case: &Case, b: &Boundary<D>) -> Result<()> {
    let moves_across = moves_across(b);
    let refuse = |key: &str, value: &str, why: String| Err(Error::invalid(key, value, why));
    match treatment(case, &b.name)? {
        Walls::Mirror { .. } if !b.flat() => refuse(
            "walls.model",
            "\"mirror\"",
            format!(
                "mirror images serve the flat faces of a box container; boundary {} is a {} {}: use fixed_particles or lennard_jones",
                b.name,
                if b.solid() { "solid" } else { "container" },
                b.shape.kind().name()
            ),
        ),
        Walls::Mirror { .. } | Walls::LennardJones { .. } if moves_across => refuse(
            "walls.model",
            &format!("\"{}\"", case.walls.name()),
            format!(
                "{} walls serve walls that keep their place (at rest, or sliding along themselves); boundary {} moves: use fixed_particles",
                case.walls.name(),
                b.name
            ),
        ),
        Walls::FixedParticles {
            no_slip: Some(NoSlipModel::Morris),
            ..
        } if moves_across => refuse(
            "walls.no_slip",
            "\"morris\"",
            format!(
                "Morris's extrapolation needs walls that keep their place; boundary {} moves: set walls.no_slip = \"wall\"",
                b.name
            ),
        ),
        _ => Ok(()),
    }
}

/// Whether the scene has a free surface: gravity acts along a non-periodic axis, and the top of
/// the `fluid` (its highest particle along −g, over the non-periodic axes) lies more than a
/// spacing below the domain's highest corner, or (gravity along an axis) no wall closes the
/// domain's top.
fn free_surface<const D: usize>(
    gravity: Option<Vector<D>>,
    domain: &Domain<D>,
    boundaries: &[Boundary<D>],
    fluid: &Fluid<D>,
    dx: f64,
) -> bool {
    let Some(g) = gravity else { return false };
    let up = Vector::<D>::from_fn(|k, _| if domain.periodic[k] { 0.0 } else { -g[k] });
    let Some(up) = up.try_normalize(0.0) else { return false };
    let top = fluid.particles.iter().map(|(x, ..)| up.dot(x)).fold(f64::NEG_INFINITY, f64::max);
    let ceiling: f64 = (0..D).map(|k| up[k] * if up[k] > 0.0 { domain.hi[k] } else { domain.lo[k] }).sum();
    let open = up_axis(gravity).is_some_and(|k| {
        let upper = up[k] > 0.0;
        !boundaries::walled_at(boundaries, k, if upper { domain.hi[k] } else { domain.lo[k] }, upper, dx)
    });
    top < ceiling - dx || open
}

/// The axis gravity acts along, if it acts along one.
fn up_axis<const D: usize>(gravity: Option<Vector<D>>) -> Option<usize> {
    let g = gravity?;
    let k = g.iamax();
    (0..D).all(|j| j == k || g[j] == 0.0).then_some(k)
}

/// Builds the simulation a case describes, in `D` dimensions.
pub fn build<const D: usize>(case: &Case, default_name: &str) -> Result<Simulation<D>> {
    case.validate()?;
    let dx = case.particles.spacing;
    let h = case.particles.smoothing_ratio * dx;
    let kernel = Smoothing::<D>::with_shape(case.particles.kernel, h);
    let radius = kernel.radius();
    let rho0 = case.fluid.density;
    let c0 = case.fluid.sound_speed.unwrap_or_else(|| 10.0 * case.fluid.max_speed.unwrap_or(0.0));
    let nu = case.fluid.viscosity;
    let eos = Tait::new(rho0, c0, case.fluid.gamma);
    let mass = rho0 * dx.powi(D as i32);
    let gravity = vector::<D>(&case.forces.gravity);
    let periodic: [bool; D] = std::array::from_fn(|k| case.periodic()[k]);
    let domain = Domain {
        lo: Vector::<D>::from_iterator(case.domain.min.iter().copied()),
        hi: Vector::<D>::from_iterator(case.domain.max.iter().copied()),
        periodic,
    };
    let mut passes = vec!["equation_of_state".to_string()];

    let walls = &case.walls;
    let mut warnings = physical_range(case);
    let dir = case.dir.as_deref();
    let mut models = models::Models::default();
    let mut boundaries = Vec::new();
    for (name, table) in &case.boundaries {
        let depth = layers(treatment(case, name)?, radius, dx).map_or(radius, |l| l as f64 * dx);
        let fit = if table.solid { Fit::Meets } else { Fit::Inside };
        let shape = models.load(&table.shape, &format!("boundaries.{name}"), dir, &domain, fit, &mut warnings)?;
        let b = Boundary::new(name, table, shape, depth, periodic);
        check_treatment(case, &b)?;
        boundaries.push(b);
    }
    let reach = (radius / dx - 1e-9).ceil() as usize;
    let open: Vec<Open<D>> = (case.boundaries.open.iter())
        .map(|(name, t)| Open::new(name, t, &domain, dx, reach, c0))
        .collect();
    open::reach_through(&open, &mut boundaries)?;
    let mut blocks: Vec<(String, Shape<D>, BlockFields<D>)> = Vec::new();
    for (name, b) in &case.blocks {
        let shape = models.load(&b.shape, &format!("blocks.{name}"), dir, &domain, Fit::Inside, &mut warnings)?;
        let fields = BlockFields::new(b, &shape, rho0, gravity);
        blocks.push((name.clone(), shape, fields));
    }
    check_memory(case, &domain, &blocks, &boundaries, radius)?;
    if let Some((name, _, _)) = blocks.iter().find(|b| b.2.hydrostatic() && gravity.is_none()) {
        return Err(Error::invalid(
            &format!("blocks.{name}.pressure"),
            "\"hydrostatic\"",
            "needs gravity: set forces.gravity",
        ));
    }
    // the wall planes: a container's faces first, in order, then each wall particle's own
    let mut planes: Vec<Plane<D>> = Vec::new();
    let mut plane_boundary: Vec<usize> = Vec::new();
    for (i, b) in boundaries.iter().enumerate() {
        let faces = b.planes();
        plane_boundary.extend(std::iter::repeat_n(i, faces.len()));
        planes.extend(faces);
    }
    let list = match walls {
        Walls::FixedParticles { .. } => wall_particles(&boundaries, dx, &domain, &mut planes, &mut plane_boundary)?,
        _ => Vec::new(),
    };
    let cells: Vec<_> = (0..boundaries.len())
        .map(|i| {
            let mine = list.iter().filter(|w| plane_boundary[w.plane as usize] == i).map(|w| &w.x);
            (boundaries[i].solid() && !list.is_empty()).then(|| fill::WallCells::new(mine, domain.lo, dx))
        })
        .collect();
    let fluid = fill_blocks(case, &boundaries, &cells, &blocks, &domain.lo)?;
    let free = free_surface(gravity, &domain, &boundaries, &fluid, dx);

    open::check_buffers(
        &open,
        list.iter()
            .map(|w| (w.x, boundaries[plane_boundary[w.plane as usize]].name.clone())),
    )?;
    let mut particles = Particles::<D>::default();
    for (x, v, p) in &fluid.particles {
        particles.push(Kind::Fluid, *x, *v, eos.density(*p), mass, NO_PLANE);
    }
    for o in &open {
        for x in o.buffer_points() {
            let v = if o.kind == OpenKind::Inlet {
                o.velocity(&x, 0.0)
            } else {
                Vector::zeros()
            };
            particles.push(Kind::Fluid, x, v, rho0, mass, NO_PLANE);
        }
    }
    let n_fluid = particles.len();
    let up = up_axis(gravity);
    let mut n_moving = 0;
    if !list.is_empty() {
        for w in &list {
            let p = wall_pressure(&w.x, &blocks, &boundaries, up, dx);
            particles.push(Kind::Wall, w.x, w.v, eos.density(p), mass, w.plane);
        }
        // the arrays hold the walls that move first (creation order stays in the ids)
        let moves = |j: &usize| list[*j].moves;
        let order: Vec<usize> = (0..list.len()).filter(moves).chain((0..list.len()).filter(|j| !moves(j))).collect();
        n_moving = list.iter().filter(|w| w.moves).count();
        particles.permute(n_fluid, &order.iter().map(|j| n_fluid + j).collect::<Vec<_>>());
    }
    particles.shrink_to_fit();
    let WallPasses {
        mirrors,
        lennard_jones,
        no_slip,
        wall_suction,
        diffusion_floor,
        extrapolated,
        backstop,
        quadratic_fit,
        margin,
    } = wall_passes(case, &boundaries, &planes, kernel, c0, domain, free, &mut passes)?;

    let laminar = match case.fluid.viscous_term {
        _ if nu == 0.0 => LaminarTerm::None,
        ViscousTerm::Monaghan => LaminarTerm::Monaghan(Laminar::lattice::<D>(&kernel, nu, h, dx)),
        ViscousTerm::MonaghanContinuum => LaminarTerm::Monaghan(Laminar::continuum(D, nu)),
        ViscousTerm::Morris => LaminarTerm::Morris(MorrisViscosity::new(nu)),
    };
    let st = &case.stabilisation;
    let defaults = if free { FREE_SURFACE } else { CLOSED };
    let alpha = st.artificial_viscosity.unwrap_or(defaults.artificial_viscosity);
    // a case that chooses artificial viscosity has chosen its dissipation
    let zeta_default = if st.artificial_viscosity.is_some() {
        0.0
    } else {
        defaults.riemann_dissipation
    };
    let zeta = st.riemann_dissipation.unwrap_or(zeta_default);
    let delta = st.density_diffusion.unwrap_or(defaults.density_diffusion);
    let artificial = (alpha > 0.0 || zeta > 0.0).then(|| Dissipation::new(alpha, zeta, c0, h));
    let wall_floor = if diffusion_floor { rho0 } else { 0.0 };
    let diffusion = (delta > 0.0).then(|| MolteniColagrossi::new(delta, h, c0, rho0, gravity.unwrap_or_else(Vector::zeros), wall_floor));
    let rates = pair_rates(kernel, laminar, artificial, diffusion, no_slip);
    // the reference speed U₀ of the shift: the case's, else c₀/10
    let shifting = (st.shifting > 0.0).then(|| Shifting::new(st.shifting, kernel, dx, case.fluid.max_speed.unwrap_or(0.1 * c0)));
    if shifting.is_some() {
        passes.push("particle_shifting".into());
    }
    for (i, name) in rates.names().into_iter().enumerate() {
        passes.insert(1 + i, name.to_string());
    }

    let body = vector::<D>(&case.forces.body);
    if body.is_some() {
        passes.push("body_force".into());
    }
    if gravity.is_some() {
        passes.push("gravity".into());
    }
    let total_force = match (body, gravity) {
        (None, None) => None,
        (b, g) => Some(b.unwrap_or_else(Vector::zeros) + g.unwrap_or_else(Vector::zeros)),
    };
    if boundaries.iter().any(|b| b.motion.is_some()) {
        passes.push("wall_motion".into());
    }

    let wall_limit = lennard_jones.as_ref().map_or(f64::INFINITY, |lj| lj.time_step_limit());
    let time_step = time_step(case, Limits::new(h, c0, nu, total_force.map_or(0.0, |f| f.norm()), wall_limit))?;

    let taylor_green = match &case.reference {
        Some(r) if r.solution == Solution::TaylorGreen => Some(taylor_green_reference::<D>(case, r)?),
        _ => None,
    };
    let mut probes = crate::probes::build(case, kernel, &boundaries, gravity)?;
    let (mut reference, mut column) = (None, None);
    match &case.reference {
        None => {}
        Some(r) => match r.solution {
            Solution::TaylorGreen => {}
            Solution::MartinMoyce => column = Some(column_reference(case, r, &boundaries, gravity, &mut probes)?),
            Solution::Hydrostatic | Solution::Tabulated => {
                probes.reference = ProbeReference::of(r, &probes.list, |x| wall_pressure(x, &blocks, &boundaries, up, dx))?;
            }
            Solution::Couette | Solution::Poiseuille => reference = Some(channel_reference(case, r, &boundaries, body, gravity)?),
        },
    }
    if !probes.list.is_empty() {
        passes.push("probes".into());
    }

    // a channel reference without averaging profiles the fluid on a grid of spacing dx
    let (key, cell) = match &case.averaging {
        None => ("reference", dx),
        Some(a) => ("averaging.cell_size", a.cell_size.unwrap_or(dx)),
    };
    let cells = BackgroundGrid::<D>::cell_count(domain.lo, domain.hi, cell);
    if (case.averaging.is_some() || reference.is_some()) && cells > MAX_AVERAGING_CELLS {
        return Err(Error::invalid(
            key,
            cell,
            format!(
                "would make a background grid of {cells:.2e} cells; set averaging.cell_size to at least {:.3e} m",
                cell * (cells / MAX_AVERAGING_CELLS).powf(1.0 / D as f64)
            ),
        ));
    }
    let averaging = match &case.averaging {
        None => None,
        Some(a) => {
            passes.push("background_grid".into());
            Some(BackgroundGrid::new(domain.lo, domain.hi, cell, a.t_start))
        }
    };

    // energy can only fall without a driving force or a wall that moves or slides; a periodic
    // scene under no gravity has no potential energy to count
    let undriven = body.is_none() && boundaries.iter().all(Boundary::at_rest) && open.is_empty();
    let m = &case.monitors;
    let monitors = Monitors {
        density_deviation: m.density_deviation.unwrap_or(defaults.density_deviation),
        mach: m.mach,
        energy_growth: m.energy_growth,
        action: m.action,
        domain: m.domain,
        energy: undriven
            .then(|| EnergyBudget::new(&particles, n_fluid, gravity.unwrap_or_else(Vector::zeros)))
            .flatten(),
        rho0,
        c0,
    };
    // the grids reach through the buffers
    let margin = open.iter().map(|o| o.depth).fold(margin, f64::max);
    let grid = Grid::new(domain, radius, margin + dx);
    // Verlet lists where a particle's neighbours are the same particles from one evaluation to
    // the next: mirror images are made anew at each
    let neighbours = mirrors.is_none().then(|| {
        let skin = NeighbourList::skin_for(&domain, radius, SKIN * radius);
        Box::new(NeighbourList::new(domain, radius, skin, margin + dx, n_fluid))
    });
    Ok(Simulation::new(Parts {
        name: case.name.clone().unwrap_or_else(|| default_name.to_string()),
        particles,
        n_fluid,
        n_moving: n_fluid + n_moving,
        domain,
        margin: margin + dx,
        grid,
        neighbours,
        eos,
        wall_suction,
        extrapolated,
        quadratic_fit,
        h,
        kernel: case.particles.kernel,
        spacing: dx,
        nu,
        rates,
        mirrors,
        lennard_jones,
        backstop,
        body: total_force,
        tableau: Tableau::of(case.time.integrator),
        integrator: case.time.integrator,
        walls: walls.model(),
        time_step,
        t_end: case.time.t_end,
        averaging,
        reference,
        column,
        probes,
        taylor_green,
        shifting,
        boundaries,
        open,
        plane_boundary,
        removed: fluid.removed,
        passes,
        monitors,
        free_surface: free,
        warnings,
    }))
}

/// Warnings for values far outside the range of a liquid, each with the number that tripped it
/// (a units slip: a dynamic viscosity for a kinematic one, grams for kilograms).
fn physical_range(case: &Case) -> Vec<String> {
    let f = &case.fluid;
    let mut warnings = Vec::new();
    if f.viscosity > 1.0 {
        warnings.push(format!(
            "fluid.viscosity = {} m²/s is above 1 m²/s, more viscous than any common liquid (water 1e-6, glycerol \
             1.2e-3): it is the kinematic viscosity ν = μ/ρ in m²/s",
            f.viscosity
        ));
    }
    if f.density < 1.0 {
        warnings.push(format!(
            "fluid.density = {} kg/m³ is below 1 kg/m³, lighter than air (1.2): a liquid's is about 1e3 (water 1000)",
            f.density
        ));
    }
    warnings
}

/// The case's time step: adaptive, or a fixed `time.dt` within the stability `limits` (unless
/// `time.allow_unstable_dt`).
fn time_step(case: &Case, limits: Limits) -> Result<TimeStep> {
    let Some(dt) = case.time.dt else {
        return Ok(TimeStep::Adaptive { cfl: case.time.cfl });
    };
    let (limit, name) = limits.min();
    if dt > limit && !case.time.allow_unstable_dt {
        return Err(Error::invalid(
            "time.dt",
            dt,
            format!(
                "exceeds the {name} stability limit {limit:.3e} s (acoustic 0.25h/c₀ = {:.3e}, viscous 0.125h²/ν = {:.3e}, force 0.25√(h/|f|) = {:.3e}, wall {:.3e}); lower it, leave it out for an adaptive step, or set time.allow_unstable_dt = true",
                limits.acoustic, limits.viscous, limits.force, limits.wall
            ),
        ));
    }
    Ok(TimeStep::Fixed(dt))
}

/// Refuses a scene too large for memory before it is built: its fluid blocks' lattice, a
/// boundary's wall particles, the neighbour grid's cells over the domain.
fn check_memory<const D: usize>(
    case: &Case,
    domain: &Domain<D>,
    blocks: &[(String, Shape<D>, BlockFields<D>)],
    boundaries: &[Boundary<D>],
    radius: f64,
) -> Result<()> {
    let dx = case.particles.spacing;
    let estimate: f64 = blocks
        .iter()
        .map(|(_, shape, _)| {
            let (lo, hi) = shape.bounds();
            (0..D).map(|k| hi[k] - lo[k]).product::<f64>() / dx.powi(D as i32)
        })
        .sum();
    if estimate > MAX_PARTICLES {
        return Err(Error::invalid(
            "particles.spacing",
            dx,
            format!("would make about {estimate:.2e} fluid particles, more than the {MAX_PARTICLES:.0e} this machine's memory holds"),
        ));
    }
    for b in boundaries {
        let walls = b.wall_estimate(dx);
        if walls > MAX_PARTICLES {
            return Err(Error::invalid(
                &format!("boundaries.{}", b.name),
                "",
                format!(
                    "would make about {walls:.2e} wall particles at particles.spacing = {dx}, more than the {MAX_PARTICLES:.0e} this machine's memory holds"
                ),
            ));
        }
    }
    // the neighbour grid's cells, over the domain widened by at most the deepest wall
    let widen = boundaries.iter().map(|b| b.depth).fold(radius, f64::max) + dx;
    let cells: f64 = (0..D)
        .map(|k| {
            ((domain.hi[k] - domain.lo[k] + if domain.periodic[k] { 0.0 } else { 2.0 * widen }) / radius)
                .floor()
                .max(1.0)
        })
        .product();
    if cells > MAX_CELLS {
        return Err(Error::invalid(
            "domain.max",
            format!("{:?}", case.domain.max),
            format!(
                "spans {cells:.2e} neighbour-search cells of the kernel support {radius:.3e} m, more than the {MAX_CELLS:.0e} this machine's memory holds: fit the domain to the scene"
            ),
        ));
    }
    Ok(())
}

/// The passes of a wall treatment, and how far the wall material reaches outside the domain.
struct WallPasses<const D: usize> {
    mirrors: Option<Mirrors<D>>,
    lennard_jones: Option<LennardJones<D>>,
    no_slip: NoSlipKind<D>,
    wall_suction: bool,
    /// Whether the density diffusion floors wall densities at ρ₀.
    diffusion_floor: bool,
    extrapolated: Option<ExtrapolatedPressure<D, Smoothing<D>>>,
    backstop: Option<Backstop<D, WallSurface<D>, boundaries::Motion<D>>>,
    quadratic_fit: Option<QuadraticFit<D, Smoothing<D>>>,
    margin: f64,
}

/// The passes the case's wall treatment needs over `boundaries` (`planes`: the plane each
/// wall particle stands for), their names added to `passes`; `free` says whether the scene has
/// a free surface, whose defaults are the walls' own velocity in the viscous term, the
/// backstop on every wall whose particles stay and the floor on wall densities in the density
/// diffusion.
#[allow(clippy::too_many_arguments)]
fn wall_passes<const D: usize>(
    case: &Case,
    boundaries: &[Boundary<D>],
    planes: &[Plane<D>],
    kernel: Smoothing<D>,
    c0: f64,
    domain: Domain<D>,
    free: bool,
    passes: &mut Vec<String>,
) -> Result<WallPasses<D>> {
    let (dx, radius, gravity) = (case.particles.spacing, kernel.radius(), vector::<D>(&case.forces.gravity));
    let mut w = WallPasses {
        mirrors: None,
        lennard_jones: None,
        no_slip: NoSlipKind::WallVelocity,
        wall_suction: false,
        diffusion_floor: false,
        extrapolated: None,
        backstop: None,
        quadratic_fit: None,
        margin: radius,
    };
    let face_planes: Vec<Plane<D>> = boundaries.iter().flat_map(|b| b.planes()).collect();
    match &case.walls {
        Walls::FixedParticles {
            no_slip: model,
            beta_max,
            suction,
            pressure,
            backstop: with_backstop,
            diffusion_floor,
            ..
        } if !boundaries.is_empty() => {
            // open boundaries: the wall ends stand in the stream, and the backstop keeps the
            // fluid that the buffers' set particles push from crossing the walls
            let open = !case.boundaries.open.is_empty();
            if with_backstop.unwrap_or(free || open) {
                w.backstop = Some(Backstop {
                    planes: boundaries
                        .iter()
                        .flat_map(|b| b.planes().into_iter().map(|p| (p, b.motion)))
                        .collect(),
                    solids: boundaries.iter().filter_map(|b| Some((WallSurface::of(b)?, b.motion))).collect(),
                    range: 0.25 * dx,
                    strength: 0.01 * c0 * c0,
                });
                passes.push("wall_backstop".into());
            }
            // a closed scene's pressure oscillates about zero; a free surface's walls only push
            w.wall_suction = suction.unwrap_or(gravity.is_none());
            let pressure = pressure.unwrap_or(if open {
                WallPressure::Extrapolated
            } else {
                WallPressure::Continuity
            });
            let clamped = pressure == WallPressure::Continuity && !w.wall_suction;
            if *diffusion_floor {
                if !clamped {
                    return Err(Error::invalid(
                        "walls.diffusion_floor",
                        "true",
                        "serves walls whose pressure is clamped at zero: pressure = \"continuity\" without suction (a closed scene has suction unless walls.suction = false)",
                    ));
                }
                w.diffusion_floor = true;
                passes.push("wall_diffusion_floor".into());
            }
            if pressure == WallPressure::Extrapolated {
                w.extrapolated = Some(ExtrapolatedPressure {
                    kernel,
                    gravity: gravity.unwrap_or_else(Vector::zeros),
                });
                passes.push("extrapolated_wall_pressure".into());
            }
            w.margin = boundaries.iter().map(|b| b.depth).fold(w.margin, f64::max);
            passes.push("fixed_wall_particles".into());
            let morris = Morris {
                planes: planes.to_vec(),
                beta_max: *beta_max,
                min_distance: 0.5 * dx,
            };
            let default = || {
                if free {
                    NoSlipModel::Wall
                } else {
                    default_no_slip(case, boundaries)
                }
            };
            match model.unwrap_or_else(default) {
                NoSlipModel::Quadratic => {
                    if let Some(b) = boundaries.iter().find(|b| !b.flat()) {
                        return Err(Error::invalid(
                            "walls.no_slip",
                            "\"quadratic\"",
                            format!(
                                "the quadratic fit serves the flat faces of box containers; boundary {} is a {}: use \"morris\"",
                                b.name,
                                b.shape.kind().name()
                            ),
                        ));
                    }
                    w.no_slip = NoSlipKind::Quadratic(QuadraticNoSlip { morris });
                    w.quadratic_fit = Some(QuadraticFit {
                        kernel,
                        eta2: crate::physics::eta2(kernel.h()),
                        nu: case.fluid.viscosity,
                        planes: face_planes.clone(),
                    });
                    passes.push("quadratic_no_slip".into());
                }
                NoSlipModel::Morris => {
                    w.no_slip = NoSlipKind::Morris(morris);
                    passes.push("morris_no_slip".into());
                }
                NoSlipModel::Wall if boundaries.iter().any(|b| b.motion.is_none() && !b.at_rest()) => {
                    w.no_slip = NoSlipKind::Sliding(SlidingWalls { planes: planes.to_vec() });
                    passes.push("sliding_walls".into());
                }
                NoSlipModel::Wall => {}
            }
        }
        Walls::Mirror { free_slip } if !boundaries.is_empty() => {
            w.mirrors = Some(Mirrors {
                planes: face_planes.clone(),
                radius,
            });
            passes.push("mirror_particles".into());
            if !free_slip {
                w.no_slip = NoSlipKind::Mirror(MirrorNoSlip {
                    planes: face_planes.clone(),
                });
            }
        }
        Walls::LennardJones { strength, r0, p1, p2 } if !boundaries.is_empty() => {
            // points half a spacing apart, so that no gap between two is wider than r₀ = Δx/2
            let points = boundaries.iter().flat_map(|b| b.surface_points(0.5 * dx)).collect();
            let r0 = r0.unwrap_or(0.5 * dx);
            w.lennard_jones = Some(LennardJones::new(points, domain, strength.unwrap_or(0.01 * c0 * c0), r0, *p1, *p2));
            passes.push("lennard_jones".into());
        }
        _ => {}
    }
    Ok(w)
}

/// A wall particle to be made: where, its velocity, the index of the plane it stands for.
struct WallParticle<const D: usize> {
    x: Vector<D>,
    v: Vector<D>,
    plane: u32,
    moves: bool,
}

/// The wall particles of `boundaries`: a solid's add the tangent planes they stand for to
/// `planes` (and their boundary to `plane_boundary`), a container's stand for its faces, which
/// `planes` begins with.
fn wall_particles<const D: usize>(
    boundaries: &[Boundary<D>],
    dx: f64,
    domain: &Domain<D>,
    planes: &mut Vec<Plane<D>>,
    plane_boundary: &mut Vec<usize>,
) -> Result<Vec<WallParticle<D>>> {
    let offsets: Vec<usize> = boundaries
        .iter()
        .scan(0, |at, b| Some(std::mem::replace(at, *at + b.faces.len())))
        .collect();
    let mut out = Vec::new();
    for (i, (b, list)) in boundaries.iter().zip(wall_candidates(boundaries, dx, domain)).enumerate() {
        if list.is_empty() {
            let why = if b.wall_particles(dx, &domain.lo).is_empty() {
                format!(
                    "is too thin for particles.spacing = {dx}: no point of the particle lattice lies inside its walls; \
                     make it at least one spacing ({dx} m) thick, or the spacing finer than its thickness"
                )
            } else {
                "has no wall particles of its own: every one falls where another boundary's already are".into()
            };
            return Err(Error::invalid(&format!("boundaries.{}", b.name), "", why));
        }
        for (x, stands) in list {
            let k = match stands {
                WallPlane::Face(f) => offsets[i] + f,
                WallPlane::Tangent(plane) => {
                    planes.push(plane);
                    plane_boundary.push(i);
                    planes.len() - 1
                }
            };
            // a sliding wall's particles stay: their own velocity is zero, their plane's the wall's
            let v = b.motion.map_or_else(Vector::zeros, |m| m.velocity(0.0));
            out.push(WallParticle {
                x,
                v,
                plane: k as u32,
                moves: b.motion.is_some(),
            });
        }
    }
    Ok(out)
}

/// Each boundary's wall particles, in boundary order; where two boundaries' particles would
/// share a lattice cell, one that moves or slides keeps it (a lid over a tank's walls), else
/// the first in name order. A solid keeps only those within its wall depth of the domain
/// (along the non-periodic axes): the rest no fluid can reach.
fn wall_candidates<const D: usize>(boundaries: &[Boundary<D>], dx: f64, domain: &Domain<D>) -> Vec<Vec<(Vector<D>, WallPlane<D>)>> {
    let cell = |x: &Vector<D>| -> [i64; D] { std::array::from_fn(|k| ((x[k] - domain.lo[k]) / dx).floor() as i64) };
    let order = (0..boundaries.len())
        .filter(|&i| !boundaries[i].at_rest())
        .chain((0..boundaries.len()).filter(|&i| boundaries[i].at_rest()));
    let mut taken = std::collections::HashMap::new();
    let mut out = vec![Vec::new(); boundaries.len()];
    for i in order {
        let b = &boundaries[i];
        let reach = |x: &Vector<D>| {
            !b.solid() || (0..D).all(|k| domain.periodic[k] || (x[k] > domain.lo[k] - b.depth && x[k] < domain.hi[k] + b.depth))
        };
        out[i] = b
            .wall_particles(dx, &domain.lo)
            .into_iter()
            .filter(|(x, _)| reach(x) && *taken.entry(cell(x)).or_insert(i) == i)
            .collect();
    }
    out
}
