"""The C ABI (libflyonic.so, include/flyonic.h) through ctypes: replaying `flyonic fly`'s actions
through flyonic_env_step reproduces its CSV bit for bit (Rust writes shortest round-trip decimals,
so float() gives the exact value); the vector env's env i is the single env on stream i; errors are
status codes with messages.

Needs libflyonic.so ($FLYONIC_CAPI_LIB, or target/release|debug/libflyonic.so of this repository:
`cargo build --release -p flyonic-capi`) and the flyonic binary ($FLYONIC_BIN or
target/release|debug/flyonic: `cargo build --release`); skipped with a message otherwise. Does not
need the Python package."""

import ctypes as C
import csv
import pathlib
import subprocess

import pytest

from _support import first_file, flyonic_bin

ROOT = pathlib.Path(__file__).resolve().parents[2]
INFO_LEN = 11  # FLYONIC_INFO_LEN
ERR_NULL, ERR_INVALID, ERR_IO = -1, -2, -3


@pytest.fixture(scope="module")
def lib():
    lib = C.CDLL(first_file("FLYONIC_CAPI_LIB", "libflyonic.so", "cargo build --release -p flyonic-capi"))
    P, D, S, I, U8, U64 = C.c_void_p, C.POINTER(C.c_double), C.c_size_t, C.c_int, C.POINTER(C.c_uint8), C.c_uint64
    sigs = {
        "flyonic_last_error_message": (C.c_char_p, []),
        "flyonic_env_create": (I, [C.c_char_p, C.POINTER(P)]),
        "flyonic_env_free": (I, [P]),
        "flyonic_env_sizes": (I, [P, C.POINTER(S), C.POINTER(S)]),
        "flyonic_env_reset": (I, [P, C.POINTER(U64), D, S]),
        "flyonic_env_step": (I, [P, D, S, D, S, D, U8, U8]),
        "flyonic_env_info": (I, [P, D, S]),
        "flyonic_vec_env_create": (I, [C.c_char_p, S, S, C.POINTER(P)]),
        "flyonic_vec_env_free": (I, [P]),
        "flyonic_vec_env_reset": (I, [P, C.POINTER(U64), D, S]),
        "flyonic_vec_env_step": (I, [P, D, S, D, S, D, U8, U8, S]),
        "flyonic_policy_load": (I, [C.c_char_p, U64, C.POINTER(P)]),
    }
    for name, (ret, args) in sigs.items():
        f = getattr(lib, name)
        f.restype, f.argtypes = ret, args
    return lib


def ok(lib, status):
    assert status == 0, lib.flyonic_last_error_message().decode()


def doubles(n):
    return (C.c_double * n)()


class Env:
    """One env through the ABI."""

    def __init__(self, lib, config):
        self.lib, self.h = lib, C.c_void_p()
        ok(lib, lib.flyonic_env_create(config.encode(), C.byref(self.h)))
        od, ad = C.c_size_t(), C.c_size_t()
        ok(lib, lib.flyonic_env_sizes(self.h, C.byref(od), C.byref(ad)))
        self.od, self.ad = od.value, ad.value
        self.obs, self.act, self.info_buf = doubles(self.od), doubles(self.ad), doubles(INFO_LEN)

    def reset(self, seed):
        ok(self.lib, self.lib.flyonic_env_reset(self.h, C.byref(C.c_uint64(seed)), self.obs, self.od))
        return list(self.obs)

    def step(self, action):
        self.act[:] = action
        r, term, trunc = C.c_double(), C.c_uint8(), C.c_uint8()
        ok(self.lib, self.lib.flyonic_env_step(self.h, self.act, self.ad, self.obs, self.od, C.byref(r), C.byref(term), C.byref(trunc)))
        return list(self.obs), r.value, bool(term.value), bool(trunc.value)

    def info(self):
        ok(self.lib, self.lib.flyonic_env_info(self.h, self.info_buf, INFO_LEN))
        return list(self.info_buf)

    def close(self):
        ok(self.lib, self.lib.flyonic_env_free(self.h))


def fly(tmp_path, *args):
    binary = flyonic_bin()
    out = tmp_path / "fly"
    subprocess.run([binary, "fly", "--out", str(out), *args], check=True, capture_output=True, text=True)
    with open(out / "trajectory.csv") as f:
        return list(csv.DictReader(f))


