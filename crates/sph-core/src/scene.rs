//! Turns a checked [`Case`] into a [`Simulation`]: the particles, and only the passes the
//! scene's physics needs, decided once before the first step.

use crate::analytic::ChannelFlow;
use crate::averaging::BackgroundGrid;
use crate::config::{Case, Geometry, NoSlipModel, Solution, ViscousTerm, Walls};
use crate::domain::Domain;
use crate::error::{Error, Result};
use crate::grid::Grid;
use crate::integrate::{Limits, Tableau};
use crate::kernel::{Kernel, Quartic};
use crate::particles::{Kind, NO_PLANE, Particles, Vector};
use crate::physics::diffusion::{DensityDiffusion, MolteniColagrossi, NoDiffusion};
use crate::physics::eos::Tait;
use crate::physics::rates::{PairRates, Rates};
use crate::physics::viscosity::{Artificial, Inviscid, Laminar, MorrisViscosity, Viscosity};
use crate::physics::walls::{LennardJones, MirrorNoSlip, Mirrors, Morris, Plane, WallVelocity};
use crate::simulation::{Parts, Simulation, TimeStep};

/// The fluid, the wall planes and the periodic box of a geometry.
struct Layout<const D: usize> {
    domain: Domain<D>,
    fluid: Vec<Vector<D>>,
    planes: Vec<Plane<D>>,
    /// Lattice points along each plane, one spacing apart, on the plane itself.
    plane_points: Vec<Vec<Vector<D>>>,
}

/// The lattice of cell centres (i + ½) Δx over `counts` cells per axis, offset by `origin`.
fn lattice<const D: usize>(origin: Vector<D>, counts: [usize; D], dx: f64) -> Vec<Vector<D>> {
    let total: usize = counts.iter().product();
    (0..total)
        .map(|mut idx| {
            let mut x = origin;
            for k in 0..D {
                x[k] += ((idx % counts[k]) as f64 + 0.5) * dx;
                idx /= counts[k];
            }
            x
        })
        .collect()
}

fn channel<const D: usize>(case: &Case, dx: f64, radius: f64) -> Result<Layout<D>> {
    let Geometry::Channel {
        width,
        length,
        depth,
        top_wall_velocity,
    } = case.geometry;
    let ny = (width / dx).round() as usize;
    let whole = |key: &str, v: Option<f64>| -> Result<usize> {
        let n = v.map_or(12, |l| (l / dx).round() as usize);
        if (n as f64) * dx < 2.0 * radius {
            return Err(Error::invalid(
                key,
                v.map_or(12.0 * dx, |l| l),
                format!("a periodic length must hold the kernel support twice (≥ {:.4e} m)", 2.0 * radius),
            ));
        }
        Ok(n)
    };
    let nx = whole("geometry.length", length)?;
    let nz = whole("geometry.depth", depth.or(length))?;
    let mut counts = [nx; D];
    counts[1] = ny;
    if D == 3 {
        counts[2] = nz;
    }
    let mut hi = Vector::<D>::zeros();
    for k in 0..D {
        hi[k] = counts[k] as f64 * dx;
    }
    let mut periodic = [true; D];
    periodic[1] = false;
    let domain = Domain {
        lo: Vector::zeros(),
        hi,
        periodic,
    };
    let fluid = lattice(Vector::zeros(), counts, dx);
    let mut normal = Vector::<D>::zeros();
    normal[1] = 1.0;
    let mut top_velocity = Vector::<D>::zeros();
    top_velocity[0] = top_wall_velocity;
    let planes = vec![
        Plane {
            point: Vector::zeros(),
            normal,
            velocity: Vector::zeros(),
        },
        Plane {
            point: normal * width,
            normal: -normal,
            velocity: top_velocity,
        },
    ];
    let mut along = counts;
    along[1] = 1;
    let plane_points = planes
        .iter()
        .map(|w| {
            let mut pts = lattice(w.point, along, dx);
            pts.iter_mut().for_each(|x| x[1] = w.point[1]);
            pts
        })
        .collect();
    Ok(Layout {
        domain,
        fluid,
        planes,
        plane_points,
    })
}

/// Layers of wall particles behind each plane, on the fluid's lattice.
fn wall_particles<const D: usize>(layout: &Layout<D>, layers: usize, dx: f64) -> Vec<(Vector<D>, usize)> {
    let mut out = Vec::new();
    for (k, (plane, points)) in layout.planes.iter().zip(&layout.plane_points).enumerate() {
        for layer in 0..layers {
            for x in points {
                let mut x = *x;
                // points sit on the plane: shift them to the lattice behind it
                x -= plane.normal * ((layer as f64 + 0.5) * dx);
                out.push((x, k));
            }
        }
    }
    out
}

fn vector<const D: usize>(v: &Option<Vec<f64>>) -> Option<Vector<D>> {
    v.as_ref()
        .map(|v| Vector::<D>::from_iterator(v.iter().copied()))
        .filter(|v| v.norm() > 0.0)
}

/// The velocity the viscous term sees at a wall.
enum NoSlipKind<const D: usize> {
    WallVelocity,
    Morris(Morris<D>),
    Mirror(MirrorNoSlip<D>),
}

fn with_no_slip<const D: usize, V: Viscosity<D> + 'static, F: DensityDiffusion<D> + 'static>(
    kernel: Quartic<D>,
    viscosity: V,
    diffusion: F,
    no_slip: NoSlipKind<D>,
) -> Box<dyn Rates<D>> {
    match no_slip {
        NoSlipKind::WallVelocity => Box::new(PairRates {
            kernel,
            viscosity,
            diffusion,
            no_slip: WallVelocity,
        }),
        NoSlipKind::Morris(no_slip) => Box::new(PairRates {
            kernel,
            viscosity,
            diffusion,
            no_slip,
        }),
        NoSlipKind::Mirror(no_slip) => Box::new(PairRates {
            kernel,
            viscosity,
            diffusion,
            no_slip,
        }),
    }
}

