//! The open boundaries in time ([`crate::scene::open`] for the method): at each evaluation the
//! buffers' particles take their velocity and density from the boundary and the fluid, and
//! keep them through the step (their rates are zero, and the shifting pass leaves them); at
//! the end of each step the particles that crossed a face are counted, a particle that
//! entered from an inlet's buffer is replaced a buffer depth behind, and one that went a
//! buffer depth past an outlet (or back into an inlet's buffer) is removed.
//!
//! The sums run over the particles in index order, one thread: the same bits on any thread
//! count. New particles take ids after every id so far.

use std::collections::HashMap;

use serde::{Deserialize, Serialize};

use super::Simulation;
use crate::config::OpenKind;
use crate::kernel::{Kernel, Smoothing};
use crate::particles::Vector;
use crate::report::OpenSummary;
use crate::scene::open::behind;

/// What an open boundary has let through (kg; per metre of depth in 2D), and an outlet's mean
/// outflow speed at each of its stations.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct OpenRecord {
    pub mass_in: f64,
    pub mass_out: f64,
    pub mean: Vec<f64>,
    /// The outflow speed at each station at the last evaluation (not part of the state: each
    /// step's evaluations set it before it is read).
    #[serde(skip)]
    pub sampled: Vec<f64>,
}

/// A particle that enters the fluid: position, velocity, density, mass.
pub(super) type Arrival<const D: usize> = (Vector<D>, Vector<D>, f64, f64);

impl<const D: usize> Simulation<D> {
    /// Sets the buffers' particles for an evaluation at time `t`, the fluid's pressures set:
    /// an inlet's velocity prescribed and its pressure the fluid's at the mirror image; an
    /// outlet's velocity the fluid's there and its pressure p_out + ρ₀c₀(uₙ − ūₙ).
    pub(super) fn set_buffers(&mut self, t: f64) {
        if self.s.open.is_empty() {
            return;
        }
        let kernel = Smoothing::<D>::with_shape(self.s.kernel, self.s.h);
        let radius = kernel.radius();
        let (nf, eos, volume) = (self.s.n_fluid, self.s.eos, self.s.spacing.powi(D as i32));
        let open = &self.s.open;
        let p = &mut self.s.particles;
        let cell = |x: &Vector<D>| -> [i64; D] { std::array::from_fn(|k| (x[k] / radius).floor() as i64) };
        // the fluid within reach of the mirror images, by cell
        let mut cells: HashMap<[i64; D], Vec<usize>> = HashMap::new();
        for i in 0..nf {
            let x = &p.pos[i];
            let near = open.iter().any(|o| o.inside(x) < o.depth + radius);
            if near && !behind(open, x) {
                cells.entry(cell(x)).or_default().push(i);
            }
        }
        // Shepard averages at y: (pressure, velocity), none where no fluid is within reach
        let average = |y: &Vector<D>, pos: &[Vector<D>], pr: &[f64], vel: &[Vector<D>]| -> Option<(f64, Vector<D>)> {
            let c = cell(y);
            let (mut w_sum, mut p_sum, mut v_sum) = (0.0, 0.0, Vector::<D>::zeros());
            for offset in 0..3usize.pow(D as u32) {
                let key: [i64; D] = std::array::from_fn(|k| c[k] + (offset / 3usize.pow(k as u32) % 3) as i64 - 1);
                for &j in cells.get(&key).into_iter().flatten() {
                    let r = (y - pos[j]).norm();
                    if r < radius {
                        let w = kernel.w(r);
                        (w_sum, p_sum, v_sum) = (w_sum + w, p_sum + w * pr[j], v_sum + vel[j] * w);
                    }
                }
            }
            (w_sum > 0.0).then(|| (p_sum / w_sum, v_sum / w_sum))
        };
        for (o, record) in open.iter().zip(&mut self.open) {
            let outward = o.outward();
            if o.kind == OpenKind::Outlet {
                record.sampled = (0..o.stations())
                    .map(|s| {
                        let x = o.station_point(s);
                        average(&x, &p.pos, &p.p, &p.vel).map_or(0.0, |(_, v)| v.dot(&outward))
                    })
                    .collect();
                if record.mean.is_empty() {
                    record.mean = record.sampled.clone();
                }
            }
            for i in (0..nf).filter(|&i| o.in_buffer(&p.pos[i])) {
                let x = p.pos[i];
                let fluid = average(&o.mirror(&x), &p.pos, &p.p, &p.vel);
                let (v, pressure) = match o.kind {
                    OpenKind::Inlet => (o.velocity(&x, t), fluid.map_or(p.p[i], |f| f.0)),
                    OpenKind::Outlet => {
                        // straight out: a buffer particle feels no force that would keep it
                        // off a wall
                        let v = outward * fluid.map_or(p.vel[i], |f| f.1).dot(&outward);
                        let mean = record.mean[o.station(&x)];
                        (v, o.pressure + eos.rho0 * eos.c0 * (v.dot(&outward) - mean))
                    }
                };
                p.vel[i] = v;
                p.rho[i] = eos.density(pressure);
                p.p[i] = eos.pressure(p.rho[i]);
                if o.kind == OpenKind::Inlet {
                    // the lattice of the buffer holds fluid of this density
                    p.mass[i] = p.rho[i] * volume;
                }
            }
        }
    }

