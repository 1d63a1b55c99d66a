//! The scene tables of a case: `[domain]`, `[blocks.NAME]` (fluid) and `[boundaries.NAME]`
//! (walls), as close to the TOML as possible. Each table's keys are checked against the keys
//! its shape takes ([`ShapeKeys::check`]); the scene builder turns them into objects.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::{Walls, positive, show};
use crate::error::{Error, Result};

/// `[domain]`: the box the fluid may occupy; the neighbour grids cover it (widened by the
/// walls' thickness along its non-periodic axes).
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct DomainTable {
    /// Lower corner (m), one component per dimension.
    pub min: Vec<f64>,
    /// Upper corner (m).
    pub max: Vec<f64>,
    /// Whether each axis wraps (default: none).
    #[serde(default)]
    pub periodic: Vec<bool>,
}

/// The shapes a block or a boundary can take.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum ShapeKind {
    /// An axis-aligned box from `min` to `max`.
    Box,
    /// A sphere (a disc in 2D) of `radius` about `centre`.
    Sphere,
    /// A 3D cylinder of `radius` and `length` about `centre`, its axis along `axis`.
    Cylinder,
    /// A 3D model from an STL or OBJ `file`, scaled, rotated and translated.
    Mesh,
    /// A 2D closed outline: its `vertices`, or a CSV `file` of x,y points.
    Polygon,
}

impl ShapeKind {
    pub fn name(self) -> &'static str {
        match self {
            Self::Box => "box",
            Self::Sphere => "sphere",
            Self::Cylinder => "cylinder",
            Self::Mesh => "mesh",
            Self::Polygon => "polygon",
        }
    }

    /// Whether the shape is read from a file or an outline (a model), not made from numbers.
    pub fn model(self) -> bool {
        matches!(self, Self::Mesh | Self::Polygon)
    }
}

/// The keys that place a shape, shared by blocks and boundaries.
#[derive(Clone, Debug, Deserialize, Serialize)]
pub struct ShapeKeys {
    pub shape: ShapeKind,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub centre: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    /// A cylinder's axis: "x", "y" or "z".
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axis: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub length: Option<f64>,
    /// A model's file, relative to the case file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
    /// A model's scale: one factor, or one per axis (applied first).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scale: Option<Scale>,
    /// A model's rotation (degrees): about x, y, z in that order (3D), about z (2D).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotate: Option<Scale>,
    /// A model's translation (m), applied last.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub translate: Option<Vec<f64>>,
    /// A polygon's vertices [[x, y], ...], in order around it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vertices: Option<Vec<Vec<f64>>>,
}

/// A number, or one per axis.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(untagged)]
pub enum Scale {
    One(f64),
    PerAxis(Vec<f64>),
}

impl Scale {
    /// The values, `n` of them for one number.
    pub fn values(&self, n: usize) -> Vec<f64> {
        match self {
            Self::One(x) => vec![*x; n],
            Self::PerAxis(v) => v.clone(),
        }
    }
}

/// The shape keys of each shape.
const BOX_KEYS: [&str; 2] = ["min", "max"];
const SPHERE_KEYS: [&str; 2] = ["centre", "radius"];
const CYLINDER_KEYS: [&str; 4] = ["centre", "radius", "axis", "length"];
const MESH_KEYS: [&str; 1] = ["file"];
/// The keys a model may add to the ones it needs.
const PLACING_KEYS: [&str; 3] = ["scale", "rotate", "translate"];
const SHAPE_KEYS: [&str; 11] = [
    "min",
    "max",
    "centre",
    "radius",
    "axis",
    "length",
    "file",
    "scale",
    "rotate",
    "translate",
    "vertices",
];

/// `[blocks.NAME]`: fluid filling a shape on the lattice of `particles.spacing`.
#[derive(Clone, Debug, Deserialize, Serialize)]
pub struct Block {
    #[serde(flatten)]
    pub shape: ShapeKeys,
    /// The initial velocity: a constant vector or a named field (default: at rest).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<VelocitySpec>,
    /// The initial pressure: a number (Pa), "hydrostatic" (from the free surface above, under
    /// gravity) or "field" (the pressure of the velocity field); default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pressure: Option<PressureSpec>,
}

const BLOCK_KEYS: [&str; 3] = ["shape", "velocity", "pressure"];

/// An initial velocity.
#[derive(Clone, Debug, Serialize, PartialEq)]
#[serde(untagged)]
pub enum VelocitySpec {
    Constant(Vec<f64>),
    Field(VelocityField),
}

/// The named fields.
const FIELDS: [&str; 3] = ["uniform", "taylor_green", "poiseuille"];

