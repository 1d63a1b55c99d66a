//! Density diffusion terms of the continuity equation (δ-SPH).

use super::Pair;

/// A diffusive contribution to dρₐ/dt from the pair (a, b).
pub trait DensityDiffusion<const D: usize>: Send + Sync {
    fn names(&self) -> Vec<&'static str>;
    fn drho(&self, pair: &Pair<D>) -> f64;
}

/// No density diffusion.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoDiffusion;

impl<const D: usize> DensityDiffusion<D> for NoDiffusion {
    fn names(&self) -> Vec<&'static str> {
        Vec::new()
    }
    #[inline(always)]
    fn drho(&self, _: &Pair<D>) -> f64 {
        0.0
    }
}

/// Molteni & Colagrossi (2009): dρₐ/dt += δ h c₀ ∇²ρ, discretised as
/// 2 δ h c₀ Σ_b (m_b/ρ_b) (ρₐ − ρ_b) (rₐ_b · ∇ₐWₐ_b) / (rₐ_b² + η²).
#[derive(Clone, Copy, Debug)]
pub struct MolteniColagrossi {
    /// 2 δ h c₀
    coef: f64,
    eta2: f64,
}

impl MolteniColagrossi {
    pub fn new(delta: f64, h: f64, c0: f64) -> Self {
        Self {
            coef: 2.0 * delta * h * c0,
            eta2: 1e-4 * h * h,
        }
    }
}

impl<const D: usize> DensityDiffusion<D> for MolteniColagrossi {
    fn names(&self) -> Vec<&'static str> {
        vec!["density_diffusion"]
    }
    #[inline(always)]
    fn drho(&self, p: &Pair<D>) -> f64 {
        self.coef * p.m_b / p.rho_b * (p.rho_a - p.rho_b) * p.r_ab.dot(&p.grad) / (p.r2 + self.eta2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::{Kernel, Quartic};
    use crate::particles::Vector;

    #[test]
    fn approximates_delta_h_c0_times_the_laplacian() {
        // ρ = ρ₀ + y² on a lattice: ∇²ρ = 2
        let dx = 0.05;
        let h = 1.2 * dx;
        let k = Quartic::<2>::new(h);
        let (delta, c0) = (0.1, 20.0);
        let term = MolteniColagrossi::new(delta, h, c0);
        let rho = |y: f64| 1000.0 + y * y;
        let mut sum = 0.0;
        for i in -5i32..=5 {
            for j in -5i32..=5 {
                let xb = Vector::<2>::new(i as f64 * dx, j as f64 * dx);
                let r_ab = -xb;
                let r2 = r_ab.norm_squared();
                if r2 == 0.0 || r2 >= k.radius().powi(2) {
                    continue;
                }
                let rho_b = rho(xb[1]);
                let pair = Pair {
                    r_ab,
                    r2,
                    grad: r_ab * k.grad_factor(r2.sqrt()),
                    v_ab: Vector::zeros(),
                    rho_a: rho(0.0),
                    rho_b,
                    m_b: rho_b * dx * dx,
                };
                sum += term.drho(&pair);
            }
        }
        let expected = delta * h * c0 * 2.0;
        assert!((sum / expected - 1.0).abs() < 0.02, "{sum} vs {expected}");
    }
}
