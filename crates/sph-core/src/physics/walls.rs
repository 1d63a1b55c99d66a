//! Wall treatments (paper section 2.5): fixed wall particles with a no-slip correction,
//! mirror (ghost) particles, and Lennard-Jones repulsion (eq. 12).

use rayon::prelude::*;

use super::Pair;
use crate::domain::Domain;
use crate::grid::Grid;
use crate::neighbours::Neighbours;
use crate::particles::{Kind, NO_PLANE, Particles, Vector};

/// A flat wall: the points x with (x − point) · normal = 0, `normal` a unit vector into the
/// fluid, moving tangentially with `velocity`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane<const D: usize> {
    pub point: Vector<D>,
    pub normal: Vector<D>,
    pub velocity: Vector<D>,
}

impl<const D: usize> Plane<D> {
    /// A wall at rest.
    pub fn at_rest(point: Vector<D>, normal: Vector<D>) -> Self {
        Self {
            point,
            normal,
            velocity: Vector::zeros(),
        }
    }

    /// Signed distance of `x` from the wall, positive on the fluid side.
    #[inline]
    pub fn distance(&self, x: &Vector<D>) -> f64 {
        (x - self.point).dot(&self.normal)
    }
}

/// The relative velocity the viscous term sees between fluid particle a and neighbour b.
pub trait NoSlip<const D: usize>: Send + Sync {
    fn relative_velocity(&self, a: usize, b: usize, particles: &Particles<D>, pair: &Pair<D>) -> Vector<D>;

    /// The same for two fluid particles, where most treatments see vₐ − v_b.
    #[inline(always)]
    fn between_fluid(&self, _: usize, _: usize, _: &Particles<D>, pair: &Pair<D>) -> Vector<D> {
        pair.v_ab
    }
}

/// The neighbour's own velocity: vₐ − v_b (for wall particles, the wall's velocity).
#[derive(Clone, Copy, Debug, Default)]
pub struct WallVelocity;

impl<const D: usize> NoSlip<D> for WallVelocity {
    #[inline(always)]
    fn relative_velocity(&self, _: usize, _: usize, _: &Particles<D>, pair: &Pair<D>) -> Vector<D> {
        pair.v_ab
    }
}

/// The velocity of the wall a wall particle stands for: vₐ − v_w, with v_w its plane's
/// velocity (a sliding wall's particles stay in place, the fluid sees the wall move).
#[derive(Clone, Debug)]
pub struct SlidingWalls<const D: usize> {
    pub planes: Vec<Plane<D>>,
}

impl<const D: usize> NoSlip<D> for SlidingWalls<D> {
    #[inline(always)]
    fn relative_velocity(&self, a: usize, b: usize, particles: &Particles<D>, pair: &Pair<D>) -> Vector<D> {
        match particles.plane[b] {
            NO_PLANE => pair.v_ab,
            plane => particles.vel[a] - self.planes[plane as usize].velocity,
        }
    }
}

/// Morris, Fox & Zhu (1997): a wall particle b at depth d_b behind its wall takes the velocity
/// that continues fluid particle a's velocity linearly through the wall velocity v_w:
/// vₐ − v_b = β (vₐ − v_w), β = min(β_max, 1 + d_b / dₐ). Exact for a linear profile.
#[derive(Clone, Debug)]
pub struct Morris<const D: usize> {
    pub planes: Vec<Plane<D>>,
    pub beta_max: f64,
    /// dₐ is taken no smaller than this (half a particle spacing), so β stays bounded.
    pub min_distance: f64,
}

impl<const D: usize> NoSlip<D> for Morris<D> {
    #[inline(always)]
    fn relative_velocity(&self, a: usize, b: usize, particles: &Particles<D>, pair: &Pair<D>) -> Vector<D> {
        let plane = particles.plane[b];
        if plane == NO_PLANE {
            return pair.v_ab;
        }
        let wall = &self.planes[plane as usize];
        let d_a = wall.distance(&particles.pos[a]).max(self.min_distance);
        let d_b = (-wall.distance(&particles.pos[b])).max(0.0);
        let beta = (1.0 + d_b / d_a).min(self.beta_max);
        (particles.vel[a] - wall.velocity) * beta
    }
}

