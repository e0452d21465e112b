//! `sph kernels`: the kernel table.

use clap::{Args, ValueEnum};
use sph_kernels::{Kernel, KernelKind, lattice_moments};
use std::io::Write;

/// Output format of `sph kernels`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// A markdown table.
    #[default]
    Table,
    /// Comma-separated values with a header line.
    Csv,
}

/// Arguments of `sph kernels`.
#[derive(Debug, Args)]
pub struct KernelsArgs {
    /// Spatial dimension (1, 2 or 3).
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u8).range(1..=3))]
    pub dim: u8,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    pub format: Format,
}

/// The h/dx values at which the lattice Shepard error is tabulated.
pub const H_OVER_DX: [f64; 6] = [1.0, 1.2, 1.5, 2.0, 2.5, 3.0];

/// Writes the table: per kernel its support κ, σ_d, W(0), W at q = 0.5 and 1 (h = 1), and the
/// lattice Shepard error `Σ V W − 1` at each of [`H_OVER_DX`].
pub fn run(args: &KernelsArgs, out: &mut impl Write) -> std::io::Result<()> {
    let dim = args.dim as usize;
    let shep: Vec<String> = H_OVER_DX.iter().map(|r| format!("shepard_h/dx={r}")).collect();
    let header = ["kernel", "kappa", "sigma", "W(0)", "W(0.5)", "W(1)"];
    match args.format {
        Format::Table => {
            writeln!(out, "Kernels in {dim}D (h = 1; Shepard error Σ V W − 1 at a lattice node)\n")?;
            writeln!(out, "| {} | {} |", header.join(" | "), shep.join(" | "))?;
            writeln!(out, "|{}", "---|".repeat(header.len() + shep.len()))?;
        }
        Format::Csv => writeln!(out, "{},{}", header.join(","), shep.join(","))?,
    }
    for kind in KernelKind::ALL {
        let s = kind.sigma(dim);
        let vals = [kind.kappa(), s, s * kind.f(0.0, dim), s * kind.f(0.5, dim), s * kind.f(1.0, dim)];
        let cells: Vec<String> = vals.iter().map(|v| format!("{v:.6}")).collect();
        let errs: Vec<String> =
            H_OVER_DX.iter().map(|&r| format!("{:+.2e}", lattice_moments(kind, r, dim).shepard_error)).collect();
        match args.format {
            Format::Table => writeln!(out, "| {} | {} | {} |", kind.name(), cells.join(" | "), errs.join(" | "))?,
            Format::Csv => writeln!(out, "{},{},{}", kind.name(), cells.join(","), errs.join(","))?,
        }
    }
    Ok(())
}
