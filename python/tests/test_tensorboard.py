"""`flyonic train` writes TensorBoard event files that TensorBoard itself reads back.

Runs the built command-line binary on configs/recipes/point_mass.toml (a few seconds). The binary is
found as `$FLYONIC_BIN`, else `target/release/flyonic` or `target/debug/flyonic` of the
repository, else built and run with `cargo run --release --quiet --`. Skipped when the
`tensorboard` package is not importable (`pip install tensorboard`).
"""

import csv
import math
import subprocess
from pathlib import Path

import pytest

from _support import flyonic_bin

event_accumulator = pytest.importorskip(
    "tensorboard.backend.event_processing.event_accumulator",
    reason="the tensorboard package is not installed",
)

ROOT = Path(__file__).resolve().parents[2]


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_train_writes_events_readable_by_tensorboard(tmp_path):
    out = tmp_path / "run"
    done = subprocess.run(
        [flyonic_bin()] + ["train", "configs/recipes/point_mass.toml", "--out", str(out), "--quiet"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=1800,
    )
    assert done.returncode == 0, done.stderr
    files = list((out / "tensorboard").glob("events.out.tfevents.*"))
    assert len(files) == 1, files

    acc = event_accumulator.EventAccumulator(str(out / "tensorboard"))
    acc.Reload()
    tags = set(acc.Tags()["scalars"])

    train = read_csv(out / "train.csv")
    evals = read_csv(out / "eval.csv")
    assert train and evals
    for rows, prefix in ((train, "train"), (evals, "eval")):
        for column in rows[0]:
            if column == "step":
                continue
            cells = [(int(r["step"]), float(r[column])) for r in rows]
            finite = [(s, v) for s, v in cells if math.isfinite(v)]
            tag = f"{prefix}/{column}"
            if not finite:
                assert tag not in tags
                continue
            events = acc.Scalars(tag)
            assert [e.step for e in events] == [s for s, _ in finite], tag
            for e, (_, v) in zip(events, finite):
                # Stored as float32.
                assert e.value == pytest.approx(v, rel=1e-6, abs=1e-30), tag
    assert "train/entropy" in tags and "eval/success_rate" in tags
