//! The fluid's initial state set from outside, before the first step, as a case would start
//! in it: the pressure follows from the density by the equation of state, the energy monitor's
//! E₀ and E_ref from the new state, and the Verlet lists are built anew from the new positions.

use super::Simulation;
use crate::domain::Domain;
use crate::particles::Vector;
use crate::{Error, Result};

/// A field of the fluid that can be set before the first step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FluidField {
    /// Positions (m): inside the domain.
    Positions,
    /// Velocities (m/s).
    Velocities,
    /// Densities (kg/m³): positive.
    Density,
}

impl FluidField {
    /// The field's name, as Python spells its attribute.
    pub fn name(self) -> &'static str {
        match self {
            Self::Positions => "positions",
            Self::Velocities => "velocities",
            Self::Density => "density",
        }
    }

    /// Values per particle: `D` for a vector, 1 for the density.
    pub fn width(self, dimension: usize) -> usize {
        match self {
            Self::Density => 1,
            _ => dimension,
        }
    }
}

impl<const D: usize> Simulation<D> {
    /// Replaces `field` of the fluid particles by `values`: one row of
    /// [`FluidField::width`] values per fluid particle, in creation order, flattened row-major.
    /// Refused after the first step, or for the wrong length, a value that is not finite, a
    /// density that is not positive or a position outside the domain; nothing changes then.
    pub fn set_fluid(&mut self, field: FluidField, values: &[f64]) -> Result<()> {
        let name = field.name();
        let (nf, width) = (self.s.n_fluid, field.width(D));
        if self.steps > 0 {
            let why = "can only be set before the first step";
            return Err(Error::invalid(name, format!("values after step {}", self.steps), why));
        }
        if values.len() != nf * width {
            let why = format!("the fluid's {nf} particles need {nf} × {width}");
            return Err(Error::invalid(name, format!("{} values", values.len()), why));
        }
        let rows: Vec<&[f64]> = values.chunks_exact(width).collect();
        let domain = self.s.domain;
        let outside = format!("is outside the domain {:?} to {:?}", domain.lo.as_slice(), domain.hi.as_slice());
        let fault = |row: &[f64]| match field {
            _ if row.iter().any(|x| !x.is_finite()) => Some("is not finite"),
            FluidField::Density if row[0] <= 0.0 => Some("is not positive"),
            FluidField::Positions if !inside(&domain, row) => Some(outside.as_str()),
            _ => None,
        };
        if let Some((i, why)) = rows.iter().enumerate().find_map(|(i, r)| fault(r).map(|w| (i, w))) {
            return Err(Error::invalid(&format!("{name}[{i}]"), format!("{:?}", rows[i]), why));
        }
        let fluid: Vec<usize> = self.creation_order().into_iter().take(nf).collect();
        let p = &mut self.s.particles;
        for (&i, row) in fluid.iter().zip(rows) {
            match field {
                FluidField::Positions => p.pos[i] = Vector::from_column_slice(row),
                FluidField::Velocities => p.vel[i] = Vector::from_column_slice(row),
                FluidField::Density => p.rho[i] = row[0],
            }
        }
        self.pressures();
        if let Some(e) = &self.s.monitors.energy {
            self.s.monitors.energy = e.restart(&self.s.particles, nf);
        }
        if let Some(lists) = &mut self.s.neighbours {
            lists.invalidate();
        }
        Ok(())
    }
}

/// Whether `x` lies in the domain: `lo ≤ x ≤ hi`, below `hi` along periodic axes.
fn inside<const D: usize>(domain: &Domain<D>, x: &[f64]) -> bool {
    (0..D).all(|k| x[k] >= domain.lo[k] && (x[k] < domain.hi[k] || (!domain.periodic[k] && x[k] <= domain.hi[k])))
}
