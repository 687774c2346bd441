//! `flyonic fly`.

use std::process::ExitCode;

/// Arguments of `flyonic fly`.
#[derive(clap::Args)]
pub struct FlyArgs {}

/// Run `flyonic fly`.
pub fn run(_args: FlyArgs) -> flyonic::Result<ExitCode> {
    Err(flyonic::Error::Other(
        "`flyonic fly` is not implemented yet".into(),
    ))
}
