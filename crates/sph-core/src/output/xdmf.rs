//! The XDMF file beside `snapshots.h5`: a temporal collection of Polyvertex grids, one per
//! `Step#N`, the surface of each model boundary (a temporal collection of Triangle or Polyline
//! grids, on the same vertices where it keeps its place), and the background grid as a CoRectMesh with
//! cell-centred averages, so that ParaView and VisIt open the whole series.
//!
//! ParaView 5.11's Xdmf3 readers (`Xdmf3ReaderS`, `Xdmf3ReaderT`) read neither an `X_Y` or
//! `X_Y_Z` geometry nor a `JOIN` function (no points, or a crash in 2D), and give a Polyvertex
//! topology without connectivity no points: so the group `xdmf` holds, for each `Step#N`, its
//! positions and velocities as N × 3 datasets (z = 0 in 2D; outside the `Step#N` groups, whose
//! 1-D datasets are all that `H5PartReader` reads) and one list of vertex indices, and the
//! data items name their `DataType`. A `z` of zeros in 2D is what ParaView's `H5PartReader`
//! needs for a flat picture (it takes some other dataset as z otherwise).

use std::fmt::Write as _;

use crate::GridShape;

/// The element type of a dataset.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Number {
    F64,
    U8,
    U32,
}

impl Number {
    fn xdmf(self) -> &'static str {
        match self {
            Self::F64 => r#"DataType="Float" Precision="8""#,
            Self::U8 => r#"DataType="UChar" Precision="1""#,
            Self::U32 => r#"DataType="UInt" Precision="4""#,
        }
    }
}

/// What the HDF5 file holds.
pub struct Description<'a> {
    /// The HDF5 file's name, relative to the XDMF file.
    pub h5: &'a str,
    /// `TimeValue` and particle count of `Step#0`, `Step#1`, …
    pub steps: &'a [(f64, usize)],
    /// The length of the vertex list `xdmf/vertices`: a step of another count (particles have
    /// left the domain) has its own, `xdmf/Step#N/vertices`.
    pub vertices: usize,
    /// The datasets of every step beside the positions (`vx` among them: a velocity vector).
    pub datasets: &'a [(&'static str, Number)],
    /// The model boundaries' surfaces.
    pub surfaces: &'a [Surface<'a>],
    pub grid: Option<Grid<'a>>,
}

/// A model boundary's surface: `cells` cells of `nodes` vertex indices each, in
/// `xdmf/surface_NAME_cells`, over `vertices` vertices: in `xdmf/surface_NAME_vertices` where it
/// keeps its place, else in `xdmf/Step#N/surface_NAME` at each step.
pub struct Surface<'a> {
    pub name: &'a str,
    pub nodes: usize,
    pub cells: usize,
    pub vertices: usize,
    pub moves: bool,
}

/// The names within group `xdmf` of a surface's cells and of its vertices (those of a surface
/// that keeps its place, or of one step's of one that moves).
pub fn surface_cells(name: &str) -> String {
    format!("surface_{name}_cells")
}

pub fn surface_vertices(name: &str, moves: bool) -> String {
    if moves {
        format!("surface_{name}")
    } else {
        format!("surface_{name}_vertices")
    }
}

/// The background grid: groups `grid/<group>` each holding the same cell datasets, shaped
/// as the cells with axis 0 fastest (HDF5 dimensions z, y, x).
pub struct Grid<'a> {
    pub shape: &'a GridShape,
    pub groups: &'a [&'static str],
    pub datasets: &'a [&'static str],
}

/// The group of the arrays below: `xdmf/vertices`, `xdmf/Step#N/position`, `…/velocity`.
pub const GROUP: &str = "xdmf";
/// The datasets of the vertex indices (one per file), and of the positions and velocities as
/// N × 3 arrays (one each per step).
pub const VERTICES: &str = "vertices";
pub const POSITION: &str = "position";
pub const VELOCITY: &str = "velocity";

/// The path within group `xdmf` of the vertex list of step `step` of `n` particles, where the
/// shared list has `shared` entries.
pub fn vertices_of(step: usize, n: usize, shared: usize) -> String {
    if n == shared {
        VERTICES.to_string()
    } else {
        format!("Step#{step}/{VERTICES}")
    }
}