/// Mirror particles: each fluid particle within `radius` of a wall gets an image behind it
/// (and one behind each corner of two perpendicular walls it is near), with the same density
/// and pressure. An image moves with its source, so it carries the source's velocity with the
/// normal component reflected, v' = v_w + R(v − v_w), R = I − 2nnᵀ: that is the velocity the
/// continuity equation must see, or the density drifts as the flow shears. For a no-slip wall
/// the viscous term instead sees 2v_w − v (the velocity relative to the wall reversed), see
/// [`MirrorNoSlip`]; for a free-slip wall (as the paper describes) it sees v'.
#[derive(Clone, Debug)]
pub struct Mirrors<const D: usize> {
    pub planes: Vec<Plane<D>>,
    pub radius: f64,
}

/// R(v) = v − 2 (v · n) n.
#[inline]
fn reflect<const D: usize>(n: &Vector<D>, v: &Vector<D>) -> Vector<D> {
    v - n * (2.0 * v.dot(n))
}

/// The viscous velocity of a no-slip mirror image: 2v_w − v_source = v_w − R(v' − v_w).
#[derive(Clone, Debug)]
pub struct MirrorNoSlip<const D: usize> {
    pub planes: Vec<Plane<D>>,
}

impl<const D: usize> NoSlip<D> for MirrorNoSlip<D> {
    #[inline(always)]
    fn relative_velocity(&self, a: usize, b: usize, particles: &Particles<D>, pair: &Pair<D>) -> Vector<D> {
        let plane = particles.plane[b];
        if plane == NO_PLANE {
            return pair.v_ab;
        }
        let w = &self.planes[plane as usize];
        particles.vel[a] - w.velocity + reflect(&w.normal, &(particles.vel[b] - w.velocity))
    }
}

impl<const D: usize> Mirrors<D> {
    fn reflect_velocity(&self, plane: &Plane<D>, v: &Vector<D>) -> Vector<D> {
        plane.velocity + reflect(&plane.normal, &(v - plane.velocity))
    }

    /// Replaces the mirror particles (those from index `n_real` on) by fresh images of the fluid.
    pub fn rebuild(&self, particles: &mut Particles<D>, n_real: usize, domain: &Domain<D>) {
        particles.truncate(n_real);
        for a in 0..n_real {
            if particles.kind[a] != Kind::Fluid {
                continue;
            }
            let x = particles.pos[a];
            let near: Vec<(usize, f64)> = self
                .planes
                .iter()
                .enumerate()
                .map(|(k, w)| (k, w.distance(&x)))
                .filter(|&(_, d)| d < self.radius)
                .collect();
            for (i, &(k, d)) in near.iter().enumerate() {
                let w = &self.planes[k];
                let v = self.reflect_velocity(w, &particles.vel[a]);
                self.push_image(particles, a, x - w.normal * (2.0 * d), v, k, domain);
                for &(l, e) in &near[i + 1..] {
                    let u = &self.planes[l];
                    if w.normal.dot(&u.normal).abs() < 1e-12 {
                        let v2 = self.reflect_velocity(u, &v);
                        self.push_image(particles, a, x - w.normal * (2.0 * d) - u.normal * (2.0 * e), v2, k, domain);
                    }
                }
            }
        }
    }

    fn push_image(&self, particles: &mut Particles<D>, a: usize, mut x: Vector<D>, v: Vector<D>, plane: usize, domain: &Domain<D>) {
        domain.wrap(&mut x);
        let (rho, p, m) = (particles.rho[a], particles.p[a], particles.mass[a]);
        particles.push(Kind::Mirror, x, v, rho, m, plane as u32);
        let last = particles.len() - 1;
        particles.p[last] = p;
        particles.id[last] = particles.id[a];
    }
}

/// The surface of a solid obstacle, as the backstop sees it.
pub trait Surface<const D: usize>: Send + Sync {
    /// The signed distance of `x` from the surface, positive outside (on the fluid's side).
    fn distance(&self, x: &Vector<D>) -> f64;
    /// The unit normal out of the solid at the surface point nearest `x`.
    fn outward(&self, x: &Vector<D>) -> Vector<D>;
}

/// A wall's prescribed motion, as the backstop sees it: its displacement s(t) from its place
/// at t = 0.
pub trait Displacement<const D: usize>: Send + Sync {
    fn displacement(&self, t: f64) -> Vector<D>;
}

