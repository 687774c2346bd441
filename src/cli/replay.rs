//! `flyonic replay`.

use std::process::ExitCode;

/// Arguments of `flyonic replay`.
#[derive(clap::Args)]
pub struct ReplayArgs {}

/// Run `flyonic replay`.
pub fn run(_args: ReplayArgs) -> flyonic::Result<ExitCode> {
    Err(flyonic::Error::Other(
        "`flyonic replay` is not implemented yet".into(),
    ))
}
