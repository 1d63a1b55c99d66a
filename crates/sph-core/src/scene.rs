//! Turns a checked [`Case`] into a [`Simulation`]: the particles, and only the passes the
//! scene's physics needs, decided once before the first step.

use crate::analytic::ChannelFlow;
use crate::averaging::BackgroundGrid;
use crate::config::{Case, Geometry, NoSlipModel, Solution, ViscousTerm, WallPressure, Walls};
use crate::dam_break::Probe;
use crate::error::{Error, Result};
use crate::geometry::Layout;
use crate::grid::Grid;
use crate::integrate::{Limits, Tableau};
use crate::kernel::{Kernel, Quartic};
use crate::monitors::{EnergyBudget, Monitors};
use crate::neighbours::NeighbourList;
use crate::particles::{Kind, NO_PLANE, Particles, Vector};
use crate::physics::diffusion::{DensityDiffusion, MolteniColagrossi, NoDiffusion};
use crate::physics::eos::Tait;
use crate::physics::eta2;
use crate::physics::quadratic_wall::{QuadraticFit, QuadraticNoSlip};
use crate::physics::rates::{PairRates, Rates};
use crate::physics::viscosity::{Artificial, Inviscid, Laminar, MorrisViscosity, Viscosity};
use crate::physics::walls::{Backstop, ExtrapolatedPressure, LennardJones, MirrorNoSlip, Mirrors, Morris, WallVelocity};
use crate::simulation::{Parts, Simulation, TimeStep};

fn vector<const D: usize>(v: &Option<Vec<f64>>) -> Option<Vector<D>> {
    v.as_ref()
        .map(|v| Vector::<D>::from_iterator(v.iter().copied()))
        .filter(|v| v.norm() > 0.0)
}

/// The velocity the viscous term sees at a wall.
enum NoSlipKind<const D: usize> {
    WallVelocity,
    Morris(Morris<D>),
    Quadratic(QuadraticNoSlip<D>),
    Mirror(MirrorNoSlip<D>),
}

fn with_no_slip<const D: usize, V: Viscosity<D> + 'static, F: DensityDiffusion<D> + 'static>(
    kernel: Quartic<D>,
    viscosity: V,
    diffusion: F,
    no_slip: NoSlipKind<D>,
) -> Box<dyn Rates<D>> {
    let eta2 = eta2(kernel.h());
    match no_slip {
        NoSlipKind::WallVelocity => Box::new(PairRates {
            kernel,
            viscosity,
            diffusion,
            no_slip: WallVelocity,
            eta2,
        }),
        NoSlipKind::Morris(no_slip) => Box::new(PairRates {
            kernel,
            viscosity,
            diffusion,
            no_slip,
            eta2,
        }),
        NoSlipKind::Quadratic(no_slip) => Box::new(PairRates {
            kernel,
            viscosity,
            diffusion,
            no_slip,
            eta2,
        }),
        NoSlipKind::Mirror(no_slip) => Box::new(PairRates {
            kernel,
            viscosity,
            diffusion,
            no_slip,
            eta2,
        }),
    }
}

fn with_artificial<const D: usize, V: Viscosity<D> + 'static>(
    kernel: Quartic<D>,
    laminar: V,
    artificial: Option<Artificial>,
    diffusion: Option<MolteniColagrossi<D>>,
    no_slip: NoSlipKind<D>,
) -> Box<dyn Rates<D>> {
    match artificial {
        Some(a) => with_diffusion(kernel, (laminar, a), diffusion, no_slip),
        None => with_diffusion(kernel, laminar, diffusion, no_slip),
    }
}

fn with_diffusion<const D: usize, V: Viscosity<D> + 'static>(
    kernel: Quartic<D>,
    viscosity: V,
    diffusion: Option<MolteniColagrossi<D>>,
    no_slip: NoSlipKind<D>,
) -> Box<dyn Rates<D>> {
    match diffusion {
        Some(d) => with_no_slip(kernel, viscosity, d, no_slip),
        None => with_no_slip(kernel, viscosity, NoDiffusion, no_slip),
    }
}

/// The laminar viscous term a case asks for.
enum LaminarTerm {
    None,
    Monaghan(Laminar),
    Morris(MorrisViscosity),
}

