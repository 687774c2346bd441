"""Gymnasium environments on the Rust flyonic environments (docs/python.md).

``FlyonicEnv`` is a thin ``gymnasium.Env`` over ``flyonic._native.Env``: configs, dynamics,
courses, rewards, termination and ``info`` all come from the Rust library.
"""

from __future__ import annotations

import os
from typing import Any, Optional, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from . import _native

#: Gymnasium id → flyonic env kind (the ``env`` key of the ``[env]`` table).
ENV_IDS = {
    "flyonic/Quadrotor3d-v0": "quadrotor3d",
    "flyonic/Vtol2d-v0": "vtol2d",
    "flyonic/Office-v0": "office",
    "flyonic/Vtol3d-v0": "vtol3d",
}
#: Env kind → Gymnasium id.
KIND_IDS = {kind: env_id for env_id, kind in ENV_IDS.items()}

_RESET_OPTIONS = ("stream", "waypoints")
_MAX_SEED = 2**64 - 1
#: The training recipes whose env ``recipe=`` names (the run configs ``flyonic train`` has built in).
RECIPES = {"quickstart": _native.QUICKSTART_CONFIG}


def recipe_config(recipe: Optional[str], config: Any) -> Any:
    """``config`` for an env made with ``recipe`` (``None``: ``config`` as given).

    ``recipe="quickstart"``: the env that the built-in quick recipe (``configs/recipes/quickstart.toml``,
    ``flyonic train`` without a CONFIG) trains and evaluates on, as passing that whole run config as
    ``config`` gives. To change it, pass the run config with the changes as ``config`` instead.
    """
    if recipe is None:
        return config
    if recipe not in RECIPES:
        raise ValueError(f"invalid recipe = {recipe!r}: must be None or one of {sorted(RECIPES)}")
    if config is not None:
        raise ValueError(
            f"invalid config with recipe = {recipe!r}: pass one of them (for a changed recipe, pass the run "
            f"config with the changes as config: cfg = flyonic.load_config(flyonic.RECIPES[{recipe!r}]); "
            "cfg['env'][...] = ...; config=cfg)"
        )
    return RECIPES[recipe]


def check_dtype(dtype: Any) -> type:
    """``dtype`` of the observation and action spaces: float64 (faithful, default) or float32."""
    try:
        d = np.dtype(dtype)
    except TypeError:
        d = None
    if d not in (np.dtype(np.float64), np.dtype(np.float32)):
        raise ValueError(f"invalid dtype = {dtype!r}: must be numpy.float64 or numpy.float32")
    return d.type


def config_argument(config: Any) -> tuple[Any, str]:
    """``config`` for the native layer and the name errors give it.

    ``None``, a dict, a TOML text, or a path (``os.PathLike``, or a one-line string without ``=``)
    of a TOML file with the keys of the ``[env]`` table (a whole run config is read too). A file is
    read as the CLI reads one: a regular file of at most 4 MiB, else ``OSError``.
    """
    if config is None or isinstance(config, dict):
        return config, "config"
    if isinstance(config, os.PathLike) or (isinstance(config, str) and config and "\n" not in config and "=" not in config):
        path = os.fspath(config)
        return _native.read_config_text(path), path
    if isinstance(config, str):
        return config, "config"
    raise ValueError(
        f"invalid config = {type(config).__name__}: must be None, a dict, a TOML text or the path of a TOML file"
    )


def check_seed(seed: Any) -> Optional[int]:
    """``seed`` as flyonic takes it: ``None`` or an int in 0..=2**64-1."""
    if seed is None:
        return None
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)) or not 0 <= int(seed) <= _MAX_SEED:
        raise ValueError(f"invalid seed = {seed!r}: must be None or an int in 0..={_MAX_SEED}")
    return int(seed)


