//! The pair loop: continuity (eq. 8) and momentum (eq. 9) with the scene's terms.
//!
//! dρₐ/dt = Σ_b m_b (vₐ − v_b) · ∇ₐWₐ_b + diffusion,
//! dvₐ/dt = −Σ_b m_b (pₐ/ρₐ² + p_b/ρ_b²) ∇ₐWₐ_b + viscosity.
//!
//! The paper's eq. 8 writes (v_b − vₐ), which with ∇ₐ gives the wrong sign: a converging flow
//! must gain density. The loop is generic over the terms, so a scene's choice is compiled in: a
//! term the scene leaves out ([`super::viscosity::Inviscid`], [`super::diffusion::NoDiffusion`])
//! costs nothing.
//!
//! A pair (a, b) gives C = vₐ_b · ∇ₐWₐ_b (C_ba = C), the diffusion D_ab (D_ba = −D_ab) and the
//! acceleration K_ab = −(pₐ/ρₐ² + p_b/ρ_b²) ∇ₐWₐ_b + viscosity (K_ba = −K_ab), so that
//!
//! dρₐ/dt += m_b (C + D_ab / ρ_b), dρ_b/dt += mₐ (C − D_ab / ρₐ),
//! dvₐ/dt += m_b K_ab, dv_b/dt −= mₐ K_ab.
//!
//! With Verlet lists each pair of fluid particles is evaluated once and adds to both
//! ([`PairRates::fluid_pairs`]); with a cell sweep (mirror scenes, whose images receive nothing)
//! each fluid particle gathers from all its neighbours. Wall particles always gather their
//! continuity, and a fluid particle takes its wall neighbours' terms on its own side only.
//! Either way the summation order is fixed by the state alone: the results do not depend on
//! the thread count.

use rayon::prelude::*;

use super::diffusion::DensityDiffusion;
use super::viscosity::Viscosity;
use super::walls::NoSlip;
use super::{Pair, Side};
use crate::kernel::Kernel;
use crate::neighbours::{NeighbourList, Neighbours};
use crate::particles::{Particles, Vector};
use crate::pool::{Cheap, MIN_LEN};
use crate::tiles::{PHASES, Tiles, carve};

/// Computes the rates of change of a scene's particles.
pub trait Rates<const D: usize>: Send + Sync {
    /// Names of the pair terms, as listed in summary.json's `passes`.
    fn names(&self) -> Vec<&'static str>;

    /// Fills `drho` for the particles `0..n_real` (fluid, then wall) and `acc` for the fluid
    /// particles `0..n_fluid`, from pressures already in `particles.p`, with `scratch` for the
    /// per-particle factors.
    fn compute(
        &self,
        particles: &Particles<D>,
        neighbours: Neighbours<'_, D>,
        n_fluid: usize,
        scratch: &mut Scratch,
        drho: &mut [f64],
        acc: &mut [Vector<D>],
    ) -> Evaluation;

    /// The force each fluid–wall pair puts on its wall particle, from pressures already in
    /// `particles.p`: the opposite of what the fluid particle a takes from wall particle b,
    /// F_b = −mₐ m_b K_ab, and its pressure part mₐ m_b (pₐ/ρₐ² + p_b/ρ_b²) ∇ₐWₐ_b.
    fn wall_pair_forces(&self, particles: &Particles<D>, neighbours: Neighbours<'_, D>, n_fluid: usize) -> Vec<WallPairForce<D>>;
}

/// The force of one fluid particle on one wall particle ([`Rates::wall_pair_forces`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallPairForce<const D: usize> {
    /// The fluid particle's and the wall particle's indices.
    pub fluid: usize,
    pub wall: usize,
    pub total: Vector<D>,
    pub pressure: Vector<D>,
}

/// What one evaluation of the pair loop did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Evaluation {
    /// Pair evaluations, each pair counted once per particle it acts on.
    pub interactions: u64,
    /// Whether the fluid particles gathered from all their neighbours (a cell sweep, or Verlet
    /// lists whose pairs reach a block or further) instead of taking each pair once.
    pub gathered: bool,
}

/// Buffers for the per-particle factors 1/ρ and p/ρ², kept from one evaluation to the next so
/// that the step loop allocates nothing.
#[derive(Clone, Debug, Default)]
pub struct Scratch {
    inv_rho: Vec<f64>,
    p_rho2: Vec<f64>,
}

/// The pair loop specialised for one kernel and one set of terms.
pub struct PairRates<K, V, F, N> {
    pub kernel: K,
    pub viscosity: V,
    pub diffusion: F,
    pub no_slip: N,
    /// See [`super::eta2`].
    pub eta2: f64,
}

