"""The numpy policy snippet of docs/training.md acts as the Rust policy does.

The snippet (the first ```python block under "## Checkpoints in numpy and PyTorch") is executed as
written, from the repository root. Its `load_policy` is then run on every shipped checkpoint and on a
freshly written faithful one (state-dependent logσ head, no observation normalisation, no squash), and
its deterministic actions are compared with those of the Rust forward pass: the example
`examples/policy_act.rs` flies one episode with the checkpoint and prints, for every step, the
observation it saw and the action it sent (`--jsonl`). The networks run in f32 on both sides with
different summation orders, so actions agree to about 1e-6; the tolerance is 1e-4 (actions are
rotor commands of order 1).

Needs numpy, safetensors (and tomli on Python < 3.11) and cargo; it does not import flyonic.
"""

import json
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "training.md"
SECTION = "## Checkpoints in numpy and PyTorch"

pytestmark = pytest.mark.skipif(shutil.which("cargo") is None, reason="needs cargo to run the Rust side")


def snippet():
    text = DOC.read_text(encoding="utf-8")
    assert SECTION in text, f"{DOC} lost its section {SECTION!r}"
    block = re.search(r"```python\n(.*?)```", text[text.index(SECTION):], re.S)
    assert block, f"no python block under {SECTION!r}"
    return block.group(1)


@pytest.fixture(scope="module")
def load_policy(monkeypatch_module):
    monkeypatch_module.chdir(ROOT)  # the snippet loads a shipped checkpoint by its relative path
    namespace = {}
    exec(compile(snippet(), f"{DOC}:{SECTION}", "exec"), namespace)
    assert namespace["action"].shape == (4,)
    return namespace["load_policy"]


@pytest.fixture(scope="module")
def monkeypatch_module():
    with pytest.MonkeyPatch.context() as mp:
        yield mp


def cargo(*args):
    done = subprocess.run(
        ["cargo", *args], cwd=ROOT, capture_output=True, text=True, check=False
    )
    assert done.returncode == 0, f"cargo {' '.join(args)} failed:\n{done.stderr[-4000:]}"
    return done.stdout


def rust_flight(checkpoint, seed):
    """(observations, actions) of one deterministic episode flown by the Rust policy."""
    out = cargo("run", "--release", "--quiet", "--example", "policy_act", "--",
                str(checkpoint), "--jsonl", "--seed", str(seed))
    rows = [json.loads(line) for line in out.splitlines()]
    steps = [r for r in rows if "obs" in r]
    assert steps and "summary" in rows[-1]
    return np.array([r["obs"] for r in steps]), np.array([r["action"] for r in steps])


# Every shipped flight policy (results/point_mass/ is the toy 1-D task, which examples/policy_act.rs does not fly).
SHIPPED = sorted(p for p in (ROOT / "results").glob("*/*.safetensors") if p.parent.name != "point_mass")


@pytest.fixture(scope="module")
def faithful_checkpoint():
    """A faithful 3D checkpoint after one PPO update (logσ head, raw actions, no obs_norm)."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "faithful"
        cargo("run", "--release", "--quiet", "--", "train", "configs/paper/quadrotor3d_slow.toml",
              "--steps", "1024", "--out", str(out), "--quiet")
        yield out / "checkpoint.safetensors"


@pytest.mark.parametrize("checkpoint", SHIPPED, ids=lambda p: str(p.relative_to(ROOT / "results")))
def test_snippet_matches_rust_on_shipped_checkpoints(load_policy, checkpoint):
    obs, actions = rust_flight(checkpoint, seed=3)
    policy = load_policy(str(checkpoint))
    np.testing.assert_allclose(policy(obs), actions, rtol=0, atol=1e-4)
    # One row at a time gives the same as the batch.
    np.testing.assert_allclose(policy(obs[0]), actions[0], rtol=0, atol=1e-4)


def test_snippet_matches_rust_on_a_faithful_checkpoint(load_policy, faithful_checkpoint):
    obs, actions = rust_flight(faithful_checkpoint, seed=1)
    policy = load_policy(str(faithful_checkpoint))
    np.testing.assert_allclose(policy(obs), actions, rtol=0, atol=1e-4)


def test_stochastic_actions_spread_around_the_mean(load_policy, faithful_checkpoint):
    # Both logσ layouts: the shipped vector and the faithful head. The sample mean of u − μ over
    # 4000 draws is within 5σ/√4000 ≈ 0.08σ of 0; raw actions (faithful) show u − μ directly.
    policy = load_policy(str(faithful_checkpoint))
    obs = np.zeros((4000, 21))
    rng = np.random.default_rng(0)
    u = policy(obs, rng)
    mu = policy(obs)
    assert u.shape == (4000, 4) and np.isfinite(u).all()
    spread = (u - mu).std(axis=0)
    assert (spread > 0).all()
    assert (np.abs((u - mu).mean(axis=0)) < 0.08 * spread + 1e-6).all()
    shipped = load_policy(str(ROOT / "results/quadrotor3d_slow_improved/checkpoint.safetensors"))
    a = shipped(obs[:100], rng)
    assert a.shape == (100, 4) and ((a >= 0) & (a <= 65535 / 22000)).all()
