"""Stable-Baselines3 PPO on flyonic/Quadrotor3d-v0 through the native vector env (flyonic.sb3).

    pip install "./python[sb3]"                 # stable-baselines3 and PyTorch (CPU is enough)
    python python/examples/sb3_ppo.py --out runs/sb3_ppo            # until 90 % of the 200 test courses
    python python/examples/sb3_ppo.py --steps 4096 --eval-episodes 8   # a smoke run, seconds

The settings are those of the quick recipe (configs/recipes/quickstart.toml, docs/training.md, "The
quick default"), with which the native trainer flies the 200 test courses after 20-30 CPU-seconds:

- the quick recipe's env (``recipe="quickstart"``: the faithful slow phase in the 1 m off-path
  tube) on 64 envs stepped together in Rust (``FlyonicVecEnv``), 128 steps each per update;
- normalised float32 spaces (``learner=True``: actions in [-1, 1]), remapped here so that 0 is
  the hover command: [-1, 1] covers the recipe's action range ``policy.action_low/high``, whose
  middle is hover (``HoverCentred``);
- a μ head that starts near zero (SB3's orthogonal init with gain 0.01, as the recipe's
  ``policy.mean_init_scale = 0.01``), so the first policy hovers; small action noise
  (``log_std_init = -2``, σ ≈ 0.14 in [-1, 1]);
- a tanh 64-64 MLP for actor and critic, observation normalisation (``VecNormalize``, rewards
  left as they are), γ = 0.995, λ = 0.95, clip 0.2, 4 epochs of 4 minibatches, entropy weight
  0.01, advantage normalisation;
- lr 1e-3 until an evaluation flies 90 % of the validation courses, then 3e-4 (the recipe's two
  phases); the run stops when the test courses are flown at ≥ ``--target`` (both ways the recipe
  counts: sampled and deterministic).

Every ``--eval-every`` transitions it flies the deterministic policy on 200 validation courses (the
recipe's ``eval.validation_seed``), prints the success rate, transitions/s and CPU-seconds so far,
and on a hit confirms it on the 200 test courses of ``flyonic eval`` (the recipe's ``eval.seed``).
docs/python.md and docs/performance.md set its numbers beside ``flyonic bench time-to-fly``.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

import flyonic
from flyonic.sb3 import FlyonicVecEnv


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--steps", type=int, default=20_000_000, help="most transitions to train (default 20 M)")
    p.add_argument("--num-envs", type=int, default=64)
    p.add_argument("--rollout", type=int, default=128, help="steps per env per update")
    p.add_argument("--threads", type=int, default=1, help="Rust threads stepping the envs, and torch's")
    p.add_argument("--eval-every", type=int, default=640_000, help="transitions between evaluations")
    p.add_argument("--eval-episodes", type=int, default=200)
    p.add_argument("--target", type=float, default=0.9, help="stop when the test courses are flown at this rate")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--out", default=None, help="directory for the model and the normaliser (optional)")
    args = p.parse_args()

    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import VecEnvWrapper, VecNormalize

    recipe = flyonic.load_config(flyonic.RECIPES["quickstart"])
    # The recipe's action range (policy.action_low/high, centred on hover) and the env's, [low, high].
    a_low, a_high = recipe["policy"]["action_low"][0], recipe["policy"]["action_high"][0]
    space = flyonic.make("flyonic/Quadrotor3d-v0").unwrapped.action_space
    low, high = float(space.low[0]), float(space.high[0])

    def to_env(actions: np.ndarray) -> np.ndarray:
        """The recipe's range [a_low, a_high] from [-1, 1], as the env's normalised actions over [low, high]."""
        pwm = a_low + (np.clip(actions, -1.0, 1.0) + 1.0) * 0.5 * (a_high - a_low)
        return 2.0 * (pwm - low) / (high - low) - 1.0

    class HoverCentred(VecEnvWrapper):
        """Actions in [-1, 1] over the recipe's range, passed on to the env (``to_env``)."""

        def step_async(self, actions):
            self.venv.step_async(to_env(actions).astype(np.float32))

        def step_wait(self):
            return self.venv.step_wait()

        def reset(self):
            return self.venv.reset()

    torch.set_num_threads(max(1, args.threads))
    raw = FlyonicVecEnv("quadrotor3d", args.num_envs, threads=args.threads, recipe="quickstart", learner=True)
    venv = VecNormalize(HoverCentred(raw), norm_obs=True, norm_reward=False, gamma=0.995)
    venv.seed(args.seed)
    lr = {"now": 1e-3}
    model = PPO(
        "MlpPolicy", venv, seed=args.seed, device="cpu", verbose=0,
        n_steps=args.rollout, batch_size=args.num_envs * args.rollout // 4, n_epochs=4, gamma=0.995,
        gae_lambda=0.95, clip_range=0.2, ent_coef=0.01, vf_coef=0.5, max_grad_norm=0.5,
        learning_rate=lambda _: lr["now"], normalize_advantage=True,
        policy_kwargs=dict(log_std_init=-2.0, net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=torch.nn.Tanh),
    )
    eval_env = recipe["env"]
    start = time.perf_counter()

    def cpu_s() -> float:
        t = os.times()
        return t.user + t.system

    def evaluate(seed: int, deterministic: bool) -> dict:
        def act(obs: np.ndarray) -> np.ndarray:  # the frozen normaliser, then the policy's action
            a = model.predict(venv.normalize_obs(obs).astype(np.float32), deterministic=deterministic)[0]
            return to_env(a)

        return flyonic.evaluate(act, env=eval_env, episodes=args.eval_episodes, seed=seed,
                                deterministic=deterministic, normalize_actions=True)

    class Report(BaseCallback):
        def __init__(self):
            super().__init__()
            self.next = args.eval_every
            self.flown = None

        def _on_step(self) -> bool:
            if self.num_timesteps < self.next:
                return True
            self.next += args.eval_every
            m = evaluate(recipe["eval"]["validation_seed"], True)
            wall = time.perf_counter() - start
            print(f"{self.num_timesteps:>10} transitions  validation {m['success_rate']:.3f}  "
                  f"{self.num_timesteps / wall:,.0f} transitions/s  {cpu_s():,.0f} CPU-s  {wall:,.0f} s", flush=True)
            if m["success_rate"] >= 0.9 and lr["now"] > 3e-4:
                lr["now"] = 3e-4
                print(f"{'':>10} lr 3e-4 from here (the recipe's refine phase)", flush=True)
            if m["success_rate"] >= args.target:
                test = [evaluate(recipe["eval"]["seed"], d)["success_rate"] for d in (False, True)]
                print(f"{'':>10} test courses: {test[0]:.3f} sampled, {test[1]:.3f} deterministic", flush=True)
                if min(test) >= args.target:
                    self.flown = (self.num_timesteps, cpu_s(), time.perf_counter() - start, test)
                    return False
            return True

    report = Report()
    model.learn(args.steps, callback=report)
    if report.flown:
        n, c, w, test = report.flown
        print(f"flown: {n} transitions, {c:,.1f} CPU-s, {w:,.1f} s; test courses {test[0]:.3f} sampled, "
              f"{test[1]:.3f} deterministic")
    else:
        m = evaluate(recipe["eval"]["seed"], True)
        print(f"final: {model.num_timesteps} transitions, test courses {m['success_rate']:.3f} deterministic, "
              f"{cpu_s():,.1f} CPU-s, {time.perf_counter() - start:,.1f} s")
    if args.out:
        os.makedirs(args.out, exist_ok=True)
        model.save(f"{args.out}/model.zip")
        venv.save(f"{args.out}/vecnormalize.pkl")


if __name__ == "__main__":
    main()
