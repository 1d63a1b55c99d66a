//! Density diffusion terms of the continuity equation (δ-SPH).

use super::Pair;
use crate::particles::Vector;

/// A diffusive contribution to dρₐ/dt from the pair (a, b), per unit volume of b:
/// dρₐ/dt += (m_b/ρ_b) D_ab. Each term is antisymmetric, D_ba = −D_ab, so the pair also gives
/// dρ_b/dt −= (mₐ/ρₐ) D_ab.
pub trait DensityDiffusion<const D: usize>: Send + Sync {
    fn names(&self) -> Vec<&'static str>;
    /// D_ab of two fluid particles.
    fn drho(&self, pair: &Pair<D>) -> f64;
    /// D_ab of fluid particle a and wall particle b.
    fn drho_wall(&self, pair: &Pair<D>) -> f64;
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
    #[inline(always)]
    fn drho_wall(&self, _: &Pair<D>) -> f64 {
        0.0
    }
}

/// Molteni & Colagrossi (2009): dρₐ/dt += δ h c₀ ∇²ρ, discretised as
/// 2 δ h c₀ Σ_b (m_b/ρ_b) ψₐ_b (rₐ_b · ∇ₐWₐ_b) / (rₐ_b² + η²),
/// with ψₐ_b = (ρₐ − ρ_b) − ρ₀ g · rₐ_b / c₀²: under gravity only the departure from the
/// hydrostatic density difference diffuses (Fourtakas et al. 2019), or the term would wear the
/// hydrostatic profile down.
///
/// A wall neighbour b enters with its density floored at `wall_floor`: ρ₀ with
/// `walls.diffusion_floor` (fixed wall particles whose density follows the continuity equation
/// and whose pressure is clamped at zero, p(ρ₀) = 0), else none (0). Where the fluid leaves such
/// a wall (a column draining down it) the wall's density stays low; the momentum equation sees
/// only the clamped pressure, but the diffusion sees the density itself. It draws the fluid's
/// density beside the wall down steadily, the fluid converges to make up for it, and the
/// particles there pack under tension into clumps whose acoustic frequency (about 3.5 c₀/h in
/// a 2 m column) outruns the step at cfl 0.7. Floored at the density of the pressure the wall
/// exerts, the wall draws nothing down, while its excess in an impact still diffuses.
#[derive(Clone, Copy, Debug)]
pub struct MolteniColagrossi<const D: usize> {
    /// 2 δ h c₀
    coef: f64,
    /// ρ₀ g / c₀²
    hydrostatic: Vector<D>,
    /// The least density a wall neighbour counts with.
    wall_floor: f64,
}

impl<const D: usize> MolteniColagrossi<D> {
    pub fn new(delta: f64, h: f64, c0: f64, rho0: f64, gravity: Vector<D>, wall_floor: f64) -> Self {
        Self {
            coef: 2.0 * delta * h * c0,
            hydrostatic: gravity * (rho0 / (c0 * c0)),
            wall_floor,
        }
    }

    /// D_ab with b's density `rho_b`.
    #[inline(always)]
    fn term(&self, p: &Pair<D>, rho_b: f64) -> f64 {
        let psi = p.a.rho - rho_b - self.hydrostatic.dot(&p.r_ab);
        self.coef * psi * p.r_dot_grad * p.inv_r2
    }
}

impl<const D: usize> DensityDiffusion<D> for MolteniColagrossi<D> {
    fn names(&self) -> Vec<&'static str> {
        vec!["density_diffusion"]
    }
    #[inline(always)]
    fn drho(&self, p: &Pair<D>) -> f64 {
        self.term(p, p.b.rho)
    }
    #[inline(always)]
    fn drho_wall(&self, p: &Pair<D>) -> f64 {
        self.term(p, p.b.rho.max(self.wall_floor))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::{Kernel, Smoothing};
    use crate::physics::{Side, eta2};

    #[test]
    fn approximates_delta_h_c0_times_the_laplacian() {
        // ρ = ρ₀ + y² on a lattice: ∇²ρ = 2
        let dx = 0.05;
        let h = 1.2 * dx;
        let k = Smoothing::<2>::new(h);
        let (delta, c0) = (0.1, 20.0);
        let term = MolteniColagrossi::<2>::new(delta, h, c0, 1000.0, Vector::zeros(), 0.0);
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
                let (a, b) = (Side::new(rho(0.0), 0.0), Side::new(rho_b, rho_b * dx * dx));
                let pair = Pair::new(r_ab, r2, k.grad_factor(r2.sqrt()), eta2(h), Vector::zeros(), a, b);
                sum += term.drho(&pair) * b.m * b.inv_rho;
            }
        }
        let expected = delta * h * c0 * 2.0;
        assert!((sum / expected - 1.0).abs() < 0.02, "{sum} vs {expected}");
    }

    #[test]
    fn leaves_the_hydrostatic_profile_alone() {
        // ρ = ρ₀ (1 − g y / c₀²) to first order: the corrected term vanishes pair by pair
        let (rho0, c0, g) = (1000.0, 20.0, 9.81);
        let term = MolteniColagrossi::<2>::new(0.1, 0.01, c0, rho0, Vector::<2>::new(0.0, -g), 0.0);
        let rho = |y: f64| rho0 * (1.0 - g * y / (c0 * c0));
        let r_ab = Vector::<2>::new(0.003, -0.007);
        let (a, b) = (Side::new(rho(0.0), 0.0), Side::new(rho(0.007), 0.01));
        let pair = Pair::new(r_ab, r_ab.norm_squared(), -100.0, eta2(0.01), Vector::zeros(), a, b);
        assert!(term.drho(&pair).abs() < 1e-12);
        let plain = MolteniColagrossi::<2>::new(0.1, 0.01, c0, rho0, Vector::zeros(), 0.0);
        assert!(plain.drho(&pair).abs() > 1e-6);
    }

    #[test]
    fn a_wall_counts_with_its_density_floored() {
        let r_ab = Vector::<2>::new(0.003, -0.007);
        let pair = |rho_b| {
            let (a, b) = (Side::new(1000.0, 0.0), Side::new(rho_b, 0.01));
            Pair::new(r_ab, r_ab.norm_squared(), -100.0, eta2(0.01), Vector::zeros(), a, b)
        };
        let term = |floor| MolteniColagrossi::<2>::new(0.1, 0.01, 20.0, 1000.0, Vector::zeros(), floor);
        // a wall the fluid has left (950) pulls the fluid down unfloored, not floored at ρ₀
        assert!(term(0.0).drho_wall(&pair(950.0)) < 0.0);
        assert_eq!(term(0.0).drho_wall(&pair(950.0)), term(0.0).drho(&pair(950.0)));
        assert_eq!(term(1000.0).drho_wall(&pair(950.0)), 0.0);
        // its excess diffuses either way, and fluid neighbours are never floored
        assert_eq!(term(1000.0).drho_wall(&pair(1010.0)), term(0.0).drho_wall(&pair(1010.0)));
        assert!(term(1000.0).drho(&pair(950.0)) < 0.0);
    }
}
