//! Closed surfaces — triangles in 3D, segments in 2D — with a bounding-volume hierarchy for signed-distance,
//! nearest-point and box-overlap queries.
//!
//! Signed distance: the nearest face is found in a median-split tree of axis-aligned boxes; the closest point
//! on a triangle follows Ericson, *Real-Time Collision Detection* (2005) §5.1.5; the sign is that of
//! (x − p)·n with n the angle-weighted pseudonormal of the nearest feature (Bærentzen & Aanæs, "Signed
//! distance computation using the angle weighted pseudonormal", IEEE TVCG 11(3), 2005).

use crate::particles::Vector;

/// Vertices merge when every coordinate agrees within this × the bounding-box diagonal.
const MERGE_TOL: f64 = 1e-9;
/// A face is degenerate when |normal vector| (twice the area in 3D, the length in 2D) ≤ this × diagonal^(D−1);
/// a part encloses no volume when |signed volume| ≤ this × diagonal^D.
const SIZE_TOL: f64 = 1e-12;
/// Merge grid cells are this many merge tolerances wide, so that neighbouring cells are rarely looked up.
const MERGE_CELL: f64 = 1024.0;
/// Leaves of the hierarchy hold at most this many faces.
const LEAF_SIZE: usize = 4;
/// Traversal stacks: a median split of fewer than 2³² faces is at most 32 levels deep.
const STACK: usize = 64;

/// The part of a face nearest a point: its interior, edge k (3D: corner k → corner k+1) or corner k.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Feature {
    Interior,
    Edge(usize),
    Vertex(usize),
}

/// A node of the hierarchy: the box around its faces; a leaf (count > 0) holds `order[start..start + count]`,
/// an inner node (count = 0) has its left child right after it and its right child at `start`.
struct Node<const D: usize> {
    lo: Vector<D>,
    hi: Vector<D>,
    start: u32,
    count: u32,
}

impl<const D: usize> Node<D> {
    /// Squared distance from x to the box: Σ max(lo − x, 0, x − hi)².
    fn distance2(&self, x: &Vector<D>) -> f64 {
        (0..D).map(|k| (self.lo[k] - x[k]).max(x[k] - self.hi[k]).max(0.0).powi(2)).sum()
    }
}

/// A closed, consistently oriented surface in D dimensions: triangles (D = 3) or segments (D = 2), each face's
/// vertices ordered so that its normal points out of the enclosed region (D = 3: counter-clockwise seen from
/// outside, n = (b−a)×(c−a); D = 2: the outward normal of segment a→b is (dy, −dx)/len, a counter-clockwise outline).
pub struct Mesh<const D: usize> {
    /// Merged vertices, each used by some face, in order of first occurrence.
    vertices: Vec<Vector<D>>,
    faces: Vec<[u32; D]>,
    /// Outward unit normal of each face.
    normals: Vec<Vector<D>>,
    /// The face across each ridge: 3D edge k (corner k → corner k+1); 2D corner k (0 the start, 1 the end).
    neighbours: Vec<[u32; D]>,
    /// Pseudonormal of each vertex: 3D Σ αᵢnᵢ over its faces (αᵢ the face's angle there); 2D n₁ + n₂.
    vertex_normals: Vec<Vector<D>>,
    /// The hierarchy, root first.
    nodes: Vec<Node<D>>,
    /// Face indices in leaf order.
    order: Vec<u32>,
    volume: f64,
    lo: Vector<D>,
    hi: Vector<D>,
    /// 1e-12 × the bounding-box diagonal: nearer than this, `nearest` gives the pseudonormal.
    tiny: f64,
}

impl<const D: usize> std::fmt::Debug for Mesh<D> {
    /// Its size and place, not its faces.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (lo, hi) = self.bounds();
        f.debug_struct("Mesh")
            .field("vertices", &self.vertices().len())
            .field("faces", &self.faces().len())
            .field("lo", &lo.as_slice())
            .field("hi", &hi.as_slice())
            .finish()
    }
}

impl<const D: usize> Mesh<D> {
    /// Builds and checks. `faces` index `vertices` (D indices per face).
    /// Returns the mesh and warnings (degenerate faces dropped).
    ///
    /// Vertices whose coordinates agree within 1e-9 × the bounding-box diagonal merge into the first of them;
    /// unused vertices are dropped, and face indices in errors are those of the input. Faces with a repeated
    /// vertex or zero size are dropped with one warning. Errors: an open surface (an edge, in 2D a vertex, used
    /// by one face), a non-manifold one (used by three or more), inconsistent orientation (two faces traversing
    /// their shared edge the same way), for D = 2 an outline that folds back or crosses itself, and inverted
    /// normals, checked per connected part: a part of negative signed volume is accepted only inside another
    /// part (a cavity, by its winding number with respect to the other parts), and the total must be positive.
    pub fn new(vertices: Vec<Vector<D>>, faces: Vec<[usize; D]>) -> Result<(Self, Vec<String>), String> {
        if D != 2 && D != 3 {
            return Err(format!("a mesh is 2D (segments) or 3D (triangles), not {D}D"));
        }
        let word = face_word::<D>();
        if faces.is_empty() {
            return Err(format!("the model has no {word}s"));
        }
        if vertices.len() >= u32::MAX as usize || faces.len() >= u32::MAX as usize {
            return Err(format!(
                "too large: {} vertices and {} {word}s, at most {} of each",
                vertices.len(),
                faces.len(),
                u32::MAX - 1
            ));
        }
        let mut used = vec![false; vertices.len()];
        for (f, face) in faces.iter().enumerate() {
            for &v in face {
                if v >= vertices.len() {
                    return Err(format!(
                        "{word} {f} refers to vertex {v}, but there are {} vertices",
                        vertices.len()
                    ));
                }
                used[v] = true;
            }
        }
        let mut lo = Vector::<D>::repeat(f64::INFINITY);
        let mut hi = Vector::<D>::repeat(f64::NEG_INFINITY);
        for (v, x) in vertices.iter().enumerate().filter(|&(v, _)| used[v]) {
            if !x.iter().all(|c| c.is_finite()) {
                return Err(format!("vertex {v} is not finite: {}", point(x)));
            }
            lo = lo.inf(x);
            hi = hi.sup(x);
        }
        let diag = (hi - lo).norm();
        if diag == 0.0 {
            return Err(format!("all vertices coincide at {}: the model has no extent", point(&lo)));
        }
        let rep = merge_vertices(&vertices, &used, &lo, MERGE_TOL * diag);

        let mut warnings = Vec::new();
        let mut kept = Vec::with_capacity(faces.len());
        let mut source = Vec::with_capacity(faces.len());
        let mut dropped = (0usize, None);
        for (f, face) in faces.iter().enumerate() {
            let r = face.map(|v| rep[v]);
            let repeated = (1..D).any(|i| r[..i].contains(&r[i]));
            if repeated || face_normal(&r.map(|v| vertices[v])).norm() <= SIZE_TOL * diag.powi(D as i32 - 1) {
                dropped.0 += 1;
                dropped.1.get_or_insert(f);
            } else {
                kept.push(r);
                source.push(f as u32);
            }
        }
        if let (n, Some(f)) = dropped {
            let size = if D == 3 { "area" } else { "length" };
            let corners: Vec<String> = faces[f].iter().map(|&v| point(&vertices[v])).collect();
            warnings.push(format!(
                "dropped {}: a vertex repeated once coincident vertices are merged, or zero {size}; the first is {word} {f}: {}",
                plural(n, &format!("degenerate {word}")),
                corners.join(", ")
            ));
            if kept.is_empty() {
                return Err(format!("all {} {word}s are degenerate", faces.len()));
            }
        }

        used.fill(false);
        kept.iter().flatten().for_each(|&v| used[v] = true);
        let mut index = vec![u32::MAX; vertices.len()];
        let mut merged = Vec::new();
        for (v, x) in vertices.iter().enumerate().filter(|&(v, _)| used[v]) {
            index[v] = merged.len() as u32;
            merged.push(*x);
        }
        let faces: Vec<[u32; D]> = kept.iter().map(|face| face.map(|v| index[v])).collect();
        let vertices = merged;
        let (lo, hi) = vertices
            .iter()
            .fold((vertices[0], vertices[0]), |(lo, hi), x| (lo.inf(x), hi.sup(x)));

        let neighbours = link(&vertices, &faces, &source)?;
        let (component, parts) = orient(&vertices, &faces, &neighbours, &source)?;
        let normals: Vec<Vector<D>> = faces
            .iter()
            .map(|face| face_normal(&face.map(|v| vertices[v as usize])).normalize())
            .collect();
        let mut vertex_normals = vec![Vector::<D>::zeros(); vertices.len()];
        for (face, n) in faces.iter().zip(&normals) {
            for k in 0..D {
                let weight = if D == 3 {
                    let o = vertices[face[k] as usize];
                    let (u, w) = (vertices[face[(k + 1) % 3] as usize] - o, vertices[face[(k + 2) % 3] as usize] - o);
                    cross(&u, &w).norm().atan2(u.dot(&w))
                } else {
                    1.0
                };
                vertex_normals[face[k] as usize] += n * weight;
            }
        }
        let (nodes, order) = hierarchy(&vertices, &faces);
        let mut mesh = Mesh {
            vertices,
            faces,
            normals,
            neighbours,
            vertex_normals,
            nodes,
            order,
            volume: 0.0,
            lo,
            hi,
            tiny: SIZE_TOL * diag,
        };
        if D == 2 {
            mesh.check_outline(&source)?;
        }
        mesh.volume = mesh.check_volumes(&component, parts, &source)?;
        Ok((mesh, warnings))
    }

    /// The corners of face f.
    fn corners(&self, f: usize) -> [Vector<D>; D] {
        self.faces[f].map(|v| self.vertices[v as usize])
    }

