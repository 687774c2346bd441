"""The examples in python/examples run as they are (each in a fresh interpreter)."""

import subprocess
import sys
from pathlib import Path

import pytest

import flyonic

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
needs_envs = pytest.mark.skipif(
    not (hasattr(flyonic, "make") and hasattr(flyonic, "VectorEnv")),
    reason="needs flyonic.make / flyonic.VectorEnv (the environments of the package)",
)


def run(name, *args, timeout=300):
    p = subprocess.run([sys.executable, str(EXAMPLES / name), *args], capture_output=True, text=True, timeout=timeout)
    assert p.returncode == 0, f"{name} failed:\n{p.stdout}\n{p.stderr}"
    return p.stdout


def test_evaluate_shipped_policy():
    out = run("evaluate_shipped_policy.py", "--episodes", "10")
    assert "stochastic: 10 episodes" in out and "deterministic: 10 episodes" in out and "mean + noise" in out


@needs_envs
def test_random_episode():
    out = run("random_episode.py")
    for env_id in ("flyonic/Quadrotor3d-v0", "flyonic/Vtol2d-v0", "flyonic/Office-v0"):
        assert env_id in out


@needs_envs
def test_gymnasium_wrappers():
    out = run("gymnasium_wrappers.py")
    assert out.count("episode ") >= 3


@needs_envs
def test_cleanrl_loop():
    out = run("cleanrl_loop.py", "--num-envs", "16", "--num-steps", "64", "--iterations", "2")
    assert "iteration 2: global_step 2048" in out


@needs_envs
def test_readme_example():
    readme = (EXAMPLES.parents[1] / "README.md").read_text()
    section = readme.split("## From Python", 1)[1]
    code = section.split("```python\n", 1)[1].split("```", 1)[0]
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, cwd=EXAMPLES.parents[1])
    assert p.returncode == 0, p.stdout + p.stderr
    assert "'success_rate'" in p.stdout


@pytest.mark.sb3
def test_sb3_ppo():
    out = run("sb3_ppo.py", "--steps", "4096", "--eval-every", "2048", "--eval-episodes", "8")
    assert "2048 transitions  success" in out and "final: 4096 transitions" in out
