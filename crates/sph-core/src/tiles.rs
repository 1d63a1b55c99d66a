//! Tiles of the fluid for the pair-once sum in 3D.
//!
//! Cells are numbered with axis 0 fastest, so in 3D a particle's neighbours across axis 2 lie
//! a plane of cells away in index: blocks of consecutive indices that hold every pair are then
//! few (about eight at 10⁶ particles), and so are the units that can run at once. Tiles cut the
//! fluid along the two outer axes instead. Tile (j, k) holds the fluid with
//! ⌊(x₂ − lo₂)/T⌋ = j and ⌊(x₁ − lo₁)/T⌋ = k at the last reorder, numbered t = j n_k + k, and
//! the fluid is sorted by tile, then by cell, so that each tile is one run of indices and each
//! slab j one run of tiles. With T = 1.5 R a pair a < b within the support R joins tile (j, k)
//! with tile (j, k), (j, k + 1) or (j + 1, k − 1 … k + 1) while the two have moved less than
//! R/2 between them across the tiles' planes since the reorder (checked, not assumed:
//! [`crate::neighbours::NeighbourList::tiles_hold`]).
//!
//! Tile (j, k) so writes only into two runs: tiles k and k + 1 of slab j, and tiles k − 1 … k + 1
//! of slab j + 1. Tiles with j ≡ p (mod 2) and k ≡ q (mod 3) write into disjoint runs, so each of
//! the six phases (p, q) runs its tiles at once: n_j n_k / 6 units, which grows with the
//! particle count as the tiles do.

use std::ops::Range;

use serde::{Deserialize, Serialize};

use crate::domain::Domain;
use crate::particles::Vector;

/// The tiles' width, in supports.
const WIDTH: f64 = 1.5;

/// The phases of the sum: two parities of the slab, three residues of the tile within it.
pub const PHASES: usize = 6;

/// Where the tiles lie: the grid of squares of width T over the outer two axes of a domain.
#[derive(Clone, Copy, Debug)]
pub struct TileLayout {
    lo: [f64; 2],
    inv_width: f64,
    /// Slabs (along the last axis) and tiles per slab (along the one before).
    dims: [usize; 2],
}

impl TileLayout {
    /// The tiles of width [`WIDTH`] `radius` over `domain` widened by `margin`.
    pub fn new<const D: usize>(domain: &Domain<D>, margin: f64, radius: f64) -> Self {
        let width = WIDTH * radius;
        let axes = [D - 1, D - 2];
        let dims = axes.map(|k| (((domain.hi[k] - domain.lo[k] + 2.0 * margin) / width).ceil() as usize).max(1));
        Self {
            lo: axes.map(|k| domain.lo[k] - margin),
            inv_width: 1.0 / width,
            dims,
        }
    }

    /// The tile of the point `x`, clamped to the layout.
    pub fn tile<const D: usize>(&self, x: &Vector<D>) -> u32 {
        let along = |i: usize, k: usize| (((x[k] - self.lo[i]) * self.inv_width).max(0.0) as usize).min(self.dims[i] - 1);
        (along(0, D - 1) * self.dims[1] + along(1, D - 2)) as u32
    }

    /// The tiles of fluid particles at tiles `sorted` (in increasing order).
    pub fn tiles(&self, sorted: &[u32]) -> Tiles {
        let count = self.dims[0] * self.dims[1];
        let starts = (0..=count as u32).map(|t| sorted.partition_point(|&s| s < t) as u32).collect();
        Tiles {
            per_slab: self.dims[1],
            starts,
        }
    }
}

/// The runs of indices of the fluid's tiles.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Tiles {
    /// Tiles per slab, n_k.
    per_slab: usize,
    /// Tile t holds the particles `starts[t]..starts[t + 1]`; the last is the fluid count.
    starts: Vec<u32>,
}

impl Tiles {
    /// The fluid particles the tiles hold.
    pub fn fluid(&self) -> usize {
        self.starts.last().map_or(0, |&n| n as usize)
    }

    /// Whether the runs are in order and start at 0, with a whole number of slabs.
    pub fn well_formed(&self) -> bool {
        self.per_slab > 0
            && self.starts.first() == Some(&0)
            && (self.starts.len() - 1).is_multiple_of(self.per_slab)
            && self.starts.windows(2).all(|w| w[0] <= w[1])
    }

    fn run(&self, first: usize, end: usize) -> Range<usize> {
        self.starts[first] as usize..self.starts[end] as usize
    }

    /// Tile t's particles.
    pub fn range(&self, t: usize) -> Range<usize> {
        self.run(t, t + 1)
    }

    /// The tile of particle `a`.
    pub fn tile_of(&self, a: usize) -> usize {
        self.starts.partition_point(|&s| s as usize <= a) - 1
    }

