//! The particle fields in creation order, read one value at a time from where they are: the
//! outputs write a snapshot or `particles.csv` from them column by column, with no copy of the
//! whole state beside the run's own.

use crate::Fields;
use crate::particles::Particles;

/// Read access to particle `i`'s fields (in the source's own order).
pub trait FieldAccess {
    fn dimension(&self) -> usize;
    /// Component `k < dimension` of the position.
    fn position(&self, i: usize, k: usize) -> f64;
    /// Component `k < dimension` of the velocity.
    fn velocity(&self, i: usize, k: usize) -> f64;
    fn density(&self, i: usize) -> f64;
    fn pressure(&self, i: usize) -> f64;
    fn mass(&self, i: usize) -> f64;
    /// 0 fluid, 1 wall.
    fn kind(&self, i: usize) -> u8;
}

impl<const D: usize> FieldAccess for Particles<D> {
    fn dimension(&self) -> usize {
        D
    }
    fn position(&self, i: usize, k: usize) -> f64 {
        self.pos[i][k]
    }
    fn velocity(&self, i: usize, k: usize) -> f64 {
        self.vel[i][k]
    }
    fn density(&self, i: usize) -> f64 {
        self.rho[i]
    }
    fn pressure(&self, i: usize) -> f64 {
        self.p[i]
    }
    fn mass(&self, i: usize) -> f64 {
        self.mass[i]
    }
    fn kind(&self, i: usize) -> u8 {
        self.kind[i] as u8
    }
}

impl FieldAccess for Fields {
    fn dimension(&self) -> usize {
        self.dimension
    }
    fn position(&self, i: usize, k: usize) -> f64 {
        self.positions[i * self.dimension + k]
    }
    fn velocity(&self, i: usize, k: usize) -> f64 {
        self.velocities[i * self.dimension + k]
    }
    fn density(&self, i: usize) -> f64 {
        self.density[i]
    }
    fn pressure(&self, i: usize) -> f64 {
        self.pressure[i]
    }
    fn mass(&self, i: usize) -> f64 {
        self.mass[i]
    }
    fn kind(&self, i: usize) -> u8 {
        self.kind[i]
    }
}

enum Source<'a> {
    Borrowed(&'a dyn FieldAccess),
    Owned(Fields),
}

/// Particle fields in creation order: particle `j` is the source's `order[j]`.
pub struct Ordered<'a> {
    source: Source<'a>,
    order: Vec<usize>,
}

impl<'a> Ordered<'a> {
    /// The fields of `source`, whose particle `order[j]` is the `j`-th created.
    pub fn new(source: &'a dyn FieldAccess, order: Vec<usize>) -> Self {
        Self {
            source: Source::Borrowed(source),
            order,
        }
    }

    /// Fields already in creation order.
    pub fn of(fields: Fields) -> Self {
        let order = (0..fields.density.len()).collect();
        Self {
            source: Source::Owned(fields),
            order,
        }
    }

    fn source(&self) -> &dyn FieldAccess {
        match &self.source {
            Source::Borrowed(s) => *s,
            Source::Owned(f) => f,
        }
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.order.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.order.is_empty()
    }

    pub fn dimension(&self) -> usize {
        self.source().dimension()
    }

    /// Component `k` of particle `j`'s position, 0 for `k` past the dimension (z in 2D).
    pub fn position(&self, j: usize, k: usize) -> f64 {
        let s = self.source();
        if k < s.dimension() { s.position(self.order[j], k) } else { 0.0 }
    }

    /// Component `k` of particle `j`'s velocity, 0 for `k` past the dimension.
    pub fn velocity(&self, j: usize, k: usize) -> f64 {
        let s = self.source();
        if k < s.dimension() { s.velocity(self.order[j], k) } else { 0.0 }
    }

    pub fn density(&self, j: usize) -> f64 {
        self.source().density(self.order[j])
    }

    pub fn pressure(&self, j: usize) -> f64 {
        self.source().pressure(self.order[j])
    }

    pub fn mass(&self, j: usize) -> f64 {
        self.source().mass(self.order[j])
    }

    pub fn kind(&self, j: usize) -> u8 {
        self.source().kind(self.order[j])
    }

    /// A copy of every field, as [`Fields`].
    pub fn fields(&self) -> Fields {
        let (n, d) = (self.len(), self.dimension());
        let rows = |value: &dyn Fn(usize, usize) -> f64| {
            let mut v = Vec::with_capacity(n * d);
            v.extend((0..n).flat_map(|j| (0..d).map(move |k| value(j, k))));
            v
        };
        Fields {
            dimension: d,
            positions: rows(&|j, k| self.position(j, k)),
            velocities: rows(&|j, k| self.velocity(j, k)),
            density: (0..n).map(|j| self.density(j)).collect(),
            pressure: (0..n).map(|j| self.pressure(j)).collect(),
            mass: (0..n).map(|j| self.mass(j)).collect(),
            kind: (0..n).map(|j| self.kind(j)).collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::particles::{Kind, NO_PLANE, Vector};

    #[test]
    fn particles_read_in_creation_order_are_their_fields() {
        let mut p = Particles::<2>::default();
        for i in 0..4 {
            let x = i as f64;
            let kind = if i < 3 { Kind::Fluid } else { Kind::Wall };
            p.push(
                kind,
                Vector::<2>::new(x, -x),
                Vector::<2>::new(2.0 * x, 1.0),
                1000.0 + x,
                0.5 + x,
                NO_PLANE,
            );
            p.p[i] = 10.0 * x;
        }
        let order = vec![2, 0, 3, 1];
        let o = Ordered::new(&p, order.clone());
        let f = o.fields();
        assert_eq!(f.positions, [2.0, -2.0, 0.0, 0.0, 3.0, -3.0, 1.0, -1.0]);
        assert_eq!(f.kind, [0, 0, 1, 0]);
        assert_eq!(f.pressure, order.iter().map(|&i| 10.0 * i as f64).collect::<Vec<_>>());
        assert_eq!(o.position(0, 2), 0.0, "z is zero in 2D");
        let again = Ordered::of(f.clone());
        assert_eq!(again.fields(), f);
        assert_eq!((again.velocity(3, 0), again.mass(2), again.density(1)), (2.0, 3.5, 1000.0));
    }
}
