//! Time integration: explicit Runge-Kutta schemes whose stages each use only the one before
//! (the predictor-corrector and RK4), the second-order Adams-Bashforth step, which evaluates
//! the rates once per step and reuses the last step's, and the time-step limits of Morris et
//! al. (1997).

use serde::Serialize;

use crate::config::IntegratorKind;

/// y_{s+1} = y₀ + a_{s+1} dt k_s for the stages, then y₁ = y₀ + dt Σ b_s k_s; or, where
/// `multistep`, the one stage's rates with the last step's, as [`adams_bashforth`] weighs them.
#[derive(Clone, Debug, PartialEq)]
pub struct Tableau {
    /// a_s: stage s starts from y₀ + a_s dt k_{s−1} (a₀ unused).
    pub a: &'static [f64],
    /// b_s: weight of stage s in the step.
    pub b: &'static [f64],
    /// Whether the step also uses the rates of the step before (one stage).
    pub multistep: bool,
}

impl Tableau {
    /// Monaghan's predictor-corrector: predict to the half step with the rates at the start,
    /// correct with the rates there (v^{n+1} = 2v^{n+½} − vⁿ): the explicit midpoint rule.
    pub const PREDICTOR_CORRECTOR: Tableau = Tableau {
        a: &[0.0, 0.5],
        b: &[0.0, 1.0],
        multistep: false,
    };
    /// The second-order Adams-Bashforth step: one evaluation.
    pub const ADAMS_BASHFORTH: Tableau = Tableau {
        a: &[0.0],
        b: &[1.0],
        multistep: true,
    };
    /// The classical fourth-order Runge-Kutta scheme.
    pub const RK4: Tableau = Tableau {
        a: &[0.0, 0.5, 0.5, 1.0],
        b: &[1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0],
        multistep: false,
    };

    pub fn of(kind: IntegratorKind) -> Self {
        match kind {
            IntegratorKind::PredictorCorrector => Self::PREDICTOR_CORRECTOR,
            IntegratorKind::AdamsBashforth => Self::ADAMS_BASHFORTH,
            IntegratorKind::Rk4 => Self::RK4,
        }
    }

    /// Number of rate evaluations per step.
    pub fn stages(&self) -> usize {
        self.b.len()
    }
}

/// The weights (wₙ, wₙ₋₁) of the rates kⁿ and kⁿ⁻¹ in the second-order Adams-Bashforth step
/// of size `dt` after one of size `dt_prev`, yⁿ⁺¹ = yⁿ + wₙ kⁿ + wₙ₋₁ kⁿ⁻¹ with
/// wₙ = dt (1 + r/2), wₙ₋₁ = −dt r/2, r = dt / dt_prev: k extrapolated linearly to the middle of
/// the step (Hairer, Nørsett & Wanner, Solving ODEs I, §III.5). r is capped at
/// [`MAX_STEP_RATIO`], so that the step after a very short one (landing on an output time) does
/// not extrapolate far; without a step before (`dt_prev` = 0) it is Euler's.
pub fn adams_bashforth(dt: f64, dt_prev: f64) -> (f64, f64) {
    let r = if dt_prev > 0.0 { (dt / dt_prev).min(MAX_STEP_RATIO) } else { 0.0 };
    (dt * (1.0 + 0.5 * r), -dt * 0.5 * r)
}

/// The largest step ratio r that [`adams_bashforth`] extrapolates over.
pub const MAX_STEP_RATIO: f64 = 2.0;

/// The stability limits on dt (Morris, Fox & Zhu 1997, eqs. 25–27).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Limits {
    /// 0.25 h / c₀
    pub acoustic: f64,
    /// 0.125 h² / ν (infinite without viscosity)
    pub viscous: f64,
    /// 0.25 √(h / |f|), f the largest acceleration (infinite without one)
    pub force: f64,
    /// 0.25 / ω of the stiffest wall force, ω² = D (p₁ − p₂) / r₀² for Lennard-Jones walls
    /// (infinite for the others)
    pub wall: f64,
}