/// The particle fields the pair terms read, as slices of one length (one bounds check per
/// neighbour covers them all), with 1/ρ and p/ρ² computed once per particle.
struct Fields<'a, const D: usize> {
    particles: &'a Particles<D>,
    pos: &'a [Vector<D>],
    vel: &'a [Vector<D>],
    rho: &'a [f64],
    mass: &'a [f64],
    inv_rho: &'a [f64],
    p_rho2: &'a [f64],
}

impl<'a, const D: usize> Fields<'a, D> {
    fn new(particles: &'a Particles<D>, scratch: &'a mut Scratch) -> Self {
        let n = particles.len();
        let rho = &particles.rho[..n];
        scratch.inv_rho.resize(n, 0.0);
        scratch.p_rho2.resize(n, 0.0);
        scratch
            .inv_rho
            .par_iter_mut()
            .zip(scratch.p_rho2.par_iter_mut())
            .zip(rho.par_iter().zip(&particles.p[..n]))
            .cheap()
            .for_each(|((i, q), (r, p))| {
                *i = 1.0 / r;
                *q = p * *i * *i;
            });
        Self {
            particles,
            pos: &particles.pos[..n],
            vel: &particles.vel[..n],
            rho,
            mass: &particles.mass[..n],
            inv_rho: &scratch.inv_rho,
            p_rho2: &scratch.p_rho2,
        }
    }

    #[inline(always)]
    fn side(&self, b: usize) -> Side {
        Side {
            rho: self.rho[b],
            inv_rho: self.inv_rho[b],
            m: self.mass[b],
        }
    }
}

/// Zeroes the rates a symmetric sum adds into.
fn clear<const D: usize>(drho: &mut [f64], acc: &mut [Vector<D>]) {
    drho.par_iter_mut()
        .zip(acc)
        .cheap()
        .for_each(|(d, a)| (*d, *a) = (0.0, Vector::zeros()));
}

/// Fluid particles per block of the symmetric sum: fixed by their number alone, a sixteenth
/// of them within [`MIN_BLOCK`, `MAX_BLOCK`], so that the number of blocks (and of units that
/// can run at once, half of it) grows with the particle count past 16 · `MAX_BLOCK`.
fn block_size(n_fluid: usize) -> usize {
    n_fluid.div_ceil(16).clamp(MIN_BLOCK, MAX_BLOCK)
}

const MIN_BLOCK: usize = 256;
/// 131 blocks, 65 or 66 units per phase, at 10⁶ fluid particles.
const MAX_BLOCK: usize = 7680;
/// The fewest blocks of a symmetric sum widened for far-reaching pairs (two units per phase);
/// with fewer, the fluid gathers, unless it has no more than [`MIN_LEN`] particles (where one
/// thread serves about as well as many) and takes its pairs in fewer blocks, or one.
const MIN_WIDE_BLOCKS: usize = 4;

/// The block size of the symmetric sum over `lists` at `pos`: [`block_size`], or where pairs
/// reach that far in index (neighbouring rows of cells are far apart in index where the fluid
/// is wide, and a plane of cells apart in 3D) the size of the most blocks that no pair
/// reaches across, a multiple of [`MIN_WIDE_BLOCKS`] so that the two phases' units share out
/// evenly (`None`: the gather). It depends on the positions only, not on when the lists were
/// built, so a resumed run sums in the same order.
fn pair_block<const D: usize>(lists: &NeighbourList<D>, pos: &[Vector<D>], n_fluid: usize) -> Option<usize> {
    let block = block_size(n_fluid);
    let span = lists.pair_span(pos, block);
    if span < block {
        return Some(block);
    }
    // k blocks of ⌈n/k⌉ hold every pair where k · span < n
    let k = ((n_fluid - 1) / span).min(n_fluid.div_ceil(block) - 1);
    if k >= MIN_WIDE_BLOCKS {
        Some(n_fluid.div_ceil(k - k % MIN_WIDE_BLOCKS))
    } else {
        (n_fluid <= MIN_LEN).then(|| n_fluid.div_ceil(k.max(1)))
    }
}

