//! Time integration: explicit Runge-Kutta schemes whose stages each use only the one before
//! (the predictor-corrector and RK4), the third-order Adams-Bashforth step, which evaluates
//! the rates once per step and reuses those of the two steps before, and the time-step limits
//! of Morris et al. (1997).

use serde::Serialize;

use crate::config::IntegratorKind;

/// y_{s+1} = y₀ + a_{s+1} dt k_s for the stages, then y₁ = y₀ + dt Σ b_s k_s; or, where
/// `multistep`, the one stage's rates with those of the steps before, as [`adams_bashforth`]
/// weighs them.
#[derive(Clone, Debug, PartialEq)]
pub struct Tableau {
    /// a_s: stage s starts from y₀ + a_s dt k_{s−1} (a₀ unused).
    pub a: &'static [f64],
    /// b_s: weight of stage s in the step.
    pub b: &'static [f64],
    /// Whether the step also uses the rates of the steps before (one stage).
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
    /// The third-order Adams-Bashforth step: one evaluation.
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

/// The weights (wₙ, wₙ₋₁, wₙ₋₂) of the rates kⁿ, kⁿ⁻¹ and kⁿ⁻² in the Adams-Bashforth step
/// yⁿ⁺¹ = yⁿ + wₙ kⁿ + wₙ₋₁ kⁿ⁻¹ + wₙ₋₂ kⁿ⁻² of size `dt` after steps of `h1` and (before it)
/// `h2`: the integrals over the step of the Lagrange polynomials through the three rates
/// (Hairer, Nørsett & Wanner, Solving ODEs I, §III.5), third order; (23, −16, 5) dt/12 for
/// equal steps. Its stability region holds the imaginary axis up to |λ dt| ≈ 0.72, where the
/// second-order step (1 + r/2, −r/2) dt, r = dt/h1, amplifies oscillations. With one step
/// before (`h2` = 0), or a step ratio above [`MAX_STEP_RATIO`] (after a short step landing on
/// an output time), it is the second-order step with r capped at that ratio; with none
/// (`h1` = 0), Euler's.
pub fn adams_bashforth(dt: f64, h1: f64, h2: f64) -> (f64, f64, f64) {
    if h1 <= 0.0 {
        return (dt, 0.0, 0.0);
    }
    if h2 <= 0.0 || dt > MAX_STEP_RATIO * h1 || h1 > MAX_STEP_RATIO * h2 {
        let r = (dt / h1).min(MAX_STEP_RATIO);
        return (dt * (1.0 + 0.5 * r), -dt * 0.5 * r, 0.0);
    }
    let (h, h3, h12) = (dt * dt, dt * dt * dt / 3.0, h1 + h2);
    (
        (h3 + 0.5 * (2.0 * h1 + h2) * h + h1 * h12 * dt) / (h1 * h12),
        -(h3 + 0.5 * h12 * h) / (h1 * h2),
        (h3 + 0.5 * h1 * h) / (h12 * h2),
    )
}

/// The largest ratio of a step to the one before that [`adams_bashforth`] extrapolates over.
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

    /// The smallest limit and which it is.
    pub fn min(&self) -> (f64, Limit) {
        [
            (self.acoustic, Limit::Acoustic),
            (self.viscous, Limit::Viscous),
            (self.force, Limit::Force),
            (self.wall, Limit::Wall),
        ]
        .into_iter()
        .fold((f64::INFINITY, Limit::None), |best, l| if l.0 < best.0 { l } else { best })
    }
}

/// The stability limits, and `None` before an adaptive step has been taken.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Limit {
    #[default]
    None,
    Acoustic,
    Viscous,
    Force,
    Wall,
}

impl Limit {
    /// The name used in outputs.
    pub fn name(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Acoustic => "acoustic",
            Self::Viscous => "viscous",
            Self::Force => "force",
            Self::Wall => "wall",
        }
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
    /// following `shape` over the interval, from the exact rates of two steps before t = 0
    /// (or from none, with `start`).
    fn adams_bashforth_error(n: usize, shape: fn(f64) -> f64, start: bool) -> f64 {
        let weights: Vec<f64> = (0..n).map(|i| shape(i as f64 / n as f64)).collect();
        let total: f64 = weights.iter().sum();
        let h = weights[0] / total;
        let (mut k1, mut k2, mut h1, mut h2) = (-2.0 * (2.0 * h).exp(), -2.0 * (4.0 * h).exp(), h, h);
        if start {
            (k1, k2, h1, h2) = (0.0, 0.0, 0.0, 0.0);
        }
        let mut y = 1.0;
        for dt in weights.iter().map(|w| w / total) {
            let k = -2.0 * y;
            let (w0, w1, w2) = adams_bashforth(dt, h1, h2);
            y += w0 * k + w1 * k1 + w2 * k2;
            (k2, k1, h2, h1) = (k1, k, h1, dt);
        }
        (y - (-2.0f64).exp()).abs()
    }

    #[test]
    fn adams_bashforth_is_third_order_with_equal_and_varying_steps() {
        let shapes: [fn(f64) -> f64; 3] = [|_| 1.0, |t| 3.0 - 2.0 * t, |t| 1.0 + 0.5 * (12.0 * t).sin()];
        for shape in shapes {
            let order = (adams_bashforth_error(80, shape, false) / adams_bashforth_error(160, shape, false)).log2();
            assert!((order - 3.0).abs() < 0.1, "order {order}");
            // its Euler start leaves it second order
            let order = (adams_bashforth_error(80, shape, true) / adams_bashforth_error(160, shape, true)).log2();
            assert!((order - 2.0).abs() < 0.1, "order {order} from the start");
        }
    }

    #[test]
    fn adams_bashforth_starts_lower_and_caps_the_step_ratio() {
        assert_eq!(adams_bashforth(0.1, 0.0, 0.0), (0.1, 0.0, 0.0));
        assert_eq!(adams_bashforth(0.1, 0.1, 0.0), (0.15000000000000002, -0.05, 0.0));
        assert_eq!(adams_bashforth(0.1, 1e-9, 0.1), adams_bashforth(0.1, 0.05, 0.0));
        assert_eq!(adams_bashforth(0.1, 0.1, 1e-9), adams_bashforth(0.1, 0.1, 0.0));
        let (w0, w1, w2) = adams_bashforth(0.1, 0.1, 0.1);
        for (w, exact) in [(w0, 23.0), (w1, -16.0), (w2, 5.0)] {
            assert!((w - exact * 0.1 / 12.0).abs() < 1e-15);
        }
    }

    #[test]
    fn limits_pick_the_smallest() {
        let l = Limits::new(0.01, 10.0, 1e-6, 0.0, f64::INFINITY);
        assert_eq!(l.min(), (2.5e-4, Limit::Acoustic));
        let l = Limits::new(0.01, 10.0, 1.0, 0.0, f64::INFINITY);
        assert_eq!(l.min().1, Limit::Viscous);
        assert_eq!(Limits::new(0.01, 1e-9, 0.0, 0.0, f64::INFINITY).force, f64::INFINITY);
    }
}
