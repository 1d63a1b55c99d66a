//! Shapes of blocks and boundaries: small pure geometry with a signed distance, the nearest
//! surface point and points spread over the surface.
//!
//! The signed distance φ(x) is negative inside, positive outside and exact (the Euclidean
//! distance to the surface): for a box with centre c and half-widths w, q = |x − c| − w,
//! φ = |max(q, 0)| + min(maxₖ qₖ, 0); for a sphere φ = |x − c| − R; for a cylinder the box
//! formula in the two coordinates (radial |x⊥| − R, axial |xₐ − cₐ| − L/2); for a model (a
//! mesh, a polygon) the distance to its nearest face, signed by its pseudonormal
//! ([`super::mesh`]).

use std::f64::consts::PI;
use std::sync::Arc;

use super::mesh::Mesh;
use crate::config::{ShapeKeys, ShapeKind, axis_index};
use crate::particles::Vector;

/// A shape in `D` dimensions.
#[derive(Clone, Debug)]
pub enum Shape<const D: usize> {
    Box {
        lo: Vector<D>,
        hi: Vector<D>,
    },
    Sphere {
        centre: Vector<D>,
        radius: f64,
    },
    Cylinder {
        centre: Vector<D>,
        radius: f64,
        axis: usize,
        half_length: f64,
    },
    /// A closed surface: triangles in 3D, an outline in 2D.
    Mesh(Arc<Mesh<D>>),
}

fn vector<const D: usize>(v: &Option<Vec<f64>>) -> Vector<D> {
    v.as_ref()
        .map_or_else(Vector::zeros, |v| Vector::<D>::from_iterator(v.iter().copied()))
}

fn unit<const D: usize>(k: usize) -> Vector<D> {
    let mut e = Vector::<D>::zeros();
    e[k] = 1.0;
    e
}

/// The box formula in (q₁, …): the signed distance from per-axis excesses.
fn combine(q: &[f64]) -> f64 {
    let outside: f64 = q.iter().map(|x| x.max(0.0).powi(2)).sum::<f64>().sqrt();
    outside + q.iter().copied().fold(f64::NEG_INFINITY, f64::max).min(0.0)
}

impl<const D: usize> Shape<D> {
    /// The shape of checked keys made from numbers; `None` for a model, which is read
    /// ([`super::models::load`]).
    pub fn from_keys(keys: &ShapeKeys) -> Option<Self> {
        Some(match keys.shape {
            ShapeKind::Mesh | ShapeKind::Polygon => return None,
            ShapeKind::Box => Self::Box {
                lo: vector(&keys.min),
                hi: vector(&keys.max),
            },
            ShapeKind::Sphere => Self::Sphere {
                centre: vector(&keys.centre),
                radius: keys.radius.unwrap_or(0.0),
            },
            ShapeKind::Cylinder => Self::Cylinder {
                centre: vector(&keys.centre),
                radius: keys.radius.unwrap_or(0.0),
                axis: keys.axis.as_deref().and_then(|a| axis_index("", a, D).ok()).unwrap_or(0),
                half_length: 0.5 * keys.length.unwrap_or(0.0),
            },
        })
    }

    /// Which shape it is.
    pub fn kind(&self) -> ShapeKind {
        match self {
            Self::Box { .. } => ShapeKind::Box,
            Self::Sphere { .. } => ShapeKind::Sphere,
            Self::Cylinder { .. } => ShapeKind::Cylinder,
            Self::Mesh(_) if D == 3 => ShapeKind::Mesh,
            Self::Mesh(_) => ShapeKind::Polygon,
        }
    }

    /// The bounding box.
    pub fn bounds(&self) -> (Vector<D>, Vector<D>) {
        match *self {
            Self::Mesh(ref m) => m.bounds(),
            Self::Box { lo, hi } => (lo, hi),
            Self::Sphere { centre, radius } => (centre.add_scalar(-radius), centre.add_scalar(radius)),
            Self::Cylinder {
                centre,
                radius,
                axis,
                half_length,
            } => {
                let mut half = Vector::<D>::repeat(radius);
                half[axis] = half_length;
                (centre - half, centre + half)
            }
        }
    }

