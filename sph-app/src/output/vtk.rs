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

/// A vector field padded to 3 components (VTK's vectors are 3D; 2D runs get z = 0).
fn vector_array<V: SphVector>(name: &str, values: &[V]) -> Array {
    let mut bytes = Vec::with_capacity(values.len() * 3 * std::mem::size_of::<V::Real>());
    real_bytes(
        values.iter().flat_map(|v| (0..3).map(move |k| if k < V::DIM { v.component(k) } else { V::Real::zero() })),
        &mut bytes,
    );
    Array { name: name.into(), vtk_type: vtk_real::<V::Real>(), components: 3, bytes }
}

fn scalar_array<R: Real>(name: &str, values: &[R]) -> Array {
    let mut bytes = Vec::with_capacity(std::mem::size_of_val(values));
    real_bytes(values.iter().copied(), &mut bytes);
    Array { name: name.into(), vtk_type: vtk_real::<R>(), components: 1, bytes }
}

fn vtk_real<R: Real>() -> &'static str {
    if R::NAME == "f32" { "Float32" } else { "Float64" }
}

/// Writes the particles `range` of `p` as a VTK XML PolyData file at `path`, atomically: one
/// vertex per particle; point data `id` (the stable global id), `velocity`, `acceleration`,
/// `rho`, `p`, `mass` and every optional field in the store (vectors padded to 3
/// components), in the store's precision; the simulated time as the field `TimeValue`.
pub fn write_vtp<V: SphVector>(path: &Path, time: f64, p: &Particles<V>, range: Range<usize>) -> std::io::Result<()> {
    let n = range.len();
    let mut point_data = vec![
        Array {
            name: "id".into(),
            vtk_type: "UInt64",
            components: 1,
            bytes: p.ids()[range.clone()].iter().flat_map(|i| i.to_le_bytes()).collect(),
        },
        vector_array("velocity", &p.v()[range.clone()]),
        vector_array("acceleration", &p.a()[range.clone()]),
        scalar_array("rho", &p.rho()[range.clone()]),
        scalar_array("p", &p.p()[range.clone()]),
        scalar_array("mass", &p.m()[range.clone()]),
    ];
    let extra = p.extra();
    for name in extra.scalar_names() {
        let h = extra.scalar_handle(name).expect("a listed field exists");
        point_data.push(scalar_array(name, &extra.scalar(h)[range.clone()]));
    }
    for name in extra.vector_names() {
        let h = extra.vector_handle(name).expect("a listed field exists");
        point_data.push(vector_array(name, &extra.vector(h)[range.clone()]));
    }
    let points = vector_array("Points", &p.x()[range.clone()]);
    let ints = |f: &dyn Fn(usize) -> i64| (0..n).flat_map(|i| f(i).to_le_bytes()).collect::<Vec<u8>>();
    let connectivity =
        Array { name: "connectivity".into(), vtk_type: "Int64", components: 1, bytes: ints(&|i| i as i64) };
    let offsets = Array { name: "offsets".into(), vtk_type: "Int64", components: 1, bytes: ints(&|i| i as i64 + 1) };

    let mut xml = String::with_capacity(4096);
    let mut blob: Vec<u8> = Vec::with_capacity(
        point_data.iter().map(|a| a.bytes.len() + 8).sum::<usize>() + points.bytes.len() + 16 * n + 32,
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
    xml.push_str("<?xml version=\"1.0\"?>\n");
    xml.push_str(r#"<VTKFile type="PolyData" version="1.0" byte_order="LittleEndian" header_type="UInt64">"#);
    xml.push_str("\n  <PolyData>\n");
    let _ = writeln!(
        xml,
        r#"    <FieldData><DataArray type="Float64" Name="TimeValue" NumberOfTuples="1" format="ascii">{time:e}</DataArray></FieldData>"#
    );
    let _ = writeln!(
        xml,
        r#"    <Piece NumberOfPoints="{n}" NumberOfVerts="{n}" NumberOfLines="0" NumberOfStrips="0" NumberOfPolys="0">"#
    );
    xml.push_str("      <PointData Scalars=\"rho\" Vectors=\"velocity\">\n");
    for a in &point_data {
        element(&mut xml, a, "        ");
    }
    xml.push_str("      </PointData>\n      <Points>\n");
    element(&mut xml, &points, "        ");
    xml.push_str("      </Points>\n      <Verts>\n");
    element(&mut xml, &connectivity, "        ");
    element(&mut xml, &offsets, "        ");
    xml.push_str("      </Verts>\n    </Piece>\n  </PolyData>\n  <AppendedData encoding=\"raw\">\n   _");
    let mut bytes = xml.into_bytes();
    bytes.extend_from_slice(&blob);
    bytes.extend_from_slice(b"\n  </AppendedData>\n</VTKFile>\n");
    write_atomic(path, &bytes)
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
