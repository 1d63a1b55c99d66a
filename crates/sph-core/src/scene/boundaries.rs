//! Boundaries as built objects: a shape, which side of it holds the fluid, the velocity the
//! fluid sees and the motion of the wall particles (geometry, wall model and motion are three
//! independent things; the wall model is chosen in [`super::build`]).
//!
//! A container is a box whose listed faces carry walls, the fluid inside; its wall material is
//! the slab of thickness `depth` behind each walled face (corners included). A model (a mesh or
//! a polygon) can be a container too: its wall material is what lies outside its surface within
//! `depth` of it along every axis (the points x whose cube |y − x|∞ ≤ depth meets the surface,
//! as a box's slabs and corners are). A solid is an obstacle: its wall material is the shape
//! itself to `depth` under its surface, the fluid outside.

use std::f64::consts::PI;

use super::shapes::{Shape, face_points, lattice_numbers, lattice_over, lattice_point};
use crate::config::{self, FACES};
use crate::particles::Vector;
use crate::physics::walls::Plane;

/// A prescribed displacement s(t) of a wall from its initial place.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Motion<const D: usize> {
    /// s = A sin(ωt).
    Oscillate { amplitude: Vector<D>, omega: f64 },
    /// s = v t.
    Translate { velocity: Vector<D> },
}

impl<const D: usize> Motion<D> {
    /// s(t).
    pub fn displacement(&self, t: f64) -> Vector<D> {
        match *self {
            Self::Oscillate { amplitude, omega } => amplitude * (omega * t).sin(),
            Self::Translate { velocity } => velocity * t,
        }
    }

    /// The direction the wall moves along (not normalised).
    pub fn direction(&self) -> Vector<D> {
        match *self {
            Self::Oscillate { amplitude, .. } => amplitude,
            Self::Translate { velocity } => velocity,
        }
    }

    /// ds/dt.
    pub fn velocity(&self, t: f64) -> Vector<D> {
        match *self {
            Self::Oscillate { amplitude, omega } => amplitude * (omega * (omega * t).cos()),
            Self::Translate { velocity } => velocity,
        }
    }
}

impl<const D: usize> crate::physics::walls::Displacement<D> for Motion<D> {
    fn displacement(&self, t: f64) -> Vector<D> {
        Motion::displacement(self, t)
    }
}

/// A walled face of a container: its axis and whether it is the box's upper face on it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Face {
    pub axis: usize,
    pub upper: bool,
}

/// The plane a wall particle stands for: a container's face (its index among the walled
/// faces), or the tangent plane of a solid's surface at the point nearest it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WallPlane<const D: usize> {
    Face(usize),
    Tangent(Plane<D>),
}

/// A boundary's surface as the backstop sees it: a solid's, or a model container's turned
/// inside out (its fluid inside), so that the distance is positive on the fluid's side.
#[derive(Clone, Debug)]
pub struct WallSurface<const D: usize> {
    pub shape: Shape<D>,
    pub inside_out: bool,
    /// How far the distance is exact (the wall thickness; the backstop acts much nearer).
    pub reach: f64,
}

impl<const D: usize> WallSurface<D> {
    /// The surface of a boundary whose walls are not a box's flat faces.
    pub fn of(b: &Boundary<D>) -> Option<Self> {
        (!b.flat()).then(|| Self {
            shape: b.shape.clone(),
            inside_out: !b.solid(),
            reach: b.depth,
        })
    }

    fn sign(&self) -> f64 {
        if self.inside_out { -1.0 } else { 1.0 }
    }
}

impl<const D: usize> crate::physics::walls::Surface<D> for WallSurface<D> {
    fn distance(&self, x: &Vector<D>) -> f64 {
        self.sign() * self.shape.distance_within(x, self.reach)
    }

    fn outward(&self, x: &Vector<D>) -> Vector<D> {
        self.shape.nearest(x).0 * self.sign()
    }
}

