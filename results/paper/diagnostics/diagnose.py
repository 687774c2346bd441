"""Diagnose what a policy does in its env: action statistics, PWM saturation, episode lengths,
end reasons and waypoints reached, over seeded test episodes flown with sampled actions (as the
original evaluates). Used for the faithful 3D slow phase (results/paper/README.md, "Why the
faithful 3D slow phase learns slowly").

    python results/paper/diagnostics/diagnose.py CHECKPOINT [CHECKPOINT ...] [--episodes 200] [--json OUT]

Needs the Python package (`pip install ./python`). The env is each checkpoint's own training env;
the courses are the ones `flyonic eval --seed 1000003` flies one by one (env seed s + episode index).
"""
import argparse
import collections
import json

import numpy as np

import flyonic


def diagnose(path, episodes, seed):
    policy = flyonic.Policy.load(path)
    env = flyonic.make(policy.env_kind, config=policy.config["env"])
    high = env.action_space.high
    actions, lengths, ends, reached = [], [], collections.Counter(), []
    speeds = []
    for k in range(episodes):
        obs, info = env.reset(seed=seed + k)
        policy_seed = seed + k
        first = True
        while True:
            a = policy.act(obs, deterministic=False, seed=policy_seed if first else None)
            first = False
            actions.append(a)
            obs, _, terminated, truncated, info = env.step(np.clip(a, 0.0, high))
            speeds.append(info["speed"])
            if terminated or truncated:
                break
        lengths.append(info["steps"])
        ends[info["end_reason"]] += 1
        reached.append(info["reached"] - 1)
    a = np.asarray(actions)
    return {
        "checkpoint": path,
        "step": policy.step,
        "episodes": episodes,
        "action_mean": a.mean(axis=0).round(4).tolist(),
        "action_std": a.std(axis=0).round(4).tolist(),
        "below_zero": float((a < 0.0).mean()),
        "above_max": float((a > high).mean()),
        "pwm_mean": float((22000.0 * np.clip(a, 0.0, high)).mean()),
        "episode_length_mean": float(np.mean(lengths)),
        "episode_length_p10_p50_p90": np.percentile(lengths, [10, 50, 90]).tolist(),
        "end_reasons": dict(ends),
        "targets_reached_mean": float(np.mean(reached)),
        "targets_reached_hist": np.bincount(reached).tolist(),
        "speed_mean": float(np.mean(speeds)),
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("checkpoints", nargs="+")
    ap.add_argument("--episodes", type=int, default=200)
    ap.add_argument("--seed", type=int, default=1000003)
    ap.add_argument("--json")
    args = ap.parse_args()
    rows = [diagnose(p, args.episodes, args.seed) for p in args.checkpoints]
    for r in rows:
        print(json.dumps(r))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1)


if __name__ == "__main__":
    main()
