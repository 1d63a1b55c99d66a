//! HDF5 snapshots and their XDMF description, written by `sph run` and read back.
#![cfg(feature = "hdf5")]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use hdf5_metno as hdf5;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sph-snapshot-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// `sph run` on a coarse Poiseuille case (192 particles, dt ≈ 3e-3 s) with extra overrides.
fn sph(out: &Path, extra: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_sph"));
    c.current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."));
    c.args(["run", "cases/poiseuille.toml", "--quiet", "--set", "particles.spacing=0.1"]);
    c.args(["--set", "time.t_end=0.5", "--set", "reference.times=[0.5]", "--out"])
        .arg(out);
    for e in extra {
        c.args(["--set", e]);
    }
    c
}

fn run(out: &Path, extra: &[&str]) -> Output {
    let o = sph(out, extra).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    o
}

fn summary(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

fn steps(file: &hdf5::File) -> Vec<hdf5::Group> {
    let n = file.member_names().unwrap().iter().filter(|m| m.starts_with("Step#")).count();
    (0..n).map(|i| file.group(&format!("Step#{i}")).unwrap()).collect()
}

fn scalar<T: hdf5::H5Type>(g: &hdf5::Group, name: &str) -> T {
    g.attr(name).unwrap().read_scalar().unwrap()
}

fn column(g: &hdf5::Group, name: &str) -> Vec<f64> {
    g.dataset(name).unwrap().read_raw().unwrap()
}

#[test]
fn snapshots_hold_the_fields_at_each_interval_and_the_final_state() {
    let out = tmp("series");
    run(&out, &["output.snapshot_interval=0.1", "averaging.t_start=0.25"]);
    let file = hdf5::File::open(out.join("snapshots.h5")).unwrap();
    let steps = steps(&file);
    assert_eq!(steps.len(), 6, "t = 0, 0.1, …, 0.5");
    let times: Vec<f64> = steps.iter().map(|g| scalar(g, "TimeValue")).collect();
    assert_eq!(times[0], 0.0);
    for (k, t) in times.iter().enumerate().skip(1) {
        // the first step at or after k × 0.1, not later than one step (dt < 4e-3) past it
        assert!(*t >= 0.1 * k as f64 - 1e-12 && *t < 0.1 * k as f64 + 4e-3, "{times:?}");
    }
    assert_eq!(*times.last().unwrap(), 0.5);
    let s = summary(&out);
    assert_eq!(scalar::<u64>(steps.last().unwrap(), "steps"), s["steps"].as_u64().unwrap());
    let n = 192;
    for g in &steps {
        let mut names = g.member_names().unwrap();
        names.sort();
        assert_eq!(names, ["kind", "mass", "p", "rho", "vx", "vy", "x", "y"]);
        for name in &names {
            assert_eq!(g.dataset(name).unwrap().shape(), [n], "{name}");
        }
        let kind: Vec<u8> = g.dataset("kind").unwrap().read_raw().unwrap();
        assert_eq!(kind.iter().filter(|&&k| k == 0).count(), 120);
        assert_eq!(kind.iter().filter(|&&k| k == 1).count(), 72);
    }
    // the final step is the final state of particles.csv, fluid and wall in the same order
    let last = steps.last().unwrap();
    let csv = std::fs::read_to_string(out.join("particles.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    assert_eq!(header, ["x", "y", "vx", "vy", "rho", "p", "kind"]);
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), n);
    for (j, name) in header.iter().enumerate().take(6) {
        let h5 = column(last, name);
        for (row, v) in rows.iter().zip(&h5) {
            assert!((row[j] - v).abs() <= 1e-8 * v.abs().max(1e-3), "{name}: {} vs {v}", row[j]);
        }
    }
    // the case as run is in the file
    let case: hdf5::types::VarLenUnicode = file.attr("case").unwrap().read_scalar().unwrap();
    assert!(case.as_str().contains("snapshot_interval = 0.1") && case.as_str().contains("spacing = 0.1"));
    // the background grid: 12 × 10 cells of 0.1 from the lower corner of the domain
    let grid = file.group("grid").unwrap();
    let dims: Vec<u64> = grid.attr("dims").unwrap().read_raw().unwrap();
    let spacing: Vec<f64> = grid.attr("spacing").unwrap().read_raw().unwrap();
    let origin: Vec<f64> = grid.attr("origin").unwrap().read_raw().unwrap();
    assert_eq!(dims, [12, 10]);
    assert!(origin.iter().all(|o| o.abs() < 1e-12), "{origin:?}");
    assert!(spacing.iter().all(|&s| (s - 0.1).abs() < 1e-12));
    for group in ["space", "time"] {
        let g = grid.group(group).unwrap();
        assert_eq!(g.dataset("vx").unwrap().shape(), [10, 12]);
        let count = column(&g, "count");
        let rho = column(&g, "rho");
        assert!(
            (count.iter().sum::<f64>() - 120.0).abs() < 1e-9,
            "{group}: every fluid particle in a cell"
        );
        for (c, r) in count.iter().zip(&rho) {
            assert!(*c == 0.0 || (r / 1000.0 - 1.0).abs() < 0.01, "{group}: rho {r}");
        }
        // the flow goes along +x in the middle of the channel
        let vx = column(&g, "vx");
        assert!(vx[5 * 12 + 3] > 0.0);
    }
}

/// Parses `out/snapshots.xmf`, checks that each HDF DataItem names a dataset of
/// `out/snapshots.h5` with the stated dimensions and precision, and calls `check` with the
/// document and the number of such items.
fn check_xdmf(out: &Path, check: impl Fn(&roxmltree::Document, &hdf5::File, usize)) {
    let file = hdf5::File::open(out.join("snapshots.h5")).unwrap();
    let text = std::fs::read_to_string(out.join("snapshots.xmf")).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    let mut heavy = 0;
    for item in doc.descendants().filter(|n| n.has_tag_name("DataItem")) {
        let dims: Vec<usize> = item
            .attribute("Dimensions")
            .unwrap()
            .split(' ')
            .map(|d| d.parse().unwrap())
            .collect();
        if item.attribute("Format") != Some("HDF") {
            assert_eq!(item.text().unwrap().split(' ').count(), dims[0]);
            continue;
        }
        heavy += 1;
        let (name, path) = item.text().unwrap().split_once(':').unwrap();
        assert_eq!(name, "snapshots.h5");
        let ds = file.dataset(path).unwrap_or_else(|e| panic!("{path}: {e}"));
        assert_eq!(ds.shape(), dims, "{path}");
        let precision: usize = item.attribute("Precision").unwrap().parse().unwrap();
        assert_eq!(ds.dtype().unwrap().size(), precision, "{path}");
    }
    let collection = doc
        .descendants()
        .find(|n| n.attribute("CollectionType") == Some("Temporal"))
        .unwrap();
    let grids: Vec<_> = collection.children().filter(|n| n.has_tag_name("Grid")).collect();
    assert_eq!(grids.len(), steps(&file).len());
    for (k, g) in grids.iter().enumerate() {
        assert_eq!(g.attribute("Name"), Some(format!("Step#{k}").as_str()));
        let time = g.children().find(|n| n.has_tag_name("Time")).unwrap();
        let t: f64 = time.attribute("Value").unwrap().parse().unwrap();
        assert_eq!(t, scalar::<f64>(&file.group(&format!("Step#{k}")).unwrap(), "TimeValue"));
    }
    check(&doc, &file, heavy);
}

/// The attribute `name` of the first element with tag `tag` under the grid named `grid`.
fn attribute<'a>(doc: &'a roxmltree::Document, grid: &str, tag: &str, name: &str) -> &'a str {
    let g = doc.descendants().find(|n| n.attribute("Name") == Some(grid)).unwrap();
    g.children().find(|n| n.has_tag_name(tag)).unwrap().attribute(name).unwrap()
}

