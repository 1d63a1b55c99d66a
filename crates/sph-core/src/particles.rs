//! Particle storage: one array per field (struct of arrays).

use nalgebra::SVector;

/// A point or vector in `D` dimensions.
pub type Vector<const D: usize> = SVector<f64, D>;

/// What a particle is. The numeric values are those exported (`kind` in outputs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Kind {
    /// A fluid particle, integrated in time.
    Fluid = 0,
    /// A fixed (or prescribed-motion) wall particle; its density follows the continuity equation.
    Wall = 1,
    /// A mirror image of a fluid particle across a wall plane, rebuilt at every evaluation.
    Mirror = 2,
}

/// No wall plane: the `plane` entry of a fluid particle.
pub const NO_PLANE: u32 = u32::MAX;

/// The particles of a scene, fluid first, then wall particles, then mirror particles.
#[derive(Clone, Debug, Default)]
pub struct Particles<const D: usize> {
    pub pos: Vec<Vector<D>>,
    pub vel: Vec<Vector<D>>,
    pub rho: Vec<f64>,
    pub p: Vec<f64>,
    pub mass: Vec<f64>,
    pub kind: Vec<Kind>,
    /// For wall and mirror particles: the index of their wall plane; `NO_PLANE` otherwise.
    pub plane: Vec<u32>,
    /// For mirror particles: the fluid particle they mirror; for the others: their own index
    /// at creation, which stays with the particle when the arrays are reordered.
    pub id: Vec<u32>,
    /// For fluid particles, with the quadratic no-slip model: what the viscous term needs of
    /// each, set before each evaluation of the rates (not part of the state).
    pub wall_fit: Vec<crate::physics::quadratic_wall::WallFit<D>>,
}

impl<const D: usize> Particles<D> {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Appends one particle at rest-state density `rho` (pressure zero).
    pub fn push(&mut self, kind: Kind, pos: Vector<D>, vel: Vector<D>, rho: f64, mass: f64, plane: u32) {
        self.id.push(self.pos.len() as u32);
        self.pos.push(pos);
        self.vel.push(vel);
        self.rho.push(rho);
        self.p.push(0.0);
        self.mass.push(mass);
        self.kind.push(kind);
        self.plane.push(plane);
    }

    /// Frees the arrays' room beyond their particles (grown by doubling, they may hold twice).
    pub fn shrink_to_fit(&mut self) {
        self.pos.shrink_to_fit();
        self.vel.shrink_to_fit();
        self.rho.shrink_to_fit();
        self.p.shrink_to_fit();
        self.mass.shrink_to_fit();
        self.kind.shrink_to_fit();
        self.plane.shrink_to_fit();
        self.id.shrink_to_fit();
    }

    /// Drops every particle from index `n` on.
    pub fn truncate(&mut self, n: usize) {
        self.pos.truncate(n);
        self.vel.truncate(n);
        self.rho.truncate(n);
        self.p.truncate(n);
        self.mass.truncate(n);
        self.kind.truncate(n);
        self.plane.truncate(n);
        self.id.truncate(n);
    }

    /// Reorders the particles in `range` so that the one at `order[k]` moves to `range.start + k`.
    pub fn permute(&mut self, start: usize, order: &[usize]) {
        permute(&mut self.pos, start, order);
        permute(&mut self.vel, start, order);
        permute(&mut self.rho, start, order);
        permute(&mut self.p, start, order);
        permute(&mut self.mass, start, order);
        permute(&mut self.kind, start, order);
        permute(&mut self.plane, start, order);
        permute(&mut self.id, start, order);
    }
}

/// Moves `v[order[k]]` to `v[start + k]`, as [`Particles::permute`] does with each field.
pub fn permute<T: Copy>(v: &mut [T], start: usize, order: &[usize]) {
    let moved: Vec<T> = order.iter().map(|&i| v[i]).collect();
    v[start..start + order.len()].copy_from_slice(&moved);
}
