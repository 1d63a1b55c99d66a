//! Splitting a run among processes: what the core needs of a message-passing library, and the
//! recursive coordinate bisection that gives each process its box.
//!
//! The core talks to the other processes through [`Communicator`]: three collective calls on
//! bytes (every process's bytes to every process or to process 0, and one message from each
//! process to each).
//! [`Serial`] is the one process of a run without MPI; the `sph` command implements the trait
//! over MPI. Reductions are built on the gather and summed in rank order, so that a run on the
//! same number of processes gives the same bits every time.
//!
//! Recursive coordinate bisection (Berger & Bokhari 1987): the processes `a..b` share a box;
//! it is cut across its longest axis at the coordinate that leaves ⌊(b − a)/2⌋/(b − a) of its
//! particles below the cut, found by bisecting on the coordinate with global counts; each side
//! is split again until every process has its box.

use crate::domain::Domain;
use crate::particles::Vector;

/// The collective calls between the processes of a run. Every process must make the same
/// calls in the same order.
pub trait Communicator: Send + Sync {
    /// This process's number, `0..size()`.
    fn rank(&self) -> usize;

    /// The number of processes.
    fn size(&self) -> usize;

    /// Every process's `bytes`, in rank order.
    fn all_gather(&self, bytes: &[u8]) -> Vec<Vec<u8>>;

    /// Every process's `bytes`, in rank order, on process 0; none on the others.
    fn gather(&self, bytes: &[u8]) -> Vec<Vec<u8>>;

    /// Sends `outgoing[r]` to process r; returns what each process sent to this one, in rank
    /// order.
    fn all_to_all(&self, outgoing: &[Vec<u8>]) -> Vec<Vec<u8>>;
}

/// A run on one process.
#[derive(Clone, Copy, Debug, Default)]
pub struct Serial;

impl Communicator for Serial {
    fn rank(&self) -> usize {
        0
    }

    fn size(&self) -> usize {
        1
    }

    fn all_gather(&self, bytes: &[u8]) -> Vec<Vec<u8>> {
        vec![bytes.to_vec()]
    }

    fn gather(&self, bytes: &[u8]) -> Vec<Vec<u8>> {
        vec![bytes.to_vec()]
    }

    fn all_to_all(&self, outgoing: &[Vec<u8>]) -> Vec<Vec<u8>> {
        outgoing.to_vec()
    }
}

/// Every process's `values`, in rank order.
pub fn gather_f64(comm: &dyn Communicator, values: &[f64]) -> Vec<Vec<f64>> {
    let bytes: Vec<u8> = values.iter().flat_map(|x| x.to_le_bytes()).collect();
    comm.all_gather(&bytes)
        .iter()
        .map(|b| {
            b.chunks_exact(8)
                .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
                .collect()
        })
        .collect()
}

/// The element-wise sums of `values` over the processes, taken in rank order.
pub fn sum(comm: &dyn Communicator, values: &[f64]) -> Vec<f64> {
    let all = gather_f64(comm, values);
    (0..values.len()).map(|k| all.iter().fold(0.0, |s, v| s + v[k])).collect()
}

/// The largest `value` of any process.
pub fn max(comm: &dyn Communicator, value: f64) -> f64 {
    gather_f64(comm, &[value]).iter().fold(f64::NEG_INFINITY, |m, v| m.max(v[0]))
}

/// Whether `flag` holds on some process.
pub fn any(comm: &dyn Communicator, flag: bool) -> bool {
    comm.all_gather(&[u8::from(flag)]).iter().any(|b| b[0] != 0)
}

/// The first message of the process with the lowest rank that has one.
pub fn first(comm: &dyn Communicator, message: Option<&str>) -> Option<String> {
    let bytes = message.map_or_else(Vec::new, |m| [b"+", m.as_bytes()].concat());
    comm.all_gather(&bytes)
        .into_iter()
        .find(|b| !b.is_empty())
        .map(|b| String::from_utf8_lossy(&b[1..]).into_owned())
}

/// The box of one process: `lo ≤ x < hi` on each axis (infinite on the outer faces of
/// non-periodic axes, so that every particle lies in some box).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds<const D: usize> {
    pub lo: Vector<D>,
    pub hi: Vector<D>,
}

impl<const D: usize> Bounds<D> {
    /// The box of the whole domain.
    pub fn whole(domain: &Domain<D>) -> Self {
        let mut b = Self {
            lo: Vector::repeat(f64::NEG_INFINITY),
            hi: Vector::repeat(f64::INFINITY),
        };
        for k in (0..D).filter(|&k| domain.periodic[k]) {
            b.lo[k] = domain.lo[k];
            b.hi[k] = domain.hi[k];
        }
        b
    }

    /// Whether `x` lies in the box.
    pub fn contains(&self, x: &Vector<D>) -> bool {
        (0..D).all(|k| self.lo[k] <= x[k] && x[k] < self.hi[k])
    }

