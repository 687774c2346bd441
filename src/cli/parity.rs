//! `flyonic parity`.

use std::process::ExitCode;

/// Arguments of `flyonic parity`.
#[derive(clap::Args)]
pub struct ParityArgs {}

/// Run `flyonic parity`.
pub fn run(_args: ParityArgs) -> flyonic::Result<ExitCode> {
    Err(flyonic::Error::Other(
        "`flyonic parity` is not implemented yet".into(),
    ))
}
