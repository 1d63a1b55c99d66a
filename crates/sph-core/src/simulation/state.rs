//! A simulation's evolving state out to a [`Checkpoint`] and back in.
//!
//! The scene (kernel, passes, walls, monitors' bounds) is rebuilt from the case; what a
//! checkpoint holds is what the steps change, with the earlier steps' rates where the scheme
//! reuses them. The scratch arrays of a step (`x0`, sums, rates of the other schemes),
//! the cell grid and the Verlet lists are rebuilt by the next step before they are read (the
//! lists' order, and so the sums, do not depend on when they were built), and mirror particles
//! at its first evaluation, so they are left out.

use std::path::Path;

use serde::ser::{SerializeSeq, SerializeStruct};
use serde::{Serialize, Serializer};

use super::{Earlier, Simulation};
use crate::checkpoint::{Checkpoint, ParticleState};
use crate::particles::{Kind, Particles, Vector};
use crate::{Error, Result};

fn misfit(what: impl std::fmt::Display) -> Error {
    Error::Checkpoint(format!("the checkpoint does not fit the scene: {what}"))
}

/// The components of `v`, row by row, in a vector of exactly their size.
fn flatten<const D: usize>(v: &[Vector<D>]) -> Vec<f64> {
    let mut flat = Vec::with_capacity(v.len() * D);
    flat.extend(v.iter().flat_map(|x| x.iter().copied()));
    flat
}

/// Vectors serialised as their components row by row, as [`flatten`] lays them out.
struct Flat<'a, const D: usize>(&'a [Vector<D>]);

impl<const D: usize> Serialize for Flat<'_, D> {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        let mut seq = s.serialize_seq(Some(self.0.len() * D))?;
        for x in self.0.iter().flat_map(|v| v.iter()) {
            seq.serialize_element(x)?;
        }
        seq.end()
    }
}

/// The particles `..n` of a run, serialised as their [`ParticleState`] would be.
struct ParticleView<'a, const D: usize> {
    p: &'a Particles<D>,
    n: usize,
}

impl<const D: usize> Serialize for ParticleView<'_, D> {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        let (p, n) = (self.p, self.n);
        let mut st = s.serialize_struct("ParticleState", 8)?;
        st.serialize_field("pos", &Flat(&p.pos[..n]))?;
        st.serialize_field("vel", &Flat(&p.vel[..n]))?;
        st.serialize_field("rho", &p.rho[..n])?;
        st.serialize_field("p", &p.p[..n])?;
        st.serialize_field("mass", &p.mass[..n])?;
        st.serialize_field("kind", &Kinds(&p.kind[..n]))?;
        st.serialize_field("plane", &p.plane[..n])?;
        st.serialize_field("id", &p.id[..n])?;
        st.end()
    }
}

/// Particle kinds serialised as [`ParticleState::kind`] holds them, 0 fluid and 1 wall.
struct Kinds<'a>(&'a [Kind]);

impl Serialize for Kinds<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.collect_seq(self.0.iter().map(|&k| k as u8))
    }
}

/// The earlier steps' rates, serialised as their [`crate::checkpoint::EarlierRates`] would be.
struct EarlierView<'a, const D: usize>(&'a [Earlier<D>]);

impl<const D: usize> Serialize for EarlierView<'_, D> {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.collect_seq(self.0.iter().map(|e| (e.dt, &e.drho, Flat(&e.acc))))
    }
}

impl<const D: usize> Simulation<D> {
    /// Writes the checkpoint of the run now to `path`, its particles and rates serialised from
    /// the state itself rather than from a copy; collective where the run is split, and written
    /// by process 0, which alone holds the gathered state.
    pub fn write_checkpoint(&self, case: &str, path: &Path) -> Result<()> {
        match self.sub {
            Some(_) => {
                let merged = self.merged_checkpoint(case);
                match super::subdomain::comm_of(&self.sub).rank() {
                    0 => merged.write(path),
                    _ => Ok(()),
                }
            }
            None => self.checkpoint_view(case).write(path),
        }
    }

