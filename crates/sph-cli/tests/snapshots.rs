//! HDF5 snapshots and their XDMF description, written by `sph run` and read back.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use sph_core::output::hdf5::{Object, Reader, Values};

#[allow(dead_code)]
mod common;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sph-snapshot-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// `sph run` on a coarse Poiseuille case (192 particles, dt ≈ 3e-3 s) with extra overrides.
fn sph(out: &Path, extra: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_sph"));
    c.current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."));
    c.args(["run", "cases/poiseuille.toml", "--quiet"]).args(common::poiseuille_l10());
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

fn open(out: &Path) -> Reader {
    Reader::open(&out.join("snapshots.h5")).unwrap()
}

fn steps(file: &Reader) -> Vec<Object> {
    let root = file.root().unwrap();
    let n = root.links.iter().filter(|m| m.0.starts_with("Step#")).count();
    (0..n).map(|i| file.child(&root, &format!("Step#{i}")).unwrap()).collect()
}

/// A scalar attribute, as f64.
fn scalar(g: &Object, name: &str) -> f64 {
    g.attribute(name).unwrap().values.to_f64().unwrap()[0]
}

/// An attribute's values, as f64.
fn values(g: &Object, name: &str) -> Vec<f64> {
    g.attribute(name).unwrap().values.to_f64().unwrap()
}

fn column(file: &Reader, g: &Object, name: &str) -> Vec<f64> {
    file.values(&file.child(g, name).unwrap()).unwrap().values.to_f64().unwrap()
}

fn shape(file: &Reader, g: &Object, name: &str) -> Vec<u64> {
    file.values(&file.child(g, name).unwrap()).unwrap().shape
}

fn members(g: &Object) -> Vec<String> {
    let mut names: Vec<String> = g.links.iter().map(|l| l.0.clone()).collect();
    names.sort();
    names
}

#[test]
fn snapshots_hold_the_fields_at_each_interval_and_the_final_state() {
    let out = tmp("series");
    run(&out, &["output.snapshot_interval=0.1", "averaging.t_start=0.25"]);
    let file = open(&out);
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
    assert_eq!(scalar(steps.last().unwrap(), "steps"), s["steps"].as_f64().unwrap());
    let n = 192;
    for g in &steps {
        let names = members(g);
        // beside the H5Part fields, z = 0 in 2D for ParaView's H5PartReader
        assert_eq!(names, ["kind", "mass", "p", "rho", "vx", "vy", "x", "y", "z"]);
        for name in &names {
            assert_eq!(shape(&file, g, name), [n as u64], "{name}");
        }
        assert!(column(&file, g, "z").iter().all(|&z| z == 0.0));
        let kind = file.values(&file.child(g, "kind").unwrap()).unwrap().values;
        assert!(matches!(kind, Values::U8(_)), "kind is u8");
        let kind = kind.to_f64().unwrap();
        assert_eq!(kind.iter().filter(|&&k| k == 0.0).count(), 120);
        assert_eq!(kind.iter().filter(|&&k| k == 1.0).count(), 72);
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
        let h5 = column(&file, last, name);
        for (row, v) in rows.iter().zip(&h5) {
            assert!((row[j] - v).abs() <= 1e-8 * v.abs().max(1e-3), "{name}: {} vs {v}", row[j]);
        }
    }
    // the case as run is in the file
    let root = file.root().unwrap();
    let Values::Text(case) = &root.attribute("case").unwrap().values else {
        panic!("the case is a string");
    };
    assert!(case.contains("snapshot_interval = 0.1") && case.contains("spacing = 0.1"));
    // the background grid: 12 × 10 cells of 0.1 from the lower corner of the domain
    let grid = file.child(&root, "grid").unwrap();
    let (dims, spacing, origin) = (values(&grid, "dims"), values(&grid, "spacing"), values(&grid, "origin"));
    assert_eq!(dims, [12.0, 10.0]);
    assert!(origin.iter().all(|o| o.abs() < 1e-12), "{origin:?}");
    assert!(spacing.iter().all(|&s| (s - 0.1).abs() < 1e-12));
    for group in ["space", "time"] {
        let g = file.child(&grid, group).unwrap();
        assert_eq!(shape(&file, &g, "vx"), [10, 12]);
        let count = column(&file, &g, "count");
        let rho = column(&file, &g, "rho");
        assert!(
            (count.iter().sum::<f64>() - 120.0).abs() < 1e-9,
            "{group}: every fluid particle in a cell"
        );
        for (c, r) in count.iter().zip(&rho) {
            assert!(*c == 0.0 || (r / 1000.0 - 1.0).abs() < 0.01, "{group}: rho {r}");
        }
        // the flow goes along +x in the middle of the channel
        let vx = column(&file, &g, "vx");
        assert!(vx[5 * 12 + 3] > 0.0);
    }
}

/// Parses `out/snapshots.xmf`, checks that each HDF DataItem names a dataset of
/// `out/snapshots.h5` with the stated dimensions and precision, and calls `check` with the
/// document and the number of such items.
fn check_xdmf(out: &Path, check: impl Fn(&roxmltree::Document, &Reader, usize)) {
    let file = open(out);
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
        let ds = file
            .get(path)
            .and_then(|o| file.values(&o))
            .unwrap_or_else(|e| panic!("{path}: {e}"));
        assert_eq!(ds.shape, dims.iter().map(|&d| d as u64).collect::<Vec<_>>(), "{path}");
        let precision: usize = item.attribute("Precision").unwrap().parse().unwrap();
        let size = match ds.values {
            Values::U8(_) => 1,
            Values::U32(_) => 4,
            _ => 8,
        };
        assert_eq!(size, precision, "{path}");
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
        assert_eq!(t, scalar(&file.get(&format!("Step#{k}")).unwrap(), "TimeValue"));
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
        // vertices, position, rho, kind per step; vx, vy, rho, p, count for the grid's space and
        // time averages
        assert_eq!(heavy, 4 * 4 + 2 * 5);
        assert_eq!(attribute(doc, "Step#2", "Geometry", "GeometryType"), "XYZ");
        let position = column(file, &file.get("xdmf/Step#2").unwrap(), "position");
        let x = column(file, &file.get("Step#2").unwrap(), "x");
        assert_eq!(position.len(), 3 * x.len());
        assert!(position.chunks(3).zip(&x).all(|(row, x)| row[0] == *x && row[2] == 0.0));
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
        "domain.min=[0.0, 0.0, 0.0]",
        "domain.max=[3.0, 1.0, 3.0]",
        "domain.periodic=[true, false, true]",
        "blocks.fluid.min=[0.0, 0.0, 0.0]",
        "blocks.fluid.max=[3.0, 1.0, 3.0]",
        "boundaries.lower_plate.min=[0.0, 0.0, 0.0]",
        "boundaries.lower_plate.max=[3.0, 1.0, 3.0]",
        "boundaries.upper_plate.min=[0.0, 0.0, 0.0]",
        "boundaries.upper_plate.max=[3.0, 1.0, 3.0]",
        "boundaries.upper_plate.motion.velocity=[1.0, 0.0, 0.0]",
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
        // vertices, position, vx, vy, vz, rho, p, mass, kind, velocity per step; vx, vy, vz, rho,
        // p, count per average
        assert_eq!(heavy, n * 10 + 2 * 6);
        assert_eq!(attribute(doc, "Step#0", "Geometry", "GeometryType"), "XYZ");
        assert_eq!(attribute(doc, "background_grid", "Topology", "TopologyType"), "3DCoRectMesh");
        // 3 m × 1 m × 3 m in cells of 0.25 m, nodes listed z, y, x
        assert_eq!(attribute(doc, "background_grid", "Topology", "Dimensions"), "13 5 13");
        let z = column(file, &file.get("Step#5").unwrap(), "z");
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
    let file = open(&b);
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
    let file = open(&out);
    let steps = steps(&file);
    assert_eq!(steps.len(), 1);
    assert_eq!(scalar(&steps[0], "steps"), 7.0);
    assert_eq!(members(&steps[0]), ["vx", "vy", "x", "y", "z"]);
    let t = scalar(&steps[0], "TimeValue");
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
    let file = open(&out);
    // step 12 tripped the density monitor: the state of step 11 (t = 0.55) is kept and written
    let mut steps = steps(&file);
    assert_eq!(steps.len(), 7, "t = 0, 0.1, …, 0.5 and the last good state");
    let last = steps.pop().unwrap();
    assert_eq!(scalar(&last, "steps"), s["steps"].as_f64().unwrap());
    assert_eq!(scalar(&last, "steps"), 11.0);
    assert!(column(&file, &last, "rho").iter().all(|r| r.is_finite()));
}

/// Ctrl-C (SIGINT), SIGTERM and SIGHUP each stop the run after the step under way.
#[test]
fn a_signal_stops_the_run_and_writes_the_final_state() {
    for (signal, code, status) in [("INT", 130, "interrupted"), ("TERM", 143, "terminated"), ("HUP", 129, "terminated")] {
        let out = tmp(&format!("signal-{signal}"));
        let mut child = sph(&out, &["time.t_end=1e4", "output.snapshot_interval=1e3"]).spawn().unwrap();
        std::thread::sleep(std::time::Duration::from_millis(1500));
        let kill = Command::new("kill")
            .args([&format!("-{signal}"), &child.id().to_string()])
            .status()
            .unwrap();
        assert!(kill.success());
        let exit = child.wait().unwrap();
        assert_eq!(exit.code(), Some(code), "SIG{signal}");
        let s = summary(&out);
        assert_eq!(s["status"], status, "SIG{signal}");
        let file = open(&out);
        let steps = steps(&file);
        assert_eq!(steps.len(), 2, "t = 0 and the state when stopped");
        assert_eq!(scalar(&steps[1], "steps"), s["steps"].as_f64().unwrap());
        assert!(s["steps"].as_u64().unwrap() > 0);
        assert!(out.join("snapshots.xmf").exists() && out.join("particles.csv").exists());
        assert!(out.join("checkpoint.bin").exists());
    }
}

#[test]
fn snapshots_count_the_particles_left_as_some_leave_the_domain() {
    let out = tmp("leaving");
    let o = Command::new(env!("CARGO_BIN_EXE_sph"))
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
        .args(["run", "tests/robustness/splash_out_of_tank.toml", "--quiet", "--out"])
        .arg(&out)
        .args(["--set", "particles.spacing=0.02", "--set", "time.t_end=0.8"])
        .args(["--set", "output.snapshot_interval=0.1"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = summary(&out);
    let (created, out_count) = (s["particles"]["fluid"].as_u64().unwrap(), s["particles_out"].as_u64().unwrap());
    let walls = s["particles"]["wall"].as_u64().unwrap();
    assert!(out_count > 0, "none left");
    check_xdmf(&out, |doc, file, _| {
        let counts: Vec<usize> = steps(file).iter().map(|g| column(file, g, "x").len()).collect();
        assert_eq!(counts[0] as u64, created + walls);
        assert_eq!(*counts.last().unwrap() as u64, created + walls - out_count);
        assert!(counts.windows(2).all(|w| w[1] <= w[0]), "{counts:?}");
        for (k, n) in counts.iter().enumerate() {
            let elements = attribute(doc, &format!("Step#{k}"), "Topology", "NumberOfElements");
            assert_eq!(elements, n.to_string(), "Step#{k}");
        }
    });
}

#[test]
fn xdmf_draws_each_model_surface_beside_the_particles_and_moves_it_with_its_boundary() {
    // the beach, coarse, for 0.05 s: its slope a polygon, pushed along -x at 0.2 m/s
    let out = tmp("surfaces");
    let o = Command::new(env!("CARGO_BIN_EXE_sph"))
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
        .args(["run", "cases/beach_2d.toml", "--quiet", "--out"])
        .arg(&out)
        .args([
            "--set",
            "particles.spacing=0.02",
            "--set",
            "time.t_end=0.05",
            "--set",
            "output.snapshot_interval=0.025",
        ])
        .args(["--set", "boundaries.beach.motion={ kind = \"translate\", velocity = [-0.2, 0.0] }"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    check_xdmf(&out, |doc, file, _| {
        let beach = doc.descendants().find(|n| n.attribute("Name") == Some("beach")).unwrap();
        assert_eq!(beach.attribute("CollectionType"), Some("Temporal"));
        let grids: Vec<_> = beach.children().filter(|n| n.has_tag_name("Grid")).collect();
        assert_eq!(grids.len(), steps(file).len());
        let topology = grids[0].children().find(|n| n.has_tag_name("Topology")).unwrap();
        assert_eq!(topology.attribute("TopologyType"), Some("Polyline"));
        assert_eq!(topology.attribute("NumberOfElements"), Some("3"));
        let cells = file.values(&file.get("xdmf/surface_beach_cells").unwrap()).unwrap();
        assert_eq!(cells.shape, [3, 2]);
        // the outline counter-clockwise as given, moved 0.2 m/s × t along -x
        for (k, t) in [(0, 0.0), (2, 0.05)] {
            let v = column(file, &file.get(&format!("xdmf/Step#{k}")).unwrap(), "surface_beach");
            let want = [1.5, 0.0, 0.0, 3.0, 0.0, 0.0, 3.0, 0.3, 0.0];
            for (i, (a, b)) in v.iter().zip(want).enumerate() {
                let shift = if i % 3 == 0 { -0.2 * t } else { 0.0 };
                assert!((a - (b + shift)).abs() < 1e-12, "step {k}: {v:?}");
            }
        }
    });
}