impl<'de> Deserialize<'de> for VelocitySpec {
    /// A vector, or a table whose `field` names one of [`FIELDS`] (an unknown name is an
    /// error that lists them, where serde's untagged enums say only that nothing matched).
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        use serde::de::Error as _;
        let value = toml::Value::deserialize(d)?;
        match value {
            toml::Value::Array(_) => value.try_into().map(Self::Constant).map_err(D::Error::custom),
            toml::Value::Table(ref t) => match t.get("field").and_then(|f| f.as_str()) {
                Some(name) if FIELDS.contains(&name) => value.try_into().map(Self::Field).map_err(D::Error::custom),
                Some(name) => Err(D::Error::custom(format!(
                    "velocity: no field named `{name}`; fields are {}",
                    FIELDS.join(", ")
                ))),
                None => Err(D::Error::custom(format!(
                    "velocity: a table names its field (field = one of {})",
                    FIELDS.join(", ")
                ))),
            },
            other => Err(D::Error::custom(format!(
                "velocity: expected a vector or a field table, found {other}"
            ))),
        }
    }
}

/// A named initial velocity field.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(tag = "field", rename_all = "snake_case", deny_unknown_fields)]
pub enum VelocityField {
    /// `value` everywhere.
    Uniform { value: Vec<f64> },
    /// The Taylor-Green vortex u = A sin(kx) cos(ky), v = −A cos(kx) sin(ky) (3D: both times
    /// cos(kz), w = 0), k = 2π/`wavelength`, x measured from the block's lower corner.
    TaylorGreen { amplitude: f64, wavelength: f64 },
    /// The steady channel profile u = 4A s(1 − s) along `direction`, s the fraction of the
    /// block's extent along `across`.
    Poiseuille {
        amplitude: f64,
        #[serde(default = "axis_x")]
        direction: String,
        #[serde(default = "axis_y")]
        across: String,
    },
}

fn axis_x() -> String {
    "x".into()
}
fn axis_y() -> String {
    "y".into()
}

/// An initial pressure.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(untagged)]
pub enum PressureSpec {
    Value(f64),
    Named(String),
}

/// `[boundaries.NAME]`: walls. A box without `solid` is a container whose `faces` carry walls
/// (fluid inside); a solid shape is an obstacle with walls all round (fluid outside).
#[derive(Clone, Debug, Deserialize, Serialize)]
pub struct Boundary {
    #[serde(flatten)]
    pub shape: ShapeKeys,
    /// A container's walled faces: "-x", "+x", "-y", "+y", "-z", "+z" (default: all).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub faces: Option<Vec<String>>,
    /// An obstacle: walls all round, fluid removed inside.
    #[serde(default)]
    pub solid: bool,
    /// The velocity the fluid sees at the wall (m/s); the wall particles stay (a sliding lid).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<Vec<f64>>,
    /// A prescribed motion of the wall particles.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub motion: Option<Motion>,
    /// This boundary's wall treatment, in place of `[walls]`.
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "super::boundary_walls")]
    pub walls: Option<Walls>,
}

const BOUNDARY_KEYS: [&str; 6] = ["shape", "faces", "solid", "velocity", "motion", "walls"];

/// The boundaries of a case: walls (`[boundaries.NAME]` with a shape) and open boundaries
/// (`kind = "inlet"` or `"outlet"` on a face of the domain), in name order. It reads as the
/// walls' table.
#[derive(Clone, Debug, Default)]
pub struct Boundaries {
    pub walls: Named<Boundary>,
    pub open: Named<OpenTable>,
}

impl std::ops::Deref for Boundaries {
    type Target = Named<Boundary>;
    fn deref(&self) -> &Self::Target {
        &self.walls
    }
}

impl<'de> Deserialize<'de> for Boundaries {
    /// Each entry by its `kind`: an inlet or outlet, else a wall.
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        use serde::de::Error as _;
        let table = Named::<toml::Value>::deserialize(d)?;
        let mut out = Self::default();
        for (name, value) in table {
            let e = |e: toml::de::Error| D::Error::custom(format!("boundaries.{name}: {}", e.message()));
            if open_kind(&value).is_some() {
                out.open.insert(name.clone(), value.try_into().map_err(e)?);
            } else {
                out.walls.insert(name.clone(), value.try_into().map_err(e)?);
            }
        }
        Ok(out)
    }
}

impl Serialize for Boundaries {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut map = s.serialize_map(Some(self.walls.len() + self.open.len()))?;
        for (name, b) in &self.walls {
            map.serialize_entry(name, b)?;
        }
        for (name, b) in &self.open {
            map.serialize_entry(name, b)?;
        }
        map.end()
    }
}

