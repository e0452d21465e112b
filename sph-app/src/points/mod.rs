//! Particles from a point file: CSV, VTK XML (`.vtp`, `.vtu`) or legacy VTK (`.vtk`).
//!
//! The file's extension picks the reader. Each point becomes one particle of volume `dx^d`
//! (the scene's spacing), so the points should lie on a lattice of that spacing, or close to
//! one. VTK points always have three coordinates; a 2D scene takes x and y and requires
//! z = 0. Only the positions are read: any point data in the file is ignored.

mod csv;
mod vtk_legacy;
mod vtk_xml;

pub use csv::read_csv;

/// The largest point file read (4 GiB: 180 million points as binary f64, 60 million as
/// text): a hostile or mistaken path (a device, a huge log) is an error, not an unbounded
/// allocation.
pub const MAX_POINT_FILE_BYTES: u64 = 4 << 30;

/// The bytes of `file`, if it is a regular file of at most [`MAX_POINT_FILE_BYTES`].
pub(crate) fn read_bounded(file: &str) -> Result<Vec<u8>, String> {
    let meta = std::fs::metadata(file).map_err(|e| format!("{file}: {e}"))?;
    if !meta.is_file() {
        return Err(format!("{file}: not a regular file; a point file must be a CSV or VTK file"));
    }
    if meta.len() > MAX_POINT_FILE_BYTES {
        return Err(format!(
            "{file}: {} bytes, more than the {MAX_POINT_FILE_BYTES} bytes a point file may have",
            meta.len()
        ));
    }
    std::fs::read(file).map_err(|e| format!("{file}: {e}"))
}

/// The point-file extensions [`read_points`] understands.
pub const EXTENSIONS: [&str; 4] = ["csv", "vtp", "vtu", "vtk"];

/// Reads the points of `file` for a `d`-dimensional scene, by its extension: `.csv` (see
/// [`read_csv`]), `.vtp` / `.vtu` (VTK XML PolyData or UnstructuredGrid, in any of VTK's
/// encodings: ascii, base64 binary, raw or base64 appended, uncompressed or zlib) or `.vtk`
/// (legacy VTK, ASCII or BINARY). The error names the file and says what was wrong.
pub fn read_points(file: &str, d: usize) -> Result<Vec<Vec<f64>>, String> {
    let ext = std::path::Path::new(file).extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    let xyz = match ext.as_str() {
        "csv" => return read_csv(file, d),
        "vtp" | "vtu" => vtk_xml::read(file)?,
        "vtk" => vtk_legacy::read(file)?,
        _ => {
            return Err(format!(
                "{file}: unknown point-file type `.{ext}`; valid: {}",
                EXTENSIONS.map(|e| format!(".{e}")).join(", ")
            ));
        }
    };
    to_dimension(file, xyz, d)
}

/// Keeps the first `d` coordinates of each VTK point, checking that they are finite and, in
/// 2D, that the dropped z is zero.
fn to_dimension(file: &str, xyz: Vec<[f64; 3]>, d: usize) -> Result<Vec<Vec<f64>>, String> {
    if xyz.is_empty() {
        return Err(format!("{file}: no points"));
    }
    xyz.into_iter()
        .enumerate()
        .map(|(k, x)| {
            if x.iter().any(|c| !c.is_finite()) {
                return Err(format!("{file}: point {k} = {x:?} is not finite"));
            }
            if d < 3 && x[2] != 0.0 {
                return Err(format!(
                    "{file}: point {k} has z = {}, but the scene is {d}D: its points need z = 0",
                    x[2]
                ));
            }
            Ok(x[..d].to_vec())
        })
        .collect()
}

/// The 1-based line of byte `pos` in `bytes`, for error messages.
fn line_of(bytes: &[u8], pos: usize) -> usize {
    1 + bytes[..pos.min(bytes.len())].iter().filter(|&&b| b == b'\n').count()
}

/// Reads `n` values of a VTK scalar type from `bytes`, little- or big-endian, as f64.
fn decode_reals(bytes: &[u8], vtk_type: Scalar, little_endian: bool, n: usize) -> Result<Vec<f64>, String> {
    let size = vtk_type.size();
    if n.checked_mul(size).is_none_or(|need| bytes.len() < need) {
        return Err(format!("holds {} bytes, too few for {n} values of {vtk_type:?}", bytes.len()));
    }
    Ok(bytes[..n * size]
        .chunks_exact(size)
        .map(|c| {
            let mut b = [0u8; 8];
            b[..size].copy_from_slice(c);
            if !little_endian {
                b[..size].reverse();
            }
            match vtk_type {
                Scalar::F32 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
                Scalar::F64 => f64::from_le_bytes(b),
            }
        })
        .collect())
}

/// The coordinate types a point file may use.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Scalar {
    F32,
    F64,
}

impl Scalar {
    fn size(self) -> usize {
        match self {
            Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }
}

/// Groups a flat list of coordinates into points.
fn triples(flat: &[f64]) -> Vec<[f64; 3]> {
    flat.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect()
}