    /// Zeroes the rates of the buffers' particles: they keep the state [`Self::set_buffers`]
    /// gave them.
    pub(super) fn hold_buffers(&mut self) {
        if self.s.open.is_empty() {
            return;
        }
        for i in 0..self.s.n_fluid {
            if behind(&self.s.open, &self.s.particles.pos[i]) {
                self.acc[i] = Vector::zeros();
                self.drho[i] = 0.0;
            }
        }
    }

    /// The crossings of the step just taken (of `dt`; the particles' places at its start in
    /// `x0`): each open boundary's counts, the outlets' means, and the fluid particles to
    /// remove (ascending) and to add.
    pub(super) fn cross_open(&mut self, dt: f64) -> (Vec<usize>, Vec<Arrival<D>>) {
        let (mut gone, mut arrivals) = (Vec::new(), Vec::new());
        if self.s.open.is_empty() {
            return (gone, arrivals);
        }
        let p = &self.s.particles;
        for (o, record) in self.s.open.iter().zip(&mut self.open) {
            let weight = (dt / o.relax).min(1.0);
            for (m, s) in record.mean.iter_mut().zip(&record.sampled) {
                *m += (s - *m) * weight;
            }
            for i in 0..self.s.n_fluid {
                let (before, after) = (o.inside(&self.x0[i]), o.inside(&p.pos[i]));
                match (o.kind, before >= 0.0, after >= 0.0) {
                    (OpenKind::Inlet, false, true) => {
                        record.mass_in += p.mass[i];
                        let mut x = p.pos[i];
                        x[o.axis] -= o.inward * o.depth;
                        arrivals.push((x, p.vel[i], p.rho[i], p.mass[i]));
                    }
                    (OpenKind::Inlet, true, false) => {
                        record.mass_in -= p.mass[i];
                        gone.push(i);
                    }
                    (OpenKind::Outlet, true, false) => record.mass_out += p.mass[i],
                    (OpenKind::Outlet, false, true) => record.mass_out -= p.mass[i],
                    _ => {}
                }
                if o.kind == OpenKind::Outlet && after < -o.depth {
                    gone.push(i);
                }
            }
        }
        gone.sort_unstable();
        gone.dedup();
        (gone, arrivals)
    }

    /// Adds fluid particles (after the fluid, before the walls), with new ids.
    pub(super) fn arrive(&mut self, arrivals: &[Arrival<D>]) {
        if arrivals.is_empty() {
            return;
        }
        let (nf, nr, k) = (self.s.n_fluid, self.n_real, arrivals.len());
        let eos = self.s.eos;
        let p = &mut self.s.particles;
        p.truncate(nr);
        for &(x, v, rho, mass) in arrivals {
            p.push(crate::particles::Kind::Fluid, x, v, rho, mass, crate::particles::NO_PLANE);
            let last = p.len() - 1;
            p.p[last] = eos.pressure(rho);
        }
        for (j, id) in p.id[nr..].iter_mut().enumerate() {
            *id = self.next_id + j as u32;
        }
        self.next_id += k as u32;
        self.lost.resize(self.next_id as usize, false);
        // the new particles move to the end of the fluid, the walls after them
        let order: Vec<usize> = (nr..nr + k).chain(nf..nr).collect();
        p.permute(nf, &order);
        for e in &mut self.earlier {
            e.drho.resize(nr + k, 0.0);
            crate::particles::permute(&mut e.drho, nf, &order);
            e.acc.resize(nf + k, Vector::zeros());
        }
        self.s.n_fluid += k;
        self.s.n_moving += k;
        self.n_real += k;
        self.drho.resize(self.n_real, 0.0);
        self.acc.resize(self.s.n_fluid, Vector::zeros());
        if let Some(lists) = &mut self.s.neighbours {
            lists.renumber(self.s.n_fluid, self.s.n_fluid);
        }
    }

    /// The open boundaries' summaries: mass in and out, and the mass in each buffer.
    pub(super) fn open_summaries(&self) -> Vec<OpenSummary> {
        let p = &self.s.particles;
        (self.s.open.iter().zip(&self.open))
            .map(|(o, r)| OpenSummary {
                name: o.name.clone(),
                kind: o.kind.name().into(),
                mass_in: r.mass_in,
                mass_out: r.mass_out,
                buffer_mass: (0..self.s.n_fluid).filter(|&i| o.in_buffer(&p.pos[i])).map(|i| p.mass[i]).sum(),
            })
            .collect()
    }

    /// The mass of the fluid inside the domain (none behind an open face).
    pub fn fluid_mass(&self) -> f64 {
        let p = &self.s.particles;
        (0..self.own_fluid())
            .filter(|&i| !behind(&self.s.open, &p.pos[i]))
            .map(|i| p.mass[i])
            .sum()
    }
}
