//! Load a trained policy and let it fly one episode of the environment it was trained on.
//!
//! ```sh
//! cargo run --release --example policy_act                     # the shipped 3D slow-phase policy
//! cargo run --release --example policy_act -- runs/quickstart/checkpoint.safetensors --seed 3
//! cargo run --release --example policy_act -- CHECKPOINT --jsonl   # every step's observation and action
//! ```
//!
//! The checkpoint holds the networks, the observation statistics and the action squash
//! ([`flyonic::checkpoint::load_policy`]); its training config names the environment. The policy
//! flies the mean action (`deterministic`). With `--jsonl` each step prints one JSON line
//! `{"obs": […], "action": […]}`, the observation the policy saw and the action it sent (the
//! PyTorch/numpy snippet of docs/training.md is checked against these lines), then a summary line.

use flyonic::checkpoint::load_policy;
use flyonic::env::EnvChoice;
use flyonic::env::{env_rng, make_env};
use flyonic::Error;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::path::PathBuf;

const SHIPPED: &str = "results/quadrotor3d_slow_improved/checkpoint.safetensors";

fn main() -> flyonic::Result<()> {
    let mut path = PathBuf::from(SHIPPED);
    let (mut seed, mut jsonl) = (1, false);
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--jsonl" => jsonl = true,
            "--seed" => {
                let v = args.next().unwrap_or_default();
                seed = v
                    .parse()
                    .map_err(|_| Error::invalid("--seed", &v, "an integer ≥ 0"))?;
            }
            _ => path = PathBuf::from(a),
        }
    }
    let loaded = load_policy(&path)?;
    let EnvChoice::Flight(cfg) = EnvChoice::parse(&loaded.config.env)? else {
        return Err(Error::invalid(
            "CHECKPOINT",
            path.display(),
            "a policy for a flight environment (quadrotor3d, vtol2d, office)",
        ));
    };
    let mut policy = loaded.policy;
    let mut env = make_env(&cfg)?;
    let mut obs = env.reset(&mut env_rng(seed, 0))?.to_vec();
    let mut action = vec![0.0; policy.action_dim()];
    // Deterministic acting draws no random number; the generator is only part of the signature.
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    loop {
        policy.act(&obs, 1, true, &mut rng, &mut action);
        if jsonl {
            println!("{}", serde_json::json!({ "obs": obs, "action": action }));
        }
        let step = env.step(&action)?;
        if step.done() {
            let info = step.info;
            let summary = format!(
                "{} policy (step {}) on {} seed {seed}: {} after {} steps, {} of {} targets, return {:.4}{}",
                loaded.env_kind,
                loaded.step,
                cfg.env.name(),
                info.end.map_or("-".to_string(), |e| e.to_string()),
                info.steps,
                info.reached,
                info.n_targets,
                info.episode_return,
                info.completion_time
                    .map_or(String::new(), |t| format!(", completion time {t:.3} s"))
            );
            if jsonl {
                println!("{}", serde_json::json!({ "summary": summary }));
            } else {
                println!("{summary}");
            }
            return Ok(());
        }
        obs.copy_from_slice(step.obs);
    }
}
