//! Fluid blocks on the particle lattice, and the fluid removed where it overlaps a wall.

use std::collections::HashMap;

use super::boundaries::Boundary;
use super::mesh::Mesh;
use super::shapes::{Shape, lattice, lattice_numbers, lattice_over, lattice_point};
use crate::particles::Vector;

/// The lattice points of a block: a box from its lower corner, with the whole spacings that fit
/// along each axis (a box a whole number of spacings wide is filled exactly); any other shape
/// (a model of a box with its corner on that lattice fills as the box does) with the points of
/// the lattice anchored at `origin` that lie inside it.
pub fn block_points<const D: usize>(shape: &Shape<D>, dx: f64, origin: &Vector<D>) -> Vec<Vector<D>> {
    match *shape {
        Shape::Box { lo, hi } => {
            let counts: [usize; D] = std::array::from_fn(|k| whole_cells(hi[k] - lo[k], dx));
            lattice(lo, counts, dx)
        }

        Shape::Mesh(ref m) => {
            let (lo, hi) = m.bounds();
            let first: [i64; D] = std::array::from_fn(|k| ((lo[k] - origin[k]) / dx).floor() as i64);
            let counts: [usize; D] = std::array::from_fn(|k| (((hi[k] - origin[k]) / dx).ceil() as i64 - first[k]).max(0) as usize);
            let start = Vector::<D>::from_fn(|k, _| origin[k] + first[k] as f64 * dx);
            let mut inside = Vec::new();
            inside_lattice(m, &start, counts, dx, [0; D], counts, &mut inside);
            inside.sort_unstable();
            inside.into_iter().map(|idx| lattice_point(&start, counts, dx, idx)).collect()
        }
        _ => {
            let (lo, hi) = shape.bounds();
            lattice_over(&lo, &hi, dx, origin).filter(|x| shape.contains(x)).collect()
        }
    }
}

/// The numbers of the points of the lattice (`start`, `counts`, `dx`) with indices `first..end`
/// along each axis that lie inside model `m`, into `inside`: a box of the lattice none of whose
/// points can be nearer the surface than its centre's distance (less half its diagonal) is
/// wholly inside or outside, as its centre is; another is split along its longest side, down
/// to single points. Only the boxes the surface passes through are looked into.
fn inside_lattice<const D: usize>(
    m: &Mesh<D>,
    start: &Vector<D>,
    counts: [usize; D],
    dx: f64,
    first: [usize; D],
    end: [usize; D],
    inside: &mut Vec<usize>,
) {
    let sides: [usize; D] = std::array::from_fn(|k| end[k] - first[k]);
    if sides.contains(&0) {
        return;
    }
    let centre = Vector::<D>::from_fn(|k, _| start[k] + 0.5 * (first[k] + end[k]) as f64 * dx);
    let half = 0.5 * dx * Vector::<D>::from_fn(|k, _| (sides[k] - 1) as f64).norm();
    if sides.iter().all(|&n| n == 1) {
        if m.contains(&centre) {
            inside.extend(lattice_numbers(counts, first, end));
        }
        return;
    }
    let d = m.distance_within(&centre, half * (1.0 + 1e-9) + 1e-12);
    if d.abs() > half * (1.0 + 1e-9) {
        if d < 0.0 {
            inside.extend(lattice_numbers(counts, first, end));
        }
        return;
    }
    let k = (0..D).max_by_key(|&k| sides[k]).unwrap_or(0);
    let middle = first[k] + sides[k] / 2;
    let (mut upper_first, mut lower_end) = (first, end);
    upper_first[k] = middle;
    lower_end[k] = middle;
    inside_lattice(m, start, counts, dx, first, lower_end, inside);
    inside_lattice(m, start, counts, dx, upper_first, end, inside);
}

