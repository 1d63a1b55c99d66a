//! Checkpoints: everything that evolves in a run, so that a run resumed from one ends in the
//! same state, bit for bit, as a run that was never stopped.
//!
//! The file (`checkpoint.bin`) is the 8 bytes `sph-ckpt`, the format version ([`FORMAT`], a
//! little-endian u32), then the checkpoint as MessagePack (rmp-serde, structs as maps keyed by
//! field name): every f64 is stored as its 8 bytes, so it reads back to the same bits, NaN and
//! infinities included. The fields come from the derived serde implementations, so a field can
//! be added or renamed without code here; a change that older files cannot be read as raises
//! [`FORMAT`]. Version 1 was JSON (`checkpoint.json`); it is refused with a message saying so.
//! [`Checkpoint::write`] writes a temporary file beside the target, syncs it and renames it
//! over the target, so that a crash while writing leaves the previous checkpoint whole.

use std::fs::File;
use std::io::{BufReader, BufWriter, Read, Write};
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::averaging::GridState;
use crate::monitors::Peaks;
use crate::report::{ErrorRecord, Profile};
use crate::{AnySimulation, Case, Error, Result};

/// The first bytes of a checkpoint file.
const MAGIC: &[u8; 8] = b"sph-ckpt";
/// The version of the checkpoint format this build writes and reads.
pub const FORMAT: u32 = 5;

/// The earlier steps' rates as a checkpoint holds them: (dt of that step, dρ/dt of fluid and
/// wall, dv/dt of fluid flattened), the latest first.
pub type EarlierRates = Vec<(f64, Vec<f64>, Vec<f64>)>;

/// The state of a run at the end of a step, and the case it belongs to. `P` and `E` hold the
/// particles and the earlier steps' rates: their own copies ([`ParticleState`], [`EarlierRates`]),
/// or, to write a run's checkpoint without a copy of its state, views of them that serialise
/// to the same bytes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint<P = ParticleState, E = EarlierRates> {
    /// The case as run ([`case_text`]): a checkpoint resumes that case only.
    pub(crate) case: String,
    pub(crate) dimension: usize,
    pub(crate) time: f64,
    pub(crate) steps: u64,
    /// The fluid and wall particles in their current order (the run reorders them).
    pub(crate) particles: P,
    pub(crate) interactions: u64,
    #[serde(default)]
    pub(crate) gathers: u64,
    pub(crate) max_accel: f64,
    pub(crate) errors: Vec<ErrorRecord>,
    pub(crate) profiles: Vec<Profile>,
    pub(crate) next_report: usize,
    pub(crate) diagnosis: Option<String>,
    pub(crate) tripped: Option<crate::monitors::Monitor>,
    pub(crate) wall_seconds: f64,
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
    /// Fluid particles removed where they left the domain (the particles hold only those left).
    #[serde(default)]
    pub(crate) particles_out: u64,
    /// The samples of the case's probes, in name order, then the reference's.
    pub(crate) probes: Vec<crate::probes::Series>,
    /// The fit of the largest speed against time (Taylor-Green).
    #[serde(default)]
    pub(crate) decay: crate::reference::DecayFit,
    /// E₀ of the energy monitor.
    pub(crate) initial_energy: Option<f64>,
    /// Where the scheme reuses them (Adams-Bashforth), the rates at the start of the last two
    /// steps, the latest first, as (dt of that step, dρ/dt of fluid and wall, dv/dt of fluid
    /// flattened).
    #[serde(default)]
    pub(crate) earlier_rates: E,
    /// The tiles the fluid is sorted by, where it is ([`crate::tiles`]).
    #[serde(default)]
    pub(crate) tiles: Option<crate::tiles::Tiles>,
    /// What each open boundary has let through, and the outlets' mean outflows.
    #[serde(default)]
    pub(crate) open: Vec<crate::simulation::OpenRecord>,
    /// The id the next particle that enters takes (0: none has).
    #[serde(default)]
    pub(crate) next_id: u32,
}

/// Particle fields, vectors flattened (N × dimension).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ParticleState {
    pub(crate) pos: Vec<f64>,
    pub(crate) vel: Vec<f64>,
    pub(crate) rho: Vec<f64>,
    pub(crate) p: Vec<f64>,
    pub(crate) mass: Vec<f64>,
    /// 0 fluid, 1 wall.
    pub(crate) kind: Vec<u8>,
    pub(crate) plane: Vec<u32>,
    pub(crate) id: Vec<u32>,
}

/// The case as run, as TOML (overrides applied): what a checkpoint records of its case.
pub fn case_text(case: &Case) -> Result<String> {
    toml::to_string(case).map_err(|e| Error::Checkpoint(format!("cannot write the case back as TOML: {e}")))
}