impl<const D: usize, K, V, F, N> Rates<D> for PairRates<K, V, F, N>
where
    K: Kernel,
    V: Viscosity<D>,
    F: DensityDiffusion<D>,
    N: NoSlip<D>,
{
    fn names(&self) -> Vec<&'static str> {
        let mut names = vec!["continuity", "pressure_gradient"];
        names.extend(self.viscosity.names());
        names.extend(self.diffusion.names());
        names
    }

    fn compute(
        &self,
        particles: &Particles<D>,
        neighbours: Neighbours<'_, D>,
        n_fluid: usize,
        scratch: &mut Scratch,
        drho: &mut [f64],
        acc: &mut [Vector<D>],
    ) -> Evaluation {
        let f = Fields::new(particles, scratch);
        let (drho_fluid, drho_wall) = drho.split_at_mut(n_fluid);
        let acc = &mut acc[..n_fluid];
        let fluid = || match neighbours {
            Neighbours::Lists(lists) => {
                let n_own = lists.split().min(n_fluid);
                match lists.tiles().filter(|_| lists.tiles_hold(f.pos)) {
                    Some(tiles) => (self.tile_pairs(&f, lists, tiles, drho_fluid, acc), false),
                    // pairs reaching a block or further would write outside the two blocks of a unit
                    None => match pair_block(lists, f.pos, n_own) {
                        Some(block) => (self.fluid_pairs(&f, lists, block, n_own, drho_fluid, acc), false),
                        None => (self.fluid_rows(&f, neighbours, n_own, drho_fluid, acc), true),
                    },
                }
            }
            Neighbours::Cells(_) => (self.fluid_rows(&f, neighbours, n_fluid, drho_fluid, acc), true),
        };
        // the walls' rows beside the fluid's: one parallel region for both
        let ((fluid, gathered), walls) = rayon::join(fluid, || self.wall_rows(&f, neighbours, n_fluid, drho_wall));
        Evaluation {
            interactions: fluid + walls,
            gathered,
        }
    }

    fn wall_pair_forces(&self, particles: &Particles<D>, neighbours: Neighbours<'_, D>, n_fluid: usize) -> Vec<WallPairForce<D>> {
        let mut scratch = Scratch::default();
        let f = Fields::new(particles, &mut scratch);
        (0..n_fluid)
            .into_par_iter()
            .with_min_len(256)
            .flat_map_iter(|a| {
                let (va, side_a) = (f.vel[a], f.side(a));
                let mut out = Vec::new();
                neighbours.for_each(a, f.pos, |b, r_ab, r2| {
                    if b >= n_fluid {
                        let pair = self.pair(r_ab, r2, va - f.vel[b], side_a, f.side(b));
                        let (_, k) = self.one_sided(&f, a, b, &pair, true);
                        out.push(WallPairForce {
                            fluid: a,
                            wall: b,
                            total: -k * f.mass[a],
                            pressure: pair.grad * ((f.p_rho2[a] + f.p_rho2[b]) * f.mass[a] * f.mass[b]),
                        });
                    }
                });
                out
            })
            .collect()
    }
}

impl<K: Kernel, V, F, N> PairRates<K, V, F, N> {
    /// The pair (a, b) from the neighbour search's rₐ_b and r².
    #[inline(always)]
    fn pair<const D: usize>(&self, r_ab: Vector<D>, r2: f64, v_ab: Vector<D>, a: Side, b: Side) -> Pair<D> {
        Pair::new(r_ab, r2, self.kernel.grad_factor(r2.sqrt()), self.eta2, v_ab, a, b)
    }

    /// C, D_ab and K_ab of the pair, with `v_visc` the relative velocity the viscous term sees,
    /// `p_sum` = pₐ/ρₐ² + p_b/ρ_b², and b a wall particle where `wall`.
    #[inline(always)]
    fn terms<const D: usize>(&self, pair: &Pair<D>, v_visc: &Vector<D>, p_sum: f64, wall: bool) -> (f64, f64, Vector<D>)
    where
        V: Viscosity<D>,
        F: DensityDiffusion<D>,
        N: NoSlip<D>,
    {
        let c = pair.v_ab.dot(&pair.grad);
        let (d, viscous) = if wall {
            (self.diffusion.drho_wall(pair), self.viscosity.accel_wall(pair, v_visc))
        } else {
            (self.diffusion.drho(pair), self.viscosity.accel(pair, v_visc))
        };
        let k = viscous - pair.grad * p_sum;
        (c, d, k)
    }

