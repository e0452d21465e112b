//! VTK XML PolyData frames (`.vtp`, raw binary appended data) and the `.pvd` collection that
//! lets ParaView open a run as one animation.
//!
//! Written by hand rather than with a crate: the format needed is one element tree and one
//! binary blob (VTK's "XML File Formats" reference, vtk.org, §"Serial XML file formats" and
//! "AppendedData"), and the one Rust VTK crate (vtkio) had no release since 2021 and
//! allocates a copy of every array. The files are proven with VTK itself: `.ci/run` installs
//! the `vtk` Python package and `sph-app/tests/it/vtk_readback.rs` reads a frame back with it.

use super::write_atomic;
use sph_core::Particles;
use sph_kernels::prelude::*;
use std::fmt::Write as _;
use std::ops::Range;
use std::path::Path;

/// One array of the appended block: its XML attributes and its little-endian bytes.
struct Array {
    name: String,
    vtk_type: &'static str,
    components: usize,
    bytes: Vec<u8>,
}

fn real_bytes<R: Real>(values: impl Iterator<Item = R>, out: &mut Vec<u8>) {
    if R::NAME == "f32" {
        values.for_each(|v| out.extend_from_slice(&(v.as_f64() as f32).to_le_bytes()));
    } else {
        values.for_each(|v| out.extend_from_slice(&v.as_f64().to_le_bytes()));
    }
}

/// A vector field padded to 3 components (VTK's vectors are 3D; 2D runs get z = 0), at `idx`.
fn vector_array<V: SphVector>(name: &str, values: &[V], idx: &[usize]) -> Array {
    let mut bytes = Vec::with_capacity(idx.len() * 3 * std::mem::size_of::<V::Real>());
    real_bytes(
        idx.iter()
            .map(|&i| values[i])
            .flat_map(|v| (0..3).map(move |k| if k < V::DIM { v.component(k) } else { V::Real::zero() })),
        &mut bytes,
    );
    Array { name: name.into(), vtk_type: vtk_real::<V::Real>(), components: 3, bytes }
}

fn scalar_array<R: Real>(name: &str, values: &[R], idx: &[usize]) -> Array {
    let mut bytes = Vec::with_capacity(idx.len() * std::mem::size_of::<R>());
    real_bytes(idx.iter().map(|&i| values[i]), &mut bytes);
    Array { name: name.into(), vtk_type: vtk_real::<R>(), components: 1, bytes }
}

fn vtk_real<R: Real>() -> &'static str {
    if R::NAME == "f32" { "Float32" } else { "Float64" }
}

/// The point data of the particles `idx` of `p`: `id` (the stable global id), `velocity`,
/// `acceleration`, `rho`, `p`, `mass` and every optional field in the store (vectors padded
/// to 3 components), in the store's precision.
fn point_data<V: SphVector>(p: &Particles<V>, idx: &[usize]) -> Vec<Array> {
    let mut point_data = vec![
        Array {
            name: "id".into(),
            vtk_type: "UInt64",
            components: 1,
            bytes: idx.iter().flat_map(|&i| p.ids()[i].to_le_bytes()).collect(),
        },
        vector_array("velocity", p.v(), idx),
        vector_array("acceleration", p.a(), idx),
        scalar_array("rho", p.rho(), idx),
        scalar_array("p", p.p(), idx),
        scalar_array("mass", p.m(), idx),
    ];
    let extra = p.extra();
    for name in extra.scalar_names() {
        let h = extra.scalar_handle(name).expect("a listed field exists");
        point_data.push(scalar_array(name, extra.scalar(h), idx));
    }
    for name in extra.vector_names() {
        let h = extra.vector_handle(name).expect("a listed field exists");
        point_data.push(vector_array(name, extra.vector(h), idx));
    }
    point_data
}

/// The VTK XML data set a frame is written as: PolyData (`.vtp`, one vertex per particle)
/// for a run in one process, UnstructuredGrid (`.vtu`, one `VTK_VERTEX` cell per particle)
/// for a rank's piece of a distributed run, which the `.pvtu` beside it assembles.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Grid {
    Poly,
    Unstructured,
}

