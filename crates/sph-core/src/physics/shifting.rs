//! Particle shifting: after each step every fluid particle moves a little down the gradient of
//! the particle concentration, which keeps the particles on a near-uniform lattice where the
//! flow would stretch and clump them (the tensile instability of WCSPH under negative pressure).
//!
//! The shift of δ⁺-SPH (Sun, Colagrossi, Marrone & Zhang 2017, eq. 19; Lind et al. 2012 with
//! D ∝ Δt, as Skillen et al. 2013) is
//!
//! δrₐ = −A h U₀ Δt Σ_b V_b [1 + R (W_ab / W(Δx))ⁿ] ∇ₐW_ab, R = 0.2, n = 4, V_b = m_b / ρ_b,
//!
//! A the case's `stabilisation.shifting` and U₀ the case's reference speed (`fluid.max_speed`,
//! else c₀/10). Sun et al.'s CFL·Ma·(2h_S)², with CFL = c₀Δt/h_S and Ma = U₀/c₀, is
//! 4 h_S U₀ Δt: A = 4 h_S/h for their smoothing length h_S (6.7 for h_S = 2Δx and the h = 1.2Δx
//! of this code). The R term (Monaghan's 2000 anti-clumping weight) pushes hardest on the closest
//! pairs. Wall particles count in the sum, so the fluid keeps its distance from them.
//!
//! Where the concentration Cₐ = Σ_b V_b W_ab (a itself included) falls below 0.9 the particle
//! lies at a free surface (or a wall without wall particles; on a lattice the surface row has
//! C = 0.75, the next 0.986). Within a kernel's reach of such particles only the shift along the
//! surface is kept, δr ← (I − n̂n̂ᵀ) δr (Lind et al. 2012, section 4.3), n̂ the direction of the
//! surface particles' ∇C = Σ_b V_b ∇ₐW_ab smoothed with the kernel, Σ_b W_ab ∇C_b over surface
//! particles b (a included): so neither the surface row nor the one beneath is pushed outwards. A shift is at most 0.1 Δx, so that one step never moves a
//! particle far from where the flow took it. The fields are not corrected for the move (a
//! shift of O(Δx·U₀Δt/h) changes them at second order, as Sun et al. neglect).

use rayon::prelude::*;

use crate::kernel::{Kernel, Smoothing};
use crate::neighbours::Neighbours;
use crate::particles::{Particles, Vector};

/// The weight R of the anti-clumping term.
const R: f64 = 0.2;
/// The concentration below which a particle is at a free surface.
const SURFACE: f64 = 0.9;
/// The largest shift in one step, in spacings.
const MAX_SHIFT: f64 = 0.1;

/// The shifting pass of a scene.
#[derive(Clone, Debug)]
pub struct Shifting<const D: usize> {
    kernel: Smoothing<D>,
    /// A h U₀, so that the diffusion coefficient is `rate` × Δt.
    rate: f64,
    /// 1 / W(Δx).
    inv_w_dx: f64,
    /// The weight R of the anti-clumping term.
    anti_clumping: f64,
    max_shift: f64,
}

impl<const D: usize> Shifting<D> {
    /// Shifting of coefficient `a` for the kernel, spacing `dx` and reference speed `u0`.
    pub fn new(a: f64, kernel: Smoothing<D>, dx: f64, u0: f64) -> Self {
        Self {
            rate: a * kernel.h() * u0,
            inv_w_dx: 1.0 / kernel.w(dx),
            anti_clumping: R,
            max_shift: MAX_SHIFT * dx,
            kernel,
        }
    }

