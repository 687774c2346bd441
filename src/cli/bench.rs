//! `flyonic bench`: measure simulator and training throughput on this machine
//! (the numbers in `docs/performance.md` come from this command).

use std::process::ExitCode;

/// What to measure.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum What {
    /// `crazyflie_model` + `rigid_body_simple` steps on one core.
    Physics,
    /// Quadrotor3d environment steps: single env on one core, 8 vectorised envs on 1 and 2 threads.
    Env,
    /// End-to-end PPO training transitions (8 envs, the paper's 3D network, 2 threads).
    Train,
    /// All of the above.
    All,
}

/// Arguments of `flyonic bench`.
#[derive(clap::Args)]
#[command(after_help = "Example:\n  flyonic bench --what all      # about a minute on 2 cores")]
pub struct BenchArgs {
    /// Which benchmark.
    #[arg(long, value_enum, default_value_t = What::All)]
    pub what: What,
    /// Steps to time for the physics and environment benchmarks.
    #[arg(long, default_value_t = 20_000_000)]
    pub steps: u64,
    /// Measured PPO updates (each after a 1024-step rollout) for the training benchmark.
    #[arg(long, default_value_t = 3)]
    pub updates: usize,
    /// Threads for the training benchmark.
    #[arg(long, default_value_t = 2)]
    pub threads: usize,
}

fn line(label: &str, t: &flyonic::bench::Throughput, unit: &str) {
    println!(
        "{label}  {:>12.0} {unit}/s  ({} in {:.3} s)",
        t.per_second(),
        t.steps,
        t.seconds
    );
}

/// Run the chosen benchmarks and print one line per measurement.
pub fn run(args: BenchArgs) -> flyonic::Result<ExitCode> {
    let all = args.what == What::All;
    if all || args.what == What::Physics {
        std::hint::black_box(flyonic::bench::crazyflie_physics(args.steps / 10));
        let t = flyonic::bench::crazyflie_physics(args.steps);
        line(
            "physics  crazyflie_model + rigid_body_simple       1 thread ",
            &t,
            "steps",
        );
    }
    if all || args.what == What::Env {
        for (label, t) in flyonic::env::bench::standard(args.steps)? {
            line(&label, &t, "steps");
        }
    }
    if all || args.what == What::Train {
        let opts = flyonic::trainer::BenchOptions {
            updates: args.updates,
            threads: args.threads,
            ..Default::default()
        };
        println!("{}", flyonic::trainer::bench_training(&opts)?);
    }
    Ok(ExitCode::SUCCESS)
}
