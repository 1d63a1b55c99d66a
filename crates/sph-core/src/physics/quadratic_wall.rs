//! A viscous term exact for quadratic velocity fields, beside fixed wall particles too.
//!
//! Three errors of the Morris term (with Morris et al.'s 1997 no-slip extrapolation) make it
//! miss a Poiseuille profile by 0.2 % of its peak at any resolution where the particles stay on
//! their lattice (low Reynolds number):
//!
//! - on a particle arrangement, the Laplacian Σ_b V_b 2 F'_ab (uₐ − u_b), F' = F r²/(r² + η²)
//!   (F = (1/r) dW/dr, V_b = m_b (1/ρₐ + 1/ρ_b)/2 as in the Morris term; with m_b/ρ_b the
//!   rows' small density differences raise Poiseuille's l2_rel at L/50 and Re = 0.01 from
//!   3.0·10⁻⁷ to 3.5·10⁻⁷), is M:∇∇u with the moment M = −Σ_b V_b F'_ab r_ab r_abᵀ, which is the
//!   identity only in the continuum (1.0024 I on a square lattice with h = 1.2 Δx, anisotropic
//!   once the rows slide). Each pair's weight is therefore multiplied by 1 + r̂ᵀ B r̂, with the
//!   symmetric B of each particle solving −Σ_b V_b F'_ab (1 + r̂ᵀ B r̂) r_ab r_abᵀ = I, and
//!   (Bₐ + B_b)/2 between two fluid particles (Bₐ beside a wall particle). B is scaled back to
//!   |B| ≤ 0.1 (Frobenius norm), so that a free surface's truncated sum is left alone;
//! - Morris's wall velocity u_b = u_w − (d_b/dₐ)(uₐ − u_w) continues the profile linearly, so a
//!   profile's curvature ∂²u/∂n² is lost at the wall particles: the fluid beside a wall runs
//!   1 % fast at L/50. Here each fluid particle a within the kernel radius of a wall fits
//!   u − u_w = α s + γ s² (s the distance from the wall) to its fluid neighbours and itself by
//!   kernel-weighted least squares and gives a wall particle at depth d_b behind the wall
//!   u_b = u_w − α d_b + γ d_b². Where the fit is ill-posed (its normal matrix's determinant
//!   below 10⁻³ of its diagonal's product), Morris's continuation is used;
//! - the pair weight (Bₐ + B_b)/2 keeps the pair term antisymmetric, but where the rows slide
//!   past each other B varies from row to row and the sum's second moment misses the identity
//!   (Poiseuille at L/20, Re = 0.01, t = L²/ν: the bulk's Laplacian 2.4·10⁻⁷ too large, from the
//!   rows' offsets), and the sum's first moment Σ_b K_ab w_ab r_ab (K_ab = −m_b (1/ρₐ + 1/ρ_b)
//!   r dW/dr / (r² + η²) the weight of v_b − vₐ) is not zero on shifted rows. So each fluid
//!   particle also takes ν (Σ_b K_ab r̂ᵀ(Bₐ − B_b)r̂/2 (v_b − vₐ) + ∇vₐ Σ_b K_ab (1 + r̂ᵀBₐr̂) r_ab),
//!   which turns its pair weights into its own Bₐ's and subtracts the first moment (Fatehi &
//!   Manzari 2011): the sum is then exact for a quadratic field on any arrangement but for
//!   the error of ∇vₐ (on rows shifted by a third of a spacing, 10⁻⁶ of the Laplacian beside the
//!   wall, 10⁻⁷ in the bulk, against 10⁻⁴ to 6·10⁻³ without the correction). ∇vₐ is the
//!   corrected gradient (Σ_b V_b (v_b − vₐ) ∇ₐWᵀ)(Σ_b V_b (x_b − xₐ) ∇ₐWᵀ)⁻¹ over the fluid
//!   neighbours and the wall particles of a's fit at the fit's velocity (V_b = m_b/ρ_b), exact
//!   for a linear field (with the fluid only it misses a quadratic one beside the wall by
//!   O(Δx ∂²u/∂n²), which the wall's first moment turns into an error of 10⁻⁴ of the Laplacian
//!   in the first row); zero where that matrix is singular.
//!   The pair terms no longer sum to zero exactly (the correction is not a pair force), but
//!   differ from a conserving sum by the lattice error they remove.