    /// Outlines only: no segment folds back onto the next (collinear, pointing the same way from the shared
    /// vertex) and no two non-adjacent segments meet.
    fn check_outline(&self, source: &[u32]) -> Result<(), String> {
        for (f, face) in self.faces.iter().enumerate() {
            let g = self.neighbours[f][1] as usize;
            let v = self.vertices[face[1] as usize];
            let (p, q) = (self.vertices[face[0] as usize] - v, self.vertices[self.faces[g][1] as usize] - v);
            if perp_dot(&p, &q) == 0.0 && p.dot(&q) > 0.0 {
                return Err(format!(
                    "the outline folds back on itself at {}: segments {} and {} overlap",
                    point(&v),
                    source[f],
                    source[g]
                ));
            }
        }
        for i in 0..self.faces.len() {
            let [a, b] = [self.corners(i)[0], self.corners(i)[1]];
            let mut first: Option<(usize, Vector<D>)> = None;
            self.visit(&a.inf(&b), &a.sup(&b), |j| {
                let shares = self.faces[j].iter().any(|v| self.faces[i].contains(v));
                if j > i && !shares && first.is_none_or(|(k, _)| j < k) {
                    let [c, d] = [self.corners(j)[0], self.corners(j)[1]];
                    if let Some(x) = segments_meet(&a, &b, &c, &d) {
                        first = Some((j, x));
                    }
                }
                false
            });
            if let Some((j, x)) = first {
                let [c, d] = [self.corners(j)[0], self.corners(j)[1]];
                return Err(format!(
                    "the outline crosses itself: segment {} {}–{} crosses segment {} {}–{} at {}",
                    source[i],
                    point(&a),
                    point(&b),
                    source[j],
                    point(&c),
                    point(&d),
                    point(&x)
                ));
            }
        }
        Ok(())
    }

    /// Signed volume V = Σ a·(b×c)/6 (3D), area A = Σ (a×b)/2 (2D), corners taken about the box centre
    /// (divergence theorem), per part; returns the total, which must be positive. Each part must enclose some
    /// volume, and the winding number w of the other parts at a vertex of it must be 1 if its volume is
    /// negative (a cavity inside a solid), 0 if positive (a solid outside all others, or in a cavity), so that
    /// the winding number of the whole is 0 or 1 everywhere. The point tested is the centroid of the part's
    /// first face.
    fn check_volumes(&self, component: &[u32], parts: usize, source: &[u32]) -> Result<f64, String> {
        let centre = (self.lo + self.hi) / 2.0;
        let mut volumes = vec![0.0; parts];
        let mut sizes = vec![0usize; parts];
        let mut first = vec![usize::MAX; parts];
        for (f, &c) in component.iter().enumerate() {
            let p = self.corners(f).map(|x| x - centre);
            volumes[c as usize] += if D == 3 {
                p[0].dot(&cross(&p[1], &p[2])) / 6.0
            } else {
                perp_dot(&p[0], &p[1]) / 2.0
            };
            sizes[c as usize] += 1;
            first[c as usize] = first[c as usize].min(f);
        }
        let total: f64 = volumes.iter().sum();
        let (word, measure) = (face_word::<D>(), if D == 3 { "volume" } else { "area" });
        if total < 0.0 {
            return Err(format!(
                "inverted normals: the {word}s point into the model (signed {measure} {total}): reverse the winding (or the normals) in the export"
            ));
        }
        let diag = (self.hi - self.lo).norm();
        for c in 0..parts {
            let (v, n, f) = (volumes[c], plural(sizes[c], word), source[first[c]]);
            if v.abs() <= SIZE_TOL * diag.powi(D as i32) {
                return Err(format!(
                    "the part of {n} that contains {word} {f} encloses no {measure} (signed {measure} {v})"
                ));
            }
            let x = self.corners(first[c]).iter().sum::<Vector<D>>() / D as f64;
            let w = self.winding(&x, |g| component[g] as usize != c);
            if v < 0.0 && w != 1 {
                return Err(format!(
                    "inverted normals: the part of {n} that contains {word} {f} points into itself (signed {measure} {v}) and lies inside no \
                     other part: reverse its winding (or normals) in the export"
                ));
            }
            if v > 0.0 && w != 0 {
                return Err(format!(
                    "the part of {n} that contains {word} {f} lies inside another part: overlapping solids, or the wall of a cavity facing \
                     out of the cavity (then reverse its winding)"
                ));
            }
        }
        Ok(total)
    }

    /// The bounding box of the vertices, (min, max).
    pub fn bounds(&self) -> (Vector<D>, Vector<D>) {
        (self.lo, self.hi)
    }

    /// Signed Euclidean distance to the surface, negative inside, exactly 0 where the nearest squared distance
    /// evaluates to 0 (points on axis-aligned faces, edges and corners). NaN for a non-finite x.
    pub fn distance(&self, x: &Vector<D>) -> f64 {
        let Some(nearest) = self.nearest_face(x, f64::INFINITY) else {
            return f64::NAN;
        };
        self.signed(x, nearest)
    }

    /// The signed distance where it is less than `r` in magnitude, else ±r with its sign: the
    /// nearest-face search looks no further than r (a point deep inside a large model is near no
    /// face, and a search for its nearest would visit most of them), and the winding number of
    /// the surface about x tells inside from outside beyond it.
    pub fn distance_within(&self, x: &Vector<D>, r: f64) -> f64 {
        match self.distance_near(x, r) {
            Some(d) => d,
            _ if !x.iter().all(|c| c.is_finite()) => f64::NAN,
            _ if self.winding(x, |_| true) != 0 => -r,
            _ => r,
        }
    }

    /// The signed distance where it is less than `r` in magnitude.
    pub fn distance_near(&self, x: &Vector<D>, r: f64) -> Option<f64> {
        self.nearest_face(x, r * r).filter(|n| n.0 < r * r).map(|n| self.signed(x, n))
    }

    /// The signed distance from the nearest face (squared distance, face, feature).
    fn signed(&self, x: &Vector<D>, (d2, f, feature): (f64, usize, Feature)) -> f64 {
        let (o, n) = self.pseudonormal(f, feature);
        if d2 == 0.0 {
            0.0
        } else if (x - o).dot(&n) < 0.0 {
            -d2.sqrt()
        } else {
            d2.sqrt()
        }
    }

    /// The outward unit normal at the surface point p nearest x, and p: (x−p)/|x−p| × sign for |x−p| > 1e-12 ×
    /// the bounding-box diagonal (the face normal on a face's interior), else the normalized pseudonormal.
    /// NaN vectors for a non-finite x.
    pub fn nearest(&self, x: &Vector<D>) -> (Vector<D>, Vector<D>) {
        match self.nearest_face(x, f64::INFINITY) {
            Some(nearest) => self.normal_and_point(x, nearest),
            None => (Vector::repeat(f64::NAN), Vector::repeat(f64::NAN)),
        }
    }

    /// Where the surface lies nearer x than `r`: the signed distance, and the normal and point
    /// of [`Self::nearest`], from one bounded search.
    pub fn nearest_near(&self, x: &Vector<D>, r: f64) -> Option<(f64, Vector<D>, Vector<D>)> {
        let nearest = self.nearest_face(x, r * r).filter(|n| n.0 < r * r)?;
        let (normal, point) = self.normal_and_point(x, nearest);
        Some((self.signed(x, nearest), normal, point))
    }

    /// The normal and point of [`Self::nearest`] from the nearest face.
    fn normal_and_point(&self, x: &Vector<D>, (d2, f, feature): (f64, usize, Feature)) -> (Vector<D>, Vector<D>) {
        let (o, n) = self.pseudonormal(f, feature);
        let p = match feature {
            Feature::Interior => return (n, x - n * (x - o).dot(&n)),
            Feature::Edge(k) => {
                let e = self.corners(f)[(k + 1) % 3] - o;
                o + e * ((x - o).dot(&e) / e.norm_squared())
            }
            Feature::Vertex(_) => o,
        };
        if d2.sqrt() > self.tiny {
            let sign = if (x - o).dot(&n) < 0.0 { -1.0 } else { 1.0 };
            ((x - p).normalize() * sign, p)
        } else {
            (n.normalize(), p)
        }
    }

    /// Whether x is strictly inside (on the surface counts as outside): distance < 0.
    pub fn contains(&self, x: &Vector<D>) -> bool {
        // the pseudonormal decides within a millionth of the model's size, the winding number beyond
        self.distance_within(x, 1e6 * self.tiny) < 0.0
    }

