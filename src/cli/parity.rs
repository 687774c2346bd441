//! `flyonic parity`: random cases of every function, evaluated in the original Julia Flyonic and in
//! Rust in one process, compared at the format's tolerances.

use flyonic::parity::cases::{self, CaseFile, RandomOptions, Report};
use flyonic::sim::params::Coefficients;
use flyonic::Error;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `flyonic parity`.
#[derive(clap::Args)]
#[command(after_help = "\
Examples:
  flyonic parity --flyonic ~/rl-min-time-flight --gravity mixed --rollouts --record recorded.json
  flyonic parity --flyonic ~/rl-min-time-flight --cases 50 --seed 3
  flyonic parity --write-inputs cases.json --cases 50          (no Julia needed: input-only file)
  flyonic parity --write-inputs validation/inputs/random.json --cases 20 --seed 1 \\
      --gravity mixed --coefficients mixed --upstream-sets     (= cases::random_cases(20, 1))

Without `--features julia`: write the inputs as above, fill in `expected` with
`julia --project=julia julia/record.jl IN OUT --flyonic PATH` (see julia/README.md), then
`flyonic replay OUT`.")]
pub struct ParityArgs {
    /// Checkout of the original Flyonic (rl-min-time-flight); default: $FLYONIC_DIR.
    #[arg(long, value_name = "PATH")]
    flyonic: Option<PathBuf>,
    /// The Julia harness project (holds src/FlyonicHarness.jl).
    #[arg(long, value_name = "DIR", default_value = "julia")]
    harness: PathBuf,
    /// Random cases per function.
    #[arg(long, value_name = "N", default_value_t = 20)]
    cases: usize,
    /// Seed of the case generator (`flyonic::parity::cases::random_cases`, the one the tests use).
    #[arg(long, value_name = "S", default_value_t = 1)]
    seed: u64,
    /// Save the cases with Julia's outputs as `expected` (a case file for validation/).
    #[arg(long, value_name = "OUT")]
    record: Option<PathBuf>,
    /// Do not fail because of cases of a function this version cannot evaluate; list them as SKIP.
    /// Every function of the current case format is supported (`env_rollout` included), so this
    /// only matters for files written for a newer format.
    #[arg(long)]
    skip_unsupported: bool,
    /// Only write the random input-only case file to OUT and exit (needs no Julia); fill it in
    /// with the Julia recorder julia/record.jl and check it with `flyonic replay`.
    #[arg(long, value_name = "OUT")]
    write_inputs: Option<PathBuf>,
    /// Gravity of the rigid_body_simple cases (and of the rollouts). The checkout hard-codes it in
    /// src/RigidBodies.jl and the harness refuses other values (the copy of the paper's repository
    /// this port was read from has it off; whether that is the latest version is not known);
    /// `mixed` draws both, so that some cases compare with either.
    #[arg(long, value_enum, default_value_t = Switch::Off)]
    gravity: Switch,
    /// Crazyflie thrust coefficients of the crazyflie_model cases (hard-coded in the checkout's
    /// VtolModel.jl: the latest is corrected); `mixed` draws both.
    #[arg(long, value_enum, default_value_t = CoefficientChoice::Corrected)]
    coefficients: CoefficientChoice,
    /// Also draw the sets only upstream Flyonic defines (vtol_model brett_vtol3, every mc_model
    /// case); the paper's repository lacks them.
    #[arg(long)]
    upstream_sets: bool,
    /// Also draw the step-by-step rollouts: `--cases` env_rollout cases (quadrotor3d, vtol2d,
    /// office; up to 150 steps each; `--gravity` and `--coefficients` fix their switches too) and
    /// as many crazyflie_pid_rollout cases (1–5 steps, default params).
    #[arg(long)]
    rollouts: bool,
}

/// `--gravity`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Switch {
    /// (0, 0, 0).
    Off,
    /// (0, 0, −9.81).
    On,
    /// Absent (default −9.81), (0, 0, 0) or (0, 0, −9.81), drawn per case.
    Mixed,
}

/// `--coefficients`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum CoefficientChoice {
    /// The corrected Förster set (1e-11, …).
    Corrected,
    /// The earlier set (10e-11, …).
    Uncorrected,
    /// Drawn per case.
    Mixed,
}

impl ParityArgs {
    /// The generator options these arguments select.
    fn random_options(&self) -> RandomOptions {
        RandomOptions {
            gravity: match self.gravity {
                Switch::Off => Some([0.0, 0.0, 0.0]),
                Switch::On => Some([0.0, 0.0, -9.81]),
                Switch::Mixed => None,
            },
            coefficients: match self.coefficients {
                CoefficientChoice::Corrected => Some(Coefficients::Corrected),
                CoefficientChoice::Uncorrected => Some(Coefficients::Uncorrected),
                CoefficientChoice::Mixed => None,
            },
            upstream_sets: self.upstream_sets,
            include_rollouts: self.rollouts,
        }
    }
}