use nalgebra::{Matrix3, SMatrix, SVector};
use rayon::prelude::*;

use super::Pair;
use super::walls::{Morris, NoSlip, Plane};
use crate::kernel::Kernel;
use crate::neighbours::Neighbours;
use crate::particles::{Kind, NO_PLANE, Particles, Vector};

/// The largest Frobenius norm of a correction B.
const MAX_CORRECTION: f64 = 0.1;

/// Unknowns of B in up to three dimensions (its upper triangle), and the index pairs they hold.
const K: usize = 6;
const ENTRIES: [(usize, usize); K] = [(0, 0), (0, 1), (1, 1), (0, 2), (1, 2), (2, 2)];

/// The upper triangle (i ≤ j) of a K × K matrix on those entries, two dimensions' first.
const UPPER: [(usize, usize); 21] = [
    (0, 0),
    (0, 1),
    (0, 2),
    (1, 1),
    (1, 2),
    (2, 2),
    (0, 3),
    (0, 4),
    (0, 5),
    (1, 3),
    (1, 4),
    (1, 5),
    (2, 3),
    (2, 4),
    (2, 5),
    (3, 3),
    (3, 4),
    (3, 5),
    (4, 4),
    (4, 5),
    (5, 5),
];

/// What the viscous term needs of a fluid particle, set before each evaluation of the rates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallFit<const D: usize> {
    /// B of the pair weights 1 + r̂ᵀ B r̂.
    pub correction: SMatrix<f64, D, D>,
    /// The plane of the fit, `NO_PLANE` where there is none.
    pub plane: u32,
    /// α and γ of u − u_w = α s + γ s².
    pub slope: Vector<D>,
    pub curvature: Vector<D>,
    /// The acceleration that gives the viscous sum a's own weights and no first moment.
    pub viscous: Vector<D>,
}

impl<const D: usize> WallFit<D> {
    /// The fit continued through `wall` to a point x behind it: u_w − α d + γ d², d the depth
    /// of x behind the wall.
    #[inline(always)]
    pub fn velocity_behind(&self, wall: &Plane<D>, x: &Vector<D>) -> Vector<D> {
        let d = -wall.distance(x);
        wall.velocity + self.curvature * (d * d) - self.slope * d
    }
}

/// The pass that sets every fluid particle's [`WallFit`] (in `Particles::wall_fit`).
#[derive(Clone, Debug)]
pub struct QuadraticFit<const D: usize, Kn> {
    pub kernel: Kn,
    /// η² of the pair terms.
    pub eta2: f64,
    /// The kinematic viscosity ν of the Morris term.
    pub nu: f64,
    pub planes: Vec<Plane<D>>,
}

