"""Gymnasium API of the single envs: registration, spaces, seeding, info, configs, check_env."""

import pathlib
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import flyonic

ROOT = pathlib.Path(__file__).resolve().parents[2]
KINDS = ["quadrotor3d", "vtol2d", "office"]
HOVER_3D = np.full(4, 1.70)  # a ≈ 1.695 holds the Crazyflie (docs/environments.md)

# check_env's two design recommendations that these spaces do not follow on purpose (docs/python.md):
# the action space is the effective physical range, not [-1, 1]; observations are unbounded.
RECOMMENDATIONS = (
    "For Box action spaces, we recommend using a symmetric and normalized space",
    "A Box observation space minimum value is -infinity",
    "A Box observation space maximum value is infinity",
)


def test_ids_are_registered_and_make_gives_the_flyonic_env():
    for env_id, kind in flyonic.ENV_IDS.items():
        env = gym.make(env_id)
        assert isinstance(env.unwrapped, flyonic.FlyonicEnv)
        assert env.unwrapped.kind == kind
        assert env.spec.id == env_id
        env.close()
    made = flyonic.make("vtol2d", config={"phase": "fast"})
    assert made.spec.id == "flyonic/Vtol2d-v0"
    assert made.unwrapped.metadata["phase"] == "fast"


def test_vtol3d_is_the_tailsitter_in_3d_with_its_flaps():
    env = gym.make("flyonic/Vtol3d-v0")
    assert env.observation_space.shape == (21,)
    np.testing.assert_array_equal(env.action_space.low, [0.1, 0.1, -0.87, -0.87])
    np.testing.assert_array_equal(env.action_space.high, [1.2, 1.2, 0.79, 0.79])
    obs, _ = env.reset(seed=3)
    assert obs[2] == 0.0 and obs[5] == 1.0  # at the origin, nose up
    assert obs[17] >= 1.5  # the first target lies 1.5–7 m above the start
    obs, reward, terminated, truncated, info = env.step(np.array([0.73575, 0.73575, -0.0342, -0.0342]))
    assert obs.shape == (21,) and np.isfinite(reward)
    env.close()
    vec = flyonic.VectorEnv("vtol3d", 4)
    o, _ = vec.reset(seed=1)
    assert o.shape == (4, 21)
    o, r, term, trunc, info = vec.step(np.tile([0.8, 0.8, 0.0, 0.0], (4, 1)))
    assert o.shape == (4, 21) and r.shape == (4,)


def test_spaces_are_the_effective_ranges_with_names():
    q = flyonic.FlyonicEnv("quadrotor3d")
    assert q.observation_space.shape == (21,) and q.observation_space.dtype == np.float64
    # PWM = 22000·a is clamped to [0, 65535]: a has an effect on [0, 65535/22000].
    assert np.array_equal(q.action_space.low, np.zeros(4))
    assert np.array_equal(q.action_space.high, np.full(4, 65535 / 22000))
    assert q.action_space.dtype == np.float64
    assert np.array_equal(q.metadata["declared_action_space"].high, np.ones(4))
    assert len(q.observation_names) == 21 and q.observation_names[0] == "x_W.x"
    assert q.metadata["action_names"] == q.action_names and len(q.action_names) == 4
    v = flyonic.FlyonicEnv("vtol2d")
    assert v.observation_space.shape == (11,)
    # thrust is clamped to [f_min, f_max] = [0.1, 1.2] N inside the VTOL model
    assert np.array_equal(v.action_space.low, [0.1, 0.1]) and np.array_equal(v.action_space.high, [1.2, 1.2])
    assert np.array_equal(v.metadata["declared_action_space"].high, [2.0, 2.0])


def test_reset_obs_of_the_start_state():
    obs, info = flyonic.FlyonicEnv("quadrotor3d").reset(seed=1)
    # at rest at the origin with R = I: position 0, R's first and third columns e_x and e_z, v = ω = 0
    assert np.array_equal(obs[:15], [0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0])
    assert info["steps"] == 0 and info["t"] == 0.0 and info["reached"] == 1 and info["end_reason"] is None
    obs, _ = flyonic.FlyonicEnv("office").reset(seed=1)
    assert np.array_equal(obs[:3], [11.0, 3.0, 0.4])  # the office track starts at its first point


