//! Initial particle layouts: the fluid lattice, the wall planes, the wall particles behind them
//! and the Lennard-Jones points on them.

use crate::config::{Case, Geometry};
use crate::domain::Domain;
use crate::error::{Error, Result};
use crate::particles::Vector;
use crate::physics::walls::Plane;

/// The fluid, the wall planes and the box of a geometry.
pub struct Layout<const D: usize> {
    pub domain: Domain<D>,
    pub fluid: Vec<Vector<D>>,
    pub planes: Vec<Plane<D>>,
    /// Upper end of the walls along y (the box's top, or higher for an open tank's side walls).
    pub wall_top: f64,
}

/// The lattice of cell centres (i + ½) Δx over `counts` cells per axis, offset by `origin`.
pub fn lattice<const D: usize>(origin: Vector<D>, counts: [usize; D], dx: f64) -> Vec<Vector<D>> {
    let total: usize = counts.iter().product();
    (0..total)
        .map(|mut idx| {
            let mut x = origin;
            for (k, &n) in counts.iter().enumerate() {
                x[k] += ((idx % n) as f64 + 0.5) * dx;
                idx /= n;
            }
            x
        })
        .collect()
}

/// A whole number of spacings in `value`, or an error naming `key`.
fn whole(key: &str, value: f64, dx: f64) -> Result<usize> {
    let n = (value / dx).round();
    if value < (1.0 - 1e-6) * dx {
        return Err(Error::invalid(
            key,
            value,
            format!("holds no particle: less than one particle spacing ({dx})"),
        ));
    }
    if (n * dx - value).abs() > 1e-6 * value {
        return Err(Error::invalid(
            key,
            value,
            format!("must be a whole number of particle spacings ({dx})"),
        ));
    }
    Ok(n as usize)
}

fn axis<const D: usize>(k: usize) -> Vector<D> {
    let mut e = Vector::<D>::zeros();
    e[k] = 1.0;
    e
}

/// Spacings along a channel's periodic axes when the case gives no length (or depth).
pub const DEFAULT_PERIODIC_SPACINGS: usize = 12;

/// Most particles a case may ask for: about 200 bytes each stay well inside a 24 GiB machine.
pub const MAX_PARTICLES: f64 = 5e7;

impl<const D: usize> Layout<D> {
    /// The layout a case's geometry describes, for a kernel of support `radius`.
    pub fn new(case: &Case, dx: f64, radius: f64) -> Result<Self> {
        let extent = match case.geometry {
            Geometry::Channel { width, length, depth, .. } => {
                let default = DEFAULT_PERIODIC_SPACINGS as f64 * dx;
                width * length.unwrap_or(default) * if D == 3 { depth.or(length).unwrap_or(default) } else { 1.0 }
            }
            Geometry::DamBreak {
                column_width,
                column_height,
                ..
            } => column_width * column_height.unwrap_or(2.0 * column_width),
        };
        let estimate = extent / dx.powi(D as i32);
        if estimate > MAX_PARTICLES {
            return Err(Error::invalid(
                "particles.spacing",
                dx,
                format!("would make about {estimate:.2e} fluid particles, more than the {MAX_PARTICLES:.0e} this machine's memory holds"),
            ));
        }
        match case.geometry {
            Geometry::Channel {
                width,
                length,
                depth,
                top_wall_velocity,
            } => {
                let periodic_count = |key: &str, v: Option<f64>| -> Result<usize> {
                    let n = v.map_or(DEFAULT_PERIODIC_SPACINGS, |l| (l / dx).round() as usize);
                    if (n as f64) * dx < 2.0 * radius {
                        let value = v.unwrap_or(DEFAULT_PERIODIC_SPACINGS as f64 * dx);
                        return Err(Error::invalid(
                            key,
                            value,
                            format!("a periodic length must hold the kernel support twice (≥ {:.4e} m)", 2.0 * radius),
                        ));
                    }
                    Ok(n)
                };
                if width < radius {
                    return Err(Error::invalid(
                        "geometry.width",
                        width,
                        format!("the channel must be at least as wide as the kernel support 2.5h = {radius:.4e} m"),
                    ));
                }
                let mut counts = [periodic_count("geometry.length", length)?; D];
                counts[1] = whole("geometry.width", width, dx)?;
                if D == 3 {
                    counts[2] = periodic_count("geometry.depth", depth.or(length))?;
                }
                let hi = Vector::<D>::from_iterator(counts.iter().map(|&n| n as f64 * dx));
                let mut periodic = [true; D];
                periodic[1] = false;
                let up = axis::<D>(1);
                let planes = vec![
                    Plane::at_rest(Vector::zeros(), up),
                    Plane {
                        point: up * width,
                        normal: -up,
                        velocity: axis::<D>(0) * top_wall_velocity,
                    },
                ];
                Ok(Self {
                    domain: Domain {
                        lo: Vector::zeros(),
                        hi,
                        periodic,
                    },
                    fluid: lattice(Vector::zeros(), counts, dx),
                    planes,
                    wall_top: hi[1],
                })
            }
            Geometry::DamBreak {
                column_width,
                column_height,
                tank_length,
                tank_height,
                ..
            } => {
                if D != 2 {
                    return Err(Error::invalid("dimension", D, "the dam break is a 2D case"));
                }
                let height = column_height.unwrap_or(2.0 * column_width);
                let mut counts = [0; D];
                counts[0] = whole("geometry.column_width", column_width, dx)?;
                counts[1] = whole("geometry.column_height", height, dx)?;
                whole("geometry.tank_length", tank_length, dx)?;
                let wall_top = tank_height.unwrap_or(2.0 * height);
                let mut hi = Vector::<D>::zeros();
                hi[0] = tank_length;
                hi[1] = wall_top;
                let (right, up) = (axis::<D>(0), axis::<D>(1));
                let planes = vec![
                    Plane::at_rest(Vector::zeros(), up),
                    Plane::at_rest(Vector::zeros(), right),
                    Plane::at_rest(right * tank_length, -right),
                ];
                Ok(Self {
                    domain: Domain {
                        lo: Vector::zeros(),
                        hi,
                        periodic: [false; D],
                    },
                    fluid: lattice(Vector::zeros(), counts, dx),
                    planes,
                    wall_top,
                })
            }
        }
    }

