//! `flyonic train`.

use std::process::ExitCode;

/// Arguments of `flyonic train`.
#[derive(clap::Args)]
pub struct TrainArgs {}

/// Run `flyonic train`.
pub fn run(_args: TrainArgs) -> flyonic::Result<ExitCode> {
    Err(flyonic::Error::Other(
        "`flyonic train` is not implemented yet".into(),
    ))
}