impl<'a> IntoIterator for &'a Boundaries {
    type Item = (&'a String, &'a Boundary);
    type IntoIter = std::collections::btree_map::Iter<'a, String, Boundary>;
    /// The walls.
    fn into_iter(self) -> Self::IntoIter {
        self.walls.iter()
    }
}

/// The `kind` of a boundary table that names an open boundary.
fn open_kind(value: &toml::Value) -> Option<&str> {
    value
        .get("kind")
        .and_then(|k| k.as_str())
        .filter(|k| ["inlet", "outlet"].contains(k))
}

/// Whether fluid enters or leaves through an open boundary.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum OpenKind {
    Inlet,
    Outlet,
}

impl OpenKind {
    pub fn name(self) -> &'static str {
        match self {
            Self::Inlet => "inlet",
            Self::Outlet => "outlet",
        }
    }
}

/// `[boundaries.NAME]` with `kind = "inlet"` or `"outlet"`: a face of the domain that fluid
/// crosses, with a buffer of particles behind it.
#[derive(Clone, Debug, Deserialize, Serialize)]
pub struct OpenTable {
    pub kind: OpenKind,
    /// The face of the domain: "-x", "+x", "-y", "+y", "-z", "+z".
    pub face: String,
    /// An inlet's velocity (m/s): a vector along the face's inward normal, or a field
    /// (`poiseuille`, its `amplitude` the peak speed into the domain).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<VelocitySpec>,
    /// An inlet's velocity rises from 0 over this time (s), as (1 − cos(π t/ramp))/2.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ramp: Option<f64>,
    /// An outlet's pressure (Pa, default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pressure: Option<f64>,
    /// An outlet's memory (s): the mean outflow its non-reflecting pressure is measured from
    /// follows the flow over this time (default: four times the sound takes to cross the
    /// domain along the face's axis).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub relax: Option<f64>,
}

const OPEN_KEYS: [&str; 6] = ["kind", "face", "velocity", "ramp", "pressure", "relax"];

/// A prescribed wall motion: a displacement s(t) from the wall's initial place.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Motion {
    /// s(t) = `amplitude` sin(2π t / `period`).
    Oscillate { amplitude: Vec<f64>, period: f64 },
    /// s(t) = `velocity` t.
    Translate { velocity: Vec<f64> },
}

/// The face names of a box, in their order: axis k's lower face, then its upper one.
pub const FACES: [&str; 6] = ["-x", "+x", "-y", "+y", "-z", "+z"];

/// The index of an axis name.
pub fn axis_index(key: &str, name: &str, dimension: usize) -> Result<usize> {
    match name {
        "x" => Ok(0),
        "y" => Ok(1),
        "z" if dimension == 3 => Ok(2),
        _ => Err(Error::invalid(
            key,
            format!("\"{name}\""),
            if dimension == 3 {
                "must be \"x\", \"y\" or \"z\""
            } else {
                "must be \"x\" or \"y\" (2D)"
            },
        )),
    }
}

/// Checks that `v` has `dimension` finite components.
pub fn vector(key: &str, v: &[f64], dimension: usize) -> Result<()> {
    if v.len() != dimension {
        return Err(Error::invalid(
            key,
            format!("{v:?}"),
            format!("needs {dimension} components (dimension = {dimension})"),
        ));
    }
    if v.iter().any(|x| !x.is_finite()) {
        return Err(Error::invalid(key, format!("{v:?}"), "components must be finite"));
    }
    Ok(())
}

