//! `flyonic eval`.

use std::process::ExitCode;

/// Arguments of `flyonic eval`.
#[derive(clap::Args)]
pub struct EvalArgs {}

/// Run `flyonic eval`.
pub fn run(_args: EvalArgs) -> flyonic::Result<ExitCode> {
    Err(flyonic::Error::Other(
        "`flyonic eval` is not implemented yet".into(),
    ))
}
