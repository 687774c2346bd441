//! `flyonic courses office-like --split validation|test`: the held-out course sets of
//! [`flyonic::eval::course_sets`] as JSON for `flyonic eval --trajectories`.

use clap::{Args, ValueEnum};
use flyonic::eval::course_sets::{office_like, to_json, Split, PER_FAMILY};
use flyonic::io::write_atomic;
use flyonic::Result;
use std::path::PathBuf;
use std::process::ExitCode;

/// A family of course sets.
#[derive(Clone, Copy, ValueEnum)]
enum Family {
    /// Jittered, mirrored and rotated office tracks and random horizontal tracks (docs/training.md, "Validation and test courses").
    OfficeLike,
}

/// A split of a family.
#[derive(Clone, Copy, ValueEnum)]
enum SplitArg {
    /// The courses a decision may look at.
    Validation,
    /// The courses that are only reported.
    Test,
}

#[derive(Args)]
#[command(after_help = "\
Examples:
  flyonic courses office-like --split test --out runs/office_like_test.json
  flyonic eval POLICY --trajectories configs/courses/office_like_test.json

The shipped sets are configs/courses/office_like_validation.json and office_like_test.json (200
courses each; a test checks that this command writes them).")]
pub struct CoursesArgs {
    /// Which family.
    #[arg(value_enum)]
    family: Family,
    /// Which split (each has its own fixed seed).
    #[arg(long, value_enum)]
    split: SplitArg,
    /// Courses per family (4 families).
    #[arg(long, default_value_t = PER_FAMILY)]
    per_family: usize,
    /// Write the JSON here (atomically) instead of to standard output.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
}

/// Run `flyonic courses`.
pub fn run(a: CoursesArgs) -> Result<ExitCode> {
    let Family::OfficeLike = a.family;
    let split = match a.split {
        SplitArg::Validation => Split::Validation,
        SplitArg::Test => Split::Test,
    };
    let json = to_json(&office_like(split.seed(), a.per_family)?);
    match a.out {
        Some(p) => write_atomic(&p, json.as_bytes())?,
        None => print!("{json}"),
    }
    Ok(ExitCode::SUCCESS)
}
