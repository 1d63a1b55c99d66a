//! The background grid of section 2.6: per-cell space averages of the fluid particles'
//! velocity, density and pressure at each step, and their time averages from a start time on.
//!
//! A cell's time average weighs every particle in every sample alike: Σ_s Σ_{i∈cell} f_i over
//! Σ_s n_s, the sums over the samples s from the start time on and n_s the cell's particles in
//! sample s. A cell that some samples find empty (a row of particles crossing the cells'
//! edges, a free surface passing) is averaged over the particles it held, not pulled towards
//! zero by the samples it did not.

use serde::{Deserialize, Serialize};

use crate::particles::{Kind, Particles, Vector};

/// Averages of one cell.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CellAverage {
    pub count: f64,
    /// The mean position of the particles averaged (where they were, not the cell centre).
    pub x: [f64; 3],
    pub u: [f64; 3],
    pub rho: f64,
    pub p: f64,
}

impl CellAverage {
    /// Adds another's count and sums to this one's.
    fn add(&mut self, other: &Self) {
        self.count += other.count;
        for k in 0..3 {
            self.x[k] += other.x[k];
            self.u[k] += other.u[k];
        }
        self.rho += other.rho;
        self.p += other.p;
    }

    /// Multiplies the fields (not the count) by `f`.
    fn scale(&mut self, f: f64) {
        self.x.iter_mut().chain(&mut self.u).for_each(|v| *v *= f);
        self.rho *= f;
        self.p *= f;
    }
}

/// One row of a profile along an axis: the average over all cells at one coordinate.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ProfilePoint {
    /// Cell centre along the profile's axis.
    pub coord: f64,
    /// Mean of the particles' coordinate along the profile's axis: where the velocities
    /// averaged were, the place to compare them with a solution (a lattice row sits off its
    /// cell's centre).
    pub mean: f64,
    /// Mean of the particles' velocity component along axis 0.
    pub u: f64,
    pub rho: f64,
    pub p: f64,
    /// Particles that contributed (per sample, for a time average: mean per sample).
    pub count: f64,
}

/// What a background grid has accumulated: its latest space averages and its time sums
/// (per cell, the particles counted and their fields summed over all samples).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GridState {
    pub space: Vec<CellAverage>,
    pub time_sum: Vec<CellAverage>,
    pub samples: u64,
}

/// A uniform grid of cells over `[lo, hi]`.
#[derive(Clone, Debug)]
pub struct BackgroundGrid<const D: usize> {
    lo: Vector<D>,
    cell: f64,
    dims: [usize; D],
    space: Vec<CellAverage>,
    time_sum: Vec<CellAverage>,
    samples: u64,
    /// Time from which space averages are summed into time averages.
    pub t_start: f64,
}

impl<const D: usize> BackgroundGrid<D> {
    /// Number of cells of edge `cell` over `[lo, hi]`.
    pub fn cell_count(lo: Vector<D>, hi: Vector<D>, cell: f64) -> f64 {
        (0..D).map(|k| ((hi[k] - lo[k]) / cell).ceil().max(1.0)).product()
    }

    /// Cells of edge `cell` covering `[lo, hi]` (the last cell along an axis may stick out).
    pub fn new(lo: Vector<D>, hi: Vector<D>, cell: f64, t_start: f64) -> Self {
        let mut dims = [1; D];
        for k in 0..D {
            dims[k] = (((hi[k] - lo[k]) / cell - 1e-9).ceil() as usize).max(1);
        }
        let n = dims.iter().product();
        Self {
            lo,
            cell,
            dims,
            space: vec![CellAverage::default(); n],
            time_sum: vec![CellAverage::default(); n],
            samples: 0,
            t_start,
        }
    }

    /// Number of cells along each axis.
    pub fn dims(&self) -> [usize; D] {
        self.dims
    }

    /// Edge length of a cell.
    pub fn cell_size(&self) -> f64 {
        self.cell
    }

    /// The centre of the cell with coordinates `c`.
    pub fn centre(&self, c: &[usize; D]) -> Vector<D> {
        let mut x = self.lo;
        for k in 0..D {
            x[k] += (c[k] as f64 + 0.5) * self.cell;
        }
        x
    }