def spaces_of(spec: dict, dtype: type = np.float64) -> tuple[spaces.Box, spaces.Box, spaces.Box]:
    """Observation space, action space (the effective range, or [-1, 1] with normalised actions)
    and declared action space of a native spec, the first two of ``dtype``."""
    obs = spaces.Box(spec["observation_low"].astype(dtype), spec["observation_high"].astype(dtype), dtype=dtype)
    act = spaces.Box(spec["action_low"].astype(dtype), spec["action_high"].astype(dtype), dtype=dtype)
    declared = spaces.Box(spec["declared_action_low"], spec["declared_action_high"], dtype=np.float64)
    return obs, act, declared


def metadata_of(spec: dict, declared: spaces.Box) -> dict:
    """What ``metadata`` carries beyond Gymnasium's keys: names, declared space, config."""
    return {
        "render_modes": ["rgb_array"],
        "render_fps": int(round(1.0 / spec["dt"])),
        "kind": spec["kind"],
        "phase": spec["phase"],
        "observation_names": tuple(spec["observation_names"]),
        "action_names": tuple(spec["action_names"]),
        "declared_action_space": declared,
        "normalized_actions": spec["normalized_actions"],
        "config_toml": spec["config_toml"],
    }


def restore(cls: type, init: dict, state: dict):
    """Unpickle an env of ``cls``: rebuild it from its arguments (the config as its full TOML) and
    set the native state and the Python-side fields (``__reduce__`` of the envs)."""
    env = cls(**init)
    native = state.pop("_native_state")
    if native is not None:
        env._env.set_state(native)
    env.__dict__.update(state)
    return env


def reduce_env(env) -> tuple:
    """``__reduce__`` of ``FlyonicEnv`` and ``VectorEnv``: the constructor arguments with the config
    as the env's full TOML, the native state (``get_state``) and the other Python-side fields."""
    init = dict(env._init, config=env.metadata["config_toml"], recipe=None)
    state = {k: v for k, v in env.__dict__.items() if k not in ("_env", "_init")}
    state["_native_state"] = env._env.get_state()
    return restore, (type(env), init, state)


class FlyonicEnv(gym.Env):
    """One flyonic environment: ``kind`` is ``"quadrotor3d"``, ``"vtol2d"``, ``"office"`` or ``"vtol3d"``.

    ``config``: the keys of the ``[env]`` table of the TOML configs (see ``config_argument``).
    ``action_space`` is the range that has an effect (``metadata["declared_action_space"]`` the
    original's declared one). With ``strict_actions`` (default) an action outside it is a
    ``ValueError``; without, it goes to the Rust env unchanged (which clamps it, as in Rust).
    ``reset(seed=s)`` draws courses from ``env_rng(s, 0)`` (``ChaCha8Rng::seed_from_u64(s)``), as
    ``flyonic fly --seed s``; ``options={"stream": i}`` picks stream ``i`` (env ``i`` of a vector
    env), ``options={"waypoints": array}`` flies the given (N + 1) × 3 course.

    For learners: ``normalize_actions=True`` takes actions in [-1, 1] (mapped linearly onto the
    action space, -1 → low, +1 → high), ``dtype=numpy.float32`` makes both spaces and the
    observations float32. ``recipe="quickstart"`` is the env of the quick training recipe (see
    ``recipe_config``). Envs pickle and deep-copy (rebuilt from the config and the native state).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 40}

    def __init__(
        self,
        kind: str = "quadrotor3d",
        config: Any = None,
        render_mode: Optional[str] = None,
        strict_actions: bool = True,
        normalize_actions: bool = False,
        dtype: Any = np.float64,
        recipe: Optional[str] = None,
    ):
        self._init = dict(
            kind=kind, render_mode=render_mode, strict_actions=strict_actions,
            normalize_actions=normalize_actions, dtype=dtype,
        )
        self._dtype = check_dtype(dtype)
        cfg, origin = config_argument(recipe_config(recipe, config))
        self._env = _native.Env(kind, cfg, origin, bool(strict_actions), bool(normalize_actions))
        spec = self._env.spec()
        self.kind = spec["kind"]
        self.observation_space, self.action_space, self.declared_action_space = spaces_of(spec, self._dtype)
        self.observation_names = tuple(spec["observation_names"])
        self.action_names = tuple(spec["action_names"])
        self.metadata = metadata_of(spec, self.declared_action_space)
        self._r_tol = spec["r_tol"]
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"invalid render_mode = {render_mode!r}: must be None or 'rgb_array'")
        self.render_mode = render_mode
        self._trail: Optional[list] = None

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        seed = check_seed(seed)
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = sorted(set(options) - set(_RESET_OPTIONS))
        if unknown:
            raise ValueError(f"invalid reset option(s) {unknown}: the options are {list(_RESET_OPTIONS)}")
        stream = check_seed(options.get("stream", 0))
        waypoints = options.get("waypoints")
        if waypoints is not None:
            waypoints = np.ascontiguousarray(waypoints, dtype=np.float64)
            if waypoints.ndim != 2:
                raise ValueError(
                    f"invalid waypoints = an array of shape {waypoints.shape}: must have shape (N + 1, 3)"
                )
        obs, info = self._env.reset(seed, stream, waypoints)
        if self.render_mode is not None:
            self._trail = [self._env.position()]
        return obs.astype(self._dtype, copy=False), info

    def step(self, action) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict]:
        obs, reward, terminated, truncated, info = self._env.step(action)
        if self._trail is not None:
            self._trail.append(self._env.position())
        return obs.astype(self._dtype, copy=False), reward, terminated, truncated, info

    def render(self):
        """An RGB frame (H × W × 3, uint8) of the course, the path flown and the vehicle."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode: make the env with render_mode='rgb_array'")
            return None
        from .render import course_frame

        return course_frame(self._env.course(), self._trail or [self._env.position()], self._r_tol, self.kind)

    def __reduce__(self):
        return reduce_env(self)