    /// Whether the axis-aligned cube (square in 2D) of half-width r centred at x meets a face, touching
    /// included: no separating axis among the box axes, the face normal and (3D) the nine products of box
    /// axes with face edges (Akenine-Möller, "Fast 3D triangle-box overlap testing", JGT 6(1), 2001).
    pub fn cube_meets_surface(&self, x: &Vector<D>, r: f64) -> bool {
        let (lo, hi) = (x.add_scalar(-r), x.add_scalar(r));
        self.visit(&lo, &hi, |f| {
            let c = self.corners(f);
            if (0..D).any(|k| c.iter().all(|v| v[k] > hi[k]) || c.iter().all(|v| v[k] < lo[k])) {
                return false;
            }
            let p = c.map(|v| v - x);
            let separated = |axis: &Vector<D>| {
                let reach = r * axis.abs().sum();
                let (low, high) = p
                    .iter()
                    .map(|v| v.dot(axis))
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), d| (a.min(d), b.max(d)));
                low > reach || high < -reach
            };
            if separated(&self.normals[f]) {
                return false;
            }
            D == 2
                || !(0..3).any(|j| {
                    (0..3).any(|i| {
                        separated(&cross(
                            &Vector::from_fn(|k, _| if k == i { 1.0 } else { 0.0 }),
                            &(p[(j + 1) % 3] - p[j]),
                        ))
                    })
                })
        })
    }

    /// Points spread over the surface about `step` apart: every vertex; each edge (segment) divided into
    /// ⌈len/step⌉ equal parts; each triangle's interior at a + (i/m)(b−a) + (j/n)(c−a), i, j ≥ 1, with a the
    /// corner opposite the longest edge, m = ⌈|b−a|/step⌉, n = ⌈|c−a|/step⌉, keeping the points at least step/2
    /// from the edge bc. No point is repeated, every point lies on its face up to rounding (exactly on
    /// axis-aligned faces), and no point of the surface is much farther than step from one. `step` must be positive.
    pub fn surface_points(&self, step: f64) -> Vec<Vector<D>> {
        assert!(step > 0.0, "surface_points: the step must be positive, not {step}");
        let parts = |len: f64| (len / step).ceil().max(1.0) as usize;
        let mut points = self.vertices.clone();
        let mut divide = |a: Vector<D>, b: Vector<D>| {
            let m = parts((b - a).norm());
            points.extend((1..m).map(|i| a + (b - a) * (i as f64 / m as f64)));
        };
        for (f, c) in (0..self.faces.len()).map(|f| (f, self.corners(f))) {
            if D == 2 {
                divide(c[0], c[1]);
                continue;
            }
            for k in 0..3 {
                if f < self.neighbours[f][k] as usize {
                    divide(c[k], c[(k + 1) % 3]);
                }
            }
        }
        if D == 3 {
            for c in (0..self.faces.len()).map(|f| self.corners(f)) {
                let long = (0..3)
                    .max_by(|&i, &j| {
                        (c[(i + 1) % 3] - c[i])
                            .norm_squared()
                            .total_cmp(&(c[(j + 1) % 3] - c[j]).norm_squared())
                    })
                    .unwrap_or(0);
                let (a, b, e) = (c[(long + 2) % 3], c[long], c[(long + 1) % 3]);
                let (u, w) = (b - a, e - a);
                let (nu, nw) = (parts(u.norm()), parts(w.norm()));
                let height = cross(&u, &w).norm() / (e - b).norm();
                for i in 1..nu {
                    let s = i as f64 / nu as f64;
                    points.extend(
                        (1..nw)
                            .map(|j| j as f64 / nw as f64)
                            .take_while(|t| (1.0 - s - t) * height >= step / 2.0)
                            .map(|t| a + u * s + w * t),
                    );
                }
            }
        }
        points
    }

    /// The enclosed volume (area in 2D), by the divergence theorem: Σ a·(b×c)/6 (3D), Σ (a×b)/2 (2D).
    pub fn volume(&self) -> f64 {
        self.volume
    }

    /// The merged vertices, in order of first occurrence in the input.
    pub fn vertices(&self) -> &[Vector<D>] {
        &self.vertices
    }

    /// The faces as indices into `vertices()`, in input order less the degenerate ones dropped.
    pub fn faces(&self) -> &[[u32; D]] {
        &self.faces
    }

    /// Whether some face lies in the plane x[axis] = at (all its vertices within tol) with its outward normal
    /// along +axis (`outward_positive`) or −axis: does the mesh have a flat wall there facing that way.
    pub fn has_flat_face(&self, axis: usize, at: f64, outward_positive: bool, tol: f64) -> bool {
        self.faces.iter().zip(&self.normals).any(|(face, n)| {
            (if outward_positive { n[axis] > 0.0 } else { n[axis] < 0.0 })
                && face.iter().all(|&v| (self.vertices[v as usize][axis] - at).abs() <= tol)
        })
    }

    /// The nearest face to x within squared distance `reach2` by depth-first traversal, nearer child first,
    /// pruned where the box is farther than the best so far: (squared distance, face, feature); among equally
    /// near faces the lowest index.
    fn nearest_face(&self, x: &Vector<D>, reach2: f64) -> Option<(f64, usize, Feature)> {
        let mut best = (reach2, usize::MAX, Feature::Interior);
        let mut stack = [(0usize, 0.0); STACK];
        stack[0] = (0, self.nodes[0].distance2(x));
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let (i, d2) = stack[top];
            let node = &self.nodes[i];
            if d2 > best.0 {
                continue;
            }
            if node.count > 0 {
                for at in node.start as usize..(node.start + node.count) as usize {
                    let f = self.order[at] as usize;
                    let (d2, feature) = closest(&self.corners(f), &self.normals[f], x);
                    if d2 < best.0 || (d2 == best.0 && f < best.1) {
                        best = (d2, f, feature);
                    }
                }
            } else {
                let (a, b) = (i + 1, node.start as usize);
                let (da, db) = (self.nodes[a].distance2(x), self.nodes[b].distance2(x));
                let (near, far) = if da <= db { ((a, da), (b, db)) } else { ((b, db), (a, da)) };
                for entry in [far, near] {
                    if entry.1 <= best.0 {
                        stack[top] = entry;
                        top += 1;
                    }
                }
            }
        }
        (best.1 != usize::MAX).then_some(best)
    }

    /// A point of the feature and its pseudonormal: the face normal (interior), n₁ + n₂ of the edge's two
    /// faces, or the vertex's angle-weighted normal sum.
    fn pseudonormal(&self, f: usize, feature: Feature) -> (Vector<D>, Vector<D>) {
        let c = self.corners(f);
        match feature {
            Feature::Interior => (c[0], self.normals[f]),
            Feature::Edge(k) => (c[k], self.normals[f] + self.normals[self.neighbours[f][k] as usize]),
            Feature::Vertex(k) => (c[k], self.vertex_normals[self.faces[f][k] as usize]),
        }
    }

    /// Calls `test` on the faces in leaves whose boxes meet the closed box [lo, hi], until it returns true.
    fn visit(&self, lo: &Vector<D>, hi: &Vector<D>, mut test: impl FnMut(usize) -> bool) -> bool {
        let mut stack = [0usize; STACK];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let i = stack[top];
            let node = &self.nodes[i];
            if (0..D).any(|k| node.lo[k] > hi[k] || node.hi[k] < lo[k]) {
                continue;
            }
            if node.count > 0 {
                if self.order[node.start as usize..(node.start + node.count) as usize]
                    .iter()
                    .any(|&f| test(f as usize))
                {
                    return true;
                }
            } else {
                stack[top] = i + 1;
                stack[top + 1] = node.start as usize;
                top += 2;
            }
        }
        false
    }

    /// Winding number about x of the faces `keep` accepts (closed parts): Σ sign(n·d) over the faces the ray
    /// x + t·d, t > 0, crosses. The ray is cast again in another of 16 fixed directions while it passes within
    /// 1e-9 (in barycentric coordinates) of an edge or vertex, or nearly parallel to a face.
    fn winding(&self, x: &Vector<D>, keep: impl Fn(usize) -> bool) -> i64 {
        let mut count = 0;
        for k in 0..16 {
            // additive recurrence with the plastic-number constants (Roberts' R_d sequence), centred
            let d = Vector::<D>::from_fn(|i, _| ((k * D + i + 1) as f64 * 0.754_877_666_246_692_7 + 0.5).fract() - 0.5).normalize();
            let clear;
            (count, clear) = self.ray_crossings(x, &d, &keep);
            if clear {
                break;
            }
        }
        count
    }

    /// Σ sign(n·d) over the faces the ray x + t·d (t > 0) crosses (Möller & Trumbore, JGT 2(1), 1997, for
    /// triangles), and whether every crossing was clear of edges and vertices.
    fn ray_crossings(&self, x: &Vector<D>, d: &Vector<D>, keep: &impl Fn(usize) -> bool) -> (i64, bool) {
        const EDGE: f64 = 1e-9;
        let (mut count, mut clear) = (0, true);
        let mut stack = [0usize; STACK];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let i = stack[top];
            let node = &self.nodes[i];
            let (mut near, mut far) = (0.0f64, f64::INFINITY);
            for k in 0..D {
                let (a, b) = ((node.lo[k] - x[k]) / d[k], (node.hi[k] - x[k]) / d[k]);
                (near, far) = (near.max(a.min(b)), far.min(a.max(b)));
            }
            if near > far {
                continue;
            }
            if node.count == 0 {
                stack[top] = i + 1;
                stack[top + 1] = node.start as usize;
                top += 2;
                continue;
            }
            for f in self.order[node.start as usize..(node.start + node.count) as usize]
                .iter()
                .map(|&f| f as usize)
                .filter(|&f| keep(f))
            {
                let c = self.corners(f);
                let (e1, w) = (c[1] - c[0], x - c[0]);
                // barycentric coordinates of the crossing point (2D: s, 1 − s and a filler), the ray parameter t, n·d
                let (bary, t, facing) = if D == 3 {
                    let e2 = c[2] - c[0];
                    let (p, q) = (cross(d, &e2), cross(&w, &e1));
                    let det = e1.dot(&p);
                    if det.abs() <= EDGE * e1.norm() * e2.norm() {
                        clear = false;
                        continue;
                    }
                    let (u, v) = (w.dot(&p) / det, d.dot(&q) / det);
                    ([u, v, 1.0 - u - v], e2.dot(&q) / det, -det)
                } else {
                    let facing = perp_dot(d, &e1);
                    if facing.abs() <= EDGE * e1.norm() {
                        clear = false;
                        continue;
                    }
                    let s = perp_dot(d, &w) / facing;
                    ([s, 1.0 - s, 0.5], perp_dot(&e1, &w) / facing, facing)
                };
                if bary.iter().any(|&b| b < -EDGE) || t < -EDGE * (self.hi - self.lo).norm() {
                    continue;
                }
                if bary.iter().any(|&b| b <= EDGE) || t <= EDGE * (self.hi - self.lo).norm() {
                    clear = false;
                }
                count += facing.signum() as i64;
            }
        }
        (count, clear)
    }
}

impl<const D: usize> Mesh<D> {
    /// A closed outline (D = 2) from its vertices in order, either orientation: segment i joins point i to
    /// point i+1 (the last to the first), reversed if the shoelace area Σ (pᵢ×pᵢ₊₁)/2 is negative. A last point
    /// equal to the first is dropped.
    pub fn polygon(points: &[Vector<2>]) -> Result<(Self, Vec<String>), String> {
        if D != 2 {
            return Err(format!("an outline is 2D, not {D}D"));
        }
        let n = if points.len() > 1 && points.first() == points.last() {
            points.len() - 1
        } else {
            points.len()
        };
        if n < 3 {
            return Err(format!("an outline needs at least 3 points, not {n}"));
        }
        let area: f64 = (0..n).map(|i| perp_dot(&points[i], &points[(i + 1) % n])).sum();
        let faces = (0..n)
            .map(|i| {
                let segment = if area < 0.0 { [(i + 1) % n, i] } else { [i, (i + 1) % n] };
                std::array::from_fn(|k| segment[k])
            })
            .collect();
        Self::new(
            points[..n].iter().map(|p| Vector::<D>::from_iterator(p.iter().copied())).collect(),
            faces,
        )
    }
}

/// "triangle" or "segment".
fn face_word<const D: usize>() -> &'static str {
    if D == 3 { "triangle" } else { "segment" }
}

/// "1 thing", "2 things".
fn plural(n: usize, word: &str) -> String {
    if n == 1 { format!("1 {word}") } else { format!("{n} {word}s") }
}

/// "(x, y, z)".
fn point<const D: usize>(x: &Vector<D>) -> String {
    format!("({})", x.iter().map(|c| c.to_string()).collect::<Vec<_>>().join(", "))
}

