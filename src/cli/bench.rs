//! `flyonic bench`: measure simulator and training throughput on this machine
//! (the numbers in `docs/performance.md` come from this command).

use flyonic::config::TrainConfig;
use flyonic::train::time_to_fly::{self as ttf, SeedResult, TimeToFlyOptions};
use std::path::PathBuf;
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
#[command(
    args_conflicts_with_subcommands = true,
    after_help = "Examples:\n  flyonic bench --what all      # a few minutes on 2 cores\n  \
                  flyonic bench time-to-fly --seeds 5 --baseline"
)]
pub struct BenchArgs {
    /// A benchmark with its own options (without one: the throughput benchmarks of --what).
    #[command(subcommand)]
    pub command: Option<BenchCommand>,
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

/// Benchmarks with their own options.
#[derive(clap::Subcommand)]
pub enum BenchCommand {
    /// Transitions, CPU-seconds and wall seconds until a training recipe flies the test courses,
    /// per seed (docs/performance.md, "Time to fly").
    TimeToFly(TimeToFlyArgs),
}

/// Arguments of `flyonic bench time-to-fly`.
#[derive(clap::Args)]
#[command(after_help = "\
Each seed trains the recipe as `flyonic train` would (its own evaluation cadence and courses). When a
periodic evaluation reaches the target, the policy is flown on the run's test courses (eval.episodes of
eval.seed, as `flyonic eval` flies a checkpoint) stochastically, as in the paper, and deterministically;
the seed has flown when both reach the target. CPU-seconds are user + system time of this process
(evaluations included); the seeds run one after the other.

Examples:
  flyonic bench time-to-fly                        # the quick default, seeds 1-5
  flyonic bench time-to-fly --seeds 5 --baseline   # and the quick default before issue #29
  flyonic bench time-to-fly --config my.toml --first-seed 11 --seeds 3 --cap-cpu-s 200")]
pub struct TimeToFlyArgs {
    /// Number of seeds, run one after the other.
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u64).range(1..=1000))]
    pub seeds: u64,
    /// The first seed (the seeds are FIRST, FIRST + 1, ...).
    #[arg(long, value_name = "FIRST", default_value_t = 1)]
    pub first_seed: u64,
    /// Success rate to reach, in (0, 1].
    #[arg(long, default_value_t = 0.9)]
    pub target: f64,
    /// Training config (default: the built-in quick recipe configs/recipes/quickstart.toml).
    #[arg(long, value_name = "PATH")]
    pub config: Option<PathBuf>,
    /// CPU-seconds per seed after which it counts as "not reached".
    #[arg(long, value_name = "S", default_value_t = 300.0)]
    pub cap_cpu_s: f64,
    /// Also run the quick default from before issue #29 (256×256, 8 envs × 1024, lr 3e-4 annealed
    /// over 10 M vector steps) on the same seeds, after the recipe.
    #[arg(long)]
    pub baseline: bool,
    /// Keep the runs under DIR/<recipe>/seed_<s> (default: a temporary directory, removed at the end).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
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
    if let Some(BenchCommand::TimeToFly(a)) = args.command {
        return time_to_fly(a);
    }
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

/// A row of the time-to-fly table.
fn seed_row(label: &str, r: &SeedResult) -> String {
    let reached = match &r.hit {
        Some(h) => format!(
            "{:5.1} % / {:5.1} %",
            100.0 * h.stochastic.success_rate,
            100.0 * h.deterministic.success_rate
        ),
        None => format!("not reached (best {:.1} %)", 100.0 * r.best_rate),
    };
    format!(
        "{label:<10} {:>5} {:>12} {:>8.1} {:>8.1} {:>6}  {reached}",
        r.seed, r.transitions, r.cpu_s, r.wall_s, r.evaluations
    )
}

/// The summary line of a recipe: seeds that flew, median and largest CPU-seconds.
fn summary_line(label: &str, results: &[SeedResult], target: f64, cap: f64) -> String {
    let flew: Vec<f64> = results
        .iter()
        .filter(|r| r.hit.is_some())
        .map(|r| r.cpu_s)
        .collect();
    // A seed that did not fly counts as above the cap for the median (its time to fly is unknown but larger).
    let all: Vec<f64> = results
        .iter()
        .map(|r| if r.hit.is_some() { r.cpu_s } else { f64::INFINITY })
        .collect();
    let median = ttf::median(&all);
    let median = if median.is_finite() {
        format!("{median:.1}")
    } else {
        format!("> {cap:.0}")
    };
    let max = if flew.len() == results.len() {
        format!("{:.1}", flew.iter().copied().fold(0.0, f64::max))
    } else {
        format!("> {cap:.0}")
    };
    format!(
        "{label}: {}/{} seeds reached {:.0} % (stochastic and deterministic); CPU-s to fly: median {median}, max {max}",
        flew.len(),
        results.len(),
        100.0 * target
    )
}

/// Run `flyonic bench time-to-fly`.
fn time_to_fly(a: TimeToFlyArgs) -> flyonic::Result<ExitCode> {
    let (recipe, label) = match &a.config {
        Some(p) => (TrainConfig::from_toml_file(p)?, "recipe"),
        None => (TrainConfig::builtin(), "quick"),
    };
    let mut recipes = vec![(label, recipe)];
    if a.baseline {
        recipes.push(("baseline", ttf::baseline_config()?));
    }
    let temporary = a.out.is_none();
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| std::env::temp_dir().join(format!("flyonic-time-to-fly-{}", std::process::id())));
    let last = a.first_seed.checked_add(a.seeds - 1).ok_or_else(|| {
        flyonic::Error::invalid("--first-seed", a.first_seed, "the seeds must stay below 2^64")
    })?;
    let opts = |label: &str| TimeToFlyOptions {
        target: a.target,
        cap_cpu_s: a.cap_cpu_s,
        out_dir: out.join(label),
    };
    opts("").validate()?;
    println!(
        "{:<10} {:>5} {:>12} {:>8} {:>8} {:>6}  success stochastic / deterministic",
        "recipe", "seed", "transitions", "CPU-s", "wall-s", "evals"
    );
    let mut tables = Vec::new();
    let mut run_all = || -> flyonic::Result<()> {
        for (label, cfg) in &recipes {
            let mut results = Vec::new();
            for seed in a.first_seed..=last {
                let r = ttf::time_to_fly(cfg, seed, &opts(label), &mut |m| eprintln!("{label} {m}"))?;
                println!("{}", seed_row(label, &r));
                results.push(r);
            }
            tables.push((*label, results));
        }
        Ok(())
    };
    let outcome = run_all();
    if temporary && out.exists() {
        std::fs::remove_dir_all(&out).map_err(|e| flyonic::Error::io(&out, e))?;
    }
    outcome?;
    println!();
    for (label, results) in &tables {
        println!("{}", summary_line(label, results, a.target, a.cap_cpu_s));
    }
    Ok(ExitCode::SUCCESS)
}
