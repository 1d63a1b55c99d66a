//! The references a case compares with, taken from its scene: the channel series between two
//! parallel plates, Martin & Moyce's collapsing column and the decaying Taylor-Green vortex. A
//! reference that does not fit the scene is refused, naming `reference.solution`.

use serde::{Deserialize, Serialize};

use crate::analytic::ChannelFlow;
use crate::column::{Column, ColumnReference};
use crate::config::{Case, Reference, Solution, VelocityField, VelocitySpec};
use crate::error::{Error, Result};
use crate::particles::Vector;
use crate::probes::{Probe, Probes};
use crate::scene::boundaries::Boundary;
use crate::scene::shapes::Shape;

/// A channel series and where the channel lies: u along `axis`, as a function of the distance
/// from the lower plate (at `lower` on the axis `across`).
#[derive(Clone, Debug, PartialEq)]
pub struct ChannelReference {
    pub flow: ChannelFlow,
    pub axis: usize,
    pub across: usize,
    pub lower: f64,
    pub times: Vec<f64>,
}

impl ChannelReference {
    /// u_exact at position `x` and time `t`.
    pub fn velocity<const D: usize>(&self, x: &Vector<D>, t: f64) -> f64 {
        self.across_at(x[self.across], t)
    }

    /// u_exact at coordinate `c` across the channel and time `t`.
    pub fn across_at(&self, c: f64, t: f64) -> f64 {
        self.flow.velocity(c - self.lower, t)
    }

    /// u_exact at coordinate `c` across the channel averaged over the times from `t0` to `t1`.
    pub fn mean_across_at(&self, c: f64, t0: f64, t1: f64) -> f64 {
        self.flow.mean_velocity(c - self.lower, t0, t1)
    }
}

fn misfit(solution: Solution, why: impl Into<String>) -> Error {
    Error::invalid("reference.solution", format!("\"{}\"", solution.name()), why)
}

/// The channel series of a scene of two parallel walled faces across a non-periodic axis, with
/// the flow along a periodic one.
pub fn channel_reference<const D: usize>(
    case: &Case,
    r: &Reference,
    boundaries: &[Boundary<D>],
    body: Option<Vector<D>>,
    gravity: Option<Vector<D>>,
) -> Result<ChannelReference> {
    let solution = r.solution;
    let faces: Vec<(&Boundary<D>, usize, bool)> = boundaries
        .iter()
        .flat_map(|b| b.faces.iter().map(move |f| (b, f.axis, f.upper)))
        .collect();
    let solids = boundaries.iter().any(|b| b.solid());
    let [(b0, k0, up0), (b1, k1, up1)] = faces[..] else {
        return Err(misfit(
            solution,
            format!(
                "a channel needs two parallel walled faces and no obstacle; the scene has {} faces",
                faces.len()
            ),
        ));
    };
    if solids || k0 != k1 || up0 == up1 {
        return Err(misfit(
            solution,
            "a channel needs two parallel walled faces across one axis, and no obstacle",
        ));
    }
    let across = k0;
    let (lower, upper) = if up0 { (b1, b0) } else { (b0, b1) };
    let y0 = lower.shape.bounds().0[across];
    let width = upper.shape.bounds().1[across] - y0;
    let nu = case.fluid.viscosity;
    if nu <= 0.0 {
        return Err(Error::invalid("fluid.viscosity", nu, "the channel references need a viscous fluid"));
    }
    let dx = case.particles.spacing;
    let n = (width / dx).round();
    if n < 2.0 || (n * dx - width).abs() > 1e-6 * width {
        return Err(Error::invalid(
            "particles.spacing",
            dx,
            format!("must divide the channel's width {width} into a whole number (≥ 2) of spacings"),
        ));
    }
    if gravity.is_some() {
        return Err(misfit(solution, "the channel series have no gravity"));
    }
    let periodic = case.periodic();
    let (flow, axis) = match solution {
        Solution::Couette => {
            if body.is_some() {
                return Err(misfit(solution, "the Couette series has no body force"));
            }
            let v = upper.velocity_at(0.0);
            if !lower.at_rest() || upper.at_rest() {
                return Err(misfit(
                    solution,
                    "Couette flow needs the lower plate at rest and the upper one moving",
                ));
            }
            let axis = v.iamax();
            (ChannelFlow::Couette { width, u0: v[axis], nu }, axis)
        }
        Solution::Poiseuille => {
            let Some(f) = body else {
                return Err(misfit(
                    solution,
                    "Poiseuille flow needs a body force along the channel (forces.body)",
                ));
            };
            if !lower.at_rest() || !upper.at_rest() {
                return Err(misfit(solution, "Poiseuille flow needs both plates at rest"));
            }
            let axis = f.iamax();
            (ChannelFlow::Poiseuille { width, force: f[axis], nu }, axis)
        }
        Solution::MartinMoyce | Solution::Hydrostatic | Solution::Tabulated | Solution::TaylorGreen => {
            unreachable!("built by column_reference, taylor_green_reference and the probes")
        }
    };
    if axis == across || !periodic[axis] {
        return Err(misfit(solution, "the flow must run along a periodic axis, parallel to the plates"));
    }
    Ok(ChannelReference {
        flow,
        axis,
        across,
        lower: y0,
        times: r.times.clone(),
    })
}