/// Run `flyonic parity`: exit status 1 on any failure, and when no case was compared (every one
/// dropped as not comparable with the checkout, [`Report::passed`]).
pub fn run(args: ParityArgs) -> flyonic::Result<ExitCode> {
    let inputs = cases::random_cases_with(args.cases, args.seed, &args.random_options());
    if let Some(out) = &args.write_inputs {
        inputs.write_atomic(out)?;
        println!(
            "wrote {}: {} input-only cases ({} per function, seed {})",
            out.display(),
            inputs.cases.len(),
            args.cases,
            args.seed
        );
        return Ok(ExitCode::SUCCESS);
    }
    let flyonic_dir = args
        .flyonic
        .clone()
        .or_else(|| std::env::var_os("FLYONIC_DIR").map(PathBuf::from))
        .ok_or_else(|| {
            Error::Other(
                "flyonic parity needs the original Flyonic checkout: pass --flyonic PATH or set FLYONIC_DIR"
                    .into(),
            )
        })?;
    let mut report = Report::new();
    let recorded = evaluate_in_julia(&args, &flyonic_dir, inputs, &mut report)?;
    cases::replay(&recorded, "julia parity", &mut report)?;
    print!("{}", report.table(args.skip_unsupported));
    if let Some(out) = &args.record {
        recorded.write_atomic(out)?;
        println!(
            "recorded {} cases with Julia's outputs in {}",
            recorded.cases.len(),
            out.display()
        );
    }
    Ok(if report.passed(args.skip_unsupported) {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

/// Fill in `expected` of every case with Julia's outputs; `source` becomes the harness's
/// description, the generator's moves to `input_source`. Cases the checkout cannot evaluate are
/// dropped (counted on stderr); a case Julia fails on otherwise, or whose output does not parse,
/// is dropped too and recorded in `report` as a failure of its own.
#[cfg(feature = "julia")]
fn evaluate_in_julia(
    args: &ParityArgs,
    flyonic_dir: &std::path::Path,
    mut file: CaseFile,
    report: &mut Report,
) -> flyonic::Result<CaseFile> {
    flyonic::parity::julia::with_julia(&args.harness, flyonic_dir, |session| {
        let source = session.source()?;
        let mut kept = Vec::with_capacity(file.cases.len());
        let mut not_comparable = 0usize;
        for mut case in std::mem::take(&mut file.cases) {
            let origin = format!("Julia output for case '{}'", case.id);
            let output = session
                .evaluate_case_json(&case.to_json_string())
                .and_then(|text| cases::format::parse_json_object(&text, &origin));
            match output {
                Ok(expected) => {
                    case.expected = Some(expected);
                    kept.push(case);
                }
                // The harness refuses cases this checkout cannot evaluate (gravity or thrust
                // coefficients hard-coded otherwise, parameter set absent): skipped, not failed.
                Err(e) if e.to_string().contains("not comparable:") => {
                    not_comparable += 1;
                    if not_comparable == 1 {
                        eprintln!(
                            "skipping cases this checkout cannot evaluate, e.g. {}: {e}",
                            case.id
                        );
                    }
                }
                Err(e) => report.record(
                    "julia parity",
                    &case.id,
                    cases::CaseOutcome::invalid(
                        case.fn_name.clone(),
                        format!("evaluating the case in Julia failed: {e}"),
                    ),
                ),
            }
        }
        if not_comparable > 0 {
            eprintln!("{not_comparable} case(s) skipped as not comparable with this checkout");
        }
        if kept.is_empty() && not_comparable > 0 {
            eprintln!(
                "nothing left to compare: draw the switches the checkout hard-codes with \
                 --gravity mixed and --coefficients mixed, or set them to its values"
            );
        }
        file.cases = kept;
        if let Some(generator) = file.source.replace(source) {
            file.extra
                .insert("input_source".into(), serde_json::Value::String(generator));
        }
        Ok(())
    })?;
    Ok(file)
}

#[cfg(not(feature = "julia"))]
fn evaluate_in_julia(
    _args: &ParityArgs,
    _flyonic_dir: &std::path::Path,
    _file: CaseFile,
    _report: &mut Report,
) -> flyonic::Result<CaseFile> {
    Err(Error::Other(
        "this flyonic was built without Julia support. Either rebuild with a Julia install \
         (1.10-1.12): `cargo build --release --features julia` (see the docs of src/parity/julia.rs for \
         JLRS_JULIA_DIR and LD_LIBRARY_PATH), or go through files: `flyonic parity --write-inputs \
         cases.json --cases N --seed S` (no Julia needed), fill in `expected` with the Julia \
         recorder julia/record.jl (see julia/), then `flyonic replay` the recorded file"
            .into(),
    ))
}