impl<const D: usize, Kn: Kernel> QuadraticFit<D, Kn> {
    pub fn apply(&self, particles: &mut Particles<D>, neighbours: Neighbours<'_, D>, n_fluid: usize) {
        let radius = self.kernel.radius();
        let (r_max2, eta2) = (radius * radius, self.eta2);
        let n = D * (D + 1) / 2;
        let n_upper = n * (n + 1) / 2;
        let p = &*particles;
        let mut fits: Vec<WallFit<D>> = (0..n_fluid)
            .into_par_iter()
            .with_min_len(256)
            .map(|a| {
                let x = p.pos[a];
                // the nearest plane within reach of the kernel
                let near = self
                    .planes
                    .iter()
                    .enumerate()
                    .map(|(k, w)| (k, w.distance(&x)))
                    .filter(|&(_, d)| d > 0.0 && d < radius)
                    .min_by(|l, r| l.1.total_cmp(&r.1));
                // the moment M = Σ c r² r rᵀ and the fourth moments Σ c (r rᵀ) ⊗ (r rᵀ), on the
                // entries of B's upper triangle (c = −V F'/r² of the pair)
                let (mut moment, mut fourth) = (SVector::<f64, K>::zeros(), [0.0; UPPER.len()]);
                // Σ w s², Σ w s³, Σ w s⁴ and Σ w s u, Σ w s² u, a itself included
                let (mut m2, mut m3, mut m4) = (0.0, 0.0, 0.0);
                let (mut r1, mut r2) = (Vector::<D>::zeros(), Vector::<D>::zeros());
                let mut add = |s: f64, u: Vector<D>, w: f64| {
                    let s2 = s * s;
                    m2 += w * s2;
                    m3 += w * s2 * s;
                    m4 += w * s2 * s2;
                    r1 += u * (w * s);
                    r2 += u * (w * s2);
                };
                if let Some((k, d_a)) = near {
                    add(d_a, p.vel[a] - self.planes[k].velocity, self.kernel.w(0.0));
                }
                let rho_a = p.rho[a];
                // inlined: a call per neighbour would keep the sums in memory
                neighbours.for_each(
                    a,
                    &p.pos,
                    #[inline(always)]
                    |b, r_ab, rr| {
                        if rr >= r_max2 {
                            return;
                        }
                        let r = rr.sqrt();
                        // the Morris term's volume m_b (1/ρₐ + 1/ρ_b)/2, in one division; at r = 0
                        // (coincident particles) c is not finite and B is zero
                        let rho_b = p.rho[b];
                        let c = -p.mass[b] * self.kernel.dw_dr(r) * (rho_a + rho_b) / (2.0 * r * rho_a * rho_b * (rr + eta2));
                        let mut rkl = [0.0; K];
                        for (i, &(k, l)) in ENTRIES[..n].iter().enumerate() {
                            rkl[i] = r_ab[k] * r_ab[l];
                            moment[i] += c * rr * rkl[i];
                        }
                        for (f, &(i, j)) in fourth.iter_mut().zip(&UPPER[..n_upper]) {
                            *f += c * rkl[i] * rkl[j];
                        }
                        if let (Some((k, d_a)), Kind::Fluid) = (near, p.kind[b]) {
                            let w = &self.planes[k];
                            add(d_a - r_ab.dot(&w.normal), p.vel[b] - w.velocity, self.kernel.w(r));
                        }
                    },
                );
                let det = m2 * m4 - m3 * m3;
                let (plane, slope, curvature) = match near {
                    Some((k, _)) if det > 1e-3 * m2 * m4 => (k as u32, (r1 * m4 - r2 * m3) / det, (r2 * m2 - r1 * m3) / det),
                    _ => (NO_PLANE, Vector::zeros(), Vector::zeros()),
                };
                WallFit {
                    correction: correction(moment, &fourth, n),
                    plane,
                    slope,
                    curvature,
                    viscous: Vector::zeros(),
                }
            })
            .collect();
        let viscous: Vec<Vector<D>> = (0..n_fluid)
            .into_par_iter()
            .with_min_len(256)
            .map(|a| self.viscous(a, p, &fits, neighbours))
            .collect();
        for (f, v) in fits.iter_mut().zip(viscous) {
            f.viscous = v;
        }
        particles.wall_fit = fits;
    }

