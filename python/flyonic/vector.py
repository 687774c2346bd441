"""The native vector environment: ``gymnasium.vector.VectorEnv`` on the Rust ``VecEnv``.

One ``step`` call validates the (N, action_dim) actions, releases the GIL and steps all N envs in
Rust (on up to ``threads`` threads), which write observations, rewards and flags into numpy
arrays; ``info`` entries are numpy arrays with Gymnasium's ``_name`` masks. See docs/python.md.
"""

from __future__ import annotations

from typing import Any, Optional

import gymnasium as gym
import numpy as np
from gymnasium.vector.utils import batch_space

from . import _native
from .envs import (
    check_dtype, check_seed, config_argument, kind_of, metadata_of, recipe_config, reduce_env, spaces_of,
)

try:  # Gymnasium >= 1.1
    from gymnasium.vector import AutoresetMode

    _MODES = {AutoresetMode.NEXT_STEP: "next_step", AutoresetMode.SAME_STEP: "same_step"}
except ImportError:  # pragma: no cover - Gymnasium 1.0 has no enum, only next-step autoreset
    AutoresetMode = None
    _MODES = {}


def _mode_name(mode: Any) -> str:
    if mode in _MODES:
        return _MODES[mode]
    if isinstance(mode, str) and mode in ("next_step", "same_step", "NextStep", "SameStep"):
        return {"NextStep": "next_step", "SameStep": "same_step"}.get(mode, mode)
    raise ValueError(f"invalid autoreset_mode = {mode!r}: must be AutoresetMode.NEXT_STEP or AutoresetMode.SAME_STEP")


class VectorEnv(gym.vector.VectorEnv):
    """``num_envs`` flyonic envs of ``kind`` (a kind name or Gymnasium id), stepped together.

    ``threads``: at most one thread per 64 envs is used. ``autoreset_mode``: Gymnasium's
    ``NEXT_STEP`` (default: the step after an episode ends resets that env, ignoring its action,
    with reward 0) or ``SAME_STEP`` (the ending step returns the next episode's first observation,
    the final one in ``info["final_obs"]``, its info in ``info["final_info"]``). Every ended
    episode's summary is in ``info["summary"]``. ``step_info=False`` leaves the per-step arrays
    out of ``info`` (faster for small N). ``copy=False`` returns the internal buffers, which the
    next call overwrites. ``reset(seed=s)`` restarts env i at ``env_rng(s, i)``: env i then flies
    what ``FlyonicEnv.reset(seed=s, options={"stream": i})`` flies.

    ``normalize_actions``, ``dtype`` and ``recipe`` as for ``FlyonicEnv``. ``render_mode="rgb_array"``
    renders env ``render_env`` (its course and the path it flew in its current episode).
    """

    def __init__(
        self,
        kind: str = "quadrotor3d",
        num_envs: int = 1,
        threads: int = 1,
        config: Any = None,
        autoreset_mode: Any = "next_step",
        strict_actions: bool = True,
        step_info: bool = True,
        copy: bool = True,
        render_mode: Optional[str] = None,
        normalize_actions: bool = False,
        dtype: Any = np.float64,
        recipe: Optional[str] = None,
        render_env: int = 0,
    ):
        self._init = dict(
            kind=kind, num_envs=num_envs, threads=threads, autoreset_mode=autoreset_mode,
            strict_actions=strict_actions, step_info=step_info, copy=copy, render_mode=render_mode,
            normalize_actions=normalize_actions, dtype=dtype, render_env=render_env,
        )
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"invalid render_mode = {render_mode!r}: must be None or 'rgb_array'")
        for name, value in (("num_envs", num_envs), ("threads", threads)):
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
                raise ValueError(f"invalid {name} = {value!r}: must be an int >= 1")
        if isinstance(render_env, bool) or not isinstance(render_env, (int, np.integer)) or not 0 <= render_env < num_envs:
            raise ValueError(f"invalid render_env = {render_env!r}: must be an int in 0..{int(num_envs) - 1}")
        mode = _mode_name(autoreset_mode)
        self._dtype = check_dtype(dtype)
        cfg, origin = config_argument(recipe_config(recipe, config))
        self._env = _native.VecEnv(
            kind_of(kind), int(num_envs), int(threads), cfg, origin, mode, bool(strict_actions), bool(step_info),
            bool(normalize_actions),
        )
        spec = self._env.spec()
        self.num_envs = int(num_envs)
        self.threads = self._env.threads
        self.kind = spec["kind"]
        self.single_observation_space, self.single_action_space, declared = spaces_of(spec, self._dtype)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_names = tuple(spec["observation_names"])
        self.action_names = tuple(spec["action_names"])
        self.metadata = metadata_of(spec, declared)
        self.metadata["autoreset_mode"] = _mode_enum(mode)
        self.render_mode = render_mode
        self.render_env = int(render_env)
        self._r_tol = spec["r_tol"]
        self._next_step = mode == "next_step"
        self._trail: Optional[list] = None  # positions of env render_env in its current episode
        self._restart = False  # next-step mode: env render_env's episode ended, the next step resets it
        self.copy = copy

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        if isinstance(seed, (list, tuple)):
            raise ValueError(
                "invalid seed = a list: pass one int s (env i then draws from stream i of s) or None"
            )
        seed = check_seed(seed)
        if options:
            raise ValueError(f"invalid options = {options!r}: the flyonic vector env takes no reset options")
        super().reset(seed=seed)
        obs, info = self._env.reset(seed)
        if self.render_mode is not None:
            self._trail, self._restart = [self._env.position(self.render_env)], False
        return self._out(obs), info

    def step(self, actions):
        obs, rewards, terminated, truncated, info = self._env.step(actions)
        if self.render_mode is not None:
            i, pos = self.render_env, self._env.position(self.render_env)
            ended = bool(terminated[i] or truncated[i])
            if self._restart or (ended and not self._next_step):  # a new episode starts at pos
                self._trail = [pos]
            else:
                self._trail.append(pos)
            self._restart = ended and self._next_step
        if self.copy:
            return self._out(obs), rewards.copy(), terminated.copy(), truncated.copy(), info
        return self._out(obs), rewards, terminated, truncated, info

    def _out(self, obs: np.ndarray) -> np.ndarray:
        """Observations as returned: of ``dtype``, a copy with ``copy``."""
        if self._dtype is not np.float64:
            return obs.astype(self._dtype)
        return obs.copy() if self.copy else obs

    def render(self):
        """The RGB frame (H × W × 3, uint8) of env ``render_env``: its course, the path it flew in
        its current episode and the vehicle (as ``FlyonicEnv.render``)."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode: make the env with render_mode='rgb_array'")
            return None
        from .render import course_frame

        i = self.render_env
        return course_frame(self._env.course(i), self._trail or [self._env.position(i)], self._r_tol, self.kind)

    def __reduce__(self):
        return reduce_env(self)


def _mode_enum(mode: str):
    if AutoresetMode is None:
        return mode
    return AutoresetMode.NEXT_STEP if mode == "next_step" else AutoresetMode.SAME_STEP
