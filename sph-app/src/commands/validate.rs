//! `sph validate [CASE…] [--quick] [--format table|json]`.

use super::Format;
use crate::validate::{CaseOptions, ShiftingChoice, SurfaceTensionChoice, cases, run_case};
use clap::Args;

/// Arguments of `sph validate`.
#[derive(Debug, Args)]
pub struct ValidateArgs {
    /// Cases to run (default: all).
    pub cases: Vec<String>,
    /// The coarse versions (looser stated tolerances), as run by the tests.
    #[arg(long)]
    pub quick: bool,
    /// Overrides every case's spacing (m), for convergence studies.
    #[arg(long)]
    pub spacing: Option<f64>,
    /// Runs the (single) case on this variant of its scene file.
    #[arg(long)]
    pub scene: Option<std::path::PathBuf>,
    /// Overrides every case's kernel, in scene syntax (`WendlandC4`, `QuinticSpline`, …).
    #[arg(long, value_parser = parse_kernel)]
    pub kernel: Option<sph_kernels::KernelKind>,
    /// Overrides every case's h/dx.
    #[arg(long)]
    pub h_over_dx: Option<f64>,
    /// Replaces each case's particle shifting / transport velocity, for the comparison of
    /// the options.
    #[arg(long, value_enum)]
    pub shifting: Option<ShiftingChoice>,
    /// Replaces the surface-tension model of the cases that have one (the droplets), for the
    /// comparison of the models.
    #[arg(long, value_enum)]
    pub surface_tension: Option<SurfaceTensionChoice>,
    /// Runs the cases with this pressure solver instead of their scenes' weakly-compressible
    /// one (the fluid at rest density, the step from the flow speed).
    #[arg(long, value_enum)]
    pub solver: Option<crate::scene::SolverChoice>,
    /// Draw each case against its reference as PNG files in this folder.
    #[arg(long)]
    pub plots: Option<std::path::PathBuf>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    pub format: Format,
}

/// Parses a kernel given on the command line in scene syntax, or says which are valid.
pub(crate) fn parse_kernel(s: &str) -> Result<sph_kernels::KernelKind, String> {
    ron::from_str(s).map_err(|e| format!("`{s}` is not a kernel ({e}); valid: CubicSpline, QuinticSpline, WendlandC2, WendlandC4, WendlandC6, Gaussian(...)"))
}

/// Runs the cases; exit code 0 if all pass, 1 if any fails, 2 for an unknown case.
pub fn run(args: &ValidateArgs) -> u8 {
    let all = cases();
    for c in &args.cases {
        if !all.iter().any(|k| k.name == c) {
            let names: Vec<&str> = all.iter().map(|k| k.name).collect();
            eprintln!("error: unknown case `{c}`; valid: {}", names.join(", "));
            return 2;
        }
    }
    if args.scene.is_some() && args.cases.len() != 1 {
        eprintln!("error: --scene needs exactly one case, e.g. `sph validate poiseuille-2d --scene my.ron`");
        return 2;
    }
    let mut ok = true;
    if args.format == Format::Table {
        println!("| case | particles | error | tolerance | pass | wall s | metric |");
        println!("|---|---|---|---|---|---|---|");
    }
    for case in all.iter().filter(|c| args.cases.is_empty() || args.cases.iter().any(|n| n == c.name)) {
        match run_case(
            case,
            &CaseOptions {
                scene: args.scene.clone(),
                quick: args.quick,
                spacing: args.spacing,
                h_over_dx: args.h_over_dx,
                kernel: args.kernel,
                shifting: args.shifting,
                surface_tension: args.surface_tension,
                solver: args.solver,
                plots: args.plots.is_some(),
                ..Default::default()
            },
        ) {
            Ok(r) => {
                ok &= r.pass;
                if let Some(dir) = &args.plots {
                    let _ = std::fs::create_dir_all(dir);
                    for plot in &r.plots {
                        match crate::plot::draw(plot, dir) {
                            Ok(path) => eprintln!("plot: {}", path.display()),
                            Err(e) => {
                                eprintln!("error: {e}");
                                ok = false;
                            }
                        }
                    }
                }
                match args.format {
                    Format::Json => println!("{}", serde_json::to_string(&r).unwrap_or_default()),
                    Format::Table => {
                        println!(
                            "| {} | {} | {:.4} | {} | {} | {:.1} | {} |",
                            r.case,
                            r.particles,
                            r.error,
                            r.tolerance,
                            if r.pass { "pass" } else { "FAIL" },
                            r.wall_s,
                            r.metric
                        );
                        for (name, pass, detail) in &r.checks {
                            println!("|   | | | | {} | | {name}: {detail} |", if *pass { "pass" } else { "FAIL" });
                        }
                        for d in &r.details {
                            println!("|   | | | | | | {d} |");
                        }
                    }
                }
            }
            Err(e) => {
                eprintln!("error: {}: {e}", case.name);
                ok = false;
            }
        }
    }
    if ok { 0 } else { 1 }
}