/// The name of the probe that follows the column of a Martin & Moyce reference.
pub const COLUMN_PROBE: &str = "martin_moyce";

/// The Martin & Moyce reference of the column block `reference.column`: a box standing on the
/// floor against a wall, twice as high as wide (their n² = 2), under gravity. Its front and
/// height are sampled by a probe [`COLUMN_PROBE`] added to `probes`.
pub fn column_reference<const D: usize>(
    case: &Case,
    r: &Reference,
    boundaries: &[Boundary<D>],
    gravity: Option<Vector<D>>,
    probes: &mut Probes<D>,
) -> Result<ColumnReference> {
    let solution = r.solution;
    let name = r.column.clone().unwrap_or_default();
    let Some(Shape::Box { lo, hi }) = Shape::<D>::from_keys(&case.blocks[&name].shape) else {
        return Err(misfit(solution, format!("the column (block {name}) must be a box")));
    };
    let dx = case.particles.spacing;
    let column = Column::standing(&name, (lo, hi), boundaries, gravity, None, dx, |why| misfit(solution, why))?;
    let (axis, up) = (column.axis, column.up);
    let width = hi[axis] - lo[axis];
    let height = hi[up] - lo[up];
    if (height / width - 2.0).abs() > 1e-6 {
        return Err(misfit(
            solution,
            format!(
                "Martin & Moyce measured a column twice as high as wide (n² = 2); block {name} is {:.4} times as high",
                height / width
            ),
        ));
    }
    if case.probes.contains_key(COLUMN_PROBE) {
        return Err(Error::invalid(
            &format!("probes.{COLUMN_PROBE}"),
            "",
            "is the name of the probe of reference.solution = \"martin_moyce\": name it otherwise",
        ));
    }
    let gravity = gravity.map_or(0.0, |g| g.norm());
    let interval = r.sample_interval.unwrap_or((width / gravity).sqrt() / 50.0);
    probes.list.push(Probe::column(COLUMN_PROBE, column, interval));
    Ok(ColumnReference {
        probe: probes.list.len() - 1,
        width,
        height,
        gravity,
    })
}

/// The decaying Taylor-Green vortex, an exact solution of the 2D Navier-Stokes equations on a
/// periodic box (Taylor & Green 1937): with k = 2π/λ and x measured from the block's corner,
///
/// u = U e^{−2νk²t} sin(kx) cos(ky), v = −U e^{−2νk²t} cos(kx) sin(ky),
///
/// the initial field of `scene::fields` decaying at the rate 2νk² = 8π²/Re, Re = U λ / ν.
/// The nonlinear term u·∇u is balanced by the pressure gradient, so viscosity alone decays it.
#[derive(Clone, Debug, PartialEq)]
pub struct TaylorGreenReference {
    pub amplitude: f64,
    pub wavenumber: f64,
    pub nu: f64,
    /// The block's lower corner.
    pub origin: [f64; 2],
    pub times: Vec<f64>,
}

impl TaylorGreenReference {
    /// The exact velocity at `x` and time `t`.
    pub fn velocity<const D: usize>(&self, x: &Vector<D>, t: f64) -> Vector<D> {
        let k = self.wavenumber;
        let (kx, ky) = (k * (x[0] - self.origin[0]), k * (x[1] - self.origin[1]));
        let u = self.amplitude * (self.decay_rate() * t).exp();
        Vector::<D>::from_fn(|i, _| match i {
            0 => u * kx.sin() * ky.cos(),
            1 => -u * kx.cos() * ky.sin(),
            _ => 0.0,
        })
    }

