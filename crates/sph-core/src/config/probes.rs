//! `[probes.NAME]`: sensors that sample the flow during a run. Each kind takes its own keys
//! ([`ProbeTable::check`] refuses the others); the scene builder places them and refuses a
//! probe inside a wall solid.

use serde::{Deserialize, Serialize};

use super::{axis_index, positive, vector};
use crate::error::{Error, Result};

/// The kinds of probe.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum ProbeKind {
    /// The fluid's fields at one point (`at`).
    Point,
    /// The fluid's fields at `points` points evenly spaced from `from` to `to`.
    Line,
    /// The free-surface level along the segment `from`–`to`.
    Gauge,
    /// The surge front of a block (`block`) along an axis (`axis`).
    Front,
    /// The residual height of a block's column at the wall it stood against.
    ColumnHeight,
    /// The force and moment the fluid puts on a boundary (`boundary`, one of its faces with
    /// `face`), about the point `about`.
    Force,
}

impl ProbeKind {
    /// The name used in case files and outputs.
    pub fn name(self) -> &'static str {
        match self {
            Self::Point => "point",
            Self::Line => "line",
            Self::Gauge => "gauge",
            Self::Front => "front",
            Self::ColumnHeight => "column_height",
            Self::Force => "force",
        }
    }

    /// The fields the kind measures, the default of `fields`.
    pub fn fields(self) -> &'static [ProbeField] {
        use ProbeField::*;
        match self {
            Self::Point | Self::Line => &[P, Rho, U],
            Self::Gauge => &[Level],
            Self::Front => &[Front],
            Self::ColumnHeight => &[Height],
            Self::Force => &[Force, PressureForce, ViscousForce, Moment],
        }
    }

    /// The keys the kind places itself with.
    fn keys(self) -> &'static [&'static str] {
        match self {
            Self::Point => &["at"],
            Self::Line => &["from", "to", "points"],
            Self::Gauge => &["from", "to"],
            Self::Front | Self::ColumnHeight => &["block", "axis"],
            Self::Force => &["boundary", "face", "about"],
        }
    }
}

/// A field a probe measures.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum ProbeField {
    /// Pressure (Pa).
    P,
    /// Density (kg/m³).
    Rho,
    /// Velocity (m/s): one column per component, `u_x`, `u_y`, `u_z`.
    U,
    /// Free-surface level (m): the coordinate, along the gauge's main axis, where the fluid
    /// fraction falls below one half.
    Level,
    /// Distance (m) of the front from the wall the block stood against.
    Front,
    /// Height (m) of the column above the floor.
    Height,
    /// The force on the boundary (N; N/m in 2D): `f_x`, `f_y`, `f_z`.
    Force,
    /// Its pressure part: `fp_x`, ….
    PressureForce,
    /// Its viscous part (the viscous and dissipation terms): `fv_x`, ….
    ViscousForce,
    /// The moment about `about` (N m): `m_z` in 2D, `m_x`, `m_y`, `m_z` in 3D.
    Moment,
}

impl ProbeField {
    pub fn name(self) -> &'static str {
        match self {
            Self::P => "p",
            Self::Rho => "rho",
            Self::U => "u",
            Self::Level => "level",
            Self::Front => "front",
            Self::Height => "height",
            Self::Force => "force",
            Self::PressureForce => "pressure_force",
            Self::ViscousForce => "viscous_force",
            Self::Moment => "moment",
        }
    }
}

/// `[probes.NAME]`.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ProbeTable {
    pub kind: ProbeKind,
    /// A point probe's place.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub at: Option<Vec<f64>>,
    /// A line's or gauge's ends.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to: Option<Vec<f64>>,
    /// A line's number of points (≥ 2), `from` and `to` included.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub points: Option<usize>,
    /// The block a front or column height follows.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub block: Option<String>,
    /// The axis the front runs along (default: the first axis across gravity).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axis: Option<String>,
    /// The boundary a force probe weighs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub boundary: Option<String>,
    /// One walled face of a container boundary ("-y", …) that a force probe weighs alone.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub face: Option<String>,
    /// The point a force probe takes the moment about (default: the origin).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub about: Option<Vec<f64>>,
    /// Simulated seconds between samples, taken at the first step at or after each multiple (default:
    /// every step).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub interval: Option<f64>,
    /// A point's, line's or force's integration time (s): each value written is the average
    /// of the samples of every step over the window of this width centred on it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub average: Option<f64>,
    /// The fields to record (default: all the kind has).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fields: Option<Vec<ProbeField>>,
}

