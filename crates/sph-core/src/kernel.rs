//! Smoothing kernels.
//!
//! The solver uses the quartic (M5) spline that Violeau & Issa (2007) use and the
//! paper quotes as eq. 5:
//!
//! W(q) = α_d / h^d · f(q), q = r / h, support 2.5h, with
//! f(q) = (5/2 − q)⁴ − 5 (3/2 − q)⁴ + 10 (1/2 − q)⁴ on [0, ½],
//! f(q) = (5/2 − q)⁴ − 5 (3/2 − q)⁴ on [½, 3/2],
//! f(q) = (5/2 − q)⁴ on [3/2, 5/2], 0 beyond.
//!
//! The normalisation ∫ W dV = 1 gives α₁ = 1/24, α₂ = 96 / (1199 π) and α₃ = 1 / (20 π).
//! The paper prints α₂ = 96π/1199 and α₃ = π/20: each wrong by a factor π² (tested below).
//!
//! `particles.kernel = "wendland_c4"` takes Wendland's (1995) C⁴ function ψ₃,₂ instead, on the
//! same support R = 2.5h (so h keeps its meaning for the time step and the neighbour search; in
//! the usual convention of support 2h its smoothing length is 1.25h):
//!
//! W(r) = β_d / R^d · (1 − s)⁶ (1 + 6s + 35s²/3), s = r / R ≤ 1,
//!
//! with β₁ = 27/16, β₂ = 9/π and β₃ = 495/(32π) from ∫ W dV = 1. Its Fourier transform is
//! positive, so a lattice at rest does not pair at larger h/Δx (Dehnen & Aly 2012), and where rows
//! of particles slide past each other its sums vary less with their phase than the quartic's. A
//! sheared lattice still gives way with it: in the Re = 50 channel at L/20 above h = 1.5Δx at
//! c₀ = 10 U₀, and at h = 1.5Δx below c₀ = 7 U₀ (the quartic at h = 1.2Δx below 5 U₀).

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};

/// The kernel's function, `particles.kernel`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Shape {
    /// The quartic spline of eq. 5.
    #[default]
    Quartic,
    /// Wendland's C⁴ function on the support 2.5h.
    WendlandC4,
}

/// A radially symmetric smoothing kernel of compact support.
pub trait Kernel: Send + Sync {
    /// The support radius (where W and its gradient vanish).
    fn radius(&self) -> f64;
    /// W(r).
    fn w(&self, r: f64) -> f64;
    /// dW/dr at r (≤ 0).
    fn dw_dr(&self, r: f64) -> f64;
    /// (1/r) dW/dr, so that ∇ₐWₐᵦ = grad_factor(r) · (xₐ − xᵦ); finite at r = 0.
    fn grad_factor(&self, r: f64) -> f64;
}

/// The smoothing kernel in `D` dimensions (D = 1, 2 or 3): the quartic spline of eq. 5 or
/// Wendland's C⁴ function, both of support 2.5h.
#[derive(Clone, Copy, Debug)]
pub struct Smoothing<const D: usize> {
    shape: Shape,
    h: f64,
    /// 1/h for the quartic, 1/R for Wendland's: the kernel's argument is r times it.
    inv_scale: f64,
    /// α_d / h^d or β_d / R^d
    norm: f64,
}

/// The normalisation constant α_d of the quartic spline.
pub const fn quartic_alpha(dimension: usize) -> f64 {
    match dimension {
        1 => 1.0 / 24.0,
        2 => 96.0 / (1199.0 * PI),
        3 => 1.0 / (20.0 * PI),
        _ => panic!("the quartic kernel is defined for 1, 2 and 3 dimensions"),
    }
}

/// The normalisation constant β_d of Wendland's C⁴ function on a support of radius 1.
pub const fn wendland_beta(dimension: usize) -> f64 {
    match dimension {
        1 => 27.0 / 16.0,
        2 => 9.0 / PI,
        3 => 495.0 / (32.0 * PI),
        _ => panic!("Wendland's kernel is defined here for 1, 2 and 3 dimensions"),
    }
}

