"""Helpers shared by the tests of python/tests that run the workspace's built artefacts."""

import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def first_file(env_var, name, what):
    """`$env_var`, else target/release/NAME, else target/debug/NAME of the workspace; skips the
    test (saying how to build it with `what`) when none exists."""
    candidates = [os.environ.get(env_var)] + [str(ROOT / "target" / p / name) for p in ("release", "debug")]
    for c in candidates:
        if c and os.path.isfile(c):
            return c
    pytest.skip(f"{name} is not built ({what}, or set {env_var})")


def flyonic_bin():
    """The `flyonic` binary: $FLYONIC_BIN, else the workspace's target/{release,debug}, else built
    with cargo (skipped without cargo)."""
    if not os.environ.get("FLYONIC_BIN") and not any(
        (ROOT / "target" / p / "flyonic").is_file() for p in ("release", "debug")
    ):
        if shutil.which("cargo") is None:
            pytest.skip("no flyonic binary and no cargo to build one (set FLYONIC_BIN)")
        subprocess.run(["cargo", "build", "--release", "--bin", "flyonic"], cwd=ROOT, check=True)
    return first_file("FLYONIC_BIN", "flyonic", "cargo build --release")
