//! One module per `sph` subcommand.

pub mod kernels;