    /// [`WallFit::viscous`] of fluid particle a, from every particle's B.
    fn viscous(&self, a: usize, p: &Particles<D>, fits: &[WallFit<D>], neighbours: Neighbours<'_, D>) -> Vector<D> {
        let radius = self.kernel.radius();
        let (r_max2, eta2) = (radius * radius, self.eta2);
        let fit = &fits[a];
        let (b_a, v_a, rho_a) = (&fit.correction, p.vel[a], p.rho[a]);
        // Σ K w r, Σ K r̂ᵀ(Bₐ − B_b)r̂/2 (v_b − vₐ), and the gradient's Σ V (v_b − vₐ) ∇Wᵀ and Σ V (x_b − xₐ) ∇Wᵀ
        let (mut first, mut spread) = (Vector::<D>::zeros(), Vector::<D>::zeros());
        let (mut dv_grad, mut dx_grad) = (SMatrix::<f64, D, D>::zeros(), SMatrix::<f64, D, D>::zeros());
        neighbours.for_each(
            a,
            &p.pos,
            #[inline(always)]
            |b, r_ab, rr| {
                if rr >= r_max2 || rr == 0.0 {
                    return;
                }
                let r = rr.sqrt();
                let (dw, rho_b) = (self.kernel.dw_dr(r), p.rho[b]);
                let k = -p.mass[b] * (rho_a + rho_b) * r * dw / (rho_a * rho_b * (rr + eta2));
                let along = |m: &SMatrix<f64, D, D>| r_ab.dot(&(m * r_ab)) / rr;
                let on_a = along(b_a);
                first += r_ab * (k * (1.0 + on_a));
                let dv = match p.kind[b] {
                    Kind::Fluid => {
                        let dv = p.vel[b] - v_a;
                        spread += dv * (0.5 * k * (on_a - along(&fits[b].correction)));
                        dv
                    }
                    // a wall particle on a's plane, at the velocity of a's fit
                    _ if p.plane[b] == fit.plane => fit.velocity_behind(&self.planes[fit.plane as usize], &p.pos[b]) - v_a,
                    _ => return,
                };
                let grad = r_ab * (p.mass[b] / rho_b * dw / r);
                dv_grad += dv * grad.transpose();
                dx_grad -= r_ab * grad.transpose();
            },
        );
        let grad = dx_grad.try_inverse().map_or_else(SMatrix::zeros, |inv| dv_grad * inv);
        (spread + grad * first) * self.nu
    }
}

/// B from M and the fourth moments: Σ_j map(i, j) B_j = (I − M)_i, where
/// map(i, j) = fourth(i, j) × (2 if B_j is off the diagonal, else 1) (B_j counted on both sides
/// of the diagonal), B scaled to norm ≤ [`MAX_CORRECTION`]; zero where the map is singular.
fn correction<const D: usize>(moment: SVector<f64, K>, upper: &[f64; UPPER.len()], n: usize) -> SMatrix<f64, D, D> {
    let mut fourth = SMatrix::<f64, K, K>::identity();
    for (&f, &(i, j)) in upper.iter().zip(&UPPER[..n * (n + 1) / 2]) {
        fourth[(i, j)] = f;
        fourth[(j, i)] = f;
    }
    // map · B = fourth · y with y_j = B_j × (2 or 1): fourth is symmetric (its upper triangle
    // summed), positive definite where the support is full
    let mut rhs = -moment;
    for (i, &(k, l)) in ENTRIES[..n].iter().enumerate() {
        if k == l {
            rhs[i] += 1.0;
        }
    }
    let y = if n == 3 {
        let m: Matrix3<f64> = fourth.fixed_view::<3, 3>(0, 0).into_owned();
        m.try_inverse().map(|inv| {
            let y = inv * rhs.fixed_rows::<3>(0);
            SVector::<f64, K>::from_fn(|i, _| if i < 3 { y[i] } else { 0.0 })
        })
    } else {
        fourth.cholesky().map(|c| c.solve(&rhs))
    };
    let mut b = SMatrix::<f64, D, D>::zeros();
    if let Some(y) = y {
        for (i, &(k, l)) in ENTRIES[..n].iter().enumerate() {
            let x = if k == l { y[i] } else { y[i] / 2.0 };
            b[(k, l)] = x;
            b[(l, k)] = x;
        }
    }
    let norm = b.norm();
    if !norm.is_finite() {
        return SMatrix::zeros();
    }
    if norm > MAX_CORRECTION {
        b *= MAX_CORRECTION / norm;
    }
    b
}

/// The pair weight 1 + r̂ᵀ B r̂.
#[inline(always)]
fn weight<const D: usize>(b: &SMatrix<f64, D, D>, pair: &Pair<D>) -> f64 {
    1.0 + pair.r_ab.dot(&(b * pair.r_ab)) / pair.r2
}

