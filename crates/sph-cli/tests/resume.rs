//! `sph run --resume`: a run stopped by --max-steps and resumed from its checkpoint ends as
//! one uninterrupted run does.

mod common;

use std::path::Path;
use std::process::Output;

use common::{sph, tmp};
use sph_core::output::hdf5::Reader;
use sph_core::output::snapshots::{Steps, read_steps};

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
/// second keeps the checkpoint of step `k` as `stopped.bin`.
fn whole_and_resumed(name: &str, case: &str, set: &[&str], k: &str) -> (std::path::PathBuf, std::path::PathBuf) {
    let (whole, parts) = (tmp(&format!("{name}-whole")), tmp(&format!("{name}-parts")));
    ok(run(case, &whole, set));
    ok(run(case, &parts, &[set, &["--max-steps", k]].concat()));
    assert_eq!(summary(&parts)["steps"], k.parse::<u64>().unwrap());
    let checkpoint = parts.join("stopped.bin");
    std::fs::copy(parts.join("checkpoint.bin"), &checkpoint).unwrap();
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
fn channel() -> Vec<&'static str> {
    [&common::poiseuille_l10()[..], &CHANNEL_RUN].concat()
}

const CHANNEL_RUN: [&str; 6] = [
    "--set",
    "time.t_end=0.6",
    "--set",
    "reference.times=[0.2, 0.6]",
    "--set",
    "averaging.t_start=0.3",
];

#[test]
fn a_resumed_channel_flow_ends_as_an_uninterrupted_run() {
    let (whole, parts) = whole_and_resumed("channel", "cases/poiseuille.toml", &channel(), "111");
    for file in ["profile_t0.2.csv", "profile_t0.6.csv", "profile_time_average.csv"] {
        assert_eq!(read(&whole.join(file)), read(&parts.join(file)), "{file}");
    }
    for dir in [whole, parts] {
        std::fs::remove_dir_all(dir).unwrap();
    }
}

#[test]
fn a_resumed_dam_break_goes_on_with_its_snapshots() {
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
        let steps = read_steps(&dir.join("snapshots.h5")).unwrap();
        let root = Reader::open(&dir.join("snapshots.h5")).unwrap().root().unwrap();
        (steps, root.member("grid").is_some())
    };
    let (a, b) = (series(&whole), series(&parts));
    let when = |s: &Steps| s.iter().map(|w| (w.1, w.0)).collect::<Vec<_>>();
    assert_eq!(a.0.len(), 5, "Step#0, 0.01, 0.02, 0.03 and the end at 0.04");
    assert_eq!(when(&a.0), when(&b.0));
    assert!(a == b, "the same positions in each snapshot, and the grid group as often");
    // from step 300 again, into the folder where the run went on to the end
    let stopped = parts.join("stopped.bin");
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
fn a_resumed_run_writes_the_probes_of_an_uninterrupted_one() {
    let set = [
        "--set",
        "particles.spacing=0.04",
        "--set",
        "time.t_end=0.1",
        "--set",
        "output.snapshot_interval=0.05",
    ];
    let (whole, parts) = whole_and_resumed("probes", "cases/hydrostatic_tank.toml", &set, "40");
    let names = ["quarter", "half", "three_quarters", "floor", "side", "surface"];
    for name in names {
        let file = format!("probes/{name}.csv");
        assert_eq!(read(&whole.join(&file)), read(&parts.join(&file)), "{file}");
    }
    assert_eq!(summary(&whole)["probes"], summary(&parts)["probes"]);
    // the group probes/NAME of snapshots.h5 holds the CSV's columns
    let r = Reader::open(&parts.join("snapshots.h5")).unwrap();
    let csv = read(&parts.join("probes/half.csv"));
    let column = |k: usize| -> Vec<f64> { csv.lines().skip(1).map(|l| l.split(',').nth(k).unwrap().parse().unwrap()).collect() };
    for (k, dataset) in ["t", "p"].iter().enumerate() {
        let values = r
            .values(&r.get(&format!("probes/half/{dataset}")).unwrap())
            .unwrap()
            .values
            .to_f64()
            .unwrap();
        let from_csv = column(k);
        assert_eq!(values.len(), from_csv.len());
        assert!(
            values.iter().zip(&from_csv).all(|(a, b)| (a - b).abs() <= 1e-8 * a.abs().max(1.0)),
            "{dataset}"
        );
    }
    for dir in [whole, parts] {
        std::fs::remove_dir_all(dir).unwrap();
    }
}

