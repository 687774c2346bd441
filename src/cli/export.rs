//! `flyonic export`.

use flyonic::checkpoint::{load_policy, Checkpoint};
use flyonic::export::{c, onnx, ExportedPolicy};
use flyonic::Error;
use rand::SeedableRng;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Export formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum Format {
    /// C99 source and header (`flyonic_policy.c`, `flyonic_policy.h`) in the directory --out
    /// (created if missing; a name ending in .c or .h is refused as a file name).
    C,
    /// One ONNX model file (opset 13) at --out.
    Onnx,
    /// The policy alone as a checkpoint file at --out: the weights and observation statistics
    /// without ADAM's moments and the rollout (a quarter of a 256×256 training checkpoint). It
    /// evaluates, flies and exports bit for bit like the original; it cannot resume a run.
    Checkpoint,
}

/// Arguments of `flyonic export`.
#[derive(clap::Args)]
#[command(after_help = "\
Examples:
  flyonic export results/quadrotor3d_slow_improved/checkpoint.safetensors --format c --out policy_c/
  flyonic export tests/data/vtol2d_slow_improved.safetensors --format onnx --out vtol2d.onnx
  flyonic export POLICY --format onnx --out p.onnx --check-obs obs.csv > actions.csv
  flyonic export runs/x/checkpoint.safetensors --format checkpoint --out results/x/checkpoint.safetensors

The exported function is `flyonic eval --deterministic`'s: observation normalisation (if trained
with it), the actor trunk, the mean head and the squash (docs/interop.md). C: `void
flyonic_policy(const float obs[N], float action[M])`, no heap, weights as static const arrays.
ONNX: input `obs` float32 [batch, N], output `action` float32 [batch, M]. checkpoint: the same file
without the training state, for shipping a policy (docs/interop.md).")]
pub struct ExportArgs {
    /// A checkpoint written by `flyonic train`.
    #[arg(value_name = "POLICY")]
    policy: PathBuf,
    /// Output format.
    #[arg(long, value_enum)]
    format: Format,
    /// Output directory (c: it gets flyonic_policy.h and flyonic_policy.c) or file (onnx,
    /// checkpoint).
    #[arg(long, value_name = "DIR|FILE")]
    out: PathBuf,
    /// Verification aid: also print the Rust policy's deterministic actions for the observations
    /// in this CSV (one observation of N comma-separated numbers per line, no header) to stdout,
    /// one CSV line of M shortest round-trip numbers per observation, to compare another runtime
    /// with. The export summary then goes to stderr.
    #[arg(long, value_name = "CSV")]
    check_obs: Option<PathBuf>,
}

/// Observations from a header-less CSV, each row `n` numbers.
fn read_obs_csv(path: &Path, n: usize) -> flyonic::Result<Vec<f64>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let mut obs = Vec::new();
    for (i, line) in text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty()) {
        let row = line
            .split(',')
            .map(|v| v.trim().parse::<f64>())
            .collect::<Result<Vec<f64>, _>>()
            .map_err(|e| Error::Parse {
                path: path.into(),
                message: format!("line {}: {e} (expected {n} comma-separated numbers)", i + 1),
            })?;
        if row.len() != n {
            return Err(Error::Parse {
                path: path.into(),
                message: format!(
                    "line {}: {} values, the policy's observation has {n}",
                    i + 1,
                    row.len()
                ),
            });
        }
        obs.extend(row);
    }
    Ok(obs)
}

/// `--out` of the C export names a directory: an existing one, or a new path whose name does not
/// end in `.c` or `.h` (such a name means a file, and would silently become a directory).
fn check_c_out(out: &Path) -> flyonic::Result<()> {
    let file_like = out
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("c") || e.eq_ignore_ascii_case("h"));
    match std::fs::metadata(out) {
        Ok(m) if m.is_dir() => Ok(()),
        Ok(_) => Err(Error::invalid(
            "--out",
            out.display(),
            format!(
                "must name a directory for the C export (it gets {} and {}); this is an existing file",
                c::HEADER,
                c::SOURCE
            ),
        )),
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(Error::io(out, e)),
        Err(_) if file_like => Err(Error::invalid(
            "--out",
            out.display(),
            format!(
                "must name a directory for the C export (it gets {} and {}), not a file: drop the \
                 .c/.h name, e.g. --out {}",
                c::HEADER,
                c::SOURCE,
                out.with_extension("").display()
            ),
        )),
        Err(_) => Ok(()),
    }
}

/// Run `flyonic export`.
pub fn run(args: ExportArgs) -> flyonic::Result<ExitCode> {
    if args.format == Format::C {
        check_c_out(&args.out)?;
    }
    let mut loaded = load_policy(&args.policy)?;
    let p = ExportedPolicy::from_policy(&loaded.policy);
    let origin = args.policy.file_name().map_or_else(
        || args.policy.display().to_string(),
        |f| f.to_string_lossy().into_owned(),
    );
    let origin = format!("{origin} ({}, step {})", loaded.env_kind, loaded.step);
    let written = match args.format {
        Format::C => c::write(&p, &args.out, &origin)?.to_vec(),
        Format::Onnx => {
            onnx::write(&p, &args.out, &origin)?;
            vec![args.out.clone()]
        }
        Format::Checkpoint => {
            Checkpoint::read(&args.policy)?.write_policy_only(&args.out)?;
            vec![args.out.clone()]
        }
    };
    let summary = format!(
        "exported {} ({}): {}\n{} weights, {} bytes of constants\n{}",
        args.policy.display(),
        loaded.env_kind,
        p.describe(),
        p.num_weights(),
        p.constant_bytes(),
        written
            .iter()
            .map(|w| format!("wrote {}", w.display()))
            .collect::<Vec<_>>()
            .join("\n")
    );
    let Some(csv) = &args.check_obs else {
        println!("{summary}");
        return Ok(ExitCode::SUCCESS);
    };
    eprintln!("{summary}");
    let (od, na) = (p.obs_dim, p.action_dim);
    let obs = read_obs_csv(csv, od)?;
    let rows = obs.len() / od;
    let mut actions = vec![0.0; rows * na];
    // Deterministic acting draws no random number; the generator only fills the signature.
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    loaded.policy.act(&obs, rows, true, &mut rng, &mut actions);
    let mut out = String::with_capacity(rows * na * 24);
    for row in actions.chunks_exact(na) {
        let line: Vec<String> = row.iter().map(|a| format!("{a:?}")).collect();
        out.push_str(&line.join(","));
        out.push('\n');
    }
    print!("{out}");
    Ok(ExitCode::SUCCESS)
}
