//! Models in scenes: meshes and polygons fill and wall as the primitives they copy, and every
//! fault of a model file is refused with the file, the key and the fault.

mod common;

use sph_core::{AnySimulation, Case, Error};

/// The folder of the test models (`scripts/make_models.py`).
fn models() -> String {
    format!("{}/../../tests/models", env!("CARGO_MANIFEST_DIR"))
}

/// A folder of its own under the temporary directory, holding a copy of the test models.
fn scratch() -> std::path::PathBuf {
    static COUNT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = COUNT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("sph_geometry_{}_{n}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for entry in std::fs::read_dir(models()).unwrap() {
        let path = entry.unwrap().path();
        std::fs::copy(&path, dir.join(path.file_name().unwrap())).unwrap();
    }
    dir
}

/// The case of TOML text read from a file beside copies of the test models (which its model
/// files name relative to it), and the scene built from it.
fn read_beside_models(text: &str) -> sph_core::Result<(Case, AnySimulation)> {
    let dir = scratch();
    let path = dir.join("case.toml");
    std::fs::write(&path, text).unwrap();
    let built = Case::from_file(&path, &[]).and_then(|c| AnySimulation::new(&c, "test").map(|s| (c, s)));
    std::fs::remove_dir_all(&dir).unwrap();
    built
}

/// The case of TOML text whose model files are relative to the test models' folder.
fn case_in_models(text: &str) -> Case {
    let mut case = Case::from_toml(text, &[]).unwrap();
    case.dir = Some(models().into());
    case
}

/// The fields of the scene a case builds.
fn built(case: &Case) -> sph_core::Fields {
    AnySimulation::new(case, "test").unwrap().fields()
}

/// The polygon of a box's corners, counter-clockwise or not.
fn square(lo: [f64; 2], hi: [f64; 2], clockwise: bool) -> String {
    let mut v = vec![[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]];
    if clockwise {
        v.reverse();
    }
    format!("{v:?}")
}

/// A case file of `cases/` as a table, so that its tables can be rewritten.
fn table(file: &str) -> toml::Table {
    std::fs::read_to_string(format!("{}/../../cases/{file}", env!("CARGO_MANIFEST_DIR")))
        .unwrap()
        .parse()
        .unwrap()
}

/// Replaces the box of table `path` (dotted) by a polygon of its corners.
fn as_polygon(t: &mut toml::Table, path: &str, clockwise: bool) {
    let mut at = &mut *t;
    for key in path.split('.') {
        at = at.get_mut(key).and_then(|v| v.as_table_mut()).unwrap();
    }
    let corner = |key: &str, at: &toml::Table| -> [f64; 2] {
        let v = at[key].as_array().unwrap();
        [v[0].as_float().unwrap(), v[1].as_float().unwrap()]
    };
    let (lo, hi) = (corner("min", at), corner("max", at));
    at.remove("min");
    at.remove("max");
    at.remove("faces");
    at.insert("shape".into(), "polygon".into());
    at.insert("vertices".into(), square(lo, hi, clockwise).parse::<toml::Value>().unwrap());
}

/// The state checksum after `steps` steps, and the steps taken.
fn checksum_after(case: &Case, steps: u64) -> (u64, String) {
    let mut sim = AnySimulation::new(case, "test").unwrap();
    sim.run(f64::INFINITY, Some(steps), |_| true);
    (sim.steps(), sim.summary().state_checksum)
}

#[test]
fn a_polygon_box_fills_walls_and_runs_as_the_box_it_copies() {
    // the dam break in a tank closed at the top (a polygon has walls all round), coarse
    let mut t = table("dam_break.toml");
    let o: Vec<(String, String)> = [("particles.spacing", "0.005715"), ("domain.max", "[0.3429, 0.2286]")]
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    t["boundaries"]["tank"].as_table_mut().unwrap().remove("faces");
    // Martin & Moyce's reference follows a column that is a box
    t.remove("reference");
    let boxes = Case::from_toml(&t.to_string(), &o).unwrap();
    as_polygon(&mut t, "blocks.column", true);
    as_polygon(&mut t, "boundaries.tank", false);
    let polygons = Case::from_toml(&t.to_string(), &o).unwrap();
    let (a, b) = (built(&boxes), built(&polygons));
    assert!(a.kind.iter().filter(|k| **k == 0).count() == 200 && a.kind.contains(&1));
    assert_eq!(a.kind, b.kind);
    assert_eq!(a.positions, b.positions, "the same particles in the same order");
    assert_eq!(a.density, b.density, "the same initial pressures");
    let (x, y) = (checksum_after(&boxes, 100), checksum_after(&polygons, 100));
    assert_eq!(x.0, 100);
    assert_eq!(x, y, "the same state after 100 steps");
}

