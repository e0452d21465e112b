//! `sph scene --example NAME`: prints a commented example scene to start from.

use clap::Args;

/// The shipped scenes, by name: each is a commented, working scene (the validation cases run
/// them), so a printed example runs as it is.
pub const EXAMPLES: &[(&str, &str, &str)] = &[
    (
        "dam-break-2d",
        "2D dam break, WCSPH with Adami walls (the README's main job)",
        include_str!("../../../scenes/dam_break_2d.ron"),
    ),
    (
        "dam-break-3d",
        "3D dam break in a closed tank (the peers' benchmark scene)",
        include_str!("../../../scenes/dam_break_3d.ron"),
    ),
    (
        "dam-break-3d-dfsph",
        "the 3D dam break with DFSPH and the cubic spline at h/dx = 1 (SPlisHSPlasH's setup)",
        include_str!("../../../scenes/dam_break_3d_dfsph.ron"),
    ),
    (
        "hydrostatic-2d",
        "a water column at rest, settling under damping",
        include_str!("../../../scenes/hydrostatic_2d.ron"),
    ),
    (
        "poiseuille-2d",
        "start-up channel flow between plates, periodic in x",
        include_str!("../../../scenes/poiseuille_2d.ron"),
    ),
    (
        "taylor-green-2d",
        "decaying Taylor–Green vortex, periodic box, particle shifting",
        include_str!("../../../scenes/taylor_green_2d.ron"),
    ),
    (
        "heat-conduction-2d",
        "two slabs at different temperatures exchanging heat",
        include_str!("../../../scenes/heat_conduction_2d.ron"),
    ),
    (
        "laplace-droplet-2d",
        "a square droplet pulled round by surface tension (CSF)",
        include_str!("../../../scenes/laplace_droplet_2d.ron"),
    ),
    (
        "laplace-droplet-3d",
        "a cube droplet pulled into a sphere (CSF)",
        include_str!("../../../scenes/laplace_droplet_3d.ron"),
    ),
];

/// Arguments of `sph scene`.
#[derive(Debug, Args)]
pub struct SceneArgs {
    /// Print this example scene (see `--list`).
    #[arg(long)]
    pub example: Option<String>,
    /// List the examples.
    #[arg(long)]
    pub list: bool,
}

/// Prints an example or the list; 2 for an unknown name.
pub fn run(args: &SceneArgs) -> u8 {
    let list = || EXAMPLES.iter().map(|(n, what, _)| format!("  {n:20} {what}")).collect::<Vec<_>>().join("\n");
    match &args.example {
        Some(name) => match EXAMPLES.iter().find(|(n, _, _)| n == name) {
            Some((_, _, text)) => {
                print!("{text}");
                0
            }
            None => {
                eprintln!("error: no example `{name}`; valid:\n{}", list());
                2
            }
        },
        None => {
            println!("examples (sph scene --example NAME > my_scene.ron):\n{}", list());
            0
        }
    }
}
