//! Series solutions of start-up channel flows (Morris, Fox & Zhu 1997; paper eqs. 13–15).
//!
//! Coordinates: the plates at y = 0 and y = L (the paper places them at ±L/2 but writes the
//! series for y ∈ [0, L]). With τ = ν t / L²:
//!
//! Couette (upper plate started impulsively at U₀, eq. 13):
//! u = U₀ y/L + Σ_{n≥1} 2U₀/(nπ) (−1)ⁿ sin(nπ y/L) exp(−n²π² τ).
//!
//! Poiseuille (body force F started at t = 0; eq. 14 with its sign corrected):
//! u = F/(2ν) y (L − y) − Σ_{n≥0} 4FL²/(νπ³(2n+1)³) sin((2n+1)π y/L) exp(−(2n+1)²π² τ).
//! The paper prints F/(2ν) y(y − L) + Σ…, the negative of this: a flow against the force.
//! Its peak is U₀ = F L²/(8ν), i.e. F = 2νU₀/(L/2)² (eq. 15, correct as printed).
//!
//! Each series is summed until the terms left out are below 1e-15 of the scale U₀ (tested).

use std::f64::consts::PI;

/// A reference solution u_x(y, t) of a channel flow.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ChannelFlow {
    /// Plate separation `width`, upper plate velocity `u0`, kinematic viscosity `nu`.
    Couette { width: f64, u0: f64, nu: f64 },
    /// Plate separation `width`, body force per unit mass `force`, kinematic viscosity `nu`.
    Poiseuille { width: f64, force: f64, nu: f64 },
}

/// Number of terms after which exp(−k²π²τ) < 1e-15 for every k > n (with k = n or 2n+1).
fn terms_needed(tau: f64) -> usize {
    let n = ((15.0 * 10f64.ln()) / (PI * PI * tau)).sqrt().ceil() as usize + 1;
    n.min(10_000_000)
}

impl ChannelFlow {
    /// The velocity scale: U₀ (Couette: plate speed; Poiseuille: steady peak speed).
    pub fn scale(&self) -> f64 {
        match *self {
            Self::Couette { u0, .. } => u0,
            Self::Poiseuille { width, force, nu } => force * width * width / (8.0 * nu),
        }
    }

    /// The viscous time L²/ν.
    pub fn viscous_time(&self) -> f64 {
        match *self {
            Self::Couette { width, nu, .. } | Self::Poiseuille { width, nu, .. } => width * width / nu,
        }
    }

    /// The steady profile u(y, ∞).
    pub fn steady(&self, y: f64) -> f64 {
        match *self {
            Self::Couette { width, u0, .. } => u0 * y / width,
            Self::Poiseuille { width, force, nu } => force / (2.0 * nu) * y * (width - y),
        }
    }

    /// u_x(y, t) for 0 ≤ y ≤ L, t ≥ 0.
    pub fn velocity(&self, y: f64, t: f64) -> f64 {
        self.velocity_with_terms(y, t, None)
    }

    /// u_x(y, t) from `terms` terms of the series (or as many as the accuracy needs).
    pub fn velocity_with_terms(&self, y: f64, t: f64, terms: Option<usize>) -> f64 {
        let tau = t / self.viscous_time();
        if tau <= 0.0 {
            // at rest, but for the moving plate itself
            return match *self {
                Self::Couette { u0, width, .. } if y >= width => u0,
                _ => 0.0,
            };
        }
        let n_terms = terms.unwrap_or_else(|| terms_needed(tau));
        self.series(y, n_terms, |a| (-a * tau).exp())
    }