    /// The exponent of the speed's decay, d ln|u|/dt = −2νk² = −8π²/Re.
    pub fn decay_rate(&self) -> f64 {
        -2.0 * self.nu * self.wavenumber * self.wavenumber
    }
}

/// The Taylor-Green reference of a 2D scene: one block with the `taylor_green` velocity field
/// filling a box periodic along both axes, its sides whole wavelengths, with no walls, no
/// forces and a viscous fluid.
pub fn taylor_green_reference<const D: usize>(case: &Case, r: &Reference) -> Result<TaylorGreenReference> {
    let solution = r.solution;
    if D != 2 {
        return Err(misfit(solution, "the decaying vortex is an exact solution in 2D only"));
    }
    if !case.boundaries.is_empty() || case.forces.body.is_some() || case.forces.gravity.is_some() {
        return Err(misfit(solution, "the decaying vortex has no walls and no body forces"));
    }
    let Some((name, block)) = case.blocks.iter().next().filter(|_| case.blocks.len() == 1) else {
        return Err(misfit(solution, "the decaying vortex needs one fluid block"));
    };
    let Some(VelocitySpec::Field(VelocityField::TaylorGreen { amplitude, wavelength })) = &block.velocity else {
        return Err(misfit(
            solution,
            format!("block {name} must start with velocity = {{ field = \"taylor_green\", … }}"),
        ));
    };
    let nu = case.fluid.viscosity;
    if nu <= 0.0 {
        return Err(Error::invalid("fluid.viscosity", nu, "the decaying vortex needs a viscous fluid"));
    }
    let Some((lo, hi)) = Shape::<D>::from_keys(&block.shape).map(|s| s.bounds()) else {
        return Err(misfit(
            solution,
            format!("block {name} must be a box that fills the periodic domain"),
        ));
    };
    let (dlo, dhi) = (&case.domain.min, &case.domain.max);
    let periodic = case.periodic();
    for k in 0..D {
        let whole = ((hi[k] - lo[k]) / wavelength).round();
        let box_fits = (lo[k] - dlo[k]).abs() < 1e-9 && (hi[k] - dhi[k]).abs() < 1e-9;
        if !periodic[k] || !box_fits || whole < 1.0 || ((hi[k] - lo[k]) - whole * wavelength).abs() > 1e-9 * wavelength {
            return Err(misfit(
                solution,
                format!("block {name} must fill a periodic domain whose sides are whole wavelengths ({wavelength})"),
            ));
        }
    }
    Ok(TaylorGreenReference {
        amplitude: *amplitude,
        wavenumber: 2.0 * std::f64::consts::PI / wavelength,
        nu,
        origin: [lo[0], lo[1]],
        times: r.times.clone(),
    })
}

/// A least-squares line through (t, ln s) of the fluid's largest speed s, kept as its sums so
/// that a run adds one sample per step: slope = (n Σty − Σt Σy) / (n Σt² − (Σt)²).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct DecayFit {
    pub n: f64,
    pub t: f64,
    pub y: f64,
    pub tt: f64,
    pub ty: f64,
}

impl DecayFit {
    /// Adds the largest speed `speed` at time `t`.
    pub fn add(&mut self, t: f64, speed: f64) {
        let y = speed.ln();
        self.n += 1.0;
        self.t += t;
        self.y += y;
        self.tt += t * t;
        self.ty += t * y;
    }