/// The cells of width `dx` that fit in `length`: its rounded ratio where that is within 1e-6 of
/// exact, else the whole cells below it.
pub fn whole_cells(length: f64, dx: f64) -> usize {
    let n = (length / dx).round();
    if (n * dx - length).abs() <= 1e-6 * length {
        n as usize
    } else {
        (length / dx).floor() as usize
    }
}

/// The cells (of side Δx about each) of a solid's wall particles, on the lattice of spacing
/// Δx anchored at `origin` that they were taken from.
#[derive(Clone, Debug)]
pub struct WallCells<const D: usize> {
    origin: Vector<D>,
    dx: f64,
    cells: std::collections::HashSet<[i64; D]>,
}

impl<const D: usize> WallCells<D> {
    /// The cells of the wall particles at `points`, lattice points origin + (i + ½) Δx.
    pub fn new<'a>(points: impl Iterator<Item = &'a Vector<D>>, origin: Vector<D>, dx: f64) -> Self {
        let cells = points
            .map(|x| std::array::from_fn(|k| ((x[k] - origin[k]) / dx).floor() as i64))
            .collect();
        Self { origin, dx, cells }
    }

    /// Whether the cell of a particle at `x` overlaps a wall particle's: their centres nearer
    /// than Δx along every axis.
    pub fn overlaps(&self, x: &Vector<D>) -> bool {
        let at: [f64; D] = std::array::from_fn(|k| (x[k] - self.origin[k]) / self.dx - 0.5);
        let base: [i64; D] = std::array::from_fn(|k| at[k].floor() as i64);
        (0..2usize.pow(D as u32)).any(|corner| {
            let cell: [i64; D] = std::array::from_fn(|k| base[k] + ((corner >> k) & 1) as i64);
            (0..D).all(|k| (at[k] - cell[k] as f64).abs() < 1.0 - 1e-6) && self.cells.contains(&cell)
        })
    }
}

/// The clearances of points from the model boundaries, decided by cells where they can be: a
/// cell whose centre lies farther from the surface than its half-diagonal plus the reach asked
/// for holds points all beyond that reach on the same side (the distance is 1-Lipschitz). Cells
/// of 4 Δx that the surface passes near are halved twice, and only the points of the Δx cells it
/// passes near are looked at one by one, each with a search no wider than those cells (a point
/// deep in a large model is near no face, and its side costs a winding number).
pub struct Clearances<const D: usize> {
    origin: Vector<D>,
    dx: f64,
    /// Per boundary, the centres' clearances of the cells of 4 Δx, 2 Δx and Δx.
    cells: Vec<[HashMap<[i64; D], f64>; 3]>,
}

impl<const D: usize> Clearances<D> {
    /// For `n` boundaries, the cells anchored at `origin`.
    pub fn new(n: usize, origin: Vector<D>, dx: f64) -> Self {
        Self {
            origin,
            dx,
            cells: vec![std::array::from_fn(|_| HashMap::new()); n],
        }
    }

    /// The clearance of `x` from boundary `b` (number `i`): exact within `reach` of its
    /// surface, else a value beyond `reach` on the same side.
    pub fn of(&mut self, i: usize, b: &Boundary<D>, x: &Vector<D>, reach: f64) -> f64 {
        if !matches!(b.shape, Shape::Mesh(_)) {
            return b.clearance(x);
        }
        let diagonal = (D as f64).sqrt();
        for (level, cells) in self.cells[i].iter_mut().enumerate() {
            let cell = self.dx * [4.0, 2.0, 1.0][level];
            let key: [i64; D] = std::array::from_fn(|k| ((x[k] - self.origin[k]) / cell).floor() as i64);
            let half = 0.5 * cell * diagonal;
            let centre = Vector::<D>::from_fn(|k, _| self.origin[k] + (key[k] as f64 + 0.5) * cell);
            let at_centre = *cells
                .entry(key)
                .or_insert_with(|| b.clearance_within(&centre, half + 2.0 * reach + self.dx));
            if at_centre.abs() > half + reach {
                return at_centre.signum() * (at_centre.abs() - half);
            }
        }
        // the surface passes within reach + half a diagonal of x's Δx cell's centre
        b.clearance_within(x, reach + (diagonal + 1.0) * self.dx)
    }
}