/// A boundary of the scene.
#[derive(Clone, Debug)]
pub struct Boundary<const D: usize> {
    pub name: String,
    pub shape: Shape<D>,
    /// An obstacle (fluid outside), not a container (fluid inside).
    pub solid: bool,
    /// A box container's walled faces in the order the case lists them; empty for a solid or
    /// a model.
    pub faces: Vec<Face>,
    /// The velocity the fluid sees at a wall whose particles stay (zero at rest).
    pub velocity: Vector<D>,
    pub motion: Option<Motion<D>>,
    /// Thickness of the wall material (m).
    pub depth: f64,
    /// The domain's periodic axes.
    pub periodic: [bool; D],
}

fn vector<const D: usize>(v: &[f64]) -> Vector<D> {
    Vector::<D>::from_iterator(v.iter().copied())
}

impl<const D: usize> Boundary<D> {
    /// The boundary a checked case table describes, of `shape`, its wall material `depth`
    /// thick.
    pub fn new(name: &str, table: &config::Boundary, shape: Shape<D>, depth: f64, periodic: [bool; D]) -> Self {
        let faces = match (&table.faces, table.solid) {
            _ if !matches!(shape, Shape::Box { .. }) => Vec::new(),
            (_, true) => Vec::new(),
            (Some(names), false) => names.iter().map(|n| face(FACES.iter().position(|f| f == n).unwrap_or(0))).collect(),
            (None, false) => (0..2 * D).map(face).collect(),
        };
        let motion = table.motion.as_ref().map(|m| match m {
            config::Motion::Oscillate { amplitude, period } => Motion::Oscillate {
                amplitude: vector(amplitude),
                omega: 2.0 * PI / period,
            },
            config::Motion::Translate { velocity } => Motion::Translate {
                velocity: vector(velocity),
            },
        });
        Self {
            name: name.to_string(),
            shape,
            solid: table.solid,
            faces,
            velocity: table.velocity.as_deref().map_or_else(Vector::zeros, vector),
            motion,
            depth,
            periodic,
        }
    }

    /// Whether this is an obstacle (walls all round, fluid outside).
    pub fn solid(&self) -> bool {
        self.solid
    }

    /// Whether this is a container with the fluid inside a model's surface.
    pub fn model_container(&self) -> bool {
        !self.solid && self.faces.is_empty()
    }

    /// Whether its walls are flat faces of a box (a box container's).
    pub fn flat(&self) -> bool {
        !self.faces.is_empty()
    }

    /// The velocity of the wall at time `t`: its motion's, else the sliding velocity.
    pub fn velocity_at(&self, t: f64) -> Vector<D> {
        self.motion.map_or(self.velocity, |m| m.velocity(t))
    }

    /// Whether the wall neither moves nor slides.
    pub fn at_rest(&self) -> bool {
        self.motion.is_none() && self.velocity == Vector::<D>::zeros()
    }

    /// The box of a container.
    fn corners(&self) -> (Vector<D>, Vector<D>) {
        self.shape.bounds()
    }

    /// The plane of a container's face, its normal into the fluid, moving with the wall's
    /// velocity at t = 0.
    pub fn face_plane(&self, f: Face) -> Plane<D> {
        let (lo, hi) = self.corners();
        let mut point = lo;
        let mut normal = Vector::<D>::zeros();
        if f.upper {
            point[f.axis] = hi[f.axis];
            normal[f.axis] = -1.0;
        } else {
            normal[f.axis] = 1.0;
        }
        Plane {
            point,
            normal,
            velocity: self.velocity_at(0.0),
        }
    }

    /// The planes of the walled faces, in order.
    pub fn planes(&self) -> Vec<Plane<D>> {
        self.faces.iter().map(|&f| self.face_plane(f)).collect()
    }

    /// The distance of `x` from the wall surface at time 0, positive on the fluid side.
    /// (Exact within twice the wall thickness of the surface, at least that far beyond.)
    pub fn clearance(&self, x: &Vector<D>) -> f64 {
        self.clearance_within(x, 2.0 * self.depth)
    }