    /// The cylinder's radial offset x⊥ from its axis and its axial offset.
    fn cylinder_parts(x: &Vector<D>, centre: &Vector<D>, axis: usize) -> (Vector<D>, f64) {
        let mut r = x - centre;
        let along = r[axis];
        r[axis] = 0.0;
        (r, along)
    }

    /// The signed distance to the surface, negative inside.
    pub fn distance(&self, x: &Vector<D>) -> f64 {
        match *self {
            Self::Mesh(ref m) => m.distance(x),
            Self::Box { lo, hi } => {
                let q: [f64; D] = std::array::from_fn(|k| (x[k] - 0.5 * (lo[k] + hi[k])).abs() - 0.5 * (hi[k] - lo[k]));
                combine(&q)
            }
            Self::Sphere { centre, radius } => (x - centre).norm() - radius,
            Self::Cylinder {
                centre,
                radius,
                axis,
                half_length,
            } => {
                let (r, along) = Self::cylinder_parts(x, &centre, axis);
                combine(&[r.norm() - radius, along.abs() - half_length])
            }
        }
    }

    /// The signed distance where it is less than `r` in magnitude, else a value at least r in
    /// magnitude with its sign (a model's search for the nearest face stops at r).
    pub fn distance_within(&self, x: &Vector<D>, r: f64) -> f64 {
        match self {
            Self::Mesh(m) => m.distance_within(x, r),
            _ => self.distance(x),
        }
    }

    /// Where the surface lies nearer `x` than `r`: the signed distance and [`Self::nearest`].
    pub fn nearest_near(&self, x: &Vector<D>, r: f64) -> Option<(f64, Vector<D>, Vector<D>)> {
        match self {
            Self::Mesh(m) => m.nearest_near(x, r),
            _ => {
                let d = self.distance(x);
                (d.abs() < r).then(|| {
                    let (normal, point) = self.nearest(x);
                    (d, normal, point)
                })
            }
        }
    }

    /// Whether `x` lies inside (on the surface counts as outside).
    pub fn contains(&self, x: &Vector<D>) -> bool {
        match self {
            Self::Mesh(m) => m.contains(x),
            _ => self.distance(x) < 0.0,
        }
    }

    /// The outward unit normal of the surface at the point nearest `x`, and that point.
    pub fn nearest(&self, x: &Vector<D>) -> (Vector<D>, Vector<D>) {
        match *self {
            Self::Mesh(ref m) => m.nearest(x),
            Self::Box { lo, hi } => {
                let inside = (0..D).all(|k| x[k] > lo[k] && x[k] < hi[k]);
                if inside {
                    // the face the point is least deep behind
                    let (k, upper) = (0..D)
                        .flat_map(|k| [(k, false), (k, true)])
                        .min_by(|a, b| {
                            let depth = |&(k, up): &(usize, bool)| if up { hi[k] - x[k] } else { x[k] - lo[k] };
                            depth(a).total_cmp(&depth(b))
                        })
                        .expect("a box has faces");
                    let mut p = *x;
                    p[k] = if upper { hi[k] } else { lo[k] };
                    (if upper { unit(k) } else { -unit::<D>(k) }, p)
                } else {
                    let p = Vector::<D>::from_fn(|k, _| x[k].clamp(lo[k], hi[k]));
                    ((x - p).try_normalize(0.0).unwrap_or_else(|| unit(0)), p)
                }
            }
            Self::Sphere { centre, radius } => {
                let n = (x - centre).try_normalize(0.0).unwrap_or_else(|| unit(D - 1));
                (n, centre + n * radius)
            }
            Self::Cylinder {
                centre,
                radius,
                axis,
                half_length,
            } => {
                let (r, along) = Self::cylinder_parts(x, &centre, axis);
                let radial = r.try_normalize(0.0).unwrap_or_else(|| unit((axis + 1) % D));
                let (q_r, q_a) = (r.norm() - radius, along.abs() - half_length);
                let end = unit::<D>(axis) * along.signum();
                let clamp_r = r.norm().min(radius);
                let clamp_a = along.clamp(-half_length, half_length);
                let on = |rr: f64, aa: f64| centre + radial * rr + unit::<D>(axis) * aa;
                if q_r < 0.0 && q_a < 0.0 {
                    if q_r > q_a {
                        (radial, on(radius, along))
                    } else {
                        (end, on(r.norm(), half_length * along.signum()))
                    }
                } else {
                    let p = on(clamp_r, clamp_a);
                    ((x - p).try_normalize(0.0).unwrap_or(radial), p)
                }
            }
        }
    }

