//! Prints the Shepard-sum error `Σ_b V_b W_ab − 1` at a lattice node for every kernel and
//! dimension over a range of h/dx, and its maximum over the kernel's usual h/dx range
//! (sampled every 0.05). Run: `cargo run --release -p sph-kernels --example shepard_table`.
use sph_kernels::{Kernel, KernelKind, lattice_moments};

fn main() {
    let ratios = [1.0, 1.2, 1.3, 1.5, 1.7, 2.0, 2.5, 3.0];
    let head: Vec<String> = ratios.iter().map(|r| format!("{r:>9}")).collect();
    println!("| kernel | dim | {} | usual h/dx | max over usual range |", head.join(" | "));
    println!("|---|---|{}---|---|", "---|".repeat(ratios.len()));
    for kind in KernelKind::ALL {
        let (lo, hi) = kind.h_over_dx_range();
        for dim in 1..=3 {
            let row: Vec<String> =
                ratios.iter().map(|&r| format!("{:+.2e}", lattice_moments(kind, r, dim).shepard_error)).collect();
            let steps = ((hi - lo) / 0.05).round() as usize;
            let max = (0..=steps)
                .map(|i| lattice_moments(kind, lo + 0.05 * i as f64, dim).shepard_error.abs())
                .fold(0.0f64, f64::max);
            println!("| {} | {dim}D | {} | [{lo}, {hi}] | {max:.2e} |", kind.name(), row.join(" | "));
        }
    }
}