impl ShapeKeys {
    /// Checks that the shape has its keys, and only those, with values in range; `at` is the
    /// table's dotted name.
    pub fn check(&self, at: &str, dimension: usize) -> Result<()> {
        // a polygon takes its outline from its vertices or a file: the one given is needed
        let outline = if self.file.is_some() { "file" } else { "vertices" };
        let needed: &[&str] = match self.shape {
            ShapeKind::Box => &BOX_KEYS,
            ShapeKind::Sphere => &SPHERE_KEYS,
            ShapeKind::Cylinder => &CYLINDER_KEYS,
            ShapeKind::Mesh => &MESH_KEYS,
            ShapeKind::Polygon => std::slice::from_ref(&outline),
        };
        let optional: &[&str] = if self.shape.model() { &PLACING_KEYS } else { &[] };
        let takes = || {
            let all: Vec<&str> = needed.iter().chain(optional).copied().collect();
            let mut all = all.join(", ");
            if self.shape == ShapeKind::Polygon {
                all = format!("vertices or file, {}", PLACING_KEYS.join(", "));
            }
            all
        };
        let name = self.shape.name();
        let dimensional = match self.shape {
            ShapeKind::Cylinder | ShapeKind::Mesh => {
                Some((3, "a cylinder or a mesh is 3D: in 2D use a \"sphere\" (a disc) or a \"polygon\""))
            }
            ShapeKind::Polygon => Some((2, "a polygon is 2D: in 3D use a \"mesh\" (an STL or OBJ file)")),
            _ => None,
        };
        if let Some((d, why)) = dimensional
            && d != dimension
        {
            return Err(Error::invalid(&format!("{at}.shape"), format!("\"{name}\""), why));
        }
        let given = [
            self.min.is_some(),
            self.max.is_some(),
            self.centre.is_some(),
            self.radius.is_some(),
            self.axis.is_some(),
            self.length.is_some(),
            self.file.is_some(),
            self.scale.is_some(),
            self.rotate.is_some(),
            self.translate.is_some(),
            self.vertices.is_some(),
        ];
        for (key, given) in SHAPE_KEYS.iter().zip(given) {
            if given && !needed.contains(key) && !optional.contains(key) {
                return Err(Error::invalid(
                    &format!("{at}.{key}"),
                    "",
                    format!("a {name} takes {}, not {key}", takes()),
                ));
            }
            if !given && needed.contains(key) {
                return Err(Error::invalid(
                    &format!("{at}.{key}"),
                    "(missing)",
                    format!("a {name} needs {}", needed.join(", ")),
                ));
            }
        }
        for (key, v) in [("min", &self.min), ("max", &self.max), ("centre", &self.centre)] {
            if let Some(v) = v {
                vector(&format!("{at}.{key}"), v, dimension)?;
            }
        }
        if let (Some(lo), Some(hi)) = (&self.min, &self.max)
            && let Some(k) = (0..dimension).find(|&k| hi[k] < lo[k])
        {
            return Err(Error::invalid(
                &format!("{at}.max"),
                format!("{hi:?}"),
                format!("lies below min = {lo:?} along axis {}", ["x", "y", "z"][k]),
            ));
        }
        if let Some(r) = self.radius {
            positive(&format!("{at}.radius"), r)?;
        }
        if let Some(l) = self.length {
            positive(&format!("{at}.length"), l)?;
        }
        if let Some(a) = &self.axis {
            axis_index(&format!("{at}.axis"), a, dimension)?;
        }
        self.check_placing(at, dimension)
    }

    /// A model's scale (positive, one or `dimension` factors), rotation (`dimension` = 3:
    /// three angles; 2: one), translation and vertices (at least three points of two
    /// coordinates).
    fn check_placing(&self, at: &str, dimension: usize) -> Result<()> {
        if let Some(s) = &self.scale {
            let key = format!("{at}.scale");
            let v = s.values(dimension);
            vector(&key, &v, dimension)?;
            if v.iter().any(|x| *x <= 0.0) {
                return Err(Error::invalid(
                    &key,
                    format!("{v:?}"),
                    "factors must be positive (a mirror image turns the model inside out)",
                ));
            }
        }
        if let Some(r) = &self.rotate {
            let key = format!("{at}.rotate");
            match (r, dimension) {
                (Scale::One(a), 2) if a.is_finite() => {}
                (Scale::PerAxis(v), 3) => vector(&key, v, 3)?,
                _ => {
                    return Err(Error::invalid(
                        &key,
                        "",
                        if dimension == 3 {
                            "takes three angles (degrees) about x, y and z, applied in that order: [ax, ay, az]"
                        } else {
                            "takes one angle (degrees) about z in 2D"
                        },
                    ));
                }
            }
        }
        if let Some(t) = &self.translate {
            vector(&format!("{at}.translate"), t, dimension)?;
        }
        if let Some(v) = &self.vertices {
            let key = format!("{at}.vertices");
            if v.len() < 3 {
                return Err(Error::invalid(&key, format!("{v:?}"), "a polygon needs at least three vertices"));
            }
            for p in v {
                vector(&key, p, 2)?;
            }
        }
        Ok(())
    }
}

