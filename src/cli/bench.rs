//! `flyonic bench`: measure simulator throughput on this machine.

use std::process::ExitCode;

/// Arguments of `flyonic bench`.
#[derive(clap::Args)]
pub struct BenchArgs {
    /// Physics steps to time (crazyflie_model + rigid_body_simple, one core).
    #[arg(long, default_value_t = 50_000_000)]
    pub steps: u64,
}

/// Run every benchmark and print one line per measurement.
pub fn run(args: BenchArgs) -> flyonic::Result<ExitCode> {
    let warm = flyonic::bench::crazyflie_physics(args.steps / 10);
    std::hint::black_box(warm);
    let t = flyonic::bench::crazyflie_physics(args.steps);
    println!(
        "physics  crazyflie_model + rigid_body_simple  1 thread  {:>12.0} steps/s  ({} steps in {:.3} s)",
        t.per_second(),
        t.steps,
        t.seconds
    );
    Ok(ExitCode::SUCCESS)
}
