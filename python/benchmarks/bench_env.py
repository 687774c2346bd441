"""Steps/s of flyonic envs from Python against a pure-numpy Crazyflie env (docs/performance.md).

    python python/benchmarks/bench_env.py [--seconds S]

Single env: a Python loop calling ``step`` (and ``reset`` at episode ends) on the bare
``FlyonicEnv``, on ``gymnasium.make``'s wrapped env, and on the native call alone. Vector env:
transitions/s (N × steps/s) of ``flyonic.VectorEnv`` on one thread at N = 8, 64, 1024, with and
without per-step info arrays, and the SB3 adapter ``flyonic.sb3.FlyonicVecEnv`` (no SB3 needed),
against the batched numpy env. Near-hover actions, so episodes run
long and end now and then (auto-reset included).
"""

import argparse
import platform
import time

import gymnasium as gym
import numpy as np

import flyonic
from flyonic.sb3 import FlyonicVecEnv
from numpy_crazyflie import NumpyCrazyflie, NumpyCrazyflieBatch


def rate(fn, seconds):
    """Calls of ``fn`` per second of this process's CPU time (best of 3 runs of about ``seconds`` / 3
    each). CPU time, not wall time, so that other processes on a busy machine count less; every
    measurement here is single-threaded."""
    clock = time.process_time
    fn()
    calls, t0 = 0, clock()
    while clock() - t0 < 0.05:
        fn()
        calls += 1
    per_run = max(int(calls * seconds / 3 / 0.05), 1)
    best = 0.0
    for _ in range(3):
        t0 = clock()
        for _ in range(per_run):
            fn()
        best = max(best, per_run / (clock() - t0))
    return best


def loop(env, action):
    """One step of ``env`` (reset at episode ends) per call."""
    step, reset = env.step, env.reset
    reset()

    def one():
        _, _, terminated, truncated, _ = step(action)
        if terminated or truncated:
            reset()

    return one


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--seconds", type=float, default=3.0, help="time per measurement")
    a = p.parse_args()
    s = a.seconds
    hover = np.full(4, 1.70)
    print(f"# {platform.processor() or platform.machine()}, Python {platform.python_version()}, numpy {np.__version__}, gymnasium {gym.__version__}")
    rows = [
        ("one env, FlyonicEnv.step (bare)", rate(loop(flyonic.FlyonicEnv("quadrotor3d"), hover), s)),
        ("one env, gymnasium.make(...).step (wrapped)", rate(loop(gym.make("flyonic/Quadrotor3d-v0"), hover), s)),
        ("one env, native call only (_native.Env.step)", rate(loop(flyonic.FlyonicEnv("quadrotor3d")._env, hover), s)),
        ("one env, pure-numpy Crazyflie step (baseline)", rate(loop(NumpyCrazyflie(0), hover), s)),
    ]
    for name, r in rows:
        print(f"{name:55s} {r / 1e6:8.3f} M steps/s  ({1e6 / r:6.2f} µs/step)")
    for n in (8, 64, 1024):
        acts = np.tile(hover, (n, 1)) + 0.01 * (np.arange(n) % 5)[:, None]
        for label, kwargs in (("info", {}), ("no step info, no copy", {"step_info": False, "copy": False})):
            venv = flyonic.VectorEnv("quadrotor3d", num_envs=n, threads=1, **kwargs)
            venv.reset(seed=0)
            r = rate(lambda: venv.step(acts), s) * n
            print(f"VectorEnv N={n:5d} ({label:22s})                {r / 1e6:8.3f} M transitions/s")
        sb3 = FlyonicVecEnv("quadrotor3d", num_envs=n)
        sb3.reset()
        r = rate(lambda: sb3.step(acts), s) * n
        print(f"flyonic.sb3.FlyonicVecEnv N={n:5d} (SB3 step, infos list)    {r / 1e6:8.3f} M transitions/s")
        batch = NumpyCrazyflieBatch(n, 0)
        r = rate(lambda: batch.step(acts), s) * n
        print(f"numpy batch N={n:5d} (baseline)                          {r / 1e6:8.3f} M transitions/s")


if __name__ == "__main__":
    main()