/// a × b of 3-vectors.
fn cross<const D: usize>(a: &Vector<D>, b: &Vector<D>) -> Vector<D> {
    Vector::from_fn(|i, _| a[(i + 1) % 3] * b[(i + 2) % 3] - a[(i + 2) % 3] * b[(i + 1) % 3])
}

/// a × b = a₀b₁ − a₁b₀ of 2-vectors (the first two components).
fn perp_dot<const D: usize>(a: &Vector<D>, b: &Vector<D>) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

/// The outward normal vector of a face: (b−a)×(c−a) (twice the area) for a triangle, (dy, −dx) for a segment.
fn face_normal<const D: usize>(c: &[Vector<D>; D]) -> Vector<D> {
    if D == 3 {
        cross(&(c[1] - c[0]), &(c[2] - c[0]))
    } else {
        let e = c[1] - c[0];
        Vector::from_fn(|i, _| if i == 0 { e[1] } else { -e[0] })
    }
}

/// Ericson's ClosestPtPointTriangle (§5.1.5) reduced to the region of x: with d1..d6 the dot products of the
/// edges ab, ac with x−a, x−b, x−c, the vertex, edge and interior regions by the signs of those and of the
/// barycentric numerators va, vb, vc.
fn triangle_feature<const D: usize>(a: &Vector<D>, b: &Vector<D>, c: &Vector<D>, x: &Vector<D>) -> Feature {
    let (ab, ac) = (b - a, c - a);
    let ap = x - a;
    let (d1, d2) = (ab.dot(&ap), ac.dot(&ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return Feature::Vertex(0);
    }
    let bp = x - b;
    let (d3, d4) = (ab.dot(&bp), ac.dot(&bp));
    if d3 >= 0.0 && d4 <= d3 {
        return Feature::Vertex(1);
    }
    if d1 * d4 - d3 * d2 <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return Feature::Edge(0);
    }
    let cp = x - c;
    let (d5, d6) = (ab.dot(&cp), ac.dot(&cp));
    if d6 >= 0.0 && d5 <= d6 {
        return Feature::Vertex(2);
    }
    if d5 * d2 - d1 * d6 <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return Feature::Edge(2);
    }
    if d3 * d6 - d5 * d4 <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0 {
        return Feature::Edge(1);
    }
    Feature::Interior
}

/// Where the closed segments ab and cd meet, if they do: by the signs of the orientations (b−a)×(c−a) etc.;
/// a proper crossing at a + t(b−a), t = o_a/(o_a − o_b); collinear overlaps at the first shared point.
fn segments_meet<const D: usize>(a: &Vector<D>, b: &Vector<D>, c: &Vector<D>, d: &Vector<D>) -> Option<Vector<D>> {
    let (oc, od) = (perp_dot(&(b - a), &(c - a)), perp_dot(&(b - a), &(d - a)));
    let (oa, ob) = (perp_dot(&(d - c), &(a - c)), perp_dot(&(d - c), &(b - c)));
    if oc * od > 0.0 || oa * ob > 0.0 {
        return None;
    }
    if oa == ob {
        let e = b - a;
        let (tc, td) = ((c - a).dot(&e) / e.norm_squared(), (d - a).dot(&e) / e.norm_squared());
        let (start, end) = (tc.min(td).max(0.0), tc.max(td).min(1.0));
        return (start <= end).then(|| a + e * start);
    }
    Some(a + (b - a) * (oa / (oa - ob)))
}

/// Ridge k of a face as (sorted vertex pair, forward): 3D the edge corner k → corner k+1, forward when the
/// first index is the smaller; 2D corner k, forward at the start (k = 0).
fn ridge<const D: usize>(face: &[u32; D], k: usize) -> ([u32; 2], bool) {
    if D == 3 {
        let (u, w) = (face[k], face[(k + 1) % 3]);
        ([u.min(w), u.max(w)], u < w)
    } else {
        ([face[k], face[k]], k == 0)
    }
}

/// Whether face g traverses ridge k of face f in the same direction as f does (an orientation clash).
fn same_direction<const D: usize>(f: &[u32; D], k: usize, g: &[u32; D]) -> bool {
    let (key, forward) = ridge(f, k);
    (0..D).any(|l| ridge(g, l) == (key, forward))
}

/// "the edge from (a) to (b)" (3D) or "the vertex (a)" (2D) for ridge k of a face.
fn describe_ridge<const D: usize>(vertices: &[Vector<D>], face: &[u32; D], k: usize) -> String {
    let at = |i: usize| point(&vertices[face[i % D] as usize]);
    if D == 3 {
        format!("the edge from {} to {}", at(k), at(k + 1))
    } else {
        format!("the vertex {}", at(k))
    }
}

/// A ridge as (sorted vertex pair, face, ridge index in the face).
type Ridge = ([u32; 2], u32, u8);

/// For each face, the face across each ridge; every ridge must be shared by exactly two faces (closed, manifold).
fn link<const D: usize>(vertices: &[Vector<D>], faces: &[[u32; D]], source: &[u32]) -> Result<Vec<[u32; D]>, String> {
    let mut ridges: Vec<Ridge> = faces
        .iter()
        .enumerate()
        .flat_map(|(f, face)| (0..D).map(move |k| (ridge(face, k).0, f as u32, k as u8)))
        .collect();
    ridges.sort_unstable();
    let mut neighbours = vec![[u32::MAX; D]; faces.len()];
    let mut open: (usize, Option<(u32, u8)>) = (0, None);
    let mut shared: (usize, Option<&[Ridge]>) = (0, None);
    for group in ridges.chunk_by(|a, b| a.0 == b.0) {
        match group {
            [(_, f, k)] => {
                open.0 += 1;
                if open.1.is_none_or(|o| (*f, *k) < o) {
                    open.1 = Some((*f, *k));
                }
            }
            [(_, f, k), (_, g, l)] => {
                neighbours[*f as usize][*k as usize] = *g;
                neighbours[*g as usize][*l as usize] = *f;
            }
            _ => {
                shared.0 += 1;
                if shared.1.is_none_or(|s| group[0].1 < s[0].1) {
                    shared.1 = Some(group);
                }
            }
        }
    }
    let (word, ridge_word) = (face_word::<D>(), if D == 3 { "edge" } else { "vertex" });
    let (surface, edges) = if D == 3 { ("surface", "edges") } else { ("outline", "vertices") };
    if let (n, Some((f, k))) = open {
        let (f, k) = (f as usize, k as usize);
        return Err(format!(
            "open {surface}: {n} boundary {} (used by one {word}), e.g. {} of {word} {}",
            if n == 1 { ridge_word } else { edges },
            describe_ridge(vertices, &faces[f], k),
            source[f]
        ));
    }
    if let (n, Some(group)) = shared {
        let (f, k) = (group[0].1 as usize, group[0].2 as usize);
        let users: Vec<String> = group.iter().map(|r| source[r.1 as usize].to_string()).collect();
        return Err(format!(
            "non-manifold {surface}: {n} {} used by more than two {word}s, e.g. {} is used by {word}s {}",
            if n == 1 { ridge_word } else { edges },
            describe_ridge(vertices, &faces[f], k),
            users.join(", ")
        ));
    }
    Ok(neighbours)
}

/// Labels the connected parts (faces joined across ridges), flood-filling each with a relative flip that
/// changes across every clashing ridge, and fails if any neighbours clash, counting the smaller flip class of
/// each part. Returns the part of each face and the number of parts.
fn orient<const D: usize>(
    vertices: &[Vector<D>],
    faces: &[[u32; D]],
    neighbours: &[[u32; D]],
    source: &[u32],
) -> Result<(Vec<u32>, usize), String> {
    let mut component = vec![u32::MAX; faces.len()];
    let mut flipped = vec![false; faces.len()];
    let (mut parts, mut disagree, mut one_sided) = (0u32, 0usize, false);
    let mut stack = Vec::new();
    for seed in 0..faces.len() {
        if component[seed] != u32::MAX {
            continue;
        }
        let mut classes = [0usize; 2];
        component[seed] = parts;
        stack.push(seed);
        while let Some(f) = stack.pop() {
            classes[flipped[f] as usize] += 1;
            for (k, &g) in neighbours[f].iter().enumerate() {
                let g = g as usize;
                let flip = flipped[f] ^ same_direction(&faces[f], k, &faces[g]);
                if component[g] == u32::MAX {
                    component[g] = parts;
                    flipped[g] = flip;
                    stack.push(g);
                } else if flipped[g] != flip {
                    one_sided = true;
                }
            }
        }
        disagree += classes[0].min(classes[1]);
        parts += 1;
    }
    let clash = (0..faces.len()).find_map(|f| {
        (0..D)
            .find(|&k| same_direction(&faces[f], k, &faces[neighbours[f][k] as usize]))
            .map(|k| (f, k))
    });
    let Some((f, k)) = clash else {
        return Ok((component, parts as usize));
    };
    let (word, g) = (face_word::<D>(), neighbours[f][k] as usize);
    let count = if one_sided {
        "the surface is one-sided, so no choice of orientation makes all neighbours agree".to_string()
    } else {
        format!(
            "{} in all {} with {} neighbours",
            plural(disagree, word),
            if disagree == 1 { "disagrees" } else { "disagree" },
            if disagree == 1 { "its" } else { "their" }
        )
    };
    Err(if D == 3 {
        let at = |i: usize| point(&vertices[faces[f][i % 3] as usize]);
        format!(
            "inconsistent normals: triangle {} and triangle {} share the edge {}–{} in the same direction: one of them is flipped ({count})",
            source[f],
            source[g],
            at(k),
            at(k + 1)
        )
    } else {
        format!(
            "inconsistent orientation: segments {} and {} both {} at {}: one of them is reversed ({count})",
            source[f],
            source[g],
            if k == 0 { "start" } else { "end" },
            point(&vertices[faces[f][k] as usize])
        )
    })
}