    /// Points spread over the surface about `step` apart.
    pub fn surface_points(&self, step: f64) -> Vec<Vector<D>> {
        match *self {
            Self::Mesh(ref m) => m.surface_points(step),
            Self::Box { lo, hi } => (0..D)
                .flat_map(|k| [lo[k], hi[k]].map(|at| (k, at)))
                .flat_map(|(k, at)| face_points(lo, hi, k, at, step))
                .collect(),
            Self::Sphere { centre, radius } if D == 2 => {
                let n = (2.0 * PI * radius / step).ceil().max(3.0) as usize;
                (0..n)
                    .map(|i| {
                        let a = 2.0 * PI * (i as f64 + 0.5) / n as f64;
                        centre + Vector::<D>::from_fn(|k, _| radius * if k == 0 { a.cos() } else { a.sin() })
                    })
                    .collect()
            }
            Self::Sphere { centre, radius } => {
                // a Fibonacci lattice: equal areas, no clustering at the poles
                let n = (4.0 * PI * radius * radius / (step * step)).ceil().max(4.0) as usize;
                let golden = PI * (3.0 - 5f64.sqrt());
                (0..n)
                    .map(|i| {
                        let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
                        let (s, a) = ((1.0 - z * z).sqrt(), golden * i as f64);
                        centre + Vector::<D>::from_fn(|k, _| radius * [s * a.cos(), s * a.sin(), z][k])
                    })
                    .collect()
            }
            Self::Cylinder {
                centre,
                radius,
                axis,
                half_length,
            } => {
                let (u, v) = ((axis + 1) % D, (axis + 2) % D);
                let ring = (2.0 * PI * radius / step).ceil().max(3.0) as usize;
                let rows = (2.0 * half_length / step).ceil().max(1.0) as usize;
                let mut out = Vec::new();
                for j in 0..rows {
                    let along = -half_length + 2.0 * half_length * (j as f64 + 0.5) / rows as f64;
                    for i in 0..ring {
                        let a = 2.0 * PI * (i as f64 + 0.5) / ring as f64;
                        let mut x = centre;
                        x[axis] += along;
                        x[u] += radius * a.cos();
                        x[v] += radius * a.sin();
                        out.push(x);
                    }
                }
                // the end discs: lattice points within the radius
                let n = (radius / step).ceil() as i64;
                for end in [-half_length, half_length] {
                    for i in -n..n {
                        for j in -n..n {
                            let (a, b) = ((i as f64 + 0.5) * step, (j as f64 + 0.5) * step);
                            if a * a + b * b < radius * radius {
                                let mut x = centre;
                                x[axis] += end;
                                x[u] += a;
                                x[v] += b;
                                out.push(x);
                            }
                        }
                    }
                }
                out
            }
        }
    }
}

/// Points `step` apart on the face of the box `lo..hi` at coordinate `at` of axis `k`, spanning
/// the box along the other axes (cell centres of a lattice one cell thick across the face).
pub fn face_points<const D: usize>(lo: Vector<D>, hi: Vector<D>, k: usize, at: f64, step: f64) -> Vec<Vector<D>> {
    let (mut a, mut b) = (lo, hi);
    a[k] = at - 0.5 * step;
    b[k] = at + 0.5 * step;
    let counts: [usize; D] = std::array::from_fn(|j| ((b[j] - a[j]) / step).round().max(1.0) as usize);
    lattice(a, counts, step)
}

/// The points of the lattice of spacing `dx` anchored at `origin` (cell centres origin +
/// (i + ½) Δx) within the box `lo..hi` and a cell around it.
pub fn lattice_over<const D: usize>(lo: &Vector<D>, hi: &Vector<D>, dx: f64, origin: &Vector<D>) -> impl Iterator<Item = Vector<D>> {
    let first: [i64; D] = std::array::from_fn(|k| ((lo[k] - origin[k]) / dx).floor() as i64);
    let counts: [usize; D] = std::array::from_fn(|k| (((hi[k] - origin[k]) / dx).ceil() as i64 - first[k]).max(0) as usize);
    let start = Vector::<D>::from_fn(|k, _| origin[k] + first[k] as f64 * dx);
    (0..counts.iter().product()).map(move |idx| lattice_point(&start, counts, dx, idx))
}

