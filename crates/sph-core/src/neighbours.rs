//! Verlet neighbour lists: each particle's neighbours within the kernel support plus a skin,
//! found with a cell grid and kept over several evaluations of the rates.
//!
//! A list built at positions y stays valid at positions x while every particle lies within
//! half the skin s of where it was, |xₐ − yₐ| ≤ s/2: two particles within the support R now
//! were within R + s then. So the grid sweep, which tests about three times as many candidates
//! as it finds, runs only when a particle has moved s/2, and each evaluation tests only the
//! candidates of its list.
//!
//! Each list is sorted by particle index. The pair loop therefore sums each particle's terms in
//! the same order whenever the list was built: the results depend neither on the thread count
//! nor on the rebuild schedule, and a run resumed from a checkpoint (which starts with a fresh
//! list) matches an uninterrupted one bit for bit.

use rayon::prelude::*;

use crate::domain::Domain;
use crate::grid::Grid;
use crate::particles::Vector;
use crate::pool::Cheap;
use crate::tiles::Tiles;

/// Particles per rayon task of a build.
const CHUNK: usize = 2048;

/// The lists of [`CHUNK`] consecutive particles, in compressed rows, as one task builds them
/// (kept apart rather than joined: no copy, and each build refills the buffers of the last).
#[derive(Clone, Debug, Default)]
struct Chunk {
    /// `starts[i]..starts[i + 1]` indexes `entries` for the chunk's particle i,
    /// `above[i]..starts[i + 1]` the entries above it.
    starts: Vec<u32>,
    above: Vec<u32>,
    entries: Vec<u32>,
    /// The largest b − a over the chunk's candidate pairs a < b < split.
    span: usize,
    /// Whether the tiles hold every candidate pair a < b < split of the chunk.
    tiled: bool,
}

/// The neighbour lists of a set of particles.
#[derive(Clone, Debug)]
pub struct NeighbourList<const D: usize> {
    /// Cells of the support plus the skin.
    grid: Grid<D>,
    radius2: f64,
    /// (s/2)².
    half_skin2: f64,
    /// Particle a's list is row a % CHUNK of chunk a / CHUNK.
    chunks: Vec<Chunk>,
    /// The particles below this index (the fluid, or a split run's own fluid) take each pair
    /// among them once in the pair loop; [`Self::span`] looks at them only.
    split: usize,
    /// The particles from this index on are walls, whose lists hold fluid particles only:
    /// nothing reads a wall particle's wall neighbours.
    fluid: usize,
    /// The positions at the last build (empty before the first, or after [`Self::invalidate`]).
    built_at: Vec<Vector<D>>,
    builds: u64,
    /// The fluid's tiles for the pair-once sum in 3D, set where the particles are sorted by them.
    tiles: Option<Tiles>,
}

impl<const D: usize> NeighbourList<D> {
    /// Lists for neighbours within `radius` with a `skin`, over `domain` widened by `margin`
    /// along its non-periodic axes, of `fluid` fluid particles followed by walls. Periodic
    /// axes must be at least 2 (radius + skin) long.
    pub fn new(domain: Domain<D>, radius: f64, skin: f64, margin: f64, fluid: usize) -> Self {
        Self {
            grid: Grid::new(domain, radius + skin, margin),
            radius2: radius * radius,
            half_skin2: 0.25 * skin * skin,
            chunks: Vec::new(),
            split: fluid,
            fluid,
            built_at: Vec::new(),
            builds: 0,
            tiles: None,
        }
    }

    /// The largest skin for `radius` on `domain`: `skin` unless a periodic axis is shorter than
    /// 2 (radius + skin), where the list would hold two images of one particle.
    pub fn skin_for(domain: &Domain<D>, radius: f64, skin: f64) -> f64 {
        (0..D)
            .filter(|&k| domain.periodic[k])
            .map(|k| 0.5 * (domain.hi[k] - domain.lo[k]) - radius)
            .fold(skin, f64::min)
            .max(0.0)
    }

    /// Forgets the lists (after the particles are renumbered): the next update rebuilds them.
    pub fn invalidate(&mut self) {
        self.built_at.clear();
    }

    /// Forgets the lists after the particles are replaced by `fluid` fluid particles (the
    /// first `split` of them taking their pairs once) and walls: the next update rebuilds them.
    pub fn renumber(&mut self, split: usize, fluid: usize) {
        (self.split, self.fluid) = (split, fluid);
        self.set_tiles(None);
    }

