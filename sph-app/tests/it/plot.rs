//! Plots: a drawn plot is a real PNG.

use sph_app::plot::{Plot, Series, draw};

/// A plot is a real PNG of the requested size (signature, IHDR width and height).
#[test]
fn draws_a_png() {
    let dir = std::env::temp_dir().join(format!("sph-plot-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let plot = Plot {
        file: "parabola".into(),
        title: "y = x²".into(),
        x_label: "x (m)".into(),
        y_label: "y (m)".into(),
        series: vec![
            Series {
                name: "exact".into(),
                points: (0..50).map(|i| (i as f64 / 49.0, (i as f64 / 49.0).powi(2))).collect(),
                line: true,
                colour: 0,
            },
            Series { name: "samples".into(), points: vec![(0.5, 0.26), (0.9, 0.8)], line: false, colour: 1 },
        ],
    };
    let path = draw(&plot, &dir).unwrap_or_else(|e| panic!("{e}"));
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    let be = |i: usize| u32::from_be_bytes(bytes[i..i + 4].try_into().unwrap());
    assert_eq!((be(16), be(20)), (800, 560));
    assert!(bytes.len() > 5_000, "an almost empty image: {} bytes", bytes.len());
    let _ = std::fs::remove_dir_all(&dir);
}
