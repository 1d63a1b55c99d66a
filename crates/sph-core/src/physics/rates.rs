//! The pair loop: continuity (eq. 8) and momentum (eq. 9) with the scene's terms.
//!
//! dρₐ/dt = Σ_b m_b (vₐ − v_b) · ∇ₐWₐ_b + diffusion,
//! dvₐ/dt = −Σ_b m_b (pₐ/ρₐ² + p_b/ρ_b²) ∇ₐWₐ_b + viscosity.
//!
//! The paper's eq. 8 writes (v_b − vₐ), which with ∇ₐ gives the wrong sign: a converging flow
//! must gain density. Each particle gathers from its neighbours and writes only its own rates.
//! The loop is generic over the terms, so a scene's choice is compiled in: a term the scene
//! leaves out ([`super::viscosity::Inviscid`], [`super::diffusion::NoDiffusion`]) costs nothing.

use rayon::prelude::*;

use super::diffusion::DensityDiffusion;
use super::viscosity::Viscosity;
use super::walls::NoSlip;
use super::{Pair, Side};
use crate::grid::Grid;
use crate::kernel::Kernel;
use crate::particles::{Particles, Vector};

/// Computes the rates of change of a scene's particles.
pub trait Rates<const D: usize>: Send + Sync {
    /// Names of the pair terms, as listed in summary.json's `passes`.
    fn names(&self) -> Vec<&'static str>;

    /// Fills `drho` for the particles `0..n_real` (fluid, then wall) and `acc` for the fluid
    /// particles `0..n_fluid`, from pressures already in `particles.p`. Returns the number of
    /// pair evaluations.
    fn compute(&self, particles: &Particles<D>, grid: &Grid<D>, n_fluid: usize, drho: &mut [f64], acc: &mut [Vector<D>]) -> u64;
}

/// The pair loop specialised for one kernel and one set of terms.
pub struct PairRates<K, V, F, N> {
    pub kernel: K,
    pub viscosity: V,
    pub diffusion: F,
    pub no_slip: N,
    /// See [`super::eta2`].
    pub eta2: f64,
}

impl<const D: usize, K, V, F, N> Rates<D> for PairRates<K, V, F, N>
where
    K: Kernel,
    V: Viscosity<D>,
    F: DensityDiffusion<D>,
    N: NoSlip<D>,
{
    fn names(&self) -> Vec<&'static str> {
        let mut names = vec!["continuity", "pressure_gradient"];
        names.extend(self.viscosity.names());
        names.extend(self.diffusion.names());
        names
    }

    fn compute(&self, particles: &Particles<D>, grid: &Grid<D>, n_fluid: usize, drho: &mut [f64], acc: &mut [Vector<D>]) -> u64 {
        let (drho_fluid, drho_wall) = drho.split_at_mut(n_fluid);
        // the fields as slices of one length: one bounds check per neighbour covers them all
        let n = particles.len();
        let (pos, vel, rho, p, mass) = (
            &particles.pos[..n],
            &particles.vel[..n],
            &particles.rho[..n],
            &particles.p[..n],
            &particles.mass[..n],
        );
        // per particle once, not per pair: 1/ρ and p/ρ²
        let inv_rho: Vec<f64> = rho.par_iter().with_min_len(4096).map(|r| 1.0 / r).collect();
        let p_rho2: Vec<f64> = p.par_iter().zip(&inv_rho).with_min_len(4096).map(|(p, i)| p * i * i).collect();
        let side = |b: usize| Side {
            rho: rho[b],
            inv_rho: inv_rho[b],
            m: mass[b],
        };
        let fluid: u64 = drho_fluid
            .par_iter_mut()
            .zip(acc[..n_fluid].par_iter_mut())
            .enumerate()
            .with_min_len(256)
            .map(|(a, (dr, ac))| {
                let (xa, va, side_a, pa) = (pos[a], vel[a], side(a), p_rho2[a]);
                let (mut sum_rho, mut sum_acc, mut count) = (0.0, Vector::<D>::zeros(), 0u64);
                grid.for_each_neighbour(&xa, pos, |b, r_ab, r2| {
                    if b == a {
                        return;
                    }
                    let factor = self.kernel.grad_factor(r2.sqrt());
                    let pair = Pair::new(r_ab, r2, factor, self.eta2, va - vel[b], side_a, side(b));
                    let m_b = pair.b.m;
                    sum_rho += m_b * pair.v_ab.dot(&pair.grad) + self.diffusion.drho(&pair);
                    sum_acc -= pair.grad * (m_b * (pa + p_rho2[b]));
                    let v_visc = self.no_slip.relative_velocity(a, b, particles, &pair);
                    sum_acc += self.viscosity.accel(&pair, &v_visc);
                    count += 1;
                });
                *dr = sum_rho;
                *ac = sum_acc;
                count
            })
            .sum();
        let wall: u64 = drho_wall
            .par_iter_mut()
            .enumerate()
            .with_min_len(256)
            .map(|(w, dr)| {
                let a = n_fluid + w;
                let (xa, va) = (pos[a], vel[a]);
                let (mut sum, mut count) = (0.0, 0u64);
                grid.for_each_neighbour(&xa, pos, |b, r_ab, r2| {
                    if b != a {
                        let grad = r_ab * self.kernel.grad_factor(r2.sqrt());
                        sum += mass[b] * (va - vel[b]).dot(&grad);
                        count += 1;
                    }
                });
                *dr = sum;
                count
            })
            .sum();
        fluid + wall
    }
}
