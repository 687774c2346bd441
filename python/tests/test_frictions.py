"""What an SB3/Gymnasium user tripped on (issue 27): float32 bounds, per-step end reasons in the
vector env, pickling and copying, one rule for evaluate's env and actions, the recipe's env, vector
wrappers, rendering one env of a vector env, and normalised float32 spaces for learners."""

import copy
import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AutoresetMode

import flyonic

KINDS = ["quadrotor3d", "vtol2d", "office"]


def actions_for(kind, n, t):
    i = np.arange(n)[:, None]
    if kind == "vtol2d":
        return np.hstack([0.74 + 0.01 * ((i + t) % 3), np.full((n, 1), 0.73)])
    return 1.63 + 0.02 * ((i + t + np.arange(4)[None, :]) % 7)


def rollout(env, actions):
    """(obs, reward, terminated, truncated, info["steps"]) of each step of a single env."""
    out = []
    for a in actions:
        o, r, te, tr, info = env.step(a)
        out.append((o, r, te, tr, info["steps"]))
        if te or tr:
            break
    return out


# -- float32 actions at the bounds ---------------------------------------------------------------


@pytest.mark.parametrize("kind", KINDS)
def test_float32_bounds_are_accepted_and_are_the_bounds(kind):
    made = flyonic.make(kind)
    twin = flyonic.make(kind)
    space = made.action_space
    for bound in (space.high, space.low):
        made.reset(seed=1)
        twin.reset(seed=1)
        a32 = bound.astype(np.float32)  # e.g. 2.9788637161254883 for 65535/22000
        o, r, *_ = made.step(a32)
        # Outside the bound it is the bound itself; inside (float32(0.1) > 0.1) the value as it is.
        o2, r2, *_ = twin.step(np.clip(a32.astype(np.float64), space.low, space.high))
        assert np.array_equal(o, o2) and r == r2
    made.reset(seed=1)
    above = np.nextafter(space.high.astype(np.float32), np.float32(np.inf))  # one float32 ulp beyond
    with pytest.raises(ValueError, match=r"action\[0\] .* must lie in the action space"):
        made.step(above)


def test_float32_bounds_in_the_vector_env_and_a_dummy_vec_env_style_loop():
    venv = flyonic.VectorEnv("quadrotor3d", num_envs=3)
    venv.reset(seed=0)
    venv.step(np.tile(venv.single_action_space.high.astype(np.float32), (3, 1)))
    envs = [flyonic.make("vtol2d") for _ in range(2)]  # as SB3's DummyVecEnv steps single envs
    actions = np.tile(envs[0].action_space.high, (2, 1)).astype(np.float32)
    for e, a in zip(envs, actions):
        e.reset(seed=0)
        e.step(a)


# -- the vector env's per-step end_reason --------------------------------------------------------


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_vector_info_has_a_per_step_end_reason(mode):
    n = 4
    venv = flyonic.VectorEnv("quadrotor3d", num_envs=n, autoreset_mode=mode)
    _, info = venv.reset(seed=2)
    assert info["end_reason"].shape == (n,) and np.all(info["end_reason"] == "") and np.all(info["_end_reason"])
    seen = 0
    for t in range(400):
        _, _, term, trunc, info = venv.step(actions_for("quadrotor3d", n, t))
        done = term | trunc
        for i in range(n):
            if done[i] and mode == AutoresetMode.NEXT_STEP:
                assert info["end_reason"][i] == info["summary"]["end_reason"][i] != ""
                seen += 1
            elif done[i]:  # same step: the new episode's info, the ended one's in final_info
                assert info["end_reason"][i] == ""
                assert info["final_info"]["end_reason"][i] == info["summary"]["end_reason"][i] != ""
                seen += 1
            else:
                assert info["end_reason"][i] == ""
    assert seen >= n


# -- pickling and copying ------------------------------------------------------------------------


