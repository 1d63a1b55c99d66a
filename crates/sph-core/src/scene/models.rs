//! Models brought into a scene: a `mesh` read from an STL or OBJ file (3D) or a `polygon` (2D,
//! its vertices or a CSV file of them), scaled, rotated and translated, checked, and placed
//! against the domain.
//!
//! A point x of the file becomes R (S x) + t: S = diag(scale), R = R_z R_y R_x with the angles
//! of `rotate` in degrees (x first), t = `translate`; in 2D R is the rotation about z.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::boundaries::{Boundary, Motion};
use super::mesh::Mesh;
use super::model_file::{read_model, read_outline};
use super::shapes::Shape;
use crate::config::{ShapeKeys, ShapeKind, show};
use crate::domain::Domain;
use crate::error::{Error, Result};
use crate::particles::Vector;

/// A model's size against the domain's (their bounding boxes' diagonals) beyond which it is
/// taken for a slip of units.
const SIZE_RATIO: f64 = 100.0;

/// Where a model must lie: wholly inside the domain (a block of fluid, a container) or
/// meeting it (an obstacle may reach out of it).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fit {
    Inside,
    Meets,
}

/// The models a scene has read, by their keys: a model that a block and a boundary both name
/// (fluid filling a container) is read and checked once.
#[derive(Default)]
pub struct Models<const D: usize> {
    read: std::collections::HashMap<String, Arc<Mesh<D>>>,
}

impl<const D: usize> Models<D> {
    /// The shape the keys of table `at` describe; a model read, placed and checked (or the one
    /// read before from the same keys), its warnings (degenerate faces dropped) added to
    /// `warnings`. `dir` is the case file's folder, which model files are relative to.
    pub fn load(
        &mut self,
        keys: &ShapeKeys,
        at: &str,
        dir: Option<&Path>,
        domain: &Domain<D>,
        fit: Fit,
        warnings: &mut Vec<String>,
    ) -> Result<Shape<D>> {
        if let Some(shape) = Shape::from_keys(keys) {
            return Ok(shape);
        }
        let name = format!("{keys:?}");
        let mesh = match self.read.get(&name) {
            Some(m) => m.clone(),
            None => {
                let m = Arc::new(read(keys, at, dir, warnings)?);
                self.read.insert(name, m.clone());
                m
            }
        };
        let (key, value) = file_key(keys, at);
        check_place(
            &mesh,
            &key,
            &value,
            keys.file.as_ref().map(|f| resolve(dir, f)).as_deref(),
            domain,
            fit,
        )?;
        Ok(Shape::Mesh(mesh))
    }
}

/// The key that names a model's source, and its value.
fn file_key(keys: &ShapeKeys, at: &str) -> (String, String) {
    match &keys.file {
        Some(f) => (format!("{at}.file"), format!("\"{f}\"")),
        None => (format!("{at}.vertices"), String::new()),
    }
}

/// The model the keys of table `at` describe, read, placed and checked.
fn read<const D: usize>(keys: &ShapeKeys, at: &str, dir: Option<&Path>, warnings: &mut Vec<String>) -> Result<Mesh<D>> {
    let file = keys.file.as_ref().map(|f| resolve(dir, f));
    let (key, value) = file_key(keys, at);
    let fail = |why: String| {
        let what = file.as_ref().map_or_else(String::new, |p| format!("{}: ", p.display()));
        Error::invalid(&key, &value, format!("{what}{why}"))
    };
    let (mesh, notes) = match (keys.shape, &file) {
        (ShapeKind::Mesh, Some(path)) => {
            let (v, f) = read_model(path).map_err(fail)?;
            let placed = v
                .iter()
                .map(|x| place(keys, &Vector::<D>::from_iterator(x.iter().copied())))
                .collect();
            Mesh::new(placed, f.iter().map(|f| std::array::from_fn(|k| f[k])).collect())
        }
        _ => {
            let outline: Vec<Vector<2>> = match &file {
                Some(path) => read_outline(path).map_err(fail)?,
                None => keys.vertices.iter().flatten().map(|p| Vector::<2>::new(p[0], p[1])).collect(),
            };
            let placed: Vec<Vector<2>> = outline
                .iter()
                .map(|p| {
                    let y = place(keys, &Vector::<D>::from_iterator(p.iter().copied()));
                    Vector::<2>::new(y[0], y[1])
                })
                .collect();
            Mesh::polygon(&placed)
        }
    }
    .map_err(fail)?;
    warnings.extend(notes.into_iter().map(|n| format!("{key}: {n}")));
    Ok(mesh)
}

/// `file` relative to the case's folder.
fn resolve(dir: Option<&Path>, file: &str) -> PathBuf {
    match dir {
        Some(d) if Path::new(file).is_relative() => d.join(file),
        _ => PathBuf::from(file),
    }
}

