"""python/examples/ray_sweep.py: a 2-trial, few-update sweep of flyonic.train on a local Ray
instance with 2 CPUs; every trial keeps its run directory and reports its evaluation to Tune."""

import csv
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