fn with_artificial<const D: usize, V: Viscosity<D> + 'static>(
    kernel: Quartic<D>,
    laminar: V,
    artificial: Option<Artificial>,
    diffusion: Option<MolteniColagrossi>,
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
    diffusion: Option<MolteniColagrossi>,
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
    diffusion: Option<MolteniColagrossi>,
    no_slip: NoSlipKind<D>,
) -> Box<dyn Rates<D>> {
    match (laminar, artificial) {
        (LaminarTerm::Monaghan(l), a) => with_artificial(kernel, l, a, diffusion, no_slip),
        (LaminarTerm::Morris(l), a) => with_artificial(kernel, l, a, diffusion, no_slip),
        (LaminarTerm::None, Some(a)) => with_diffusion(kernel, a, diffusion, no_slip),
        (LaminarTerm::None, None) => with_diffusion(kernel, Inviscid, diffusion, no_slip),
    }
}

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
    let layout = match case.geometry {
        Geometry::Channel { .. } => channel::<D>(case, dx, radius)?,
    };
    let mut passes = vec!["equation_of_state".to_string()];

    let mut particles = Particles::<D>::default();
    for x in &layout.fluid {
        particles.push(Kind::Fluid, *x, Vector::zeros(), rho0, mass, NO_PLANE);
    }
    let n_fluid = particles.len();
    let (mut mirrors, mut lennard_jones, mut no_slip) = (None, None, NoSlipKind::WallVelocity);
    let mut margin = radius;
    let walls = match &case.walls {
        Walls::FixedParticles {
            layers,
            no_slip: model,
            beta_max,
        } => {
            let layers = layers.unwrap_or((radius / dx - 1e-9).ceil() as usize);
            margin = margin.max(layers as f64 * dx);
            for (x, k) in wall_particles(&layout, layers, dx) {
                particles.push(Kind::Wall, x, layout.planes[k].velocity, rho0, mass, k as u32);
            }
            passes.push("fixed_wall_particles".into());
            if *model == NoSlipModel::Morris {
                no_slip = NoSlipKind::Morris(Morris {
                    planes: layout.planes.clone(),
                    beta_max: *beta_max,
                    min_distance: 0.5 * dx,
                });
                passes.push("morris_no_slip".into());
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
            let points = layout.plane_points.concat();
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
        ViscousTerm::MonaghanContinuum => LaminarTerm::Monaghan(Laminar::continuum(D, nu, h)),
        ViscousTerm::Morris => LaminarTerm::Morris(MorrisViscosity::new(nu, h)),
    };
    let st = &case.stabilisation;
    let artificial = (st.artificial_viscosity > 0.0).then(|| Artificial::new(st.artificial_viscosity, c0, h));
    let diffusion = (st.density_diffusion > 0.0).then(|| MolteniColagrossi::new(st.density_diffusion, h, c0));
    let rates = pair_rates(kernel, laminar, artificial, diffusion, no_slip);
    let insert_at = 1;
    for (i, name) in rates.names().into_iter().enumerate() {
        passes.insert(insert_at + i, name.to_string());
    }

    let body = vector::<D>(&case.forces.body);
    let gravity = vector::<D>(&case.forces.gravity);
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

    let reference = match &case.reference {
        None => None,
        Some(r) => {
            let Geometry::Channel {
                width, top_wall_velocity, ..
            } = case.geometry;
            let force = case.forces.body.as_ref().map_or(0.0, |b| b[0]);
            let flow = match r.solution {
                Solution::Couette => {
                    if top_wall_velocity == 0.0 {
                        return Err(Error::invalid(
                            "geometry.top_wall_velocity",
                            0,
                            "the Couette reference needs a moving upper plate",
                        ));
                    }
                    if force != 0.0 || gravity.is_some() {
                        return Err(Error::invalid("forces", "(set)", "the Couette reference has no body force"));
                    }
                    ChannelFlow::Couette {
                        width,
                        u0: top_wall_velocity,
                        nu,
                    }
                }
                Solution::Poiseuille => {
                    if force == 0.0 || top_wall_velocity != 0.0 || gravity.is_some() {
                        return Err(Error::invalid(
                            "forces.body",
                            format!("{:?}", case.forces.body),
                            "the Poiseuille reference needs a body force along x, resting plates and no gravity",
                        ));
                    }
                    ChannelFlow::Poiseuille { width, force, nu }
                }
            };
            if nu <= 0.0 {
                return Err(Error::invalid("fluid.viscosity", nu, "the channel references need a viscous fluid"));
            }
            Some((flow, r.times.clone()))
        }
    };

    let averaging = case.averaging.as_ref().map(|a| {
        passes.push("background_grid".into());
        BackgroundGrid::new(layout.domain.lo, layout.domain.hi, a.cell_size.unwrap_or(dx), a.t_start)
    });

    let grid = Grid::new(layout.domain, radius, margin + dx);
    Ok(Simulation::new(Parts {
        name: case.name.clone().unwrap_or_else(|| default_name.to_string()),
        particles,
        n_fluid,
        domain: layout.domain,
        grid,
        eos,
        h,
        spacing: dx,
        nu,
        rates,
        mirrors,
        lennard_jones,
        body: total_force,
        tableau: Tableau::of(case.time.integrator),
        integrator: case.time.integrator.name().to_string(),
        walls: walls.to_string(),
        time_step,
        t_end: case.time.t_end,
        averaging,
        reference,
        passes,
    }))
}
