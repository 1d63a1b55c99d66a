//! The computational box: bounds and periodic axes.

use crate::particles::Vector;

/// An axis-aligned box `[lo, hi]`, periodic along the axes flagged in `periodic`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Domain<const D: usize> {
    pub lo: Vector<D>,
    pub hi: Vector<D>,
    pub periodic: [bool; D],
}

impl<const D: usize> Domain<D> {
    /// The box's edge lengths.
    pub fn lengths(&self) -> Vector<D> {
        self.hi - self.lo
    }

    /// `a − b`, by the minimum-image convention along periodic axes.
    #[inline]
    pub fn displacement(&self, a: &Vector<D>, b: &Vector<D>) -> Vector<D> {
        let mut d = a - b;
        for k in 0..D {
            if self.periodic[k] {
                let l = self.hi[k] - self.lo[k];
                if d[k] > 0.5 * l {
                    d[k] -= l;
                } else if d[k] < -0.5 * l {
                    d[k] += l;
                }
            }
        }
        d
    }

    /// Brings a position back into the box along periodic axes.
    #[inline]
    pub fn wrap(&self, x: &mut Vector<D>) {
        for k in 0..D {
            if self.periodic[k] {
                let l = self.hi[k] - self.lo[k];
                x[k] = self.lo[k] + (x[k] - self.lo[k]).rem_euclid(l);
                if x[k] >= self.hi[k] {
                    x[k] = self.lo[k];
                }
            }
        }
    }
}
