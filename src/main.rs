//! The `fcmsim` binary: see the crate docs.

fn main() -> std::process::ExitCode {
    fcmsim::cli::main()
}