    /// [`Self::clearance`], exact within `r` of a solid's or a model's surface, at least r
    /// beyond.
    pub fn clearance_within(&self, x: &Vector<D>, r: f64) -> f64 {
        if self.solid() {
            self.shape.distance_within(x, r)
        } else if self.model_container() {
            -self.shape.distance_within(x, r)
        } else {
            // each face plane's distance (x − point) · normal, without building the planes
            let (lo, hi) = self.corners();
            self.faces
                .iter()
                .map(|f| if f.upper { hi[f.axis] - x[f.axis] } else { x[f.axis] - lo[f.axis] })
                .fold(f64::INFINITY, f64::min)
        }
    }

    /// A container's box widened by the wall thickness behind each walled face.
    fn walled_box(&self) -> (Vector<D>, Vector<D>) {
        let (mut lo, mut hi) = self.corners();
        for f in &self.faces {
            if f.upper {
                hi[f.axis] += self.depth;
            } else {
                lo[f.axis] -= self.depth;
            }
        }
        (lo, hi)
    }

    /// The wall surfaces (at time 0) that `x` lies within `tol` of, on either side and within
    /// their extent (a container's faces, a solid's surface): for each the point nearest `x` and
    /// the normal into the fluid there.
    pub fn surfaces_near(&self, x: &Vector<D>, tol: f64) -> Vec<(Vector<D>, Vector<D>)> {
        if !self.flat() {
            let (normal, on) = self.shape.nearest(x);
            let into_fluid = if self.solid { normal } else { -normal };
            return if self.shape.distance(x).abs() <= tol {
                vec![(on, into_fluid)]
            } else {
                Vec::new()
            };
        }
        let ((lo, hi), (wlo, whi)) = (self.corners(), self.walled_box());
        self.faces
            .iter()
            .filter_map(|f| {
                let at = if f.upper { hi[f.axis] } else { lo[f.axis] };
                let across = (0..D).all(|k| k == f.axis || self.periodic[k] || (x[k] >= wlo[k] && x[k] <= whi[k]));
                let mut on = *x;
                on[f.axis] = at;
                ((x[f.axis] - at).abs() <= tol && across).then_some((on, self.face_plane(*f).normal))
            })
            .collect()
    }

    /// How deep `x` lies in the wall material at time `t`, if it does (for a model, within
    /// twice the wall thickness of its surface: a particle that passes its surface is found
    /// there).
    pub fn depth_inside(&self, x: &Vector<D>, t: f64) -> Option<f64> {
        let x = self.motion.map_or(*x, |m| x - m.displacement(t));
        let depth = match (&self.shape, self.solid) {
            (Shape::Mesh(m), true) => -m.distance_near(&x, 2.0 * self.depth)?,
            (Shape::Mesh(m), false) => m.distance_near(&x, 2.0 * self.depth)?,
            _ => -self.clearance(&x),
        };
        if depth <= 0.0 {
            return None;
        }
        if self.solid() {
            return Some(depth);
        }
        if let (true, Shape::Mesh(m)) = (self.model_container(), &self.shape) {
            return m.cube_meets_surface(&x, self.depth).then_some(depth);
        }
        let (lo, hi) = self.walled_box();
        (0..D)
            .all(|k| self.periodic[k] || (x[k] >= lo[k] && x[k] <= hi[k]))
            .then_some(depth)
    }

