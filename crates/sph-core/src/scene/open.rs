//! Open boundaries: faces of the domain that fluid enters (an inlet) or leaves (an outlet)
//! through a buffer of particles behind the face, as deep as the kernel's support (the buffer
//! zones of Lastiwka, Basa & Quinlan 2009 and Tafuni et al. 2018).
//!
//! Buffer particles are fluid particles whose velocity and density are set, not integrated:
//! - an inlet's move at the prescribed velocity, their pressure taken from the fluid at their
//!   mirror image across the face (a Shepard average: zero normal gradient). One that crosses
//!   the face becomes fluid, and a new one takes its place a buffer depth behind it;
//! - an outlet's are the fluid that crossed its face: their velocity is the normal part of the
//!   fluid's at their
//!   mirror image, their pressure p = p_out + ρ₀ c₀ (uₙ − ūₙ), with uₙ their outward speed and
//!   ūₙ the outflow through the face averaged over the time `relax`: the characteristic that
//!   enters the domain, p − ρ₀c₀uₙ, is held at its mean, so that a pressure wave leaves
//!   without reflection (the non-reflecting condition of Giles 1990 and Negi et al. 2020, in
//!   the linear acoustics of the weakly compressible fluid); over times longer than `relax`
//!   the pressure at the outlet is p_out. A particle a buffer depth beyond the face is removed.

use super::boundaries::Boundary;
use super::shapes::Shape;
use crate::config::{FACES, OpenKind, OpenTable, VelocityField, VelocitySpec};
use crate::domain::Domain;
use crate::error::{Error, Result};
use crate::particles::Vector;

/// An outlet's default memory of its outflow, in the times sound takes to cross the domain
/// along the outlet's axis: waves shorter than that leave, and the mean pressure at the outlet
/// settles to p_out over it.
pub const RELAX_CROSSINGS: f64 = 4.0;

/// An inlet's speed into the domain across its face.
#[derive(Clone, Debug, PartialEq)]
enum Profile {
    Uniform(f64),
    /// 4A s(1 − s), s the fraction of the domain's extent along `across`.
    Poiseuille {
        amplitude: f64,
        across: usize,
        lo: f64,
        hi: f64,
    },
}

/// An open face of the domain.
#[derive(Clone, Debug, PartialEq)]
pub struct Open<const D: usize> {
    pub name: String,
    pub kind: OpenKind,
    /// The axis the face lies across.
    pub axis: usize,
    /// +1 on a lower face (the domain lies toward +axis), −1 on an upper one.
    pub inward: f64,
    /// The face's coordinate along the axis.
    pub at: f64,
    /// The buffer's depth: the whole spacings that hold the kernel's support.
    pub depth: f64,
    profile: Profile,
    ramp: Option<f64>,
    /// An outlet's pressure.
    pub pressure: f64,
    /// An outlet's averaging time for its mean outflow.
    pub relax: f64,
    /// The face's lattice of stations (one per spacing across it), where the outflow is
    /// measured: its lower corner and counts along the other axes.
    lo: Vector<D>,
    hi: Vector<D>,
    counts: [usize; D],
    dx: f64,
}

impl<const D: usize> Open<D> {
    /// The open boundary of `table` named `name` on the domain, its buffer `layers` spacings
    /// deep; `c0` sets an outlet's default memory.
    pub fn new(name: &str, table: &OpenTable, domain: &Domain<D>, dx: f64, layers: usize, c0: f64) -> Self {
        let face = FACES.iter().position(|f| *f == table.face).expect("a checked face");
        let (axis, upper) = (face / 2, face % 2 == 1);
        let profile = match &table.velocity {
            Some(VelocitySpec::Constant(v)) => Profile::Uniform(v[axis].abs()),
            Some(VelocitySpec::Field(VelocityField::Poiseuille { amplitude, across, .. })) => {
                let across = crate::config::axis_index("", across, D).expect("a checked axis");
                Profile::Poiseuille {
                    amplitude: *amplitude,
                    across,
                    lo: domain.lo[across],
                    hi: domain.hi[across],
                }
            }
            _ => Profile::Uniform(0.0),
        };
        let length = domain.hi[axis] - domain.lo[axis];
        let relax = table.relax.unwrap_or(RELAX_CROSSINGS * length / c0);
        let counts = std::array::from_fn(|k| {
            if k == axis {
                1
            } else {
                ((domain.hi[k] - domain.lo[k]) / dx).round().max(1.0) as usize
            }
        });
        Self {
            name: name.into(),
            kind: table.kind,
            axis,
            inward: if upper { -1.0 } else { 1.0 },
            at: if upper { domain.hi[axis] } else { domain.lo[axis] },
            depth: layers as f64 * dx,
            profile,
            ramp: table.ramp,
            pressure: table.pressure.unwrap_or(0.0),
            relax,
            lo: domain.lo,
            hi: domain.hi,
            counts,
            dx,
        }
    }