/// R (S x) + t.
fn place<const D: usize>(keys: &ShapeKeys, x: &Vector<D>) -> Vector<D> {
    let scale = keys.scale.as_ref().map_or_else(|| vec![1.0; D], |s| s.values(D));
    let mut y = Vector::<D>::from_fn(|k, _| x[k] * scale[k]);
    let angles = keys.rotate.as_ref().map_or_else(|| vec![0.0; 3], |r| r.values(1));
    // 2D: the one angle about z; 3D: about x, then y, then z
    let about: Vec<(usize, f64)> = if D == 2 {
        vec![(2, angles[0])]
    } else {
        (0..3).map(|k| (k, angles[k])).collect()
    };
    for (axis, degrees) in about.into_iter().filter(|(_, a)| *a != 0.0) {
        let (s, c) = degrees.to_radians().sin_cos();
        let (i, j) = ((axis + 1) % 3, (axis + 2) % 3);
        let (a, b) = (y[i], y[j]);
        y[i] = c * a - s * b;
        y[j] = s * a + c * b;
    }
    match &keys.translate {
        Some(t) => y + Vector::<D>::from_iterator(t.iter().copied()),
        None => y,
    }
}

/// Refuses a model 100 times the domain's size or more, or a hundredth of it or less (a slip
/// of units: a model in millimetres), or one outside the domain (along its non-periodic axes:
/// reaching out of it where it must fit inside, wholly outside where it must meet it).
fn check_place<const D: usize>(mesh: &Mesh<D>, key: &str, value: &str, file: Option<&Path>, domain: &Domain<D>, fit: Fit) -> Result<()> {
    let (lo, hi) = mesh.bounds();
    let size = (hi - lo).norm();
    let room = (domain.hi - domain.lo).norm();
    let what = file.map_or_else(String::new, |p| format!("{}: ", p.display()));
    let span = |a: &Vector<D>, b: &Vector<D>| {
        format!(
            "{:?} to {:?}",
            a.iter().map(|x| show(*x)).collect::<Vec<_>>(),
            b.iter().map(|x| show(*x)).collect::<Vec<_>>()
        )
    };
    if size >= SIZE_RATIO * room || size <= room / SIZE_RATIO {
        let ratio = size / room;
        let hint = if ratio >= SIZE_RATIO {
            format!(
                "a model in millimetres is 1000 times too large in metres: set scale = 0.001 (or {:.3e} to fit the domain)",
                1.0 / ratio
            )
        } else {
            format!(
                "a model in metres for a domain in millimetres? scale it up (scale = 1000), or by {:.3e} to fit the domain",
                1.0 / ratio
            )
        };
        return Err(Error::invalid(
            key,
            value,
            format!(
                "{what}the model spans {} ({} m across), {ratio:.3e} times the domain's size ({} m across): {hint}",
                span(&lo, &hi),
                show(size),
                show(room)
            ),
        ));
    }
    let tol = 1e-9 * room;
    let out = |k: usize| match fit {
        Fit::Inside => lo[k] < domain.lo[k] - tol || hi[k] > domain.hi[k] + tol,
        Fit::Meets => hi[k] <= domain.lo[k] || lo[k] >= domain.hi[k],
    };
    if let Some(k) = (0..D).find(|&k| !domain.periodic[k] && out(k)) {
        let (how, fix) = match fit {
            Fit::Inside => ("reaches outside", "a block or a container must lie inside it"),
            Fit::Meets => ("lies wholly outside", "an obstacle must meet it"),
        };
        return Err(Error::invalid(
            key,
            value,
            format!(
                "{what}the model spans {} and {how} the domain {} along {} ({fix}): move it with translate or widen the domain",
                span(&lo, &hi),
                span(&domain.lo, &domain.hi),
                ["x", "y", "z"][k]
            ),
        ));
    }
    Ok(())
}

/// A model boundary's surface as the outputs draw it: its vertices at t = 0 (three coordinates,
/// z = 0 in 2D), its cells of `nodes` vertex indices each (3: triangles, 2: segments) and the
/// motion that moves it.
#[derive(Clone, Debug)]
pub struct Surface {
    pub name: String,
    pub vertices: Vec<[f64; 3]>,
    pub cells: Vec<u32>,
    pub nodes: usize,
    pub motion: Option<Motion<3>>,
}

impl Surface {
    /// The surface of boundary `b`, if it is a model.
    pub fn of<const D: usize>(b: &Boundary<D>) -> Option<Self> {
        let Shape::Mesh(m) = &b.shape else { return None };
        let pad = |v: &Vector<D>| -> [f64; 3] { std::array::from_fn(|k| if k < D { v[k] } else { 0.0 }) };
        let padded = |v: Vector<D>| Vector::<3>::from(pad(&v));
        let motion = b.motion.map(|m| match m {
            Motion::Oscillate { amplitude, omega } => Motion::Oscillate {
                amplitude: padded(amplitude),
                omega,
            },
            Motion::Translate { velocity } => Motion::Translate {
                velocity: padded(velocity),
            },
        });
        Some(Self {
            name: b.name.clone(),
            vertices: m.vertices().iter().map(pad).collect(),
            cells: m.faces().iter().flatten().copied().collect(),
            nodes: D,
            motion,
        })
    }

    /// The vertices' coordinates at time `t`, vertex after vertex.
    pub fn coordinates_at(&self, t: f64) -> impl Iterator<Item = f64> + '_ {
        let s = self.motion.map_or_else(Vector::<3>::zeros, |m| m.displacement(t));
        self.vertices.iter().flat_map(move |v| (0..3).map(move |k| v[k] + s[k]))
    }
}
