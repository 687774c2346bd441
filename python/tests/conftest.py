"""Fixtures shared by the tests of python/tests, and the `sb3` marker."""

import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def shipped():
    """The shipped 3D slow-phase policy (results/quadrotor3d_slow_improved)."""
    return ROOT / "results" / "quadrotor3d_slow_improved" / "checkpoint.safetensors"


def pytest_configure(config):
    config.addinivalue_line(
        "markers", "sb3: imports Stable-Baselines3 (pip install ./python[sb3]); skipped where it is not installed"
    )


def pytest_collection_modifyitems(config, items):
    if importlib.util.find_spec("stable_baselines3") is not None:
        return
    skip = pytest.mark.skip(reason="stable-baselines3 is not installed (pip install ./python[sb3]; run with -m sb3)")
    for item in items:
        if "sb3" in item.keywords:
            item.add_marker(skip)
