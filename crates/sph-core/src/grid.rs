//! Cell-linked list for neighbour search, with periodic wrap along any axis.
//!
//! Cells are at least one search radius wide, so the neighbours of a point lie in its own
//! cell and the 3^D cells around it. Each cell lists its particles in increasing index
//! order, so a neighbour sweep visits them in the same order whatever the thread count.

use rayon::prelude::*;

use crate::domain::Domain;
use crate::particles::Vector;

/// A uniform grid of cells over a domain, rebuilt from positions.
#[derive(Clone, Debug)]
pub struct Grid<const D: usize> {
    domain: Domain<D>,
    radius2: f64,
    origin: Vector<D>,
    inv_cell: [f64; D],
    dims: [usize; D],
    /// `cell_start[c]..cell_start[c + 1]` indexes `entries` for cell `c`.
    cell_start: Vec<u32>,
    entries: Vec<u32>,
    cell_of: Vec<u32>,
}

impl<const D: usize> Grid<D> {
    /// A grid for neighbour searches within `radius`, over `domain` widened by `margin` along
    /// its non-periodic axes (to hold wall and mirror particles). Periodic axes must be at least
    /// two radii long, or one image would hide another.
    pub fn new(domain: Domain<D>, radius: f64, margin: f64) -> Self {
        let mut origin = domain.lo;
        let mut inv_cell = [0.0; D];
        let mut dims = [1; D];
        for k in 0..D {
            let (lo, hi) = if domain.periodic[k] {
                (domain.lo[k], domain.hi[k])
            } else {
                (domain.lo[k] - margin, domain.hi[k] + margin)
            };
            let length = hi - lo;
            let n = ((length / radius).floor() as usize).max(1);
            origin[k] = lo;
            dims[k] = n;
            inv_cell[k] = n as f64 / length;
        }
        let ncells: usize = dims.iter().product();
        Self {
            domain,
            radius2: radius * radius,
            origin,
            inv_cell,
            dims,
            cell_start: vec![0; ncells + 1],
            entries: Vec::new(),
            cell_of: Vec::new(),
        }
    }

    /// The domain the grid wraps around.
    pub fn domain(&self) -> &Domain<D> {
        &self.domain
    }

    /// Number of cells along each axis.
    pub fn dims(&self) -> [usize; D] {
        self.dims
    }

    #[inline]
    fn cell_coords(&self, x: &Vector<D>) -> [usize; D] {
        let mut c = [0; D];
        for k in 0..D {
            let f = ((x[k] - self.origin[k]) * self.inv_cell[k]).floor();
            c[k] = if self.domain.periodic[k] {
                (f as i64).rem_euclid(self.dims[k] as i64) as usize
            } else {
                f.clamp(0.0, (self.dims[k] - 1) as f64) as usize
            };
        }
        c
    }

    #[inline]
    fn linear(&self, c: &[usize; D]) -> usize {
        let mut idx = 0;
        for k in (0..D).rev() {
            idx = idx * self.dims[k] + c[k];
        }
        idx
    }

    /// Sorts the particles at `pos` into cells (a counting sort, stable in particle index).
    pub fn build(&mut self, pos: &[Vector<D>]) {
        let n = pos.len();
        self.cell_of.resize(n, 0);
        let mut cell_of = std::mem::take(&mut self.cell_of);
        let this = &*self;
        cell_of
            .par_iter_mut()
            .zip(pos.par_iter())
            .with_min_len(4096)
            .for_each(|(c, x)| *c = this.linear(&this.cell_coords(x)) as u32);
        self.cell_of = cell_of;

        self.cell_start.iter_mut().for_each(|s| *s = 0);
        for &c in &self.cell_of {
            self.cell_start[c as usize + 1] += 1;
        }
        for c in 1..self.cell_start.len() {
            self.cell_start[c] += self.cell_start[c - 1];
        }
        self.entries.resize(n, 0);
        let mut next: Vec<u32> = self.cell_start[..self.cell_start.len() - 1].to_vec();
        for (i, &c) in self.cell_of.iter().enumerate() {
            self.entries[next[c as usize] as usize] = i as u32;
            next[c as usize] += 1;
        }
    }

    /// The linear cell index of each particle at the last build.
    pub fn cell_of(&self) -> &[u32] {
        &self.cell_of
    }