/// The viscous velocity difference of [`QuadraticFit`]: (vₐ − v_b)(1 + r̂ᵀ(Bₐ + B_b)r̂/2)
/// between fluid particles, (vₐ − u_b)(1 + r̂ᵀBₐr̂) with a wall particle b, u_b from a's fit on
/// b's plane, else from Morris's continuation.
#[derive(Clone, Debug)]
pub struct QuadraticNoSlip<const D: usize> {
    pub morris: Morris<D>,
}

impl<const D: usize> NoSlip<D> for QuadraticNoSlip<D> {
    #[inline(always)]
    fn relative_velocity(&self, a: usize, b: usize, particles: &Particles<D>, pair: &Pair<D>) -> Vector<D> {
        let fit = &particles.wall_fit[a];
        let plane = particles.plane[b];
        if plane == NO_PLANE {
            return self.between_fluid(a, b, particles, pair);
        }
        let w = weight(&fit.correction, pair);
        if plane != fit.plane {
            return self.morris.relative_velocity(a, b, particles, pair) * w;
        }
        let u_b = fit.velocity_behind(&self.morris.planes[plane as usize], &particles.pos[b]);
        (particles.vel[a] - u_b) * w
    }

    #[inline(always)]
    fn between_fluid(&self, a: usize, b: usize, particles: &Particles<D>, pair: &Pair<D>) -> Vector<D> {
        let c = (particles.wall_fit[a].correction + particles.wall_fit[b].correction) * 0.5;
        pair.v_ab * weight(&c, pair)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::Domain;
    use crate::grid::Grid;
    use crate::kernel::Smoothing;
    use crate::physics::eta2;
    use crate::physics::viscosity::{MorrisViscosity, Viscosity};

    /// Fluid on a lattice of spacing 0.1 above a floor at y = 0 moving at u = 2 (row j shifted
    /// by `shift(j)` spacings), three wall layers below it, velocity `u(y)` along x.
    fn scene(shift: impl Fn(f64) -> f64, u: impl Fn(f64) -> f64) -> (Particles<2>, usize, QuadraticFit<2, Smoothing<2>>, Grid<2>) {
        let (dx, kernel) = (0.1, Smoothing::<2>::new(0.12));
        let floor = Plane {
            point: Vector::<2>::zeros(),
            normal: Vector::<2>::new(0.0, 1.0),
            velocity: Vector::<2>::new(2.0, 0.0),
        };
        let mut p = Particles::<2>::default();
        for j in 0..8 {
            for i in 0..12 {
                let x = Vector::<2>::new((i as f64 + shift(j as f64)).rem_euclid(12.0) * dx, (j as f64 + 0.5) * dx);
                p.push(Kind::Fluid, x, Vector::<2>::new(u(x[1]), 0.0), 1000.0, 10.0, NO_PLANE);
            }
        }
        let n_fluid = p.len();
        for j in 0..3 {
            for i in 0..12 {
                let x = Vector::<2>::new(i as f64 * dx, -(j as f64 + 0.5) * dx);
                p.push(Kind::Wall, x, floor.velocity, 1000.0, 10.0, 0);
            }
        }
        let domain = Domain {
            lo: Vector::<2>::new(0.0, -0.3),
            hi: Vector::<2>::new(1.2, 0.8),
            periodic: [true, false],
        };
        let mut grid = Grid::new(domain, kernel.radius(), kernel.radius());
        grid.build(&p.pos);
        let fit = QuadraticFit {
            kernel,
            eta2: eta2(kernel.h()),
            nu: 0.3,
            planes: vec![floor],
        };
        (p, n_fluid, fit, grid)
    }

    #[test]
    fn the_fit_recovers_a_quadratic_profile_beside_the_wall() {
        let (mut p, n_fluid, fit, grid) = scene(|_| 0.0, |y| 2.0 + 3.0 * y - 5.0 * y * y);
        fit.apply(&mut p, Neighbours::Cells(&grid), n_fluid);
        // rows at 0.05, 0.15, 0.25 lie within the kernel radius 0.3 of the floor
        for (a, f) in p.wall_fit.iter().enumerate() {
            if p.pos[a][1] < 0.3 {
                assert_eq!(f.plane, 0);
                assert!((f.slope[0] - 3.0).abs() < 1e-9 && (f.curvature[0] + 5.0).abs() < 1e-9, "{f:?}");
            } else {
                assert_eq!(f.plane, NO_PLANE);
            }
        }
    }

    #[test]
    fn the_corrected_viscous_sum_is_exact_for_a_quadratic_profile() {
        // u = 2 + 3y − 5y², ν ∂²u/∂y² = −10ν, at every fluid particle: on a square lattice, on
        // rows sheared evenly and on rows shifted unevenly (a profile's shear, 0.3 j + 0.05 j²
        // spacings); the pair sum alone (weights (Bₐ + B_b)/2, a first moment where the rows
        // are shifted) misses it there by 1e-4 to 6e-3, the correction by at most 2.3e-6, and
        // Morris's linear continuation misses it by 28 % beside the wall
        let u = |y: f64| 2.0 + 3.0 * y - 5.0 * y * y;
        let nu = 0.3;
        type Shift = fn(f64) -> f64;
        let shifts: [(&str, Shift); 3] = [
            ("square", |_| 0.0),
            ("sheared", |j| 0.3 * j),
            ("uneven", |j| 0.3 * j + 0.05 * j * j),
        ];
        for (name, shift) in shifts {
            let (mut p, n_fluid, fit, grid) = scene(shift, u);
            fit.apply(&mut p, Neighbours::Cells(&grid), n_fluid);
            let no_slip = QuadraticNoSlip {
                morris: Morris {
                    planes: fit.planes.clone(),
                    beta_max: 6.0,
                    min_distance: 0.05,
                },
            };
            let term = MorrisViscosity::new(nu);
            let (mut pair_sum_error, mut corrected_error) = (0.0_f64, 0.0_f64);
            // rows far enough from the open top to have a full support
            for a in (0..n_fluid).filter(|&a| p.pos[a][1] < 0.45) {
                let (mut pairs, mut morris) = (Vector::<2>::zeros(), Vector::<2>::zeros());
                Neighbours::Cells(&grid).for_each(a, &p.pos, |b, r_ab, r2| {
                    let side = |i: usize| crate::physics::Side::new(p.rho[i], p.mass[i]);
                    let k = fit.kernel.grad_factor(r2.sqrt());
                    let pair = Pair::new(r_ab, r2, k, fit.eta2, p.vel[a] - p.vel[b], side(a), side(b));
                    pairs += term.accel(&pair, &no_slip.relative_velocity(a, b, &p, &pair)) * p.mass[b];
                    morris += term.accel(&pair, &no_slip.morris.relative_velocity(a, b, &p, &pair)) * p.mass[b];
                });
                let exact = pairs + p.wall_fit[a].viscous;
                let y = p.pos[a][1];
                let ratio = exact[0] / (-10.0 * nu);
                // exact on the square lattice; on shifted rows the corrected gradient's own error
                // for a quadratic field (second order in the offsets) is left
                let tolerance = if name == "square" { 1e-9 } else { 1e-5 };
                assert!((ratio - 1.0).abs() < tolerance && exact[1].abs() < 1e-9, "{name}, y {y}: {ratio}");
                corrected_error = corrected_error.max((ratio - 1.0).abs());
                pair_sum_error = pair_sum_error.max((pairs[0] / (-10.0 * nu) - 1.0).abs());
                if y < 0.1 {
                    let linear = morris[0] / (-10.0 * nu);
                    assert!((linear - 1.0).abs() > 0.2, "Morris at y {y}: {linear}");
                }
            }
            if name != "square" {
                assert!(pair_sum_error > 1e-4, "{name}: the pair sum alone is off by {pair_sum_error}");
                assert!(
                    corrected_error < 1e-3 * pair_sum_error,
                    "{name}: {corrected_error} against {pair_sum_error}"
                );
            }
        }
    }
}