/// The XDMF (version 3) text.
pub fn text(d: &Description) -> String {
    let mut x = String::from("<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n  <Domain>\n");
    x += "    <Grid Name=\"particles\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
    let item = |x: &mut String, indent: &str, dims: &str, number: Number, path: &str| {
        let _ = writeln!(
            x,
            "{indent}<DataItem Dimensions=\"{dims}\" {} Format=\"HDF\">{}:{path}</DataItem>",
            number.xdmf(),
            d.h5
        );
    };
    for (step, &(time, n)) in d.steps.iter().enumerate() {
        let _ = writeln!(x, "      <Grid Name=\"Step#{step}\" GridType=\"Uniform\">");
        let _ = writeln!(x, "        <Time Value=\"{time:e}\"/>");
        let _ = writeln!(
            x,
            "        <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"{n}\" NodesPerElement=\"1\">"
        );
        let vertices = vertices_of(step, n, d.vertices);
        item(&mut x, "          ", &n.to_string(), Number::U32, &format!("/{GROUP}/{vertices}"));
        x += "        </Topology>\n        <Geometry GeometryType=\"XYZ\">\n";
        let rows = format!("{n} 3");
        item(
            &mut x,
            "          ",
            &rows,
            Number::F64,
            &format!("/{GROUP}/Step#{step}/{POSITION}"),
        );
        x += "        </Geometry>\n";
        for (name, number) in d.datasets {
            let _ = writeln!(x, "        <Attribute Name=\"{name}\" AttributeType=\"Scalar\" Center=\"Node\">");
            item(&mut x, "          ", &n.to_string(), *number, &format!("/Step#{step}/{name}"));
            x += "        </Attribute>\n";
        }
        if d.datasets.iter().any(|(name, _)| *name == "vx") {
            x += "        <Attribute Name=\"velocity\" AttributeType=\"Vector\" Center=\"Node\">\n";
            item(
                &mut x,
                "          ",
                &rows,
                Number::F64,
                &format!("/{GROUP}/Step#{step}/{VELOCITY}"),
            );
            x += "        </Attribute>\n";
        }
        x += "      </Grid>\n";
    }
    x += "    </Grid>\n";
    for f in d.surfaces {
        let topology = if f.nodes == 3 { "Triangle" } else { "Polyline" };
        let grid = |x: &mut String, indent: &str, name: &str, time: f64, vertices: &str| {
            let _ = writeln!(x, "{indent}<Grid Name=\"{name}\" GridType=\"Uniform\">");
            let _ = writeln!(x, "{indent}  <Time Value=\"{time:e}\"/>");
            let _ = writeln!(
                x,
                "{indent}  <Topology TopologyType=\"{topology}\" NumberOfElements=\"{}\" NodesPerElement=\"{}\">",
                f.cells, f.nodes
            );
            let cells = format!("{} {}", f.cells, f.nodes);
            item(
                x,
                &format!("{indent}    "),
                &cells,
                Number::U32,
                &format!("/{GROUP}/{}", surface_cells(f.name)),
            );
            let _ = writeln!(x, "{indent}  </Topology>\n{indent}  <Geometry GeometryType=\"XYZ\">");
            item(x, &format!("{indent}    "), &format!("{} 3", f.vertices), Number::F64, vertices);
            let _ = writeln!(x, "{indent}  </Geometry>\n{indent}</Grid>");
        };
        // a temporal collection whether it moves or not: ParaView's Xdmf3 readers leave out a
        // grid without a time beside a temporal collection
        let _ = writeln!(
            x,
            "    <Grid Name=\"{}\" GridType=\"Collection\" CollectionType=\"Temporal\">",
            f.name
        );
        for (step, &(time, _)) in d.steps.iter().enumerate() {
            let vertices = match f.moves {
                true => format!("/{GROUP}/Step#{step}/{}", surface_vertices(f.name, true)),
                false => format!("/{GROUP}/{}", surface_vertices(f.name, false)),
            };
            grid(&mut x, "      ", &format!("{}#{step}", f.name), time, &vertices);
        }
        x += "    </Grid>\n";
    }
    if let Some(g) = &d.grid {
        let reversed = |v: Vec<String>| v.into_iter().rev().collect::<Vec<_>>().join(" ");
        let dims = g.shape.dims.len();
        let cells = reversed(g.shape.dims.iter().map(|n| n.to_string()).collect());
        let nodes = reversed(g.shape.dims.iter().map(|n| (n + 1).to_string()).collect());
        let origin = reversed(g.shape.origin.iter().map(|o| format!("{o:e}")).collect());
        let spacing = reversed(vec![format!("{:e}", g.shape.cell_size); dims]);
        let (topology, geometry) = if dims == 3 {
            ("3DCoRectMesh", "ORIGIN_DXDYDZ")
        } else {
            ("2DCoRectMesh", "ORIGIN_DXDY")
        };
        x += "    <Grid Name=\"background_grid\" GridType=\"Uniform\">\n";
        let _ = writeln!(x, "      <Topology TopologyType=\"{topology}\" Dimensions=\"{nodes}\"/>");
        let _ = writeln!(x, "      <Geometry GeometryType=\"{geometry}\">");
        for values in [origin, spacing] {
            let _ = writeln!(
                x,
                "        <DataItem Dimensions=\"{dims}\" {} Format=\"XML\">{values}</DataItem>",
                Number::F64.xdmf()
            );
        }
        x += "      </Geometry>\n";
        for group in g.groups {
            for name in g.datasets {
                let _ = writeln!(
                    x,
                    "      <Attribute Name=\"{name}_{group}\" AttributeType=\"Scalar\" Center=\"Cell\">"
                );
                item(&mut x, "        ", &cells, Number::F64, &format!("/grid/{group}/{name}"));
                x += "      </Attribute>\n";
            }
        }
        x += "    </Grid>\n";
    }
    x += "  </Domain>\n</Xdmf>\n";
    x
}
