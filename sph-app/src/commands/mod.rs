//! One module per `sph` subcommand.

pub mod bench;
pub mod check;
pub mod kernels;
pub mod run;
pub mod scene;
pub mod validate;
