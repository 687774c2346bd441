"""Evaluate the shipped 3D slow-phase policy with the paper's protocol, as `flyonic eval` does.

    python python/examples/evaluate_shipped_policy.py               # 200 test episodes
    python python/examples/evaluate_shipped_policy.py --episodes 20
"""

import argparse
from pathlib import Path

import numpy as np

import flyonic

ROOT = Path(__file__).resolve().parents[2]
CHECKPOINT = ROOT / "results" / "quadrotor3d_slow_improved" / "checkpoint.safetensors"

ap = argparse.ArgumentParser()
ap.add_argument("--checkpoint", default=str(CHECKPOINT))
ap.add_argument("--episodes", type=int, default=None, help="default: the training config's eval.episodes (200)")
args = ap.parse_args()

def f(x):
    return "n/a" if x is None else f"{x:.3f}"  # None: no successful episode


policy = flyonic.Policy.load(args.checkpoint)
print(policy)
for deterministic in (False, True):
    m = flyonic.evaluate(policy, episodes=args.episodes, deterministic=deterministic)
    print(f"{'deterministic' if deterministic else 'stochastic':>13}: {m['episodes']} episodes, "
          f"success rate {m['success_rate']:.3f}, avg velocity {f(m['avg_velocity'])} m/s, "
          f"avg / best time {f(m['avg_completion_time'])} / {f(m['best_completion_time'])} s, "
          f"mean return {m['mean_return']:.2f}")

# The same protocol measures any function of a batch of observations, here the policy's mean
# action with a little extra noise, clipped to the action space (evaluate checks actions as the
# env does; strict_actions=False would pass them on to the env's own clamp instead):
rng = np.random.default_rng(0)
space = flyonic.FlyonicEnv("quadrotor3d").action_space


def noisy(obs):
    return np.clip(policy.act(obs, deterministic=True) + rng.normal(0, 0.05, (len(obs), 4)), space.low, space.high)


m = flyonic.evaluate(noisy, env=policy.config["env"], episodes=args.episodes or 200)
print(f"  mean + noise: success rate {m['success_rate']:.3f}, mean return {m['mean_return']:.2f}")