impl Limits {
    pub fn new(h: f64, c0: f64, nu: f64, max_accel: f64, wall: f64) -> Self {
        Self {
            wall,
            acoustic: 0.25 * h / c0,
            viscous: if nu > 0.0 { 0.125 * h * h / nu } else { f64::INFINITY },
            force: if max_accel > 0.0 {
                0.25 * (h / max_accel).sqrt()
            } else {
                f64::INFINITY
            },
        }
    }

    /// The smallest limit and its name.
    pub fn min(&self) -> (f64, &'static str) {
        [
            (self.acoustic, "acoustic"),
            (self.viscous, "viscous"),
            (self.force, "force"),
            (self.wall, "wall"),
        ]
        .into_iter()
        .fold((f64::INFINITY, "none"), |best, l| if l.0 < best.0 { l } else { best })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Integrates y' = λy over [0, 1] with a tableau: the error falls as the order says.
    fn order(t: &Tableau) -> f64 {
        let solve = |n: usize| {
            let dt = 1.0 / n as f64;
            let mut y = 1.0;
            for _ in 0..n {
                let y0 = y;
                let mut sum = 0.0;
                let mut ys = y0;
                for s in 0..t.stages() {
                    let k = -2.0 * ys;
                    sum += t.b[s] * k;
                    if s + 1 < t.stages() {
                        ys = y0 + t.a[s + 1] * dt * k;
                    }
                }
                y = y0 + dt * sum;
            }
            (y - (-2.0f64).exp()).abs()
        };
        (solve(20) / solve(40)).log2()
    }

    #[test]
    fn predictor_corrector_is_second_order_and_rk4_fourth() {
        assert!((order(&Tableau::PREDICTOR_CORRECTOR) - 2.0).abs() < 0.1);
        assert!((order(&Tableau::RK4) - 4.0).abs() < 0.1);
    }

    /// The error of y' = −2y over [0, 1] in `n` steps with Adams-Bashforth, the step lengths
    /// following `shape` over the interval.
    fn adams_bashforth_error(n: usize, shape: fn(f64) -> f64) -> f64 {
        let weights: Vec<f64> = (0..n).map(|i| shape(i as f64 / n as f64)).collect();
        let total: f64 = weights.iter().sum();
        let (mut y, mut k_before, mut dt_before) = (1.0, 0.0, 0.0);
        for dt in weights.iter().map(|w| w / total) {
            let k = -2.0 * y;
            let (w, w_before) = adams_bashforth(dt, dt_before);
            y += w * k + w_before * k_before;
            (k_before, dt_before) = (k, dt);
        }
        (y - (-2.0f64).exp()).abs()
    }

    #[test]
    fn adams_bashforth_is_second_order_with_equal_and_varying_steps() {
        let shapes: [fn(f64) -> f64; 3] = [|_| 1.0, |t| 3.0 - 2.0 * t, |t| 1.0 + 0.5 * (12.0 * t).sin()];
        for shape in shapes {
            let order = (adams_bashforth_error(80, shape) / adams_bashforth_error(160, shape)).log2();
            assert!((order - 2.0).abs() < 0.1, "order {order}");
        }
    }

    #[test]
    fn adams_bashforth_starts_with_euler_and_caps_the_step_ratio() {
        assert_eq!(adams_bashforth(0.1, 0.0), (0.1, 0.0));
        assert_eq!(adams_bashforth(0.1, 1e-9), adams_bashforth(0.1, 0.05));
        assert_eq!(adams_bashforth(0.1, 0.1), (0.15000000000000002, -0.05));
    }

    #[test]
    fn limits_pick_the_smallest() {
        let l = Limits::new(0.01, 10.0, 1e-6, 0.0, f64::INFINITY);
        assert_eq!(l.min(), (2.5e-4, "acoustic"));
        let l = Limits::new(0.01, 10.0, 1.0, 0.0, f64::INFINITY);
        assert_eq!(l.min().1, "viscous");
        assert_eq!(Limits::new(0.01, 1e-9, 0.0, 0.0, f64::INFINITY).force, f64::INFINITY);
    }
}
