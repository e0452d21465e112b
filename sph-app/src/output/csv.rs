//! CSV particle dumps (the `format: Csv` option).

use super::write_atomic;
use sph_core::Particles;
use sph_kernels::prelude::*;
use std::path::Path;

/// Writes the particles `range` of `p` (a range or a list of indices) to `path` (atomically): a `# t = …` line, then
/// `id,kind,x,y[,z],vx,vy[,vz],rho,p[,T]` per particle (kind 0 = fluid, 1 = wall; `T` only
/// when the scene has a temperature field).
pub fn write_csv_frame<V: SphVector>(
    path: &Path,
    time: f64,
    p: &Particles<V>,
    range: impl IntoIterator<Item = usize>,
) -> std::io::Result<()> {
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
    for i in range {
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
    write_atomic(path, s.as_bytes())
}