/// The most points a line probe may have (each is interpolated at every sample).
pub const MAX_LINE_POINTS: usize = 1_000_000;

impl ProbeTable {
    /// The fields recorded.
    pub fn fields(&self) -> Vec<ProbeField> {
        self.fields.clone().unwrap_or_else(|| self.kind.fields().to_vec())
    }

    /// Checks the probe `name`'s keys and ranges against the `case`'s domain, blocks and
    /// boundaries.
    pub fn check(&self, name: &str, case: &super::Case) -> Result<()> {
        let at = format!("probes.{name}");
        let (lo, hi) = (&case.domain.min, &case.domain.max);
        let d = lo.len();
        let kind = self.kind.name();
        let given = [
            ("at", self.at.is_some()),
            ("from", self.from.is_some()),
            ("to", self.to.is_some()),
            ("points", self.points.is_some()),
            ("block", self.block.is_some()),
            ("axis", self.axis.is_some()),
            ("boundary", self.boundary.is_some()),
            ("face", self.face.is_some()),
            ("about", self.about.is_some()),
        ];
        let keys = self.kind.keys();
        for (key, set) in given {
            let optional = matches!(key, "axis" | "face" | "about");
            if set && !keys.contains(&key) {
                return Err(Error::invalid(
                    &format!("{at}.{key}"),
                    "",
                    format!("a {kind} probe takes {}, not {key}", keys.join(", ")),
                ));
            }
            if !set && !optional && keys.contains(&key) {
                return Err(Error::invalid(
                    &format!("{at}.{key}"),
                    "(missing)",
                    format!("a {kind} probe needs {}", keys.join(", ")),
                ));
            }
        }
        for (key, v) in [("at", &self.at), ("from", &self.from), ("to", &self.to)] {
            if let Some(v) = v {
                let key = format!("{at}.{key}");
                vector(&key, v, d)?;
                if (0..d).any(|k| v[k] < lo[k] || v[k] > hi[k]) {
                    return Err(Error::invalid(
                        &key,
                        format!("{v:?}"),
                        format!("lies outside the domain {lo:?} to {hi:?}"),
                    ));
                }
            }
        }
        if let (Some(from), Some(to)) = (&self.from, &self.to)
            && from == to
        {
            return Err(Error::invalid(&format!("{at}.to"), format!("{to:?}"), "must differ from `from`"));
        }
        if let Some(n) = self.points
            && !(2..=MAX_LINE_POINTS).contains(&n)
        {
            return Err(Error::invalid(
                &format!("{at}.points"),
                n,
                format!("a line needs at least 2 points and at most {MAX_LINE_POINTS}"),
            ));
        }
        if let Some(b) = &self.block
            && !case.blocks.contains_key(b)
        {
            return Err(Error::invalid(&format!("{at}.block"), format!("\"{b}\""), "names no block"));
        }
        if let Some(a) = &self.axis {
            axis_index(&format!("{at}.axis"), a, d)?;
        }
        if let Some(b) = &self.boundary {
            self.check_force(&at, b, case)?;
        }
        if let Some(i) = self.interval {
            positive(&format!("{at}.interval"), i)?;
        }
        if let Some(w) = self.average {
            let key = format!("{at}.average");
            positive(&key, w)?;
            if !matches!(self.kind, ProbeKind::Point | ProbeKind::Line | ProbeKind::Force) {
                return Err(Error::invalid(
                    &key,
                    w,
                    format!("averages point, line and force probes, not a {kind} probe"),
                ));
            }
            if self.interval.is_some() {
                return Err(Error::invalid(&key, w, "averages the samples of every step: leave interval out"));
            }
        }
        if let Some(fields) = &self.fields {
            let has = self.kind.fields();
            let names: Vec<&str> = has.iter().map(|f| f.name()).collect();
            if fields.is_empty() {
                return Err(Error::invalid(&format!("{at}.fields"), "[]", "name at least one field"));
            }
            for (i, f) in fields.iter().enumerate() {
                if !has.contains(f) {
                    return Err(Error::invalid(
                        &format!("{at}.fields"),
                        format!("\"{}\"", f.name()),
                        format!("a {kind} probe has {}", names.join(", ")),
                    ));
                }
                if fields[..i].contains(f) {
                    return Err(Error::invalid(
                        &format!("{at}.fields"),
                        format!("\"{}\"", f.name()),
                        "is named twice",
                    ));
                }
            }
        }
        Ok(())
    }
}