/// A last-resort repulsion from the walls, for fixed wall particles in violent flows: a fluid
/// particle at distance d < r_b = Δx/4 in front of a wall (where the wall particles' pressure
/// normally keeps it out: fluid sits Δx/2 from the wall at rest) gets the Lennard-Jones
/// acceleration of eq. 12 against it, a = D [(r_b/d)⁴ − (r_b/d)²] n / d, zero beyond r_b, with
/// n the wall's normal into the fluid. Its potential D [(r_b/d)⁴/4 − (r_b/d)²/2 + 1/4] grows
/// without bound as d → 0, so no particle reaches the wall; the adaptive step's force limit
/// follows the acceleration while it acts. The walls are the planes of containers' faces and
/// the surfaces `S` of solid obstacles, each at rest or moved by its motion `M` (the distance
/// is that of x − s(t) from the wall's place at t = 0); a particle deeper than r_b inside a
/// solid has passed its surface (it counts as lost) and is left alone.
#[derive(Clone, Debug)]
pub struct Backstop<const D: usize, S, M> {
    pub planes: Vec<(Plane<D>, Option<M>)>,
    pub solids: Vec<(S, Option<M>)>,
    pub range: f64,
    pub strength: f64,
}

impl<const D: usize, S: Surface<D>, M: Displacement<D>> Backstop<D, S, M> {
    /// The push on a particle at distance `d` from a wall, along the wall's normal: d no smaller
    /// than r_b/1000, so that a particle on or behind the wall gets a finite push back.
    #[inline]
    fn push(&self, d: f64) -> f64 {
        let d = d.max(1e-3 * self.range);
        let s2 = (self.range / d).powi(2);
        self.strength * (s2 * s2 - s2) / d
    }

    /// Adds the repulsion on a fluid particle at `x` at time `t` to its acceleration `a`.
    #[inline]
    pub fn add(&self, x: &Vector<D>, t: f64, a: &mut Vector<D>) {
        self.each(x, t, |_, push| *a += push);
    }

    /// Calls `f(k, acceleration)` for each wall k that pushes a fluid particle at `x` at time
    /// `t`: the planes in order, then the solids.
    #[inline]
    pub fn each(&self, x: &Vector<D>, t: f64, mut f: impl FnMut(usize, Vector<D>)) {
        let placed = |m: &Option<M>| m.as_ref().map_or(*x, |m| x - m.displacement(t));
        for (k, (w, m)) in self.planes.iter().enumerate() {
            let d = w.distance(&placed(m));
            if d < self.range {
                f(k, w.normal * self.push(d));
            }
        }
        for (k, (s, m)) in self.solids.iter().enumerate() {
            let y = placed(m);
            let d = s.distance(&y);
            if d.abs() < self.range {
                f(self.planes.len() + k, s.outward(&y) * self.push(d));
            }
        }
    }
}

/// Lennard-Jones repulsion from boundary points on the walls (paper eq. 12, Monaghan 1994):
/// f(r) = D [(r₀/r)^p₁ − (r₀/r)^p₂] r / r² for r < r₀, zero beyond, as an acceleration.
/// The points take no part in the kernel sums, so they exert no shear.
#[derive(Clone, Debug)]
pub struct LennardJones<const D: usize> {
    pub points: Vec<Vector<D>>,
    pub strength: f64,
    pub r0: f64,
    pub p1: i32,
    pub p2: i32,
    grid: Grid<D>,
}

impl<const D: usize> LennardJones<D> {
    pub fn new(points: Vec<Vector<D>>, domain: Domain<D>, strength: f64, r0: f64, p1: i32, p2: i32) -> Self {
        let mut grid = Grid::new(domain, r0, 2.0 * r0);
        grid.build(&points);
        Self {
            points,
            strength,
            r0,
            p1,
            p2,
            grid,
        }
    }

    /// The time-step limit 0.25/ω of the force linearised at r₀, ω² = D (p₁ − p₂) / r₀².
    pub fn time_step_limit(&self) -> f64 {
        0.25 * self.r0 / (self.strength * (self.p1 - self.p2) as f64).sqrt()
    }

