//! `flyonic train` as a process: one run per output directory (a lock naming the holder's PID, a
//! crashed holder does not block), SIGINT/SIGTERM/SIGHUP handled like Ctrl-C (also during a long
//! evaluation), and a stop hint the user can run.

#![cfg(unix)]

use flyonic::checkpoint::Checkpoint;
use flyonic::train::metrics::TRAIN_HEADER;
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("flyonic-safety-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A small point-mass config with `env` and `eval` lines added to those tables.
fn config(d: &Path, env: &str, eval: &str) -> PathBuf {
    let p = d.join("run.toml");
    std::fs::write(
        &p,
        format!(
            "seed = 7\nthreads = 1\n[env]\nenv = \"point_mass\"\n{env}\n[policy]\nhidden = [16]\n\
             [ppo]\nnum_envs = 8\nrollout_steps = 64\n[train]\ncheckpoint_every = 1_000\n[eval]\n{eval}\n"
        ),
    )
    .unwrap();
    p
}

/// Start `flyonic train CONFIG --out OUT ARGS…` with stderr going to `log`.
fn spawn(cfg: &Path, out: &Path, args: &[&str], log: &Path) -> Child {
    Command::new(env!("CARGO_BIN_EXE_flyonic"))
        .arg("train")
        .arg(cfg)
        .arg("--out")
        .arg(out)
        .args(args)
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(log).unwrap())
        .spawn()
        .expect("start flyonic")
}

fn text(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_default()
}