/// Support of the kernels in units of h.
pub const SUPPORT: f64 = 2.5;

impl<const D: usize> Smoothing<D> {
    /// The quartic spline with smoothing length `h`.
    pub fn new(h: f64) -> Self {
        Self::with_shape(Shape::Quartic, h)
    }

    /// The kernel of `shape` with smoothing length `h`.
    pub fn with_shape(shape: Shape, h: f64) -> Self {
        let (scale, alpha) = match shape {
            Shape::Quartic => (h, quartic_alpha(D)),
            Shape::WendlandC4 => (SUPPORT * h, wendland_beta(D)),
        };
        Self {
            shape,
            h,
            inv_scale: 1.0 / scale,
            norm: alpha / scale.powi(D as i32),
        }
    }

    /// The smoothing length h.
    pub fn h(&self) -> f64 {
        self.h
    }

    /// f(q) of eq. 5, written without branches as Σᵢ cᵢ (qᵢ − q)₊⁴ (x₊ = max(x, 0)):
    /// the neighbours of a particle fall in every piece, so a branch per piece mispredicts.
    #[inline]
    fn shape(q: f64) -> f64 {
        let p4 = |x: f64| {
            let x = positive_part(x);
            let x2 = x * x;
            x2 * x2
        };
        p4(2.5 - q) - 5.0 * p4(1.5 - q) + 10.0 * p4(0.5 - q)
    }

    /// f'(q) = Σᵢ −4 cᵢ (qᵢ − q)₊³.
    #[inline]
    fn shape_derivative(q: f64) -> f64 {
        let p3 = |x: f64| {
            let x = positive_part(x);
            x * x * x
        };
        -4.0 * p3(2.5 - q) + 20.0 * p3(1.5 - q) - 40.0 * p3(0.5 - q)
    }

    /// Wendland's (1 − s)₊⁶ (1 + 6s + 35s²/3).
    #[inline]
    fn wendland(s: f64) -> f64 {
        let t = positive_part(1.0 - s);
        let t3 = t * t * t;
        t3 * t3 * (1.0 + s * (6.0 + s * (35.0 / 3.0)))
    }

    /// Its derivative over s: −(56/3) (1 − s)₊⁵ (1 + 5s), finite at s = 0.
    #[inline]
    fn wendland_derivative_over_s(s: f64) -> f64 {
        let t = positive_part(1.0 - s);
        let t2 = t * t;
        -56.0 / 3.0 * t2 * t2 * t * (1.0 + 5.0 * s)
    }
}

/// max(x, 0), a select rather than a branch.
#[inline(always)]
fn positive_part(x: f64) -> f64 {
    if x > 0.0 { x } else { 0.0 }
}

impl<const D: usize> Kernel for Smoothing<D> {
    fn radius(&self) -> f64 {
        SUPPORT * self.h
    }

    #[inline]
    fn w(&self, r: f64) -> f64 {
        let q = r * self.inv_scale;
        self.norm
            * match self.shape {
                Shape::Quartic => Self::shape(q),
                Shape::WendlandC4 => Self::wendland(q),
            }
    }

    #[inline]
    fn dw_dr(&self, r: f64) -> f64 {
        let q = r * self.inv_scale;
        self.norm
            * self.inv_scale
            * match self.shape {
                Shape::Quartic => Self::shape_derivative(q),
                Shape::WendlandC4 => q * Self::wendland_derivative_over_s(q),
            }
    }