    /// Adds the repulsion on a fluid particle at `x` to its acceleration `a`.
    #[inline]
    pub fn add(&self, x: &Vector<D>, a: &mut Vector<D>) {
        self.grid.for_each_neighbour(x, &self.points, |_, d, r2| {
            if r2 > 0.0 {
                let s = self.r0 / r2.sqrt();
                *a += d * (self.strength * (s.powi(self.p1) - s.powi(self.p2)) / r2);
            }
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::Side;

    fn unit() -> Side {
        Side::new(1.0, 1.0)
    }

    fn floor() -> Plane<2> {
        Plane {
            point: Vector::<2>::zeros(),
            normal: Vector::<2>::new(0.0, 1.0),
            velocity: Vector::<2>::new(2.0, 0.0),
        }
    }

    #[test]
    fn the_backstop_acts_only_near_a_wall_and_stops_what_comes_at_it() {
        let b = Backstop::<2, crate::scene::boundaries::WallSurface<2>, crate::scene::boundaries::Motion<2>> {
            planes: vec![(floor(), None)],
            solids: Vec::new(),
            range: 0.25,
            strength: 4.0,
        };
        let accel = |y: f64| {
            let mut a = Vector::<2>::zeros();
            b.add(&Vector::<2>::new(0.3, y), 0.0, &mut a);
            a
        };
        assert_eq!(accel(0.25), Vector::<2>::zeros());
        assert_eq!(accel(0.5), Vector::<2>::zeros());
        let a = accel(0.1);
        assert!(a[0] == 0.0 && a[1] > 0.0, "{a}");
        // a particle coming at 2 m/s (kinetic energy 2 < the potential's 4 · 2.25 at r_b/2)
        // turns back before half the range
        let (mut y, mut v, dt) = (0.25, -2.0, 1e-5);
        let mut lowest = y;
        while v < 0.0 {
            v += accel(y)[1] * dt;
            y += v * dt;
            lowest = lowest.min(y);
        }
        assert!(lowest > 0.125, "{lowest}");
    }

    #[test]
    fn morris_extrapolates_a_linear_profile_exactly() {
        // u = 2 + 3 y on both sides of a wall at y = 0 moving at u = 2
        let mut p = Particles::<2>::default();
        let u = |y: f64| Vector::<2>::new(2.0 + 3.0 * y, 0.0);
        p.push(Kind::Fluid, Vector::<2>::new(0.0, 0.3), u(0.3), 1.0, 1.0, NO_PLANE);
        p.push(Kind::Wall, Vector::<2>::new(0.1, -0.5), floor().velocity, 1.0, 1.0, 0);
        let m = Morris {
            planes: vec![floor()],
            beta_max: f64::INFINITY,
            min_distance: 0.0,
        };
        let pair = Pair::new(p.pos[0] - p.pos[1], 0.0, 0.0, 1.0, p.vel[0] - p.vel[1], unit(), unit());
        let rel = m.relative_velocity(0, 1, &p, &pair);
        assert!((rel - (u(0.3) - u(-0.5))).norm() < 1e-12);
    }

    #[test]
    fn mirrors_reflect_position_and_velocity_and_fill_corners() {
        let wall = Plane {
            point: Vector::<2>::zeros(),
            normal: Vector::<2>::new(1.0, 0.0),
            velocity: Vector::zeros(),
        };
        let m = Mirrors {
            planes: vec![floor(), wall],
            radius: 1.0,
        };
        let domain = Domain {
            lo: Vector::<2>::zeros(),
            hi: Vector::<2>::new(5.0, 5.0),
            periodic: [false; 2],
        };
        let mut p = Particles::<2>::default();
        p.push(
            Kind::Fluid,
            Vector::<2>::new(0.4, 0.25),
            Vector::<2>::new(1.0, -1.0),
            1001.0,
            1.0,
            NO_PLANE,
        );
        p.push(
            Kind::Fluid,
            Vector::<2>::new(3.0, 3.0),
            Vector::<2>::new(1.0, -1.0),
            1000.0,
            1.0,
            NO_PLANE,
        );
        m.rebuild(&mut p, 2, &domain);
        assert_eq!(p.len(), 5); // three images of the first, none of the second
        assert!((p.pos[2] - Vector::<2>::new(0.4, -0.25)).norm() < 1e-12);
        // the image moves with its source, the normal velocity reversed
        assert!((p.vel[2] - Vector::<2>::new(1.0, 1.0)).norm() < 1e-12);
        // the viscous term sees 2 v_w − v = (3, 1), v_w = (2, 0)
        let pair = Pair::new(p.pos[0] - p.pos[2], 0.0, 0.0, 1.0, p.vel[0] - p.vel[2], unit(), unit());
        let no_slip = MirrorNoSlip { planes: m.planes.clone() };
        assert!((no_slip.relative_velocity(0, 2, &p, &pair) - (p.vel[0] - Vector::<2>::new(3.0, 1.0))).norm() < 1e-12);
        assert!((p.pos[3] - Vector::<2>::new(-0.4, -0.25)).norm() < 1e-12);
        assert!((p.pos[4] - Vector::<2>::new(-0.4, 0.25)).norm() < 1e-12);
        assert!(p.kind[2..].iter().all(|&k| k == Kind::Mirror));
        assert_eq!(p.rho[4], 1001.0);
        // rebuilding replaces, not appends
        m.rebuild(&mut p, 2, &domain);
        assert_eq!(p.len(), 5);
    }

    #[test]
    fn lennard_jones_repels_inside_r0_only() {
        let domain = Domain {
            lo: Vector::<2>::zeros(),
            hi: Vector::<2>::new(1.0, 1.0),
            periodic: [false; 2],
        };
        let lj = LennardJones::new(vec![Vector::<2>::new(0.5, 0.0)], domain, 1.0, 0.1, 12, 4);
        let mut acc = [Vector::<2>::zeros(); 2];
        lj.add(&Vector::<2>::new(0.5, 0.05), &mut acc[0]);
        lj.add(&Vector::<2>::new(0.5, 0.2), &mut acc[1]);
        let expected = (2f64.powi(12) - 2f64.powi(4)) * 0.05 / 0.0025;
        assert!((acc[0][1] - expected).abs() < 1e-9 * expected);
        assert_eq!(acc[1], Vector::<2>::zeros());
    }
}

/// Adami, Hu & Adams (2012): the pressure of a fixed wall particle w extrapolated from the
/// fluid around it, with the hydrostatic part of the wall's acceleration relative to gravity,
/// p_w = [Σ_f p_f W_wf + (g − a_w) · Σ_f ρ_f (x_w − x_f) W_wf] / Σ_f W_wf,
/// and its density from the equation of state; a wall particle with no fluid near has p = 0.
#[derive(Clone, Debug)]
pub struct ExtrapolatedPressure<const D: usize, K> {
    pub kernel: K,
    /// g − a_w (the walls do not accelerate).
    pub gravity: Vector<D>,
}

impl<const D: usize, K: crate::kernel::Kernel> ExtrapolatedPressure<D, K> {
    /// Sets pressure and density of the wall particles `n_fluid..n_real` from the fluid
    /// particles (whose pressures are already set).
    pub fn apply(
        &self,
        particles: &mut Particles<D>,
        neighbours: Neighbours<'_, D>,
        n_fluid: usize,
        n_real: usize,
        eos: &super::eos::Tait,
        floor: f64,
    ) {
        let (pos, rho, kind, p) = (&particles.pos, &particles.rho, &particles.kind, &particles.p);
        let wall: Vec<f64> = (n_fluid..n_real)
            .into_par_iter()
            .with_min_len(256)
            .map(|w| {
                let (mut sum_w, mut sum_p) = (0.0, 0.0);
                neighbours.for_each(w, pos, |f, d, r2| {
                    if kind[f] == Kind::Fluid {
                        let weight = self.kernel.w(r2.sqrt());
                        sum_w += weight;
                        sum_p += (p[f] + rho[f] * self.gravity.dot(&d)) * weight;
                    }
                });
                if sum_w > 0.0 {
                    (sum_p / sum_w).max(floor)
                } else {
                    0.0f64.max(floor)
                }
            })
            .collect();
        // keep 1 + p/B positive, so that the density stays finite
        let lowest = -0.5 * eos.rho0 * eos.c0 * eos.c0 / eos.gamma;
        for (i, pw) in wall.into_iter().enumerate() {
            let pw = pw.max(lowest);
            particles.p[n_fluid + i] = pw;
            particles.rho[n_fluid + i] = eos.density(pw);
        }
    }
}