impl Block {
    /// Range checks of a block named `name`.
    pub fn check(&self, name: &str, dimension: usize) -> Result<()> {
        let at = format!("blocks.{name}");
        self.shape.check(&at, dimension)?;
        if self.shape.shape == ShapeKind::Box
            && let (Some(lo), Some(hi)) = (&self.shape.min, &self.shape.max)
            && (0..dimension).any(|k| hi[k] <= lo[k])
        {
            return Err(Error::invalid(
                &format!("{at}.max"),
                format!("{hi:?}"),
                "a block must have a volume: max above min on every axis",
            ));
        }
        match &self.velocity {
            Some(VelocitySpec::Constant(v)) => vector(&format!("{at}.velocity"), v, dimension)?,
            Some(VelocitySpec::Field(f)) => f.check(&format!("{at}.velocity"), dimension)?,
            None => {}
        }
        match &self.pressure {
            Some(PressureSpec::Value(p)) if !p.is_finite() => {
                return Err(Error::invalid(&format!("{at}.pressure"), show(*p), "must be finite"));
            }
            Some(PressureSpec::Named(n)) if n != "hydrostatic" && n != "field" => {
                return Err(Error::invalid(
                    &format!("{at}.pressure"),
                    format!("\"{n}\""),
                    "must be a number (Pa), \"hydrostatic\" or \"field\"",
                ));
            }
            Some(PressureSpec::Named(n)) if n == "field" && !matches!(self.velocity, Some(VelocitySpec::Field(_))) => {
                return Err(Error::invalid(
                    &format!("{at}.pressure"),
                    "\"field\"",
                    "takes the pressure of a named velocity field, and the block has none",
                ));
            }
            _ => {}
        }
        Ok(())
    }
}

impl VelocityField {
    fn check(&self, key: &str, dimension: usize) -> Result<()> {
        match self {
            Self::Uniform { value } => vector(&format!("{key}.value"), value, dimension),
            Self::TaylorGreen { amplitude, wavelength } => {
                if !amplitude.is_finite() {
                    return Err(Error::invalid(&format!("{key}.amplitude"), show(*amplitude), "must be finite"));
                }
                positive(&format!("{key}.wavelength"), *wavelength).map(drop)
            }
            Self::Poiseuille {
                amplitude,
                direction,
                across,
            } => {
                if !amplitude.is_finite() {
                    return Err(Error::invalid(&format!("{key}.amplitude"), show(*amplitude), "must be finite"));
                }
                let d = axis_index(&format!("{key}.direction"), direction, dimension)?;
                if axis_index(&format!("{key}.across"), across, dimension)? == d {
                    return Err(Error::invalid(
                        &format!("{key}.across"),
                        format!("\"{across}\""),
                        "must differ from direction",
                    ));
                }
                Ok(())
            }
        }
    }
}

impl Boundary {
    /// Range checks of a boundary named `name`; `periodic` holds the domain's periodic axes.
    pub fn check(&self, name: &str, dimension: usize, periodic: &[bool]) -> Result<()> {
        let at = format!("boundaries.{name}");
        self.shape.check(&at, dimension)?;
        if !self.solid && !matches!(self.shape.shape, ShapeKind::Box) && !self.shape.shape.model() {
            return Err(Error::invalid(
                &format!("{at}.solid"),
                "false",
                format!(
                    "a {} boundary is an obstacle: set solid = true (only a box, a mesh or a polygon can hold fluid inside)",
                    self.shape.shape.name()
                ),
            ));
        }
        if let Some(faces) = &self.faces
            && self.shape.shape.model()
        {
            return Err(Error::invalid(
                &format!("{at}.faces"),
                format!("{faces:?}"),
                format!(
                    "a {} has walls all over its surface: leave faces out (a box has faces)",
                    self.shape.shape.name()
                ),
            ));
        }
        if let Some(faces) = &self.faces {
            if self.solid {
                return Err(Error::invalid(
                    &format!("{at}.faces"),
                    format!("{faces:?}"),
                    "a solid obstacle has walls all round: leave faces out",
                ));
            }
            if faces.is_empty() {
                return Err(Error::invalid(&format!("{at}.faces"), "[]", "name at least one face"));
            }
            for (i, f) in faces.iter().enumerate() {
                let k = FACES[..2 * dimension].iter().position(|n| n == f).ok_or_else(|| {
                    Error::invalid(
                        &format!("{at}.faces"),
                        format!("\"{f}\""),
                        format!("is not a face: faces are {}", FACES[..2 * dimension].join(", ")),
                    )
                })?;
                if faces[..i].contains(f) {
                    return Err(Error::invalid(
                        &format!("{at}.faces"),
                        format!("{faces:?}"),
                        format!("names {f} twice"),
                    ));
                }
                if periodic[k / 2] {
                    return Err(Error::invalid(
                        &format!("{at}.faces"),
                        format!("\"{f}\""),
                        format!("lies across the periodic axis {}: a periodic axis has no walls", &f[1..]),
                    ));
                }
            }
        } else if !self.solid
            && self.shape.shape == ShapeKind::Box
            && let Some(k) = (0..dimension).find(|&k| periodic[k])
        {
            return Err(Error::invalid(
                &format!("{at}.faces"),
                "(all)",
                format!(
                    "a box has walls on all faces by default, and axis {} is periodic: name the faces",
                    ["x", "y", "z"][k]
                ),
            ));
        }
        if let Some(v) = &self.velocity {
            vector(&format!("{at}.velocity"), v, dimension)?;
        }
        match &self.motion {
            Some(Motion::Oscillate { amplitude, period }) => {
                vector(&format!("{at}.motion.amplitude"), amplitude, dimension)?;
                positive(&format!("{at}.motion.period"), *period)?;
            }
            Some(Motion::Translate { velocity }) => vector(&format!("{at}.motion.velocity"), velocity, dimension)?,
            None => {}
        }
        if self.velocity.is_some() && self.motion.is_some() {
            return Err(Error::invalid(
                &format!("{at}.velocity"),
                format!("{:?}", self.velocity.as_deref().unwrap_or_default()),
                "give a sliding velocity (the particles stay) or a motion (they move), not both",
            ));
        }
        Ok(())
    }
}