    /// Takes the tiles the fluid is now sorted by (or none), and forgets the lists.
    pub fn set_tiles(&mut self, tiles: Option<Tiles>) {
        self.tiles = tiles.filter(|t| t.fluid() == self.split);
        self.invalidate();
    }

    /// The fluid's tiles, if it is sorted by them.
    pub fn tiles(&self) -> Option<&Tiles> {
        self.tiles.as_ref()
    }

    /// The particles below this index take each pair among them once.
    pub fn split(&self) -> usize {
        self.split
    }

    /// The support the lists find neighbours within.
    pub fn radius(&self) -> f64 {
        self.radius2.sqrt()
    }

    /// How many times the lists have been built.
    pub fn builds(&self) -> u64 {
        self.builds
    }

    /// Rebuilds the lists unless they are valid for the particles at `pos`.
    pub fn update(&mut self, pos: &[Vector<D>]) {
        let half_skin2 = self.half_skin2;
        let domain = self.grid.domain();
        let valid = self.built_at.len() == pos.len()
            && pos
                .par_iter()
                .zip(&self.built_at)
                .cheap()
                .all(|(x, y)| domain.displacement(x, y).norm_squared() <= half_skin2);
        if !valid {
            self.build(pos);
        }
    }

    /// Finds every particle's candidates within the support plus the skin, sorted by index,
    /// into the chunks' buffers (no allocation while the lists stay within 1/16 of their size
    /// at the last build).
    fn build(&mut self, pos: &[Vector<D>]) {
        self.grid.build(pos);
        let grid = &self.grid;
        let (split, fluid, tiles) = (self.split, self.fluid, self.tiles.as_ref());
        self.chunks.resize_with(pos.len().div_ceil(CHUNK), Chunk::default);
        self.chunks
            .par_iter_mut()
            .zip(pos.par_chunks(CHUNK))
            .enumerate()
            .for_each(|(c, (chunk, xs))| {
                chunk.starts.clear();
                chunk.above.clear();
                chunk.entries.clear();
                chunk.span = 0;
                chunk.tiled = true;
                chunk.starts.reserve_exact(xs.len() + 1);
                chunk.above.reserve_exact(xs.len());
                chunk.starts.push(0);
                for (i, x) in xs.iter().enumerate() {
                    let a = c * CHUNK + i;
                    let start = chunk.entries.len();
                    // a wall particle lists the fluid only
                    let below = if a < fluid { pos.len() } else { fluid };
                    grid.for_each_neighbour(x, pos, |b, _, _| {
                        if b != a && b < below {
                            chunk.entries.push(b as u32);
                        }
                    });
                    let row = &mut chunk.entries[start..];
                    row.sort_unstable();
                    let below = row.partition_point(|&b| (b as usize) < a);
                    if a < split {
                        let last = row.partition_point(|&b| (b as usize) < split);
                        if last > below {
                            chunk.span = chunk.span.max(row[last - 1] as usize - a);
                        }
                        if let Some(t) = tiles {
                            let writes = t.writes(t.tile_of(a));
                            chunk.tiled &= row[below..last].iter().all(|&b| Tiles::holds(&writes, b as usize));
                        }
                    }
                    chunk.above.push((start + below) as u32);
                    chunk.starts.push(chunk.entries.len() as u32);
                }
                // a buffer grown by doubling holds up to twice its entries: keep 1/16 over them
                let entries = chunk.entries.len();
                chunk.entries.shrink_to(entries + entries / 16);
            });
        self.built_at.clear();
        self.built_at.extend_from_slice(pos);
        self.builds += 1;
    }

    /// The largest b − a over the candidate pairs a < b < split: a bound on that of the pairs
    /// within the support.
    pub fn span(&self) -> usize {
        self.chunks.iter().map(|c| c.span).max().unwrap_or(0)
    }

    /// The largest b − a over the pairs a < b < split within the support at `pos`, if it is at
    /// least `least` (else 0): each list is read from its end down to a + `least` only.
    pub fn pair_span(&self, pos: &[Vector<D>], least: usize) -> usize {
        if self.span() < least {
            return 0;
        }
        (0..self.split.min(self.built_at.len()))
            .into_par_iter()
            .with_min_len(4096)
            .map(|a| {
                let (c, i) = (&self.chunks[a / CHUNK], a % CHUNK);
                let above = &c.entries[c.above[i] as usize..c.starts[i + 1] as usize];
                // the first fluid particle from the end within the support is the farthest
                let within = |b: &u32| {
                    let mut near = false;
                    self.visit(a, std::slice::from_ref(b), pos, |_, _, _| near = true);
                    near
                };
                above
                    .iter()
                    .rev()
                    .take_while(|&&b| b as usize >= a + least)
                    .find(|&b| (*b as usize) < self.split && within(b))
                    .map_or(0, |&b| b as usize - a)
            })
            .max()
            .unwrap_or(0)
    }