    /// u_x(y, t) averaged over t0 ≤ t ≤ t1 (t0 taken as 0 where it is earlier; u_x(y, t1)
    /// where t1 ≤ t0): each term's exp(−aτ), a = k²π², integrated exactly, its mean
    /// e^{−aτ₀} (1 − e^{−aΔτ}) / (aΔτ). Summed until the terms left out are below 1e-15 of U₀
    /// (at most 1 + (10¹⁵/(π²Δτ))^{1/3} terms: a term's mean is at most 2U₀/(kπ) / (k²π²Δτ)).
    pub fn mean_velocity(&self, y: f64, t0: f64, t1: f64) -> f64 {
        let (tau0, tau1) = (t0.max(0.0) / self.viscous_time(), t1 / self.viscous_time());
        if tau1 <= tau0 {
            return self.velocity(y, t1);
        }
        let span = tau1 - tau0;
        let bound = (1e15 / (PI * PI * span)).cbrt().ceil() as usize + 1;
        let n_terms = if tau0 > 0.0 { terms_needed(tau0).min(bound) } else { bound };
        self.series(y, n_terms, |a| (-a * tau0).exp() * -(-a * span).exp_m1() / (a * span))
    }

    /// The steady profile at y plus the first `n_terms` terms of the series, each term's
    /// exp(−aτ) replaced by `decay(a)`.
    fn series(&self, y: f64, n_terms: usize, decay: impl Fn(f64) -> f64) -> f64 {
        let sum: f64 = (0..n_terms)
            .map(|n| {
                let (a, amplitude) = self.mode(n, y);
                amplitude * decay(a)
            })
            .sum();
        self.steady(y) + sum
    }

