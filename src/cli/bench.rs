//! `flyonic bench`.

use std::process::ExitCode;

/// Arguments of `flyonic bench`.
#[derive(clap::Args)]
pub struct BenchArgs {}

/// Run `flyonic bench`.
pub fn run(_args: BenchArgs) -> flyonic::Result<ExitCode> {
    Err(flyonic::Error::Other(
        "`flyonic bench` is not implemented yet".into(),
    ))
}