    /// The checkpoint of the run now, of views of its particles and rates.
    fn checkpoint_view(&self, case: &str) -> Checkpoint<ParticleView<'_, D>, EarlierView<'_, D>> {
        let particles = ParticleView {
            p: &self.s.particles,
            n: self.n_real,
        };
        self.checkpoint_with(case, particles, EarlierView(&self.earlier))
    }

    /// The state now, of a run of the case whose [`crate::checkpoint::case_text`] is `case`.
    /// Collective where the run is split among processes: process 0 gets the whole state.
    pub fn checkpoint(&self, case: &str) -> Checkpoint {
        match self.sub {
            Some(_) => self.merged_checkpoint(case),
            None => self.checkpoint_of(case, &self.s.particles, self.n_real, &self.earlier),
        }
    }

    /// The checkpoint with the particles `..n` of `p` and the `earlier` steps' rates.
    pub(super) fn checkpoint_of(&self, case: &str, p: &Particles<D>, n: usize, earlier: &[Earlier<D>]) -> Checkpoint {
        let flat = |v: &[Vector<D>]| flatten(&v[..n]);
        let particles = ParticleState {
            pos: flat(&p.pos),
            vel: flat(&p.vel),
            rho: p.rho[..n].to_vec(),
            p: p.p[..n].to_vec(),
            mass: p.mass[..n].to_vec(),
            kind: p.kind[..n].iter().map(|&k| k as u8).collect(),
            plane: p.plane[..n].to_vec(),
            id: p.id[..n].to_vec(),
        };
        let earlier = earlier.iter().map(|e| (e.dt, e.drho.clone(), flatten(&e.acc))).collect();
        self.checkpoint_with(case, particles, earlier)
    }

    /// The checkpoint of the run now with these particles and earlier steps' rates.
    fn checkpoint_with<P, E>(&self, case: &str, particles: P, earlier_rates: E) -> Checkpoint<P, E> {
        Checkpoint {
            case: case.to_string(),
            dimension: D,
            time: self.time,
            steps: self.steps,
            particles,
            interactions: self.interactions,
            gathers: self.gathers,
            max_accel: self.max_accel,
            errors: self.errors.clone(),
            profiles: self.profiles.clone(),
            next_report: self.next_report,
            diagnosis: self.diagnosis.clone(),
            tripped: self.tripped,
            wall_seconds: self.wall_seconds,
            dt_min: self.dt_min,
            dt_max: self.dt_max,
            limited_by: self.limited_by,
            last_dt: self.last_dt,
            averaging: self.s.averaging.as_ref().map(|g| g.state()),
            profile_grid: self.profile_grid.as_ref().map(|g| g.state()),
            lost: self.lost.clone(),
            crossings: self.crossings.clone(),
            peaks: self.peaks,
            warnings: self.warnings.clone(),
            particles_out: self.particles_out,
            probes: self.s.probes.samples().into_iter().cloned().collect(),
            decay: self.decay,
            initial_energy: self.s.monitors.energy.as_ref().map(|e| e.initial),
            earlier_rates,
            tiles: self.s.neighbours.as_ref().and_then(|l| l.tiles().cloned()),
            open: self.open.clone(),
            next_id: self.next_id,
        }
    }