    /// The fitted exponent d ln s/dt; None before two distinct times.
    pub fn rate(&self) -> Option<f64> {
        let den = self.n * self.tt - self.t * self.t;
        (self.n >= 2.0 && den > 0.0).then(|| (self.n * self.ty - self.t * self.y) / den)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::fields::BlockFields;

    fn case() -> Case {
        let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../cases/taylor_green.toml")).unwrap();
        Case::from_toml(&text, &[]).unwrap()
    }

    #[test]
    fn the_vortex_starts_as_the_initial_field_and_decays_at_eight_pi_squared_over_re() {
        let c = case();
        let r = taylor_green_reference::<2>(&c, c.reference.as_ref().unwrap()).unwrap();
        // Re = U λ / ν = 1 × 1 / 0.01
        let re = 1.0 * 1.0 / c.fluid.viscosity;
        assert!((r.decay_rate() + 8.0 * std::f64::consts::PI.powi(2) / re).abs() < 1e-12);
        let block = &c.blocks["fluid"];
        let initial = BlockFields::<2>::new(block, &Shape::from_keys(&block.shape).expect("a box"), 1000.0, None);
        for x in [Vector::<2>::new(0.13, 0.71), Vector::<2>::new(0.9, 0.05)] {
            assert!((r.velocity(&x, 0.0) - initial.velocity(&x)).norm() < 1e-14);
            let ratio = r.velocity(&x, 1.0).norm() / r.velocity(&x, 0.0).norm();
            assert!((ratio - r.decay_rate().exp()).abs() < 1e-12);
        }
    }

    #[test]
    fn the_vortex_solves_the_navier_stokes_equations() {
        // ∂v/∂t + v·∇v = −∇p/ρ₀ + ν∇²v, with p = ρ₀U²/4 e^{−4νk²t} (cos 2kx + cos 2ky), by
        // central differences at a point and time
        let r = TaylorGreenReference {
            amplitude: 1.5,
            wavenumber: 2.0 * std::f64::consts::PI / 0.8,
            nu: 0.03,
            origin: [0.1, -0.2],
            times: vec![],
        };
        let (k, rho0) = (r.wavenumber, 1000.0);
        let p = |x: &Vector<2>, t: f64| {
            let (a, b) = (x[0] - r.origin[0], x[1] - r.origin[1]);
            rho0 * r.amplitude.powi(2) / 4.0 * (2.0 * r.decay_rate() * t).exp() * ((2.0 * k * a).cos() + (2.0 * k * b).cos())
        };
        let (x, t, e) = (Vector::<2>::new(0.37, 0.52), 0.4, 1e-4);
        let unit = |i: usize| Vector::<2>::from_fn(|j, _| if i == j { e } else { 0.0 });
        let v = r.velocity(&x, t);
        let dt = (r.velocity(&x, t + e) - r.velocity(&x, t - e)) / (2.0 * e);
        for i in 0..2 {
            let d = |j: usize| (r.velocity(&(x + unit(j)), t) - r.velocity(&(x - unit(j)), t)) / (2.0 * e);
            let lap = |j: usize| (r.velocity(&(x + unit(j)), t) - 2.0 * v + r.velocity(&(x - unit(j)), t)) / (e * e);
            let advection = v[0] * d(0)[i] + v[1] * d(1)[i];
            let grad_p = (p(&(x + unit(i)), t) - p(&(x - unit(i)), t)) / (2.0 * e);
            let residual = dt[i] + advection + grad_p / rho0 - r.nu * (lap(0)[i] + lap(1)[i]);
            assert!(residual.abs() < 1e-5, "component {i}: {residual}");
        }
    }

    #[test]
    fn the_fit_recovers_an_exponent() {
        let mut f = DecayFit::default();
        assert_eq!(f.rate(), None);
        for i in 0..50 {
            let t = 0.02 * i as f64;
            f.add(t, 2.0 * (-0.79 * t).exp() * (1.0 + 1e-3 * (i % 3) as f64));
        }
        assert!((f.rate().unwrap() + 0.79).abs() < 1e-3, "{:?}", f.rate());
    }

    #[test]
    fn a_scene_that_is_not_the_vortex_is_refused() {
        let c = case();
        let r = c.reference.clone().unwrap();
        let e = taylor_green_reference::<3>(&c, &r).unwrap_err().to_string();
        assert!(e.contains("reference.solution") && e.contains("2D only"), "{e}");
        let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../cases/taylor_green.toml")).unwrap();
        let half = Case::from_toml(
            &text,
            &[
                ("domain.max".into(), "[1.5, 1.0]".into()),
                ("blocks.fluid.max".into(), "[1.5, 1.0]".into()),
            ],
        )
        .unwrap();
        let e = taylor_green_reference::<2>(&half, &r).unwrap_err().to_string();
        assert!(e.contains("whole wavelengths"), "{e}");
        let still = Case::from_toml(
            &text,
            &[
                ("blocks.fluid.velocity".into(), "[0.0, 0.0]".into()),
                ("blocks.fluid.pressure".into(), "0.0".into()),
            ],
        )
        .unwrap();
        let e = taylor_green_reference::<2>(&still, &r).unwrap_err().to_string();
        assert!(e.contains("taylor_green"), "{e}");
    }
}
