"""Bad input to policies and evaluation: a clear Python exception, never a panic."""

import numpy as np
import pytest

import flyonic



@pytest.fixture(scope="module")
def policy(shipped):
    return flyonic.Policy.load(shipped)


def test_missing_checkpoint(tmp_path):
    p = tmp_path / "nope" / "checkpoint.safetensors"
    with pytest.raises(FileNotFoundError, match="no checkpoint file") as e:
        flyonic.Policy.load(p)
    assert e.value.filename == str(p)


def test_corrupt_checkpoints(tmp_path, shipped):
    garbage = tmp_path / "garbage.safetensors"
    garbage.write_bytes(b"not a checkpoint at all")
    with pytest.raises(ValueError, match="corrupt or truncated"):
        flyonic.Policy.load(garbage)
    truncated = tmp_path / "truncated.safetensors"
    truncated.write_bytes(shipped.read_bytes()[:5000])
    with pytest.raises(ValueError, match="truncated.safetensors"):
        flyonic.Policy.load(truncated)
    # A valid safetensors file that is not a flyonic checkpoint.
    safetensors_numpy = pytest.importorskip("safetensors.numpy")
    other = tmp_path / "other.safetensors"
    safetensors_numpy.save_file({"w": np.zeros(3, dtype=np.float32)}, str(other))
    with pytest.raises(ValueError, match="not a flyonic PPO checkpoint"):
        flyonic.Policy.load(other)


def test_checkpoint_of_another_env(policy):
    with pytest.raises(ValueError) as e:
        flyonic.evaluate(policy, env="vtol2d", episodes=2)
    msg = str(e.value)
    assert "quadrotor3d" in msg and "vtol2d" in msg and "observations 21" in msg


@pytest.mark.parametrize(
    "obs, error, words",
    [
        (np.zeros(20), ValueError, "shape (20,) where the policy needs (21,)"),
        (np.zeros((3, 22)), ValueError, "(3, 22)"),
        (np.zeros((2, 3, 21)), ValueError, "(2, 3, 21)"),
        (np.zeros(()), ValueError, "()"),
        (np.array(["a"] * 21), TypeError, "dtype <U1"),
        (np.zeros(21, dtype=complex), TypeError, "complex"),
        (np.r_[np.zeros(20), np.nan], ValueError, "observations[0, 20] = NaN: must be finite"),
        (np.r_[np.zeros(25), np.inf, np.zeros(16)].reshape(2, 21), ValueError, "observations[1, 4] = inf"),
    ],
)
def test_bad_observations(policy, obs, error, words):
    with pytest.raises(error) as e:
        policy.act(obs)
    assert words in str(e.value)


def test_bad_callables_and_arguments():
    def kind_of(x):
        return x

    with pytest.raises(TypeError, match="callable"):
        flyonic.evaluate(42, env="point_mass")
    with pytest.raises(TypeError, match="env: required"):
        flyonic.evaluate(lambda o: np.zeros((len(o), 1)))
    with pytest.raises(ValueError, match=r"shape \(8, 2\).*must return \(8, 1\)"):
        flyonic.evaluate(lambda o: np.zeros((len(o), 2)), env="point_mass", episodes=4)
    with pytest.raises(ValueError, match=r"actions\[0\]\[0\] \(u_1\) = NaN: must be a finite number"):
        flyonic.evaluate(lambda o: np.full((len(o), 1), np.nan), env="point_mass", episodes=4)
    with pytest.raises(ValueError, match="not numbers"):
        flyonic.evaluate(lambda o: [["x"]] * len(o), env="point_mass", episodes=4)

    class Oops(Exception):
        pass

    def raises(o):
        raise Oops("from the user's policy")

    with pytest.raises(Oops, match="from the user's policy"):
        flyonic.evaluate(raises, env="point_mass", episodes=4)
    for k in (0, 10_000_001, -3, 2**64):
        with pytest.raises(ValueError, match=rf"invalid episodes = {k}: must be 1 to 10000000"):
            flyonic.evaluate(kind_of, env="point_mass", episodes=k)
    with pytest.raises(ValueError, match="env.env"):
        flyonic.evaluate(kind_of, env="quadcopter", episodes=2)
    with pytest.raises(ValueError, match="num_envs = 0"):
        flyonic.evaluate(kind_of, env="point_mass", num_envs=0)
