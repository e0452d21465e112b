//! What the criterion benches share: a shipped scene set up for timing.

use sph_app::build::parse_scene;
use sph_app::commands::bench::rescale_to;
use sph_app::commands::scene::EXAMPLES;
use sph_app::scene::{OutputFormat, Precision, Scene};
use sph_neighbors::NeighborKind;

/// The shipped scene `name` in `precision`, with `neighbors`, no output or probes, rescaled
/// to about `particles` fluid particles.
pub fn shipped_scene(name: &str, precision: Precision, particles: usize, neighbors: NeighborKind) -> Scene {
    let text = EXAMPLES.iter().find(|(n, _, _)| *n == name).expect("a shipped scene").2;
    let mut s = parse_scene(text, name).expect("the shipped scene parses");
    s.precision = precision;
    s.neighbors = neighbors;
    s.output.format = OutputFormat::None;
    s.probes.clear();
    rescale_to(&mut s, particles);
    s
}
