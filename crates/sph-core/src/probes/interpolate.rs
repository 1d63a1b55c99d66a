//! Kernel interpolation at a point that need not be a particle.
//!
//! - Shepard-normalised fields of the fluid: f(x) = Σ_j V_j f_j W(x − x_j) / Σ_j V_j W(x − x_j),
//!   V_j = m_j/ρ_j, over the fluid particles within the support (Shepard 1968; the form of
//!   DualSPHysics's MeasureTool and PySPH's `Interpolator`). Only fluid particles count, so that
//!   a point on a wall's surface reads the fluid beside it; no fluid within the support is NaN.
//! - The fluid fraction φ(x) = Σ_j V_j W(x − x_j) over fluid and wall particles: near 1 inside
//!   the fluid and against a wall, near 1/2 on a free surface, 0 in the air.

use crate::grid::Grid;
use crate::kernel::{Kernel, Smoothing};
use crate::particles::{Kind, Particles, Vector};

/// The fluid's pressure, density and velocity at a point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reading<const D: usize> {
    pub p: f64,
    pub rho: f64,
    pub u: Vector<D>,
}

impl<const D: usize> Reading<D> {
    /// The reading of a dry point: NaN everywhere.
    pub fn dry() -> Self {
        Self {
            p: f64::NAN,
            rho: f64::NAN,
            u: Vector::repeat(f64::NAN),
        }
    }
}

/// The Shepard-normalised fluid fields at `x`; `grid` must hold the particles' cells.
pub fn fluid_at<const D: usize>(kernel: &Smoothing<D>, particles: &Particles<D>, grid: &Grid<D>, x: &Vector<D>) -> Reading<D> {
    let (mut sum, mut p, mut rho, mut u) = (0.0, 0.0, 0.0, Vector::<D>::zeros());
    grid.for_each_neighbour(x, &particles.pos, |j, _, r2| {
        if particles.kind[j] == Kind::Fluid {
            let w = particles.mass[j] / particles.rho[j] * kernel.w(r2.sqrt());
            sum += w;
            p += w * particles.p[j];
            rho += w * particles.rho[j];
            u += particles.vel[j] * w;
        }
    });
    if sum > 0.0 {
        Reading {
            p: p / sum,
            rho: rho / sum,
            u: u / sum,
        }
    } else {
        Reading::dry()
    }
}

/// The fluid fraction φ at `x`, walls counted as filled.
pub fn fraction_at<const D: usize>(kernel: &Smoothing<D>, particles: &Particles<D>, grid: &Grid<D>, x: &Vector<D>) -> f64 {
    let mut sum = 0.0;
    grid.for_each_neighbour(x, &particles.pos, |j, _, r2| {
        sum += particles.mass[j] / particles.rho[j] * kernel.w(r2.sqrt());
    });
    sum
}

/// The level along the samples `points` (from the first): where φ first falls below 1/2,
/// linearly interpolated between the samples on either side, as its coordinate on `axis`; the
/// first point's if it is already dry, the last one's if none is.
pub fn level<const D: usize>(points: &[Vector<D>], fraction: impl Fn(&Vector<D>) -> f64, axis: usize) -> f64 {
    let mut before: Option<(Vector<D>, f64)> = None;
    for x in points {
        let phi = fraction(x);
        if phi < 0.5 {
            return match before {
                None => x[axis],
                Some((y, f)) => y[axis] + (f - 0.5) / (f - phi) * (x[axis] - y[axis]),
            };
        }
        before = Some((*x, phi));
    }
    points.last().map_or(f64::NAN, |x| x[axis])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::Domain;
    use crate::particles::NO_PLANE;

    /// A lattice of fluid at rest filling y < 0.5 of the unit square, spacing 0.02, with p = y
    /// and u = (1, 2); walls (p = 0) fill y < 0.
    fn layer() -> (Smoothing<2>, Particles<2>, Grid<2>) {
        let dx = 0.02;
        let kernel = Smoothing::<2>::new(1.2 * dx);
        let mut particles = Particles::<2>::default();
        for i in 0..50 {
            for j in -3..25 {
                let x = Vector::<2>::new((i as f64 + 0.5) * dx, (j as f64 + 0.5) * dx);
                let (kind, p) = if j < 0 { (Kind::Wall, 0.0) } else { (Kind::Fluid, x[1]) };
                particles.push(kind, x, Vector::<2>::new(1.0, 2.0), 1000.0, 1000.0 * dx * dx, NO_PLANE);
                let last = particles.len() - 1;
                particles.p[last] = p;
            }
        }
        let domain = Domain {
            lo: Vector::<2>::zeros(),
            hi: Vector::<2>::new(1.0, 1.0),
            periodic: [true, false],
        };
        let mut grid = Grid::new(domain, kernel.radius(), 0.1);
        grid.build(&particles.pos);
        (kernel, particles, grid)
    }

    #[test]
    fn fields_inside_are_the_particles_and_a_dry_point_is_nan() {
        let (kernel, particles, grid) = layer();
        let r = fluid_at(&kernel, &particles, &grid, &Vector::<2>::new(0.5, 0.25));
        assert!((r.p - 0.25).abs() < 1e-3, "{}", r.p);
        assert!((r.rho - 1000.0).abs() < 1e-9 && (r.u - Vector::<2>::new(1.0, 2.0)).norm() < 1e-12);
        let dry = fluid_at(&kernel, &particles, &grid, &Vector::<2>::new(0.5, 0.9));
        assert!(dry.p.is_nan() && dry.rho.is_nan() && dry.u[0].is_nan());
    }

    #[test]
    fn a_point_on_the_wall_reads_the_fluid_beside_it() {
        let (kernel, particles, grid) = layer();
        let r = fluid_at(&kernel, &particles, &grid, &Vector::<2>::new(0.5, 0.0));
        // the fluid's p = y from y = Δx/2 up, weighted towards the wall: between 0.01 and 0.03
        assert!(r.p > 0.01 && r.p < 0.03, "{}", r.p);
    }

    #[test]
    fn the_level_is_the_free_surface() {
        let (kernel, particles, grid) = layer();
        let points: Vec<Vector<2>> = (0..=400).map(|k| Vector::<2>::new(0.31, k as f64 * 0.0025)).collect();
        let level = level(&points, |x| fraction_at(&kernel, &particles, &grid, x), 1);
        assert!((level - 0.5).abs() < 0.25 * 0.02, "{level}");
        let bulk = fraction_at(&kernel, &particles, &grid, &Vector::<2>::new(0.31, 0.0));
        assert!((bulk - 1.0).abs() < 0.05, "walls count as filled: {bulk}");
    }
}
