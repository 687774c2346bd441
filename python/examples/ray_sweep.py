"""A seed / learning-rate sweep of flyonic.train trials with Ray Tune.

Each trial is one `flyonic.train` run in its own directory (OUT/<trial>/: config.toml,
checkpoint.safetensors, train.csv, eval.csv, plots/), kept after the sweep; every evaluation's
metrics are reported to Tune as they are written, and the final report carries the run directory
as a Tune checkpoint.

    python python/examples/ray_sweep.py                       # 2 seeds of configs/recipes/point_mass.toml, local Ray
    python python/examples/ray_sweep.py --config configs/paper/quadrotor3d_slow.toml --trials 4 --lr 3e-4 1e-4
    python python/examples/ray_sweep.py --address auto        # on a running cluster (`ray start --head`)

On a cluster, OUT must be a directory every node can write (a shared file system), or pass
--storage with a path or URI Ray can sync to (docs/python.md).
"""

import argparse
import math
import os
from pathlib import Path

import ray
from ray import tune

import flyonic

ROOT = Path(__file__).resolve().parents[2]


def trial(params):
    """One Tune trial: train the base config with this trial's seed and learning rate."""
    cfg = flyonic.load_config(params["config"])
    cfg["seed"] = params["seed"]
    cfg["ppo"]["lr"] = params["lr"]
    cfg["threads"] = params["threads"]
    out = Path(params["out"]) / f"seed{params['seed']}_lr{params['lr']:g}"

    def report(row):
        if row["kind"] == "eval":
            tune.report({k: v for k, v in row.items() if k != "kind"})

    summary = flyonic.train(cfg, out=out, steps=params["steps"], callback=report, resume=(out / "checkpoint.safetensors").exists())
    final = dict(summary["last_eval"] or {})
    final.update(run_dir=str(out), done_steps=summary["steps"])
    tune.report(final, checkpoint=tune.Checkpoint.from_directory(str(out)))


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
    args = ap.parse_args()

    base = flyonic.load_config(args.config)  # fails here, not in every trial, if the config is bad
    lrs = args.lr or [base["ppo"]["lr"]]
    out = os.path.abspath(args.out)
    if args.address:
        ray.init(address=args.address)
    else:
        ray.init(num_cpus=args.cpus, include_dashboard=False)
    space = {
        "config": os.path.abspath(args.config),
        "out": out,
        "steps": args.steps,
        "threads": args.threads,
        "seed": tune.grid_search([base["seed"] + i for i in range(args.trials)]),
        "lr": tune.grid_search(lrs),
    }
    tuner = tune.Tuner(
        tune.with_resources(trial, {"cpu": args.threads}),
        param_space=space,
        run_config=tune.RunConfig(name="flyonic_sweep", storage_path=args.storage or os.path.join(out, "tune"), verbose=0),
    )
    results = tuner.fit()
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
