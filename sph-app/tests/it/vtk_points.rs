//! Particles from VTK point files: the files in `tests/data/points/` were written by VTK
//! itself (`make_fixtures.py` there, VTK 9.7 through its Python package) in every encoding
//! its XML and legacy writers offer; each must read back as the 4 × 3 lattice of spacing 0.1
//! at corner (0.05, 0.05) that the script wrote. Our own `.vtp` frames must read back bit
//! for bit, and bad files must give errors, never a panic.

use glam::DVec3;
use sph_app::output::write_vtp;
use sph_app::points::read_points;
use sph_core::{ParticleInit, Particles};
use std::path::PathBuf;

fn fixture(name: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/points").join(name).display().to_string()
}

fn lattice() -> Vec<[f64; 2]> {
    (0..3).flat_map(|j| (0..4).map(move |i| [0.05 + 0.1 * i as f64, 0.05 + 0.1 * j as f64])).collect()
}

/// Every VTK encoding reads back as the lattice: to f64 round-off for the f64 files, to f32
/// round-off (6e-8 relative) for the Float32 ones, and to the 6 significant digits that
/// VTK's legacy ASCII writer prints.
#[test]
fn every_vtk_encoding_reads_back_as_the_lattice_it_holds() {
    let cases = [
        ("ascii.vtp", 1e-15),
        ("binary.vtp", 3e-8),
        ("binary_zlib.vtp", 1e-15),
        ("appended_raw_zlib.vtp", 1e-15),
        ("appended_base64.vtp", 3e-8),
        ("appended_base64_zlib.vtp", 1e-15),
        ("appended_raw.vtu", 1e-15),
        ("legacy_ascii.vtk", 1e-6),
        ("legacy_binary.vtk", 1e-15),
    ];
    for (name, tol) in cases {
        let points = read_points(&fixture(name), 2).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(points.len(), 12, "{name}");
        for (got, want) in points.iter().zip(lattice()) {
            for k in 0..2 {
                assert!((got[k] - want[k]).abs() <= tol, "{name}: {got:?} vs {want:?}");
            }
        }
        // in 3D the z = 0 of the file is kept
        let points = read_points(&fixture(name), 3).unwrap();
        assert!(points.iter().all(|x| x.len() == 3 && x[2] == 0.0), "{name}");
    }
}

/// A 3D frame written by `sph` (raw appended, Float64) reads back bit for bit.
#[test]
fn our_frames_read_back_bit_for_bit() {
    let dir = std::env::temp_dir().join(format!("sph-vtk-points-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut p = Particles::<DVec3>::new();
    for k in 0..50 {
        let f = k as f64;
        let x = DVec3::new(0.1 * f, (0.37 * f).sin(), 1.0 / (1.0 + f));
        p.add_fluid(ParticleInit { x, v: DVec3::ZERO, m: 1.0, rho: 1000.0 });
    }
    let file = dir.join("frame.vtp");
    write_vtp(&file, 0.5, &p, 10..40).unwrap();
    let points = read_points(&file.display().to_string(), 3).unwrap();
    let want: Vec<Vec<f64>> = p.x()[10..40].iter().map(|x| x.to_array().to_vec()).collect();
    assert_eq!(points, want);
    // a 3D frame does not fit a 2D scene: its z is not zero
    let e = read_points(&file.display().to_string(), 2).unwrap_err();
    assert!(e.contains("point 0 has z = ") && e.contains("scene is 2D"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Broken files: truncated, corrupted or of the wrong kind, each a message naming the file.
#[test]
fn broken_vtk_files_are_errors_not_panics() {
    let dir = std::env::temp_dir().join(format!("sph-vtk-broken-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let write = |name: &str, bytes: &[u8]| {
        let f = dir.join(name);
        std::fs::write(&f, bytes).unwrap();
        f.display().to_string()
    };
    let expect = |file: &str, needle: &str| {
        let e = read_points(file, 2).unwrap_err();
        assert!(e.starts_with(file) && e.contains(needle), "{file}: `{e}` should mention `{needle}`");
    };
    // every prefix of every fixture is an error or, for the few that still hold all points, the lattice
    for name in
        ["ascii.vtp", "binary_zlib.vtp", "appended_raw_zlib.vtp", "appended_base64_zlib.vtp", "legacy_binary.vtk"]
    {
        let bytes = std::fs::read(fixture(name)).unwrap();
        let ext = name.rsplit('.').next().unwrap();
        for cut in (0..bytes.len()).step_by(7) {
            let f = write(&format!("cut.{ext}"), &bytes[..cut]);
            if let Ok(points) = read_points(&f, 2) {
                assert_eq!(points.len(), 12, "{name} cut at {cut}");
            }
        }
        // and so is every single flipped byte
        for at in (0..bytes.len()).step_by(5) {
            let mut b = bytes.clone();
            b[at] ^= 0x5a;
            let f = write(&format!("flip.{ext}"), &b);
            let _ = read_points(&f, 2);
        }
    }
    let ascii = String::from_utf8(std::fs::read(fixture("ascii.vtp")).unwrap()).unwrap();
    expect(
        &write("comp.vtp", ascii.replace("NumberOfComponents=\"3\"", "NumberOfComponents=\"2\"").as_bytes()),
        "points need 3",
    );
    expect(
        &write(
            "type.vtp",
            ascii.replace("type=\"Float64\" Name=\"Points\"", "type=\"Int32\" Name=\"Points\"").as_bytes(),
        ),
        "valid are Float32 and Float64",
    );
    expect(
        &write("short.vtp", ascii.replace("NumberOfPoints=\"12\"", "NumberOfPoints=\"13\"").as_bytes()),
        "NumberOfPoints needs 39",
    );
    expect(&write("nan.vtp", ascii.replacen("0.05 0.05 0", "nan 0.05 0", 1).as_bytes()), "is not finite");
    let zlib = String::from_utf8_lossy(&std::fs::read(fixture("binary_zlib.vtp")).unwrap()).into_owned();
    expect(
        &write("lz4.vtp", zlib.replace("vtkZLibDataCompressor", "vtkLZ4DataCompressor").as_bytes()),
        "not supported",
    );
    expect(&write("empty.vtp", b"<VTKFile type=\"ImageData\"><ImageData></ImageData></VTKFile>"), "no points");
    expect(&write("none.vtp", b"hello"), "not a VTK XML file");
    expect(&write("none.vtk", b"hello\n"), "not a legacy VTK file");
    expect(&write("pts.ply", b"ply\n"), "valid: .csv, .vtp, .vtu, .vtk");
    let _ = std::fs::remove_dir_all(&dir);
}