/// Writes the particles `range` of `p` as a VTK XML PolyData file at `path`, atomically: one
/// vertex per particle; point data `id` (the stable global id), `velocity`, `acceleration`,
/// `rho`, `p`, `mass` and every optional field in the store (vectors padded to 3
/// components), in the store's precision; the simulated time as the field `TimeValue`.
pub fn write_vtp<V: SphVector>(path: &Path, time: f64, p: &Particles<V>, range: Range<usize>) -> std::io::Result<()> {
    write_points(path, time, p, &range.collect::<Vec<_>>(), Grid::Poly)
}

/// Writes the particles `idx` of `p` as a VTK XML UnstructuredGrid file (`.vtu`) at `path`,
/// atomically, with the point data of [`write_vtp`] and one `VTK_VERTEX` cell per particle:
/// one rank's piece of a distributed run's frame ([`write_pvtu`]).
pub fn write_vtu<V: SphVector>(path: &Path, time: f64, p: &Particles<V>, idx: &[usize]) -> std::io::Result<()> {
    write_points(path, time, p, idx, Grid::Unstructured)
}

fn write_points<V: SphVector>(
    path: &Path,
    time: f64,
    p: &Particles<V>,
    idx: &[usize],
    grid: Grid,
) -> std::io::Result<()> {
    let n = idx.len();
    let point_data = point_data(p, idx);
    let points = vector_array("Points", p.x(), idx);
    let ints = |f: &dyn Fn(usize) -> i64| (0..n).flat_map(|i| f(i).to_le_bytes()).collect::<Vec<u8>>();
    let connectivity =
        Array { name: "connectivity".into(), vtk_type: "Int64", components: 1, bytes: ints(&|i| i as i64) };
    let offsets = Array { name: "offsets".into(), vtk_type: "Int64", components: 1, bytes: ints(&|i| i as i64 + 1) };
    // VTK_VERTEX = 1
    let types = Array { name: "types".into(), vtk_type: "UInt8", components: 1, bytes: vec![1u8; n] };

    let mut xml = String::with_capacity(4096);
    let mut blob: Vec<u8> = Vec::with_capacity(
        point_data.iter().map(|a| a.bytes.len() + 8).sum::<usize>() + points.bytes.len() + 17 * n + 40,
    );
    let mut element = |xml: &mut String, a: &Array, indent: &str| {
        let _ = writeln!(
            xml,
            r#"{indent}<DataArray type="{}" Name="{}" NumberOfComponents="{}" format="appended" offset="{}"/>"#,
            a.vtk_type,
            a.name,
            a.components,
            blob.len()
        );
        blob.extend_from_slice(&(a.bytes.len() as u64).to_le_bytes());
        blob.extend_from_slice(&a.bytes);
    };
    let kind = match grid {
        Grid::Poly => "PolyData",
        Grid::Unstructured => "UnstructuredGrid",
    };
    xml.push_str("<?xml version=\"1.0\"?>\n");
    let _ = write!(xml, r#"<VTKFile type="{kind}" version="1.0" byte_order="LittleEndian" header_type="UInt64">"#);
    let _ = writeln!(xml, "\n  <{kind}>");
    let _ = writeln!(
        xml,
        r#"    <FieldData><DataArray type="Float64" Name="TimeValue" NumberOfTuples="1" format="ascii">{time:e}</DataArray></FieldData>"#
    );
    match grid {
        Grid::Poly => {
            let _ = writeln!(
                xml,
                r#"    <Piece NumberOfPoints="{n}" NumberOfVerts="{n}" NumberOfLines="0" NumberOfStrips="0" NumberOfPolys="0">"#
            );
        }
        Grid::Unstructured => {
            let _ = writeln!(xml, r#"    <Piece NumberOfPoints="{n}" NumberOfCells="{n}">"#);
        }
    }
    xml.push_str("      <PointData Scalars=\"rho\" Vectors=\"velocity\">\n");
    for a in &point_data {
        element(&mut xml, a, "        ");
    }
    xml.push_str("      </PointData>\n      <Points>\n");
    element(&mut xml, &points, "        ");
    match grid {
        Grid::Poly => {
            xml.push_str("      </Points>\n      <Verts>\n");
            element(&mut xml, &connectivity, "        ");
            element(&mut xml, &offsets, "        ");
            xml.push_str("      </Verts>\n");
        }
        Grid::Unstructured => {
            xml.push_str("      </Points>\n      <Cells>\n");
            element(&mut xml, &connectivity, "        ");
            element(&mut xml, &offsets, "        ");
            element(&mut xml, &types, "        ");
            xml.push_str("      </Cells>\n");
        }
    }
    let _ = write!(xml, "    </Piece>\n  </{kind}>\n  <AppendedData encoding=\"raw\">\n   _");
    let mut bytes = xml.into_bytes();
    bytes.extend_from_slice(&blob);
    bytes.extend_from_slice(b"\n  </AppendedData>\n</VTKFile>\n");
    write_atomic(path, &bytes)
}

/// Writes the parallel UnstructuredGrid file (`.pvtu`) at `path`, atomically, that assembles
/// the pieces `pieces` (file names relative to it, one per rank, written by [`write_vtu`]
/// from stores with `p`'s field layout) into one data set, as ParaView and VTK's
/// `vtkXMLPUnstructuredGridReader` read it (VTK's "XML File Formats", §"Parallel XML file
/// formats").
pub fn write_pvtu<V: SphVector>(path: &Path, p: &Particles<V>, pieces: &[String]) -> std::io::Result<()> {
    let mut xml = String::from("<?xml version=\"1.0\"?>\n");
    xml.push_str(r#"<VTKFile type="PUnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64">"#);
    xml.push_str("\n  <PUnstructuredGrid GhostLevel=\"0\">\n    <PPointData Scalars=\"rho\" Vectors=\"velocity\">\n");
    for a in point_data(p, &[]) {
        let _ = writeln!(
            xml,
            r#"      <PDataArray type="{}" Name="{}" NumberOfComponents="{}"/>"#,
            a.vtk_type, a.name, a.components
        );
    }
    xml.push_str("    </PPointData>\n    <PPoints>\n");
    let _ = writeln!(xml, r#"      <PDataArray type="{}" NumberOfComponents="3"/>"#, vtk_real::<V::Real>());
    xml.push_str("    </PPoints>\n");
    for f in pieces {
        let _ = writeln!(xml, r#"    <Piece Source="{f}"/>"#);
    }
    xml.push_str("  </PUnstructuredGrid>\n</VTKFile>\n");
    write_atomic(path, xml.as_bytes())
}

/// A ParaView data collection (`.pvd`): the frames written so far with their simulated times.
/// Rewritten atomically after each frame, so a killed run leaves a collection that lists
/// exactly the frames on disk.
#[derive(Clone, Debug, Default)]
pub struct Collection {
    entries: Vec<(f64, String)>,
}

impl Collection {
    /// Adds the frame file `file` (relative to the collection) at time `t` and rewrites the
    /// collection at `path`.
    pub fn push_and_write(&mut self, path: &Path, t: f64, file: &str) -> std::io::Result<()> {
        self.entries.push((t, file.to_string()));
        let mut s = String::from(
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n",
        );
        for (t, f) in &self.entries {
            let _ = writeln!(s, r#"    <DataSet timestep="{t:e}" group="" part="0" file="{f}"/>"#);
        }
        s.push_str("  </Collection>\n</VTKFile>\n");
        write_atomic(path, s.as_bytes())
    }
    /// A collection that already lists `entries` (time, file), as when resuming a run.
    pub fn from_entries(entries: impl Iterator<Item = (f64, String)>) -> Self {
        Self { entries: entries.collect() }
    }
    /// The frames listed so far: (time, file).
    pub fn entries(&self) -> &[(f64, String)] {
        &self.entries
    }
    /// The frames listed so far.
    pub fn len(&self) -> usize {
        self.entries.len()
    }
    /// Whether no frame is listed.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }
}
