//! The `sph` binary: a thin wrapper over [`sph_app::main_with_args`].

fn main() -> std::process::ExitCode {
    sph_app::main_with_args(std::env::args_os())
}