impl<P: Serialize, E: Serialize> Checkpoint<P, E> {
    /// The checkpoint file's bytes.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut b = Vec::new();
        self.encode(&mut b).expect("writing into memory does not fail");
        b
    }

    fn encode(&self, w: &mut impl Write) -> std::io::Result<()> {
        w.write_all(MAGIC)?;
        w.write_all(&FORMAT.to_le_bytes())?;
        let mut s = rmp_serde::Serializer::new(w).with_struct_map();
        self.serialize(&mut s).map_err(std::io::Error::other)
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
        let mut w = BufWriter::with_capacity(1 << 20, File::create(&tmp).map_err(io)?);
        self.encode(&mut w).map_err(io)?;
        let file = w.into_inner().map_err(|e| io(e.into_error()))?;
        file.sync_all().map_err(io)?;
        std::fs::rename(&tmp, path).map_err(io)
    }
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

    /// Reads a checkpoint from the bytes of its file.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self> {
        Self::decode(bytes)
    }

    fn decode(mut r: impl Read) -> Result<Self> {
        let mut head = [0; 12];
        let got = read_up_to(&mut r, &mut head).map_err(|e| Error::Checkpoint(format!("cannot read: {e}")))?;
        if head[..got].first() == Some(&b'{') {
            return Err(Error::Checkpoint(format!(
                "a checkpoint of format version 1 (JSON, checkpoint.json, written by an earlier sph); \
                 this sph reads format version {FORMAT} (checkpoint.bin) only: run the case again"
            )));
        }
        if got < head.len() || &head[..8] != MAGIC {
            return Err(Error::Checkpoint("not a checkpoint (it does not start with `sph-ckpt`)".into()));
        }
        let version = u32::from_le_bytes(head[8..].try_into().expect("4 bytes"));
        if version != FORMAT {
            return Err(Error::Checkpoint(format!(
                "a checkpoint of format version {version}; this sph reads format version {FORMAT} only"
            )));
        }
        rmp_serde::from_read(r).map_err(|e| Error::Checkpoint(format!("not a whole checkpoint: {e}")))
    }

    /// Reads the checkpoint at `path`; errors name the file.
    pub fn read(path: &Path) -> Result<Self> {
        let file = File::open(path).map_err(|source| Error::Io {
            path: path.display().to_string(),
            source,
        })?;
        Self::decode(BufReader::with_capacity(1 << 20, file)).map_err(|e| Error::Checkpoint(format!("{}: {e}", path.display())))
    }
}

/// Reads into `buf` until it is full or the input ends; the bytes read.
fn read_up_to(r: &mut impl Read, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match r.read(&mut buf[n..])? {
            0 => break,
            k => n += k,
        }
    }
    Ok(n)
}

impl AnySimulation {
    /// A checkpoint of the run now; `case` is the [`case_text`] of the case it was built from.
    pub fn checkpoint(&self, case: &str) -> Checkpoint {
        match self {
            Self::Two(s) => s.checkpoint(case),
            Self::Three(s) => s.checkpoint(case),
        }
    }

    /// Writes the checkpoint of the run now to `path` from the state itself, with no copy of
    /// its particles ([`Checkpoint::write`] of [`Self::checkpoint`] writes the same bytes).
    pub fn write_checkpoint(&self, case: &str, path: &Path) -> Result<()> {
        match self {
            Self::Two(s) => s.write_checkpoint(case, path),
            Self::Three(s) => s.write_checkpoint(case, path),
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_f64_reads_back_to_its_bits() {
        let values = [
            0.1,
            -0.0,
            1.0 / 3.0,
            5e-324,
            f64::MAX,
            7.0e-310,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        let mut b = Vec::new();
        values.serialize(&mut rmp_serde::Serializer::new(&mut b)).unwrap();
        let back: Vec<f64> = rmp_serde::from_slice(&b).unwrap();
        assert_eq!(back.iter().map(|x| x.to_bits()).collect::<Vec<_>>(), values.map(f64::to_bits));
    }

    #[test]
    fn other_formats_are_refused_by_name() {
        let e = Checkpoint::from_bytes(b"{\"case\": \"\"}").unwrap_err().to_string();
        assert!(e.contains("format version 1 (JSON") && e.contains("run the case again"), "{e}");
        let e = Checkpoint::from_bytes(b"sph-ckpt\x07\0\0\0").unwrap_err().to_string();
        assert!(
            e.contains(&format!("format version 7; this sph reads format version {FORMAT}")),
            "{e}"
        );
        let e = Checkpoint::from_bytes(b"\x89HDF").unwrap_err().to_string();
        assert!(e.contains("not a checkpoint"), "{e}");
    }
}