    /// The terms of fluid particle a with neighbour b, a wall particle where `wall`, on a's
    /// side: (dρₐ, dvₐ) contributions.
    #[inline(always)]
    fn one_sided<const D: usize>(&self, f: &Fields<'_, D>, a: usize, b: usize, pair: &Pair<D>, wall: bool) -> (f64, Vector<D>)
    where
        V: Viscosity<D>,
        F: DensityDiffusion<D>,
        N: NoSlip<D>,
    {
        let v_visc = self.no_slip.relative_velocity(a, b, f.particles, pair);
        let (c, d, k) = self.terms(pair, &v_visc, f.p_rho2[a] + f.p_rho2[b], wall);
        (pair.b.m * (c + pair.b.inv_rho * d), k * pair.b.m)
    }

    /// Each of the first `n_own` fluid particles gathers from all its neighbours; the rest (a
    /// split run's halo, whose rates are their owners') get none.
    fn fluid_rows<const D: usize>(
        &self,
        f: &Fields<'_, D>,
        neighbours: Neighbours<'_, D>,
        n_own: usize,
        drho: &mut [f64],
        acc: &mut [Vector<D>],
    ) -> u64
    where
        V: Viscosity<D>,
        F: DensityDiffusion<D>,
        N: NoSlip<D>,
    {
        let n_fluid = drho.len();
        drho[n_own..].iter_mut().for_each(|d| *d = 0.0);
        acc[n_own..].iter_mut().for_each(|a| *a = Vector::zeros());
        drho[..n_own]
            .par_iter_mut()
            .zip(&mut acc[..n_own])
            .enumerate()
            .with_min_len(256)
            .map(|(a, (dr, ac))| {
                let (va, side_a) = (f.vel[a], f.side(a));
                let (mut sum_rho, mut sum_acc, mut count) = (0.0, Vector::<D>::zeros(), 0u64);
                neighbours.for_each(a, f.pos, |b, r_ab, r2| {
                    let pair = self.pair(r_ab, r2, va - f.vel[b], side_a, f.side(b));
                    let (r, v) = self.one_sided(f, a, b, &pair, b >= n_fluid);
                    sum_rho += r;
                    sum_acc += v;
                    count += 1;
                });
                *dr = sum_rho;
                *ac = sum_acc;
                count
            })
            .sum()
    }

    /// Each pair of the first `n_own` fluid particles once, adding to both; the other fluid
    /// particles (a split run's halo, whose rates are their owners') and the walls one-sided.
    ///
    /// The first `n_own` fall into blocks of `block` consecutive indices; the pairs (a, b),
    /// a < b, of a block are evaluated in increasing a, then b, and no pair spans a block, so a
    /// block writes only into itself and the next. Blocks 0, 2, 4, … run in parallel, then
    /// blocks 1, 3, 5, …: each particle's sums are taken in an order fixed by `block`, which
    /// depends only on the state ([`pair_block`]).
    fn fluid_pairs<const D: usize>(
        &self,
        f: &Fields<'_, D>,
        lists: &NeighbourList<D>,
        block: usize,
        n_own: usize,
        drho: &mut [f64],
        acc: &mut [Vector<D>],
    ) -> u64
    where
        V: Viscosity<D>,
        F: DensityDiffusion<D>,
        N: NoSlip<D>,
    {
        let n_fluid = drho.len();
        clear(drho, acc);
        let mut count = 0;
        for phase in 0..2 {
            // the units of the phase: blocks phase, phase + 2, … each with the block after it
            let skip = (phase * block).min(n_own);
            count += drho[skip..n_own]
                .par_chunks_mut(2 * block)
                .zip(acc[skip..n_own].par_chunks_mut(2 * block))
                .enumerate()
                .map(|(i, (dr, ac))| {
                    let lo = skip + 2 * block * i;
                    let mut count = 0u64;
                    for a in lo..(lo + block).min(n_own) {
                        let sums = (dr[a - lo], ac[a - lo]);
                        let (sum_rho, sum_acc) = self.row_above(f, lists, a, n_fluid, n_own, sums, &mut count, |b, r, v| {
                            dr[b - lo] += r;
                            ac[b - lo] -= v;
                        });
                        dr[a - lo] = sum_rho;
                        ac[a - lo] = sum_acc;
                    }
                    count
                })
                .sum::<u64>();
        }
        count
    }

    /// Fluid particle a's pairs with the particles above it in its list, added to a's `sums`
    /// (dρₐ/dt, dvₐ/dt) and returned, each pair counted in `count`: a fluid neighbour b among
    /// the first `n_own` takes its share through `other(b, dρ_b/dt, −dv_b/dt)`, the others
    /// (a split run's halo, walls) act on a only.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn row_above<const D: usize>(
        &self,
        f: &Fields<'_, D>,
        lists: &NeighbourList<D>,
        a: usize,
        n_fluid: usize,
        n_own: usize,
        sums: (f64, Vector<D>),
        count: &mut u64,
        mut other: impl FnMut(usize, f64, Vector<D>),
    ) -> (f64, Vector<D>)
    where
        V: Viscosity<D>,
        F: DensityDiffusion<D>,
        N: NoSlip<D>,
    {
        let (va, side_a) = (f.vel[a], f.side(a));
        let (mut sum_rho, mut sum_acc) = sums;
        lists.for_each_above(a, f.pos, |b, r_ab, r2| {
            let side_b = f.side(b);
            let pair = self.pair(r_ab, r2, va - f.vel[b], side_a, side_b);
            if b < n_fluid {
                let v_visc = self.no_slip.between_fluid(a, b, f.particles, &pair);
                let (c, d, k) = self.terms(&pair, &v_visc, f.p_rho2[a] + f.p_rho2[b], false);
                sum_rho += side_b.m * (c + side_b.inv_rho * d);
                sum_acc += k * side_b.m;
                *count += 1;
                if b < n_own {
                    other(b, side_a.m * (c - side_a.inv_rho * d), k * side_a.m);
                    *count += 1;
                }
            } else {
                let (r, v) = self.one_sided(f, a, b, &pair, true);
                sum_rho += r;
                sum_acc += v;
                *count += 1;
            }
        });
        (sum_rho, sum_acc)
    }

