//! Reading model files: STL (binary or ASCII) and Wavefront OBJ triangle surfaces, CSV outlines.
//!
//! Binary STL: an 80-byte header, a little-endian u32 triangle count n, then n records of 50 bytes (normal and
//! three vertices as 12 little-endian f32, a u16 attribute), 84 + 50·n bytes in all. ASCII STL: `solid`,
//! then `facet normal … outer loop vertex x y z ×3 endloop endfacet` blocks, `endsolid`. OBJ: `v x y z` and
//! `f i j k …` lines, 1-based indices, negative ones counted back from the last vertex defined.

use crate::particles::Vector;
use std::path::Path;

/// The triangles of an STL (binary or ASCII) or Wavefront OBJ file, as vertices and faces.
///
/// The format is chosen by content first: a file whose size is exactly 84 + 50·n (n from bytes 80..84) is
/// binary STL, else one beginning with "solid" ASCII STL; then by extension: `.obj` (any case) is OBJ, a `.stl`
/// a truncated binary STL. STL facet normals are ignored (the winding defines the
/// orientation); each STL triangle gets its own three vertices (merged by `Mesh::new`). OBJ polygons are
/// fan-triangulated; texture and normal indices (`i/j`, `i//k`, `i/j/k`) are ignored.
pub fn read_model(path: &Path) -> Result<(Vec<Vector<3>>, Vec<[usize; 3]>), String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read: {e}"))?;
    let extension = path.extension().map(|e| e.to_string_lossy().to_lowercase());
    let declared = (bytes.len() >= 84).then(|| u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64);
    let size_note = |n: u64| {
        format!(
            "header declares {n} triangles (84 + 50·{n} = {} bytes), the file has {} bytes",
            84 + 50 * n,
            bytes.len()
        )
    };
    if let Some(n) = declared.filter(|&n| 84 + 50 * n == bytes.len() as u64) {
        return read_binary_stl(&bytes[84..], n as usize);
    }
    if bytes.trim_ascii_start().starts_with(b"solid") {
        let hint = declared.map_or(String::new(), |n| format!(" (read as binary STL instead, the {})", size_note(n)));
        return read_ascii_stl(&bytes, &hint);
    }
    if extension.as_deref() == Some("obj") {
        return read_obj(&bytes);
    }
    match (extension.as_deref(), declared) {
        (Some("stl"), Some(n)) => Err(format!("truncated binary STL: {}", size_note(n))),
        (Some("stl"), None) => Err(format!(
            "truncated binary STL: the file has {} bytes, fewer than the 84 of the header and count",
            bytes.len()
        )),
        (Some(e), _) => Err(format!("not an STL or OBJ file (the extension is .{e})")),
        (None, _) => Err("not an STL or OBJ file (the file has no extension)".to_string()),
    }
}

/// The n 50-byte triangle records of a binary STL, each f32 converted exactly to f64.
fn read_binary_stl(records: &[u8], n: usize) -> Result<(Vec<Vector<3>>, Vec<[usize; 3]>), String> {
    if n == 0 {
        return Err("the binary STL has no triangles".to_string());
    }
    let mut vertices = Vec::with_capacity(3 * n);
    for (t, record) in records.chunks_exact(50).enumerate() {
        let value = |i: usize| {
            f64::from(f32::from_le_bytes([
                record[4 * i],
                record[4 * i + 1],
                record[4 * i + 2],
                record[4 * i + 3],
            ]))
        };
        for corner in 0..3 {
            let x = Vector::<3>::from_fn(|k, _| value(3 + 3 * corner + k));
            if !x.iter().all(|c| c.is_finite()) {
                return Err(format!(
                    "triangle {t} of the binary STL has a non-finite coordinate ({}, {}, {})",
                    x[0], x[1], x[2]
                ));
            }
            vertices.push(x);
        }
    }
    Ok((vertices, (0..n).map(|t| [3 * t, 3 * t + 1, 3 * t + 2]).collect()))
}

