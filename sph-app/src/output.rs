//! Frame output, written atomically (temporary file, then rename).

use sph_core::Particles;
use sph_kernels::prelude::*;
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

/// Writes frame `frame` as `dir/frame_NNNNN.csv`: a `# t = …` line, then
/// `id,kind,x,y[,z],vx,vy[,vz],rho,p[,T]` for every particle (kind 0 = fluid, 1 = wall; `T`
/// only when the scene has a temperature field).
pub fn write_csv_frame<V: SphVector>(dir: &Path, frame: usize, time: f64, p: &Particles<V>) -> std::io::Result<()> {
    let axes = ["x", "y", "z"];
    let mut s = String::with_capacity(64 * p.len() + 128);
    s.push_str(&format!("# t = {time}\nid,kind"));
    for a in &axes[..V::DIM] {
        s.push_str(&format!(",{a}"));
    }
    for a in &axes[..V::DIM] {
        s.push_str(&format!(",v{a}"));
    }
    let temperature = p.scalar_handle(sph_core::fields::names::TEMPERATURE).ok().map(|h| p.scalar(h));
    s.push_str(if temperature.is_some() { ",rho,p,T\n" } else { ",rho,p\n" });
    for i in 0..p.len() {
        s.push_str(&format!("{},{}", p.ids()[i], u8::from(i >= p.n_fluid())));
        for k in 0..V::DIM {
            s.push_str(&format!(",{}", p.x()[i].component(k)));
        }
        for k in 0..V::DIM {
            s.push_str(&format!(",{}", p.v()[i].component(k)));
        }
        s.push_str(&format!(",{},{}", p.rho()[i], p.p()[i]));
        if let Some(t) = temperature {
            s.push_str(&format!(",{}", t[i]));
        }
        s.push('\n');
    }
    write_atomic(&dir.join(format!("frame_{frame:05}.csv")), s.as_bytes())
}