    /// Each pair of the fluid once, adding to both, by tiles ([`crate::tiles`]), which hold
    /// every pair: the six phases run one after another, the tiles of a phase at once, each
    /// writing only into its two runs; within a tile the pairs (a, b), a < b, are taken in
    /// increasing a, then b. Each particle's sums are so taken in an order fixed by the tiles,
    /// whatever the thread count. The walls act one-sided.
    fn tile_pairs<const D: usize>(
        &self,
        f: &Fields<'_, D>,
        lists: &NeighbourList<D>,
        tiles: &Tiles,
        drho: &mut [f64],
        acc: &mut [Vector<D>],
    ) -> u64
    where
        V: Viscosity<D>,
        F: DensityDiffusion<D>,
        N: NoSlip<D>,
    {
        let n_fluid = drho.len();
        clear(drho, acc);
        let mut count = 0;
        for phase in 0..PHASES {
            let units = tiles.units(phase);
            let writes: Vec<[std::ops::Range<usize>; 2]> = units.iter().map(|&t| tiles.writes(t)).collect();
            // each unit's two runs, in turn
            let ranges: Vec<std::ops::Range<usize>> = writes.iter().flatten().cloned().collect();
            let mut rho_runs = carve(drho, &ranges).into_iter();
            let mut acc_runs = carve(acc, &ranges).into_iter();
            let mut jobs = Vec::with_capacity(units.len());
            for (&t, w) in units.iter().zip(&writes) {
                let mut next = || (rho_runs.next().unwrap(), acc_runs.next().unwrap());
                jobs.push((t, w, next(), next()));
            }
            count += jobs
                .into_par_iter()
                .map(|(t, w, (own_rho, own_acc), (next_rho, next_acc))| {
                    let mut count = 0u64;
                    let [own, next] = w;
                    for a in tiles.range(t) {
                        let i = a - own.start;
                        let sums = (own_rho[i], own_acc[i]);
                        let (sum_rho, sum_acc) = self.row_above(f, lists, a, n_fluid, n_fluid, sums, &mut count, |b, r, v| {
                            if b < own.end {
                                own_rho[b - own.start] += r;
                                own_acc[b - own.start] -= v;
                            } else {
                                next_rho[b - next.start] += r;
                                next_acc[b - next.start] -= v;
                            }
                        });
                        own_rho[i] = sum_rho;
                        own_acc[i] = sum_acc;
                    }
                    count
                })
                .sum::<u64>();
        }
        count
    }

