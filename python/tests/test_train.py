"""flyonic.train: the Rust trainer from Python, its callback rows, a clean stop and resume."""

import csv
import math
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import flyonic

ROOT = Path(__file__).resolve().parents[2]
TOY = ROOT / "configs" / "recipes" / "point_mass.toml"  # 6400 vector steps of 8 envs, an update every 64 steps


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def same_number(a, b):
    return (math.isnan(a) and math.isnan(b)) or a == b


def test_callback_rows_are_the_csv_rows(tmp_path):
    rows = []
    s = flyonic.train(TOY, out=tmp_path / "run", callback=rows.append)
    # A rollout is 64 vector steps; with the config's action timing ("rlzoo") update k runs in step
    # 64·k + 1 (the step that acts on the last observation of the rollout): 99 of them up to 6400.
    assert (s["steps"], s["stopped"], s["updates"]) == (6400, False, 99)
    assert [r["step"] for r in rows if r["kind"] == "train"] == [64 * k + 1 for k in range(1, 100)]
    assert s["checkpoint"] == tmp_path / "run" / "checkpoint.safetensors" and s["checkpoint"].exists()
    for kind, name in (("train", "train.csv"), ("eval", "eval.csv")):
        got = [r for r in rows if r["kind"] == kind]
        want = read_csv(tmp_path / "run" / name)
        assert len(got) == len(want) > 0
        for g, w in zip(got, want):
            assert list(g) == ["kind", *w]
            for k, v in w.items():
                assert same_number(float(g[k]), float(v)), (name, k)
            assert all(isinstance(g[k], int) for k in ("step", "transitions", "episodes"))
    # Evaluations every 1600 steps of 64 episodes; the summary holds the last one.
    evals = [r for r in rows if r["kind"] == "eval"]
    assert [r["step"] for r in evals] == [1600, 3200, 4800, 6400]
    assert s["last_eval"]["step"] == 6400 and s["last_eval"]["success_rate"] == evals[-1]["success_rate"]
    # The toy task is learnt (docs/training.md): nearly every target reached at the end.
    assert evals[-1]["success_rate"] > 0.9


def test_config_as_path_text_or_dict_is_the_same_run(tmp_path):
    text = TOY.read_text()
    flyonic.train(str(TOY), out=tmp_path / "a", steps=640)
    flyonic.train(text, out=tmp_path / "b", steps=640)
    p = flyonic.Policy.load(tmp_path / "a" / "checkpoint.safetensors")
    flyonic.train(p.config, out=tmp_path / "c", steps=640)
    want = (tmp_path / "a" / "train.csv").read_bytes()
    assert (tmp_path / "b" / "train.csv").read_bytes() == want == (tmp_path / "c" / "train.csv").read_bytes()
    assert len(read_csv(tmp_path / "a" / "train.csv")) == 9  # updates in steps 65, 129, …, 577


def test_an_exception_in_the_callback_stops_cleanly_and_resume_repeats_the_run(tmp_path):
    flyonic.train(TOY, out=tmp_path / "whole")

    class Enough(Exception):
        pass

    def stop_at_update_30(row):
        if row["kind"] == "train" and row["update"] == 30:
            raise Enough("stop here")

    with pytest.raises(Enough, match="stop here"):
        flyonic.train(TOY, out=tmp_path / "split", callback=stop_at_update_30)
    p = flyonic.Policy.load(tmp_path / "split" / "checkpoint.safetensors")
    assert 0 < p.step < 6400
    s = flyonic.train(TOY, out=tmp_path / "split", resume=True)
    assert s["steps"] == 6400 and s["steps_this_run"] == 6400 - p.step
    # An interrupted and resumed run writes the same CSV files as an uninterrupted one.
    for name in ("train.csv", "eval.csv"):
        assert (tmp_path / "split" / name).read_bytes() == (tmp_path / "whole" / name).read_bytes()


CHILD = textwrap.dedent(
    """
    import signal, sys, flyonic
    # Python ignores SIGINT when it starts with SIGINT ignored, as a background job of a
    # non-interactive shell does; the child asks for the usual KeyboardInterrupt explicitly.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    def cb(row):
        print(row["kind"], row["step"], flush=True)
    try:
        flyonic.train(sys.argv[1], out=sys.argv[2], steps=int(sys.argv[3]), callback=cb)
    except KeyboardInterrupt as e:
        print("interrupted:", e, flush=True)
        sys.exit(130)
    print("finished", flush=True)
    """
)


