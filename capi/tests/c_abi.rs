//! The C ABI from C: capi/tests/c/episode.c is compiled with gcc against include/flyonic.h and
//! libflyonic.so, run, and every observation, reward and flag it prints must equal, bit for bit,
//! what flyonic's Rust environments give for the same seed and actions.

use flyonic::checkpoint::load_policy;
use flyonic::env::{env_rng, make_env, EnvConfig};
use std::path::{Path, PathBuf};
use std::process::Command;

mod common;
use common::lib_dir;

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/..");

/// capi/tests/c/episode.c, compiled once per test process.
fn episode_binary() -> PathBuf {
    static BIN: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    BIN.get_or_init(|| {
        let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("episode-{}", std::process::id()));
        let lib = lib_dir();
        let status = Command::new("gcc")
            .args([
                "-std=c99",
                "-Wall",
                "-Wextra",
                "-Werror",
                "-pedantic",
                "-O2",
                "-ffp-contract=off",
            ])
            .arg(format!("-I{ROOT}/include"))
            .arg(format!("{ROOT}/capi/tests/c/episode.c"))
            .arg(format!("-L{}", lib.display()))
            .args(["-lflyonic", "-lm"])
            // DT_RPATH, not RUNPATH: it comes before LD_LIBRARY_PATH, which `cargo test` points at
            // its own target directory, so the program loads the library `lib_dir` chose.
            .arg(format!("-Wl,--disable-new-dtags,-rpath,{}", lib.display()))
            .arg("-o")
            .arg(&out)
            .status()
            .expect("gcc must be installed");
        assert!(status.success(), "gcc failed on capi/tests/c/episode.c");
        out
    })
    .clone()
}