def kind_of(kind_or_id: str) -> str:
    """The env kind of a kind name or Gymnasium id."""
    if kind_or_id in ENV_IDS:
        return ENV_IDS[kind_or_id]
    if kind_or_id in KIND_IDS:
        return kind_or_id
    raise ValueError(
        f"invalid env = {kind_or_id!r}: must be \"quadrotor3d\", \"vtol2d\" or \"office\" (or {', '.join(ENV_IDS)})"
    )


def make(kind: str, config: Any = None, render_mode: Optional[str] = None, **kwargs) -> gym.Env:
    """``gymnasium.make`` of the env ``kind`` (a kind name or Gymnasium id) with ``config``.

    The result has Gymnasium's standard wrappers (order enforcing, passive checker) and ``spec``;
    ``.unwrapped`` is the ``FlyonicEnv``. ``kwargs`` go to ``gymnasium.make`` / the env
    (``strict_actions``, ``normalize_actions``, ``dtype``, ``recipe``, ``max_episode_steps``, ...).
    """
    return gym.make(KIND_IDS[kind_of(kind)], config=config, render_mode=render_mode, **kwargs)


def make_vec(kind: str, num_envs: int = 1, wrappers: Any = (), **kwargs) -> gym.vector.VectorEnv:
    """The native vector env (``flyonic.VectorEnv(kind, num_envs, **kwargs)``) inside ``wrappers``.

    What ``gymnasium.make_vec(id, num_envs, vector_kwargs=..., wrappers=...)`` refuses for a
    ``vector_entry_point``: ``kwargs`` are the ``VectorEnv`` arguments (``threads``, ``config``,
    ``autoreset_mode``, ...), ``wrappers`` a sequence of vector wrappers (callables taking and
    returning a vector env, such as ``gymnasium.wrappers.vector.NormalizeObservation``), applied
    in order.
    """
    from .vector import VectorEnv

    env = VectorEnv(kind, num_envs, **kwargs)
    for w in wrappers:
        env = w(env)
    return env


def register_envs() -> None:
    """Register the three ids with Gymnasium (single and native vector entry points)."""
    for env_id, kind in ENV_IDS.items():
        if env_id in gym.registry:
            continue
        gym.register(
            id=env_id,
            entry_point="flyonic.envs:FlyonicEnv",
            vector_entry_point="flyonic.vector:VectorEnv",
            kwargs={"kind": kind},
            nondeterministic=False,
        )