    /// Writes into `shifts` the shift δrₐ of each fluid particle `0..shifts.len()` for a step
    /// of `dt`, with `normals` (as long) for the surface normals; `neighbours` must be up to
    /// date for `particles`.
    pub fn shifts(
        &self,
        particles: &Particles<D>,
        neighbours: Neighbours<'_, D>,
        dt: f64,
        normals: &mut [Vector<D>],
        shifts: &mut [Vector<D>],
    ) {
        let p = particles;
        let n_fluid = shifts.len();
        let r_max2 = self.kernel.radius() * self.kernel.radius();
        // ∇C of the surface particles, zero elsewhere
        normals.par_iter_mut().enumerate().with_min_len(256).for_each(|(a, normal)| {
            let (mut grad, mut concentration) = (Vector::<D>::zeros(), p.mass[a] / p.rho[a] * self.kernel.w(0.0));
            neighbours.for_each(a, &p.pos, |b, r_ab, rr| {
                if rr < r_max2 {
                    let (v, r) = (p.mass[b] / p.rho[b], rr.sqrt());
                    grad += r_ab * (v * self.kernel.grad_factor(r));
                    concentration += v * self.kernel.w(r);
                }
            });
            *normal = if concentration < SURFACE { grad } else { Vector::zeros() };
        });
        let normals = &*normals;
        let coefficient = self.rate * dt;
        shifts.par_iter_mut().enumerate().with_min_len(256).for_each(|(a, shift)| {
            let (mut grad, mut normal) = (Vector::<D>::zeros(), normals[a] * self.kernel.w(0.0));
            neighbours.for_each(a, &p.pos, |b, r_ab, rr| {
                if rr >= r_max2 {
                    return;
                }
                let r = rr.sqrt();
                let w = self.kernel.w(r);
                let q = w * self.inv_w_dx;
                let q2 = q * q;
                grad += r_ab * (p.mass[b] / p.rho[b] * (1.0 + self.anti_clumping * q2 * q2) * self.kernel.grad_factor(r));
                if b < n_fluid {
                    normal += normals[b] * w;
                }
            });
            let mut s = grad * -coefficient;
            if let Some(n) = normal.try_normalize(0.0) {
                s -= n * s.dot(&n);
            }
            let len = s.norm();
            *shift = if len > self.max_shift { s * (self.max_shift / len) } else { s };
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::Domain;
    use crate::grid::Grid;
    use crate::particles::{Kind, NO_PLANE};

    const DX: f64 = 0.1;

    /// A periodic square of n × n particles on the lattice of spacing DX, density 1.
    fn lattice(n: usize) -> (Particles<2>, Domain<2>) {
        let mut p = Particles::default();
        for i in 0..n {
            for j in 0..n {
                let x = Vector::<2>::new((i as f64 + 0.5) * DX, (j as f64 + 0.5) * DX);
                p.push(Kind::Fluid, x, Vector::zeros(), 1.0, DX * DX, NO_PLANE);
            }
        }
        let l = n as f64 * DX;
        (
            p,
            Domain {
                lo: Vector::zeros(),
                hi: Vector::<2>::new(l, l),
                periodic: [true, true],
            },
        )
    }

    fn shifts_of(s: &Shifting<2>, p: &Particles<2>, domain: Domain<2>, dt: f64) -> Vec<Vector<2>> {
        let kernel = s.kernel;
        let mut grid = Grid::new(domain, kernel.radius(), DX);
        grid.build(&p.pos);
        let (mut normals, mut out) = (vec![Vector::zeros(); p.len()], vec![Vector::zeros(); p.len()]);
        s.shifts(p, Neighbours::Cells(&grid), dt, &mut normals, &mut out);
        out
    }

    #[test]
    fn a_uniform_lattice_stays_put() {
        let (p, domain) = lattice(12);
        let s = Shifting::new(4.0, Smoothing::<2>::new(1.2 * DX), DX, 1.0);
        for d in shifts_of(&s, &p, domain, 0.01) {
            assert!(d.norm() < 1e-14 * DX, "{d}");
        }
    }

    #[test]
    fn a_displaced_particle_is_shifted_back_by_the_lattice_sum() {
        // the lattice sum Σ_b V ∇W over every site is 0 (to 4 % of the self term for this
        // kernel at h = 1.2 Δx, by its Fourier transform), so with particle a moved by ε from
        // its site the others give −V ∇W(ε): without the R term the shift is
        // δr = A h U₀ Δt V F(|ε|) ε, F = (1/r) dW/dr < 0, back towards the site
        let (mut p, domain) = lattice(12);
        let kernel = Smoothing::<2>::new(1.2 * DX);
        let (a, u0, dt) = (4.0, 1.0, 0.002);
        let plain = Shifting {
            anti_clumping: 0.0,
            ..Shifting::new(a, kernel, DX, u0)
        };
        let eps = Vector::<2>::new(0.03 * DX, -0.02 * DX);
        let k = 5 * 12 + 7;
        p.pos[k] += eps;
        let shift = shifts_of(&plain, &p, domain, dt)[k];
        let expected = eps * (a * kernel.h() * u0 * dt * DX * DX * kernel.grad_factor(eps.norm()));
        assert!((shift - expected).norm() < 0.05 * expected.norm(), "{shift} against {expected}");
        assert!(shift.dot(&eps) < 0.0);
        // the R term weighs the closest pairs up: a larger shift, still back towards the site
        let weighted = shifts_of(&Shifting::new(a, kernel, DX, u0), &p, domain, dt)[k];
        assert!(weighted.norm() > 1.1 * shift.norm() && weighted.dot(&eps) < 0.0, "{weighted}");
        assert!(weighted.normalize().dot(&shift.normalize()) > 0.99);
    }

    #[test]
    fn repeated_shifts_bring_a_perturbed_lattice_back_towards_uniform() {
        let (mut p, domain) = lattice(12);
        let sites = p.pos.clone();
        // a deterministic disorder of up to 0.15 Δx
        for (i, x) in p.pos.iter_mut().enumerate() {
            let phase = i as f64 * 0.7548776662;
            *x += Vector::<2>::new((phase.fract() - 0.5) * 0.3 * DX, ((phase * 1.7).fract() - 0.5) * 0.3 * DX);
        }
        let s = Shifting::new(4.0, Smoothing::<2>::new(1.2 * DX), DX, 1.0);
        // the distance of each particle to its nearest neighbour: its spread falls
        let spread = |p: &Particles<2>| {
            let nearest: Vec<f64> = (0..p.len())
                .map(|i| {
                    (0..p.len())
                        .filter(|&j| j != i)
                        .map(|j| domain.displacement(&p.pos[i], &p.pos[j]).norm())
                        .fold(f64::INFINITY, f64::min)
                })
                .collect();
            let mean = nearest.iter().sum::<f64>() / nearest.len() as f64;
            (nearest.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / nearest.len() as f64).sqrt()
        };
        let before = spread(&p);
        for _ in 0..200 {
            let d = shifts_of(&s, &p, domain, 0.01);
            for (x, d) in p.pos.iter_mut().zip(d) {
                *x += d;
                domain.wrap(x);
            }
        }
        let after = spread(&p);
        assert!(after < 0.2 * before, "spread of nearest distances {before} → {after}");
        // the particles moved as a whole by less than a spacing: the lattice was restored, not rebuilt
        let drift = p
            .pos
            .iter()
            .zip(&sites)
            .map(|(x, s)| domain.displacement(x, s).norm())
            .fold(0.0, f64::max);
        assert!(drift < 0.5 * DX, "{drift}");
    }

    #[test]
    fn at_a_free_surface_only_the_tangential_shift_is_kept() {
        // the top row of a block without periodic y sees a half-empty support: ∇C points down,
        // and the second row's support is cut too (C = 0.986), by less than the surface's 0.9
        let (mut p, _) = lattice(12);
        let domain = Domain {
            lo: Vector::zeros(),
            hi: Vector::<2>::new(1.2, 1.2),
            periodic: [true, false],
        };
        let k = 3 * 12 + 11; // a particle of the top row
        p.pos[k] += Vector::<2>::new(0.02 * DX, 0.0);
        let s = Shifting::new(4.0, Smoothing::<2>::new(1.2 * DX), DX, 1.0);
        let d = shifts_of(&s, &p, domain, 0.01);
        // the surface row and the one beneath it are not pushed out of the block, nor the
        // bottom rows below it; the displaced particle still moves back along the surface
        let tiny = 1e-3 * d[k][0].abs();
        for i in 0..12 {
            for (j, outwards) in [(0, -1.0), (1, -1.0), (10, 1.0), (11, 1.0)] {
                assert!(outwards * d[i * 12 + j][1] < tiny, "row {j}: {}", d[i * 12 + j]);
            }
        }
        assert!(d[k][0] < 0.0, "{}", d[k]);
    }
}
