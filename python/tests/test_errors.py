"""Every kind of library error is its own exception class (flyonic.errors), each also the built-in
exception that code written before the classes catches."""

from pathlib import Path

import numpy as np
import pytest

import flyonic
from flyonic import errors

ROOT = Path(__file__).resolve().parents[2]
TOY = ROOT / "configs" / "recipes" / "point_mass.toml"


def test_every_class_is_a_flyonic_error_and_its_builtin():
    pairs = [
        (errors.InvalidConfigError, ValueError),
        (errors.CheckpointError, ValueError),
        (errors.DivergenceError, RuntimeError),
        (errors.RunDirectoryError, RuntimeError),
        (errors.EnvStateError, RuntimeError),
        (errors.OutOfMemoryError, MemoryError),
        (errors.FlyonicIOError, OSError),
        (errors.FlyonicFileNotFoundError, FileNotFoundError),
        (errors.FlyonicRuntimeError, RuntimeError),
    ]
    for cls, builtin in pairs:
        assert issubclass(cls, errors.FlyonicError) and issubclass(cls, builtin), cls
    assert flyonic.FlyonicError is errors.FlyonicError


def test_an_invalid_value_is_an_invalid_config_error_naming_the_field():
    with pytest.raises(errors.InvalidConfigError, match="r_tol"):
        flyonic.make("flyonic/Vtol2d-v0", config={"r_tol": -1.0})


def test_a_damaged_checkpoint_is_a_checkpoint_error(tmp_path):
    bad = tmp_path / "bad.safetensors"
    bad.write_bytes(b"\x10\x00\x00\x00\x00\x00\x00\x00{not json}")
    with pytest.raises(errors.CheckpointError, match="bad.safetensors"):
        flyonic.Policy.load(bad)


def test_a_missing_checkpoint_is_a_file_not_found_error(tmp_path):
    with pytest.raises(errors.FlyonicFileNotFoundError):
        flyonic.Policy.load(tmp_path / "missing.safetensors")


def test_stepping_before_reset_is_an_env_state_error():
    venv = flyonic.VectorEnv("vtol2d", num_envs=2)
    with pytest.raises(errors.EnvStateError, match="call reset first"):
        venv.step(np.full((2, 2), 0.7))


def test_a_second_run_into_a_run_directory_is_a_run_directory_error(tmp_path):
    flyonic.train(TOY, out=tmp_path / "run", steps=128)
    with pytest.raises(errors.RunDirectoryError, match="already holds a run"):
        flyonic.train(TOY, out=tmp_path / "run", steps=128)
