"""Inputs at and past the limits: configs that contain themselves or nest without end, config
paths that are not small regular files, batches and vector envs too big for the memory there is,
observations that are not finite. Each is a Python exception naming what was wrong, quickly, and
never a crash of the interpreter (those cases run in a subprocess, so that a crash is a failed
test rather than a dead test run)."""

import os
import resource
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

import flyonic

from conftest import ROOT

# The address-space limit of the memory tests: a machine with 4 GiB to give.
LIMIT = 4 << 30


def run_python(code, limit=None, timeout=60):
    """Run `code` (after `import flyonic`) in a fresh interpreter; (exit code, output, seconds)."""

    def restrict():
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))

    t = time.monotonic()
    p = subprocess.run(
        [sys.executable, "-c", "import flyonic, numpy as np\n" + textwrap.dedent(code)],
        capture_output=True,
        text=True,
        timeout=timeout,
        preexec_fn=restrict if limit else None,
    )
    return p.returncode, p.stdout + p.stderr, time.monotonic() - t


def expect_error(code, error, words, limit=None):
    """`code` must raise `error` whose message contains `words` (and the interpreter must live)."""
    body = textwrap.indent(textwrap.dedent(code).strip(), "    ")
    probe = f"try:\n{body}\nexcept {error} as e:\n    print('RAISED', e)\nelse:\n    print('NO ERROR')\n"
    rc, out, secs = run_python(probe, limit)
    assert rc == 0, f"the interpreter died (exit {rc}):\n{out[-2000:]}"
    assert "RAISED" in out and words in out, out[-2000:]
    return secs


SELF_DICT = 'd = {}; d["initial"] = d'
SELF_LIST = 'l = []; l.append(l); d = {"initial": l}'
DEEP_LIST = """
d = {"initial": []}
x = d["initial"]
for _ in range(100_000):
    x.append([]); x = x[0]
"""
SELF_TOLIST = """
class Loop:
    def tolist(self):
        return self
d = {"initial": Loop()}
"""


@pytest.mark.parametrize("build", [SELF_DICT, SELF_LIST, DEEP_LIST, SELF_TOLIST], ids=["dict", "list", "deep", "tolist"])
@pytest.mark.parametrize(
    "make",
    [
        'flyonic.make("flyonic/Vtol2d-v0", config=d)',
        'flyonic.VectorEnv("vtol2d", num_envs=2, config=d)',
        'flyonic.load_config({"env": d})',
        'flyonic.evaluate(lambda o: np.zeros((len(o), 2)), env=d, episodes=1)',
    ],
    ids=["make", "vector", "train", "evaluate"],
)
def test_configs_that_contain_themselves_or_nest_too_deep(build, make):
    expect_error(build + "\n" + make, "ValueError", "nested deeper than 32 levels")


def test_a_deep_dict_is_refused_quickly():
    deep = """
    d = x = {}
    for _ in range(10_000):
        x["a"] = {}; x = x["a"]
    flyonic.make("flyonic/Vtol2d-v0", config=d)
    """
    assert expect_error(deep, "ValueError", "nested deeper than 32 levels") < 10


def test_every_real_config_depth_is_accepted():
    # The deepest tables of a real config: [env.waypoints] of a run config, lists of points.
    cfg = {"env": {"env": "vtol2d", "waypoints": {"generator": "fixed", "points": [[0.0, 0.0, 0.0], [1.0, 0.0, 1.0]]}}}
    flyonic.load_config(cfg)


@pytest.mark.parametrize("bad", [float("nan"), float("inf")])
def test_a_non_finite_number_in_a_training_dict_names_its_key(bad):
    with pytest.raises(ValueError, match=r"ppo\.lr"):
        flyonic.load_config({"env": {"env": "vtol2d"}, "ppo": {"lr": bad}})


def test_none_entries_of_a_training_dict_are_left_out():
    cfg = flyonic.load_config({"env": {"env": "vtol2d"}, "ppo": {"lr": 1e-4, "target_kl": None}})
    assert cfg["ppo"]["lr"] == 1e-4 and flyonic.load_config(cfg) == cfg