    /// Replaces the state by the checkpoint's. The caller checks that the checkpoint is of this
    /// scene's case ([`crate::AnySimulation::resume`] does); a state of another size is refused.
    pub fn resume(&mut self, c: Checkpoint) -> Result<()> {
        let q = c.particles;
        if c.dimension != D {
            return Err(misfit(format!("it is {}D, the scene {D}D", c.dimension)));
        }
        // the scene's walls stay; of the fluid it was built with, some may have left
        let (created, walls, moving) = (self.lost.len(), self.n_real - self.s.n_fluid, self.s.n_moving - self.s.n_fluid);
        let n = q.rho.len();
        let nf = q.kind.iter().take_while(|&&k| k == Kind::Fluid as u8).count();
        let sizes = [
            q.pos.len() / D,
            q.vel.len() / D,
            q.p.len(),
            q.mass.len(),
            q.kind.len(),
            q.plane.len(),
            q.id.len(),
        ];
        if q.pos.len() != n * D || sizes.iter().any(|&m| m != n) || n - nf != walls || (nf > created && self.s.open.is_empty()) {
            return Err(misfit(format!(
                "{nf} fluid and {} wall particles where the scene has {created} and {walls}",
                n - nf
            )));
        }
        // particles that entered through an inlet have ids after all the scene's
        let entered = !self.s.open.is_empty() && c.lost.len() >= created && c.next_id as usize >= c.lost.len();
        if c.lost.len() != created && !entered {
            return Err(misfit(format!("{} fluid particles where the scene has {created}", c.lost.len())));
        }
        if c.open.len() != self.open.len() {
            return Err(misfit(format!(
                "{} open boundaries where the scene has {}",
                c.open.len(),
                self.open.len()
            )));
        }
        let vectors = |flat: &[f64]| flat.chunks_exact(D).map(Vector::<D>::from_column_slice).collect::<Vec<_>>();
        let most = if self.s.tableau.multistep { 2 } else { 0 };
        if c.earlier_rates.len() > most {
            return Err(misfit(format!(
                "it holds the rates of {} earlier steps where the scheme reuses {most}",
                c.earlier_rates.len()
            )));
        }
        let mut earlier = Vec::with_capacity(most);
        for (dt, drho, acc) in c.earlier_rates {
            if drho.len() != n || acc.len() != nf * D {
                return Err(misfit("the earlier steps' rates are of another size"));
            }
            earlier.push(Earlier {
                dt,
                drho,
                acc: vectors(&acc),
            });
        }
        if c.tiles.as_ref().is_some_and(|t| !t.well_formed() || t.fluid() != nf) {
            return Err(misfit("its tiles do not cover the fluid"));
        }
        let kind = q
            .kind
            .iter()
            .map(|&k| match k {
                0 => Ok(Kind::Fluid),
                1 => Ok(Kind::Wall),
                _ => Err(misfit(format!("particle kind {k}"))),
            })
            .collect::<Result<Vec<_>>>()?;
        let p = &mut self.s.particles;
        p.truncate(0);
        p.pos = vectors(&q.pos);
        p.vel = vectors(&q.vel);
        p.rho = q.rho;
        p.p = q.p;
        p.mass = q.mass;
        p.kind = kind;
        p.plane = q.plane;
        p.id = q.id;
        let grids = [
            (self.s.averaging.as_mut(), c.averaging, "background grid"),
            (self.profile_grid.as_mut(), c.profile_grid, "profile grid"),
        ];
        for (grid, state, name) in grids {
            match (grid, state) {
                (Some(g), Some(s)) => g.set_state(s).ok_or_else(|| misfit(format!("the {name} has another size")))?,
                (None, None) => {}
                _ => return Err(misfit(format!("the {name} is in one and not the other"))),
            }
        }
        self.s.probes.set_series(c.probes).map_err(misfit)?;
        if let (Some(e), Some(initial)) = (&mut self.s.monitors.energy, c.initial_energy) {
            e.initial = initial;
        }
        self.time = c.time;
        self.steps = c.steps;
        self.interactions = c.interactions;
        self.gathers = c.gathers;
        self.max_accel = c.max_accel;
        self.errors = c.errors;
        self.profiles = c.profiles;
        self.next_report = c.next_report;
        self.decay = c.decay;
        self.diagnosis = c.diagnosis;
        self.tripped = c.tripped;
        self.wall_seconds = c.wall_seconds;
        self.dt_min = c.dt_min;
        self.dt_max = c.dt_max;
        self.limited_by = c.limited_by;
        self.last_dt = c.last_dt;
        self.earlier = earlier;
        self.lost = c.lost;
        self.crossings = c.crossings;
        self.peaks = c.peaks;
        self.warnings = c.warnings;
        self.particles_out = c.particles_out;
        self.open = c.open;
        if c.next_id > 0 {
            self.next_id = c.next_id;
        }
        (self.s.n_fluid, self.s.n_moving, self.n_real) = (nf, nf + moving, n);
        self.drho.resize(n, 0.0);
        self.acc.resize(nf, Vector::zeros());
        if let Some(lists) = &mut self.s.neighbours {
            lists.renumber(nf, nf);
            lists.set_tiles(c.tiles);
        }
        Ok(())
    }
}