#[test]
fn a_checkpoint_of_another_case_is_refused() {
    let out = tmp("resume-other");
    let set = channel();
    ok(run("cases/poiseuille.toml", &out, &[&set[..], &["--max-steps", "5"]].concat()));
    let checkpoint = out.join("checkpoint.bin");
    let other = [
        &set[..],
        &["--set", "fluid.viscosity=0.03", "--resume", checkpoint.to_str().unwrap()],
    ]
    .concat();
    let o = run("cases/poiseuille.toml", &out, &other);
    assert_eq!(o.status.code(), Some(1));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("checkpoint.bin: the checkpoint is of another case") && e.contains("viscosity = 0.03"),
        "{e}"
    );
    let o = run("cases/poiseuille.toml", &out, &[&set[..], &["--resume", "none.json"]].concat());
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("none.json"));
    std::fs::remove_dir_all(out).unwrap();
}

/// A dam break killed with SIGKILL at 20 pseudo-random moments, resumed from its checkpoint
/// each time (or started again while it has none), ends with the `state_checksum` and every
/// snapshot of an uninterrupted run.
#[test]
fn a_run_killed_at_any_moment_resumes_to_the_uninterrupted_run() {
    let set = [
        "--set",
        "particles.spacing=0.005715",
        "--set",
        "time.t_end=0.1",
        "--set",
        "output.snapshot_interval=0.005",
    ];
    let (whole, killed) = (tmp("kill-whole"), tmp("kill-killed"));
    let started = std::time::Instant::now();
    ok(run("cases/dam_break.toml", &whole, &set));
    let duration = started.elapsed().as_secs_f64();
    let checkpoint = killed.join("checkpoint.bin");
    // a linear congruential sequence: the moments are the same on every run of the test
    let mut seed: u64 = 14;
    let mut kills = 0;
    for _ in 0..20 {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        let delay = (seed >> 11) as f64 / (1u64 << 53) as f64 * 0.08 * duration;
        let mut c = sph();
        c.args(["run", "cases/dam_break.toml", "--quiet", "--out"]).arg(&killed).args(set);
        if checkpoint.exists() {
            c.arg("--resume").arg(&checkpoint);
        }
        let mut child = c.spawn().unwrap();
        std::thread::sleep(std::time::Duration::from_secs_f64(delay));
        // a run killed before its first checkpoint leaves nothing to resume from (its start
        // may take longer than the delay on a loaded machine): wait for one
        while !checkpoint.exists() && child.try_wait().unwrap().is_none() {
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        kills += usize::from(child.try_wait().unwrap().is_none());
        child.kill().unwrap();
        child.wait().unwrap();
    }
    assert!(kills >= 15, "{kills} of 20 runs were killed while running");
    let o = run(
        "cases/dam_break.toml",
        &killed,
        &[&set[..], &["--resume", checkpoint.to_str().unwrap()]].concat(),
    );
    ok(o);
    assert_eq!(summary(&whole)["state_checksum"], summary(&killed)["state_checksum"]);
    let (a, b) = (
        read_steps(&whole.join("snapshots.h5")).unwrap(),
        read_steps(&killed.join("snapshots.h5")).unwrap(),
    );
    assert_eq!(a.len(), 21, "t = 0, 0.005, …, 0.1");
    assert!(a == b, "every snapshot is the same");
    assert_eq!(read(&whole.join("snapshots.xmf")), read(&killed.join("snapshots.xmf")));
    for dir in [whole, killed] {
        std::fs::remove_dir_all(dir).unwrap();
    }
}