/// The lattice of cell centres (i + ½) Δx over `counts` cells per axis, offset by `origin`,
/// axis 0 fastest.
pub fn lattice<const D: usize>(origin: Vector<D>, counts: [usize; D], dx: f64) -> Vec<Vector<D>> {
    let total: usize = counts.iter().product();
    (0..total).map(|idx| lattice_point(&origin, counts, dx, idx)).collect()
}

/// The point of number `idx` (axis 0 fastest) of the lattice [`lattice`] lists.
pub fn lattice_point<const D: usize>(origin: &Vector<D>, counts: [usize; D], dx: f64, mut idx: usize) -> Vector<D> {
    let mut x = *origin;
    for (k, &n) in counts.iter().enumerate() {
        x[k] += ((idx % n) as f64 + 0.5) * dx;
        idx /= n;
    }
    x
}

/// The numbers (axis 0 fastest) of the points of a lattice of `counts` cells per axis whose
/// indices lie in `first..end` along each axis, in increasing order.
pub fn lattice_numbers<const D: usize>(counts: [usize; D], first: [usize; D], end: [usize; D]) -> impl Iterator<Item = usize> {
    let sides: [usize; D] = std::array::from_fn(|k| end[k].saturating_sub(first[k]));
    (0..sides.iter().product()).map(move |mut j| {
        let (mut idx, mut stride) = (0, 1);
        for k in 0..D {
            idx += (first[k] + j % sides[k]) * stride;
            j /= sides[k];
            stride *= counts[k];
        }
        idx
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    type V2 = Vector<2>;
    type V3 = Vector<3>;

    #[test]
    fn distances_are_exact_and_signed() {
        let b = Shape::<2>::Box {
            lo: V2::new(0.0, 0.0),
            hi: V2::new(2.0, 1.0),
        };
        assert_eq!(b.distance(&V2::new(1.0, 0.25)), -0.25);
        assert_eq!(b.distance(&V2::new(3.0, 0.5)), 1.0);
        assert!((b.distance(&V2::new(3.0, 2.0)) - 2f64.sqrt()).abs() < 1e-15);
        let s = Shape::<2>::Sphere {
            centre: V2::new(1.0, 1.0),
            radius: 0.5,
        };
        assert_eq!(s.distance(&V2::new(1.0, 2.0)), 0.5);
        assert!(s.contains(&V2::new(1.2, 1.0)) && !s.contains(&V2::new(1.5, 1.0)));
        let c = Shape::<3>::Cylinder {
            centre: V3::zeros(),
            radius: 1.0,
            axis: 2,
            half_length: 2.0,
        };
        assert_eq!(c.distance(&V3::new(0.0, 3.0, 0.0)), 2.0);
        assert!((c.distance(&V3::new(0.5, 0.0, 1.9)) + 0.1).abs() < 1e-12);
        assert_eq!(c.distance(&V3::new(0.0, 0.0, 5.0)), 3.0);
    }

    #[test]
    fn the_nearest_point_lies_on_the_surface_along_the_normal() {
        let shapes = [
            Shape::<3>::Box {
                lo: V3::zeros(),
                hi: V3::new(1.0, 2.0, 3.0),
            },
            Shape::<3>::Sphere {
                centre: V3::new(1.0, 0.0, 0.0),
                radius: 0.7,
            },
            Shape::<3>::Cylinder {
                centre: V3::new(0.5, 0.5, 0.5),
                radius: 0.4,
                axis: 1,
                half_length: 0.6,
            },
        ];
        let mut seed = 7u64;
        let mut r = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 4.0 - 1.5
        };
        for s in shapes {
            for _ in 0..200 {
                let x = V3::new(r(), r(), r());
                let (n, p) = s.nearest(&x);
                assert!(s.distance(&p).abs() < 1e-12, "{s:?} {x} {p}");
                assert!((n.norm() - 1.0).abs() < 1e-12);
                // x = p + φ n
                assert!((p + n * s.distance(&x) - x).norm() < 1e-9, "{s:?} {x}: {p} {n} {}", s.distance(&x));
            }
            assert!(s.surface_points(0.05).iter().all(|p| s.distance(p).abs() < 1e-12));
        }
    }
}