@pytest.mark.parametrize("path", ["/dev/urandom", "/dev/zero", "/dev/null"])
def test_a_config_path_that_is_no_regular_file_is_refused_quickly(path):
    for call in (
        f'flyonic.make("flyonic/Vtol2d-v0", config="{path}")',
        f'flyonic.VectorEnv("vtol2d", num_envs=2, config="{path}")',
        f'flyonic.load_config("{path}")',
    ):
        assert expect_error(call, "OSError", "not a regular file") < 10


def test_a_config_file_over_the_limit_is_refused(tmp_path):
    big = tmp_path / "big.toml"
    big.write_text("# padding\n" * ((5 << 20) // 10) + 'env = "vtol2d"\n')
    with pytest.raises(OSError, match=r"larger than .*4194304 bytes"):
        flyonic.make("flyonic/Vtol2d-v0", config=str(big))
    with pytest.raises(OSError, match=r"larger than .*4194304 bytes"):
        flyonic.load_config(str(big))


def test_a_missing_config_file_is_still_file_not_found():
    with pytest.raises(FileNotFoundError):
        flyonic.make("flyonic/Vtol2d-v0", config="no/such/file.toml")


def test_a_whole_run_config_gives_its_evaluation_env(tmp_path):
    # `flyonic eval` flies a run's policy on `eval.env` over `[env]`, with the last curriculum
    # phase's overrides: so does a whole run config given to the bindings.
    run = """
    [env]
    env = "vtol2d"
    r_tol = 0.3
    time_penalty = 0.5

    [eval]
    env = { r_tol = 0.4 }

    [[curriculum.phase]]
    name = "a"
    steps = 10

    [[curriculum.phase]]
    name = "b"
    env = { time_penalty = 0.25 }
    """
    cfg = flyonic.make("flyonic/Vtol2d-v0", config=textwrap.dedent(run)).unwrapped.metadata["config_toml"]
    assert "r_tol = 0.4" in cfg and "time_penalty = 0.25" in cfg, cfg


def test_vector_env_step_before_reset_is_refused_like_the_single_env():
    venv = flyonic.VectorEnv("vtol2d", num_envs=2)
    with pytest.raises(RuntimeError, match="has not been reset yet; call reset first"):
        venv.step(np.full((2, 2), 0.7))
    venv.reset(seed=0)
    venv.step(np.full((2, 2), 0.7))


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_non_finite_observations_are_refused_by_the_library_rule(shipped, bad):
    policy = flyonic.Policy.load(shipped)
    obs = np.zeros((3, policy.obs_dim))
    obs[2, 5] = bad
    with pytest.raises(ValueError, match=rf"invalid observations\[2, 5\] = {'NaN' if np.isnan(bad) else 'inf'}: must be finite"):
        policy.act(obs)


def test_large_batches_act_exactly_as_small_ones(shipped):
    # Batches are acted on in pieces of bounded size: the result is the same bits as row by row.
    policy = flyonic.Policy.load(shipped)
    rng = np.random.default_rng(0)
    obs = rng.normal(size=(5000, policy.obs_dim))
    whole = policy.act(obs, deterministic=True)
    rows = np.concatenate([policy.act(obs[i : i + 1000], deterministic=True) for i in range(0, 5000, 1000)])
    assert np.array_equal(whole, rows)


def test_a_million_observations_act_under_4_gib(shipped):
    code = f"""
    p = flyonic.Policy.load({str(shipped)!r})
    a = p.act(np.ones((1_000_000, p.obs_dim)), deterministic=True)
    print("SHAPE", a.shape, bool(np.isfinite(a).all()))
    """
    rc, out, _ = run_python(code, LIMIT)
    assert rc == 0 and "SHAPE (1000000, 4) True" in out, out[-2000:]


@pytest.mark.parametrize("kind", ["quadrotor3d", "vtol2d"])
def test_the_largest_vector_env_is_refused_not_aborted_under_4_gib(kind):
    expect_error(f'flyonic.VectorEnv("{kind}", num_envs=2**20)', "MemoryError", "num_envs = 1048576", LIMIT)