    /// Whether the fluid's tiles hold every pair a < b < split within the support at `pos`
    /// ([`crate::tiles`]): at once where they hold every candidate pair of the lists, else by a
    /// sweep of the pairs. False without tiles.
    pub fn tiles_hold(&self, pos: &[Vector<D>]) -> bool {
        let Some(t) = &self.tiles else { return false };
        if self.chunks.iter().all(|c| c.tiled) {
            return true;
        }
        (0..self.split.min(self.built_at.len()))
            .into_par_iter()
            .with_min_len(4096)
            .all(|a| {
                let writes = t.writes(t.tile_of(a));
                let mut held = true;
                self.for_each_above(a, pos, |b, _, _| held &= b >= self.split || Tiles::holds(&writes, b));
                held
            })
    }

    /// Calls `f(b, xₐ − x_b, |xₐ − x_b|²)` for every particle `b ≠ a` within the support of
    /// particle `a`, in increasing `b`; xₐ − x_b is taken to the nearest image along periodic
    /// axes. The lists must be up to date for `pos` ([`Self::update`]).
    #[inline]
    pub fn for_each_neighbour<F: FnMut(usize, Vector<D>, f64)>(&self, a: usize, pos: &[Vector<D>], f: F) {
        let (c, i) = (&self.chunks[a / CHUNK], a % CHUNK);
        self.visit(a, &c.entries[c.starts[i] as usize..c.starts[i + 1] as usize], pos, f);
    }

    /// As [`Self::for_each_neighbour`], for the neighbours `b > a` only.
    #[inline]
    pub fn for_each_above<F: FnMut(usize, Vector<D>, f64)>(&self, a: usize, pos: &[Vector<D>], f: F) {
        let (c, i) = (&self.chunks[a / CHUNK], a % CHUNK);
        self.visit(a, &c.entries[c.above[i] as usize..c.starts[i + 1] as usize], pos, f);
    }

    /// `f` for those of `entries` (from `a`'s list) that lie within the support of `a`.
    #[inline(always)]
    fn visit<F: FnMut(usize, Vector<D>, f64)>(&self, a: usize, entries: &[u32], pos: &[Vector<D>], mut f: F) {
        let xa = pos[a];
        let domain = self.grid.domain();
        // the minimum image's tests per axis only where an axis wraps
        let wraps = domain.periodic.contains(&true);
        for &b in entries {
            let b = b as usize;
            let d = if wraps { domain.displacement(&xa, &pos[b]) } else { xa - pos[b] };
            let r2 = d.norm_squared();
            if r2 < self.radius2 {
                f(b, d, r2);
            }
        }
    }
}

