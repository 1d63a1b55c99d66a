//! The physics terms, one file each, and the pair loop that sums them.

pub mod diffusion;
pub mod eos;
pub mod rates;
pub mod viscosity;
pub mod walls;

use crate::particles::Vector;

/// What a pair term sees of particle a and its neighbour b.
#[derive(Clone, Copy, Debug)]
pub struct Pair<const D: usize> {
    /// xₐ − x_b (minimum image).
    pub r_ab: Vector<D>,
    /// |r_ab|².
    pub r2: f64,
    /// ∇ₐWₐ_b.
    pub grad: Vector<D>,
    /// vₐ − v_b.
    pub v_ab: Vector<D>,
    pub rho_a: f64,
    pub rho_b: f64,
    pub m_b: f64,
}