@pytest.mark.parametrize("kind", ["quadrotor3d", "vtol2d"])
def test_single_envs_pickle_and_copy_mid_episode(kind):
    config = {"noise": {"action": 0.01}, "randomize": {"mass": {"uniform": [0.9, 1.1]}}}
    env = flyonic.make(kind, config=config, render_mode="rgb_array")
    env.reset(seed=4)
    steps = [actions_for(kind, 1, t)[0] for t in range(400)]
    for a in steps[:30]:
        env.step(a)
    clones = [copy.deepcopy(env), pickle.loads(pickle.dumps(env))]
    expected = rollout(env, steps[30:])
    for c in clones:
        assert c.unwrapped.metadata["config_toml"] == env.unwrapped.metadata["config_toml"]
        got = rollout(c, steps[30:])
        assert len(got) == len(expected)
        for x, y in zip(got, expected):
            assert np.array_equal(x[0], y[0]) and x[1:] == y[1:]
        assert np.array_equal(c.render(), env.render())
    first = env.reset()[0]
    for c in clones:
        assert np.array_equal(c.reset()[0], first)  # the course RNG continues alike
    fresh = pickle.loads(pickle.dumps(flyonic.FlyonicEnv(kind)))  # never reset: still refuses to step
    with pytest.raises(RuntimeError, match="reset"):
        fresh.step(steps[0])


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_vector_envs_pickle_and_copy_across_episode_ends(mode):
    n = 3
    venv = flyonic.VectorEnv("quadrotor3d", num_envs=n, autoreset_mode=mode, threads=2)
    assert pickle.loads(pickle.dumps(venv)).num_envs == n  # never reset
    venv.reset(seed=6)
    t, ended = 0, False
    while not ended:  # stop right at an episode end: next-step mode owes that env its reset
        _, _, term, trunc, _ = venv.step(actions_for("quadrotor3d", n, t))
        ended, t = bool(np.any(term | trunc)), t + 1
    clones = [copy.deepcopy(venv), pickle.loads(pickle.dumps(venv))]
    for s in range(t, t + 200):
        a = actions_for("quadrotor3d", n, s)
        want = venv.step(a)
        for c in clones:
            got = c.step(a)
            for x, y in zip(got[:4], want[:4]):
                assert np.array_equal(x, y), s
    with pytest.raises(ValueError, match="state"):
        venv._env.set_state("{}")


# -- evaluate: one rule for the env and for actions -----------------------------------------------


def hover(obs):
    return np.full((obs.shape[0], 4), 1.70)


def test_evaluate_takes_an_env_config_without_the_env_key():
    with_key = flyonic.evaluate(hover, env={"env": "quadrotor3d", "r_tol": 0.5}, episodes=4, num_envs=2)
    without = flyonic.evaluate(hover, env={"r_tol": 0.5}, episodes=4, num_envs=2)
    assert with_key == without
    as_text = flyonic.evaluate(hover, env="r_tol = 0.5", episodes=4, num_envs=2)
    assert as_text == without
    with pytest.raises(ValueError, match="env"):
        flyonic.evaluate(hover, env={"env": "submarine"}, episodes=2, num_envs=2)


def test_evaluate_checks_a_callables_actions_as_the_env_does():
    five = lambda obs: np.full((obs.shape[0], 4), 5.0)  # noqa: E731
    with pytest.raises(ValueError, match=r"actions\[0\]\[0\] \(motor 1\) = 5: must lie in the action space"):
        flyonic.evaluate(five, env="quadrotor3d", episodes=2, num_envs=2)
    with pytest.raises(ValueError, match="action space"):
        flyonic.make("quadrotor3d").unwrapped.step(np.full(4, 5.0))  # the same rule
    loose = flyonic.evaluate(five, env="quadrotor3d", episodes=2, num_envs=2, strict_actions=False)
    assert loose["episodes"] == 2
    high = 65535 / 22000
    full = flyonic.evaluate(lambda o: np.full((o.shape[0], 4), high), env="quadrotor3d", episodes=2, num_envs=2)
    ones = lambda o: np.ones((o.shape[0], 4), dtype=np.float32)  # noqa: E731
    assert flyonic.evaluate(ones, env="quadrotor3d", episodes=2, num_envs=2, normalize_actions=True) == full
    assert loose == full  # 5.0 is clamped to the same PWM as the upper bound


# -- the recipe's env, vector wrappers, rendering one env of a vector env ----------------------------


def test_ids_are_the_faithful_envs_and_recipe_gives_the_quick_recipes_env():
    faithful = flyonic.make("quadrotor3d").unwrapped.metadata["config_toml"]
    quick = flyonic.make("quadrotor3d", recipe="quickstart").unwrapped.metadata["config_toml"]
    assert "off_path_limit = 5.0" in faithful and 'rotation_coefficients = "quotient"' not in faithful
    assert "off_path_limit = 1.0" in quick and 'rotation_coefficients = "quotient"' in quick
    assert flyonic.VectorEnv("quadrotor3d", 2, recipe="quickstart").metadata["config_toml"] == quick
    assert gym.make("flyonic/Quadrotor3d-v0", recipe="quickstart").unwrapped.metadata["config_toml"] == quick
    with pytest.raises(ValueError, match="invalid recipe = 'fast'"):
        flyonic.make("quadrotor3d", recipe="fast")
    with pytest.raises(ValueError, match="pass one of them"):
        flyonic.make("quadrotor3d", recipe="quickstart", config={"phase": "fast"})
    with pytest.raises(ValueError, match="env"):
        flyonic.make("vtol2d", recipe="quickstart")  # the quick recipe flies the quadrotor


