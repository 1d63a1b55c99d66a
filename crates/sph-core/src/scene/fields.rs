//! Initial fields of a block: its velocity and its pressure (from which the density follows by
//! the equation of state).
//!
//! - Taylor-Green (2D): u = A sin(kx) cos(ky), v = −A cos(kx) sin(ky), with the pressure of the
//!   steady Euler balance p = ρ₀A²/4 (cos 2kx + cos 2ky); in 3D u and v are multiplied by cos(kz)
//!   and w = 0, p = ρ₀A²/16 (cos 2kx + cos 2ky)(cos 2kz + 2) (Brachet et al. 1983).
//! - Poiseuille: u = 4A s(1 − s) along the flow axis, s ∈ [0, 1] across the block; p = 0.
//! - Hydrostatic: p = ρ₀ |g| (h_s − h), h = −ĝ · x the height and h_s the block's top.

use std::f64::consts::PI;

use super::shapes::Shape;
use crate::config::{Block, PressureSpec, VelocityField, VelocitySpec, axis_index};
use crate::particles::Vector;

/// The initial state of one block.
#[derive(Clone, Debug)]
pub struct BlockFields<const D: usize> {
    velocity: Velocity<D>,
    pressure: Pressure<D>,
    /// The block's lower corner, from which fields measure x.
    origin: Vector<D>,
    rho0: f64,
}

#[derive(Clone, Debug)]
enum Velocity<const D: usize> {
    Constant(Vector<D>),
    TaylorGreen {
        amplitude: f64,
        k: f64,
    },
    Poiseuille {
        amplitude: f64,
        direction: usize,
        across: usize,
        width: f64,
    },
}

#[derive(Clone, Debug)]
enum Pressure<const D: usize> {
    Value(f64),
    /// ρ₀ |g| and the up direction, and the height of the top.
    Hydrostatic {
        weight: f64,
        up: Vector<D>,
        top: f64,
    },
    TaylorGreen {
        amplitude: f64,
        k: f64,
    },
}

impl<const D: usize> BlockFields<D> {
    /// The fields of a checked block of `shape`, under `gravity` (None if there is none; the
    /// caller refuses a hydrostatic block without gravity).
    pub fn new(block: &Block, shape: &Shape<D>, rho0: f64, gravity: Option<Vector<D>>) -> Self {
        let (lo, hi) = shape.bounds();
        let velocity = match &block.velocity {
            None => Velocity::Constant(Vector::zeros()),
            Some(VelocitySpec::Constant(v)) | Some(VelocitySpec::Field(VelocityField::Uniform { value: v })) => {
                Velocity::Constant(Vector::<D>::from_iterator(v.iter().copied()))
            }
            Some(VelocitySpec::Field(VelocityField::TaylorGreen { amplitude, wavelength })) => Velocity::TaylorGreen {
                amplitude: *amplitude,
                k: 2.0 * PI / wavelength,
            },
            Some(VelocitySpec::Field(VelocityField::Poiseuille {
                amplitude,
                direction,
                across,
            })) => {
                let across = axis_index("", across, D).unwrap_or(1);
                Velocity::Poiseuille {
                    amplitude: *amplitude,
                    direction: axis_index("", direction, D).unwrap_or(0),
                    across,
                    width: hi[across] - lo[across],
                }
            }
        };
        let pressure = match &block.pressure {
            None => Pressure::Value(0.0),
            Some(PressureSpec::Value(p)) => Pressure::Value(*p),
            Some(PressureSpec::Named(n)) if n == "hydrostatic" => {
                let g = gravity.unwrap_or_else(Vector::zeros);
                let up = -g.try_normalize(0.0).unwrap_or_else(Vector::zeros);
                Pressure::Hydrostatic {
                    weight: rho0 * g.norm(),
                    up,
                    top: top(shape, &up),
                }
            }
            Some(_) => match velocity {
                Velocity::TaylorGreen { amplitude, k } => Pressure::TaylorGreen { amplitude, k },
                _ => Pressure::Value(0.0),
            },
        };
        Self {
            velocity,
            pressure,
            origin: lo,
            rho0,
        }
    }

    /// The initial velocity at `x`.
    pub fn velocity(&self, x: &Vector<D>) -> Vector<D> {
        let r = x - self.origin;
        match self.velocity {
            Velocity::Constant(v) => v,
            Velocity::TaylorGreen { amplitude, k } => {
                let z = if D == 3 { (k * r[2]).cos() } else { 1.0 };
                Vector::<D>::from_fn(|i, _| match i {
                    0 => amplitude * (k * r[0]).sin() * (k * r[1]).cos() * z,
                    1 => -amplitude * (k * r[0]).cos() * (k * r[1]).sin() * z,
                    _ => 0.0,
                })
            }
            Velocity::Poiseuille {
                amplitude,
                direction,
                across,
                width,
            } => {
                let s = r[across] / width;
                let mut v = Vector::<D>::zeros();
                v[direction] = 4.0 * amplitude * s * (1.0 - s);
                v
            }
        }
    }

