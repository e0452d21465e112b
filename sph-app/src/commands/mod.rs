//! One module per `sph` subcommand.

pub mod kernels;
pub mod run;
pub mod validate;
