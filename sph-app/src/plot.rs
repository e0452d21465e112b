//! PNG line and scatter plots (plotters) of a validation case against its reference.
//!
//! Text is drawn with a TrueType font read at run time: `$SPH_PLOT_FONT`, else DejaVu Sans
//! (Debian's `fonts-dejavu-core`, which `.ci/run` installs where it is missing). plotters'
//! own `ttf` feature would link fontconfig at build time; its pure-Rust `ab_glyph` renderer
//! needs only the font file.

use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// One data series: its legend name and points; drawn as a line or as markers.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// Legend entry.
    pub name: String,
    /// (x, y) points, in order for a line.
    pub points: Vec<(f64, f64)>,
    /// A line (true) or markers (false).
    pub line: bool,
    /// The colour, an index into the palette (a simulated series and its reference share one).
    pub colour: usize,
}

/// A plot: file name (without `.png`), title, axis labels with units, series.
#[derive(Clone, Debug, PartialEq)]
pub struct Plot {
    /// The file name, without `.png`.
    pub file: String,
    /// The title.
    pub title: String,
    /// The x-axis label (with unit).
    pub x_label: String,
    /// The y-axis label (with unit).
    pub y_label: String,
    /// The series.
    pub series: Vec<Series>,
}

const FONT_PATHS: [&str; 2] =
    ["/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf", "/usr/share/fonts/TTF/DejaVuSans.ttf"];

/// Registers the font once; the error says how to get one.
fn font() -> Result<(), String> {
    static FONT: OnceLock<Result<(), String>> = OnceLock::new();
    FONT.get_or_init(|| {
        let candidates: Vec<String> =
            std::env::var("SPH_PLOT_FONT").ok().into_iter().chain(FONT_PATHS.iter().map(|s| s.to_string())).collect();
        let bytes = candidates.iter().find_map(|p| std::fs::read(p).ok()).ok_or_else(|| {
            format!(
                "no font for the plot labels: tried {}; install fonts-dejavu-core or set SPH_PLOT_FONT to a .ttf file",
                candidates.join(", ")
            )
        })?;
        let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
        plotters::style::register_font("sans-serif", FontStyle::Normal, bytes)
            .map_err(|_| "the font file is not a TrueType font".to_string())
    })
    .clone()
}

/// Draws `plot` as `dir/FILE.png` (800 × 560); returns the path.
pub fn draw(plot: &Plot, dir: &Path) -> Result<PathBuf, String> {
    font()?;
    let path = dir.join(format!("{}.png", plot.file));
    let all = plot.series.iter().flat_map(|s| s.points.iter()).filter(|(x, y)| x.is_finite() && y.is_finite());
    let (x0, x1, y0, y1) = all
        .fold((f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY), |b, &(x, y)| {
            (b.0.min(x), b.1.max(x), b.2.min(y), b.3.max(y))
        });
    if !(x0.is_finite() && y0.is_finite()) {
        return Err(format!("{}: no finite data to plot", plot.file));
    }
    let pad = |lo: f64, hi: f64| {
        let d = if hi > lo { 0.05 * (hi - lo) } else { 0.5 * lo.abs().max(1.0) };
        (lo - d, hi + d)
    };
    let ((x0, x1), (y0, y1)) = (pad(x0, x1), pad(y0, y1));
    let e = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
    {
        let root = BitMapBackend::new(&path, (800, 560)).into_drawing_area();
        root.fill(&WHITE).map_err(|x| e(&x))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(&plot.title, ("sans-serif", 22))
            .margin(14)
            .x_label_area_size(46)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|x| e(&x))?;
        chart
            .configure_mesh()
            .x_desc(&plot.x_label)
            .y_desc(&plot.y_label)
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 17))
            .draw()
            .map_err(|x| e(&x))?;
        let colours = [BLUE, RED, GREEN, MAGENTA, CYAN, BLACK];
        for s in &plot.series {
            let c = colours[s.colour % colours.len()];
            let pts = s.points.iter().copied().filter(|(x, y)| x.is_finite() && y.is_finite());
            let drawn = if s.line {
                chart.draw_series(LineSeries::new(pts, c.stroke_width(2))).map_err(|x| e(&x))?
            } else {
                chart.draw_series(pts.map(|p| Circle::new(p, 2, c.filled()))).map_err(|x| e(&x))?
            };
            drawn.label(&s.name).legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(3)));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 15))
            .draw()
            .map_err(|x| e(&x))?;
        root.present().map_err(|x| e(&x))?;
    }
    Ok(path)
}