    /// How far `x` lies inside the domain from the face (negative behind it).
    pub fn inside(&self, x: &Vector<D>) -> f64 {
        (x[self.axis] - self.at) * self.inward
    }

    /// Whether `x` lies in the buffer: behind the face within its depth, and across from it.
    pub fn in_buffer(&self, x: &Vector<D>) -> bool {
        let s = self.inside(x);
        s < 0.0 && s >= -self.depth && (0..D).all(|k| k == self.axis || (x[k] >= self.lo[k] && x[k] <= self.hi[k]))
    }

    /// The face's name: "-x", "+x", ...
    pub fn face(&self) -> &'static str {
        FACES[2 * self.axis + usize::from(self.inward < 0.0)]
    }

    /// `x` reflected across the face.
    pub fn mirror(&self, x: &Vector<D>) -> Vector<D> {
        let mut m = *x;
        m[self.axis] = 2.0 * self.at - x[self.axis];
        m
    }

    /// The unit normal out of the domain.
    pub fn outward(&self) -> Vector<D> {
        let mut n = Vector::<D>::zeros();
        n[self.axis] = -self.inward;
        n
    }

    /// The inlet's velocity at `x` and time `t`.
    pub fn velocity(&self, x: &Vector<D>, t: f64) -> Vector<D> {
        let speed = match self.profile {
            Profile::Uniform(u) => u,
            Profile::Poiseuille { amplitude, across, lo, hi } => {
                let s = ((x[across] - lo) / (hi - lo)).clamp(0.0, 1.0);
                4.0 * amplitude * s * (1.0 - s)
            }
        };
        let ramp = self.ramp.map_or(1.0, |r| {
            if t >= r {
                1.0
            } else {
                0.5 * (1.0 - (std::f64::consts::PI * t / r).cos())
            }
        });
        -self.outward() * (speed * ramp)
    }

    /// The number of stations across the face.
    pub fn stations(&self) -> usize {
        self.counts.iter().product()
    }

    /// The station across from `x` (the nearest, along the face).
    pub fn station(&self, x: &Vector<D>) -> usize {
        let mut index = 0;
        for k in (0..D).rev().filter(|&k| k != self.axis) {
            let i = ((x[k] - self.lo[k]) / self.dx).floor().clamp(0.0, (self.counts[k] - 1) as f64) as usize;
            index = index * self.counts[k] + i;
        }
        index
    }

    /// The place of station `s`, on the face.
    pub fn station_point(&self, mut s: usize) -> Vector<D> {
        let mut x = self.lo;
        for k in (0..D).filter(|&k| k != self.axis) {
            x[k] += ((s % self.counts[k]) as f64 + 0.5) * self.dx;
            s /= self.counts[k];
        }
        x[self.axis] = self.at;
        x
    }

    /// The buffer's lattice points, spacing `dx` behind the face from the domain's lower
    /// corner along the face: its particles at the start.
    pub fn buffer_points(&self) -> Vec<Vector<D>> {
        let layers = (self.depth / self.dx).round() as usize;
        let mut points = Vec::with_capacity(layers * self.stations());
        for layer in 0..layers {
            for s in 0..self.stations() {
                let mut x = self.station_point(s);
                x[self.axis] -= self.inward * (layer as f64 + 0.5) * self.dx;
                points.push(x);
            }
        }
        points
    }
}

/// Whether `x` lies behind one of the open faces (in its buffer or past it).
pub fn behind<const D: usize>(open: &[Open<D>], x: &Vector<D>) -> bool {
    open.iter().any(|o| o.inside(x) < 0.0)
}

