"""The Python env is the Rust env: replaying `flyonic fly`'s actions from Python reproduces its
CSV bit for bit (Rust writes shortest round-trip decimals, so float() gives the exact value), and
config errors read as the CLI's.

Needs the `flyonic` binary: $FLYONIC_BIN, or target/release|debug/flyonic of this repository
(`cargo build --release`); skipped with a message otherwise."""

import csv
import json
import pathlib
import subprocess

import numpy as np
import pytest

import flyonic
from _support import flyonic_bin

ROOT = pathlib.Path(__file__).resolve().parents[2]


def fly(tmp_path, *args):
    out = tmp_path / "fly"
    subprocess.run([flyonic_bin(), "fly", "--out", str(out), *args], check=True, capture_output=True, text=True)
    with open(out / "trajectory.csv") as f:
        rows = list(csv.DictReader(f))
    with open(out / "trajectory.json") as f:
        traj = json.load(f)
    return rows, traj


@pytest.mark.parametrize(
    "kind,controller,seed",
    [("quadrotor3d", "hover", 5), ("vtol2d", "random", 11), ("office", "hover", 2), ("quadrotor3d", "random", 3)],
)
def test_replaying_fly_actions_reproduces_the_csv_exactly(tmp_path, kind, controller, seed):
    rows, _ = fly(tmp_path, "--env", kind, "--controller", controller, "--seed", str(seed))
    env = flyonic.FlyonicEnv(kind, strict_actions=False)  # the random controller samples the declared space
    obs, info = env.reset(seed=seed)
    first = rows[0]
    assert [float(first[k]) for k in ("x", "y", "z")] == list(env._env.position())
    na = env.action_space.shape[0]
    ended = False
    for prev, row in zip(rows, rows[1:]):
        assert not ended
        action = np.array([float(row[f"action_{i}"]) for i in range(na)])
        obs, reward, terminated, truncated, info = env.step(action)
        step = int(row["step"])
        assert info["steps"] == step
        assert info["t"] == float(row["t"])
        assert list(env._env.position()) == [float(row[k]) for k in ("x", "y", "z")], f"step {step}"
        if na == 4:  # the 3D observation starts with x_W, R's columns, v_B, ω_B
            assert list(obs[:3]) == list(env._env.position())
            v_omega = [float(row[k]) for k in ("v_b_x", "v_b_y", "v_b_z", "omega_b_x", "omega_b_y", "omega_b_z")]
            assert list(obs[9:15]) == v_omega
        assert reward == float(row["reward"]), f"step {step}"
        assert info["progress"] == float(row["progress"])
        assert info["off_path"] == float(row["off_path"])
        assert info["speed"] == float(row["speed"])
        assert info["reached"] == int(row["reached"])
        ended = terminated or truncated
    assert ended, "fly stops at the end of the episode"


def test_course_matches_fly(tmp_path):
    _, traj = fly(tmp_path, "--env", "quadrotor3d", "--controller", "hover", "--seed", "9")
    env = flyonic.FlyonicEnv("quadrotor3d")
    env.reset(seed=9)
    points, _ = env._env.course()
    assert np.array_equal(points, np.array(traj["waypoints"], dtype=float))


@pytest.mark.parametrize(
    "text",
    ['env = "quadrotor3d"\nr_tol = -1.0\n', 'env = "quadrotor3d"\nno_such_key = 1\n', 'env = "vtol2d"\nphase = "medium"\n'],
)
def test_config_errors_are_the_clis(tmp_path, text):
    path = tmp_path / "env.toml"
    path.write_text(text)
    cli = subprocess.run(
        [flyonic_bin(), "fly", "--config", str(path), "--out", str(tmp_path / "o")], capture_output=True, text=True
    )
    assert cli.returncode != 0
    kind = text.split('"')[1]
    with pytest.raises(ValueError) as e:
        flyonic.FlyonicEnv(kind, config=path)
    assert str(e.value) in cli.stderr


def test_pid_controller_flies_as_the_cli(tmp_path):
    """flyonic.PidController: an office episode stepped from Python gives the actions and states of
    `flyonic fly --controller pid-tuned`, and `flyonic.evaluate` gives `flyonic eval --controller`'s
    metrics on the same courses."""
    rows, _ = fly(tmp_path, "--env", "office", "--controller", "pid-tuned", "--seed", "3")
    # The cascade's raw commands leave the action space (the env clamps the PWM, as in Rust).
    env = flyonic.make("office", strict_actions=False)
    pid = flyonic.PidController("pid-tuned")
    obs, _ = env.reset(seed=3)
    for row in rows[1:]:
        action = pid.act(obs)
        np.testing.assert_array_equal(action, [float(row[f"action_{i}"]) for i in range(4)])
        obs, _, terminated, truncated, _ = env.step(action)
        np.testing.assert_array_equal(obs[:3], [float(row[k]) for k in ("x", "y", "z")])
    assert terminated or truncated
    cli = subprocess.run(
        [flyonic_bin(), "eval", "--controller", "pid-tuned", "--env", "office", "--episodes", "30", "--json"],
        check=True, capture_output=True, text=True,
    )
    expected = json.loads(cli.stdout)
    got = flyonic.evaluate(flyonic.PidController("pid-tuned"), "office", episodes=30)
    for key, value in got.items():
        assert value == expected[key], key
    with pytest.raises(ValueError, match="21"):
        pid.act(np.zeros(11))
    with pytest.raises(ValueError, match="preset"):
        flyonic.PidController("lqr")
