//! Frame output, written atomically (temporary file, then rename): VTK XML PolyData frames
//! with a `.pvd` collection for ParaView ([`vtk`]), or CSV dumps ([`csv`]).

pub mod csv;
pub mod vtk;

pub use csv::write_csv_frame;
pub use vtk::{Collection, write_pvtu, write_vtp, write_vtu};

use std::io::Write;
use std::path::Path;

/// Writes `path` atomically: the bytes go to `path.tmp`, which is then renamed over `path`,
/// so a killed run never leaves a half-written file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = path.with_extension("tmp");
    {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
    }
    std::fs::rename(&tmp, path)
}
