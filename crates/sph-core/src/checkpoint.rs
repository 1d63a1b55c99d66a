//! Checkpoints: everything that evolves in a run, so that a run resumed from one ends in the
//! same state, bit for bit, as a run that was never stopped.
//!
//! The file is JSON written by serde_json with `float_roundtrip`: each finite f64 is written as
//! the shortest decimal that reads back to the same bits, and is read back exactly, so the file
//! needs no format of its own and any JSON tool reads it. The values that may be non-finite (the
//! smallest dt before the first step, the acceleration of a step that went unstable) are written
//! as the strings `"inf"`, `"-inf"` or `"NaN"`. [`Checkpoint::write`] writes a temporary file
//! beside the target, syncs it and renames it over the target, so that a crash while writing
//! leaves the previous checkpoint whole.

use std::fs::File;
use std::io::{BufReader, BufWriter};
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::averaging::GridState;
use crate::column::Sample;
use crate::monitors::Peaks;
use crate::report::{ErrorRecord, Profile};
use crate::{AnySimulation, Case, Error, Result};

/// The state of a run at the end of a step, and the case it belongs to.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    /// The case as run ([`case_text`]): a checkpoint resumes that case only.
    pub(crate) case: String,
    pub(crate) dimension: usize,
    pub(crate) time: f64,
    pub(crate) steps: u64,
    /// The fluid and wall particles in their current order (the run reorders them).
    pub(crate) particles: ParticleState,
    pub(crate) interactions: u64,
    #[serde(default)]
    pub(crate) gathers: u64,
    #[serde(with = "any_f64")]
    pub(crate) max_accel: f64,
    pub(crate) errors: Vec<ErrorRecord>,
    pub(crate) profiles: Vec<Profile>,
    pub(crate) next_report: usize,
    pub(crate) diagnosis: Option<String>,
    pub(crate) tripped: Option<crate::monitors::Monitor>,
    pub(crate) wall_seconds: f64,
    #[serde(with = "any_f64")]
    pub(crate) dt_min: f64,
    pub(crate) dt_max: f64,
    pub(crate) limited_by: crate::integrate::Limit,
    pub(crate) last_dt: f64,
    pub(crate) averaging: Option<GridState>,
    pub(crate) profile_grid: Option<GridState>,
    pub(crate) lost: Vec<bool>,
    pub(crate) crossings: Vec<crate::report::Crossing>,
    pub(crate) peaks: Peaks,
    pub(crate) warnings: Vec<String>,
    pub(crate) probe_samples: Vec<Sample>,
    /// E₀ of the energy monitor.
    pub(crate) initial_energy: Option<f64>,
    /// Where the scheme reuses them (Adams-Bashforth), the rates at the start of the last two
    /// steps, the latest first, as (dt of that step, dρ/dt of fluid and wall, dv/dt of fluid
    /// flattened).
    #[serde(default)]
    pub(crate) earlier_rates: Vec<(f64, Vec<f64>, Vec<f64>)>,
}

/// Particle fields, vectors flattened (N × dimension).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct ParticleState {
    pub pos: Vec<f64>,
    pub vel: Vec<f64>,
    pub rho: Vec<f64>,
    pub p: Vec<f64>,
    pub mass: Vec<f64>,
    /// 0 fluid, 1 wall.
    pub kind: Vec<u8>,
    pub plane: Vec<u32>,
    pub id: Vec<u32>,
}

/// The case as run, as TOML (overrides applied): what a checkpoint records of its case.
pub fn case_text(case: &Case) -> Result<String> {
    toml::to_string(case).map_err(|e| Error::Checkpoint(format!("cannot write the case back as TOML: {e}")))
}

impl Checkpoint {
    /// Simulated time.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The case it belongs to, as TOML.
    pub fn case(&self) -> &str {
        &self.case
    }