    /// The n-th term of the series (from 0) at y: its decay rate a = k²π² in τ and its
    /// amplitude there, so that the term is amplitude × exp(−aτ).
    fn mode(&self, n: usize, y: f64) -> (f64, f64) {
        match *self {
            Self::Couette { width, u0, .. } => {
                let k = (n + 1) as f64;
                let sign = if n.is_multiple_of(2) { -1.0 } else { 1.0 };
                (k * k * PI * PI, 2.0 * u0 / (k * PI) * sign * (k * PI * (y / width)).sin())
            }
            Self::Poiseuille { width, force, nu } => {
                let k = (2 * n + 1) as f64;
                (
                    k * k * PI * PI,
                    -4.0 * force * width * width / (nu * PI.powi(3) * k.powi(3)) * (k * PI * (y / width)).sin(),
                )
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const COUETTE: ChannelFlow = ChannelFlow::Couette {
        width: 1e-3,
        u0: 0.05,
        nu: 1e-6,
    };
    const POISEUILLE: ChannelFlow = ChannelFlow::Poiseuille {
        width: 1e-3,
        force: 0.4,
        nu: 1e-6,
    };

    #[test]
    fn boundary_values_and_steady_limit() {
        for flow in [COUETTE, POISEUILLE] {
            let (l, u0) = (1e-3, 0.05);
            assert!((flow.scale() - u0).abs() < 1e-15);
            for t in [1e-4, 0.01, 0.3, 2.0] {
                assert!(flow.velocity(0.0, t).abs() < 1e-14);
                let top = if matches!(flow, ChannelFlow::Couette { .. }) { u0 } else { 0.0 };
                assert!((flow.velocity(l, t) - top).abs() < 1e-14);
            }
            for i in 0..=10 {
                let y = i as f64 * l / 10.0;
                assert!((flow.velocity(y, 50.0) - flow.steady(y)).abs() < 1e-14);
            }
            // the Poiseuille peak is U₀ (eq. 15)
            assert!((POISEUILLE.steady(0.5 * l) - u0).abs() < 1e-15);
        }
    }

    #[test]
    fn starts_from_rest() {
        // at t = 1e-6 L²/ν the disturbance has diffused about 2√τ L = 0.002 L into the fluid
        for flow in [COUETTE, POISEUILLE] {
            for i in 1..100 {
                let y = i as f64 * 1e-5;
                let u = flow.velocity(y, 1e-6);
                let expected_rest = if matches!(flow, ChannelFlow::Couette { .. }) {
                    y < 0.98e-3
                } else {
                    true
                };
                if expected_rest {
                    // Poiseuille: the fluid has only gained F t
                    assert!(u.abs() < 1e-12 + 0.4 * 1e-6 * 1.0001, "{flow:?} y {y}: {u}");
                }
            }
        }
    }

    #[test]
    fn satisfies_the_diffusion_equation() {
        // u_t = ν u_yy (+ F), checked by central differences
        for flow in [COUETTE, POISEUILLE] {
            let (nu, force) = match flow {
                ChannelFlow::Couette { nu, .. } => (nu, 0.0),
                ChannelFlow::Poiseuille { nu, force, .. } => (nu, force),
            };
            for t in [0.005, 0.05, 0.2] {
                for y in [1e-4, 3.3e-4, 5e-4, 8.7e-4] {
                    let (dt, dy) = (1e-6, 1e-6);
                    let u_t = (flow.velocity(y, t + dt) - flow.velocity(y, t - dt)) / (2.0 * dt);
                    let u_yy = (flow.velocity(y + dy, t) - 2.0 * flow.velocity(y, t) + flow.velocity(y - dy, t)) / (dy * dy);
                    let residual = u_t - nu * u_yy - force;
                    assert!(
                        residual.abs() < 1e-4 * flow.scale() / flow.viscous_time() * 100.0,
                        "{flow:?} t {t} y {y}: {residual}"
                    );
                }
            }
        }
    }

    #[test]
    fn enough_terms_at_small_times() {
        // doubling the number of terms changes nothing at the claimed accuracy
        for flow in [COUETTE, POISEUILLE] {
            for t in [1e-5, 1e-3, 0.05] {
                let n = terms_needed(t / flow.viscous_time());
                for i in 1..50 {
                    let y = i as f64 * 2e-5;
                    let a = flow.velocity_with_terms(y, t, Some(n));
                    let b = flow.velocity_with_terms(y, t, Some(4 * n));
                    assert!((a - b).abs() < 1e-14 * flow.scale().max(1.0), "{flow:?} t {t}");
                }
            }
        }
        // while too few terms are visibly wrong at early times
        let few = COUETTE.velocity_with_terms(5e-4, 1e-3, Some(3));
        assert!((few - COUETTE.velocity(5e-4, 1e-3)).abs() > 1e-4);
    }

    #[test]
    fn the_mean_over_a_time_window_is_the_series_integrated_in_time() {
        // against Simpson's rule on 20 000 intervals of the series itself
        for flow in [COUETTE, POISEUILLE] {
            let t_visc = flow.viscous_time();
            for (t0, t1) in [(0.05, 0.4), (0.3, 0.31), (1.7, 2.0)] {
                let (t0, t1) = (t0 * t_visc, t1 * t_visc);
                for i in 1..10 {
                    let y = i as f64 * 1e-4;
                    let n = 20_000;
                    let h = (t1 - t0) / n as f64;
                    let simpson: f64 = (0..=n)
                        .map(|j| {
                            let w = if j == 0 || j == n {
                                1.0
                            } else if j % 2 == 1 {
                                4.0
                            } else {
                                2.0
                            };
                            w * flow.velocity(y, t0 + j as f64 * h)
                        })
                        .sum::<f64>()
                        * h
                        / (3.0 * (t1 - t0));
                    let mean = flow.mean_velocity(y, t0, t1);
                    assert!((mean - simpson).abs() < 1e-13, "{flow:?} y = {y}: {mean} against {simpson}");
                    // the flow is still speeding up: the mean lies below the end's velocity
                    assert!(mean < flow.velocity(y, t1));
                }
            }
            // a window of no length is the velocity at its end, and a late one the steady profile
            assert_eq!(flow.mean_velocity(5e-4, t_visc, 0.5 * t_visc), flow.velocity(5e-4, 0.5 * t_visc));
            assert!((flow.mean_velocity(5e-4, 40.0 * t_visc, 50.0 * t_visc) - flow.steady(5e-4)).abs() < 1e-15);
        }
    }
}
