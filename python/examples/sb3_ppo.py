"""Stable-Baselines3 PPO on flyonic/Quadrotor3d-v0 through the native vector env (flyonic.sb3).

    pip install "./python[sb3]"                 # stable-baselines3 and PyTorch (CPU is enough)
    python python/examples/sb3_ppo.py --steps 8000000 --out runs/sb3_ppo
    python python/examples/sb3_ppo.py --steps 4096 --eval-episodes 8      # a smoke run, seconds

The settings are the quick recipe's (configs/recipes/quickstart.toml, docs/training.md), which the native
trainer flies with (94.5 % of the 200 test courses after 8 M transitions):

- the quick recipe's env (``recipe="quickstart"``: the faithful slow phase with the 1 m off-path
  tube) on 8 envs, stepped together in Rust (``FlyonicVecEnv``);
- normalised float32 spaces (``learner=True``: actions in [-1, 1] mapped onto the effective PWM
  range, so SB3's clipping to the action space is the recipe's squashing range);
- small initial action noise: ``log_std_init = -2`` (σ ≈ 0.14 in [-1, 1], about the recipe's
  σ ≈ 0.2 in PWM units after its tanh);
- observation normalisation (``VecNormalize``, rewards left as they are), γ = 0.995, λ = 0.95,
  clip 0.2, 4 epochs of 4 minibatches over 8 × 1024-step rollouts, lr 3e-4 annealed linearly,
  entropy weight 0.01, advantage normalisation, a tanh 256-256 MLP for actor and critic.

Every ``--eval-every`` transitions it flies the deterministic policy on the 200 seeded test courses
of ``flyonic eval`` (``flyonic.evaluate`` with the observation normaliser frozen) and prints the
success rate, the transitions per second so far and the wall time, so the time to 90 % can be set
beside ``flyonic train`` (``transitions_per_s`` in its summary, docs/performance.md).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import flyonic
from flyonic.sb3 import FlyonicVecEnv


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--steps", type=int, default=8_000_000, help="transitions to train (default 8 M)")
    p.add_argument("--num-envs", type=int, default=8)
    p.add_argument("--threads", type=int, default=1, help="Rust threads stepping the envs")
    p.add_argument("--eval-every", type=int, default=400_000, help="transitions between evaluations")
    p.add_argument("--eval-episodes", type=int, default=200)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--out", default=None, help="directory for the model and the normaliser (optional)")
    args = p.parse_args()

    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import VecNormalize

    torch.set_num_threads(max(1, args.threads))
    venv = VecNormalize(
        FlyonicVecEnv("quadrotor3d", args.num_envs, threads=args.threads, recipe="quickstart", learner=True),
        norm_obs=True, norm_reward=False, gamma=0.995,
    )
    venv.seed(args.seed)
    rollout = 1024
    model = PPO(
        "MlpPolicy", venv, seed=args.seed, device="cpu", verbose=0,
        n_steps=rollout, batch_size=args.num_envs * rollout // 4, n_epochs=4, gamma=0.995, gae_lambda=0.95,
        clip_range=0.2, ent_coef=0.01, vf_coef=0.5, max_grad_norm=0.5, learning_rate=lambda f: 3e-4 * f,
        normalize_advantage=True,
        policy_kwargs=dict(log_std_init=-2.0, net_arch=dict(pi=[256, 256], vf=[256, 256]), activation_fn=torch.nn.Tanh),
    )
    # The quick recipe's env and test courses (its eval seed and 8 envs: the courses of `flyonic eval`).
    eval_env = flyonic.load_config(flyonic.RECIPES["quickstart"])["env"]
    start = time.perf_counter()

    def evaluate() -> dict:
        def act(obs: np.ndarray) -> np.ndarray:  # the frozen normaliser, then the mean action
            return model.predict(venv.normalize_obs(obs).astype(np.float32), deterministic=True)[0]

        return flyonic.evaluate(act, env=eval_env, episodes=args.eval_episodes, normalize_actions=True)

    class Report(BaseCallback):
        def __init__(self):
            super().__init__()
            self.next = args.eval_every

        def _on_step(self) -> bool:
            if self.num_timesteps >= self.next:
                self.next += args.eval_every
                m = evaluate()
                wall = time.perf_counter() - start
                print(f"{self.num_timesteps:>10} transitions  success {m['success_rate']:.3f}  "
                      f"{self.num_timesteps / wall:,.0f} transitions/s  {wall:,.0f} s", flush=True)
            return True

    model.learn(args.steps, callback=Report())
    m = evaluate()
    wall = time.perf_counter() - start
    print(f"final: {args.steps} transitions, success {m['success_rate']:.3f}, {wall:,.0f} s, "
          f"{args.steps / wall:,.0f} transitions/s")
    if args.out:
        model.save(f"{args.out}/model.zip")
        venv.save(f"{args.out}/vecnormalize.pkl")


if __name__ == "__main__":
    main()