/// Readies the walls for the open faces: a container box that reaches an open face along its
/// axis without a wall there reaches on through the buffer (a channel's sides line its inlet's
/// buffer too); a container that walls an open face, or a wall particle in a buffer, is an
/// error.
pub fn reach_through<const D: usize>(open: &[Open<D>], boundaries: &mut [Boundary<D>]) -> Result<()> {
    for o in open {
        let upper = o.inward < 0.0;
        for b in boundaries.iter_mut().filter(|b| !b.solid) {
            if b.faces.iter().any(|f| f.axis == o.axis && f.upper == upper) {
                return Err(Error::invalid(
                    &format!("boundaries.{}.faces", b.name),
                    format!("(with {})", o.face()),
                    format!(
                        "walls face {}, where boundaries.{} is open: leave that face out of its faces",
                        o.face(),
                        o.name
                    ),
                ));
            }
            if let Shape::Box { lo, hi } = &mut b.shape {
                let tol = 1e-9 * (hi[o.axis] - lo[o.axis]);
                if upper && hi[o.axis] >= o.at - tol {
                    hi[o.axis] = hi[o.axis].max(o.at + o.depth);
                } else if !upper && lo[o.axis] <= o.at + tol {
                    lo[o.axis] = lo[o.axis].min(o.at - o.depth);
                }
            }
        }
    }
    Ok(())
}

/// Refuses wall particles (at `walls`, of the boundaries `owner` names) in a buffer.
pub fn check_buffers<const D: usize>(open: &[Open<D>], walls: impl Iterator<Item = (Vector<D>, String)>) -> Result<()> {
    for (x, owner) in walls {
        if let Some(o) = open.iter().find(|o| o.in_buffer(&x)) {
            return Err(Error::invalid(
                &format!("boundaries.{}", o.name),
                format!("\"{}\"", o.face()),
                format!(
                    "its buffer ({} m behind the face) holds wall particles of boundaries.{owner} (one at {:?}): move that wall out of the buffer, or open another face",
                    o.depth,
                    x.as_slice()
                ),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(kind: &str, face: &str, extra: &str) -> OpenTable {
        toml::from_str(&format!("kind = \"{kind}\"\nface = \"{face}\"\n{extra}")).unwrap()
    }

    fn domain() -> Domain<2> {
        Domain {
            lo: Vector::<2>::new(0.0, 0.0),
            hi: Vector::<2>::new(2.0, 1.0),
            periodic: [false; 2],
        }
    }

    #[test]
    fn an_inlet_on_the_lower_face_drives_its_profile_inward_after_its_ramp() {
        let t = table("inlet", "-x", "velocity = { field = \"poiseuille\", amplitude = 2.0 }\nramp = 1.0");
        let o = Open::new("in", &t, &domain(), 0.1, 3, 20.0);
        assert_eq!((o.axis, o.inward, o.at, o.depth, o.face()), (0, 1.0, 0.0, 3.0 * 0.1, "-x"));
        let mid = Vector::<2>::new(-0.05, 0.5);
        assert_eq!(o.velocity(&mid, 1.0), Vector::<2>::new(2.0, 0.0));
        assert_eq!(
            o.velocity(&mid, 0.5),
            Vector::<2>::new(1.0, 0.0) * (1.0 - (std::f64::consts::FRAC_PI_2).cos())
        );
        assert_eq!(o.velocity(&Vector::<2>::new(-0.05, 0.0), 2.0), Vector::<2>::zeros());
        assert!(o.in_buffer(&mid) && !o.in_buffer(&Vector::<2>::new(0.01, 0.5)) && !o.in_buffer(&Vector::<2>::new(-0.31, 0.5)));
        assert_eq!(o.mirror(&mid), Vector::<2>::new(0.05, 0.5));
        let points = o.buffer_points();
        assert_eq!(points.len(), 3 * 10);
        assert!(points.iter().all(|x| o.in_buffer(x)));
        assert!(points.iter().all(|x| o.station_point(o.station(x))[1] == x[1]));
    }

    #[test]
    fn an_outlet_on_the_upper_face_looks_out_along_plus_x_and_remembers_four_sound_crossings() {
        let o = Open::new("out", &table("outlet", "+x", "pressure = 5.0"), &domain(), 0.1, 3, 5.0);
        assert_eq!((o.inward, o.at, o.pressure, o.relax), (-1.0, 2.0, 5.0, RELAX_CROSSINGS * 2.0 / 5.0));
        assert_eq!(o.outward(), Vector::<2>::new(1.0, 0.0));
        assert!(o.in_buffer(&Vector::<2>::new(2.05, 0.5)) && o.inside(&Vector::<2>::new(1.9, 0.5)) > 0.0);
    }
}
