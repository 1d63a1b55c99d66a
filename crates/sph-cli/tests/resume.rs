//! `sph run --resume`: a run stopped by --max-steps and resumed from its checkpoint ends as
//! one uninterrupted run does.

mod common;

use std::path::Path;
use std::process::Output;

use common::{sph, tmp};

/// `sph run CASE --quiet --out OUT` with `args` after.
fn run(case: &str, out: &Path, args: &[&str]) -> Output {
    sph().args(["run", case, "--quiet", "--out"]).arg(out).args(args).output().unwrap()
}

fn ok(o: Output) {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn summary(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap()
}

/// Runs `case` with `set` whole into one folder and in two parts (`--max-steps k`, then
/// `--resume`) into another; returns the two folders after comparing their summaries. The
/// second keeps the checkpoint of step `k` as `stopped.json`.
fn whole_and_resumed(name: &str, case: &str, set: &[&str], k: &str) -> (std::path::PathBuf, std::path::PathBuf) {
    let (whole, parts) = (tmp(&format!("{name}-whole")), tmp(&format!("{name}-parts")));
    ok(run(case, &whole, set));
    ok(run(case, &parts, &[set, &["--max-steps", k]].concat()));
    assert_eq!(summary(&parts)["steps"], k.parse::<u64>().unwrap());
    let checkpoint = parts.join("stopped.json");
    std::fs::copy(parts.join("checkpoint.json"), &checkpoint).unwrap();
    ok(run(case, &parts, &[set, &["--resume", checkpoint.to_str().unwrap()]].concat()));
    let (a, b) = (summary(&whole), summary(&parts));
    for key in [
        "state_checksum",
        "steps",
        "time",
        "status",
        "errors",
        "interactions",
        "dt",
        "monitors",
    ] {
        assert_eq!(a[key], b[key], "{key}");
    }
    assert_eq!(read(&whole.join("particles.csv")), read(&parts.join("particles.csv")));
    (whole, parts)
}

/// A coarse, short Poiseuille flow (192 particles, dt ≈ 3e-3 s) with its background grid.
const CHANNEL: [&str; 14] = [
    "--set",
    "particles.spacing=0.1",
    "--set",
    "domain.max=[1.2, 1.0]",
    "--set",
    "blocks.fluid.max=[1.2, 1.0]",
    "--set",
    "boundaries.plates.max=[1.2, 1.0]",
    "--set",
    "time.t_end=0.6",
    "--set",
    "reference.times=[0.2, 0.6]",
    "--set",
    "averaging.t_start=0.3",
];

#[test]
fn a_resumed_channel_flow_ends_as_an_uninterrupted_run() {
    let (whole, parts) = whole_and_resumed("channel", "cases/poiseuille.toml", &CHANNEL, "111");
    for file in ["profile_t0.2.csv", "profile_t0.6.csv", "profile_time_average.csv"] {
        assert_eq!(read(&whole.join(file)), read(&parts.join(file)), "{file}");
    }
    for dir in [whole, parts] {
        std::fs::remove_dir_all(dir).unwrap();
    }
}

#[cfg(feature = "hdf5")]
#[test]
fn a_resumed_dam_break_goes_on_with_its_snapshots() {
    use hdf5_metno as hdf5;
    let set = [
        "--set",
        "particles.spacing=0.005715",
        "--set",
        "time.t_end=0.04",
        "--set",
        "output.snapshot_interval=0.01",
    ];
    let (whole, parts) = whole_and_resumed("dam", "cases/dam_break.toml", &set, "300");
    assert_eq!(read(&whole.join("dam_break.csv")), read(&parts.join("dam_break.csv")));
    let series = |dir: &Path| {
        let f = hdf5::File::open(dir.join("snapshots.h5")).unwrap();
        let n = f.member_names().unwrap().iter().filter(|m| m.starts_with("Step#")).count();
        let steps: Vec<(u64, f64, Vec<f64>)> = (0..n)
            .map(|i| {
                let g = f.group(&format!("Step#{i}")).unwrap();
                let at = |a: &str| g.attr(a).unwrap();
                (
                    at("steps").read_scalar().unwrap(),
                    at("TimeValue").read_scalar().unwrap(),
                    g.dataset("x").unwrap().read_raw().unwrap(),
                )
            })
            .collect();
        (steps, f.link_exists("grid"))
    };
    let (a, b) = (series(&whole), series(&parts));
    let when = |s: &[(u64, f64, Vec<f64>)]| s.iter().map(|w| (w.0, w.1)).collect::<Vec<_>>();
    assert_eq!(a.0.len(), 5, "Step#0, 0.01, 0.02, 0.03 and the end at 0.04");
    assert_eq!(when(&a.0), when(&b.0));
    assert!(a == b, "the same positions in each snapshot, and the grid group as often");
    // from step 300 again, into the folder where the run went on to the end
    let stopped = parts.join("stopped.json");
    ok(run(
        "cases/dam_break.toml",
        &parts,
        &[&set[..], &["--resume", stopped.to_str().unwrap()]].concat(),
    ));
    assert!(series(&parts) == a, "the later snapshots are replaced");
    assert_eq!(read(&whole.join("snapshots.xmf")), read(&parts.join("snapshots.xmf")));
    for dir in [whole, parts] {
        std::fs::remove_dir_all(dir).unwrap();
    }
}

#[test]
fn a_checkpoint_of_another_case_is_refused() {
    let out = tmp("resume-other");
    let set = CHANNEL;
    ok(run("cases/poiseuille.toml", &out, &[&set[..], &["--max-steps", "5"]].concat()));
    let checkpoint = out.join("checkpoint.json");
    let other = [
        &set[..],
        &["--set", "fluid.viscosity=0.03", "--resume", checkpoint.to_str().unwrap()],
    ]
    .concat();
    let o = run("cases/poiseuille.toml", &out, &other);
    assert_eq!(o.status.code(), Some(1));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("checkpoint.json: the checkpoint is of another case") && e.contains("viscosity = 0.03"),
        "{e}"
    );
    let o = run("cases/poiseuille.toml", &out, &[&set[..], &["--resume", "none.json"]].concat());
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("none.json"));
    std::fs::remove_dir_all(out).unwrap();
}