    /// The distance from `x` to the box, by the minimum image along the domain's periodic
    /// axes: the largest over the axes of the distance to the box's interval.
    pub fn distance(&self, x: &Vector<D>, domain: &Domain<D>) -> f64 {
        (0..D)
            .map(|k| {
                let gap = |y: f64| (self.lo[k] - y).max(y - self.hi[k]).max(0.0);
                if domain.periodic[k] {
                    let l = domain.hi[k] - domain.lo[k];
                    gap(x[k]).min(gap(x[k] - l)).min(gap(x[k] + l))
                } else {
                    gap(x[k])
                }
            })
            .fold(0.0, f64::max)
    }
}

/// The boxes of the `comm.size()` processes, each holding an equal share of the particles, of
/// which this process holds those at `pos`: equal up to the particles that share a cut's
/// coordinate (a row of a lattice), which fall on one side.
pub fn bisect<const D: usize>(comm: &dyn Communicator, pos: &[Vector<D>], domain: &Domain<D>) -> Vec<Bounds<D>> {
    let mut boxes = vec![Bounds::whole(domain); comm.size()];
    split(comm, pos, 0, comm.size(), &mut boxes);
    boxes
}

/// Splits the box of the processes `a..b` (`boxes[a]`) among them.
fn split<const D: usize>(comm: &dyn Communicator, pos: &[Vector<D>], a: usize, b: usize, boxes: &mut [Bounds<D>]) {
    if b - a < 2 {
        return;
    }
    let whole = boxes[a];
    let inside: Vec<&Vector<D>> = pos.iter().filter(|x| whole.contains(x)).collect();
    // the extent of the box's particles on each axis
    let lo = (0..D).map(|k| -max(comm, inside.iter().fold(f64::NEG_INFINITY, |m, x| m.max(-x[k]))));
    let hi = (0..D).map(|k| max(comm, inside.iter().fold(f64::NEG_INFINITY, |m, x| m.max(x[k]))));
    let (lo, hi): (Vec<f64>, Vec<f64>) = (lo.collect(), hi.collect());
    let axis = (0..D).max_by(|&i, &j| (hi[i] - lo[i]).total_cmp(&(hi[j] - lo[j]))).unwrap_or(0);
    let count = |c: f64| sum(comm, &[inside.iter().filter(|x| x[axis] < c).count() as f64])[0];
    let total = sum(comm, &[inside.len() as f64])[0];
    let mid = a + (b - a) / 2;
    let want = (total * (mid - a) as f64 / (b - a) as f64).round();
    let (mut below, mut above) = (lo[axis], hi[axis].max(lo[axis]));
    // 60 halvings take the bracket below the spacing of doubles at any scale
    for _ in 0..60 {
        let c = 0.5 * (below + above);
        if count(c) < want {
            below = c;
        } else {
            above = c;
        }
    }
    let mut left = whole;
    left.hi[axis] = above;
    let mut right = whole;
    right.lo[axis] = above;
    boxes[a..mid].fill(left);
    boxes[mid..b].fill(right);
    split(comm, pos, a, mid, boxes);
    split(comm, pos, mid, b, boxes);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_boxes_share_the_particles_evenly_and_cover_the_domain() {
        let mut all = Vec::new();
        for j in 0..40 {
            for i in 0..(10 + j) {
                all.push(Vector::<2>::new(i as f64 * 0.1 + 0.01 * j as f64, j as f64 * 0.05));
            }
        }
        let domain = Domain {
            lo: Vector::<2>::zeros(),
            hi: Vector::<2>::new(6.0, 2.0),
            periodic: [true, false],
        };
        // one process holding every particle, cutting its box for n processes; a cut falls
        // between rows or columns of the lattice, the longest of 49 particles
        for n in 1..=4 {
            let mut boxes = vec![Bounds::whole(&domain); n];
            split(&Serial, &all, 0, n, &mut boxes);
            let counts: Vec<usize> = boxes.iter().map(|b| all.iter().filter(|x| b.contains(x)).count()).collect();
            assert_eq!(counts.iter().sum::<usize>(), all.len(), "{n} boxes cover every particle once");
            let (lo, hi) = (counts.iter().min().unwrap(), counts.iter().max().unwrap());
            assert!(hi - lo <= 49, "{n} boxes: {counts:?}");
        }
    }

    #[test]
    fn distances_wrap_along_periodic_axes() {
        let domain = Domain {
            lo: Vector::<2>::zeros(),
            hi: Vector::<2>::new(1.0, 1.0),
            periodic: [true, false],
        };
        let b = Bounds {
            lo: Vector::<2>::new(0.0, f64::NEG_INFINITY),
            hi: Vector::<2>::new(0.5, 0.5),
        };
        assert_eq!(b.distance(&Vector::<2>::new(0.95, 0.2), &domain), 0.050000000000000044);
        assert_eq!(b.distance(&Vector::<2>::new(0.7, 0.2), &domain), 0.19999999999999996);
        assert_eq!(b.distance(&Vector::<2>::new(0.2, 0.8), &domain), 0.30000000000000004);
        assert!(b.contains(&Vector::<2>::new(0.0, -5.0)) && !b.contains(&Vector::<2>::new(0.5, 0.1)));
    }
}