    fn index(&self, x: &Vector<D>) -> Option<usize> {
        let mut idx = 0;
        for k in (0..D).rev() {
            let f = ((x[k] - self.lo[k]) / self.cell).floor();
            if f < 0.0 || f >= self.dims[k] as f64 {
                return None;
            }
            idx = idx * self.dims[k] + f as usize;
        }
        Some(idx)
    }

    fn coords(&self, mut idx: usize) -> [usize; D] {
        let mut c = [0; D];
        for (ck, n) in c.iter_mut().zip(self.dims) {
            *ck = idx % n;
            idx /= n;
        }
        c
    }

    /// Space averages of the fluid particles now; summed into the time averages if `t ≥ t_start`.
    pub fn sample(&mut self, particles: &Particles<D>, t: f64) {
        self.space.iter_mut().for_each(|c| *c = CellAverage::default());
        for i in 0..particles.len() {
            if particles.kind[i] != Kind::Fluid {
                continue;
            }
            if let Some(c) = self.index(&particles.pos[i]) {
                let cell = &mut self.space[c];
                cell.count += 1.0;
                for k in 0..D.min(3) {
                    cell.x[k] += particles.pos[i][k];
                    cell.u[k] += particles.vel[i][k];
                }
                cell.rho += particles.rho[i];
                cell.p += particles.p[i];
            }
        }
        if t >= self.t_start {
            for (sum, cell) in self.time_sum.iter_mut().zip(&self.space) {
                sum.add(cell);
            }
            self.samples += 1;
        }
        for cell in &mut self.space {
            cell.scale(1.0 / cell.count.max(1.0));
        }
    }

    /// Number of samples in the time averages.
    pub fn samples(&self) -> u64 {
        self.samples
    }

    /// What the grid has accumulated.
    pub fn state(&self) -> GridState {
        GridState {
            space: self.space.clone(),
            time_sum: self.time_sum.clone(),
            samples: self.samples,
        }
    }

    /// Puts back what [`Self::state`] took; `None` if it is of a grid with another cell count.
    pub fn set_state(&mut self, state: GridState) -> Option<()> {
        let n = self.space.len();
        (state.space.len() == n && state.time_sum.len() == n).then(|| {
            self.space = state.space;
            self.time_sum = state.time_sum;
            self.samples = state.samples;
        })
    }

    /// The latest space averages, cell by cell (axis 0 fastest), with their centres.
    pub fn space_averages(&self) -> Vec<(Vector<D>, CellAverage)> {
        self.space
            .iter()
            .enumerate()
            .map(|(i, c)| (self.centre(&self.coords(i)), *c))
            .collect()
    }

    /// The time averages, cell by cell, each over the particles it held in all samples, with
    /// `count` the mean number per sample (empty before the first sample).
    pub fn time_averages(&self) -> Vec<(Vector<D>, CellAverage)> {
        if self.samples == 0 {
            return Vec::new();
        }
        let samples = self.samples as f64;
        self.time_sum
            .iter()
            .enumerate()
            .map(|(i, sum)| {
                let mut avg = *sum;
                avg.scale(1.0 / sum.count.max(1.0));
                avg.count = sum.count / samples;
                (self.centre(&self.coords(i)), avg)
            })
            .collect()
    }

