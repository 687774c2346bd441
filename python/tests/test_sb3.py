"""flyonic.sb3.FlyonicVecEnv against Stable-Baselines3's VecEnv contract.

The tests without a marker do not import SB3 (CI does not install PyTorch): the method set,
shapes, dtypes, dones/infos semantics, terminal observations and equality with single envs seeded
the same. The tests marked `sb3` run SB3 itself (pip install ./python[sb3]; pytest -m sb3) and are
skipped where it is not installed.
"""

import pickle

import numpy as np
import pytest

import flyonic
from flyonic.sb3 import HAVE_SB3, FlyonicVecEnv

# SB3 2.x VecEnv's public methods and attributes (stable_baselines3/common/vec_env/base_vec_env.py);
# test_method_set_is_sb3s checks this list against SB3 where it is installed.
METHODS = (
    "reset", "step_async", "step_wait", "step", "close", "get_attr", "set_attr", "env_method",
    "env_is_wrapped", "seed", "set_options", "render", "get_images", "getattr_depth_check", "has_attr",
)
ATTRIBUTES = ("num_envs", "observation_space", "action_space", "reset_infos", "render_mode", "metadata", "unwrapped")
# With actions_for, episodes end within a few hundred steps: some by the time limit (truncation),
# some off the path (termination).
SHORT = {"quadrotor3d": {"time_limit_per_waypoint": 0.4}, "vtol2d": {"time_limit_per_waypoint": 0.44}}


def actions_for(kind, n, t):
    """Uneven thrust near hover (as test_vector.py), so that envs end at different steps."""
    i = np.arange(n)[:, None]
    if kind == "vtol2d":
        return np.hstack([0.74 + 0.01 * ((i + t) % 3), np.full((n, 1), 0.73)])
    return 1.63 + 0.02 * ((i + t + np.arange(4)[None, :]) % 7)


def test_method_set_and_attributes():
    venv = FlyonicVecEnv("quadrotor3d", num_envs=3)
    for name in METHODS:
        assert callable(getattr(venv, name)), name
    for name in ATTRIBUTES:
        assert hasattr(venv, name), name
    assert venv.num_envs == 3 and venv.unwrapped is venv and venv.render_mode is None
    assert venv.observation_space.shape == (21,) and venv.action_space.shape == (4,)
    assert venv.get_attr("render_mode") == [None] * 3
    assert venv.get_attr("action_space", indices=[1]) == [venv.action_space]
    assert venv.env_is_wrapped(object) == [False] * 3
    assert venv.has_attr("kind") and not venv.has_attr("mass")
    with pytest.raises(AttributeError, match="attr_name = 'mass'"):
        venv.get_attr("mass")
    with pytest.raises(AttributeError, match="share one config"):
        venv.set_attr("render_mode", "rgb_array")
    with pytest.raises(AttributeError, match="only 'render'"):
        venv.env_method("reset")
    with pytest.raises(IndexError, match="invalid env index 3"):
        venv.get_attr("kind", indices=[3])
    with pytest.raises(ValueError, match="no reset options"):
        venv.set_options({"stream": 1})
    venv.set_options(None)
    with pytest.raises(RuntimeError, match="step_async"):
        venv.step_wait()


@pytest.mark.parametrize("kind", ["quadrotor3d", "vtol2d"])
def test_steps_equal_single_envs_with_terminal_observations(kind):
    n, seed = 4, 11
    venv = FlyonicVecEnv(kind, num_envs=n, config=SHORT[kind])
    assert venv.seed(seed) == [seed] * n
    obs = venv.reset()
    assert obs.shape == (n, venv.observation_space.shape[0]) and obs.dtype == np.float64
    envs = [flyonic.FlyonicEnv(kind, config=SHORT[kind]) for _ in range(n)]
    first = np.stack([e.reset(seed=seed, options={"stream": i})[0] for i, e in enumerate(envs)])
    assert np.array_equal(obs, first)
    ends = {"terminated": 0, "truncated": 0}
    for t in range(300):
        a = actions_for(kind, n, t)
        obs, rewards, dones, infos = venv.step(a)
        assert rewards.dtype == np.float32 and dones.dtype == np.bool_ and len(infos) == n
        for i, e in enumerate(envs):
            o, r, te, tr, inf = e.step(a[i])
            assert rewards[i] == np.float32(r) and dones[i] == (te or tr), (t, i)
            if te or tr:
                ends["truncated" if tr and not te else "terminated"] += 1
                assert np.array_equal(infos[i]["terminal_observation"], o)
                assert infos[i]["TimeLimit.truncated"] == (tr and not te)
                assert infos[i]["end_reason"] == inf["end_reason"]
                assert infos[i]["is_success"] == (inf["completion_time"] is not None)
                assert infos[i]["summary"]["length"] == inf["steps"]
                o, _ = e.reset()  # SB3: the ending step returns the next episode's first observation
            else:
                assert infos[i] == {}
            assert np.array_equal(obs[i], o), (t, i)
    assert ends["terminated"] >= 1 and ends["truncated"] >= 1, ends


def test_seed_applies_to_the_next_reset_only():
    venv = FlyonicVecEnv("vtol2d", num_envs=2)
    venv.seed(5)
    a = venv.reset()
    b = venv.reset()  # continues the streams
    venv.seed(5)
    assert np.array_equal(venv.reset(), a) and not np.array_equal(a, b)
    assert len(set(venv.seed())) == 1  # a drawn seed, the same for every env (they differ by stream)