    /// Calls `f(j, x − x_j, |x − x_j|²)` for every particle `j` (from the last build) within
    /// the search radius of `x`, the point itself included if it is one of them.
    #[inline]
    pub fn for_each_neighbour<F: FnMut(usize, Vector<D>, f64)>(&self, x: &Vector<D>, pos: &[Vector<D>], mut f: F) {
        let home = self.cell_coords(x);
        // candidate cells along each axis, without repeats where a periodic axis has < 3 cells
        let mut cand = [[0usize; 3]; D];
        let mut ncand = [0usize; D];
        for k in 0..D {
            for o in [-1i64, 0, 1] {
                let c = home[k] as i64 + o;
                let c = if self.domain.periodic[k] {
                    c.rem_euclid(self.dims[k] as i64) as usize
                } else if c < 0 || c >= self.dims[k] as i64 {
                    continue;
                } else {
                    c as usize
                };
                if !cand[k][..ncand[k]].contains(&c) {
                    cand[k][ncand[k]] = c;
                    ncand[k] += 1;
                }
            }
        }
        let mut pick = [0usize; D];
        loop {
            let mut cell = [0usize; D];
            for k in 0..D {
                cell[k] = cand[k][pick[k]];
            }
            let c = self.linear(&cell);
            let (s, e) = (self.cell_start[c] as usize, self.cell_start[c + 1] as usize);
            for &j in &self.entries[s..e] {
                let j = j as usize;
                let d = self.domain.displacement(x, &pos[j]);
                let r2 = d.norm_squared();
                if r2 < self.radius2 {
                    f(j, d, r2);
                }
            }
            // advance the odometer over the candidate cells
            let mut k = 0;
            loop {
                if k == D {
                    return;
                }
                pick[k] += 1;
                if pick[k] < ncand[k] {
                    break;
                }
                pick[k] = 0;
                k += 1;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A reproducible scatter of points (a linear congruential generator).
    fn scatter<const D: usize>(n: usize, domain: &Domain<D>, spill: f64) -> Vec<Vector<D>> {
        let mut s: u64 = 12345;
        let mut next = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        (0..n)
            .map(|_| {
                let mut x = Vector::<D>::zeros();
                for k in 0..D {
                    let l = domain.hi[k] - domain.lo[k];
                    let extra = if domain.periodic[k] { 0.0 } else { spill };
                    x[k] = domain.lo[k] - extra + next() * (l + 2.0 * extra);
                }
                x
            })
            .collect()
    }

    fn check<const D: usize>(domain: Domain<D>, radius: f64, n: usize) {
        let pos = scatter(n, &domain, radius);
        let mut grid = Grid::new(domain, radius, radius);
        grid.build(&pos);
        for (i, x) in pos.iter().enumerate() {
            let mut found = Vec::new();
            grid.for_each_neighbour(x, &pos, |j, d, r2| {
                assert!((d - domain.displacement(x, &pos[j])).norm() < 1e-12);
                assert!((d.norm_squared() - r2).abs() < 1e-12);
                found.push(j);
            });
            let mut sorted = found.clone();
            sorted.sort_unstable();
            sorted.dedup();
            assert_eq!(sorted.len(), found.len(), "a neighbour was visited twice");
            let brute: Vec<usize> = (0..n)
                .filter(|&j| domain.displacement(x, &pos[j]).norm_squared() < radius * radius)
                .collect();
            assert_eq!(sorted, brute, "particle {i}");
        }
    }

    #[test]
    fn matches_brute_force_without_wrap() {
        let d = Domain {
            lo: Vector::<2>::new(0.0, 0.0),
            hi: Vector::<2>::new(1.0, 0.7),
            periodic: [false; 2],
        };
        check(d, 0.13, 800);
    }

    #[test]
    fn matches_brute_force_with_wrap_along_one_axis() {
        let d = Domain {
            lo: Vector::<2>::new(-0.5, 0.0),
            hi: Vector::<2>::new(0.5, 1.0),
            periodic: [true, false],
        };
        check(d, 0.11, 800);
    }

    #[test]
    fn matches_brute_force_with_wrap_along_all_axes_in_3d() {
        let d = Domain {
            lo: Vector::<3>::zeros(),
            hi: Vector::<3>::new(1.0, 0.6, 0.8),
            periodic: [true; 3],
        };
        check(d, 0.2, 700);
    }

    #[test]
    fn short_periodic_axes_visit_each_neighbour_once() {
        // 2 cells along x, 1 along z: candidate cells repeat after wrapping
        let d = Domain {
            lo: Vector::<3>::zeros(),
            hi: Vector::<3>::new(0.45, 1.0, 0.3),
            periodic: [true, false, true],
        };
        check(d, 0.15, 500);
    }

    #[test]
    fn visiting_order_is_independent_of_thread_count() {
        let d = Domain {
            lo: Vector::<2>::zeros(),
            hi: Vector::<2>::new(1.0, 1.0),
            periodic: [true, true],
        };
        let pos = scatter(5000, &d, 0.0);
        let order = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| {
                let mut g = Grid::new(d, 0.05, 0.0);
                g.build(&pos);
                let mut seq = Vec::new();
                for x in pos.iter().take(200) {
                    g.for_each_neighbour(x, &pos, |j, _, _| seq.push(j));
                }
                seq
            })
        };
        assert_eq!(order(1), order(2));
        assert_eq!(order(1), order(4));
    }
}