#[test]
fn xdmf_points_at_datasets_that_exist_with_the_stated_dimensions() {
    let out = tmp("xdmf");
    run(
        &out,
        &[
            "output.snapshot_interval=0.2",
            "output.fields=[\"rho\", \"kind\"]",
            "averaging.t_start=0.25",
        ],
    );
    check_xdmf(&out, |doc, file, heavy| {
        assert_eq!(steps(file).len(), 4, "t = 0, 0.2, 0.4, 0.5");
        // x, y, rho, kind per step; vx, vy, rho, p, count for the grid's space and time averages
        assert_eq!(heavy, 4 * 4 + 2 * 5);
        assert_eq!(attribute(doc, "Step#2", "Geometry", "GeometryType"), "X_Y");
        assert_eq!(attribute(doc, "background_grid", "Topology", "TopologyType"), "2DCoRectMesh");
        assert_eq!(
            attribute(doc, "background_grid", "Topology", "Dimensions"),
            "11 13",
            "nodes, y then x"
        );
    });
}

#[test]
fn a_3d_run_has_z_and_a_3d_mesh() {
    let out = tmp("xdmf-3d");
    let mut c = Command::new(env!("CARGO_BIN_EXE_sph"));
    c.current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."));
    c.args(["run", "cases/couette.toml", "--quiet", "--max-steps", "5", "--out"])
        .arg(&out);
    for s in [
        "dimension=3",
        "particles.spacing=0.25",
        "averaging.cell_size=0.25",
        "averaging.t_start=0.0",
        "output.snapshot_interval=1e-3",
    ] {
        c.args(["--set", s]);
    }
    assert!(c.status().unwrap().success());
    check_xdmf(&out, |doc, file, heavy| {
        let n = steps(file).len();
        assert_eq!(n, 6, "the initial state and 5 steps of 2e-3 s");
        // x, y, z, vx, vy, vz, rho, p, mass, kind per step; vx, vy, vz, rho, p, count per average
        assert_eq!(heavy, n * 10 + 2 * 6);
        assert_eq!(attribute(doc, "Step#0", "Geometry", "GeometryType"), "X_Y_Z");
        assert_eq!(attribute(doc, "background_grid", "Topology", "TopologyType"), "3DCoRectMesh");
        // 3 m × 1 m × 3 m in cells of 0.25 m, nodes listed z, y, x
        assert_eq!(attribute(doc, "background_grid", "Topology", "Dimensions"), "13 5 13");
        let z = column(&file.group("Step#5").unwrap(), "z");
        assert!(z.iter().all(|z| (0.0..3.0).contains(z)));
    });
}