def test_learner_spaces_are_float32_in_minus_one_one():
    venv = FlyonicVecEnv("quadrotor3d", num_envs=2, learner=True)
    assert venv.observation_space.dtype == np.float32 and venv.action_space.dtype == np.float32
    assert np.array_equal(venv.action_space.low, -np.ones(4)) and np.array_equal(venv.action_space.high, np.ones(4))
    venv.seed(0)
    obs = venv.reset()
    assert obs.dtype == np.float32
    obs, rewards, dones, infos = venv.step(np.stack([venv.action_space.high] * 2))  # float32 +1: full thrust
    assert obs.dtype == np.float32
    faithful = FlyonicVecEnv("quadrotor3d", num_envs=2)
    faithful.seed(0)
    faithful.reset()
    high = faithful.step(np.stack([faithful.action_space.high] * 2))
    assert np.array_equal(obs, high[0].astype(np.float32)) and np.array_equal(rewards, high[1])
    with pytest.raises(ValueError, match=r"actions\[0\]\[0\] \(motor 1\) = 1.5: must lie in the normalised"):
        venv.step(np.full((2, 4), 1.5, dtype=np.float32))


def test_render_of_one_env_and_pickle():
    venv = FlyonicVecEnv("vtol2d", num_envs=3, render_mode="rgb_array", render_env=1)
    assert venv.render_mode == "rgb_array" and venv.metadata["render_modes"]
    venv.seed(3)
    venv.reset()
    for t in range(20):
        venv.step(actions_for("vtol2d", 3, t))
    frame = venv.render()
    assert frame.shape == (256, 256, 3) and frame.dtype == np.uint8
    images = venv.get_images()
    assert images[0] is None and images[2] is None and np.array_equal(images[1], frame)
    copy = pickle.loads(pickle.dumps(venv))
    a = actions_for("vtol2d", 3, 20)
    for x, y in zip(venv.step(a)[:3], copy.step(a)[:3]):
        assert np.array_equal(x, y)
    assert np.array_equal(venv.render(), copy.render())


# -- with SB3 installed (pytest -m sb3) ---------------------------------------------------------


@pytest.mark.sb3
def test_method_set_is_sb3s():
    from stable_baselines3.common.vec_env import VecEnv

    assert HAVE_SB3 and isinstance(FlyonicVecEnv("vtol2d", 2), VecEnv)
    public = {m for m in dir(VecEnv) if not m.startswith("_")}
    assert public == set(METHODS) | {"unwrapped"}, public ^ (set(METHODS) | {"unwrapped"})


@pytest.mark.sb3
def test_steps_equal_dummy_vec_env_over_single_envs():
    from stable_baselines3.common.vec_env import DummyVecEnv

    n, seed, kind = 3, 8, "quadrotor3d"
    ours = FlyonicVecEnv(kind, n, config=SHORT[kind], learner=True)
    dummy = DummyVecEnv(
        [lambda: flyonic.make(kind, config=SHORT[kind], normalize_actions=True, dtype=np.float32)] * n
    )
    ours.seed(seed)
    dummy._seeds = [seed] * n  # DummyVecEnv.seed(s) seeds env i with s + i; ours: one seed, env i = stream i
    dummy.set_options([{"stream": i} for i in range(n)])
    assert np.array_equal(ours.reset(), dummy.reset())
    rng = np.random.default_rng(0)
    ended = 0
    for _ in range(300):
        a = rng.uniform(-0.2, 0.1, size=(n, 4)).astype(np.float32)
        x, y = ours.step(a), dummy.step(a)
        for u, v in zip(x[:3], y[:3]):
            assert np.array_equal(u, v)
        for i in np.flatnonzero(x[2]):
            ended += 1
            assert np.array_equal(x[3][i]["terminal_observation"], y[3][i]["terminal_observation"])
            assert x[3][i]["TimeLimit.truncated"] == y[3][i]["TimeLimit.truncated"]
    assert ended >= n


@pytest.mark.sb3
def test_sb3_wrappers_and_ppo_run_on_it():
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_checker import check_env
    from stable_baselines3.common.vec_env import VecFrameStack, VecMonitor, VecNormalize

    check_env(flyonic.FlyonicEnv("quadrotor3d", normalize_actions=True, dtype=np.float32))
    venv = VecFrameStack(VecNormalize(VecMonitor(FlyonicVecEnv("quadrotor3d", 4, config=SHORT["quadrotor3d"], learner=True))), 2)
    assert venv.observation_space.shape == (42,)
    venv.seed(0)
    obs = venv.reset()
    episodes = 0
    for _ in range(200):
        obs, rewards, dones, infos = venv.step(np.zeros((4, 4), dtype=np.float32))
        assert obs.shape == (4, 42) and np.all(np.isfinite(obs))
        episodes += sum("episode" in i for i in infos)  # VecMonitor's episode records
    assert episodes >= 4
    model = PPO("MlpPolicy", FlyonicVecEnv("vtol2d", 4, learner=True), n_steps=32, batch_size=64, n_epochs=1, seed=0)
    model.learn(256)
    action, _ = model.predict(np.zeros((4, 11), dtype=np.float32), deterministic=True)
    assert action.shape == (4, 2)