/// The representative of each used vertex: the lowest-indexed earlier representative whose coordinates all
/// agree within `tol`, else itself. Vertices are bucketed in a grid of cells `MERGE_CELL × tol` wide (at most
/// 10⁶ along an axis, keys packed 21 bits per axis), sorted by cell (so the result does not depend on
/// hashing); a vertex within 2·tol of a cell face also looks in the neighbouring cells (binary search).
fn merge_vertices<const D: usize>(vertices: &[Vector<D>], used: &[bool], lo: &Vector<D>, tol: f64) -> Vec<usize> {
    const BITS: u32 = 21;
    let cell = MERGE_CELL * tol;
    let index = |x: &Vector<D>| -> [u64; D] { std::array::from_fn(|k| (((x[k] - lo[k]) / cell).floor() as u64).min((1 << BITS) - 2)) };
    let pack = |i: &[u64; D]| i.iter().fold(0u64, |key, &c| key << BITS | c);
    let mut entries: Vec<(u64, u32)> = (0..vertices.len())
        .filter(|&v| used[v])
        .map(|v| (pack(&index(&vertices[v])), v as u32))
        .collect();
    entries.sort_unstable();
    let mut cells: Vec<(u64, usize)> = Vec::new();
    let mut own = vec![0u32; vertices.len()];
    for (i, &(key, v)) in entries.iter().enumerate() {
        if cells.last().is_none_or(|c| c.0 != key) {
            cells.push((key, i));
        }
        own[v as usize] = cells.len() as u32 - 1;
    }
    let members = |c: usize| &entries[cells[c].1..cells.get(c + 1).map_or(entries.len(), |n| n.1)];
    let mut rep = vec![usize::MAX; vertices.len()];
    for v in (0..vertices.len()).filter(|&v| used[v]) {
        let x = &vertices[v];
        let home = index(x);
        // whether x is within 2·tol of its cell's lower and upper face along each axis
        let side: [(bool, bool); D] = std::array::from_fn(|k| {
            let offset = x[k] - lo[k] - home[k] as f64 * cell;
            (offset <= 2.0 * tol && home[k] > 0, cell - offset <= 2.0 * tol)
        });
        let near = |u: usize| rep[u] == u && (0..D).all(|k| (vertices[u][k] - x[k]).abs() <= tol);
        let first = |c: usize, best: usize| members(c).iter().map(|e| e.1 as usize).take_while(|&u| u < best).find(|&u| near(u));
        let mut best = first(own[v] as usize, v).unwrap_or(v);
        if side.iter().any(|&(l, h)| l || h) {
            for code in 0..3usize.pow(D as u32) {
                // offsets −1, 0, +1 along each axis, not all 0, only towards near faces
                let step: [usize; D] = std::array::from_fn(|k| code / 3usize.pow(k as u32) % 3);
                if step.iter().all(|&s| s == 1) || (0..D).any(|k| (step[k] == 0 && !side[k].0) || (step[k] == 2 && !side[k].1)) {
                    continue;
                }
                let target = pack(&std::array::from_fn(|k| home[k] + step[k] as u64 - 1));
                if let Ok(c) = cells.binary_search_by(|c| c.0.cmp(&target)) {
                    best = first(c, best).unwrap_or(best);
                }
            }
        }
        rep[v] = best;
    }
    rep
}

/// A face while the hierarchy is built: its box, its centroid, its index.
struct Item<const D: usize> {
    lo: Vector<D>,
    hi: Vector<D>,
    centroid: Vector<D>,
    face: u32,
}

/// The hierarchy over the faces: each node splits its faces at the median centroid along the longest axis of
/// the centroids' box (ties by index), down to leaves of at most `LEAF_SIZE` faces. Returns the nodes and the
/// faces in leaf order.
fn hierarchy<const D: usize>(vertices: &[Vector<D>], faces: &[[u32; D]]) -> (Vec<Node<D>>, Vec<u32>) {
    let mut items: Vec<Item<D>> = faces
        .iter()
        .enumerate()
        .map(|(f, face)| {
            let c = face.map(|v| vertices[v as usize]);
            let (lo, hi) = c.iter().fold((c[0], c[0]), |(lo, hi), x| (lo.inf(x), hi.sup(x)));
            Item {
                lo,
                hi,
                centroid: c.iter().sum::<Vector<D>>() / D as f64,
                face: f as u32,
            }
        })
        .collect();
    let mut nodes = Vec::with_capacity(2 * faces.len() / LEAF_SIZE + 1);
    split(&mut nodes, &mut items, 0);
    (nodes, items.iter().map(|item| item.face).collect())
}

/// Squared distance from x to the face of corners c and unit normal `normal`, and the feature nearest x. Segments: by t = (x−a)·e/|e|², e = b−a.
/// Triangles: Ericson's Voronoi-region tests (§5.1.5). The distance is evaluated per feature so that it is
/// exactly 0 for points on axis-aligned features: ((x−a)·n̂)² on the interior, |d×e|²/|e|² on an edge
/// (d = x − its start), |x−v|² at a vertex.
fn closest<const D: usize>(c: &[Vector<D>; D], normal: &Vector<D>, x: &Vector<D>) -> (f64, Feature) {
    let feature = if D == 2 {
        let (e, d) = (c[1] - c[0], x - c[0]);
        let t = d.dot(&e);
        if t <= 0.0 {
            Feature::Vertex(0)
        } else if t >= e.norm_squared() {
            Feature::Vertex(1)
        } else {
            Feature::Interior
        }
    } else {
        triangle_feature(&c[0], &c[1], &c[2], x)
    };
    let d2 = match feature {
        Feature::Interior => (x - c[0]).dot(normal).powi(2),
        Feature::Edge(k) => {
            let e = c[(k + 1) % 3] - c[k];
            cross(&(x - c[k]), &e).norm_squared() / e.norm_squared()
        }
        Feature::Vertex(k) => (x - c[k]).norm_squared(),
    };
    (d2, feature)
}

/// Appends the node over `items` (which start at `start` in the whole order) and, recursively, its children.
fn split<const D: usize>(nodes: &mut Vec<Node<D>>, items: &mut [Item<D>], start: usize) {
    let (mut lo, mut hi, mut clo, mut chi) = (items[0].lo, items[0].hi, items[0].centroid, items[0].centroid);
    for item in items.iter() {
        (lo, hi) = (lo.inf(&item.lo), hi.sup(&item.hi));
        (clo, chi) = (clo.inf(&item.centroid), chi.sup(&item.centroid));
    }
    let index = nodes.len();
    nodes.push(Node {
        lo,
        hi,
        start: start as u32,
        count: items.len() as u32,
    });
    if items.len() <= LEAF_SIZE {
        return;
    }
    let axis = (chi - clo).imax();
    let mid = items.len() / 2;
    items.select_nth_unstable_by(mid, |a, b| a.centroid[axis].total_cmp(&b.centroid[axis]).then(a.face.cmp(&b.face)));
    let (left, right) = items.split_at_mut(mid);
    split(nodes, left, start);
    nodes[index] = Node {
        lo,
        hi,
        start: nodes.len() as u32,
        count: 0,
    };
    split(nodes, right, start + mid);
}