/// The pair loop specialised for the terms present.
fn pair_rates<const D: usize>(
    kernel: Quartic<D>,
    laminar: LaminarTerm,
    artificial: Option<Artificial>,
    diffusion: Option<MolteniColagrossi<D>>,
    no_slip: NoSlipKind<D>,
) -> Box<dyn Rates<D>> {
    match (laminar, artificial) {
        (LaminarTerm::Monaghan(l), a) => with_artificial(kernel, l, a, diffusion, no_slip),
        (LaminarTerm::Morris(l), a) => with_artificial(kernel, l, a, diffusion, no_slip),
        (LaminarTerm::None, Some(a)) => with_diffusion(kernel, a, diffusion, no_slip),
        (LaminarTerm::None, None) => with_diffusion(kernel, Inviscid, diffusion, no_slip),
    }
}

/// The Verlet lists' skin as a fraction of the kernel support: lists about 20 % longer than
/// the neighbours they hold (2D), rebuilt once a particle has moved 5 % of the support.
pub const SKIN: f64 = 0.1;

/// Builds the simulation a case describes, in `D` dimensions.
pub fn build<const D: usize>(case: &Case, default_name: &str) -> Result<Simulation<D>> {
    case.validate()?;
    let dx = case.particles.spacing;
    let h = case.particles.smoothing_ratio * dx;
    let kernel = Quartic::<D>::new(h);
    let radius = kernel.radius();
    let rho0 = case.fluid.density;
    let c0 = case.fluid.sound_speed.unwrap_or_else(|| 10.0 * case.fluid.max_speed.unwrap_or(0.0));
    let nu = case.fluid.viscosity;
    let eos = Tait::new(rho0, c0, case.fluid.gamma);
    let mass = rho0 * dx.powi(D as i32);
    let layout = Layout::<D>::new(case, dx, radius)?;
    let mut passes = vec!["equation_of_state".to_string()];
    let gravity = vector::<D>(&case.forces.gravity);

    // a hydrostatic start: p = ρ₀ |g| (H − y) in the column and in the walls beside and below it
    let hydrostatic = match case.geometry {
        Geometry::DamBreak {
            column_width,
            column_height,
            hydrostatic: true,
            ..
        } => {
            let g = gravity.map_or(0.0, |g| g.norm());
            Some((column_width, column_height.unwrap_or(2.0 * column_width), g))
        }
        _ => None,
    };
    let start_density = |x: &Vector<D>| match hydrostatic {
        Some((a, height, g)) if x[0] <= a => eos.density(rho0 * g * (height - x[1]).max(0.0)),
        _ => rho0,
    };

    let mut particles = Particles::<D>::default();
    for x in &layout.fluid {
        particles.push(Kind::Fluid, *x, Vector::zeros(), start_density(x), mass, NO_PLANE);
    }
    let n_fluid = particles.len();
    let (mut mirrors, mut lennard_jones, mut no_slip) = (None, None, NoSlipKind::WallVelocity);
    let mut wall_suction = false;
    let (mut extrapolated, mut backstop, mut quadratic_fit) = (None, None, None);
    let mut margin = radius;
    let walls = match &case.walls {
        Walls::FixedParticles {
            layers,
            no_slip: model,
            beta_max,
            suction,
            pressure,
            backstop: with_backstop,
        } => {
            if *with_backstop {
                backstop = Some(Backstop {
                    planes: layout.planes.clone(),
                    range: 0.25 * dx,
                    strength: 0.01 * c0 * c0,
                });
                passes.push("wall_backstop".into());
            }
            let channel = matches!(case.geometry, Geometry::Channel { .. });
            wall_suction = suction.unwrap_or(channel);
            if *pressure == WallPressure::Extrapolated {
                extrapolated = Some(ExtrapolatedPressure {
                    kernel,
                    gravity: gravity.unwrap_or_else(Vector::zeros),
                });
                passes.push("extrapolated_wall_pressure".into());
            }
            let layers = layers.unwrap_or((radius / dx - 1e-9).ceil() as usize);
            margin = margin.max(layers as f64 * dx);
            for (x, k) in layout.wall_particles(layers, dx) {
                particles.push(Kind::Wall, x, layout.planes[k].velocity, start_density(&x), mass, k as u32);
            }
            passes.push("fixed_wall_particles".into());
            let morris = Morris {
                planes: layout.planes.clone(),
                beta_max: *beta_max,
                min_distance: 0.5 * dx,
            };
            match model {
                NoSlipModel::Quadratic => {
                    no_slip = NoSlipKind::Quadratic(QuadraticNoSlip { morris });
                    quadratic_fit = Some(QuadraticFit {
                        kernel,
                        eta2: eta2(kernel.h()),
                        planes: layout.planes.clone(),
                    });
                    passes.push("quadratic_no_slip".into());
                }
                NoSlipModel::Morris => {
                    no_slip = NoSlipKind::Morris(morris);
                    passes.push("morris_no_slip".into());
                }
                NoSlipModel::Wall => {}
            }
            "fixed_particles"
        }
        Walls::Mirror { free_slip } => {
            mirrors = Some(Mirrors {
                planes: layout.planes.clone(),
                radius,
            });
            passes.push("mirror_particles".into());
            if !free_slip {
                no_slip = NoSlipKind::Mirror(MirrorNoSlip {
                    planes: layout.planes.clone(),
                });
            }
            "mirror"
        }
        Walls::LennardJones { strength, r0, p1, p2 } => {
            // points half a spacing apart, so that no gap between two is wider than r₀ = Δx/2
            let points = layout.plane_points(0.5 * dx);
            let r0 = r0.unwrap_or(0.5 * dx);
            lennard_jones = Some(LennardJones::new(
                points,
                layout.domain,
                strength.unwrap_or(0.01 * c0 * c0),
                r0,
                *p1,
                *p2,
            ));
            passes.push("lennard_jones".into());
            "lennard_jones"
        }
    };

    let laminar = match case.fluid.viscous_term {
        _ if nu == 0.0 => LaminarTerm::None,
        ViscousTerm::Monaghan => LaminarTerm::Monaghan(Laminar::lattice::<D>(&kernel, nu, h, dx)),
        ViscousTerm::MonaghanContinuum => LaminarTerm::Monaghan(Laminar::continuum(D, nu)),
        ViscousTerm::Morris => LaminarTerm::Morris(MorrisViscosity::new(nu)),
    };
    let st = &case.stabilisation;
    let artificial = (st.artificial_viscosity > 0.0).then(|| Artificial::new(st.artificial_viscosity, c0, h));
    let diffusion = (st.density_diffusion > 0.0)
        .then(|| MolteniColagrossi::new(st.density_diffusion, h, c0, rho0, gravity.unwrap_or_else(Vector::zeros)));
    let rates = pair_rates(kernel, laminar, artificial, diffusion, no_slip);
    let insert_at = 1;
    for (i, name) in rates.names().into_iter().enumerate() {
        passes.insert(insert_at + i, name.to_string());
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

    let time_step = match case.time.dt {
        Some(dt) => {
            let wall = lennard_jones.as_ref().map_or(f64::INFINITY, |lj| lj.time_step_limit());
            let limits = Limits::new(h, c0, nu, total_force.map_or(0.0, |f| f.norm()), wall);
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
            TimeStep::Fixed(dt)
        }
        None => TimeStep::Adaptive { cfl: case.time.cfl },
    };

    let (reference, probe) = match (&case.reference, &case.geometry) {
        (None, _) => (None, None),
        (
            Some(r),
            Geometry::Channel {
                width, top_wall_velocity, ..
            },
        ) => (
            Some((channel_flow(case, r.solution, *width, *top_wall_velocity)?, r.times.clone())),
            None,
        ),
        (
            Some(r),
            Geometry::DamBreak {
                column_width,
                column_height,
                ..
            },
        ) => {
            let g = gravity.map_or(0.0, |g| g.norm());
            let probe = Probe {
                column_width: *column_width,
                column_height: column_height.unwrap_or(2.0 * column_width),
                gravity: g,
                spacing: dx,
                interval: r.sample_interval.unwrap_or((column_width / g).sqrt() / 50.0),
                samples: Vec::new(),
            };
            passes.push("front_and_height_probe".into());
            (None, Some(probe))
        }
    };

    let averaging = match &case.averaging {
        None => None,
        Some(a) => {
            let cell = a.cell_size.unwrap_or(dx);
            let cells = BackgroundGrid::<D>::cell_count(layout.domain.lo, layout.domain.hi, cell);
            if cells > 1e8 {
                return Err(Error::invalid(
                    "averaging.cell_size",
                    cell,
                    format!(
                        "would make {cells:.2e} cells; choose at least {:.3e}",
                        cell * (cells / 1e8).powf(1.0 / D as f64)
                    ),
                ));
            }
            passes.push("background_grid".into());
            Some(BackgroundGrid::new(layout.domain.lo, layout.domain.hi, cell, a.t_start))
        }
    };

    // energy can only fall without a driving force or a moving wall; a periodic channel has no
    // potential energy to count
    let undriven = match case.geometry {
        Geometry::Channel { top_wall_velocity, .. } => top_wall_velocity == 0.0 && gravity.is_none(),
        Geometry::DamBreak { .. } => true,
    } && body.is_none();
    let m = &case.monitors;
    let monitors = Monitors {
        density_deviation: m.density_deviation,
        mach: m.mach,
        energy_growth: m.energy_growth,
        action: m.action,
        energy: undriven
            .then(|| EnergyBudget::new(&particles, n_fluid, gravity.unwrap_or_else(Vector::zeros)))
            .flatten(),
        rho0,
        c0,
    };
    let grid = Grid::new(layout.domain, radius, margin + dx);
    // Verlet lists where a particle's neighbours are the same particles from one evaluation to
    // the next: mirror images are made anew at each, and the extrapolated wall pressure sweeps
    // the grid itself
    let neighbours = (mirrors.is_none() && extrapolated.is_none()).then(|| {
        let skin = NeighbourList::skin_for(&layout.domain, radius, SKIN * radius);
        Box::new(NeighbourList::new(layout.domain, radius, skin, margin + dx, n_fluid))
    });
    Ok(Simulation::new(Parts {
        name: case.name.clone().unwrap_or_else(|| default_name.to_string()),
        particles,
        n_fluid,
        domain: layout.domain,
        grid,
        neighbours,
        eos,
        wall_suction,
        extrapolated,
        quadratic_fit,
        h,
        spacing: dx,
        nu,
        rates,
        mirrors,
        lennard_jones,
        backstop,
        body: total_force,
        tableau: Tableau::of(case.time.integrator),
        integrator: case.time.integrator.name().to_string(),
        walls: walls.to_string(),
        time_step,
        t_end: case.time.t_end,
        averaging,
        reference,
        probe,
        planes: layout.planes,
        passes,
        monitors,
    }))
}

/// The series solution a channel case names.
fn channel_flow(case: &Case, solution: Solution, width: f64, top_wall_velocity: f64) -> Result<ChannelFlow> {
    let nu = case.fluid.viscosity;
    if nu <= 0.0 {
        return Err(Error::invalid("fluid.viscosity", nu, "the channel references need a viscous fluid"));
    }
    let force = case.forces.body.as_ref().map_or(0.0, |b| b[0]);
    let gravity = case.forces.gravity.is_some();
    match solution {
        Solution::Couette if top_wall_velocity == 0.0 => Err(Error::invalid(
            "geometry.top_wall_velocity",
            0,
            "the Couette reference needs a moving upper plate",
        )),
        Solution::Couette if force != 0.0 || gravity => Err(Error::invalid("forces", "(set)", "the Couette reference has no body force")),
        Solution::Couette => Ok(ChannelFlow::Couette {
            width,
            u0: top_wall_velocity,
            nu,
        }),
        Solution::Poiseuille if force == 0.0 || top_wall_velocity != 0.0 || gravity => Err(Error::invalid(
            "forces.body",
            format!("{:?}", case.forces.body),
            "the Poiseuille reference needs a body force along x, resting plates and no gravity",
        )),
        Solution::Poiseuille => Ok(ChannelFlow::Poiseuille { width, force, nu }),
        Solution::MartinMoyce => unreachable!("validated: martin_moyce goes with the dam break"),
    }
}
