//! The loads of the fluid on the boundaries: the force on a boundary is the sum of the forces
//! its wall particles take from the fluid, each the opposite of a pair force that a fluid
//! particle feels (Newton's third law), F = −Σ_b Σ_a mₐ m_b K_ab, split into its pressure part
//! Σ mₐ m_b (pₐ/ρₐ² + p_b/ρ_b²) ∇ₐWₐ_b and the rest (viscosity, dissipation); the backstop's
//! repulsion of a fluid particle, where it acts, counts in the total. The moment about a point
//! c is Σ (x_b − c) × F_b, with the backstop's taken at the fluid particle.
//!
//! The sums run in the order of the particles' ids, so that a probe's values are the same bits
//! on any thread and process count.

use crate::particles::{Particles, Vector};
use crate::physics::rates::WallPairForce;

/// One force on a boundary: which boundary and wall plane take it, from which fluid particle
/// (the sums' order), where it acts, its total and its pressure part.
#[derive(Clone, Copy, Debug)]
struct Load<const D: usize> {
    order: (u32, u32),
    boundary: usize,
    plane: u32,
    at: Vector<D>,
    total: Vector<D>,
    pressure: Vector<D>,
}

/// The forces of the fluid on the boundaries at one time, in the order of their ids.
#[derive(Clone, Debug, Default)]
pub struct Loads<const D: usize> {
    list: Vec<Load<D>>,
}

/// What a force probe weighs: a boundary, or one wall plane (a container's face) of it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Target<const D: usize> {
    pub boundary: usize,
    pub plane: Option<u32>,
    pub about: Vector<D>,
}

impl<const D: usize> Loads<D> {
    /// The loads of the wall-pair forces `pairs` on `particles` (wall particle b belongs to
    /// boundary `owner[plane[b]]`) and of the backstop's pushes, (fluid particle, boundary,
    /// plane if a container's face, acceleration of the fluid particle).
    pub fn new(particles: &Particles<D>, pairs: &[WallPairForce<D>], owner: &[usize], pushes: &[(usize, usize, u32, Vector<D>)]) -> Self {
        let id = &particles.id;
        let mut list: Vec<Load<D>> = pairs
            .iter()
            .map(|f| {
                let plane = particles.plane[f.wall];
                Load {
                    order: (id[f.fluid], id[f.wall]),
                    boundary: owner[plane as usize],
                    plane,
                    at: particles.pos[f.wall],
                    total: f.total,
                    pressure: f.pressure,
                }
            })
            .chain(pushes.iter().map(|&(a, boundary, plane, acc)| Load {
                order: (id[a], u32::MAX),
                boundary,
                plane,
                at: particles.pos[a],
                total: -acc * particles.mass[a],
                pressure: Vector::zeros(),
            }))
            .collect();
        list.sort_by_key(|l| (l.order, l.boundary, l.plane));
        Self { list }
    }

    /// No force, no moment.
    pub fn none() -> (Vector<D>, Vector<D>, Vector<D>, Vec<f64>) {
        (
            Vector::zeros(),
            Vector::zeros(),
            Vector::zeros(),
            vec![0.0; if D == 3 { 3 } else { 1 }],
        )
    }

    /// The force, its pressure part, its viscous part and the moment on `target`.
    pub fn on(&self, target: &Target<D>) -> (Vector<D>, Vector<D>, Vector<D>, Vec<f64>) {
        let (mut total, mut pressure, mut viscous, mut moment) = Self::none();
        for l in self
            .list
            .iter()
            .filter(|l| l.boundary == target.boundary && target.plane.is_none_or(|p| p == l.plane))
        {
            total += l.total;
            pressure += l.pressure;
            if l.order.1 != u32::MAX {
                viscous += l.total - l.pressure;
            }
            for (m, c) in moment.iter_mut().zip(cross(&(l.at - target.about), &l.total)) {
                *m += c;
            }
        }
        (total, pressure, viscous, moment)
    }
}

/// r × f: its z component in 2D, the vector in 3D.
fn cross<const D: usize>(r: &Vector<D>, f: &Vector<D>) -> Vec<f64> {
    if D == 3 {
        vec![r[1] * f[2] - r[2] * f[1], r[2] * f[0] - r[0] * f[2], r[0] * f[1] - r[1] * f[0]]
    } else {
        vec![r[0] * f[1] - r[1] * f[0]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::particles::{Kind, NO_PLANE};

    #[test]
    fn a_load_sums_its_boundary_and_face_in_id_order_with_its_moment() {
        let mut p = Particles::<2>::default();
        p.push(Kind::Fluid, Vector::<2>::new(0.0, 1.0), Vector::zeros(), 1000.0, 2.0, NO_PLANE);
        p.push(Kind::Wall, Vector::<2>::new(1.0, 0.0), Vector::zeros(), 1000.0, 2.0, 0);
        p.push(Kind::Wall, Vector::<2>::new(2.0, 0.0), Vector::zeros(), 1000.0, 2.0, 1);
        let force = |wall, total: [f64; 2], pressure: [f64; 2]| WallPairForce {
            fluid: 0,
            wall,
            total: Vector::<2>::from(total),
            pressure: Vector::<2>::from(pressure),
        };
        let pairs = [force(1, [0.0, -3.0], [0.0, -2.0]), force(2, [1.0, -1.0], [0.0, -1.0])];
        // planes 0 and 1 both of boundary 0; a backstop push of acceleration (0, 0.5) on plane 0
        let loads = Loads::new(&p, &pairs, &[0, 0], &[(0, 0, 0, Vector::<2>::new(0.0, 0.5))]);
        let whole = Target {
            boundary: 0,
            plane: None,
            about: Vector::<2>::zeros(),
        };
        let (f, fp, fv, m) = loads.on(&whole);
        assert_eq!(f, Vector::<2>::new(1.0, -5.0));
        assert_eq!(fp, Vector::<2>::new(0.0, -3.0));
        assert_eq!(fv, Vector::<2>::new(1.0, -1.0));
        // (1,0)×(0,−3) + (2,0)×(1,−1) + (0,1)×(0,−1) = −3 − 2 + 0
        assert_eq!(m, vec![-5.0]);
        let (f, ..) = loads.on(&Target { plane: Some(1), ..whole });
        assert_eq!(f, Vector::<2>::new(1.0, -1.0));
        assert_eq!(loads.on(&Target { boundary: 1, ..whole }).0, Vector::<2>::zeros());
    }
}