impl ProbeTable {
    /// A force probe's boundary, face and point: a boundary of the case, of fixed wall
    /// particles (whose pair forces it sums), a face it walls, a point of the dimension.
    fn check_force(&self, at: &str, b: &str, case: &super::Case) -> Result<()> {
        let Some(table) = case.boundaries.get(b) else {
            let names: Vec<&str> = case.boundaries.keys().map(String::as_str).collect();
            return Err(Error::invalid(
                &format!("{at}.boundary"),
                format!("\"{b}\""),
                format!(
                    "names no boundary; the case's are {}",
                    if names.is_empty() { "none".into() } else { names.join(", ") }
                ),
            ));
        };
        if !matches!(case.walls, super::Walls::FixedParticles { .. }) {
            return Err(Error::invalid(
                &format!("{at}.kind"),
                "\"force\"",
                format!(
                    "sums the pair forces between the fluid and a boundary's wall particles: walls.model = \"fixed_particles\" (this case's is \"{}\")",
                    case.walls.name()
                ),
            ));
        }
        if let Some(face) = &self.face {
            let walled = match (&table.faces, table.solid) {
                (_, true) => Vec::new(),
                (Some(names), false) => names.clone(),
                (None, false) => super::FACES[..2 * case.dimension].iter().map(|f| f.to_string()).collect(),
            };
            if !walled.contains(face) {
                return Err(Error::invalid(
                    &format!("{at}.face"),
                    format!("\"{face}\""),
                    if walled.is_empty() {
                        format!("boundary {b} is a solid: it has no faces (leave face out for its whole load)")
                    } else {
                        format!("is not a walled face of boundary {b}; its faces are {}", walled.join(", "))
                    },
                ));
            }
        }
        if let Some(p) = &self.about {
            vector(&format!("{at}.about"), p, case.dimension)?;
        }
        Ok(())
    }
}

impl super::Case {
    /// A tabulated reference needs its file, with the columns its profiles name, and line
    /// probes of those names with the fields compared; the other references take neither.
    pub(super) fn check_tabulated(&self, r: &super::Reference) -> Result<()> {
        if r.solution != super::Solution::Tabulated {
            if r.file.is_some() || !r.profiles.is_empty() {
                let key = if r.file.is_some() { "reference.file" } else { "reference.profiles" };
                return Err(Error::invalid(key, "", "only solution = \"tabulated\" takes a file and profiles"));
            }
            return Ok(());
        }
        let Some(file) = &r.file else {
            return Err(Error::invalid(
                "reference.file",
                "(missing)",
                "a tabulated reference needs its CSV file",
            ));
        };
        if r.profiles.is_empty() {
            return Err(Error::invalid(
                "reference.profiles",
                "(missing)",
                "name the line probes compared with the file: [reference.profiles.PROBE]",
            ));
        }
        let table = crate::probes::Table::read(file).map_err(|why| Error::invalid("reference.file", format!("\"{file}\""), why))?;
        for (name, columns) in &r.profiles {
            let at = format!("reference.profiles.{name}");
            for (key, column) in [("position", &columns.position), ("value", &columns.value)] {
                if table.column(column).is_none() {
                    return Err(Error::invalid(
                        &format!("{at}.{key}"),
                        format!("\"{column}\""),
                        format!("{file} has no such column; its columns are {}", table.names.join(", ")),
                    ));
                }
            }
            let Some(probe) = self.probes.get(name).filter(|p| p.kind == ProbeKind::Line) else {
                return Err(Error::invalid(
                    &at,
                    "",
                    format!("names no line probe: [probes.{name}] with kind = \"line\""),
                ));
            };
            let fields = probe.fields();
            let stems: Vec<String> = fields
                .iter()
                .flat_map(|f| match f {
                    ProbeField::U => (0..self.dimension).map(|k| format!("u_{}", ["x", "y", "z"][k])).collect(),
                    other => vec![other.name().to_string()],
                })
                .collect();
            if !stems.contains(&columns.field) {
                return Err(Error::invalid(
                    &format!("{at}.field"),
                    format!("\"{}\"", columns.field),
                    format!("probe {name} records {}", stems.join(", ")),
                ));
            }
        }
        Ok(())
    }
}