def test_make_vec_kwargs_and_vector_wrappers():
    venv = gym.make_vec("flyonic/Vtol2d-v0", num_envs=2, threads=2, config={"phase": "fast"})  # kwargs work
    assert venv.metadata["phase"] == "fast"
    wrapped = flyonic.make_vec(
        "vtol2d", 4, wrappers=[gym.wrappers.vector.NormalizeObservation, gym.wrappers.vector.RecordEpisodeStatistics],
        threads=2, config={"phase": "fast"},
    )
    assert isinstance(wrapped.unwrapped, flyonic.VectorEnv) and wrapped.unwrapped.metadata["phase"] == "fast"
    obs, _ = wrapped.reset(seed=0)
    obs, *_ = wrapped.step(actions_for("vtol2d", 4, 0))
    assert obs.shape == (4, 11)


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_the_vector_env_renders_the_chosen_env(mode):
    n, k, seed = 3, 2, 5
    venv = flyonic.VectorEnv("quadrotor3d", n, render_mode="rgb_array", render_env=k, autoreset_mode=mode)
    single = flyonic.FlyonicEnv("quadrotor3d", render_mode="rgb_array")
    venv.reset(seed=seed)
    single.reset(seed=seed, options={"stream": k})
    assert np.array_equal(venv.render(), single.render())
    pending, ends = False, 0
    for t in range(300):
        a = actions_for("quadrotor3d", n, t)
        _, _, term, trunc, _ = venv.step(a)
        if pending:
            single.reset()
            pending = False
        else:
            _, _, te, tr, _ = single.step(a[k])
            if te or tr:
                ends += 1
                if mode == AutoresetMode.SAME_STEP:
                    single.reset()
                else:
                    pending = True
        assert np.array_equal(venv.render(), single.render()), t
    assert ends >= 1
    with pytest.raises(ValueError, match="render_env"):
        flyonic.VectorEnv("quadrotor3d", 2, render_mode="rgb_array", render_env=2)


# -- normalised actions and float32 spaces for learners ---------------------------------------------


@pytest.mark.parametrize("kind", KINDS)
def test_normalised_float32_spaces_map_onto_the_action_space(kind):
    env = flyonic.FlyonicEnv(kind, normalize_actions=True, dtype=np.float32)
    faithful = flyonic.FlyonicEnv(kind)
    assert env.action_space.dtype == np.float32 and env.observation_space.dtype == np.float32
    assert np.all(env.action_space.low == -1) and np.all(env.action_space.high == 1)
    assert env.metadata["normalized_actions"] and not faithful.metadata["normalized_actions"]
    lo, hi = faithful.action_space.low, faithful.action_space.high
    d = lo.shape[0]
    for u in (np.ones(d), -np.ones(d), np.linspace(-0.5, 0.5, d)):
        o, _ = env.reset(seed=3)
        assert o.dtype == np.float32
        faithful.reset(seed=3)
        o, r, *_ = env.step(u.astype(np.float32))
        mapped = np.clip(lo + (u.astype(np.float32).astype(np.float64) + 1) * 0.5 * (hi - lo), lo, hi)  # from_unit
        o2, r2, *_ = faithful.step(mapped)
        assert np.array_equal(o, o2.astype(np.float32)) and r == r2
    env.reset(seed=3)
    with pytest.raises(ValueError, match=r"normalised action space \[-1, 1\]"):
        env.step(np.full(d, 1.5))
    loose = flyonic.FlyonicEnv(kind, normalize_actions=True, strict_actions=False)
    loose.reset(seed=3)
    faithful.reset(seed=3)
    assert np.array_equal(loose.step(np.full(d, 7.0))[0], faithful.step(hi)[0])  # clipped to +1
    with pytest.raises(ValueError, match="invalid dtype"):
        flyonic.FlyonicEnv(kind, dtype=np.int32)


def test_check_env_has_no_action_space_recommendation_with_normalised_actions():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(flyonic.FlyonicEnv("vtol2d", normalize_actions=True, dtype=np.float32))
    messages = [str(w.message) for w in caught]
    assert not any("symmetric and normalized" in m for m in messages), messages


def test_vector_env_learner_spaces():
    venv = flyonic.VectorEnv("vtol2d", 3, normalize_actions=True, dtype=np.float32)
    assert venv.single_action_space.dtype == np.float32 and venv.action_space.shape == (3, 2)
    obs, _ = venv.reset(seed=0)
    assert obs.dtype == np.float32
    obs, *_ = venv.step(venv.action_space.sample())
    assert obs.dtype == np.float32