/// A fluid particle at `x` moved out to a quarter spacing from the surface of each solid
/// whose wall particles `cells[i]` hold where it lies nearer (a lattice point just outside a
/// curved surface), along the surface's normal: out of the backstop's range, which would push
/// it at once.
pub fn clear_of_solids<const D: usize>(
    mut x: Vector<D>,
    boundaries: &[Boundary<D>],
    cells: &[Option<WallCells<D>>],
    clearances: &mut Clearances<D>,
    dx: f64,
) -> Vector<D> {
    for (i, b) in (0..boundaries.len())
        .filter(|&i| boundaries[i].solid() && cells[i].is_some())
        .map(|i| (i, &boundaries[i]))
    {
        let d = clearances.of(i, b, &x, 0.25 * dx);
        if (0.0..0.25 * dx).contains(&d) {
            let (normal, _) = b.shape.nearest(&x);
            x += normal * (0.25 * dx - d);
        }
    }
    x
}

/// Whether a fluid particle at `x` overlaps a wall: closer than half a spacing to a
/// container's face, or behind it; inside a solid, or (where `cells[i]` holds solid i's wall
/// particles) in a cell that overlaps one of its wall particles' (so that the fluid and the
/// solid's wall particles tile the lattice, and the fluid displaces the solid's volume); without
/// wall particles, closer than half a spacing to the solid's surface.
pub fn overlaps_wall<const D: usize>(
    x: &Vector<D>,
    boundaries: &[Boundary<D>],
    cells: &[Option<WallCells<D>>],
    clearances: &mut Clearances<D>,
    dx: f64,
) -> bool {
    (0..boundaries.len()).any(|i| {
        let b = &boundaries[i];
        match &cells[i] {
            Some(c) if b.solid() => clearances.of(i, b, x, 0.5 * dx) < 0.0 || c.overlaps(x),
            _ => clearances.of(i, b, x, 0.5 * dx) < 0.5 * dx * (1.0 - 1e-6),
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_disc_holds_the_lattice_points_inside_it() {
        let disc = Shape::<2>::Sphere {
            centre: Vector::<2>::new(0.5, 0.5),
            radius: 0.3,
        };
        let points = block_points(&disc, 0.01, &Vector::zeros());
        let area = points.len() as f64 * 1e-4;
        assert!((area - std::f64::consts::PI * 0.09).abs() < 0.01 * area, "{area}");
        assert!(points.iter().all(|x| disc.contains(x)));
        let b = Shape::<2>::Box {
            lo: Vector::<2>::new(0.1, 0.0),
            hi: Vector::<2>::new(0.35, 0.2),
        };
        // 2.5 cells fit along x: two are filled
        assert_eq!(block_points(&b, 0.1, &Vector::zeros()).len(), 2 * 2);
    }

    #[test]
    fn a_cell_overlaps_a_wall_cell_nearer_than_a_spacing_on_every_axis() {
        let dx = 0.1;
        let walls = [Vector::<2>::new(0.05, 0.05), Vector::<2>::new(0.15, 0.05)];
        let cells = WallCells::new(walls.iter(), Vector::zeros(), dx);
        // the lattice points around: only the walls' own
        assert!(cells.overlaps(&walls[0]) && cells.overlaps(&walls[1]));
        assert!(!cells.overlaps(&Vector::<2>::new(0.25, 0.05)) && !cells.overlaps(&Vector::<2>::new(0.05, 0.15)));
        // a point off the lattice: within a spacing of a wall along both axes
        assert!(cells.overlaps(&Vector::<2>::new(0.2, 0.1)));
        assert!(!cells.overlaps(&Vector::<2>::new(0.26, 0.1)) && !cells.overlaps(&Vector::<2>::new(0.2, 0.151)));
    }
}