#[test]
fn snapshots_do_not_change_the_trajectory() {
    let (a, b) = (tmp("plain"), tmp("snapshots"));
    run(&a, &[]);
    run(&b, &["output.snapshot_interval=0.01"]);
    assert!(!a.join("snapshots.h5").exists());
    assert_eq!(summary(&a)["state_checksum"], summary(&b)["state_checksum"]);
    assert_eq!(summary(&a)["steps"], summary(&b)["steps"]);
    let file = hdf5::File::open(b.join("snapshots.h5")).unwrap();
    assert_eq!(steps(&file).len(), 51);
}

#[test]
fn max_steps_writes_the_final_state_alone_without_an_interval() {
    let out = tmp("max-steps");
    let o = sph(&out, &["output.fields=[\"velocity\"]"])
        .args(["--max-steps", "7"])
        .output()
        .unwrap();
    assert!(o.status.success());
    let file = hdf5::File::open(out.join("snapshots.h5")).unwrap();
    let steps = steps(&file);
    assert_eq!(steps.len(), 1);
    assert_eq!(scalar::<u64>(&steps[0], "steps"), 7);
    let mut names = steps[0].member_names().unwrap();
    names.sort();
    assert_eq!(names, ["vx", "vy", "x", "y"]);
    let t: f64 = scalar(&steps[0], "TimeValue");
    assert!((t - summary(&out)["time"].as_f64().unwrap()).abs() < 1e-12, "{t}");
}

#[test]
fn an_unstable_run_snapshots_the_last_good_state() {
    let out = tmp("unstable");
    let o = sph(
        &out,
        &[
            "output.snapshot_interval=0.1",
            "time.t_end=10.0",
            "time.dt=0.05",
            "time.allow_unstable_dt=true",
        ],
    )
    .output()
    .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stderr));
    let s = summary(&out);
    assert_eq!(s["status"], "unstable");
    let file = hdf5::File::open(out.join("snapshots.h5")).unwrap();
    // step 12 tripped the density monitor: the state of step 11 (t = 0.55) is kept and written
    let mut steps = steps(&file);
    assert_eq!(steps.len(), 7, "t = 0, 0.1, …, 0.5 and the last good state");
    let last = steps.pop().unwrap();
    assert_eq!(scalar::<u64>(&last, "steps"), s["steps"].as_u64().unwrap());
    assert_eq!(scalar::<u64>(&last, "steps"), 11);
    assert!(column(&last, "rho").iter().all(|r| r.is_finite()));
}

#[test]
fn ctrl_c_stops_the_run_and_writes_the_final_state() {
    let out = tmp("interrupt");
    let mut child = sph(&out, &["time.t_end=1e4", "output.snapshot_interval=1e3"]).spawn().unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let kill = Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(kill.success());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130));
    let s = summary(&out);
    assert_eq!(s["status"], "interrupted");
    let file = hdf5::File::open(out.join("snapshots.h5")).unwrap();
    let steps = steps(&file);
    assert_eq!(steps.len(), 2, "t = 0 and the state when stopped");
    assert_eq!(scalar::<u64>(&steps[1], "steps"), s["steps"].as_u64().unwrap());
    assert!(s["steps"].as_u64().unwrap() > 0);
    assert!(out.join("snapshots.xmf").exists() && out.join("particles.csv").exists());
}