/// Where the pair loop finds each particle's neighbours: a sweep of the cell grid, built for
/// this evaluation, or the Verlet lists.
#[derive(Clone, Copy, Debug)]
pub enum Neighbours<'a, const D: usize> {
    Cells(&'a Grid<D>),
    Lists(&'a NeighbourList<D>),
}

impl<const D: usize> Neighbours<'_, D> {
    /// Calls `f(b, xₐ − x_b, |xₐ − x_b|²)` for every particle `b ≠ a` within the support of
    /// particle `a` (nearest image along periodic axes).
    #[inline(always)]
    pub fn for_each<F: FnMut(usize, Vector<D>, f64)>(self, a: usize, pos: &[Vector<D>], mut f: F) {
        match self {
            Neighbours::Cells(grid) => grid.for_each_neighbour(&pos[a], pos, |b, d, r2| {
                if b != a {
                    f(b, d, r2)
                }
            }),
            Neighbours::Lists(lists) => lists.for_each_neighbour(a, pos, f),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::tests::scatter;

    fn found<const D: usize>(n: Neighbours<'_, D>, a: usize, pos: &[Vector<D>]) -> Vec<(usize, Vector<D>)> {
        let mut v = Vec::new();
        n.for_each(a, pos, |b, d, r2| {
            assert!((d.norm_squared() - r2).abs() < 1e-12);
            v.push((b, d));
        });
        v
    }

    /// The lists find what a fresh grid sweep finds, in increasing index (the last quarter of
    /// the particles, walls, only their fluid neighbours), while the particles drift by up to
    /// half the skin, and are rebuilt only once a particle has moved further.
    fn check<const D: usize>(domain: Domain<D>, radius: f64, skin: f64, n: usize) {
        let mut pos = scatter(n, &domain, 0.0, 7);
        let drift = scatter(n, &domain, 0.0, 99);
        let fluid = n - n / 4;
        let mut lists = NeighbourList::new(domain, radius, skin, radius, fluid);
        let mut grid = Grid::new(domain, radius, radius);
        let x0 = pos.clone();
        for step in 0..6 {
            // each step moves every particle by at most 0.2 skin from x0 along each axis
            for (i, x) in pos.iter_mut().enumerate() {
                let mut y = x0[i];
                for k in 0..D {
                    let u = (drift[i][k] - domain.lo[k]) / (domain.hi[k] - domain.lo[k]) - 0.5;
                    y[k] += 0.4 * skin * u * step as f64 / D as f64;
                }
                domain.wrap(&mut y);
                *x = y;
            }
            lists.update(&pos);
            grid.build(&pos);
            for a in 0..n {
                let mut want = found(Neighbours::Cells(&grid), a, &pos);
                want.sort_by_key(|&(b, _)| b);
                if a >= fluid {
                    want.retain(|&(b, _)| b < fluid);
                }
                let got = found(Neighbours::Lists(&lists), a, &pos);
                assert_eq!(got.len(), want.len(), "step {step}, particle {a}");
                for ((b, d), (c, e)) in got.iter().zip(&want) {
                    assert_eq!(b, c);
                    assert!((d - e).norm() < 1e-12);
                }
            }
            // the largest displacement so far is at most 0.2 skin · step / √D ≤ skin / 2
            if step <= 2 {
                assert_eq!(lists.builds(), 1, "step {step}: rebuilt while still valid");
            }
        }
        assert!(lists.builds() > 1, "a drift past half the skin rebuilds the lists");
    }

    #[test]
    fn lists_match_a_fresh_sweep_without_wrap() {
        let d = Domain {
            lo: Vector::<2>::new(0.0, 0.0),
            hi: Vector::<2>::new(1.0, 0.7),
            periodic: [false; 2],
        };
        check(d, 0.09, 0.02, 900);
    }

    #[test]
    fn lists_match_a_fresh_sweep_with_wrap_in_3d() {
        let d = Domain {
            lo: Vector::<3>::zeros(),
            hi: Vector::<3>::new(1.0, 0.6, 0.8),
            periodic: [true, false, true],
        };
        check(d, 0.15, 0.03, 800);
    }

    #[test]
    fn skin_shrinks_to_fit_a_short_periodic_axis() {
        let d = Domain {
            lo: Vector::<2>::zeros(),
            hi: Vector::<2>::new(0.5, 1.0),
            periodic: [true, false],
        };
        assert_eq!(NeighbourList::skin_for(&d, 0.2, 0.03), 0.03);
        assert!((NeighbourList::skin_for(&d, 0.24, 0.03) - 0.01).abs() < 1e-12);
        assert_eq!(NeighbourList::skin_for(&d, 0.25, 0.03), 0.0);
    }

    #[test]
    fn renumbering_needs_a_rebuild() {
        let d = Domain {
            lo: Vector::<2>::zeros(),
            hi: Vector::<2>::new(1.0, 1.0),
            periodic: [true, true],
        };
        let mut pos = scatter(500, &d, 0.0, 3);
        let mut lists = NeighbourList::new(d, 0.1, 0.01, 0.0, 500);
        lists.update(&pos);
        lists.update(&pos);
        assert_eq!(lists.builds(), 1);
        pos.reverse();
        lists.invalidate();
        lists.update(&pos);
        assert_eq!(lists.builds(), 2);
        let mut grid = Grid::new(d, 0.1, 0.0);
        grid.build(&pos);
        let mut want = found(Neighbours::Cells(&grid), 0, &pos);
        want.sort_by_key(|&(b, _)| b);
        let got: Vec<usize> = found(Neighbours::Lists(&lists), 0, &pos).iter().map(|e| e.0).collect();
        assert_eq!(got, want.iter().map(|e| e.0).collect::<Vec<_>>());
    }
}
