//! A run starts from an output folder clear of an earlier run's outputs: the files that
//! `sph run` writes there, and only those, are removed first, so that none of them (the
//! pictures of a run with --plots, the snapshots of a case with [output]) is left beside the
//! new run's. A run resumed from a checkpoint goes on with them instead.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

/// The files a run writes in its output folder, beside `profile_t<time>.csv`.
const FILES: [&str; 9] = [
    "summary.json",
    "case.toml",
    "particles.csv",
    "profile_time_average.csv",
    "dam_break.csv",
    "snapshots.h5",
    "snapshots.xmf",
    "checkpoint.json",
    "checkpoint.json.tmp",
];
/// The folder of the pictures of a run with --plots, and the pictures.
const PLOTS: &str = "plots";
const PICTURES: [&str; 6] = [
    "profiles.png",
    "errors.png",
    "dam_break.png",
    "particles_speed.png",
    "particles_pressure.png",
    "particles.gif",
];

/// Whether `name` is that of a profile a run writes: `profile_t<time>.csv`.
fn is_profile(name: &str) -> bool {
    name.strip_prefix("profile_t")
        .and_then(|rest| rest.strip_suffix(".csv"))
        .is_some_and(|time| time.parse::<f64>().is_ok())
}

/// Removes from `dir` the files a run writes (and `plots/` if nothing else is left in it);
/// returns those removed. A folder that does not exist has none.
pub fn clear(dir: &Path) -> Result<Vec<PathBuf>> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Ok(Vec::new());
    };
    let mut outputs: Vec<PathBuf> = FILES.iter().map(|f| dir.join(f)).collect();
    for entry in entries {
        let entry = entry.with_context(|| format!("{}: cannot list the output folder", dir.display()))?;
        if entry.file_name().to_str().is_some_and(is_profile) {
            outputs.push(entry.path());
        }
    }
    let plots = dir.join(PLOTS);
    outputs.extend(PICTURES.iter().map(|f| plots.join(f)));
    let mut removed = Vec::new();
    for path in outputs {
        if path.is_file() {
            std::fs::remove_file(&path).with_context(|| format!("{}: cannot remove the earlier run's output", path.display()))?;
            removed.push(path);
        }
    }
    // only when empty: a folder with anything else in it stays
    if plots.is_dir() && std::fs::read_dir(&plots).is_ok_and(|mut e| e.next().is_none()) {
        std::fs::remove_dir(&plots).with_context(|| format!("{}: cannot remove", plots.display()))?;
    }
    Ok(removed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn profiles_are_named_by_their_time() {
        assert!(is_profile("profile_t0.5.csv") && is_profile("profile_t2.csv"));
        assert!(!is_profile("profile_t.csv") && !is_profile("profile_tmine.csv") && !is_profile("profile_t1.txt"));
    }
}
