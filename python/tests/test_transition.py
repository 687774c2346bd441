"""flyonic.Transition: the vehicle's step as a batched pure function, equal to the env's own step."""

import json

import numpy as np
import pytest

import flyonic
from flyonic._native import Env


def body_row(env):
    """The env's current body state as a Transition row (x_W, v_B, R_W row by row, omega_B)."""
    episode = json.loads(env.get_state())["episode"]
    s = episode["states"][episode["cur"]]
    return np.array(s["x_w"] + s["v_b"] + sum(s["r_w"], []) + s["omega_b"], dtype=float)


@pytest.mark.parametrize("kind", ["quadrotor3d", "vtol2d", "office", "vtol3d"])
def test_a_row_steps_to_the_state_the_env_reaches(kind):
    env = Env(kind)
    env.reset(seed=5)
    f = flyonic.Transition(kind)
    spec = env.spec()
    low, high = spec["action_low"], spec["action_high"]
    x = body_row(env)
    for k in range(30):
        a = low + (0.5 + 0.4 * np.sin(np.arange(f.action_dim) + k)) * (high - low)
        nxt = f.step(x, a, 0.025)
        _, _, terminated, truncated, _ = env.step(a)
        np.testing.assert_array_equal(nxt[0], body_row(env))
        x = nxt[0]
        if terminated or truncated:
            break


def test_rows_step_together_each_at_its_own_length():
    f = flyonic.Transition("vtol3d", {"wing": {"side_force": 0.025}})
    env = Env("vtol3d")
    env.reset(seed=1)
    x = np.tile(body_row(env), (3, 1))
    x[1, 3:6] = [4.0, 1.0, -0.5]
    a = np.array([[0.9, 0.6, 0.2, -0.1]] * 3)
    both = f.step(x, a, [0.025, 0.01, 0.025])
    for i, h in enumerate([0.025, 0.01, 0.025]):
        np.testing.assert_array_equal(both[i], f.step(x[i], a[i], h)[0])
    assert f.state_dim == 18 and f.action_dim == 4


def test_bad_arguments_are_value_errors_naming_the_argument():
    f = flyonic.Transition("quadrotor3d")
    x = np.zeros(18)
    with pytest.raises(ValueError, match="states"):
        f.step(np.zeros(17), np.zeros(4), 0.025)
    with pytest.raises(ValueError, match="actions"):
        f.step(np.zeros((2, 18)), np.zeros((3, 4)), 0.025)
    with pytest.raises(ValueError, match=r"dt\[0\]"):
        f.step(x, np.zeros(4), -1.0)
    with pytest.raises(ValueError, match="noise"):
        flyonic.Transition("quadrotor3d", {"noise": {"position": 0.1}})
    with pytest.raises(ValueError, match="env"):
        flyonic.Transition("quadrotor3d", {"env": "vtol2d"})
