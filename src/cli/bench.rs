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
#[command(after_help = "Example:\n  flyonic bench --what all      # a few minutes on 2 cores")]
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
    /// Repetitions of the physics and environment benchmarks; the best and the median are printed
    /// (a shared or virtual machine slows single runs down by 10-20 % at random).
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..=100))]
    pub repeat: u32,
}

/// One line: the best of the repetitions, the median and the count.
fn line(label: &str, runs: &[flyonic::sim::throughput::Throughput], unit: &str) {
    let mut rates: Vec<f64> = runs.iter().map(|t| t.per_second()).collect();
    rates.sort_by(f64::total_cmp);
    let n = rates.len();
    let median = (rates[(n - 1) / 2] + rates[n / 2]) / 2.0;
    println!(
        "{label}  {:>12.0} {unit}/s  (best of {n}; median {median:.0}; {} {unit} per run)",
        rates[n - 1],
        runs[0].steps
    );
}

/// Run the chosen benchmarks and print one line per measurement.
pub fn run(args: BenchArgs) -> flyonic::Result<ExitCode> {
    let all = args.what == What::All;
    if all || args.what == What::Physics {
        use flyonic::sim::integrate::RotationCoefficients::{Quotient, Series};
        std::hint::black_box(flyonic::sim::throughput::crazyflie_physics(
            args.steps / 10,
            Series,
        ));
        // Interleaved, so that both see the same machine.
        let (mut series, mut quotient) = (Vec::new(), Vec::new());
        for _ in 0..args.repeat {
            series.push(flyonic::sim::throughput::crazyflie_physics(args.steps, Series));
            quotient.push(flyonic::sim::throughput::crazyflie_physics(args.steps, Quotient));
        }
        line(
            "physics  crazyflie_model + rigid_body_simple       1 thread ",
            &series,
            "steps",
        );
        line(
            "physics  the same, rotation_coefficients=quotient  1 thread ",
            &quotient,
            "steps",
        );
    }
    if all || args.what == What::Env {
        let mut rows: Vec<(String, Vec<flyonic::sim::throughput::Throughput>)> = Vec::new();
        for _ in 0..args.repeat {
            for (k, (label, t)) in flyonic::env::throughput::standard(args.steps)?
                .into_iter()
                .enumerate()
            {
                match rows.get_mut(k) {
                    Some(row) => row.1.push(t),
                    None => rows.push((label, vec![t])),
                }
            }
        }
        for (label, runs) in &rows {
            line(label, runs, "steps");
        }
    }
    if all || args.what == What::Train {
        let opts = flyonic::train::throughput::BenchOptions {
            updates: args.updates,
            threads: args.threads,
            ..Default::default()
        };
        println!("{}", flyonic::train::throughput::bench_training(&opts)?);
    }
    Ok(ExitCode::SUCCESS)
}