/// A 3D scene: a block, an obstacle and a closed tank, each a box or the unit cube's mesh
/// scaled and moved onto it.
fn scene_3d(mesh: bool) -> Case {
    let shape = |lo: [f64; 3], hi: [f64; 3]| {
        if mesh {
            let size: Vec<f64> = (0..3).map(|k| hi[k] - lo[k]).collect();
            format!("shape = \"mesh\"\nfile = \"box.stl\"\nscale = {size:?}\ntranslate = {lo:?}")
        } else {
            format!("shape = \"box\"\nmin = {lo:?}\nmax = {hi:?}")
        }
    };
    case_in_models(&format!(
        "dimension = 3\n[fluid]\ndensity = 1000.0\nmax_speed = 1.0\n[particles]\nspacing = 0.02\n\
         [domain]\nmin = [0.0, 0.0, 0.0]\nmax = [0.4, 0.3, 0.3]\n\
         [blocks.water]\n{}\npressure = \"hydrostatic\"\n\
         [boundaries.tank]\n{}\n[boundaries.rock]\n{}\nsolid = true\n\
         [forces]\ngravity = [0.0, 0.0, -9.81]\n[walls]\nmodel = \"fixed_particles\"\n[time]\nt_end = 0.01\n",
        shape([0.0, 0.0, 0.0], [0.2, 0.3, 0.2]),
        shape([0.0, 0.0, 0.0], [0.4, 0.3, 0.3]),
        shape([0.1, 0.1, 0.0], [0.16, 0.2, 0.1]),
    ))
}

#[test]
fn a_mesh_box_fills_and_walls_as_the_box_it_copies_in_3d() {
    let (a, b) = (built(&scene_3d(false)), built(&scene_3d(true)));
    let fluid = a.kind.iter().filter(|k| **k == 0).count();
    // the block's 10 × 15 × 10 less the rock's 3 × 5 × 5
    assert_eq!(fluid, 1500 - 75);
    assert_eq!(a.kind, b.kind);
    assert_eq!(a.positions, b.positions, "the same particles in the same order");
    assert_eq!(a.density, b.density, "the same initial pressures");
}

#[test]
fn an_icosphere_fills_as_a_sphere_within_its_faceting() {
    let block = |shape: &str| {
        case_in_models(&format!(
            "dimension = 3\n[fluid]\ndensity = 1000.0\nmax_speed = 1.0\n[particles]\nspacing = 0.01\n\
             [domain]\nmin = [0.0, 0.0, 0.0]\nmax = [0.4, 0.4, 0.4]\n[blocks.drop]\n{shape}\n[time]\nt_end = 0.01\n"
        ))
    };
    let points = |c: &Case| -> Vec<Vec<f64>> { built(c).positions.chunks(3).map(<[f64]>::to_vec).collect() };
    let sphere = points(&block("shape = \"sphere\"\ncentre = [0.2, 0.2, 0.2]\nradius = 0.15"));
    let mesh = points(&block(
        "shape = \"mesh\"\nfile = \"icosphere.stl\"\nscale = 0.15\ntranslate = [0.2, 0.2, 0.2]",
    ));
    // the icosphere is inscribed in the sphere, its faces' centres no nearer the centre than
    // 0.99886 R: the mesh holds the sphere's points but those of that shell
    let radius = |x: &[f64]| x.iter().map(|c| (c - 0.2).powi(2)).sum::<f64>().sqrt();
    let mut missing = 0;
    let mut j = 0;
    for x in &sphere {
        if mesh.get(j) == Some(x) {
            j += 1;
        } else {
            missing += 1;
            assert!(radius(x) > 0.99886 * 0.15, "{x:?} at r = {} lies inside the icosphere", radius(x));
        }
    }
    assert_eq!(j, mesh.len(), "every point of the mesh is the sphere's");
    // (14328 points for the sphere, 14040 for the mesh: the lattice has 288 points at
    // r = 0.99944 R, (i + ½)² + (j + ½)² + (k + ½)² = 224.75 spacings²)
    assert!(missing < sphere.len() / 40, "{missing} of {}", sphere.len());
}

/// The error of a case whose obstacle `rock` is `table`.
fn refused(table: &str) -> String {
    let text = format!(
        "dimension = 3\n[fluid]\ndensity = 1000.0\nmax_speed = 1.0\n[particles]\nspacing = 0.05\n\
         [domain]\nmin = [0.0, 0.0, 0.0]\nmax = [2.0, 2.0, 2.0]\n[blocks.water]\nshape = \"box\"\nmin = [0.0, 0.0, 0.0]\nmax = [0.5, 0.5, 0.5]\n\
         [boundaries.rock]\n{table}\nsolid = true\n[time]\nt_end = 0.01\n"
    );
    match read_beside_models(&text) {
        Err(e @ Error::Invalid { .. }) => e.to_string(),
        other => panic!("{table}: {:?}", other.map(|_| ())),
    }
}

