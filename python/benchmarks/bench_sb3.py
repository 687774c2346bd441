"""Transitions/s of flyonic.sb3.FlyonicVecEnv against SB3's DummyVecEnv over single envs
(docs/performance.md, "Stable-Baselines3"). Needs stable-baselines3 (pip install "./python[sb3]").

    python python/benchmarks/bench_sb3.py [--num-envs 8] [--seconds 2]

Both with the quick recipe's env and learner spaces (float32 observations, actions in [-1, 1]):
``step`` alone with zero actions, then SB3 PPO's rollout collection (``collect_rollouts``, 3 rollouts
of 512 steps, PyTorch on one thread). CPU time of this process, so that other processes count less.
"""

import argparse
import time

import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import CallbackList
from stable_baselines3.common.vec_env import DummyVecEnv

import flyonic
from flyonic.sb3 import FlyonicVecEnv


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--num-envs", type=int, default=8)
    p.add_argument("--seconds", type=float, default=2.0)
    a = p.parse_args()
    n = a.num_envs
    torch.set_num_threads(1)
    makers = {
        "FlyonicVecEnv": lambda: FlyonicVecEnv("quadrotor3d", n, recipe="quickstart", learner=True),
        "DummyVecEnv": lambda: DummyVecEnv(
            [lambda: flyonic.make("quadrotor3d", recipe="quickstart", normalize_actions=True, dtype=np.float32)] * n
        ),
    }
    for name, make in makers.items():
        venv = make()
        venv.seed(0)
        venv.reset()
        actions = np.zeros((n, 4), dtype=np.float32)
        t0, k = time.process_time(), 0
        while time.process_time() - t0 < a.seconds:
            venv.step(actions)
            k += 1
        steps = k * n / (time.process_time() - t0)
        model = PPO("MlpPolicy", make(), n_steps=512, batch_size=1024, n_epochs=1, seed=0, device="cpu")
        model._setup_learn(10**7, None)
        callback = CallbackList([])
        callback.init_callback(model)
        t0, w0 = time.process_time(), time.perf_counter()
        for _ in range(3):
            model.collect_rollouts(model.env, callback, model.rollout_buffer, n_rollout_steps=512)
        cpu, wall = time.process_time() - t0, time.perf_counter() - w0
        print(f"{name:14s} step {steps:12,.0f} transitions/s   PPO rollout {3 * 512 * n / cpu:9,.0f} transitions/s "
              f"(wall {3 * 512 * n / wall:,.0f})", flush=True)


if __name__ == "__main__":
    main()