def test_seeding_reproduces_and_continues_the_stream():
    a, b = flyonic.FlyonicEnv("quadrotor3d"), flyonic.FlyonicEnv("quadrotor3d")
    first, _ = a.reset(seed=7)
    second, _ = a.reset()
    again, _ = a.reset(seed=7)
    assert np.array_equal(first, again)
    assert not np.array_equal(first[15:], second[15:])  # a new random course
    b.reset(seed=7)
    assert np.array_equal(b.reset()[0], second)
    other, _ = b.reset(seed=7, options={"stream": 1})
    assert not np.array_equal(other[15:], first[15:])
    assert a.np_random_seed == 7  # Gymnasium's np_random is seeded too (the courses use the Rust RNG)
    with pytest.raises(ValueError, match="seed"):
        a.reset(seed=-1)
    with pytest.raises(ValueError, match="option"):
        a.reset(options={"steam": 1})


def test_reset_on_given_waypoints():
    env = flyonic.FlyonicEnv("quadrotor3d")
    points = np.array([[0, 0, 0], [2, 0, 0], [2, 2, 0], [4, 2, 1]], dtype=float)
    obs, info = env.reset(options={"waypoints": points})
    assert info["n_targets"] == 3
    assert np.array_equal(obs[15:18], [2, 0, 0])  # target − x at the origin
    assert np.array_equal(env._env.course()[0], points)


def test_step_info_and_final_summary():
    env = flyonic.FlyonicEnv("quadrotor3d")
    env.reset(seed=3)
    dt = 0.025
    for k in range(1, 4):
        obs, reward, terminated, truncated, info = env.step(HOVER_3D)
        assert info["steps"] == k and info["t"] == pytest.approx(k * dt, rel=1e-12)
        assert isinstance(reward, float) and not terminated and not truncated
        assert "summary" not in info and info["end_reason"] is None
    total = info["episode_return"]
    for _ in range(10_000):
        obs, reward, terminated, truncated, info = env.step(np.zeros(4))  # motors off: it falls
        total += reward
        if terminated or truncated:
            break
    assert terminated and not truncated and info["end_reason"] == "crashed"
    s = info["summary"]
    assert s["end_reason"] == "crashed" and s["length"] == info["steps"] and not s["success"]
    assert s["episode_return"] == pytest.approx(total, rel=1e-12) and not s["truncated"]
    assert obs[2] < -1.0  # below the floor of −1 m
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(4))


def test_time_limit_is_truncation():
    env = flyonic.FlyonicEnv("quadrotor3d", config={"time_limit_per_waypoint": 0.1})
    env.reset(seed=3)
    for _ in range(1000):
        _, _, terminated, truncated, info = env.step(HOVER_3D)
        if terminated or truncated:
            break
    assert truncated and not terminated and info["end_reason"] == "time_limit"
    assert info["t"] > 4 * 0.1 and info["summary"]["truncated"]


def test_configs_from_dict_toml_and_files():
    assert flyonic.FlyonicEnv("quadrotor3d", config={"phase": "fast"}).metadata["phase"] == "fast"
    assert flyonic.FlyonicEnv("quadrotor3d", config='phase = "fast"\nr_tol = 0.25\n').metadata["phase"] == "fast"
    run_config = ROOT / "configs" / "paper" / "vtol2d_fast.toml"  # a whole run config: its [env] table is used
    assert flyonic.FlyonicEnv("vtol2d", config=run_config).metadata["phase"] == "fast"
    assert 'r_tol = 0.25' in flyonic.FlyonicEnv("quadrotor3d", config={"r_tol": 0.25}).metadata["config_toml"]
    nested = {"waypoints": {"generator": "spatial"}, "initial": {"velocity_b": np.array([0.0, 0.0, 0.5])}}
    obs, _ = flyonic.FlyonicEnv("quadrotor3d", config=nested).reset(seed=0)
    assert obs[11] == 0.5  # v_B.z of the start state


@pytest.mark.parametrize(
    "config,words",
    [
        ({"no_such_key": 1}, ["no_such_key"]),
        ({"r_tol": -1.0}, ["r_tol", "-1"]),
        ({"phase": "medium"}, ["medium"]),
        ({"env": "vtol2d"}, ["env", "quadrotor3d"]),
        ({"dt": "fast"}, ["dt"]),
        ("r_tol = = 1", ["config"]),
    ],
)
def test_bad_configs_are_value_errors_naming_the_field(config, words):
    with pytest.raises(ValueError) as e:
        flyonic.FlyonicEnv("quadrotor3d", config=config)
    for w in words:
        assert w in str(e.value)


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("phase", ["slow", "fast"])
@pytest.mark.parametrize("render_mode", [None, "rgb_array"])
def test_check_env_passes(kind, phase, render_mode):
    env = flyonic.make(kind, config={"phase": phase}, render_mode=render_mode)  # with a spec, as check_env wants
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped, skip_render_check=render_mode is None)
    other = [str(w.message) for w in caught if not any(r in str(w.message) for r in RECOMMENDATIONS)]
    assert other == []