/// A triangle soup (three vertices per triangle, as in STL) of the icosahedron subdivided `levels` times,
/// vertices on the sphere of radius r.
pub fn icosphere(r: f64, levels: usize) -> (Vec<Vector<3>>, Vec<[usize; 3]>) {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let v: Vec<Vector<3>> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .iter()
    .map(|p| Vector::<3>::from(*p).normalize() * r)
    .collect();
    let faces = [
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    let mut tris: Vec<[Vector<3>; 3]> = faces
        .iter()
        .map(|f| {
            let [a, b, c] = f.map(|i| v[i]);
            if cross(&(b - a), &(c - a)).dot(&a) > 0.0 {
                [a, b, c]
            } else {
                [a, c, b]
            }
        })
        .collect();
    let mid = |p: Vector<3>, q: Vector<3>| ((p + q) / 2.0).normalize() * r;
    for _ in 0..levels {
        tris = tris
            .iter()
            .flat_map(|&[a, b, c]| {
                [
                    [a, mid(a, b), mid(c, a)],
                    [mid(a, b), b, mid(b, c)],
                    [mid(c, a), mid(b, c), c],
                    [mid(a, b), mid(b, c), mid(c, a)],
                ]
            })
            .collect();
    }
    let vertices = tris.iter().flatten().copied().collect();
    (vertices, (0..tris.len()).map(|t| [3 * t, 3 * t + 1, 3 * t + 2]).collect())
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// The box [lo, hi] as 8 vertices (corner i has bit k set for hi along axis k) and 12 outward triangles,
    /// in the order z−, z+, y−, y+, x−, x+.
    pub(crate) fn box_model(lo: [f64; 3], hi: [f64; 3]) -> (Vec<Vector<3>>, Vec<[usize; 3]>) {
        let vertices = (0..8)
            .map(|i| Vector::<3>::from_fn(|k, _| if i >> k & 1 == 1 { hi[k] } else { lo[k] }))
            .collect();
        let faces = vec![
            [0, 2, 1],
            [1, 2, 3],
            [4, 5, 6],
            [5, 7, 6],
            [0, 1, 5],
            [0, 5, 4],
            [2, 6, 7],
            [2, 7, 3],
            [0, 4, 6],
            [0, 6, 2],
            [1, 3, 7],
            [1, 7, 5],
        ];
        (vertices, faces)
    }

    /// Exact signed distance to the box [lo, hi]: |max(q, 0)| + min(maxₖ qₖ, 0), qₖ = max(loₖ − xₖ, xₖ − hiₖ).
    fn box_distance<const D: usize>(lo: &Vector<D>, hi: &Vector<D>, x: &Vector<D>) -> f64 {
        let q = Vector::<D>::from_fn(|k, _| (lo[k] - x[k]).max(x[k] - hi[k]));
        q.map(|c| c.max(0.0)).norm() + q.max().min(0.0)
    }

    fn build3(model: (Vec<Vector<3>>, Vec<[usize; 3]>)) -> Result<Mesh<3>, String> {
        let (mesh, warnings) = Mesh::new(model.0, model.1)?;
        assert!(warnings.is_empty(), "{warnings:?}");
        Ok(mesh)
    }

    fn v3(x: f64, y: f64, z: f64) -> Vector<3> {
        Vector::<3>::new(x, y, z)
    }

    fn v2(x: f64, y: f64) -> Vector<2> {
        Vector::<2>::new(x, y)
    }

    #[test]
    fn box_distances_at_lattice_points() {
        // lattice points i·s; the box spans indices lo..hi, so faces, edges and corners hold lattice points and
        // every diagonal plane through an edge does too; s = 0.05 is not a binary fraction, s = 1/16 is.
        for s in [0.05, 0.0625] {
            let (li, hi_) = ([2i32, -3, 4], [12i32, 9, 10]);
            let at = |i: [i32; 3]| v3(i[0] as f64 * s, i[1] as f64 * s, i[2] as f64 * s);
            let (lo, hi) = (at(li), at(hi_));
            let mesh = build3(box_model(lo.into(), hi.into())).unwrap();
            assert_eq!((mesh.vertices().len(), mesh.faces().len()), (8, 12));
            let (mut on, mut inside) = (0, 0);
            for i in li[0] - 3..=hi_[0] + 3 {
                for j in li[1] - 3..=hi_[1] + 3 {
                    for k in li[2] - 3..=hi_[2] + 3 {
                        let idx = [i, j, k];
                        let x = at(idx);
                        let d = mesh.distance(&x);
                        let within = (0..3).all(|a| (li[a]..=hi_[a]).contains(&idx[a]));
                        let boundary = (0..3).any(|a| idx[a] == li[a] || idx[a] == hi_[a]);
                        assert!(
                            (d - box_distance(&lo, &hi, &x)).abs() <= 1e-12,
                            "{x:?}: {d} vs {}",
                            box_distance(&lo, &hi, &x)
                        );
                        if within && boundary {
                            assert_eq!(d, 0.0, "on the surface at {x:?}");
                            assert!(!mesh.contains(&x));
                            on += 1;
                        } else {
                            assert_eq!(mesh.contains(&x), within, "at {x:?}: {d}");
                            assert!(d != 0.0);
                            inside += within as usize;
                        }
                    }
                }
            }
            assert!(on > 400 && inside > 400, "{on} {inside}");
        }
    }

    #[test]
    fn rotated_box() {
        let rotation = nalgebra::Rotation3::from_euler_angles(0.3, -0.7, 1.1);
        let (centre, half) = (v3(0.1, 0.2, -0.3), v3(0.5, 0.25, 0.4));
        let (v, f) = box_model((-half).into(), half.into());
        let mesh = build3((v.iter().map(|x| rotation * x + centre).collect(), f)).unwrap();
        assert!((mesh.volume() - 0.4).abs() < 1e-15);
        let s = 0.051;
        for i in -16..=16 {
            for j in -16..=16 {
                for k in -16..=16 {
                    let x = v3(i as f64, j as f64, k as f64) * s;
                    let exact = box_distance(&-half, &half, &(rotation.inverse() * (x - centre)));
                    let d = mesh.distance(&x);
                    assert!((d - exact).abs() < 1e-12, "{x:?}: {d} vs {exact}");
                    assert_eq!(mesh.contains(&x), exact < 0.0, "{x:?}: {d} vs {exact}");
                }
            }
        }
    }

    #[test]
    fn box_nearest_points_and_normals() {
        let mesh = build3(box_model([0.0; 3], [1.0; 3])).unwrap();
        // outside a corner on the diagonal: the corner, normal along the diagonal
        let (n, p) = mesh.nearest(&v3(-0.5, -0.5, -0.5));
        assert_eq!(p, v3(0.0, 0.0, 0.0));
        assert!((n - v3(-1.0, -1.0, -1.0).normalize()).norm() < 1e-15);
        // on the corner: the normalized angle-weighted pseudonormal, along the diagonal
        let (n, _) = mesh.nearest(&v3(1.0, 1.0, 1.0));
        assert!((n - v3(1.0, 1.0, 1.0).normalize()).norm() < 1e-15, "{n:?}");
        // on an edge: (n₁ + n₂)/|n₁ + n₂|
        let (n, p) = mesh.nearest(&v3(0.0, 0.5, 0.0));
        assert_eq!(p, v3(0.0, 0.5, 0.0));
        assert!((n - v3(-1.0, 0.0, -1.0).normalize()).norm() < 1e-15, "{n:?}");
        // outside an edge: perpendicular to it
        let (n, p) = mesh.nearest(&v3(1.5, 0.25, 2.0));
        assert!(
            (p - v3(1.0, 0.25, 1.0)).norm() < 1e-15 && (n - v3(1.0, 0.0, 2.0).normalize()).norm() < 1e-15,
            "{p:?} {n:?}"
        );
        // inside on the diagonal plane x = y: faces y− (index 4) and x− (index 8) are equally near; the lower index wins
        let (n, p) = mesh.nearest(&v3(0.25, 0.25, 0.5));
        assert_eq!((n, p), (v3(0.0, -1.0, 0.0), v3(0.25, 0.0, 0.5)));
        assert_eq!(mesh.distance(&v3(0.25, 0.25, 0.5)), -0.25);
        // inside, equidistant from three faces
        assert_eq!(mesh.distance(&v3(0.25, 0.25, 0.25)), -0.25);
        assert_eq!(mesh.volume(), 1.0);
        assert_eq!(mesh.bounds(), (v3(0.0, 0.0, 0.0), v3(1.0, 1.0, 1.0)));
        assert!(mesh.distance(&v3(f64::NAN, 0.0, 0.0)).is_nan());
    }

    /// The L-shaped outline (0,0) (2,0) (2,1) (1,1) (1,2) (0,2), counter-clockwise.
    fn l_outline() -> Vec<Vector<2>> {
        [(0.0, 0.0), (2.0, 0.0), (2.0, 1.0), (1.0, 1.0), (1.0, 2.0), (0.0, 2.0)]
            .iter()
            .map(|&(x, y)| v2(x, y))
            .collect()
    }

    /// Exact unsigned distance from x to the union of the axis-aligned boxes [lo, hi] (some flat): min |x − clamp(x)|.
    fn boxes_distance<const D: usize>(boxes: &[(Vector<D>, Vector<D>)], x: &Vector<D>) -> f64 {
        boxes
            .iter()
            .map(|(lo, hi)| (x - x.sup(lo).inf(hi)).norm())
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn l_shapes_at_lattice_points() {
        // a prism over the L outline, height 1: side quads (bᵢ, bᵢ₊₁, tᵢ₊₁, tᵢ), caps fanned from the reflex corner 3
        let l = l_outline();
        let mut v: Vec<Vector<3>> = l.iter().map(|p| v3(p.x, p.y, 0.0)).collect();
        v.extend(l.iter().map(|p| v3(p.x, p.y, 1.0)));
        let mut f = Vec::new();
        for i in 0..6 {
            let j = (i + 1) % 6;
            f.extend([[i, j, j + 6], [i, j + 6, i + 6]]);
        }
        for [a, b] in [[4, 5], [5, 0], [0, 1], [1, 2]] {
            f.extend([[9, a + 6, b + 6], [3, b, a]]);
        }
        let prism = build3((v, f)).unwrap();
        assert!((prism.volume() - 3.0).abs() < 1e-15);
        let (outline, _) = Mesh::<2>::polygon(&l).unwrap();
        // the surfaces as unions of flat boxes
        let flat = |lo: [f64; 3], hi: [f64; 3]| (Vector::<3>::from(lo), Vector::<3>::from(hi));
        let mut faces3 = vec![flat([0.0, 0.0, 0.0], [2.0, 1.0, 0.0]), flat([0.0, 0.0, 0.0], [1.0, 2.0, 0.0])];
        faces3.extend([flat([0.0, 0.0, 1.0], [2.0, 1.0, 1.0]), flat([0.0, 0.0, 1.0], [1.0, 2.0, 1.0])]);
        for (a, b) in l.iter().zip(l.iter().cycle().skip(1)) {
            faces3.push(flat([a.x.min(b.x), a.y.min(b.y), 0.0], [a.x.max(b.x), a.y.max(b.y), 1.0]));
        }
        let faces2: Vec<(Vector<2>, Vector<2>)> = l.iter().zip(l.iter().cycle().skip(1)).map(|(a, b)| (a.inf(b), a.sup(b))).collect();
        let inside = |x: f64, y: f64| (0.0 < x && x < 1.0 && 0.0 < y && y < 2.0) || (0.0 < x && x < 2.0 && 0.0 < y && y < 1.0);
        let s = 0.125;
        for i in -4..=20 {
            for j in -4..=20 {
                let (x, y) = (i as f64 * s, j as f64 * s);
                let p = v2(x, y);
                let d = outline.distance(&p);
                assert_eq!(outline.contains(&p), inside(x, y), "{p:?}");
                assert_eq!(d.abs(), boxes_distance(&faces2, &p), "{p:?}");
                for k in -4..=12 {
                    let z = k as f64 * s;
                    let p = v3(x, y, z);
                    let d = prism.distance(&p);
                    assert_eq!(prism.contains(&p), inside(x, y) && 0.0 < z && z < 1.0, "{p:?} {d}");
                    assert!((d.abs() - boxes_distance(&faces3, &p)).abs() <= 1e-15, "{p:?} {d}");
                }
            }
        }
    }

    #[test]
    fn icosphere_distance_and_volume() {
        let r = 1.3;
        let mesh = build3(icosphere(r, 4)).unwrap();
        assert_eq!((mesh.faces().len(), mesh.vertices().len()), (5120, 2562));
        // the facets lie between the spheres of radius r − gap and r: gap = r − the least distance of a facet's plane
        let gap = (0..mesh.faces().len())
            .map(|f| r - mesh.corners(f)[0].dot(&mesh.normals[f]))
            .fold(0.0, f64::max);
        assert!(gap < 3e-3 * r, "{gap}");
        let mut state = 12345u64;
        let mut random = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..4000 {
            let x = v3(random() - 0.5, random() - 0.5, random() - 0.5).normalize() * (r * (0.5 + random()));
            let (d, exact) = (mesh.distance(&x), x.norm() - r);
            assert!((d - exact).abs() <= gap, "{x:?}: {d} vs {exact}");
            if exact.abs() > gap {
                assert_eq!(mesh.contains(&x), exact < 0.0);
            }
            let (n, p) = mesh.nearest(&x);
            assert!((n.norm() - 1.0).abs() < 1e-12 && n.dot(&x.normalize()) > 0.99, "{n:?} at {x:?}");
            assert!((mesh.distance(&p)).abs() < 1e-12 && ((x - p).norm() - d.abs()).abs() < 1e-12);
        }
        let sphere = 4.0 / 3.0 * PI * r.powi(3);
        assert!(
            mesh.volume() < sphere && mesh.volume() > sphere * (1.0 - 3.0 * gap / r),
            "{} vs {sphere}",
            mesh.volume()
        );
        let points = mesh.surface_points(0.02);
        assert!(points.iter().all(|p| mesh.distance(p).abs() < 1e-12));
        assert!(points.len() as f64 > 0.5 * 4.0 * PI * r * r / (0.02f64 * 0.02));
    }

    #[test]
    fn open_flipped_inverted_and_degenerate_surfaces() {
        let model = || box_model([0.0; 3], [1.0; 3]);
        let (v, mut f) = model();
        f.remove(5);
        let e = Mesh::new(v, f).err().unwrap();
        assert!(
            e.starts_with("open surface: 3 boundary edges (used by one triangle), e.g. the edge from"),
            "{e}"
        );

        let (v, mut f) = model();
        f[7].swap(1, 2);
        let e = Mesh::new(v, f).err().unwrap();
        assert!(e.starts_with("inconsistent normals: triangle "), "{e}");
        assert!(
            e.contains("in the same direction: one of them is flipped (1 triangle in all disagrees with its neighbours)"),
            "{e}"
        );

        let (v, mut f) = model();
        f.iter_mut().for_each(|t| t.swap(1, 2));
        let e = Mesh::new(v, f).err().unwrap();
        assert_eq!(
            e,
            "inverted normals: the triangles point into the model (signed volume -1): reverse the winding (or the normals) in the export"
        );

        let (v, mut f) = model();
        f.push(f[3]);
        let e = Mesh::new(v, f).err().unwrap();
        assert!(
            e.starts_with("non-manifold surface: 3 edges used by more than two triangles, e.g. the edge from"),
            "{e}"
        );
        assert!(
            e.ends_with("is used by triangles 3, 12, 2") || e.contains("triangles 2, 3, 12"),
            "{e}"
        );

        // a vertex within the merge tolerance of vertex 0 makes the extra triangle [0, 8, 3] degenerate
        let (mut v, mut f) = model();
        v.push(v3(1e-12, 0.0, 0.0));
        f.push([0, 8, 3]);
        let (mesh, warnings) = Mesh::new(v, f).unwrap();
        assert_eq!(warnings.len(), 1);
        assert!(
            warnings[0].starts_with("dropped 1 degenerate triangle: ")
                && warnings[0].contains("triangle 12: (0, 0, 0), (0.000000000001, 0, 0), (1, 1, 0)"),
            "{}",
            warnings[0]
        );
        assert_eq!((mesh.vertices().len(), mesh.faces().len(), mesh.volume()), (8, 12, 1.0));

        let (v, mut f) = model();
        f[0][1] = 8;
        assert_eq!(
            Mesh::new(v, f).err().unwrap(),
            "triangle 0 refers to vertex 8, but there are 8 vertices"
        );
        let (mut v, f) = model();
        v[3].x = f64::NAN;
        assert_eq!(Mesh::new(v, f).err().unwrap(), "vertex 3 is not finite: (NaN, 1, 0)");
    }

    #[test]
    fn merging_across_cell_faces() {
        // tol = 1e-3: cells are 1.024 wide, so x = 1.024 is a cell face
        let b = MERGE_CELL * 1e-3;
        let v = vec![
            v3(b - 1e-4, 0.5, 0.5),
            v3(b + 2e-4, 0.5, 0.5),         // across the face, within tol: merges with 0
            v3(b + 1.5e-3, 0.5, 0.5),       // beyond tol of 0
            v3(b - 3e-4, b + 1e-4, 0.5),    // far from 0 (y differs): a new representative
            v3(b + 5e-4, b - 5e-4, 0.5),    // across two faces from 3, within tol of it: merges with 3
            v3(b + 5e-4, b - 5e-4, 0.5005), // within tol of 3 as well (and of 4, not a representative): merges with 3
            v3(0.0, 0.0, 0.0),
        ];
        let rep = merge_vertices(&v, &[true; 7], &v3(0.0, 0.0, 0.0), 1e-3);
        assert_eq!(rep, [0, 0, 2, 3, 3, 3, 6]);
    }

    #[test]
    fn cavities_and_inverted_parts() {
        // a hollow box: the inner shell faces into the cavity (negative volume) and lies inside the outer one
        let (mut v, mut f) = box_model([0.0; 3], [4.0; 3]);
        let (inner, inner_faces) = box_model([1.0; 3], [3.0; 3]);
        v.extend(inner);
        f.extend(inner_faces.iter().map(|t| [t[0] + 8, t[2] + 8, t[1] + 8]));
        let mesh = build3((v.clone(), f.clone())).unwrap();
        assert_eq!(mesh.volume(), 64.0 - 8.0);
        assert!(!mesh.contains(&v3(2.0, 2.0, 2.0)) && mesh.contains(&v3(0.5, 2.0, 2.0)));
        assert_eq!(mesh.distance(&v3(2.0, 2.0, 2.5)), 0.5);
        // an island in the cavity
        let (mut w, mut g) = (v.clone(), f.clone());
        let (island, island_faces) = box_model([1.5; 3], [2.5; 3]);
        w.extend(island);
        g.extend(island_faces.iter().map(|t| t.map(|i| i + 16)));
        let mesh = build3((w, g)).unwrap();
        assert_eq!(mesh.volume(), 64.0 - 8.0 + 1.0);
        assert!(mesh.contains(&v3(2.0, 2.0, 2.0)) && !mesh.contains(&v3(1.25, 2.0, 2.0)) && mesh.contains(&v3(0.5, 2.0, 2.0)));
        // the inner shell facing out of the cavity: a solid inside a solid
        let g: Vec<[usize; 3]> = f
            .iter()
            .enumerate()
            .map(|(i, t)| if i >= 12 { [t[0], t[2], t[1]] } else { *t })
            .collect();
        let e = Mesh::new(v.clone(), g).err().unwrap();
        assert!(
            e.starts_with("the part of 12 triangles that contains triangle 12 lies inside another part: overlapping solids"),
            "{e}"
        );
        // the inverted box beside the other instead of inside it
        let v: Vec<Vector<3>> = v
            .iter()
            .enumerate()
            .map(|(i, x)| if i >= 8 { x + v3(10.0, 0.0, 0.0) } else { *x })
            .collect();
        let e = Mesh::new(v, f).err().unwrap();
        assert!(
            e.starts_with("inverted normals: the part of 12 triangles that contains triangle 12 points into itself (signed volume -7.99"),
            "{e}"
        );
    }

    #[test]
    fn cubes_meeting_the_surface() {
        let mesh = build3(box_model([0.0; 3], [1.0; 3])).unwrap();
        // touching the face z = 0 from below, and just clear of it
        assert!(mesh.cube_meets_surface(&v3(0.5, 0.5, -0.25), 0.25));
        assert!(!mesh.cube_meets_surface(&v3(0.5, 0.5, -0.25 - 1.0 / 1024.0), 0.25));
        // around the corner, on the outer diagonal: the cube reaches the corner from r = 0.25 though the
        // corner is √3·0.25 away from its centre
        let c = v3(-0.25, -0.25, -0.25);
        assert!(mesh.cube_meets_surface(&c, 0.3) && mesh.cube_meets_surface(&c, 0.25));
        assert!(!mesh.cube_meets_surface(&c, 0.25 - 1.0 / 1024.0));
        assert!(mesh.distance(&c) > 0.3);
        // wholly inside the box (no face met), and enclosing the whole box
        assert!(!mesh.cube_meets_surface(&v3(0.5, 0.5, 0.5), 0.25));
        assert!(mesh.cube_meets_surface(&v3(0.5, 0.5, 0.5), 2.0));
        assert!(
            mesh.has_flat_face(2, 0.0, false, 1e-9) && !mesh.has_flat_face(2, 0.0, true, 1e-9) && !mesh.has_flat_face(2, 0.5, false, 0.1)
        );
        assert!(mesh.has_flat_face(0, 1.0 + 1e-10, true, 1e-9));

        // a tetrahedron, where only the edge-cross-axis tests separate: near the hypotenuse of its base
        let v = vec![v3(0.0, 0.0, 0.0), v3(1.0, 0.0, 0.0), v3(0.0, 1.0, 0.0), v3(0.0, 0.0, 1.0)];
        let tet = build3((v, vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])).unwrap();
        assert!((tet.volume() - 1.0 / 6.0).abs() < 1e-15);
        assert!(tet.cube_meets_surface(&v3(0.625, 0.625, 0.0), 0.125));
        assert!(!tet.cube_meets_surface(&v3(0.625, 0.625, 0.0), 0.0625));
    }

    #[test]
    fn box_surface_points() {
        let mesh = build3(box_model([0.0; 3], [1.0, 2.0, 0.5])).unwrap();
        let step = 0.1;
        let mut points = mesh.surface_points(step);
        assert!(points.iter().all(|p| mesh.distance(p) == 0.0));
        // every point of the surface within step of a sample: test a fine grid on each face
        for i in 0..=20 {
            for j in 0..=20 {
                let (s, t) = (i as f64 / 20.0, j as f64 / 20.0);
                for x in [
                    v3(s, 2.0 * t, 0.0),
                    v3(s, 2.0 * t, 0.5),
                    v3(s, 0.0, 0.5 * t),
                    v3(0.0, 2.0 * s, 0.5 * t),
                ] {
                    assert!(points.iter().any(|p| (p - x).norm() <= step), "{x:?}");
                }
            }
        }
        let n = points.len();
        points.sort_by(|a, b| {
            a.iter()
                .zip(b.iter())
                .map(|(x, y)| x.total_cmp(y))
                .find(|o| o.is_ne())
                .unwrap_or(std::cmp::Ordering::Equal)
        });
        points.dedup();
        assert_eq!(points.len(), n, "repeated points");
        // about step apart: the count is near area/step²
        let area = 2.0 * (1.0 * 2.0 + 1.0 * 0.5 + 2.0 * 0.5);
        assert!(
            (n as f64) > 0.8 * area / (step * step) && (n as f64) < 1.5 * area / (step * step),
            "{n}"
        );
    }

    #[test]
    fn square_outline_both_orientations() {
        let ccw = [v2(0.0, 0.0), v2(1.0, 0.0), v2(1.0, 0.75), v2(0.0, 0.75)];
        let cw: Vec<Vector<2>> = ccw.iter().rev().copied().collect();
        let (a, _) = Mesh::<2>::polygon(&ccw).unwrap();
        let (b, _) = Mesh::<2>::polygon(&cw).unwrap();
        assert_eq!((a.volume(), b.volume()), (0.75, 0.75));
        assert_eq!(b.faces()[0], [1, 0]);
        let (lo, hi) = (v2(0.0, 0.0), v2(1.0, 0.75));
        for i in -4..=24 {
            for j in -4..=19 {
                let x = v2(i as f64 * 0.05, j as f64 * 0.05);
                let d = a.distance(&x);
                assert_eq!(d, b.distance(&x), "{x:?}");
                assert!((d - box_distance(&lo, &hi, &x)).abs() < 1e-12, "{x:?} {d}");
                let on = (0..=20).contains(&i) && (0..=15).contains(&j) && (i == 0 || i == 20 || j == 0 || j == 15);
                assert_eq!(d == 0.0, on, "{x:?} {d}");
                // equally near sides may be picked differently (lowest index first), the distance may not
                let (p, q) = (a.nearest(&x).1, b.nearest(&x).1);
                assert!(((x - p).norm() - (x - q).norm()).abs() < 1e-15 && a.distance(&p) == 0.0, "{x:?}");
            }
        }
        // a closing point equal to the first is dropped
        let closed: Vec<Vector<2>> = ccw.iter().chain(&ccw[..1]).copied().collect();
        let (c, warnings) = Mesh::<2>::polygon(&closed).unwrap();
        assert!(warnings.is_empty() && c.faces().len() == 4);
        let points = c.surface_points(0.25);
        assert_eq!(points.len(), 4 + 3 + 2 + 3 + 2);
        assert!(points.iter().all(|p| c.distance(p) == 0.0));
        assert!(c.cube_meets_surface(&v2(1.25, 0.5), 0.25) && !c.cube_meets_surface(&v2(1.25, 0.5), 0.125));
        assert!(!c.cube_meets_surface(&v2(0.5, 0.375), 0.25));
    }

    #[test]
    fn sloped_outline() {
        let (mesh, _) = Mesh::<2>::polygon(&[v2(0.0, 0.0), v2(2.0, 0.0), v2(0.0, 1.0)]).unwrap();
        let x = v2(1.0, 1.0);
        assert!((mesh.distance(&x) - 1.0 / 5f64.sqrt()).abs() < 1e-15);
        let (n, p) = mesh.nearest(&x);
        assert!(
            (p - v2(0.8, 0.6)).norm() < 1e-15 && (n - v2(1.0, 2.0).normalize()).norm() < 1e-15,
            "{p:?} {n:?}"
        );
        assert_eq!(mesh.distance(&v2(0.5, 0.25)), -0.25);
        assert!((mesh.distance(&v2(0.5, 0.6)) + (2.0 - 0.5 - 1.2) / 5f64.sqrt()).abs() < 1e-15);
        // beyond the acute corner at (2, 0): the vertex, normal along (x − p)
        let (n, p) = mesh.nearest(&v2(3.0, -1.0));
        assert_eq!(p, v2(2.0, 0.0));
        assert!((n - v2(1.0, -1.0).normalize()).norm() < 1e-15);
        assert!((mesh.volume() - 1.0).abs() < 1e-15);
    }

    #[test]
    fn outline_errors() {
        let e = Mesh::<2>::polygon(&[v2(0.0, 0.0), v2(1.0, 1.0), v2(1.0, 0.0), v2(0.0, 1.0)])
            .err()
            .unwrap();
        assert_eq!(
            e,
            "the outline crosses itself: segment 0 (0, 0)–(1, 1) crosses segment 2 (1, 0)–(0, 1) at (0.5, 0.5)"
        );
        let e = Mesh::<2>::polygon(&[v2(0.0, 0.0), v2(2.0, 0.0), v2(1.0, 0.0)]).err().unwrap();
        assert_eq!(e, "the outline folds back on itself at (2, 0): segments 0 and 1 overlap");
        let square = vec![v2(0.0, 0.0), v2(1.0, 0.0), v2(1.0, 1.0), v2(0.0, 1.0)];
        let e = Mesh::new(square.clone(), vec![[0, 1], [1, 2], [2, 3]]).err().unwrap();
        assert!(
            e.starts_with("open outline: 2 boundary vertices (used by one segment), e.g. the vertex (0, 0) of segment 0"),
            "{e}"
        );
        let e = Mesh::new(square.clone(), vec![[0, 1], [2, 1], [2, 3], [3, 0]]).err().unwrap();
        assert_eq!(
            e,
            "inconsistent orientation: segments 0 and 1 both end at (1, 0): one of them is reversed (1 segment in all disagrees with its neighbours)"
        );
        // a vertex touching another segment counts as crossing
        let e = Mesh::<2>::polygon(&[v2(0.0, 0.0), v2(2.0, 0.0), v2(2.0, 2.0), v2(1.0, 0.0), v2(0.0, 2.0)])
            .err()
            .unwrap();
        assert!(
            e.starts_with("the outline crosses itself: segment 0 (0, 0)–(2, 0) crosses segment 2 (2, 2)–(1, 0) at (1, 0)"),
            "{e}"
        );
        assert_eq!(
            Mesh::<2>::polygon(&square[..2]).err().unwrap(),
            "an outline needs at least 3 points, not 2"
        );
        // a square with a clockwise square hole
        let mut v = square.iter().map(|p| p * 4.0).collect::<Vec<_>>();
        v.extend([v2(1.0, 1.0), v2(1.0, 2.0), v2(2.0, 2.0), v2(2.0, 1.0)]);
        let (holed, _) = Mesh::new(v.clone(), vec![[0, 1], [1, 2], [2, 3], [3, 0], [4, 5], [5, 6], [6, 7], [7, 4]]).unwrap();
        assert_eq!(holed.volume(), 15.0);
        assert!(!holed.contains(&v2(1.5, 1.5)) && holed.contains(&v2(0.5, 1.5)));
        let e = Mesh::new(v, vec![[0, 1], [1, 2], [2, 3], [3, 0], [4, 7], [7, 6], [6, 5], [5, 4]])
            .err()
            .unwrap();
        assert!(
            e.starts_with("the part of 4 segments that contains segment 4 lies inside another part"),
            "{e}"
        );
    }

    #[test]
    fn circle_outline() {
        let n = 2000;
        let r = 0.7;
        let points: Vec<Vector<2>> = (0..n)
            .map(|i| {
                v2(
                    (i as f64 * 2.0 * PI / n as f64).cos() * r,
                    (i as f64 * 2.0 * PI / n as f64).sin() * r,
                )
            })
            .collect();
        let (mesh, _) = Mesh::<2>::polygon(&points).unwrap();
        let gap = r * (1.0 - (PI / n as f64).cos());
        for i in -50..=50 {
            for j in -50..=50 {
                let x = v2(i as f64 * 0.02, j as f64 * 0.02);
                assert!((mesh.distance(&x) - (x.norm() - r)).abs() <= gap + 1e-15, "{x:?}");
            }
        }
        assert!((mesh.volume() - PI * r * r).abs() < 2.0 * PI * r * gap);
    }

    #[test]
    #[ignore = "timing, run once in release: cargo test --release -- --ignored --nocapture"]
    fn timing() {
        use std::time::Instant;
        // a torus (R = 1, r = 0.3) of 1000 × 500 quads as a soup of 10⁶ triangles, three vertices each
        let (nu, nv, big, small) = (1000, 500, 1.0, 0.3);
        let at = |i: usize, j: usize| {
            let (u, w) = (2.0 * PI * (i % nu) as f64 / nu as f64, 2.0 * PI * (j % nv) as f64 / nv as f64);
            v3(
                (big + small * w.cos()) * u.cos(),
                (big + small * w.cos()) * u.sin(),
                small * w.sin(),
            )
        };
        let mut vertices = Vec::with_capacity(6 * nu * nv);
        for i in 0..nu {
            for j in 0..nv {
                vertices.extend([at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
            }
        }
        let faces: Vec<[usize; 3]> = (0..vertices.len() / 3).map(|t| [3 * t, 3 * t + 1, 3 * t + 2]).collect();
        let start = Instant::now();
        let (mesh, warnings) = Mesh::new(vertices, faces).unwrap();
        let build = start.elapsed();
        assert!(warnings.is_empty() && mesh.faces().len() == 1_000_000 && mesh.vertices().len() == 500_000);
        // lattice points within 1.5 h of the surface
        let h = 0.0058;
        let exact = |x: &Vector<3>| (v2(x.xy().norm() - big, x.z)).norm() - small;
        let n = (1.3 / h) as i64 + 1;
        let mut points = Vec::new();
        'fill: for i in -n..=n {
            for j in -n..=n {
                for k in -(0.3 / h) as i64 - 1..=(0.3 / h) as i64 + 1 {
                    let x = v3(i as f64 * h, j as f64 * h, k as f64 * h);
                    if exact(&x).abs() < 1.5 * h {
                        points.push(x);
                        if points.len() == 1_000_000 {
                            break 'fill;
                        }
                    }
                }
            }
        }
        let start = Instant::now();
        let distances: Vec<f64> = points.iter().map(|x| mesh.distance(x)).collect();
        let query = start.elapsed();
        let worst = points.iter().zip(&distances).map(|(x, d)| (d - exact(x)).abs()).fold(0.0, f64::max);
        assert!(worst < 1e-4, "{worst}");
        assert!(
            points
                .iter()
                .zip(&distances)
                .all(|(x, d)| exact(x).abs() < 1e-4 || (*d < 0.0) == (exact(x) < 0.0))
        );
        let start = Instant::now();
        let hits = points.iter().filter(|x| mesh.cube_meets_surface(x, h / 2.0)).count();
        let cubes = start.elapsed();
        // a circle of 10⁵ segments, with the self-crossing check
        let circle: Vec<Vector<2>> = (0..100_000)
            .map(|i| v2((i as f64 * 2.0 * PI / 1e5).cos(), (i as f64 * 2.0 * PI / 1e5).sin()))
            .collect();
        let start = Instant::now();
        let (outline, _) = Mesh::<2>::polygon(&circle).unwrap();
        let outline_build = start.elapsed();
        assert!((outline.volume() - PI).abs() < 1e-8);
        println!(
            "torus 10^6 triangles: new {build:.2?}; {} distance queries {query:.2?} (max error {worst:.1e}); cube_meets_surface {cubes:.2?} \
             ({hits} hits); circle of 10^5 segments: polygon {outline_build:.2?}",
            points.len()
        );
    }
}