    /// The wall particles on the lattice of spacing `dx` (a container's anchored `depth` below
    /// its box's lower corner along each non-periodic axis, a solid's at `origin`), each with
    /// the plane of the wall it stands for: the face it lies furthest behind, or the tangent
    /// plane of the solid's surface nearest it.
    pub fn wall_particles(&self, dx: f64, origin: &Vector<D>) -> Vec<(Vector<D>, WallPlane<D>)> {
        let velocity = self.velocity_at(0.0);
        if self.solid() {
            let (lo, hi) = self.shape.bounds();
            return lattice_over(&lo, &hi, dx, origin)
                .filter_map(|x| {
                    let (d, normal, point) = self.shape.nearest_near(&x, 2.0 * self.depth)?;
                    (d < 0.0 && d >= -self.depth).then_some((x, WallPlane::Tangent(Plane { point, normal, velocity })))
                })
                .collect();
        }
        if let (true, Shape::Mesh(m)) = (self.model_container(), &self.shape) {
            // the lattice anchored `depth` below the model's lowest corner, as a box's
            let (lo, hi) = m.bounds();
            let (a, b) = (lo.add_scalar(-self.depth), hi.add_scalar(self.depth));
            return lattice_over(&a, &b, dx, &a)
                // a point whose cube meets the surface lies within depth √D < 2 depth of it
                .filter(|x| m.cube_meets_surface(x, self.depth))
                .filter_map(|x| {
                    let (d, normal, point) = m.nearest_near(&x, 2.0 * self.depth)?;
                    let plane = Plane {
                        point,
                        normal: -normal,
                        velocity,
                    };
                    (d > 0.0).then_some((x, WallPlane::Tangent(plane)))
                })
                .collect();
        }
        let (lo, hi) = self.corners();
        let (mut a, mut b) = (lo, hi);
        for k in (0..D).filter(|&k| !self.periodic[k]) {
            a[k] -= self.depth;
            b[k] += self.depth;
        }
        let (wlo, whi) = self.walled_box();
        let planes = self.planes();
        let counts: [usize; D] = std::array::from_fn(|k| ((b[k] - a[k]) / dx).round() as usize);
        // only the lattice behind each walled face, with a cell to spare, is looked at: the
        // box's inside holds no wall particle
        let behind = (self.depth / dx).ceil() as usize + 2;
        let mut numbers: Vec<usize> = self
            .faces
            .iter()
            .flat_map(|f| {
                let (mut first, mut end) = ([0; D], counts);
                if f.upper {
                    first[f.axis] = counts[f.axis].saturating_sub(behind);
                } else {
                    end[f.axis] = behind.min(counts[f.axis]);
                }
                lattice_numbers(counts, first, end)
            })
            .collect();
        numbers.sort_unstable();
        numbers.dedup();
        numbers
            .into_iter()
            .map(|idx| lattice_point(&a, counts, dx, idx))
            .filter(|x| (0..D).all(|k| x[k] >= wlo[k] && x[k] <= whi[k]))
            .filter_map(|x| {
                let (k, d) = planes
                    .iter()
                    .enumerate()
                    .map(|(k, p)| (k, p.distance(&x)))
                    .min_by(|a, b| a.1.total_cmp(&b.1))?;
                (d < 0.0).then_some((x, WallPlane::Face(k)))
            })
            .collect()
    }

    /// About how many wall particles of spacing `dx` [`Self::wall_particles`] makes: a
    /// container's slab `depth` thick behind each walled face, a solid's shell `depth` thick
    /// under its bounding box's surface (at most the whole box).
    pub fn wall_estimate(&self, dx: f64) -> f64 {
        let (lo, hi) = self.corners();
        let side = |k: usize| hi[k] - lo[k] + if self.solid() || self.periodic[k] { 0.0 } else { 2.0 * self.depth };
        let slab = |axis: usize| (0..D).map(|k| if k == axis { self.depth } else { side(k) }).product::<f64>();
        let volume = if !self.flat() {
            let whole: f64 = (0..D).map(side).product();
            whole.min((0..D).map(|k| 2.0 * slab(k)).sum())
        } else {
            self.faces.iter().map(|f| slab(f.axis)).sum()
        };
        volume / dx.powi(D as i32)
    }

    /// Points on the wall surface `step` apart (the Lennard-Jones wall points): on each walled
    /// face of a container, spanning its box, or spread over a solid's surface.
    pub fn surface_points(&self, step: f64) -> Vec<Vector<D>> {
        if !self.flat() {
            return self.shape.surface_points(step);
        }
        let (lo, hi) = self.corners();
        self.faces
            .iter()
            .flat_map(|f| face_points(lo, hi, f.axis, if f.upper { hi[f.axis] } else { lo[f.axis] }, step))
            .collect()
    }
}