@pytest.mark.skipif(sys.platform == "win32", reason="SIGINT to a subprocess is POSIX")
def test_ctrl_c_stops_with_a_checkpoint_and_resume_continues(tmp_path):
    # Far more than the test waits for, so that the child cannot finish before the signal even when
    # this process is descheduled for a while on a loaded machine.
    out, steps = tmp_path / "run", 40_000_000
    child = subprocess.Popen(
        [sys.executable, "-c", CHILD, str(TOY), str(out), str(steps)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    seen = [child.stdout.readline() for _ in range(3)]  # three updates done: training is under way
    assert all(line.startswith("train") for line in seen), seen
    child.send_signal(signal.SIGINT)
    stdout, stderr = child.communicate(timeout=120)
    assert child.returncode == 130, (stdout, stderr)
    assert "interrupted: training stopped at step" in stdout and "resume=True" in stdout
    step = flyonic.Policy.load(out / "checkpoint.safetensors").step
    assert 0 < step < steps
    rows = read_csv(out / "train.csv")
    assert int(rows[-1]["step"]) <= step
    # Resume to a nearer end: the rows continue where they stopped.
    end = step + 640
    s = flyonic.train(TOY, out=out, resume=True, steps=end)
    assert (s["steps"], s["steps_this_run"]) == (end, 640)
    steps_logged = [int(r["step"]) for r in read_csv(out / "train.csv")]
    assert steps_logged == sorted(set(steps_logged)) and steps_logged[-1] > step


def test_bad_configs_and_runs(tmp_path):
    with pytest.raises(ValueError, match="unknown field `gama`"):
        flyonic.train({"env": {"env": "point_mass"}, "ppo": {"gama": 0.9}}, out=tmp_path / "x")
    with pytest.raises(ValueError, match=r"ppo.clip_range.*-0.2"):
        flyonic.train('[env]\nenv = "point_mass"\n[ppo]\nclip_range = -0.2\n', out=tmp_path / "x")
    with pytest.raises(TypeError, match="out: required"):
        flyonic.train({"env": {"env": "point_mass"}})
    with pytest.raises(OSError, match="nonexistent.toml"):
        flyonic.train(tmp_path / "nonexistent.toml", out=tmp_path / "x")
    with pytest.raises(TypeError, match="callback"):
        flyonic.train(TOY, out=tmp_path / "x", callback=3)
    with pytest.raises(RuntimeError, match="nothing to resume"):
        flyonic.train(TOY, out=tmp_path / "empty", resume=True)
    flyonic.train(TOY, out=tmp_path / "done", steps=64)
    with pytest.raises(RuntimeError, match="already holds a run"):
        flyonic.train(TOY, out=tmp_path / "done", steps=64)
    with pytest.raises(TypeError, match="dict, TOML text or a path"):
        flyonic.train(3.5, out=tmp_path / "x")


def test_a_privileged_critic_trains_and_leaves_the_policy_as_it_was(tmp_path):
    # policy.critic_course: the critic also reads the course in training; the saved policy acts on
    # the env's own 21 observations, as without it.
    cfg = {
        "seed": 2,
        "threads": 1,
        "env": {"env": "office"},
        "policy": {"hidden": [16, 16], "critic_course": 2, "obs_norm": True},
        "ppo": {"num_envs": 4, "rollout_steps": 32},
        "train": {"total_steps": 96},
        "eval": {"every": 96, "episodes": 2},
    }
    s = flyonic.train(cfg, out=tmp_path / "run")
    assert s["steps"] == 96 and s["updates"] == 2
    p = flyonic.Policy.load(s["checkpoint"])
    assert p.obs_dim == 21 and p.config["policy"]["critic_course"] == 2
    env = flyonic.make("office")
    obs, _ = env.reset(seed=1)
    assert p.act(obs, deterministic=True).shape == (4,)
    with pytest.raises(ValueError, match=r"policy.critic_course.*point-mass"):
        flyonic.train({"env": {"env": "point_mass"}, "policy": {"critic_course": 1}}, out=tmp_path / "x")
