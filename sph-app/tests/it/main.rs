//! The integration tests of `sph-app`, one module per subject, built as one test binary: one
//! link of the crate and its dependencies instead of one per file, and the generic solver
//! code that several subjects instantiate compiled once.

mod bench;
mod check;
mod determinism;
mod distributed;
mod droplet_metric;
mod fuzz_scene;
mod guards;
mod moving_wall;
#[cfg(feature = "mpi")]
mod mpi;
mod pareto;
mod plot;
mod points_csv;
mod probes;
mod resume;
mod scenes;
mod shapes;
mod tradeoff;
mod validate_quick;
mod vtk_points;
mod vtk_readback;
mod wetting;