def test_rescaled_actions_silence_the_action_space_recommendation():
    # docs/python.md, check_env: Gymnasium's own RescaleAction gives an agent [-1, 1] actions; the
    # action-space recommendation then goes away, and -1 / +1 reach the env as the ends of the
    # effective range.
    env = gym.wrappers.RescaleAction(flyonic.make("quadrotor3d"), -1.0, 1.0)
    assert np.all(env.action_space.low == -1.0) and np.all(env.action_space.high == 1.0)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env)
    messages = [str(w.message) for w in caught]
    assert not any(RECOMMENDATIONS[0] in m for m in messages), messages
    inner = env.unwrapped.action_space
    assert np.allclose(env.action(np.ones(4)), inner.high) and np.allclose(env.action(-np.ones(4)), inner.low)


def test_randomised_parameters_are_in_info():
    # docs/environments.md, Domain randomisation: the episode's scales in info["drawn"], from the
    # reset seed; absent without randomisation.
    cfg = {"randomize": {"mass": {"uniform": [0.8, 1.2]}}}
    env = flyonic.FlyonicEnv("quadrotor3d", config=cfg)
    _, info = env.reset(seed=3)
    m = info["drawn"]["mass"]
    assert 0.8 <= m < 1.2 and info["drawn"]["thrust"] == 1.0
    _, _, _, _, step_info = env.step(HOVER_3D)
    assert step_info["drawn"] == info["drawn"]
    _, again = flyonic.FlyonicEnv("quadrotor3d", config=cfg).reset(seed=3)
    assert again["drawn"] == info["drawn"]
    _, plain = flyonic.FlyonicEnv("quadrotor3d").reset(seed=3)
    assert "drawn" not in plain
    with pytest.raises(ValueError, match="randomize.mass"):
        flyonic.FlyonicEnv("quadrotor3d", config={"randomize": {"mass": 0.0}})


def test_the_world_velocity_is_shown_in_place_of_the_body_velocity():
    # After uneven rotor commands the drone is tilted and turned: entries 9-11 hold R_W v_B, with
    # R_W rebuilt from the observed body axes, and every other entry is the default env's.
    env = flyonic.FlyonicEnv("office", config={"velocity_frame": "world"})
    default = flyonic.FlyonicEnv("office")
    env.reset(seed=1)
    default.reset(seed=1)
    for _ in range(10):
        a = np.array([2.3, 2.0, 1.9, 2.1])
        obs, *_ = env.step(a)
        ref, *_ = default.step(a)
    bx, bz = ref[3:6], ref[6:9]
    r = np.column_stack([bx, np.cross(bz, bx), bz])
    assert np.allclose(obs[9:12], r @ ref[9:12], rtol=0, atol=1e-12)
    assert not np.allclose(obs[9:12], ref[9:12], atol=1e-3)
    assert np.array_equal(np.delete(obs, [9, 10, 11]), np.delete(ref, [9, 10, 11]))
    assert env.observation_names[9:12] == ("v_W.x", "v_W.y", "v_W.z")
    with pytest.raises(ValueError, match="velocity_frame"):
        flyonic.FlyonicEnv("vtol2d", config={"velocity_frame": "world"})


def test_a_third_target_is_shown_in_place_of_the_world_x_and_y():
    # The office track at the reset: target w1 = (7, 1.5), then w2 = (5, 3) and w3 = (−3, 2.5), so
    # entries 0 and 1 hold w3 − w2 = (−8, −0.5).
    env = flyonic.FlyonicEnv("office", config={"lookahead_targets": 3})
    obs, _ = env.reset(seed=1)
    default, _ = flyonic.FlyonicEnv("office").reset(seed=1)
    assert np.array_equal(obs[:2], [-8.0, -0.5]) and np.array_equal(default[:2], [11.0, 3.0])
    assert np.array_equal(obs[2:], default[2:])
    assert env.observation_names[:2] == ("after_next.x - next.x", "after_next.y - next.y")
    with pytest.raises(ValueError, match="lookahead_targets"):
        flyonic.FlyonicEnv("vtol2d", config={"lookahead_targets": 3})
