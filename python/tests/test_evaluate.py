"""flyonic.evaluate: the same numbers as `flyonic eval --json`, for a Policy and for a Python
callable wrapping it; the env given as a kind, a dict, TOML text or a file."""

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest

import flyonic
from _support import flyonic_bin

ROOT = Path(__file__).resolve().parents[2]
KEYS = ["episodes", "success_rate", "avg_velocity", "avg_completion_time", "best_completion_time", "mean_return"]
# Flight envs (quadrotor3d, office) add the optimality gap, as `flyonic eval --json` does.
FLIGHT_KEYS = KEYS + ["end_reasons", "optimality_gap"]


def cli_eval(shipped, *args):
    out = subprocess.run([flyonic_bin(), "eval", str(shipped), "--json", *args], check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


@pytest.fixture(scope="module")
def policy(shipped):
    return flyonic.Policy.load(shipped)


@pytest.mark.parametrize("deterministic", [False, True])
def test_same_numbers_as_the_cli(policy, shipped, deterministic):
    extra = ["--deterministic"] if deterministic else []
    want = cli_eval(shipped, "--episodes", "24", "--seed", "5", *extra)
    got = flyonic.evaluate(policy, episodes=24, seed=5, deterministic=deterministic)
    assert list(got) == FLIGHT_KEYS
    assert got == want
    assert got["episodes"] == 24 and got["success_rate"] > 0.5
    ends = got["end_reasons"]
    assert sum(ends.values()) == 24 and ends.get("success", 0) == round(24 * got["success_rate"])


def test_defaults_are_the_training_configs_protocol(policy, shipped):
    # eval.episodes = 200 and eval.seed of the checkpoint's config, stochastic, as `flyonic eval`.
    assert policy.config["eval"]["episodes"] == 200
    assert flyonic.evaluate(policy) == cli_eval(shipped)


def test_a_callable_is_measured_by_the_same_protocol(policy):
    ppo = policy.config["ppo"]
    calls = []

    def mine(obs):
        assert obs.shape == (ppo["num_envs"], 21) and obs.dtype == np.float64
        calls.append(1)
        return policy.act(obs, deterministic=True)

    seed = policy.config["eval"]["seed"]
    got = flyonic.evaluate(mine, env=policy.config["env"], episodes=16, seed=seed, num_envs=ppo["num_envs"])
    assert got == flyonic.evaluate(policy, episodes=16, deterministic=True)
    assert len(calls) > 100  # once per vector step


def test_env_as_kind_text_file_or_dict(tmp_path, policy):
    table = policy.config["env"]
    text = "\n".join(f"{k} = {json.dumps(v)}" for k, v in table.items())
    path = tmp_path / "env.toml"
    path.write_text(text)
    results = [flyonic.evaluate(policy, env=e, episodes=8, deterministic=True) for e in (None, table, text, path, str(path))]
    assert all(r == results[0] for r in results)
    # A kind keeps the trained phase: on its own kind with the shipped table's extra keys dropped
    # (crash_penalty, off_path_limit), the courses are the same but the episodes may end otherwise.
    assert table["off_path_limit"] == 1.0
    alone = flyonic.evaluate(policy, env="quadrotor3d", episodes=8, deterministic=True)
    assert alone["episodes"] == 8


def test_a_hand_controller_on_the_point_mass():
    """The point mass (1-D: obs = [g − x, x], x += 0.1·clamp(a, −1, 1), success within 0.1 of g,
    targets 0.2 ≤ |g| ≤ 1) flown by a = clamp((g − x)/0.1): it moves 0.1 straight to the target each
    step and is within 0.1 after the first s with |g| − 0.1·s < 0.1, s ≤ 10 < 40 steps: every
    episode succeeds, after t = 0.1·s in [0.2, 1.0] s with |g| − 0.1 < t ≤ |g|, so the velocity
    |g|/t is in [1, 2); the return telescopes to |g| − d_end + 1 with d_end < 0.1, in (1.1, 2]."""

    def hand(obs):
        return np.clip(obs[:, :1] / 0.1, -1.0, 1.0)

    a = flyonic.evaluate(hand, env="point_mass", episodes=50, seed=3)
    assert a == flyonic.evaluate(hand, env={"env": "point_mass"}, episodes=50, seed=3)
    assert list(a) == KEYS + ["end_reasons"] and a["episodes"] == 50 and a["success_rate"] == 1.0
    assert a["end_reasons"] == {"success": 50}
    assert 1.1 < a["mean_return"] <= 2.0
    assert 0.2 <= a["best_completion_time"] <= a["avg_completion_time"] <= 1.0
    assert 1.0 <= a["avg_velocity"] < 2.0
    # Doing nothing never succeeds: no successful flight, so no velocity or times.
    idle = flyonic.evaluate(lambda o: np.zeros((len(o), 1)), env="point_mass", episodes=8)
    assert idle["success_rate"] == 0.0 and idle["avg_velocity"] is None and idle["best_completion_time"] is None
    assert idle["mean_return"] == 0.0
