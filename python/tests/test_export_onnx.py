"""`flyonic export --format onnx` computes the Rust policy's deterministic action: onnxruntime runs the
exported graph on random observations and is compared with the actions the Rust policy writes for the
same observations (`flyonic export --check-obs`), to |onnx - rust| <= 1e-5 * max(1, |rust|).

The reference comes straight from the Rust forward pass (`Policy::act`, deterministic) through the CLI's
verification aid rather than from the C export, so this test depends on nothing but the binary and
onnxruntime. Observations are float32 (the graph's input type) and written as shortest round-trip
decimals, so both sides see the same numbers.

Needs the `flyonic` binary ($FLYONIC_BIN, or target/release|debug/flyonic of this repository) and
`onnxruntime` (pip install onnxruntime); skipped with a message otherwise. Does not need the bindings."""

import pathlib
import subprocess

import numpy as np
import pytest

from _support import flyonic_bin

ROOT = pathlib.Path(__file__).resolve().parents[2]

CHECKPOINTS = [
    "results/quadrotor3d_slow_improved/checkpoint.safetensors",  # normalisation, tanh squash
    "tests/data/vtol2d_slow_improved.safetensors",
    "results/paper/vtol2d_slow/checkpoint.safetensors",  # faithful: no normalisation, no squash
]


def onnxruntime():
    try:
        import onnxruntime as ort
    except ImportError:
        pytest.skip("onnxruntime is not installed (pip install onnxruntime)")
    return ort


@pytest.mark.parametrize("checkpoint", CHECKPOINTS)
def test_onnx_export_matches_the_rust_policy(tmp_path, checkpoint):
    ort = onnxruntime()
    exe = flyonic_bin()
    model = tmp_path / "policy.onnx"
    # A first export tells the observation length (the graph's input shape).
    subprocess.run([exe, "export", str(ROOT / checkpoint), "--format", "onnx", "--out", str(model)], check=True,
                   capture_output=True)
    session = ort.InferenceSession(str(model), providers=["CPUExecutionProvider"])
    (inp,), (out,) = session.get_inputs(), session.get_outputs()
    assert (inp.name, inp.type, inp.shape[0]) == ("obs", "tensor(float)", "batch")
    assert (out.name, out.type, out.shape[0]) == ("action", "tensor(float)", "batch")
    n, m = inp.shape[1], out.shape[1]

    # Wide random observations: with normalisation many inputs reach the +-10 clip.
    rng = np.random.default_rng(12)
    obs = (rng.standard_normal((2000, n)) * rng.choice([0.1, 1.0, 5.0, 50.0], size=(2000, n))).astype(np.float32)
    csv = tmp_path / "obs.csv"
    csv.write_text("\n".join(",".join(repr(float(x)) for x in row) for row in obs) + "\n")
    res = subprocess.run([exe, "export", str(ROOT / checkpoint), "--format", "onnx", "--out", str(model),
                          "--check-obs", str(csv)], check=True, capture_output=True, text=True)
    rust = np.array([[float(v) for v in line.split(",")] for line in res.stdout.splitlines()])
    assert rust.shape == (2000, m)

    (got,) = session.run(["action"], {"obs": obs})
    assert got.dtype == np.float32 and got.shape == (2000, m)
    assert np.all(np.isfinite(rust))
    rel = np.abs(got.astype(np.float64) - rust) / np.maximum(1.0, np.abs(rust))
    worst = np.unravel_index(np.argmax(rel), rel.shape)
    assert rel.max() <= 1e-5, f"{checkpoint}: onnx {got[worst]} vs rust {rust[worst]} at {worst}"
    # One row alone gives the batch's answer (the batch dimension is free).
    (single,) = session.run(["action"], {"obs": obs[:1]})
    np.testing.assert_allclose(single[0], rust[0], rtol=1e-5, atol=1e-5)
    print(f"{checkpoint}: max relative difference {rel.max():.2e}")


def test_check_obs_refuses_a_row_of_the_wrong_length(tmp_path):
    exe = flyonic_bin()
    csv = tmp_path / "bad.csv"
    csv.write_text("1.0,2.0\n")
    res = subprocess.run([exe, "export", str(ROOT / CHECKPOINTS[0]), "--format", "onnx", "--out",
                          str(tmp_path / "p.onnx"), "--check-obs", str(csv)], capture_output=True, text=True)
    assert res.returncode == 1
    assert "line 1: 2 values, the policy's observation has 21" in res.stderr
