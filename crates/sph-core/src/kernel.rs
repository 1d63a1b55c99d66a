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

use std::f64::consts::PI;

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

/// The quartic spline of eq. 5 in `D` dimensions (D = 1, 2 or 3).
#[derive(Clone, Copy, Debug)]
pub struct Quartic<const D: usize> {
    h: f64,
    inv_h: f64,
    /// α_d / h^d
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

/// Support of the quartic spline in units of h.
pub const QUARTIC_SUPPORT: f64 = 2.5;

impl<const D: usize> Quartic<D> {
    /// The kernel with smoothing length `h`.
    pub fn new(h: f64) -> Self {
        Self {
            h,
            inv_h: 1.0 / h,
            norm: quartic_alpha(D) / h.powi(D as i32),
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
}

/// max(x, 0), a select rather than a branch.
#[inline(always)]
fn positive_part(x: f64) -> f64 {
    if x > 0.0 { x } else { 0.0 }
}

impl<const D: usize> Kernel for Quartic<D> {
    fn radius(&self) -> f64 {
        QUARTIC_SUPPORT * self.h
    }

    #[inline]
    fn w(&self, r: f64) -> f64 {
        self.norm * Self::shape(r * self.inv_h)
    }

    #[inline]
    fn dw_dr(&self, r: f64) -> f64 {
        self.norm * self.inv_h * Self::shape_derivative(r * self.inv_h)
    }

    #[inline]
    fn grad_factor(&self, r: f64) -> f64 {
        let q = r * self.inv_h;
        if q < 1e-12 {
            // f'(q) / q → f''(0) as q → 0; f''(0) = 12·2.5² − 60·1.5² + 120·0.5² = −30.
            return -30.0 * self.norm * self.inv_h * self.inv_h;
        }
        self.norm * self.inv_h * Self::shape_derivative(q) / r
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ∫ W dV by the midpoint rule in polar form: ∫₀^R W(r) S_d r^{d-1} dr.
    fn integral<const D: usize>(k: &Quartic<D>) -> f64 {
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

    #[test]
    fn integrates_to_one_in_1d_2d_3d() {
        for h in [0.3, 1.0, 2.7] {
            assert!((integral(&Quartic::<1>::new(h)) - 1.0).abs() < 1e-9);
            assert!((integral(&Quartic::<2>::new(h)) - 1.0).abs() < 1e-9);
            assert!((integral(&Quartic::<3>::new(h)) - 1.0).abs() < 1e-9);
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
        let k = Quartic::<2>::new(0.7);
        let eps = 1e-6;
        for i in 1..400 {
            let r = i as f64 * k.radius() / 400.0;
            let fd = (k.w(r + eps) - k.w(r - eps)) / (2.0 * eps);
            assert!((k.dw_dr(r) - fd).abs() < 1e-6 * k.w(0.0), "r = {r}");
            assert!((k.grad_factor(r) * r - k.dw_dr(r)).abs() < 1e-12);
        }
        // the limit at r = 0 continues the values next to it
        assert!((k.grad_factor(0.0) - k.grad_factor(1e-7)).abs() < 1e-6 * k.grad_factor(0.0).abs());
    }

    #[test]
    fn smooth_positive_monotone_and_compact() {
        let k = Quartic::<3>::new(1.0);
        let mut last = k.w(0.0);
        for i in 1..=250 {
            let r = i as f64 * 0.01;
            let w = k.w(r);
            assert!(w >= 0.0 && w <= last + 1e-15);
            last = w;
        }
        assert_eq!(k.w(2.5), 0.0);
        assert_eq!(k.w(3.0), 0.0);
        assert_eq!(k.dw_dr(2.6), 0.0);
        // continuity of value and slope at the pieces' joints
        for q in [0.5, 1.5] {
            assert!((k.w(q - 1e-9) - k.w(q + 1e-9)).abs() < 1e-7);
            assert!((k.dw_dr(q - 1e-9) - k.dw_dr(q + 1e-9)).abs() < 1e-7);
        }
    }
}
