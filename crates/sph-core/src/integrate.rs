//! Time integration: explicit Runge-Kutta schemes whose stages each use only the one before
//! (the predictor-corrector and RK4), and the time-step limits of Morris et al. (1997).

use serde::Serialize;

use crate::config::IntegratorKind;

/// y_{s+1} = y₀ + a_{s+1} dt k_s for the stages, then y₁ = y₀ + dt Σ b_s k_s.
#[derive(Clone, Debug, PartialEq)]
pub struct Tableau {
    /// a_s: stage s starts from y₀ + a_s dt k_{s−1} (a₀ unused).
    pub a: &'static [f64],
    /// b_s: weight of stage s in the step.
    pub b: &'static [f64],
}

impl Tableau {
    /// Monaghan's predictor-corrector: predict to the half step with the rates at the start,
    /// correct with the rates there (v^{n+1} = 2v^{n+½} − vⁿ): the explicit midpoint rule.
    pub const PREDICTOR_CORRECTOR: Tableau = Tableau {
        a: &[0.0, 0.5],
        b: &[0.0, 1.0],
    };
    /// The classical fourth-order Runge-Kutta scheme.
    pub const RK4: Tableau = Tableau {
        a: &[0.0, 0.5, 0.5, 1.0],
        b: &[1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0],
    };

    pub fn of(kind: IntegratorKind) -> Self {
        match kind {
            IntegratorKind::PredictorCorrector => Self::PREDICTOR_CORRECTOR,
            IntegratorKind::Rk4 => Self::RK4,
        }
    }

    /// Number of rate evaluations per step.
    pub fn stages(&self) -> usize {
        self.b.len()
    }
}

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

    #[test]
    fn limits_pick_the_smallest() {
        let l = Limits::new(0.01, 10.0, 1e-6, 0.0, f64::INFINITY);
        assert_eq!(l.min(), (2.5e-4, Limit::Acoustic));
        let l = Limits::new(0.01, 10.0, 1.0, 0.0, f64::INFINITY);
        assert_eq!(l.min().1, Limit::Viscous);
        assert_eq!(Limits::new(0.01, 1e-9, 0.0, 0.0, f64::INFINITY).force, f64::INFINITY);
    }
}