/// Run the C program; its stdout.
fn run_c(args: &[&str]) -> String {
    let out = Command::new(episode_binary()).args(args).output().unwrap();
    assert!(
        out.status.success(),
        "episode {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// The test action of episode.c (same operations in the same order, so the same bits).
fn test_action(lo: &[f64], hi: &[f64], k: usize, a: &mut [f64]) {
    for j in 0..a.len() {
        a[j] = lo[j] + 0.2 * (hi[j] - lo[j]) + 0.01 * ((k * (j + 1)) % 7) as f64;
    }
}

fn row(tag: &str, r: usize, v: &[f64]) -> String {
    let nums: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
    format!("{tag} {r} {}", nums.join(" "))
}

/// The C program's lines with every number parsed back and printed as Rust does, so that two
/// outputs compare equal exactly when their numbers are the same doubles.
fn normalise(text: &str) -> Vec<String> {
    text.lines()
        .map(|l| {
            let mut it = l.split(' ');
            let tag = it.next().unwrap();
            let rest: Vec<String> = it
                .map(|w| {
                    format!(
                        "{:?}",
                        w.parse::<f64>().unwrap_or_else(|_| panic!("bad number {w}"))
                    )
                })
                .collect();
            format!("{tag} {}", rest.join(" "))
        })
        .collect()
}

/// What `episode env|policy CONFIG SEED STEPS [POLICY]` must print, from the Rust env.
fn rust_episode(config: &str, seed: u64, steps: usize, policy: Option<&str>) -> Vec<String> {
    let cfg = EnvConfig::from_toml_str(config, "test").unwrap();
    let mut env = make_env(&cfg).unwrap();
    let spec = env.spec();
    let (od, ad) = (spec.obs_dim(), spec.action_dim());
    let mut policy = policy.map(|p| load_policy(Path::new(p)).unwrap().policy);
    let mut lines = vec![format!("sizes {od} {ad}")];
    let mut rng = env_rng(seed, 0);
    let mut obs = env.reset(&mut rng).unwrap().to_vec();
    lines.push(row("obs", 0, &obs));
    let mut a = vec![0.0; ad];
    for k in 0..steps {
        match policy.as_mut() {
            // Deterministic acting draws no random number; any RNG will do.
            Some(p) => p.act(&obs, 1, true, &mut env_rng(0, 0), &mut a),
            None => test_action(
                &spec.effective_action_space.low,
                &spec.effective_action_space.high,
                k,
                &mut a,
            ),
        }
        let s = env.step(&a).unwrap();
        lines.push(format!(
            "step {k} 0 {:?} {} {}",
            s.reward,
            u8::from(s.terminated),
            u8::from(s.truncated)
        ));
        obs = s.obs.to_vec();
        lines.push(row("obs", 0, &obs));
        if s.done() {
            break;
        }
    }
    let i = env.info();
    let end = i.end.map_or(-1.0, |r| {
        // FLYONIC_END_* of include/flyonic.h.
        [
            "body_rate",
            "speed",
            "crashed",
            "time_limit",
            "off_path",
            "success",
            "invalid_action",
            "non_finite",
        ]
        .iter()
        .position(|n| *n == r.name())
        .unwrap() as f64
    });
    lines.push(row(
        "info",
        0,
        &[
            i.t,
            i.steps as f64,
            i.reached as f64,
            i.n_targets as f64,
            i.progress,
            i.path_length,
            i.speed,
            i.off_path,
            i.episode_return,
            i.completion_time.unwrap_or(f64::NAN),
            end,
        ],
    ));
    normalise(&lines.join("\n"))
}

/// Equal line by line; on failure the first differing line is shown, not both outputs.
fn assert_same(c: &[String], r: &[String], what: &str) {
    if let Some(i) = (0..c.len().max(r.len())).find(|&i| c.get(i) != r.get(i)) {
        panic!(
            "{what}: line {i} differs:\n  C:    {:?}\n  Rust: {:?}",
            c.get(i),
            r.get(i)
        );
    }
}

#[test]
fn one_env_episode_matches_the_rust_env_exactly() {
    for (config, seed) in [
        ("env = \"quadrotor3d\"", 3),
        ("env = \"vtol2d\"\nphase = \"fast\"", 11),
        ("env = \"office\"", 5),
    ] {
        let c = normalise(&run_c(&["env", config, &seed.to_string(), "1000"]));
        let r = rust_episode(config, seed, 1000, None);
        assert!(c.len() > 10, "{config}: a real episode ({} lines)", c.len());
        assert_same(&c, &r, config);
    }
}

#[test]
fn a_whole_run_config_with_an_env_table_is_read() {
    let c = normalise(&run_c(&[
        "env",
        "[env]\nenv = \"vtol2d\"\nr_tol = 0.3\n\n[ppo]\nlr = 1e-4",
        "2",
        "50",
    ]));
    assert_same(
        &c,
        &rust_episode("env = \"vtol2d\"\nr_tol = 0.3", 2, 50, None),
        "[env] table",
    );
}

#[test]
fn a_whole_run_config_gives_the_env_flyonic_eval_flies() {
    // `flyonic eval`/`fly` fly a run's policy on `eval.env` over `[env]` with the last curriculum
    // phase's overrides (here another course, r_tol and time_penalty); so does the C ABI.
    let run = "[env]\nenv = \"vtol2d\"\nr_tol = 0.3\ntime_penalty = 0.5\n\n[eval]\nenv = { r_tol = 0.4 }\n\n\
               [[curriculum.phase]]\nname = \"a\"\nsteps = 10\n\n[[curriculum.phase]]\nname = \"b\"\n\
               env = { time_penalty = 0.25, num_waypoints = 3 }\n";
    let flown = flyonic::config::TrainConfig::from_toml_str(run, Path::new("run"))
        .unwrap()
        .flown_env_table();
    let flown = toml::to_string(&flown).unwrap();
    assert!(
        flown.contains("r_tol = 0.4") && flown.contains("time_penalty = 0.25"),
        "{flown}"
    );
    let c = normalise(&run_c(&["env", run, "2", "300"]));
    assert_same(&c, &rust_episode(&flown, 2, 300, None), "whole run config");
}

#[test]
fn the_largest_sizes_work_or_are_memory_errors_under_4_gib() {
    // `flyonic_policy_act` with n = 2·10⁶ and `flyonic_vec_env_create` with 2^20 envs, in a
    // process limited to 4 GiB of address space: each works or is FLYONIC_ERR_MEMORY, no abort.
    let policy = format!("{ROOT}/results/paper/quadrotor3d_slow/checkpoint.safetensors");
    let out = Command::new("sh")
        .arg("-c")
        .arg("ulimit -v 4194304 && exec \"$0\" memory 'env = \"quadrotor3d\"' \"$1\"")
        .arg(episode_binary())
        .arg(&policy)
        .output()
        .unwrap();
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
    );
    assert!(
        out.status.success() && stdout.trim() == "memory ok",
        "{:?}: {stdout}{stderr}",
        out.status
    );
}

#[test]
fn policy_episode_matches_the_rust_policy_exactly() {
    let policy = format!("{ROOT}/results/paper/vtol2d_slow/checkpoint.safetensors");
    let config = "env = \"vtol2d\"";
    let c = normalise(&run_c(&["policy", config, "4", "1000", &policy]));
    assert_same(&c, &rust_episode(config, 4, 1000, Some(&policy)), "policy");
}

#[test]
fn vector_env_matches_single_envs_on_their_streams_with_auto_reset() {
    let (config, seed, steps, n) = ("env = \"quadrotor3d\"", 7u64, 120, 3usize);
    let c = normalise(&run_c(&[
        "vec",
        config,
        &seed.to_string(),
        &steps.to_string(),
        &n.to_string(),
    ]));
    // Env i alone: courses from env_rng(seed, i); when an episode ends its next one starts in the same
    // step and the row shows the new first observation.
    let cfg = EnvConfig::from_toml_str(config, "test").unwrap();
    let mut envs: Vec<_> = (0..n).map(|_| make_env(&cfg).unwrap()).collect();
    let mut rngs: Vec<_> = (0..n).map(|i| env_rng(seed, i)).collect();
    let spec = envs[0].spec();
    let (lo, hi) = (
        &spec.effective_action_space.low,
        &spec.effective_action_space.high,
    );
    let mut lines = vec![format!("sizes {} {}", spec.obs_dim(), spec.action_dim())];
    for (i, (e, r)) in envs.iter_mut().zip(&mut rngs).enumerate() {
        lines.push(row("obs", i, e.reset(r).unwrap()));
    }
    let mut a = vec![0.0; spec.action_dim()];
    let mut ended = 0;
    for k in 0..steps {
        for (i, (e, r)) in envs.iter_mut().zip(&mut rngs).enumerate() {
            test_action(lo, hi, k + i, &mut a);
            let s = e.step(&a).unwrap();
            let (reward, term, trunc, done) = (s.reward, s.terminated, s.truncated, s.done());
            let mut obs = s.obs.to_vec();
            if done {
                ended += 1;
                obs = e.reset(r).unwrap().to_vec();
            }
            lines.push(format!(
                "step {k} {i} {reward:?} {} {}",
                u8::from(term),
                u8::from(trunc)
            ));
            lines.push(row("obs", i, &obs));
        }
    }
    assert!(
        ended >= n,
        "the test must cover auto-resets ({ended} episodes ended)"
    );
    assert_same(&c, &normalise(&lines.join("\n")), "vector env");
}

#[test]
fn errors_are_codes_with_messages() {
    let policy = format!("{ROOT}/results/paper/vtol2d_slow/checkpoint.safetensors");
    assert_eq!(
        run_c(&["errors", "env = \"vtol2d\"", &policy]).trim(),
        "errors ok"
    );
}