    /// The initial pressure at `x`.
    pub fn pressure(&self, x: &Vector<D>) -> f64 {
        match self.pressure {
            Pressure::Value(p) => p,
            Pressure::Hydrostatic { weight, up, top } => weight * (top - up.dot(x)).max(0.0),
            Pressure::TaylorGreen { amplitude, k } => {
                let r = x - self.origin;
                let plane = (2.0 * k * r[0]).cos() + (2.0 * k * r[1]).cos();
                if D == 3 {
                    self.rho0 * amplitude * amplitude / 16.0 * plane * ((2.0 * k * r[2]).cos() + 2.0)
                } else {
                    self.rho0 * amplitude * amplitude / 4.0 * plane
                }
            }
        }
    }

    /// Whether the block starts hydrostatic.
    pub fn hydrostatic(&self) -> bool {
        matches!(self.pressure, Pressure::Hydrostatic { .. })
    }
}

/// The height of the highest point of `shape` along `up`.
fn top<const D: usize>(shape: &Shape<D>, up: &Vector<D>) -> f64 {
    if let Shape::Sphere { centre, radius } = *shape {
        return up.dot(&centre) + radius;
    }
    // the corner of the bounding box furthest up
    let (lo, hi) = shape.bounds();
    up.dot(&Vector::<D>::from_fn(|k, _| if up[k] > 0.0 { hi[k] } else { lo[k] }))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn block(text: &str) -> Block {
        toml::from_str(text).unwrap()
    }

    #[test]
    fn taylor_green_is_divergence_free_and_balances_its_pressure() {
        let b = block(
            "shape = \"box\"\nmin = [0.0, 0.0]\nmax = [1.0, 1.0]\nvelocity = { field = \"taylor_green\", amplitude = 2.0, wavelength = 1.0 }\npressure = \"field\"",
        );
        let shape = Shape::from_keys(&b.shape).expect("a box");
        let f = BlockFields::<2>::new(&b, &shape, 1000.0, None);
        let (x, e) = (Vector::<2>::new(0.3, 0.7), 1e-5);
        let d = |i: usize| {
            let mut s = Vector::<2>::zeros();
            s[i] = e;
            s
        };
        let div =
            (f.velocity(&(x + d(0)))[0] - f.velocity(&(x - d(0)))[0] + f.velocity(&(x + d(1)))[1] - f.velocity(&(x - d(1)))[1]) / (2.0 * e);
        assert!(div.abs() < 1e-6, "{div}");
        // u·∇u = −∇p/ρ₀
        let v = f.velocity(&x);
        for i in 0..2 {
            let grad_u: Vector<2> = Vector::<2>::from_fn(|j, _| (f.velocity(&(x + d(j)))[i] - f.velocity(&(x - d(j)))[i]) / (2.0 * e));
            let dp = (f.pressure(&(x + d(i))) - f.pressure(&(x - d(i)))) / (2.0 * e);
            assert!((v.dot(&grad_u) + dp / 1000.0).abs() < 1e-5, "{i}");
        }
    }

    #[test]
    fn hydrostatic_pressure_grows_with_depth_below_the_top() {
        let b = block("shape = \"box\"\nmin = [0.0, 0.0]\nmax = [1.0, 2.0]\npressure = \"hydrostatic\"");
        let shape = Shape::from_keys(&b.shape).expect("a box");
        let f = BlockFields::<2>::new(&b, &shape, 1000.0, Some(Vector::<2>::new(0.0, -10.0)));
        assert_eq!(f.pressure(&Vector::<2>::new(0.5, 0.5)), 15000.0);
        assert_eq!(f.pressure(&Vector::<2>::new(0.5, 2.5)), 0.0);
        let p = block("shape = \"box\"\nmin = [0.0, 0.0]\nmax = [1.0, 2.0]\nvelocity = { field = \"poiseuille\", amplitude = 1.5 }");
        let f = BlockFields::<2>::new(&p, &Shape::from_keys(&p.shape).expect("a box"), 1000.0, None);
        assert_eq!(f.velocity(&Vector::<2>::new(0.3, 1.0)), Vector::<2>::new(1.5, 0.0));
    }
}
