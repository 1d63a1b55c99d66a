//! Tait equation of state (paper eq. 11, Monaghan 1994):
//! p = B [(ρ/ρ₀)^γ − 1], B = ρ₀ c₀² / γ, so that dp/dρ = c₀² at ρ = ρ₀.

/// The Tait equation of state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tait {
    pub rho0: f64,
    pub c0: f64,
    pub gamma: f64,
    b: f64,
}

impl Tait {
    /// The equation of state with rest density `rho0`, sound speed `c0` and exponent `gamma`.
    pub fn new(rho0: f64, c0: f64, gamma: f64) -> Self {
        Self {
            rho0,
            c0,
            gamma,
            b: rho0 * c0 * c0 / gamma,
        }
    }

    /// p(ρ).
    #[inline]
    pub fn pressure(&self, rho: f64) -> f64 {
        let ratio = rho / self.rho0;
        // γ = 7 is the common case: three multiplications instead of powf
        let pow = if self.gamma == 7.0 {
            let r2 = ratio * ratio;
            r2 * r2 * r2 * ratio
        } else {
            ratio.powf(self.gamma)
        };
        self.b * (pow - 1.0)
    }

    /// ρ(p), the inverse: ρ₀ (1 + p/B)^{1/γ}.
    pub fn density(&self, p: f64) -> f64 {
        self.rho0 * (1.0 + p / self.b).powf(1.0 / self.gamma)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_at_rest_density_and_sound_speed_as_slope() {
        for gamma in [7.0, 1.0, 3.5] {
            let eos = Tait::new(1000.0, 15.0, gamma);
            assert_eq!(eos.pressure(1000.0), 0.0);
            let e = 1e-4;
            let slope = (eos.pressure(1000.0 + e) - eos.pressure(1000.0 - e)) / (2.0 * e);
            assert!((slope / 225.0 - 1.0).abs() < 1e-8, "gamma {gamma}: {slope}");
        }
    }

    #[test]
    fn inverse_and_gamma_seven_shortcut() {
        let eos = Tait::new(1000.0, 20.0, 7.0);
        for rho in [990.0, 1000.0, 1003.0, 1050.0] {
            assert!((eos.density(eos.pressure(rho)) - rho).abs() < 1e-9);
            let general = eos.b * ((rho / 1000.0_f64).powf(7.0) - 1.0);
            assert!((eos.pressure(rho) - general).abs() < 1e-9 * eos.b);
        }
    }

    #[test]
    fn one_percent_density_change_at_mach_point_one() {
        // the rule c₀ = 10 U: ρ U² / 2 of dynamic pressure compresses by about M²/2 = 0.5 %
        let u = 1.0;
        let eos = Tait::new(1000.0, 10.0 * u, 7.0);
        let rho = eos.density(0.5 * 1000.0 * u * u);
        assert!(rho / 1000.0 - 1.0 < 0.01);
    }
}