    /// A profile along `axis` of the latest space averages (or the time averages) of the
    /// velocity's `component`, density and pressure, each row the mean over the non-empty cells
    /// at that coordinate.
    pub fn profile(&self, axis: usize, component: usize, time_average: bool) -> Vec<ProfilePoint> {
        let cells = if time_average {
            self.time_averages()
        } else {
            self.space_averages()
        };
        let n = self.dims[axis];
        let mut rows = vec![(0.0, 0.0, 0.0, 0.0, 0.0, 0usize); n];
        for (i, (_, c)) in cells.iter().enumerate() {
            if c.count > 0.0 {
                let r = &mut rows[self.coords(i)[axis]];
                r.0 += c.u[component];
                r.1 += c.rho;
                r.2 += c.p;
                r.3 += c.count;
                r.4 += c.x[axis];
                r.5 += 1;
            }
        }
        rows.iter()
            .enumerate()
            .filter(|(_, r)| r.5 > 0)
            .map(|(j, r)| {
                let m = r.5 as f64;
                ProfilePoint {
                    coord: self.lo[axis] + (j as f64 + 0.5) * self.cell,
                    mean: r.4 / m,
                    u: r.0 / m,
                    rho: r.1 / m,
                    p: r.2 / m,
                    count: r.3,
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::particles::NO_PLANE;

    #[test]
    fn averages_per_cell_in_space_and_time() {
        let mut p = Particles::<2>::default();
        // two particles in cell (0, 0), one in cell (1, 1), a wall particle ignored
        p.push(
            Kind::Fluid,
            Vector::<2>::new(0.1, 0.1),
            Vector::<2>::new(1.0, 0.0),
            1000.0,
            1.0,
            NO_PLANE,
        );
        p.push(
            Kind::Fluid,
            Vector::<2>::new(0.3, 0.4),
            Vector::<2>::new(3.0, 2.0),
            1002.0,
            1.0,
            NO_PLANE,
        );
        p.push(
            Kind::Fluid,
            Vector::<2>::new(0.7, 0.9),
            Vector::<2>::new(5.0, 0.0),
            1000.0,
            1.0,
            NO_PLANE,
        );
        p.push(Kind::Wall, Vector::<2>::new(0.2, 0.2), Vector::<2>::new(9.0, 9.0), 1000.0, 1.0, 0);
        let mut g = BackgroundGrid::new(Vector::zeros(), Vector::<2>::new(1.0, 1.0), 0.5, 1.0);
        g.sample(&p, 0.5);
        assert_eq!(g.samples(), 0);
        let cells = g.space_averages();
        assert_eq!(cells[0].1.count, 2.0);
        assert_eq!(cells[0].1.u[0], 2.0);
        assert_eq!(cells[0].1.u[1], 1.0);
        assert_eq!(cells[0].1.rho, 1001.0);
        assert_eq!(cells[3].1.u[0], 5.0);
        assert_eq!(cells[1].1.count, 0.0);
        let prof = g.profile(1, 0, false);
        assert_eq!(prof.len(), 2);
        assert!((prof[0].coord - 0.25).abs() < 1e-15 && prof[0].u == 2.0);
        // where the particles were: cell (0, 0) holds y = 0.1 and 0.4, cell (1, 1) y = 0.9
        assert_eq!(cells[0].1.x[..2], [0.2, 0.25]);
        assert!((prof[0].mean - 0.25).abs() < 1e-15 && (prof[1].mean - 0.9).abs() < 1e-15);
        p.vel[2][0] = 7.0;
        g.sample(&p, 1.0);
        g.sample(&p, 2.0);
        assert_eq!(g.samples(), 2);
        assert_eq!(g.time_averages()[3].1.u[0], 7.0);
        assert_eq!(g.profile(1, 0, true)[1].u, 7.0);
        p.pos[2][1] = 0.7;
        g.sample(&p, 3.0);
        assert!((g.profile(1, 0, true)[1].mean - (0.9 + 0.9 + 0.7) / 3.0).abs() < 1e-15);
        // a sample that finds cell (1, 1) empty, its particle gone to cell (1, 0), leaves the
        // cell's time average as it was, over the particles it held
        p.pos[2] = Vector::<2>::new(0.7, 0.3);
        g.sample(&p, 4.0);
        let cells = g.time_averages();
        assert_eq!((cells[3].1.u[0], cells[3].1.count), (7.0, 0.75));
        assert!((cells[3].1.x[1] - (0.9 + 0.9 + 0.7) / 3.0).abs() < 1e-15);
        assert_eq!((cells[1].1.u[0], cells[1].1.x[1], cells[1].1.count), (7.0, 0.3, 0.25));
        // two particles in one sample weigh twice: cell (0, 0) held (1, 0) and (3, 2) four times
        assert_eq!(cells[0].1.u[..2], [2.0, 1.0]);
    }
}