/// Checks that each table of `tables` (blocks or boundaries, `kind` their name) uses only the
/// keys it may hold, so that a misspelt key is an error; serde cannot tell with flattened keys.
pub fn check_keys(table: &toml::Table) -> Result<()> {
    for (kind, one, allowed) in [("blocks", "block", &BLOCK_KEYS[..]), ("boundaries", "boundary", &BOUNDARY_KEYS[..])] {
        let Some(toml::Value::Table(entries)) = table.get(kind) else {
            continue;
        };
        for (name, entry) in entries {
            let toml::Value::Table(keys) = entry else {
                return Err(Error::invalid(
                    &format!("{kind}.{name}"),
                    entry,
                    format!("must be a table: [{kind}.{name}]"),
                ));
            };
            if kind == "boundaries"
                && let Some(open) = open_kind(entry)
            {
                if let Some(key) = keys.keys().find(|k| !OPEN_KEYS.contains(&k.as_str())) {
                    return Err(Error::invalid(
                        &format!("{kind}.{name}.{key}"),
                        &keys[key],
                        format!("unknown key: an {open} takes {}", OPEN_KEYS.join(", ")),
                    ));
                }
                continue;
            }
            if let Some(key) = keys
                .keys()
                .find(|k| !allowed.contains(&k.as_str()) && !SHAPE_KEYS.contains(&k.as_str()))
            {
                return Err(Error::invalid(
                    &format!("{kind}.{name}.{key}"),
                    &keys[key],
                    format!(
                        "unknown key: a {one} takes shape, {}, {}",
                        SHAPE_KEYS.join(", "),
                        allowed[1..].join(", ")
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// Named tables in name order.
pub type Named<T> = BTreeMap<String, T>;

impl super::Case {
    /// The kernel's support 2.5h.
    pub fn support(&self) -> f64 {
        crate::kernel::SUPPORT * self.particles.smoothing_ratio * self.particles.spacing
    }

    /// Checks of the domain, blocks and boundaries and of how they fit together.
    pub(super) fn check_scene(&self) -> Result<()> {
        let d = self.dimension;
        let dom = &self.domain;
        vector("domain.min", &dom.min, d)?;
        vector("domain.max", &dom.max, d)?;
        if let Some(k) = (0..d).find(|&k| dom.max[k] <= dom.min[k]) {
            return Err(Error::invalid(
                "domain.max",
                format!("{:?}", dom.max),
                format!("must lie above domain.min = {:?} along axis {}", dom.min, ["x", "y", "z"][k]),
            ));
        }
        if !dom.periodic.is_empty() && dom.periodic.len() != d {
            return Err(Error::invalid(
                "domain.periodic",
                format!("{:?}", dom.periodic),
                format!("needs {d} components (dimension = {d})"),
            ));
        }
        let periodic = self.periodic();
        for k in (0..d).filter(|&k| periodic[k]) {
            let length = dom.max[k] - dom.min[k];
            if length < 2.0 * self.support() {
                return Err(Error::invalid(
                    "domain.max",
                    format!("{:?}", dom.max),
                    format!(
                        "the periodic length along {} ({}) must hold the kernel support 2.5h twice (≥ {:.4e} m)",
                        ["x", "y", "z"][k],
                        show(length),
                        2.0 * self.support()
                    ),
                ));
            }
        }
        if self.blocks.is_empty() {
            return Err(Error::invalid(
                "blocks",
                "(none)",
                "a scene needs at least one fluid block: [blocks.NAME]",
            ));
        }
        // the key at fault is the corner that lies outside (a box), else the centre
        let inside = |at: String, shape: &ShapeKeys, what: &str, axes: &[bool]| -> Result<()> {
            let (lo, hi) = shape.bounds(d);
            let tol = 1e-9 * (0..d).map(|k| dom.max[k] - dom.min[k]).fold(0.0, f64::max);
            let (below, above) = (|k: usize| lo[k] < dom.min[k] - tol, |k: usize| hi[k] > dom.max[k] + tol);
            let Some(k) = (0..d).find(|&k| axes[k] && !periodic[k] && (below(k) || above(k))) else {
                return Ok(());
            };
            let (key, value) = match (shape.shape, below(k)) {
                (ShapeKind::Box, true) => ("min", &shape.min),
                (ShapeKind::Box, false) => ("max", &shape.max),
                _ => ("centre", &shape.centre),
            };
            Err(Error::invalid(
                &format!("{at}.{key}"),
                format!("{:?}", value.as_deref().unwrap_or_default()),
                format!(
                    "{what} reaches from {} to {} along {}, outside the domain ({} to {})",
                    show(lo[k]),
                    show(hi[k]),
                    ["x", "y", "z"][k],
                    show(dom.min[k]),
                    show(dom.max[k])
                ),
            ))
        };
        // a model's place is known once it is read ([`crate::scene::models`])
        for (name, b) in &self.blocks {
            b.check(name, d)?;
            if !b.shape.shape.model() {
                inside(format!("blocks.{name}"), &b.shape, &format!("block {name}"), &[true; 3])?;
            }
        }
        self.check_open(&periodic)?;
        for (name, b) in &self.boundaries {
            b.check(name, d, &periodic)?;
            if let Some(w) = &b.walls {
                w.check(&format!("boundaries.{name}.walls"))?;
            }
            if b.shape.shape.model() {
                continue;
            }
            // a container's box may reach beyond the domain along the axes it has no wall
            // across: there it sets only how far its walls reach (a lid over a tank's walls);
            // a solid may reach out of the domain (a rock half sunk in the floor), but must
            // meet it: only its wall particles within reach of the fluid are made
            let axes: Vec<bool> = match (&b.faces, b.solid) {
                (Some(faces), false) => (0..d).map(|k| faces.iter().any(|f| f.ends_with(["x", "y", "z"][k]))).collect(),
                (None, false) => vec![true; d],
                (_, true) => vec![false; d],
            };
            inside(format!("boundaries.{name}"), &b.shape, &format!("boundary {name}"), &axes)?;
            let (lo, hi) = b.shape.bounds(d);
            if b.solid
                && let Some(k) = (0..d).find(|&k| hi[k] <= dom.min[k] || lo[k] >= dom.max[k])
            {
                let key = if b.shape.shape == ShapeKind::Box { "min" } else { "centre" };
                let value = if key == "min" { &b.shape.min } else { &b.shape.centre };
                return Err(Error::invalid(
                    &format!("boundaries.{name}.{key}"),
                    format!("{:?}", value.as_deref().unwrap_or_default()),
                    format!(
                        "solid {name} lies wholly outside the domain along {} (it spans {} to {}, the domain {} to {})",
                        ["x", "y", "z"][k],
                        show(lo[k]),
                        show(hi[k]),
                        show(dom.min[k]),
                        show(dom.max[k])
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The open boundaries: each on a face of the domain across an axis that does not wrap,
    /// one per face; an inlet with a velocity into the domain along the face's normal (or a
    /// field across the face), an outlet with a pressure; an inlet needs an outlet.
    fn check_open(&self, periodic: &[bool]) -> Result<()> {
        let d = self.dimension;
        let mut taken: BTreeMap<usize, &str> = BTreeMap::new();
        for (name, b) in &self.boundaries.open {
            let at = format!("boundaries.{name}");
            let face = FACES[..2 * d].iter().position(|f| *f == b.face).ok_or_else(|| {
                Error::invalid(
                    &format!("{at}.face"),
                    format!("\"{}\"", b.face),
                    format!("must be one of {}", FACES[..2 * d].join(", ")),
                )
            })?;
            let (axis, inward) = (face / 2, if face % 2 == 0 { 1.0 } else { -1.0 });
            if periodic[axis] {
                return Err(Error::invalid(
                    &format!("{at}.face"),
                    format!("\"{}\"", b.face),
                    format!(
                        "the domain is periodic along {}: fluid that leaves there comes back at the other side, and no face is open",
                        ["x", "y", "z"][axis]
                    ),
                ));
            }
            if let Some(other) = taken.insert(face, name) {
                return Err(Error::invalid(
                    &format!("{at}.face"),
                    format!("\"{}\"", b.face),
                    format!("boundaries.{other} is open on that face already"),
                ));
            }
            let only = |key: &str, given: bool, why: &str| -> Result<()> {
                if given {
                    Err(Error::invalid(&format!("{at}.{key}"), "(given)", why))
                } else {
                    Ok(())
                }
            };
            match b.kind {
                OpenKind::Inlet => {
                    only(
                        "pressure",
                        b.pressure.is_some(),
                        "an inlet takes its pressure from the fluid; an outlet prescribes one",
                    )?;
                    only("relax", b.relax.is_some(), "only an outlet has a memory of its outflow")?;
                    if let Some(r) = b.ramp {
                        positive(&format!("{at}.ramp"), r)?;
                    }
                    let key = format!("{at}.velocity");
                    match &b.velocity {
                        None => {
                            return Err(Error::invalid(
                                &key,
                                "(none)",
                                "an inlet needs a velocity: a vector into the domain, or { field = \"poiseuille\", amplitude = ... }",
                            ));
                        }
                        Some(VelocitySpec::Constant(v)) => {
                            vector(&key, v, d)?;
                            if v[axis] * inward <= 0.0 {
                                return Err(Error::invalid(
                                    &key,
                                    format!("{v:?}"),
                                    format!(
                                        "must point into the domain through face {} ({}{} > 0)",
                                        b.face,
                                        if inward > 0.0 { "+" } else { "-" },
                                        ["x", "y", "z"][axis]
                                    ),
                                ));
                            }
                            if (0..d).any(|k| k != axis && v[k] != 0.0) {
                                return Err(Error::invalid(
                                    &key,
                                    format!("{v:?}"),
                                    format!(
                                        "must be normal to face {}: only its {} component may be non-zero",
                                        b.face,
                                        ["x", "y", "z"][axis]
                                    ),
                                ));
                            }
                        }
                        Some(VelocitySpec::Field(f @ VelocityField::Poiseuille { amplitude, direction, .. })) => {
                            f.check(&key, d)?;
                            if *direction != ["x", "y", "z"][axis] {
                                return Err(Error::invalid(
                                    &format!("{key}.direction"),
                                    format!("\"{direction}\""),
                                    format!("an inlet on face {} drives the flow along {}", b.face, ["x", "y", "z"][axis]),
                                ));
                            }
                            positive(&format!("{key}.amplitude"), *amplitude)?;
                        }
                        Some(VelocitySpec::Field(_)) => {
                            return Err(Error::invalid(
                                &key,
                                "(a field)",
                                "an inlet's field is \"poiseuille\" (its amplitude the peak speed into the domain), or give a vector",
                            ));
                        }
                    }
                }
                OpenKind::Outlet => {
                    only(
                        "velocity",
                        b.velocity.is_some(),
                        "an outlet takes its velocity from the fluid; an inlet prescribes one",
                    )?;
                    only("ramp", b.ramp.is_some(), "only an inlet's velocity ramps up")?;
                    if let Some(p) = b.pressure.filter(|p| !p.is_finite()) {
                        return Err(Error::invalid(&format!("{at}.pressure"), show(p), "must be finite"));
                    }
                    if let Some(r) = b.relax {
                        positive(&format!("{at}.relax"), r)?;
                    }
                }
            }
        }
        let kinds = |k: OpenKind| self.boundaries.open.iter().filter(move |(_, b)| b.kind == k).map(|(n, _)| n);
        if let (Some(inlet), None) = (kinds(OpenKind::Inlet).next(), kinds(OpenKind::Outlet).next()) {
            return Err(Error::invalid(
                &format!("boundaries.{inlet}.kind"),
                "\"inlet\"",
                "an inlet needs an outlet: with the other faces closed, the mass it brings would grow without bound (add a boundary with kind = \"outlet\")",
            ));
        }
        Ok(())
    }

    /// Whether each axis of the domain wraps.
    pub fn periodic(&self) -> Vec<bool> {
        if self.domain.periodic.is_empty() {
            vec![false; self.dimension]
        } else {
            self.domain.periodic.clone()
        }
    }
}

impl ShapeKeys {
    /// The bounding box of a checked shape made from numbers (a model's is known once it is
    /// read: empty here).
    pub fn bounds(&self, dimension: usize) -> (Vec<f64>, Vec<f64>) {
        match self.shape {
            ShapeKind::Mesh | ShapeKind::Polygon => (Vec::new(), Vec::new()),
            ShapeKind::Box => (self.min.clone().unwrap_or_default(), self.max.clone().unwrap_or_default()),
            ShapeKind::Sphere | ShapeKind::Cylinder => {
                let c = self.centre.clone().unwrap_or_default();
                let r = self.radius.unwrap_or(0.0);
                let axis = self.axis.as_deref().and_then(|a| axis_index("", a, dimension).ok());
                let half = |k: usize| if Some(k) == axis { 0.5 * self.length.unwrap_or(0.0) } else { r };
                (
                    (0..dimension).map(|k| c[k] - half(k)).collect(),
                    (0..dimension).map(|k| c[k] + half(k)).collect(),
                )
            }
        }
    }
}
