"""python/examples/ray_sweep.py: a 2-trial, few-update sweep of flyonic.train on a local Ray
instance with 2 CPUs; every trial keeps its run directory and reports its evaluation to Tune."""

import csv
import os
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "ray_sweep.py"


def test_two_trial_sweep(tmp_path):
    pytest.importorskip("ray.tune", reason="Ray Tune is not installed (pip install 'ray[tune]'); the sweep test needs it")
    out = tmp_path / "sweep"
    p = subprocess.run(
        [sys.executable, str(EXAMPLE), "--trials", "2", "--steps", "640", "--cpus", "2", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert p.returncode == 0, p.stdout + p.stderr
    runs = sorted(d.name for d in out.iterdir() if d.name != "tune")
    assert runs == ["seed7_lr0.003", "seed8_lr0.003"]  # configs/recipes/point_mass.toml: seed 7, lr 3e-3
    for r in runs:
        d = out / r
        assert (d / "checkpoint.safetensors").exists() and (d / "config.toml").exists()
        with open(d / "eval.csv", newline="") as f:
            evals = list(csv.DictReader(f))
        assert [e["step"] for e in evals] == ["640"]  # the final evaluation of a 640-step run
        # The table printed at the end holds the metrics Tune received from this trial.
        line = next(line for line in p.stdout.splitlines() if line.rstrip().endswith(str(d)))
        assert f"{float(evals[0]['success_rate']):.4f}" in line


FLAKY = '''
import os, sys
from pathlib import Path
import ray
import flyonic
import ray_sweep

out, marker, config = sys.argv[1], Path(sys.argv[2]), sys.argv[3]


def flaky(params):
    """The first attempt dies with its worker (os._exit) after the checkpoint at step 1600; Tune
    restarts the trial, which resumes from its run directory."""
    if not marker.exists():
        marker.write_text("killed once")

        def die(row):
            if row["kind"] == "train" and row["step"] > 1600:
                os._exit(1)

        flyonic.train(ray_sweep.trial_config(params), out=ray_sweep.trial_dir(params), callback=die)
    return ray_sweep.trial(params)


ray.init(num_cpus=1, include_dashboard=False)
space = {"config": config, "out": out, "steps": 3200, "threads": 1, "seed": 7, "lr": 3e-3}
results = ray_sweep.sweep(flaky, space, out, max_failures=1).fit()
assert not results.errors, results.errors
print("done_steps", results[0].metrics["done_steps"], "checkpoint", sorted(os.listdir(results[0].checkpoint.path)))
'''


def test_a_killed_trial_restarts_and_resumes_with_no_step_lost_or_repeated(tmp_path):
    """A trial's worker process dies mid-run; with --max-failures the sweep restarts the trial, which
    resumes from its run directory: train.csv and eval.csv are those of an uninterrupted run, and
    Tune's checkpoint holds the final policy and the metrics only."""
    pytest.importorskip("ray.tune", reason="Ray Tune is not installed (pip install 'ray[tune]'); the sweep test needs it")
    import flyonic

    config = str(Path(__file__).resolve().parents[2] / "configs" / "recipes" / "point_mass.toml")
    script = tmp_path / "flaky.py"
    script.write_text(FLAKY)
    out = tmp_path / "sweep"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(EXAMPLE.parent), os.environ.get("PYTHONPATH", "")]))
    p = subprocess.run(
        [sys.executable, str(script), str(out), str(tmp_path / "marker"), config],
        capture_output=True,
        text=True,
        timeout=600,
        env=env,
    )
    assert p.returncode == 0, p.stdout + p.stderr
    assert (tmp_path / "marker").exists(), "the first attempt ran"
    assert "done_steps 3200 checkpoint ['checkpoint.safetensors', 'config.toml', 'eval.csv']" in p.stdout, p.stdout
    # The same run without the kill.
    cfg = flyonic.load_config(config)
    cfg["seed"], cfg["ppo"]["lr"], cfg["threads"], cfg["train"]["total_steps"] = 7, 3e-3, 1, 3200
    whole = tmp_path / "whole"
    flyonic.train(cfg, out=whole)
    trial = out / "seed7_lr0.003"
    for name in ("train.csv", "eval.csv"):
        got, want = (trial / name).read_text(), (whole / name).read_text()
        steps = [line.split(",")[0] for line in got.splitlines()[1:]]
        assert len(steps) == len(set(steps)), f"{name}: a step repeated: {steps}"
        assert got == want, f"{name} of the resumed trial differs from the uninterrupted run"


def test_a_rerun_with_other_settings_is_refused(tmp_path):
    """A rerun into an OUT that holds a trial's run with other settings (here --steps) is refused
    before anything runs, naming the key; the same settings are allowed (they resume)."""
    pytest.importorskip("ray.tune", reason="Ray Tune is not installed (pip install 'ray[tune]'); the sweep test needs it")
    out = tmp_path / "sweep"
    run = [sys.executable, str(EXAMPLE), "--trials", "1", "--cpus", "1", "--threads", "1", "--out", str(out)]
    first = subprocess.run(run + ["--steps", "640"], capture_output=True, text=True, timeout=600)
    assert first.returncode == 0, first.stdout + first.stderr
    again = subprocess.run(run + ["--steps", "320"], capture_output=True, text=True, timeout=600)
    assert again.returncode != 0
    assert "train.total_steps: 640 there, 320 asked" in again.stderr, again.stderr
    same = subprocess.run(run + ["--steps", "640"], capture_output=True, text=True, timeout=600)
    assert same.returncode == 0, same.stdout + same.stderr