    /// Each wall particle gathers its continuity from its fluid neighbours: its density
    /// measures how the fluid presses on it (between two walls, a wall that slides past
    /// another at rest, such as a cavity's lid at its corners, would compress them without
    /// end).
    fn wall_rows<const D: usize>(&self, f: &Fields<'_, D>, neighbours: Neighbours<'_, D>, n_fluid: usize, drho: &mut [f64]) -> u64
    where
        V: Viscosity<D>,
        F: DensityDiffusion<D>,
        N: NoSlip<D>,
    {
        drho.par_iter_mut()
            .enumerate()
            .with_min_len(256)
            .map(|(w, dr)| {
                let a = n_fluid + w;
                let va = f.vel[a];
                let (mut sum, mut count) = (0.0, 0u64);
                neighbours.for_each(a, f.pos, |b, r_ab, r2| {
                    if b < n_fluid {
                        let grad = r_ab * self.kernel.grad_factor(r2.sqrt());
                        sum += f.mass[b] * (va - f.vel[b]).dot(&grad);
                        count += 1;
                    }
                });
                *dr = sum;
                count
            })
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::Domain;
    use crate::grid::Grid;
    use crate::grid::tests::uniform;
    use crate::kernel::Smoothing;
    use crate::particles::{Kind, NO_PLANE};
    use crate::physics::diffusion::MolteniColagrossi;
    use crate::physics::viscosity::{Dissipation, MorrisViscosity};
    use crate::physics::walls::WallVelocity;
    use crate::tiles::TileLayout;

    const DX: f64 = 0.01;

    /// A jittered lattice of `side`² fluid particles in rows (so that neighbours lie within a
    /// few rows of each other in index; with `split_rows`, the even rows first, then the odd
    /// ones) over three rows of wall particles, with varied fields.
    fn scene(side: usize, split_rows: bool) -> (Particles<2>, usize, Domain<2>) {
        lattice(side, side, split_rows)
    }

    /// As [`scene`], `rows` rows of `width` particles.
    fn lattice(width: usize, rows: usize, split_rows: bool) -> (Particles<2>, usize, Domain<2>) {
        let mut uniform = uniform(42);
        let mut next = || uniform() - 0.5;
        let mut fluid = Vec::new();
        for j in 0..rows {
            for i in 0..width {
                let x = Vector::<2>::new((i as f64 + 0.5 + 0.3 * next()) * DX, (j as f64 + 0.5 + 0.3 * next()) * DX);
                let v = Vector::<2>::new((7.0 * x[1]).sin() + 0.1 * next(), 0.3 * (5.0 * x[0]).cos());
                fluid.push((j % 2 == 1 && split_rows, x, v, 1000.0 + 5.0 * next()));
            }
        }
        fluid.sort_by_key(|f| f.0);
        let mut p = Particles::<2>::default();
        for (_, x, v, rho) in fluid {
            p.push(Kind::Fluid, x, v, rho, 1000.0 * DX * DX, NO_PLANE);
        }
        let n_fluid = p.len();
        for j in 0..3 {
            for i in 0..width {
                let x = Vector::<2>::new((i as f64 + 0.5) * DX, -(j as f64 + 0.5) * DX);
                p.push(Kind::Wall, x, Vector::zeros(), 1000.0 + 2.0 * next(), 1000.0 * DX * DX, 0);
            }
        }
        p.p = p.rho.iter().map(|r| 400.0 * (r - 1000.0) + 50.0).collect();
        let domain = Domain {
            lo: Vector::<2>::zeros(),
            hi: Vector::<2>::new(width as f64 * DX, rows as f64 * DX),
            periodic: [false; 2],
        };
        (p, n_fluid, domain)
    }

    type Dam<const D: usize> = PairRates<Smoothing<D>, (MorrisViscosity, Dissipation), MolteniColagrossi<D>, WallVelocity>;

    fn rates<const D: usize>() -> Dam<D> {
        let h = 1.2 * DX;
        PairRates {
            kernel: Smoothing::new(h),
            viscosity: (MorrisViscosity::new(1e-3), Dissipation::new(0.05, 0.0, 20.0, h)),
            diffusion: MolteniColagrossi::new(
                0.1,
                h,
                20.0,
                1000.0,
                Vector::<D>::from_fn(|k, _| if k == 1 { -9.81 } else { 0.0 }),
                1000.0,
            ),
            no_slip: WallVelocity,
            eta2: crate::physics::eta2(h),
        }
    }

    /// The largest index distance of two fluid neighbours, over the block size.
    fn reach(p: &Particles<2>, n_fluid: usize, domain: Domain<2>) -> f64 {
        lists(p, n_fluid, domain).pair_span(&p.pos, 0) as f64 / block_size(n_fluid) as f64
    }

    /// Verlet lists of the particles, with the kernel's support and a skin of a tenth of it.
    fn lists<const D: usize>(p: &Particles<D>, n_fluid: usize, domain: Domain<D>) -> NeighbourList<D> {
        let radius = rates::<D>().kernel.radius();
        let mut lists = NeighbourList::new(domain, radius, 0.1 * radius, radius, n_fluid);
        lists.update(&p.pos);
        lists
    }

    /// drho, acc and the count from the Verlet lists and from a cell sweep.
    fn both(p: &Particles<2>, n_fluid: usize, domain: Domain<2>) -> [Rated<2>; 2] {
        both_with(p, n_fluid, domain, None)
    }

    type Rated<const D: usize> = (Vec<f64>, Vec<Vector<D>>, Evaluation);

    /// As [`both`], the lists with `tiles`.
    fn both_with<const D: usize>(p: &Particles<D>, n_fluid: usize, domain: Domain<D>, tiles: Option<Tiles>) -> [Rated<D>; 2] {
        let r = rates::<D>();
        let radius = r.kernel.radius();
        let mut lists = lists(p, n_fluid, domain);
        if tiles.is_some() {
            lists.set_tiles(tiles);
            lists.update(&p.pos);
        }
        let mut grid = Grid::new(domain, radius, radius);
        grid.build(&p.pos);
        [Neighbours::Lists(&lists), Neighbours::Cells(&grid)].map(|n| {
            let (mut drho, mut acc) = (vec![0.0; p.len()], vec![Vector::zeros(); n_fluid]);
            let e = r.compute(p, n, n_fluid, &mut Scratch::default(), &mut drho, &mut acc);
            (drho, acc, e)
        })
    }

    fn assert_close<const D: usize>(lists: &Rated<D>, cells: &Rated<D>) {
        assert_eq!(lists.2.interactions, cells.2.interactions, "pair count");
        assert!(cells.2.gathered);
        assert_rates_match(&lists.0, &lists.1, cells);
    }

    /// `drho` and `acc` agree with the first as many of `want`'s to 1e-12 of its largest.
    fn assert_rates_match<const D: usize>(drho: &[f64], acc: &[Vector<D>], want: &Rated<D>) {
        let scale_rho = want.0.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let scale_acc = want.1.iter().fold(0.0f64, |m, x| m.max(x.norm()));
        for (i, (a, b)) in drho.iter().zip(&want.0).enumerate() {
            assert!((a - b).abs() <= 1e-12 * scale_rho, "drho of {i}: {a} vs {b}");
        }
        for (i, (a, b)) in acc.iter().zip(&want.1).enumerate() {
            assert!((a - b).norm() <= 1e-12 * scale_acc, "acc of {i}: {a} vs {b}");
        }
    }

    #[test]
    fn pairs_evaluated_once_match_the_gather() {
        // 14400 fluid particles: 16 blocks of 900, pairs reach about 360 indices
        let (p, n_fluid, domain) = scene(120, false);
        assert!(block_size(n_fluid) < n_fluid / 4);
        assert!(reach(&p, n_fluid, domain) < 0.5);
        let [lists, cells] = both(&p, n_fluid, domain);
        assert!(!lists.2.gathered);
        assert_close(&lists, &cells);
    }

    #[test]
    fn pairs_that_span_a_block_fall_back_to_the_gather() {
        // neighbouring rows half the particles apart in index
        let (p, n_fluid, domain) = scene(120, true);
        assert!(reach(&p, n_fluid, domain) > 1.0);
        let [lists, cells] = both(&p, n_fluid, domain);
        assert!(lists.2.gathered);
        assert_close(&lists, &cells);
    }

    #[test]
    fn pairs_reaching_past_a_block_widen_it() {
        // 60 000 fluid particles in rows of 1500: pairs reach about three rows, past the blocks
        // of 3750, within the widened ones of 5000 (12 blocks)
        let (p, n_fluid, domain) = lattice(1500, 40, false);
        let reach = reach(&p, n_fluid, domain);
        assert!(reach > 1.0 && reach < 2.0, "{reach}");
        assert_eq!(pair_block(&lists(&p, n_fluid, domain), &p.pos, n_fluid), Some(5000));
        let [lists, cells] = both(&p, n_fluid, domain);
        assert!(!lists.2.gathered);
        assert_close(&lists, &cells);
    }

    #[test]
    fn a_small_fluid_shares_its_pairs_out_evenly() {
        // 3200 particles in rows of 100: pairs reach about three rows, past the blocks of 256,
        // into 8 blocks of 400, two phases of 4 units; 800 in rows of 100 reach past a quarter
        // of them, and take their pairs in two blocks
        let (p, n_fluid, domain) = lattice(100, 32, false);
        assert_eq!(pair_block(&lists(&p, n_fluid, domain), &p.pos, n_fluid), Some(400));
        let [lists_3200, cells] = both(&p, n_fluid, domain);
        assert!(!lists_3200.2.gathered);
        assert_close(&lists_3200, &cells);
        let (p, n_fluid, domain) = lattice(100, 8, false);
        assert_eq!(pair_block(&lists(&p, n_fluid, domain), &p.pos, n_fluid), Some(400));
        let [lists_800, cells] = both(&p, n_fluid, domain);
        assert!(!lists_800.2.gathered);
        assert_close(&lists_800, &cells);
    }

    #[test]
    fn fluid_past_the_lists_split_is_a_neighbour_only() {
        // the last 20 of 120 rows stand for a split run's halo: the first 100 rows take their
        // pairs with them one-sided, and get the rates of the whole fluid; the halo gets none
        let (p, n_fluid, domain) = scene(120, false);
        let n_own = 100 * 120;
        let r = rates::<2>();
        let radius = r.kernel.radius();
        let mut halo = NeighbourList::new(domain, radius, 0.1 * radius, radius, n_fluid);
        halo.renumber(n_own, n_fluid);
        halo.update(&p.pos);
        let (mut drho, mut acc) = (vec![1.0; p.len()], vec![Vector::zeros(); n_fluid]);
        let e = r.compute(&p, Neighbours::Lists(&halo), n_fluid, &mut Scratch::default(), &mut drho, &mut acc);
        assert!(!e.gathered);
        let [whole, _] = both(&p, n_fluid, domain);
        assert_rates_match(&drho[..n_own], &acc[..n_own], &whole);
        assert!(drho[n_own..n_fluid].iter().all(|&d| d == 0.0) && acc[n_own..].iter().all(|a| a.norm() == 0.0));
        assert_eq!(drho[n_fluid..], whole.0[n_fluid..], "the walls gather as before");
    }

    #[test]
    fn blocks_grow_in_number_with_the_particles() {
        assert_eq!(block_size(4000), MIN_BLOCK);
        assert_eq!(block_size(100_000), 6250);
        assert!(1_000_000usize.div_ceil(block_size(1_000_000)) >= 128);
        assert!(10_000_000usize.div_ceil(block_size(10_000_000)) >= 1280);
    }

    /// A jittered cube of `n`³ fluid particles over two layers of wall particles, the fluid
    /// sorted by its tiles as the run sorts it, and the tiles.
    fn cube(n: usize) -> (Particles<3>, usize, Domain<3>, Tiles) {
        let mut uniform = uniform(7);
        let mut next = || uniform() - 0.5;
        let side = n as f64 * DX;
        let domain = Domain {
            lo: Vector::<3>::zeros(),
            hi: Vector::<3>::repeat(side),
            periodic: [false; 3],
        };
        let layout = TileLayout::new(&domain, 0.0, rates::<3>().kernel.radius());
        let mut fluid = Vec::new();
        for i in 0..n * n * n {
            let cell = Vector::<3>::new((i % n) as f64, ((i / n) % n) as f64, (i / (n * n)) as f64);
            let x = (cell + Vector::<3>::from_fn(|_, _| 0.5 + 0.3 * next())) * DX;
            let v = Vector::<3>::new((7.0 * x[1]).sin(), 0.3 * (5.0 * x[0]).cos(), 0.2 * next());
            fluid.push((layout.tile(&x), x, v, 1000.0 + 5.0 * next()));
        }
        fluid.sort_by_key(|f| f.0);
        let mut p = Particles::<3>::default();
        for &(_, x, v, rho) in &fluid {
            p.push(Kind::Fluid, x, v, rho, 1000.0 * DX.powi(3), NO_PLANE);
        }
        let n_fluid = p.len();
        for i in 0..2 * n * n {
            let x = Vector::<3>::new((i % n) as f64 + 0.5, -((i / (n * n)) as f64 + 0.5), ((i / n) % n) as f64 + 0.5) * DX;
            p.push(Kind::Wall, x, Vector::zeros(), 1000.0 + 2.0 * next(), 1000.0 * DX.powi(3), 0);
        }
        p.p = p.rho.iter().map(|r| 400.0 * (r - 1000.0) + 50.0).collect();
        let tiles = layout.tiles(&fluid.iter().map(|f| f.0).collect::<Vec<_>>());
        (p, n_fluid, domain, tiles)
    }

    #[test]
    fn tiles_take_each_pair_once_in_3d() {
        // 13 824 fluid particles in 6 × 6 tiles; their pairs reach so far in index that blocks
        // would run at most 4 units at once, the tiles at least 6
        let (p, n_fluid, domain, tiles) = cube(24);
        assert!((0..PHASES).all(|phase| tiles.units(phase).len() >= 6));
        let mut with = lists(&p, n_fluid, domain);
        let blocks = pair_block(&with, &p.pos, n_fluid).map_or(0, |b| n_fluid.div_ceil(b));
        assert!(blocks <= 2 * MIN_WIDE_BLOCKS, "{blocks}");
        with.set_tiles(Some(tiles.clone()));
        with.update(&p.pos);
        assert!(with.tiles_hold(&p.pos));
        let [lists, cells] = both_with(&p, n_fluid, domain, Some(tiles));
        assert!(!lists.2.gathered);
        assert_close(&lists, &cells);
    }

    #[test]
    fn pairs_the_tiles_do_not_hold_fall_back() {
        // two particles of the first and the last tile swap places: the tiles no longer hold
        // their pairs, and the sum takes another way to the same rates
        let (mut p, n_fluid, domain, tiles) = cube(16);
        p.pos.swap(0, n_fluid - 1);
        let mut with = lists(&p, n_fluid, domain);
        with.set_tiles(Some(tiles.clone()));
        with.update(&p.pos);
        assert!(!with.tiles_hold(&p.pos));
        let [lists, cells] = both_with(&p, n_fluid, domain, Some(tiles));
        assert_close(&lists, &cells);
    }

    #[test]
    fn pairs_evaluated_once_give_the_same_bits_on_any_thread_count() {
        // 16 blocks, 21 of the largest size, and 12 widened ones
        for (width, rows) in [(100, 100), (400, 400), (1500, 40)] {
            let (p, n_fluid, domain) = lattice(width, rows, false);
            let run = |threads: usize| {
                let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
                pool.install(|| both(&p, n_fluid, domain)[0].clone())
            };
            let one = run(1);
            assert!(!one.2.gathered);
            for threads in [2, 3, 7] {
                assert_same_bits(&one, &run(threads));
            }
        }
        // and 3D tiles: 20³ particles in 5 × 5 tiles
        let (p, n_fluid, domain, tiles) = cube(20);
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| both_with(&p, n_fluid, domain, Some(tiles.clone()))[0].clone())
        };
        let one = run(1);
        assert!(!one.2.gathered);
        for threads in [2, 3, 7] {
            assert_same_bits(&one, &run(threads));
        }
    }

    fn assert_same_bits<const D: usize>(one: &Rated<D>, other: &Rated<D>) {
        assert_eq!(one.2, other.2);
        assert!(one.0.iter().zip(&other.0).all(|(a, b)| a.to_bits() == b.to_bits()));
        assert!(one.1.iter().zip(&other.1).all(|(a, b)| a == b));
    }
}