@pytest.mark.parametrize(
    "kind,controller,seed",
    [("quadrotor3d", "hover", 5), ("vtol2d", "random", 11), ("office", "pid", 2), ("quadrotor3d", "random", 3)],
)
def test_replaying_fly_actions_through_the_abi_reproduces_the_csv_exactly(lib, tmp_path, kind, controller, seed):
    rows = fly(tmp_path, "--env", kind, "--controller", controller, "--seed", str(seed))
    env = Env(lib, f'env = "{kind}"')
    obs = env.reset(seed)
    if env.ad == 4:  # the 3D observation starts with x_W
        assert obs[:3] == [float(rows[0][k]) for k in ("x", "y", "z")]
    ended = False
    for row in rows[1:]:
        assert not ended
        obs, reward, terminated, truncated = env.step([float(row[f"action_{i}"]) for i in range(env.ad)])
        t, steps, reached, _, progress, _, speed, off_path = env.info()[:8]
        step = int(row["step"])
        assert (steps, t) == (step, float(row["t"]))
        assert reward == float(row["reward"]), f"step {step}"
        assert (progress, speed, off_path) == tuple(float(row[k]) for k in ("progress", "speed", "off_path"))
        assert reached == int(row["reached"])
        if env.ad == 4:
            assert obs[:3] == [float(row[k]) for k in ("x", "y", "z")], f"step {step}"
            v_omega = [float(row[k]) for k in ("v_b_x", "v_b_y", "v_b_z", "omega_b_x", "omega_b_y", "omega_b_z")]
            assert obs[9:15] == v_omega
        ended = terminated or truncated
    assert ended, "fly stops at the end of the episode"
    assert env.info()[10] >= 0, "the end reason (FLYONIC_END_*) is set"
    env.close()


def test_vector_env_row_i_is_the_single_env_on_stream_i(lib):
    # Env i draws from env_rng(seed, i); a single env reset with seed is stream 0, so row 0 must be it
    # step for step, and row 1 (stream 1) another course.
    n, seed = 3, 8
    v = C.c_void_p()
    ok(lib, lib.flyonic_vec_env_create(b'env = "vtol2d"', n, 1, C.byref(v)))
    single = Env(lib, 'env = "vtol2d"')
    od, ad = single.od, single.ad
    obs = doubles(n * od)
    ok(lib, lib.flyonic_vec_env_reset(v, C.byref(C.c_uint64(seed)), obs, n * od))
    assert list(obs[:od]) == single.reset(seed)
    assert list(obs[od : 2 * od]) != list(obs[:od]), "env 1 draws another course"
    actions, rewards = doubles(n * ad), doubles(n)
    term, trunc = (C.c_uint8 * n)(), (C.c_uint8 * n)()
    for k in range(40):
        a = [0.3 + 0.01 * (k % 5), 0.35]
        actions[:] = a * n
        ok(lib, lib.flyonic_vec_env_step(v, actions, n * ad, obs, n * od, rewards, term, trunc, n))
        s_obs, s_r, s_term, s_trunc = single.step(a)
        assert (rewards[0], bool(term[0]), bool(trunc[0])) == (s_r, s_term, s_trunc)
        if s_term or s_trunc:
            break  # the vector env has reset env 0 already; the single env would need a reset
        assert list(obs[:od]) == s_obs
    ok(lib, lib.flyonic_vec_env_free(v))
    single.close()


def test_errors_are_status_codes_with_messages(lib):
    h = C.c_void_p(1)
    assert lib.flyonic_env_create(b'env = "vtol2d"\nr_tol = -1.0', C.byref(h)) == ERR_INVALID
    assert "r_tol" in lib.flyonic_last_error_message().decode()
    assert h.value is None, "*out is NULL after a failure"
    assert lib.flyonic_env_create(None, C.byref(h)) == ERR_NULL
    assert lib.flyonic_policy_load(b"no/such/file.safetensors", 1, C.byref(h)) == ERR_IO
    assert "no/such/file.safetensors" in lib.flyonic_last_error_message().decode()
    env = Env(lib, 'env = "quadrotor3d"')
    env.reset(1)
    short = doubles(3)
    assert lib.flyonic_env_step(env.h, short, 3, env.obs, env.od, None, None, None) == ERR_INVALID
    assert "action length" in lib.flyonic_last_error_message().decode()
    env.close()
    assert lib.flyonic_env_free(None) == 0