    #[inline]
    fn grad_factor(&self, r: f64) -> f64 {
        let q = r * self.inv_scale;
        match self.shape {
            // f'(q) / q → f''(0) as q → 0; f''(0) = 12·2.5² − 60·1.5² + 120·0.5² = −30.
            Shape::Quartic if q < 1e-12 => -30.0 * self.norm * self.inv_scale * self.inv_scale,
            Shape::Quartic => self.norm * self.inv_scale * Self::shape_derivative(q) / r,
            Shape::WendlandC4 => self.norm * self.inv_scale * self.inv_scale * Self::wendland_derivative_over_s(q),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ∫ W dV by the midpoint rule in polar form: ∫₀^R W(r) S_d r^{d-1} dr.
    fn integral<const D: usize>(k: &Smoothing<D>) -> f64 {
        let n = 200_000;
        let dr = k.radius() / n as f64;
        let surface = match D {
            1 => 2.0,
            2 => 2.0 * PI,
            _ => 4.0 * PI,
        };
        (0..n)
            .map(|i| {
                let r = (i as f64 + 0.5) * dr;
                k.w(r) * surface * r.powi(D as i32 - 1) * dr
            })
            .sum()
    }

    const SHAPES: [Shape; 2] = [Shape::Quartic, Shape::WendlandC4];

    #[test]
    fn integrates_to_one_in_1d_2d_3d() {
        for (shape, h) in SHAPES.into_iter().flat_map(|s| [0.3, 1.0, 2.7].map(|h| (s, h))) {
            assert!((integral(&Smoothing::<1>::with_shape(shape, h)) - 1.0).abs() < 1e-9);
            assert!((integral(&Smoothing::<2>::with_shape(shape, h)) - 1.0).abs() < 1e-9);
            assert!((integral(&Smoothing::<3>::with_shape(shape, h)) - 1.0).abs() < 1e-9);
        }
    }

    #[test]
    fn paper_constants_are_off_by_pi_squared() {
        let printed_2d = 96.0 * PI / 1199.0;
        let printed_3d = PI / 20.0;
        assert!((printed_2d / quartic_alpha(2) - PI * PI).abs() < 1e-12);
        assert!((printed_3d / quartic_alpha(3) - PI * PI).abs() < 1e-12);
    }

    #[test]
    fn gradient_matches_finite_differences() {
        for shape in SHAPES {
            let k = Smoothing::<2>::with_shape(shape, 0.7);
            let eps = 1e-6;
            for i in 1..400 {
                let r = i as f64 * k.radius() / 400.0;
                let fd = (k.w(r + eps) - k.w(r - eps)) / (2.0 * eps);
                assert!((k.dw_dr(r) - fd).abs() < 1e-6 * k.w(0.0), "{shape:?}, r = {r}");
                assert!((k.grad_factor(r) * r - k.dw_dr(r)).abs() < 1e-12);
            }
            // the limit at r = 0 continues the values next to it
            assert!((k.grad_factor(0.0) - k.grad_factor(1e-7)).abs() < 1e-6 * k.grad_factor(0.0).abs());
        }
    }

    #[test]
    fn smooth_positive_monotone_and_compact() {
        for shape in SHAPES {
            let k = Smoothing::<3>::with_shape(shape, 1.0);
            let mut last = k.w(0.0);
            for i in 1..=250 {
                let r = i as f64 * 0.01;
                let w = k.w(r);
                assert!(w >= 0.0 && w <= last + 1e-15, "{shape:?}, r = {r}");
                last = w;
            }
            assert_eq!(k.w(2.5), 0.0);
            assert_eq!(k.w(3.0), 0.0);
            assert_eq!(k.dw_dr(2.6), 0.0);
            assert_eq!(k.grad_factor(2.6), 0.0);
        }
        let k = Smoothing::<3>::new(1.0);
        // continuity of value and slope at the pieces' joints
        for q in [0.5, 1.5] {
            assert!((k.w(q - 1e-9) - k.w(q + 1e-9)).abs() < 1e-7);
            assert!((k.dw_dr(q - 1e-9) - k.dw_dr(q + 1e-9)).abs() < 1e-7);
        }
    }
}
