//! Cell-linked list for neighbour search, with periodic wrap along any axis.
//!
//! Cells are at least one search radius wide, so the neighbours of a point lie in its own
//! cell and the 3^D cells around it. Each cell lists its particles in increasing index
//! order, so a neighbour sweep visits them in the same order whatever the thread count.
//!
//! Cells are numbered with axis 0 fastest, so the three cells of a row along axis 0 hold one
//! contiguous run of the entries, swept without a look-up per cell. Periodic wrap costs
//! nothing per pair: a cell across the box's edge holds images shifted by a box length, so
//! the sweep shifts the query point once for the whole cell instead.

use rayon::prelude::*;

use crate::domain::Domain;
use crate::particles::Vector;
use crate::pool::Cheap;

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

/// Consecutive cells `first..end` along one axis, and the shift of the query point that sees
/// the images they hold (a box length where they lie across a periodic edge, else zero).
type CellRun = (usize, usize, f64);

impl<const D: usize> Grid<D> {
    /// A grid for neighbour searches within `radius`, over `domain` widened by `margin` along
    /// its non-periodic axes (to hold wall and mirror particles). Periodic axes must be at least
    /// two radii long, so that no two images of a particle lie within the radius of a point.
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
            debug_assert!(!domain.periodic[k] || n >= 2, "periodic axis {k} shorter than two radii");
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

    /// The cell holding `x`, clamped to the grid: along periodic axes `x` lies in the box
    /// (as [`Domain::wrap`] leaves it), along the others points beyond the margin join the
    /// outermost cells.
    #[inline]
    fn cell_coords(&self, x: &Vector<D>) -> [usize; D] {
        let mut c = [0; D];
        for k in 0..D {
            // truncation is the floor here: negative values clamp to cell 0 either way
            let f = ((x[k] - self.origin[k]) * self.inv_cell[k]) as i64;
            c[k] = f.clamp(0, self.dims[k] as i64 - 1) as usize;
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

    /// Frees the cells' buffers, for a grid that is not read again before its next build.
    pub fn release(&mut self) {
        self.cell_start = Vec::new();
        self.entries = Vec::new();
        self.cell_of = Vec::new();
    }

    /// Sorts the particles at `pos` into cells (a counting sort, stable in particle index).
    pub fn build(&mut self, pos: &[Vector<D>]) {
        let n = pos.len();
        self.cell_start.resize(self.dims.iter().product::<usize>() + 1, 0);
        self.cell_of.resize(n, 0);
        let mut cell_of = std::mem::take(&mut self.cell_of);
        let this = &*self;
        cell_of
            .par_iter_mut()
            .zip(pos.par_iter())
            .cheap()
            .for_each(|(c, x)| *c = this.linear(&this.cell_coords(x)) as u32);
        self.cell_of = cell_of;

        // count into cell_start[c + 1], sum to the starts, place with cell_start[c + 1] as the
        // cursor of cell c (it ends at the start of c + 1)
        let starts = &mut self.cell_start;
        starts.iter_mut().for_each(|s| *s = 0);
        for &c in &self.cell_of {
            starts[c as usize + 1] += 1;
        }
        let mut total = 0;
        for s in starts.iter_mut().skip(1) {
            let count = *s;
            *s = total;
            total += count;
        }
        self.entries.resize(n, 0);
        for (i, &c) in self.cell_of.iter().enumerate() {
            let cursor = &mut starts[c as usize + 1];
            self.entries[*cursor as usize] = i as u32;
            *cursor += 1;
        }
    }

    /// The linear cell index of each particle at the last build.
    pub fn cell_of(&self) -> &[u32] {
        &self.cell_of
    }

    /// The cells around cell `h` along axis `k` in the visiting order −1, 0, +1, as at most
    /// two runs.
    #[inline(always)]
    fn axis_runs(&self, k: usize, h: usize) -> ([CellRun; 2], usize) {
        let n = self.dims[k];
        let none = (0, 0, 0.0);
        if !self.domain.periodic[k] {
            return ([(h.saturating_sub(1), (h + 2).min(n), 0.0), none], 1);
        }
        let length = self.domain.hi[k] - self.domain.lo[k];
        if h == 0 {
            ([(n - 1, n, length), (0, 2, 0.0)], 2)
        } else if h == n - 1 {
            ([(n - 2, n, 0.0), (0, 1, -length)], 2)
        } else {
            ([(h - 1, h + 2, 0.0), none], 1)
        }
    }

    /// Calls `f(j, x − x_j, |x − x_j|²)` for every particle `j` (from the last build) within
    /// the search radius of `x`, the point itself included if it is one of them; x − x_j is
    /// taken to the nearest image along periodic axes, where `x` must lie in the box. The
    /// cells are visited row by row along axis 0, the rows in odometer order over the other
    /// axes, each axis's cells in the order −1, 0, +1 around x's own.
    #[inline]
    pub fn for_each_neighbour<F: FnMut(usize, Vector<D>, f64)>(&self, x: &Vector<D>, pos: &[Vector<D>], mut f: F) {
        let home = self.cell_coords(x);
        let (runs, nruns) = self.axis_runs(0, home[0]);
        // the rows: cells along each of the other axes, with their shifts
        let mut cells = [[(0usize, 0.0f64); 3]; D];
        let mut ncells = [0usize; D];
        for k in 1..D {
            let (axis, count) = self.axis_runs(k, home[k]);
            for &(first, end, shift) in &axis[..count] {
                for c in first..end {
                    cells[k][ncells[k]] = (c, shift);
                    ncells[k] += 1;
                }
            }
        }
        let mut pick = [0usize; D];
        loop {
            let mut row = 0;
            let mut query = *x;
            for k in (1..D).rev() {
                let (c, shift) = cells[k][pick[k]];
                row = row * self.dims[k] + c;
                query[k] += shift;
            }
            let row = row * self.dims[0];
            for &(first, end, shift) in &runs[..nruns] {
                query[0] = x[0] + shift;
                let entries = &self.entries[self.cell_start[row + first] as usize..self.cell_start[row + end] as usize];
                for &j in entries {
                    let j = j as usize;
                    let d = query - pos[j];
                    let r2 = d.norm_squared();
                    if r2 < self.radius2 {
                        f(j, d, r2);
                    }
                }
            }
            // advance the odometer over the rows
            let mut k = 1;
            loop {
                if k >= D {
                    return;
                }
                pick[k] += 1;
                if pick[k] < ncells[k] {
                    break;
                }
                pick[k] = 0;
                k += 1;
            }
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// Reproducible numbers in [0, 1) from `seed` (a linear congruential generator).
    pub(crate) fn uniform(seed: u64) -> impl FnMut() -> f64 {
        let mut s = seed;
        move || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// A reproducible scatter of points from `seed` ([`uniform`]), over the box and `spill`
    /// beyond it along non-periodic axes.
    pub(crate) fn scatter<const D: usize>(n: usize, domain: &Domain<D>, spill: f64, seed: u64) -> Vec<Vector<D>> {
        let mut next = uniform(seed);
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
        let pos = scatter(n, &domain, radius, 12345);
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
        let pos = scatter(5000, &d, 0.0, 12345);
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