/// The `vertex x y z` triples of each `facet … endfacet` of an ASCII STL; other lines are skipped. `hint` is
/// added to the errors that suggest the file is really binary.
fn read_ascii_stl(bytes: &[u8], hint: &str) -> Result<(Vec<Vector<3>>, Vec<[usize; 3]>), String> {
    let text = std::str::from_utf8(bytes).map_err(|e| {
        format!(
            "the file begins with \"solid\" but is not ASCII STL: byte {} is not text{hint}",
            e.valid_up_to()
        )
    })?;
    let mut vertices = Vec::new();
    let mut facet: Option<(usize, Vec<Vector<3>>)> = None;
    for (i, line) in text.lines().enumerate() {
        let n = i + 1;
        let mut words = line.split_ascii_whitespace();
        let Some(word) = words.next() else { continue };
        if word.eq_ignore_ascii_case("facet") {
            if let Some((start, _)) = facet {
                return Err(format!(
                    "line {n}: a facet begins inside the facet of line {start} (no \"endfacet\")"
                ));
            }
            facet = Some((n, Vec::new()));
        } else if word.eq_ignore_ascii_case("vertex") {
            let Some((_, corners)) = facet.as_mut() else {
                return Err(format!("line {n}: \"vertex\" outside a facet"));
            };
            let values = words.map(|w| number(w, n)).collect::<Result<Vec<f64>, String>>()?;
            if values.len() != 3 {
                return Err(format!("line {n}: a vertex needs 3 coordinates, found {}", values.len()));
            }
            corners.push(Vector::<3>::new(values[0], values[1], values[2]));
        } else if word.eq_ignore_ascii_case("endfacet") {
            let Some((start, corners)) = facet.take() else {
                return Err(format!("line {n}: \"endfacet\" outside a facet"));
            };
            if corners.len() != 3 {
                return Err(format!(
                    "line {start}: the facet has {} vertices, a triangle needs 3",
                    corners.len()
                ));
            }
            vertices.extend(corners);
        }
    }
    if let Some((start, _)) = facet {
        return Err(format!("line {start}: the facet is not closed by \"endfacet\""));
    }
    if vertices.is_empty() {
        return Err(format!("the ASCII STL has no facets{hint}"));
    }
    let faces = (0..vertices.len() / 3).map(|t| [3 * t, 3 * t + 1, 3 * t + 2]).collect();
    Ok((vertices, faces))
}

/// The `v` and `f` lines of an OBJ file (after `#` comments are cut); other statements are skipped. A face's
/// vertex index i (the part before any `/`) is 1-based, or for i < 0 relative: vertex count so far + i.
fn read_obj(bytes: &[u8]) -> Result<(Vec<Vector<3>>, Vec<[usize; 3]>), String> {
    let text = std::str::from_utf8(bytes).map_err(|e| format!("the OBJ file is not text: byte {} is not UTF-8", e.valid_up_to()))?;
    let (mut vertices, mut faces) = (Vec::new(), Vec::new());
    for (i, line) in text.lines().enumerate() {
        let n = i + 1;
        let mut words = line.split('#').next().unwrap_or_default().split_ascii_whitespace();
        match words.next() {
            Some("v") => {
                let values = words.take(3).map(|w| number(w, n)).collect::<Result<Vec<f64>, String>>()?;
                if values.len() != 3 {
                    return Err(format!("line {n}: a vertex needs 3 coordinates, found {}", values.len()));
                }
                vertices.push(Vector::<3>::new(values[0], values[1], values[2]));
            }
            Some("f") => {
                let count = vertices.len() as i64;
                let corners = words
                    .map(|w| {
                        let text = w.split('/').next().unwrap_or_default();
                        let index: i64 = text
                            .parse()
                            .map_err(|_| format!("line {n}: cannot read the vertex index \"{w}\""))?;
                        let resolved = if index > 0 { index - 1 } else { count + index };
                        if index == 0 || !(0..count).contains(&resolved) {
                            return Err(format!(
                                "line {n}: vertex index {index} is out of range ({count} vertices defined so far)"
                            ));
                        }
                        Ok(resolved as usize)
                    })
                    .collect::<Result<Vec<usize>, String>>()?;
                if corners.len() < 3 {
                    return Err(format!("line {n}: a face needs at least 3 vertices, found {}", corners.len()));
                }
                faces.extend((1..corners.len() - 1).map(|k| [corners[0], corners[k], corners[k + 1]]));
            }
            _ => {}
        }
    }
    if faces.is_empty() {
        return Err("the OBJ file has no faces".to_string());
    }
    Ok((vertices, faces))
}

/// The points of a 2D outline from a CSV file of `x,y` rows: commas with optional spaces, `#` comments (to
/// the end of a line) and blank lines skipped, the first row may be a header (skipped if none of its fields
/// reads as a number). At least 3 points.
pub fn read_outline(path: &Path) -> Result<Vec<Vector<2>>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read: {e}"))?;
    let mut points = Vec::new();
    let mut first = true;
    for (i, line) in text.lines().enumerate() {
        let n = i + 1;
        let row = line.split('#').next().unwrap_or_default().trim();
        if row.is_empty() {
            continue;
        }
        let fields: Vec<&str> = row.split(',').map(str::trim).collect();
        let header = first && fields.iter().all(|f| f.parse::<f64>().is_err());
        first = false;
        if header {
            continue;
        }
        if fields.len() != 2 {
            return Err(format!("line {n}: expected 2 values x,y, found {}", fields.len()));
        }
        points.push(Vector::<2>::new(number(fields[0], n)?, number(fields[1], n)?));
    }
    if points.len() < 3 {
        return Err(format!("an outline needs at least 3 points, the file has {}", points.len()));
    }
    Ok(points)
}