    /// The two runs tile t writes into: tiles k and k + 1 of its slab j, and tiles k − 1 … k + 1
    /// of slab j + 1 (empty past the last slab).
    pub fn writes(&self, t: usize) -> [Range<usize>; 2] {
        let n = self.per_slab;
        let (j, k) = (t / n, t % n);
        let own = self.run(t, j * n + (k + 2).min(n));
        let next = if (j + 1) * n < self.starts.len() - 1 {
            self.run((j + 1) * n + k.saturating_sub(1), (j + 1) * n + (k + 2).min(n))
        } else {
            own.end..own.end
        };
        [own, next]
    }

    /// Whether tile t may take the pair of its particle and particle `b` above it.
    #[inline(always)]
    pub fn holds(writes: &[Range<usize>; 2], b: usize) -> bool {
        b < writes[0].end || writes[1].contains(&b)
    }

    /// The tiles of a phase that hold particles, in order.
    pub fn units(&self, phase: usize) -> Vec<usize> {
        let n = self.per_slab;
        (0..self.starts.len() - 1)
            .filter(|&t| (t / n) % 2 == phase / 3 && (t % n) % 3 == phase % 3 && !self.range(t).is_empty())
            .collect()
    }
}

/// `s` cut into the disjoint runs `ranges`, returned in the order of `ranges`.
pub fn carve<'a, T>(mut s: &'a mut [T], ranges: &[Range<usize>]) -> Vec<&'a mut [T]> {
    let mut by_start: Vec<usize> = (0..ranges.len()).collect();
    by_start.sort_by_key(|&i| (ranges[i].start, ranges[i].end));
    let mut runs: Vec<Option<&'a mut [T]>> = ranges.iter().map(|_| None).collect();
    let mut taken = 0;
    for i in by_start {
        let r = &ranges[i];
        let (_, rest) = std::mem::take(&mut s).split_at_mut(r.start - taken);
        let (run, rest) = rest.split_at_mut(r.len());
        runs[i] = Some(run);
        s = rest;
        taken = r.end;
    }
    runs.into_iter().map(|r| r.expect("every range is cut")).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The tiles of a cube of `n`³ points of spacing 0.01, sorted by tile, for the support
    /// 0.03, and each point's tile.
    fn cube(n: usize) -> (Tiles, Vec<u32>) {
        let dx = 0.01;
        let side = n as f64 * dx;
        let domain = Domain {
            lo: Vector::<3>::zeros(),
            hi: Vector::<3>::repeat(side),
            periodic: [false; 3],
        };
        let layout = TileLayout::new(&domain, 0.0, 3.0 * dx);
        let mut ids: Vec<u32> = (0..n * n * n)
            .map(|i| layout.tile(&(Vector::<3>::new((i % n) as f64, ((i / n) % n) as f64, (i / (n * n)) as f64).add_scalar(0.5) * dx)))
            .collect();
        ids.sort_unstable();
        (layout.tiles(&ids), ids)
    }

    #[test]
    fn tiles_are_runs_of_the_sorted_fluid() {
        let (tiles, ids) = cube(20);
        assert!(tiles.well_formed());
        assert_eq!(tiles.fluid(), ids.len());
        for (a, &t) in ids.iter().enumerate() {
            assert_eq!(tiles.tile_of(a), t as usize);
            assert!(tiles.range(t as usize).contains(&a));
        }
    }

    #[test]
    fn the_tiles_of_a_phase_write_into_disjoint_runs() {
        let (tiles, _) = cube(40);
        let mut every = 0;
        for phase in 0..PHASES {
            let mut runs: Vec<Range<usize>> = tiles.units(phase).iter().flat_map(|&t| tiles.writes(t)).collect();
            every += tiles.units(phase).len();
            runs.sort_by_key(|r| (r.start, r.end));
            assert!(runs.windows(2).all(|w| w[0].end <= w[1].start), "phase {phase}");
        }
        assert_eq!(every, (0..tiles.starts.len() - 1).filter(|&t| !tiles.range(t).is_empty()).count());
    }

    #[test]
    fn a_million_particles_make_at_least_64_units_per_phase() {
        // 100³ particles at dx = 0.01, support 3 dx: tiles of 4.5 dx, 23 × 23 of them
        let (tiles, _) = cube(100);
        let fewest = (0..PHASES).map(|p| tiles.units(p).len()).min().unwrap();
        assert!(fewest >= 64, "{fewest}");
    }

    #[test]
    fn carving_gives_the_runs_in_order() {
        let mut v: Vec<usize> = (0..10).collect();
        let runs = carve(&mut v, &[0..2, 2..2, 3..6, 9..10]);
        let got: Vec<Vec<usize>> = runs.iter().map(|r| r.to_vec()).collect();
        assert_eq!(got, vec![vec![0, 1], vec![], vec![3, 4, 5], vec![9]]);
        // in any order of the ranges
        let runs = carve(&mut v, &[9..10, 3..6, 0..2]);
        let got: Vec<Vec<usize>> = runs.iter().map(|r| r.to_vec()).collect();
        assert_eq!(got, vec![vec![9], vec![3, 4, 5], vec![0, 1]]);
    }
}