    /// The checkpoint as JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("a checkpoint has no map keys that JSON cannot hold")
    }

    /// Reads a checkpoint from JSON.
    pub fn from_json(text: &str) -> Result<Self> {
        serde_json::from_str(text).map_err(|e| Error::Checkpoint(format!("not a checkpoint: {e}")))
    }

    /// Writes the checkpoint to `path` through a temporary file renamed over it.
    pub fn write(&self, path: &Path) -> Result<()> {
        let io = |source| Error::Io {
            path: path.display().to_string(),
            source,
        };
        let mut name = path.file_name().unwrap_or_default().to_os_string();
        name.push(".tmp");
        let tmp = path.with_file_name(name);
        let file = File::create(&tmp).map_err(io)?;
        let mut w = BufWriter::new(file);
        serde_json::to_writer(&mut w, self).map_err(|e| io(e.into()))?;
        let file = w.into_inner().map_err(|e| io(e.into_error()))?;
        file.sync_all().map_err(io)?;
        std::fs::rename(&tmp, path).map_err(io)
    }

    /// Reads the checkpoint at `path`; errors name the file.
    pub fn read(path: &Path) -> Result<Self> {
        let file = File::open(path).map_err(|source| Error::Io {
            path: path.display().to_string(),
            source,
        })?;
        serde_json::from_reader(BufReader::new(file)).map_err(|e| Error::Checkpoint(format!("{}: not a checkpoint: {e}", path.display())))
    }
}

impl AnySimulation {
    /// A checkpoint of the run now; `case` is the [`case_text`] of the case it was built from.
    pub fn checkpoint(&self, case: &str) -> Checkpoint {
        match self {
            Self::Two(s) => s.checkpoint(case),
            Self::Three(s) => s.checkpoint(case),
        }
    }

    /// Puts back the state of `checkpoint` into this simulation, just built from `case`; the
    /// checkpoint must have been taken from a run of the same case (overrides applied).
    pub fn resume(&mut self, case: &Case, checkpoint: Checkpoint) -> Result<()> {
        let text = case_text(case)?;
        if checkpoint.case != text {
            let differs = text
                .lines()
                .zip(checkpoint.case.lines())
                .find(|(a, b)| a != b)
                .map_or_else(String::new, |(a, b)| {
                    format!(": the case has `{a}` where the checkpoint's has `{b}`")
                });
            return Err(Error::Checkpoint(format!("the checkpoint is of another case{differs}")));
        }
        match self {
            Self::Two(s) => s.resume(checkpoint),
            Self::Three(s) => s.resume(checkpoint),
        }
    }
}

/// An f64 as a JSON number, or as `"inf"`, `"-inf"` or `"NaN"` where it is not finite.
mod any_f64 {
    use serde::de::Error as _;
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
        if x.is_finite() {
            s.serialize_f64(*x)
        } else {
            s.serialize_str(&x.to_string())
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Repr {
            Number(f64),
            Text(String),
        }
        match Repr::deserialize(d)? {
            Repr::Number(x) => Ok(x),
            Repr::Text(t) => t.parse().map_err(|_| D::Error::custom(format!("`{t}` is not a number"))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_f64_reads_back_to_its_bits() {
        #[derive(Serialize, Deserialize)]
        struct Both(#[serde(with = "any_f64")] f64, Vec<f64>);
        let finite = [
            0.1,
            -0.0,
            1.0 / 3.0,
            5e-324,
            f64::MAX,
            2.2250738585072014e-308,
            1e23,
            0.30000000000000004,
        ];
        let odd = [f64::INFINITY, f64::NEG_INFINITY, f64::NAN, -0.0, 7.0e-310];
        for &x in &finite {
            for y in odd.iter().chain(&finite) {
                let json = serde_json::to_string(&Both(*y, vec![x])).unwrap();
                let back: Both = serde_json::from_str(&json).unwrap();
                assert_eq!(back.1[0].to_bits(), x.to_bits(), "{json}");
                assert!(back.0.to_bits() == y.to_bits() || (y.is_nan() && back.0.is_nan()), "{json}");
            }
        }
    }
}
