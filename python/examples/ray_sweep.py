"""A seed / learning-rate sweep of flyonic.train trials with Ray Tune.

Each trial is one `flyonic.train` run in its own directory (OUT/<trial>/: config.toml,
checkpoint.safetensors, train.csv, eval.csv, plots/), kept after the sweep; every evaluation's
metrics are reported to Tune as they are written, and the final report hands Tune a checkpoint of
the final policy and the metrics only (OUT/<trial>/final/: checkpoint.safetensors, config.toml,
eval.csv), not the run directory with its snapshots.

A trial whose worker dies (a node lost, a process killed) is restarted up to --max-failures times,
on any node with free CPUs, and resumes exactly from its run directory. A rerun into an OUT that
already holds a trial's run resumes it only when its config is the same (seed, learning rate,
--steps and every other key); otherwise the sweep refuses before it starts.

    python python/examples/ray_sweep.py                       # 2 seeds of configs/recipes/point_mass.toml, local Ray
    python python/examples/ray_sweep.py --config configs/paper/quadrotor3d_slow.toml --trials 4 --lr 3e-4 1e-4
    python python/examples/ray_sweep.py --address auto        # on a running cluster (`ray start --head`)
    python python/examples/ray_sweep.py --address ray://HEAD_IP:10001   # Ray Client: pip install "ray[client]"

On a cluster, OUT must be a directory every node can write (a shared file system), or pass
--storage with a path or URI Ray can sync to (docs/python.md).
"""

import argparse
import itertools
import math
import os
import shutil
from pathlib import Path

import ray
from ray import tune

import flyonic

ROOT = Path(__file__).resolve().parents[2]


def trial_config(params):
    """The training config of one trial: the base config with its seed, learning rate, threads and steps."""
    cfg = flyonic.load_config(params["config"])
    cfg["seed"] = params["seed"]
    cfg["ppo"]["lr"] = params["lr"]
    cfg["threads"] = params["threads"]
    if params["steps"] is not None:
        cfg["train"]["total_steps"] = params["steps"]
    return cfg


def trial_dir(params):
    """The run directory of one trial."""
    return Path(params["out"]) / f"seed{params['seed']}_lr{params['lr']:g}"


def trial(params):
    """One Tune trial: train the base config with this trial's seed and learning rate, resuming
    its run directory when a checkpoint is there (a restarted trial, or a rerun main() allowed)."""
    cfg = trial_config(params)
    out = trial_dir(params)

    def report(row):
        if row["kind"] == "eval":
            tune.report({k: v for k, v in row.items() if k != "kind"})

    summary = flyonic.train(cfg, out=out, callback=report, resume=(out / "checkpoint.safetensors").exists())
    final = dict(summary["last_eval"] or {})
    final.update(run_dir=str(out), done_steps=summary["steps"])
    slim = out / "final"
    slim.mkdir(exist_ok=True)
    for name in ("checkpoint.safetensors", "config.toml", "eval.csv"):
        shutil.copyfile(out / name, slim / name)
    tune.report(final, checkpoint=tune.Checkpoint.from_directory(str(slim)))


def settings_differ(params):
    """The keys in which the run already in this trial's directory differs from this trial's
    config, as "key: value there, value asked" (empty when there is none or they agree; the
    thread count may differ, results do not depend on it)."""
    saved = trial_dir(params) / "config.toml"
    if not saved.exists():
        return []
    out = []

    def walk(key, a, b):
        if isinstance(a, dict) and isinstance(b, dict):
            for k in sorted(set(a) | set(b)):
                walk(f"{key}.{k}" if key else k, a.get(k), b.get(k))
        elif a != b and key != "threads":
            out.append(f"{key}: {a!r} there, {b!r} asked")

    walk("", flyonic.load_config(str(saved)), trial_config(params))
    return out


def sweep(trainable, space, out, storage=None, max_failures=2):
    """The Tune sweep of `trainable` over `space` (the grid of main()): each trial with its
    threads as Ray CPUs, restarted up to `max_failures` times when its worker dies."""
    return tune.Tuner(
        tune.with_resources(trainable, {"cpu": space["threads"]}),
        param_space=space,
        run_config=tune.RunConfig(
            name="flyonic_sweep",
            storage_path=storage or os.path.join(out, "tune"),
            failure_config=tune.FailureConfig(max_failures=max_failures),
            verbose=0,
        ),
    )


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--config", default=str(ROOT / "configs" / "recipes" / "point_mass.toml"), help="base training config")
    ap.add_argument("--trials", type=int, default=2, help="seeds per learning rate (default 2)")
    ap.add_argument("--lr", type=float, nargs="+", default=None, help="learning rates (default: the config's)")
    ap.add_argument("--steps", type=int, default=None, help="override train.total_steps (vector steps)")
    ap.add_argument("--threads", type=int, default=1, help="threads (and Ray CPUs) per trial")
    ap.add_argument("--out", default="runs/ray_sweep", help="parent directory of the trials' run directories")
    ap.add_argument("--address", default=None, help="Ray cluster address (default: start Ray locally)")
    ap.add_argument("--cpus", type=int, default=None, help="CPUs of the local Ray instance (default: all)")
    ap.add_argument("--storage", default=None, help="Tune's storage path or URI (default: OUT/tune)")
    ap.add_argument("--max-failures", type=int, default=2, help="restarts of a trial whose worker dies (default 2; 0: none, -1: unlimited)")
    args = ap.parse_args()

    base = flyonic.load_config(args.config)  # fails here, not in every trial, if the config is bad
    lrs = args.lr or [base["ppo"]["lr"]]
    out = os.path.abspath(args.out)
    seeds = [base["seed"] + i for i in range(args.trials)]
    common = {"config": os.path.abspath(args.config), "out": out, "steps": args.steps, "threads": args.threads}
    # A rerun into the same OUT resumes a trial's run only when it is the same run.
    clashes = []
    for seed, lr in itertools.product(seeds, lrs):
        params = dict(common, seed=seed, lr=lr)
        for d in settings_differ(params):
            clashes.append(f"{trial_dir(params)}: {d}")
    if clashes:
        raise SystemExit(
            "ray_sweep: OUT already holds runs with other settings (a rerun resumes a trial only when they match):\n  "
            + "\n  ".join(clashes)
            + "\nuse another --out, or remove those directories"
        )
    if args.address:
        ray.init(address=args.address)
    else:
        ray.init(num_cpus=args.cpus, include_dashboard=False)
    space = dict(common, seed=tune.grid_search(seeds), lr=tune.grid_search(lrs))
    results = sweep(trial, space, out, args.storage, args.max_failures).fit()
    print(f"{'seed':>6} {'lr':>9} {'success_rate':>12} {'avg_velocity':>12} {'mean_return':>11}  run directory")
    for r in results:
        if r.error:
            print(f"trial failed: {r.error}")
            continue
        m, c = r.metrics, r.config

        def fmt(x):
            return "nan" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.4f}"

        print(f"{c['seed']:>6} {c['lr']:>9.3g} {fmt(m.get('success_rate')):>12} {fmt(m.get('avg_velocity')):>12} {fmt(m.get('mean_return')):>11}  {m['run_dir']}")
    if results.errors:
        raise SystemExit(1)


if __name__ == "__main__":
    main()
