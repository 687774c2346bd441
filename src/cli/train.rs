//! `flyonic train`.

use super::progress::{say, ProgressObserver};
use flyonic::config::TrainConfig;
use flyonic::plot::curves::PlotCurves;
use flyonic::train::{train, Silent, TrainObserver, TrainOptions};
use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;

/// Arguments of `flyonic train`.
#[derive(clap::Args)]
#[command(after_help = "\
Examples:
  flyonic train                                    # quick default: configs/recipes/quickstart.toml
  flyonic train configs/paper/quadrotor3d_slow.toml      # the faithful paper setup, 40 M vector steps
  flyonic train configs/paper/vtol2d_slow.toml --out runs/vtol2d_slow
  flyonic train configs/paper/quadrotor3d_slow.toml --resume           # continue after Ctrl-C
  flyonic train configs/paper/quadrotor3d_fast.toml                    # curriculum: starts from train.init_from
  flyonic train configs/paper/vtol2d_curriculum.toml     # slow then fast phase in one run

A config may hold a curriculum: [[curriculum.phase]] entries, each with env/reward overrides
(env = { phase = \"fast\", fast = { v_min = 5.0 } }), optional ppo = { lr, entropy_weight } and an
advance rule (steps = N, or success = x with evaluations = k in a row and an optional max_steps). The
phases run in order into one OUT, continuing weights, ADAM state and observation statistics; the phase
is recorded in train.csv, eval.csv, the plots and the checkpoint, and --resume continues inside it
(docs/training.md, \"A curriculum in one run\"). --steps caps the whole run (train.total_steps); the
phases' own rules are unchanged.

Writes OUT/config.toml, OUT/checkpoint.safetensors (latest, atomic), OUT/checkpoints/step_N.safetensors,
OUT/train.csv (one row per update), OUT/eval.csv (one row per evaluation) and OUT/plots/*.svg.
Steps are vector steps (one step = ppo.num_envs transitions), as in the original. Ctrl-C, SIGTERM or
SIGHUP finishes the current step (an evaluation in progress is abandoned and redone on resume), writes
a checkpoint, prints the command that continues the run and exits with status 130; a second one aborts
at once (status 130, the last checkpoint stays). --resume continues exactly. One run at a time per
output directory: a second is refused while OUT/.lock is held.")]
pub struct TrainArgs {
    /// Training config (TOML). Default: the built-in quick recipe configs/recipes/quickstart.toml (the 3D
    /// slow phase that flies within a minute of CPU time); the faithful paper setup is
    /// configs/paper/quadrotor3d_slow.toml.
    #[arg(value_name = "CONFIG")]
    config: Option<PathBuf>,
    /// Output directory (default: runs/<config file name>).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Continue the run in DIR from its checkpoint (same config; only train.total_steps,
    /// train.checkpoint_every, train.keep_checkpoints, eval.every and threads may change).
    #[arg(long)]
    resume: bool,
    /// Override train.total_steps (vector steps; with a curriculum the cap on the whole run, the
    /// phases' rules unchanged).
    #[arg(long, value_name = "N")]
    steps: Option<u64>,
    /// Override train.init_from (start from this checkpoint).
    #[arg(long, value_name = "CHECKPOINT")]
    init_from: Option<PathBuf>,
    /// Override the seed.
    #[arg(long, value_name = "S")]
    seed: Option<u64>,
    /// Override the thread count.
    #[arg(long, value_name = "N")]
    threads: Option<usize>,
    /// With --resume: if the checkpoint's environment state cannot be restored (a damaged or
    /// older file), start fresh episodes and discard the rollout in progress instead of failing.
    /// The resumed run then differs from an uninterrupted one.
    #[arg(long, requires = "resume")]
    accept_fresh_episodes: bool,
    /// No progress bar or messages.
    #[arg(long)]
    quiet: bool,
}

/// A word for a POSIX shell: as is if it needs no quoting, else in single quotes.
fn sh_quote(s: &str) -> String {
    let plain = |c: char| c.is_ascii_alphanumeric() || "_./:=@%+,-".contains(c);
    if !s.is_empty() && s.chars().all(plain) {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}

/// How to run this program again: `flyonic` if that is what `PATH` finds, `cargo run
/// [--release | --profile P] --` for a binary in a cargo target directory (the way the README
/// starts it), else the executable's path.
fn program(exe: &Path, path_var: Option<&OsStr>) -> String {
    let same = |p: &Path| match (p.canonicalize(), exe.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    };
    let on_path = path_var
        .into_iter()
        .flat_map(std::env::split_paths)
        .map(|d| d.join("flyonic"))
        .find(|p| p.is_file());
    if on_path.as_deref().is_some_and(same) {
        return "flyonic".into();
    }
    let profile = exe.parent();
    let in_target = profile
        .and_then(Path::parent)
        .is_some_and(|t| t.file_name() == Some(OsStr::new("target")) || t.join("CACHEDIR.TAG").is_file());
    match profile.and_then(Path::file_name).and_then(OsStr::to_str) {
        Some("release") if in_target => "cargo run --release --".into(),
        Some("debug") if in_target => "cargo run --".into(),
        Some(p) if in_target => format!("cargo run --profile {} --", sh_quote(p)),
        _ => sh_quote(&exe.to_string_lossy()),
    }
}

/// The command that continues a stopped run (same config and overrides), with a note on
/// `cargo install` when the program is run through cargo.
fn resume_hint(program: &str, args: &TrainArgs, out: &Path) -> String {
    let mut cmd = format!("{program} train");
    if let Some(c) = &args.config {
        cmd += &format!(" {}", sh_quote(&c.to_string_lossy()));
    }
    cmd += &format!(" --out {}", sh_quote(&out.to_string_lossy()));
    let overrides = [
        ("--steps", args.steps.map(|v| v.to_string())),
        (
            "--init-from",
            args.init_from.as_ref().map(|p| p.to_string_lossy().into_owned()),
        ),
        ("--seed", args.seed.map(|v| v.to_string())),
        ("--threads", args.threads.map(|v| v.to_string())),
    ];
    for (flag, value) in overrides {
        if let Some(v) = value {
            cmd += &format!(" {flag} {}", sh_quote(&v));
        }
    }
    cmd += " --resume";
    if program.starts_with("cargo ") {
        format!("resume with: {cmd}\n(or install the `flyonic` command once with `cargo install --path .`)")
    } else {
        format!("resume with: {cmd}")
    }
}

/// Run `flyonic train`.
pub fn run(args: TrainArgs) -> flyonic::Result<ExitCode> {
    let (mut cfg, name) = match &args.config {
        Some(p) => (
            TrainConfig::from_toml_file(p)?,
            p.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "run".into()),
        ),
        None => {
            if !args.quiet {
                eprintln!("{}", flyonic::config::BUILTIN_NOTE);
            }
            (TrainConfig::builtin(), "quickstart".to_string())
        }
    };
    if let Some(n) = args.steps {
        cfg.train.total_steps = n;
    }
    if let Some(p) = &args.init_from {
        cfg.train.init_from = Some(p.clone());
    }
    if let Some(s) = args.seed {
        cfg.seed = s;
    }
    if let Some(t) = args.threads {
        cfg.threads = t;
    }
    cfg.validate()?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("runs").join(&name));

    let stop = Arc::new(AtomicBool::new(false));
    let presses = Arc::new(AtomicUsize::new(0));
    {
        let (stop, presses) = (Arc::clone(&stop), Arc::clone(&presses));
        // Ctrl-C, SIGTERM and SIGHUP (ctrlc's `termination` feature).
        let _ = ctrlc::set_handler(move || {
            if presses.fetch_add(1, Ordering::SeqCst) == 0 {
                stop.store(true, Ordering::SeqCst);
                say("\nstopping after this step and writing a checkpoint (Ctrl-C again to abort at once)");
            } else {
                std::process::exit(130);
            }
        });
    }
    let opts = TrainOptions {
        out_dir: out.clone(),
        resume: args.resume,
        stop: Some(stop),
        accept_fresh_episodes: args.accept_fresh_episodes,
    };
    let mut bar;
    let observer: &mut dyn TrainObserver = if args.quiet {
        &mut Silent
    } else {
        bar = ProgressObserver::new();
        &mut bar
    };
    let summary = train(&cfg, &opts, &mut PlotCurves(observer))?;
    if summary.stopped {
        let exe = std::env::current_exe().unwrap_or_else(|_| PathBuf::from("flyonic"));
        let path_var = std::env::var_os("PATH");
        say(&resume_hint(&program(&exe, path_var.as_deref()), &args, &out));
        return Ok(ExitCode::from(130));
    }
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        args: TrainArgs,
    }

    fn args(a: &[&str]) -> TrainArgs {
        Cli::parse_from(std::iter::once("train").chain(a.iter().copied())).args
    }

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("flyonic-hint-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn the_program_is_named_as_the_user_can_run_it() {
        let d = scratch("program");
        for sub in [
            "target/release",
            "target/debug",
            "target/fast",
            "bin",
            "elsewhere",
        ] {
            std::fs::create_dir_all(d.join(sub)).unwrap();
            std::fs::write(d.join(sub).join("flyonic"), "").unwrap();
        }
        let exe = |sub: &str| d.join(sub).join("flyonic");
        let bin = d.join("bin");
        // Installed: PATH finds this very file.
        assert_eq!(program(&exe("bin"), Some(bin.as_os_str())), "flyonic");
        // Built by cargo and not installed (PATH finds nothing, or another `flyonic`).
        assert_eq!(program(&exe("target/release"), None), "cargo run --release --");
        assert_eq!(
            program(&exe("target/release"), Some(bin.as_os_str())),
            "cargo run --release --"
        );
        assert_eq!(program(&exe("target/debug"), None), "cargo run --");
        assert_eq!(program(&exe("target/fast"), None), "cargo run --profile fast --");
        // Anywhere else: the path itself.
        assert_eq!(
            program(&exe("elsewhere"), None),
            exe("elsewhere").to_string_lossy()
        );
    }

    #[test]
    fn the_hint_repeats_config_and_overrides_and_quotes_paths() {
        let a = args(&[
            "my configs/x.toml",
            "--out",
            "runs/x",
            "--steps",
            "500",
            "--seed",
            "3",
        ]);
        let h = resume_hint("flyonic", &a, Path::new("runs/it's"));
        assert_eq!(
            h,
            r"resume with: flyonic train 'my configs/x.toml' --out 'runs/it'\''s' --steps 500 --seed 3 --resume"
        );
        let h = resume_hint(
            "cargo run --release --",
            &args(&[]),
            Path::new("runs/quadrotor3d_slow"),
        );
        assert_eq!(
            h,
            "resume with: cargo run --release -- train --out runs/quadrotor3d_slow --resume\n\
             (or install the `flyonic` command once with `cargo install --path .`)"
        );
    }
}
