//! `flyonic replay`: evaluate reference case files in Rust and compare with their `expected`.

use flyonic::parity::cases::{self, CaseFile, EmitOptions, Report};
use flyonic::Error;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `flyonic replay`.
#[derive(clap::Args)]
#[command(after_help = "\
Examples:
  flyonic replay validation/*.json
  flyonic replay --emit filled.json inputs.json    fill in `expected` with the Rust values

Exit status: 0 every case matches; 1 a mismatch, an unknown function, a case without
`expected` or one that cannot be read (each fails alone, the others are still replayed), an
unsupported case (without --skip-unsupported), or an unreadable/malformed file. Tolerance:
|got - want| <= atol + rtol*|want|, single calls rtol 1e-12, atol 1e-15, env_rollout rtol 1e-9,
atol 1e-12, crazyflie_pid_rollout rtol = atol = 1e-9, unless the case or file has a `tolerance`
field. Non-finite expected values are the strings \"NaN\", \"inf\", \"-inf\" (docs/cases.md).")]
pub struct ReplayArgs {
    /// Case files in the `flyonic-cases` JSON format (docs/cases.md).
    #[arg(required = true, value_name = "FILE")]
    files: Vec<PathBuf>,
    /// Instead of comparing: write a copy of the single, input-only FILE to OUT with `expected`
    /// filled in by the Rust implementation (written atomically; `source` names flyonic-rs).
    #[arg(long, value_name = "OUT")]
    emit: Option<PathBuf>,
    /// Do not fail because of cases of a function this version cannot evaluate; list them as SKIP.
    /// Every function of the current case format is supported (`env_rollout` included), so this
    /// only matters for files written for a newer format.
    #[arg(long)]
    skip_unsupported: bool,
}

/// Run `flyonic replay`: print the per-function table; exit 1 on any mismatch, unknown function
/// or (without `--skip-unsupported`) unsupported case.
pub fn run(args: ReplayArgs) -> flyonic::Result<ExitCode> {
    if let Some(out) = &args.emit {
        let [file] = args.files.as_slice() else {
            return Err(Error::Other(format!(
                "--emit takes exactly one input FILE, got {}",
                args.files.len()
            )));
        };
        let input = CaseFile::read(file)?;
        let opt = EmitOptions {
            skip_unsupported: args.skip_unsupported,
        };
        let filled =
            cases::emit(&input, opt).map_err(|e| cases::format::at(&file.display().to_string(), e))?;
        filled.write_atomic(out)?;
        let n = filled.cases.iter().filter(|c| c.expected.is_some()).count();
        println!(
            "wrote {}: {n} of {} cases with expected values from the Rust implementation",
            out.display(),
            filled.cases.len()
        );
        return Ok(ExitCode::SUCCESS);
    }
    let mut report = Report::new();
    for path in &args.files {
        let file = CaseFile::read(path)?;
        cases::replay(&file, &path.display().to_string(), &mut report)?;
    }
    print!("{}", report.table(args.skip_unsupported));
    Ok(if report.passed(args.skip_unsupported) {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}
