//! Fluid particles that leave the domain (and its walls' margin, where the grids end): each is
//! removed at the end of the step it left in and counted in `particles_out`, the first named
//! in a warning, unless `monitors.domain = "stop"` makes the first a fault that stops the run
//! ([`Simulation::inspect`]).
//!
//! The arrays close up over the removed particles, keeping the others' order, and are then
//! sorted by cell as at a reorder; the energy monitor's E₀ gives up the energy the particles
//! carried out. In a run split among processes each process drops its own as the sets are
//! rebuilt, all processes at the same step.

use super::open::Arrival;
use super::{Simulation, subdomain};
use crate::decomposition;
use crate::particles::permute;

impl<const D: usize> Simulation<D> {
    /// Removes the fluid particles at the local indices `out` (the process's own, ascending),
    /// which have left the domain. Returns whether any process removed any: the particles are
    /// then numbered anew (sorted by cell, or the sets rebuilt).
    ///
    /// The open boundaries' particles go in the same pass: those at `gone` (ascending, none
    /// of `out`) are removed without a word, and `arrivals` are added.
    pub(super) fn leave(&mut self, out: &[usize], gone: &[usize], arrivals: &[Arrival<D>]) -> bool {
        let comm = subdomain::comm_of(&self.sub);
        if !decomposition::any(comm, !out.is_empty() || !gone.is_empty() || !arrivals.is_empty()) {
            return false;
        }
        if self.particles_out == 0 && !out.is_empty() {
            let first = out.first().map(|&i| {
                let p = &self.s.particles;
                format!(
                    "domain: fluid particle {} {} at step {} (t = {:.6e} s; position {:?}, velocity {:?}); it and every \
                     particle that leaves after it are removed and counted in particles_out (monitors.domain = \"stop\" \
                     stops the run instead); if the flow can reach that place, widen the domain (domain.min, domain.max)",
                    p.id[i],
                    self.left(i),
                    self.steps,
                    self.time,
                    p.pos[i].as_slice(),
                    p.vel[i].as_slice()
                )
            });
            self.warnings.extend(decomposition::first(comm, first.as_deref()));
        }
        self.particles_out += decomposition::sum(comm, &[out.len() as f64])[0] as u64;
        if let Some(e) = &mut self.s.monitors.energy {
            let carried: f64 = out.iter().map(|&i| e.of(&self.s.particles, i)).sum();
            e.take_out(decomposition::sum(comm, &[carried])[0]);
        }
        if self.sub.is_some() {
            self.rebuild_without(out);
        } else {
            let mut all: Vec<usize> = out.iter().chain(gone).copied().collect();
            all.sort_unstable();
            self.close_up(&all);
            self.arrive(arrivals);
            self.reorder();
        }
        true
    }

    /// Drops the fluid particles at `out` (ascending) from the arrays, the others keeping their
    /// order, with their earlier steps' rates.
    fn close_up(&mut self, out: &[usize]) {
        let (nf, nr) = (self.s.n_fluid, self.n_real);
        let mut gone = out.iter().copied().peekable();
        let keep: Vec<usize> = (0..nr).filter(|&i| gone.next_if_eq(&i).is_none()).collect();
        let fluid = nf - out.len();
        let p = &mut self.s.particles;
        p.truncate(nr);
        p.permute(0, &keep);
        p.truncate(keep.len());
        for e in &mut self.earlier {
            permute(&mut e.drho, 0, &keep);
            e.drho.truncate(keep.len());
            permute(&mut e.acc, 0, &keep[..fluid]);
            e.acc.truncate(fluid);
        }
        self.s.n_fluid = fluid;
        self.s.n_moving -= out.len();
        self.n_real = keep.len();
        self.drho.truncate(self.n_real);
        self.acc.truncate(fluid);
        if let Some(lists) = &mut self.s.neighbours {
            lists.renumber(fluid, fluid);
        }
    }
}