/// Wait until `out/.lock` names the child (it holds its directory and its signal handler is set).
fn wait_for_lock(out: &Path, child: &mut Child, log: &Path) {
    let t = Instant::now();
    while text(&out.join(".lock")).trim() != child.id().to_string() {
        if let Some(s) = child.try_wait().unwrap() {
            panic!("flyonic ended ({s}) before taking the lock:\n{}", text(log));
        }
        assert!(t.elapsed() < Duration::from_secs(120), "never took the lock");
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Wait for the child to end (a generous bound that only catches hangs).
fn wait(child: &mut Child, limit: Duration) -> ExitStatus {
    let t = Instant::now();
    loop {
        if let Some(s) = child.try_wait().unwrap() {
            return s;
        }
        if t.elapsed() > limit {
            let _ = child.kill();
            panic!("flyonic did not end within {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn signal(child: &Child, sig: libc::c_int) {
    // SAFETY: sends a signal to our own child process.
    assert_eq!(unsafe { libc::kill(child.id() as libc::pid_t, sig) }, 0);
}

/// How a signalled run ended.
struct Ended {
    status: ExitStatus,
    /// From the signal to the exit.
    stop_time: Duration,
    /// Its stderr.
    log: String,
    pid: u32,
}

/// Start a run, wait until it holds its directory, let it work for `after`, send `sig`, wait.
fn signalled(cfg: &Path, out: &Path, args: &[&str], after: Duration, sig: libc::c_int) -> Ended {
    let log = out.with_extension("log");
    let mut child = spawn(cfg, out, args, &log);
    wait_for_lock(out, &mut child, &log);
    std::thread::sleep(after);
    let t = Instant::now();
    signal(&child, sig);
    let status = wait(&mut child, Duration::from_secs(120));
    Ended {
        status,
        stop_time: t.elapsed(),
        log: text(&log),
        pid: child.id(),
    }
}

fn checkpoint_step(out: &Path) -> u64 {
    Checkpoint::read(&out.join("checkpoint.safetensors"))
        .unwrap()
        .meta
        .step
}

/// Run to `steps` (with `--resume` if `resume`) and require success and intact outputs.
fn run_to(cfg: &Path, out: &Path, steps: u64, resume: bool) {
    let steps = steps.to_string();
    let mut args = vec!["--steps", steps.as_str()];
    if resume {
        args.push("--resume");
    }
    let log = out.with_extension("next.log");
    let mut r = spawn(cfg, out, &args, &log);
    assert!(wait(&mut r, Duration::from_secs(120)).success(), "{}", text(&log));
    assert_train_csv_intact(out);
}

/// A run of the small config without evaluations until the end, stopped by `sig` after `after`.
fn long_run_signalled(name: &str, after: Duration, sig: libc::c_int) -> (PathBuf, PathBuf, Ended) {
    let d = tmp(name);
    let cfg = config(&d, "", "every = 0");
    let out = d.join("out");
    let ended = signalled(&cfg, &out, &["--steps", "1000000000"], after, sig);
    (cfg, out, ended)
}

/// Every train.csv row complete, steps strictly increasing.
fn assert_train_csv_intact(out: &Path) {
    let t = text(&out.join("train.csv"));
    let mut last = 0;
    for (i, l) in t.lines().enumerate().skip(1) {
        let f: Vec<&str> = l.split(',').collect();
        assert_eq!(f.len(), TRAIN_HEADER.len(), "line {}: {l}", i + 1);
        let step: u64 = f[0].parse().unwrap();
        assert!(step > last, "line {}: step {step} after {last}", i + 1);
        last = step;
    }
    assert!(t.ends_with('\n'));
}

#[test]
fn two_runs_on_one_directory_one_is_refused_naming_the_other() {
    let d = tmp("race");
    let cfg = config(&d, "", "every = 0");
    let out = d.join("out");
    let long = ["--steps", "1000000000"];
    let mut a = spawn(&cfg, &out, &long, &d.join("a.log"));
    let mut b = spawn(&cfg, &out, &long, &d.join("b.log"));
    // The refused one ends at once; the other trains until stopped.
    let t = Instant::now();
    let (refused, refused_log, mut winner, winner_log) = loop {
        if let Some(s) = a.try_wait().unwrap() {
            break (s, "a.log", b, "b.log");
        }
        if let Some(s) = b.try_wait().unwrap() {
            break (s, "b.log", a, "a.log");
        }
        assert!(t.elapsed() < Duration::from_secs(120), "neither run was refused");
        std::thread::sleep(Duration::from_millis(20));
    };
    let msg = text(&d.join(refused_log));
    assert_eq!(refused.code(), Some(1), "{msg}");
    assert!(
        msg.contains(&format!(
            "in use by another `flyonic train` (PID {})",
            winner.id()
        )),
        "{msg}"
    );
    wait_for_lock(&out, &mut winner, &d.join(winner_log));
    std::thread::sleep(Duration::from_millis(500));
    signal(&winner, libc::SIGTERM);
    let s = wait(&mut winner, Duration::from_secs(120));
    let log = text(&d.join(winner_log));
    assert_eq!(s.code(), Some(130), "{log}");
    // The hint names a command that works where the binary is not installed (tests run it from
    // cargo's target directory, `--release` when that is the release one), with the config,
    // directory and overrides.
    let profile = if cfg!(debug_assertions) { "" } else { " --release" };
    assert!(
        log.contains(&format!(
            "resume with: cargo run{profile} -- train {} --out {} --steps 1000000000 --resume",
            cfg.display(),
            out.display()
        )) && log.contains("cargo install --path ."),
        "{log}"
    );
    // Intact outputs, and the run continues.
    assert_train_csv_intact(&out);
    let step = checkpoint_step(&out);
    run_to(&cfg, &out, step + 70, true);
    assert_eq!(checkpoint_step(&out), step + 70);
}

#[test]
fn a_killed_run_does_not_block_the_next() {
    let (cfg, out, a) = long_run_signalled("killed", Duration::from_millis(300), libc::SIGKILL);
    // No handler runs: the lock file keeps the dead PID.
    assert_eq!(a.status.signal(), Some(libc::SIGKILL));
    assert_eq!(text(&out.join(".lock")).trim(), a.pid.to_string());
    let resume = out.join("checkpoint.safetensors").exists();
    let steps = if resume { checkpoint_step(&out) + 10 } else { 10 };
    run_to(&cfg, &out, steps, resume);
}

/// An evaluation that would take 10⁷ vector steps (80 episodes on 8 envs; a point mass that moves
/// 10⁻⁹ per step never reaches its target and is truncated after 10⁶ steps) is abandoned at once
/// on SIGINT or SIGTERM: the run writes its checkpoint (owing that evaluation) and ends.
#[test]
fn sigint_and_sigterm_during_a_long_evaluation_stop_the_run_at_once() {
    for (name, sig) in [("sigint", libc::SIGINT), ("sigterm", libc::SIGTERM)] {
        let d = tmp(name);
        let cfg = config(&d, "dt = 1e-9\nmax_steps = 1_000_000", "every = 1\nepisodes = 80");
        let out = d.join("out");
        // 300 ms: well into the first evaluation (after the first vector step).
        let a = signalled(&cfg, &out, &["--steps", "3"], Duration::from_millis(300), sig);
        let (s, elapsed, log) = (a.status, a.stop_time, a.log);
        assert_eq!(s.code(), Some(130), "{name}: {log}");
        assert!(
            log.contains("the evaluation at step 1 is abandoned") && log.contains("resume with:"),
            "{name}: {log}"
        );
        // Not a benchmark: the evaluation alone is minutes of work; a stop takes a few steps.
        assert!(elapsed < Duration::from_secs(20), "{name}: {elapsed:?} to stop");
        let ck = Checkpoint::read(&out.join("checkpoint.safetensors")).unwrap();
        assert_eq!(
            (ck.meta.step, &ck.meta.run["eval_pending"]),
            (1, &serde_json::json!(true))
        );
        assert_eq!(text(&out.join("eval.csv")).lines().count(), 1, "no row for it");
    }
}

#[test]
fn sighup_between_steps_writes_a_checkpoint_to_resume_from() {
    let (cfg, out, a) = long_run_signalled("sighup", Duration::from_millis(500), libc::SIGHUP);
    assert_eq!(a.status.code(), Some(130), "{}", a.log);
    let step = checkpoint_step(&out);
    assert!(step > 0);
    assert_train_csv_intact(&out);
    run_to(&cfg, &out, step + 10, true);
    let eval = text(&out.join("eval.csv"));
    assert_eq!(eval.lines().count(), 2, "the final evaluation only:\n{eval}");
    assert!(eval
        .lines()
        .nth(1)
        .unwrap()
        .starts_with(&format!("{},", step + 10)));
}
