//! `sph tradeoff CASE [--quick] [--kernel K]… [--h-over-dx R,…] [--spacing DX,…]
//! [--neighbors KIND]… [--precision f32,f64] [--out DIR]`: a validation case over a grid of
//! knobs, its error against its stepping time, the Pareto front marked; writes
//! `DIR/tradeoff-CASE.csv`, `.md` and `.png`.

use crate::scene::Precision;
use crate::validate::tradeoff::{Knobs, csv, markdown, plot, sweep};
use crate::validate::{CaseOptions, cases};
use clap::Args;
use std::path::PathBuf;

/// Arguments of `sph tradeoff`.
#[derive(Debug, Args)]
pub struct TradeoffArgs {
    /// The validation case (`sph validate` lists them).
    pub case: String,
    /// The coarse version of the case (its quick spacing unless `--spacing` is given).
    #[arg(long)]
    pub quick: bool,
    /// A kernel, in scene syntax (`WendlandC2`, `CubicSpline`, …); repeat for several.
    #[arg(long = "kernel")]
    pub kernels: Vec<String>,
    /// h/dx values, comma-separated.
    #[arg(long, value_delimiter = ',')]
    pub h_over_dx: Vec<f64>,
    /// Spacings (m), comma-separated.
    #[arg(long = "spacing", value_delimiter = ',')]
    pub spacings: Vec<f64>,
    /// A neighbour strategy in scene syntax (`Grid`, `"StoredList(rebuild_every: 10)"`,
    /// `Auto`); repeat for several.
    #[arg(long = "neighbors")]
    pub neighbors: Vec<String>,
    /// Precisions, comma-separated: f32, f64.
    #[arg(long = "precision", value_delimiter = ',')]
    pub precisions: Vec<String>,
    /// Folder for the CSV, markdown and PNG (default `tradeoff`).
    #[arg(long, default_value = "tradeoff")]
    pub out: PathBuf,
}

fn parse_all<T>(
    values: &[String],
    what: &str,
    valid: &str,
    parse: impl Fn(&str) -> Option<T>,
) -> Result<Vec<T>, String> {
    values.iter().map(|v| parse(v).ok_or_else(|| format!("{what} `{v}` is not valid; valid: {valid}"))).collect()
}

/// Runs the sweep; exit code 0 when it ran (whatever the errors), 1 if the files cannot be
/// written, 2 for bad arguments.
pub fn run(args: &TradeoffArgs) -> u8 {
    let all = cases();
    let Some(case) = all.iter().find(|c| c.name == args.case) else {
        let names: Vec<&str> = all.iter().map(|k| k.name).collect();
        eprintln!("error: unknown case `{}`; valid: {}", args.case, names.join(", "));
        return 2;
    };
    let knobs = (|| -> Result<Knobs, String> {
        Ok(Knobs {
            kernels: parse_all(
                &args.kernels,
                "--kernel",
                "CubicSpline, QuinticSpline, WendlandC2, WendlandC4, WendlandC6, Gaussian(cutoff: 3.0)",
                |s| ron::from_str(s).ok(),
            )?,
            h_over_dx: args.h_over_dx.clone(),
            spacings: args.spacings.clone(),
            neighbors: parse_all(
                &args.neighbors,
                "--neighbors",
                "Grid, KdTree, StoredList(skin: 0.1, rebuild_every: 10), Auto",
                |s| ron::from_str(s).ok(),
            )?,
            precisions: parse_all(&args.precisions, "--precision", "f32, f64", |s| {
                match s.to_ascii_lowercase().as_str() {
                    "f32" => Some(Precision::F32),
                    "f64" => Some(Precision::F64),
                    _ => None,
                }
            })?,
        })
    })();
    let knobs = match knobs {
        Ok(k) => k,
        Err(e) => {
            eprintln!("error: {e}");
            return 2;
        }
    };
    let base = CaseOptions { quick: args.quick, ..Default::default() };
    let points = sweep(case, &base, &knobs, |p| {
        eprintln!(
            "{} {} h/dx {} dx {} {} {}: error {:.3e}, {:.2} s",
            case.name, p.kernel, p.h_over_dx, p.spacing, p.neighbors, p.precision, p.error, p.wall_s
        )
    });
    let table = markdown(&points);
    print!("{table}");
    let write = || -> Result<(), String> {
        std::fs::create_dir_all(&args.out).map_err(|e| format!("{}: {e}", args.out.display()))?;
        let stem = args.out.join(format!("tradeoff-{}", case.name));
        crate::output::write_atomic(&stem.with_extension("csv"), csv(&points).as_bytes())
            .and_then(|_| crate::output::write_atomic(&stem.with_extension("md"), table.as_bytes()))
            .map_err(|e| format!("{}: {e}", stem.display()))?;
        crate::plot::draw(&plot(case.name, &points), &args.out)?;
        Ok(())
    };
    match write() {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("error: {e}");
            1
        }
    }
}