/// Whether a container among `boundaries` has a walled face across `axis` within `tol` of the
/// coordinate `at`, its upper face on that axis if `upper`.
pub fn walled_at<const D: usize>(boundaries: &[Boundary<D>], axis: usize, at: f64, upper: bool, tol: f64) -> bool {
    boundaries.iter().any(|b| match &b.shape {
        Shape::Mesh(m) if b.model_container() => m.has_flat_face(axis, at, upper, tol),
        _ => b
            .faces
            .iter()
            .any(|f| f.axis == axis && f.upper == upper && (b.face_plane(*f).point[axis] - at).abs() < tol),
    })
}

fn face(i: usize) -> Face {
    Face {
        axis: i / 2,
        upper: i % 2 == 1,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tank() -> Boundary<2> {
        let table: config::Boundary =
            toml::from_str("shape = \"box\"\nmin = [0.0, 0.0]\nmax = [4.0, 2.0]\nfaces = [\"-y\", \"-x\", \"+x\"]").unwrap();
        Boundary::new("tank", &table, Shape::from_keys(&table.shape).expect("a box"), 0.75, [false; 2])
    }

    #[test]
    fn a_tank_open_at_the_top_has_walls_below_and_beside_without_overlap() {
        let t = tank();
        let walls = t.wall_particles(0.25, &Vector::zeros());
        // floor: (16 + 2·3) columns × 3 layers; side walls: 3 layers × 8 rows
        assert_eq!(walls.len(), 22 * 3 + 2 * 3 * 8);
        let planes = t.planes();
        for (x, plane) in &walls {
            assert!(x[0] < 0.0 || x[0] > 4.0 || x[1] < 0.0, "{x:?} inside the tank");
            let WallPlane::Face(k) = plane else {
                panic!("a container's particles stand for its faces")
            };
            assert!(planes[*k].distance(x) < 0.0 && x[1] < 2.0);
            assert!(t.depth_inside(x, 0.0).is_some());
        }
        assert!(t.depth_inside(&Vector::<2>::new(1.0, 1.0), 0.0).is_none());
        // over the top of the side wall, outside the wall material
        assert!(t.depth_inside(&Vector::<2>::new(-0.1, 2.5), 0.0).is_none());
        assert_eq!(t.surface_points(0.5).len(), 8 + 2 * 4);
    }

    #[test]
    fn an_obstacle_has_a_shell_of_wall_particles_and_moves_with_its_motion() {
        let table: config::Boundary = toml::from_str(
            "shape = \"sphere\"\ncentre = [1.0, 1.0]\nradius = 0.5\nsolid = true\nmotion = { kind = \"translate\", velocity = [1.0, 0.0] }",
        )
        .unwrap();
        let b = Boundary::<2>::new("disc", &table, Shape::from_keys(&table.shape).expect("a disc"), 0.2, [false; 2]);
        let walls = b.wall_particles(0.05, &Vector::zeros());
        assert!(!walls.is_empty());
        for (x, plane) in &walls {
            let WallPlane::Tangent(plane) = plane else {
                panic!("a solid's particles stand for tangent planes")
            };
            let r = (x - Vector::<2>::new(1.0, 1.0)).norm();
            assert!((0.3..0.5).contains(&r), "{r}");
            assert!(plane.distance(x) < 0.0 && plane.velocity == Vector::<2>::new(1.0, 0.0));
        }
        assert!(b.depth_inside(&Vector::<2>::new(1.2, 1.0), 0.0).is_some());
        assert!(b.depth_inside(&Vector::<2>::new(1.2, 1.0), 1.0).is_none());
        assert!(b.depth_inside(&Vector::<2>::new(2.2, 1.0), 1.0).is_some());
    }
}