#[test]
fn every_fault_of_a_model_is_refused_with_its_file_key_and_fault() {
    let mesh = |file: &str, more: &str| refused(&format!("shape = \"mesh\"\nfile = \"{file}\"\n{more}"));
    let placed = "translate = [1.0, 1.0, 1.0]";
    let cases = [
        (
            mesh("open.stl", placed),
            vec!["boundaries.rock.file", "open.stl", "open surface: 3 boundary edges"],
        ),
        (
            mesh("flipped.stl", placed),
            vec!["boundaries.rock.file", "flipped.stl", "inconsistent normals"],
        ),
        (mesh("inverted.stl", placed), vec!["boundaries.rock.file", "inverted normals"]),
        (mesh("truncated.stl", placed), vec!["boundaries.rock.file", "truncated binary STL"]),
        (
            mesh("box_mm.stl", placed),
            vec!["boundaries.rock.file", "box_mm.stl", "scale = 0.001"],
        ),
        (
            mesh("missing.stl", placed),
            vec!["boundaries.rock.file", "missing.stl", "cannot read"],
        ),
        (mesh("bowtie.csv", placed), vec!["boundaries.rock.file", "not an STL or OBJ file"]),
        (
            mesh("box.stl", "scale = 0.1\ntranslate = [5.0, 1.0, 1.0]"),
            vec!["boundaries.rock.file", "wholly outside the domain"],
        ),
    ];
    for (message, parts) in &cases {
        for part in parts {
            assert!(message.contains(part), "`{part}` not in: {message}");
        }
    }
    // a self-crossing outline, in 2D
    let text = "dimension = 2\n[fluid]\ndensity = 1000.0\nmax_speed = 1.0\n[particles]\nspacing = 0.05\n\
                [domain]\nmin = [0.0, 0.0]\nmax = [2.0, 2.0]\n[blocks.water]\nshape = \"polygon\"\nfile = \"bowtie.csv\"\n[time]\nt_end = 0.01\n";
    let error = read_beside_models(text).map(drop).unwrap_err().to_string();
    assert!(error.contains("blocks.water.file") && error.contains("crosses itself"), "{error}");
}

#[test]
fn a_degenerate_triangle_is_dropped_with_a_warning_and_the_model_still_builds() {
    let (_, sim) = read_beside_models(
        "dimension = 3\n[fluid]\ndensity = 1000.0\nmax_speed = 1.0\n[particles]\nspacing = 0.05\n\
         [domain]\nmin = [0.0, 0.0, 0.0]\nmax = [2.0, 2.0, 2.0]\n[blocks.water]\nshape = \"mesh\"\nfile = \"degenerate.stl\"\n[time]\nt_end = 0.01\n",
    )
    .unwrap();
    let warnings = sim.summary().warnings;
    assert!(
        warnings.iter().any(|w| w.contains("blocks.water.file") && w.contains("degenerate")),
        "{warnings:?}"
    );
    assert_eq!(sim.fields().kind.len(), 20 * 20 * 20);
}

/// The unit sphere as an icosahedron whose triangles are split in four `levels` times
/// ([`sph_core::scene::mesh::icosphere`]), as the bytes of a binary STL file.
fn icosphere_stl(levels: usize) -> Vec<u8> {
    let (vertices, faces) = sph_core::scene::mesh::icosphere(1.0, levels);
    let mut out = vec![0u8; 80];
    out.extend((faces.len() as u32).to_le_bytes());
    for f in &faces {
        out.extend([0f32; 3].iter().flat_map(|x| x.to_le_bytes()));
        out.extend(
            f.iter()
                .flat_map(|&i| vertices[i].iter().flat_map(|x| (*x as f32).to_le_bytes()).collect::<Vec<_>>()),
        );
        out.extend([0u8; 2]);
    }
    out
}

/// Run with `cargo test -p sph-core --test geometry --release -- --ignored --nocapture` (and
/// `RAYON_NUM_THREADS=1` for one thread): the time to read, check, fill and wall a model of
/// 1.3 million triangles at about a million particles.
#[test]
#[ignore]
fn building_a_model_of_a_million_triangles_at_a_million_particles() {
    let dir = scratch();
    let file = dir.join("sphere.stl");
    std::fs::write(&file, icosphere_stl(8)).unwrap();
    let text = format!(
        "dimension = 3\n[fluid]\ndensity = 1000.0\nmax_speed = 1.0\n[particles]\nspacing = 0.016\n\
         [domain]\nmin = [-1.1, -1.1, -1.1]\nmax = [1.1, 1.1, 1.1]\n\
         [blocks.drop]\nshape = \"mesh\"\nfile = {file:?}\n[boundaries.shell]\nshape = \"mesh\"\nfile = {file:?}\n\
         [time]\nt_end = 0.01\n"
    );
    let case = Case::from_toml(&text, &[]).unwrap();
    let start = std::time::Instant::now();
    let sim = AnySimulation::new(&case, "test").unwrap();
    let seconds = start.elapsed().as_secs_f64();
    let kinds = sim.fields().kind;
    let fluid = kinds.iter().filter(|k| **k == 0).count();
    println!(
        "1 310 720 triangles: {fluid} fluid and {} wall particles built in {seconds:.2} s on {} threads",
        kinds.len() - fluid,
        rayon::current_num_threads()
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