    /// Lattice points within `layers` spacings behind the walls (corners included), each with
    /// the plane it lies furthest behind.
    pub fn wall_particles(&self, layers: usize, dx: f64) -> Vec<(Vector<D>, usize)> {
        let depth = layers as f64 * dx;
        let (mut lo, mut hi) = (self.domain.lo, self.domain.hi);
        hi[1] = self.wall_top;
        for p in &self.planes {
            let k = p.normal.iamax();
            if p.normal[k] > 0.0 {
                lo[k] -= depth;
            } else {
                hi[k] += depth;
            }
        }
        let counts: [usize; D] = std::array::from_fn(|k| ((hi[k] - lo[k]) / dx).round() as usize);
        lattice(lo, counts, dx)
            .into_iter()
            .filter_map(|x| {
                let (k, d) = self
                    .planes
                    .iter()
                    .enumerate()
                    .map(|(k, p)| (k, p.distance(&x)))
                    .min_by(|a, b| a.1.total_cmp(&b.1))?;
                (d < 0.0).then_some((x, k))
            })
            .collect()
    }

    /// Points on each wall, `step` apart, spanning the box along the wall.
    pub fn plane_points(&self, step: f64) -> Vec<Vector<D>> {
        let mut out = Vec::new();
        for p in &self.planes {
            let k = p.normal.iamax();
            let (mut lo, mut hi) = (self.domain.lo, self.domain.hi);
            hi[1] = self.wall_top;
            lo[k] = p.point[k] - 0.5 * step;
            hi[k] = p.point[k] + 0.5 * step;
            let counts: [usize; D] = std::array::from_fn(|j| ((hi[j] - lo[j]) / step).round().max(1.0) as usize);
            out.extend(lattice(lo, counts, step));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dam(spacing: f64) -> Case {
        let text = format!(
            "[fluid]\ndensity = 1000.0\nmax_speed = 1.0\n[geometry]\nkind = \"dam_break\"\ncolumn_width = 1.0\ntank_length = 4.0\n\
             [particles]\nspacing = {spacing}\n[forces]\ngravity = [0.0, -9.81]\n[walls]\nmodel = \"fixed_particles\"\n[time]\nt_end = 1.0\n"
        );
        Case::from_toml(&text, &[]).unwrap()
    }

    #[test]
    fn dam_break_walls_surround_the_tank_without_overlap() {
        let layout = Layout::<2>::new(&dam(0.25), 0.25, 0.75).unwrap();
        assert_eq!(layout.fluid.len(), 4 * 8);
        let walls = layout.wall_particles(3, 0.25);
        // floor: (16 + 2·3) columns × 3 layers; side walls: 3 layers × 16 rows (up to 2 × column height)
        assert_eq!(walls.len(), 22 * 3 + 2 * 3 * 16);
        for (x, k) in &walls {
            assert!(x[0] < 0.0 || x[0] > 4.0 || x[1] < 0.0, "{x:?} inside the tank");
            assert!(layout.planes[*k].distance(x) < 0.0);
        }
        // every wall particle is a lattice point apart from the fluid's
        for (x, _) in &walls {
            for f in &layout.fluid {
                assert!((x - f).norm() > 0.24);
            }
        }
    }

    #[test]
    fn channel_walls_are_layers_behind_both_plates() {
        let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../cases/couette.toml")).unwrap();
        let case = Case::from_toml(&text, &[("particles.spacing".into(), "0.1".into())]).unwrap();
        let layout = Layout::<2>::new(&case, 0.1, 0.3).unwrap();
        let walls = layout.wall_particles(3, 0.1);
        assert_eq!(walls.len(), 2 * 3 * 12);
        assert_eq!(walls.iter().filter(|(_, k)| *k == 1).count(), 36);
        assert!(walls.iter().all(|(x, _)| x[1] < 0.0 || x[1] > 1.0));
        let points = layout.plane_points(0.05);
        assert_eq!(points.len(), 2 * 24);
        assert!(points.iter().all(|x| x[1] == 0.0 || (x[1] - 1.0).abs() < 1e-12));
    }
}