/// Parses a finite coordinate on line `line`.
fn number(word: &str, line: usize) -> Result<f64, String> {
    match word.parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(x),
        Ok(_) => Err(format!("line {line}: the coordinate {word} is not finite")),
        Err(e) => Err(format!("line {line}: cannot read the coordinate \"{word}\" ({e})")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::mesh::Mesh;
    use crate::scene::mesh::tests::box_model;
    use std::path::PathBuf;

    /// A file in the temporary directory, unique to this process, removed when dropped.
    struct Temp(PathBuf);

    impl Temp {
        fn new(name: &str, contents: &[u8]) -> Temp {
            let path = std::env::temp_dir().join(format!("meshlab-{}-{name}", std::process::id()));
            std::fs::write(&path, contents).unwrap();
            Temp(path)
        }
    }

    impl Drop for Temp {
        fn drop(&mut self) {
            let _ = std::fs::remove_file(&self.0);
        }
    }

    fn binary_stl(header: &[u8], vertices: &[Vector<3>], faces: &[[usize; 3]]) -> Vec<u8> {
        let mut bytes = header.to_vec();
        bytes.resize(80, b' ');
        bytes.extend((faces.len() as u32).to_le_bytes());
        for face in faces {
            bytes.extend([0f32; 3].iter().flat_map(|c| c.to_le_bytes()));
            bytes.extend(
                face.iter()
                    .flat_map(|&v| vertices[v].iter().flat_map(|&c| (c as f32).to_le_bytes())),
            );
            bytes.extend([0u8; 2]);
        }
        bytes
    }

    fn ascii_stl(vertices: &[Vector<3>], faces: &[[usize; 3]]) -> String {
        let mut text = String::from("solid box\n");
        for face in faces {
            // deliberately wrong normals: the winding decides
            text += "  facet normal 0 0 1\n    outer loop\n";
            for &v in face {
                text += &format!("      vertex {:e} {} {}\n", vertices[v][0], vertices[v][1], vertices[v][2]);
            }
            text += "    endloop\n  endfacet\n";
        }
        text + "endsolid box\n"
    }

    fn check_box(model: (Vec<Vector<3>>, Vec<[usize; 3]>), volume: f64) {
        let (mesh, warnings) = Mesh::new(model.0, model.1).unwrap();
        assert!(warnings.is_empty());
        assert_eq!((mesh.vertices().len(), mesh.faces().len(), mesh.volume()), (8, 12, volume));
    }

    #[test]
    fn binary_stl_round_trip() {
        let (v, f) = box_model([0.5, -1.0, 0.0], [1.25, 1.0, 0.75]);
        // a header beginning with "solid" does not make an exact-size file ASCII
        let file = Temp::new("box.stl", &binary_stl(b"solid but binary", &v, &f));
        let (vertices, faces) = read_model(&file.0).unwrap();
        assert_eq!((vertices.len(), faces[11]), (36, [33, 34, 35]));
        assert_eq!(vertices[..3], [v[0], v[2], v[1]]);
        check_box((vertices, faces), 0.75 * 2.0 * 0.75);
        // f32 values widen exactly
        let (mut v, f) = box_model([0.0; 3], [1.0; 3]);
        v[7].x = 0.1;
        let file = Temp::new("tenth.STL", &binary_stl(b"", &v, &f));
        let (vertices, _) = read_model(&file.0).unwrap();
        assert!(vertices.iter().any(|x| x[0] == f64::from(0.1f32)));
    }

    #[test]
    fn ascii_stl_round_trip() {
        let (v, f) = box_model([0.5, -1.0, 0.0], [1.25, 1.0, 0.75]);
        let file = Temp::new("ascii.stl", ascii_stl(&v, &f).as_bytes());
        let (vertices, faces) = read_model(&file.0).unwrap();
        assert_eq!(vertices.len(), 36);
        check_box((vertices, faces), 0.75 * 2.0 * 0.75);
        // with no extension at all, the content decides
        let file = Temp::new("ascii", ascii_stl(&v, &f).replace("vertex 1.25e0", "vertex 1.2.5").as_bytes());
        assert_eq!(
            read_model(&file.0).err().unwrap(),
            "line 6: cannot read the coordinate \"1.2.5\" (invalid float literal)"
        );
        let file = Temp::new(
            "four.stl",
            ascii_stl(&v, &f[..1]).replace("endloop", "vertex 0 0 0\nendloop").as_bytes(),
        );
        assert_eq!(
            read_model(&file.0).err().unwrap(),
            "line 2: the facet has 4 vertices, a triangle needs 3"
        );
        let file = Temp::new("empty.stl", b"solid nothing\nendsolid nothing\n");
        assert_eq!(read_model(&file.0).err().unwrap(), "the ASCII STL has no facets");
    }

    #[test]
    fn obj_round_trip() {
        let (v, _) = box_model([0.0; 3], [2.0; 3]);
        let mut text = String::from("# a box\no box\n");
        for x in &v {
            text += &format!("v {} {} {}\n", x[0], x[1], x[2]);
        }
        text += "vn 0 0 1\nvt 0 0\n";
        text += "f 1 3 4 2\nf 5/1 6/1 8/1 7/1\nf 1//1 2//1 6//1 5//1\nf 3/1/1 7/1/1 8/1/1 4/1/1\nf -8 -4 -2 -6 # x−\nf 2 4 8\nf 2 8 6\n";
        let file = Temp::new("box.OBJ", text.as_bytes());
        let (vertices, faces) = read_model(&file.0).unwrap();
        assert_eq!((vertices.len(), faces.len()), (8, 12));
        assert_eq!(faces[8], [0, 4, 6]);
        check_box((vertices, faces), 8.0);
        let file = Temp::new("bad.obj", (text.clone() + "f 1 2 9\n").as_bytes());
        assert_eq!(
            read_model(&file.0).err().unwrap(),
            "line 20: vertex index 9 is out of range (8 vertices defined so far)"
        );
        let file = Temp::new("zero.obj", (text.clone() + "f 1 0 2\n").as_bytes());
        assert_eq!(
            read_model(&file.0).err().unwrap(),
            "line 20: vertex index 0 is out of range (8 vertices defined so far)"
        );
        let file = Temp::new("line.obj", (text + "f 1 2\n").as_bytes());
        assert_eq!(
            read_model(&file.0).err().unwrap(),
            "line 20: a face needs at least 3 vertices, found 2"
        );
        let file = Temp::new("nofaces.obj", b"v 0 0 0\n");
        assert_eq!(read_model(&file.0).err().unwrap(), "the OBJ file has no faces");
    }

    #[test]
    fn unreadable_models() {
        let (v, f) = box_model([0.0; 3], [1.0; 3]);
        let bytes = binary_stl(b"", &v, &f);
        let file = Temp::new("cut.stl", &bytes[..bytes.len() - 10]);
        assert_eq!(
            read_model(&file.0).err().unwrap(),
            "truncated binary STL: header declares 12 triangles (84 + 50·12 = 684 bytes), the file has 674 bytes"
        );
        let file = Temp::new("short.stl", &bytes[..40]);
        assert_eq!(
            read_model(&file.0).err().unwrap(),
            "truncated binary STL: the file has 40 bytes, fewer than the 84 of the header and count"
        );
        let file = Temp::new("cut-solid.stl", &binary_stl(b"solid", &v, &f)[..600]);
        let e = read_model(&file.0).err().unwrap();
        assert!(e.starts_with("the file begins with \"solid\" but is not ASCII STL: byte "), "{e}");
        assert!(e.ends_with(" is not text (read as binary STL instead, the header declares 12 triangles (84 + 50·12 = 684 bytes), the file has 600 bytes)"), "{e}");
        let file = Temp::new("none.stl", &binary_stl(b"", &v, &[]));
        assert_eq!(read_model(&file.0).err().unwrap(), "the binary STL has no triangles");
        let file = Temp::new("model.xyz", b"1 2 3\n");
        assert_eq!(read_model(&file.0).err().unwrap(), "not an STL or OBJ file (the extension is .xyz)");
        let missing = std::env::temp_dir().join("meshlab-no-such-file.stl");
        assert!(read_model(&missing).err().unwrap().starts_with("cannot read: "));
    }

    #[test]
    fn outlines() {
        let file = Temp::new("outline.csv", b"# a unit square\nx, y\n0,0\n1 , 0 # corner\n\n1,1\n0,1\n");
        let points = read_outline(&file.0).unwrap();
        assert_eq!(
            points,
            [
                Vector::<2>::new(0.0, 0.0),
                Vector::<2>::new(1.0, 0.0),
                Vector::<2>::new(1.0, 1.0),
                Vector::<2>::new(0.0, 1.0)
            ]
        );
        assert_eq!(Mesh::<2>::polygon(&points).unwrap().0.volume(), 1.0);
        let file = Temp::new("bad.csv", b"x,y\n0,0\n1,0,2\n");
        assert_eq!(read_outline(&file.0).err().unwrap(), "line 3: expected 2 values x,y, found 3");
        let file = Temp::new("typo.csv", b"0,0\n1,O\n");
        assert_eq!(
            read_outline(&file.0).err().unwrap(),
            "line 2: cannot read the coordinate \"O\" (invalid float literal)"
        );
        let file = Temp::new("two.csv", b"0,0\n1,0\n");
        assert_eq!(
            read_outline(&file.0).err().unwrap(),
            "an outline needs at least 3 points, the file has 2"
        );
    }
}
