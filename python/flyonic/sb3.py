"""A Stable-Baselines3 ``VecEnv`` over the native vector env (``flyonic.VectorEnv``).

``FlyonicVecEnv`` is pure Python over ``flyonic.VectorEnv`` in same-step autoreset mode, which is
SB3's convention: ``reset()`` returns only the observations, ``step_async``/``step_wait`` return
``(obs, rewards, dones, infos)`` with ``dones = terminated | truncated``, the ending step already
returns the next episode's first observation and ``infos[i]`` carries ``"terminal_observation"``
and ``"TimeLimit.truncated"`` (plus ``"is_success"``, ``"end_reason"`` and ``"summary"``) for the
envs whose episode ended. See docs/python.md, "Stable-Baselines3".

SB3 is optional (``pip install ./python[sb3]``): where it is installed, ``FlyonicVecEnv`` subclasses
its ``stable_baselines3.common.vec_env.VecEnv`` (so ``isinstance`` checks, ``VecNormalize``,
``VecMonitor``, ``VecFrameStack`` and the algorithms take it); without it, a minimal base with the
same public method set stands in, and the module imports without SB3 or PyTorch.
"""

from __future__ import annotations

from typing import Any, List, Optional, Sequence

import numpy as np

from .vector import AutoresetMode, VectorEnv

try:
    from stable_baselines3.common.vec_env.base_vec_env import VecEnv as _Base

    HAVE_SB3 = True
except ImportError:  # SB3 (and PyTorch) not installed: the same method set, without SB3
    HAVE_SB3 = False

    class _Base:  # type: ignore[no-redef]
        """The part of SB3's ``VecEnv`` that ``FlyonicVecEnv`` does not override (SB3 2.x, as of 2.9)."""

        def __init__(self, num_envs: int, observation_space, action_space):
            self.num_envs = num_envs
            self.observation_space = observation_space
            self.action_space = action_space
            self.reset_infos: List[dict] = [{} for _ in range(num_envs)]
            self.render_mode = self.get_attr("render_mode")[0]
            self.metadata = {"render_modes": [] if self.render_mode is None else ["rgb_array"]}

        def step(self, actions: np.ndarray):
            """Step the environments with ``actions``: ``step_async`` then ``step_wait``."""
            self.step_async(actions)
            return self.step_wait()

        def has_attr(self, attr_name: str) -> bool:
            """Whether ``get_attr(attr_name)`` answers."""
            try:
                self.get_attr(attr_name)
                return True
            except AttributeError:
                return False

        @property
        def unwrapped(self):
            return self

        def getattr_depth_check(self, name: str, already_found: bool) -> Optional[str]:
            if hasattr(self, name) and already_found:
                return f"{type(self).__module__}.{type(self).__name__}"
            return None


#: The per-env attributes ``get_attr`` answers (the same for every env: they share one config).
ATTRIBUTES = ("render_mode", "observation_space", "action_space", "metadata", "kind", "observation_names",
              "action_names")


class FlyonicVecEnv(_Base):
    """``num_envs`` flyonic envs of ``kind`` as an SB3 ``VecEnv``, stepped by the Rust vector env.

    ``threads``, ``config``, ``recipe``, ``strict_actions`` and ``render_mode`` as for
    ``flyonic.VectorEnv``; ``normalize_actions=True`` takes actions in [-1, 1] and
    ``dtype=numpy.float32`` makes the spaces and observations float32 (what SB3's algorithms expect;
    ``learner=True`` sets both). Rewards are float32 and ``dones`` bool, as in SB3's
    ``DummyVecEnv``. ``seed(s)`` applies to the next ``reset()``: env i then flies stream i of
    ``s`` (``FlyonicEnv.reset(seed=s, options={"stream": i})``), and later episodes continue the
    streams. ``render()`` draws env ``render_env``.
    """

    def __init__(
        self,
        kind: str = "quadrotor3d",
        num_envs: int = 1,
        threads: int = 1,
        config: Any = None,
        recipe: Optional[str] = None,
        strict_actions: bool = True,
        normalize_actions: bool = False,
        dtype: Any = np.float64,
        learner: bool = False,
        render_mode: Optional[str] = None,
        render_env: int = 0,
    ):
        self.venv = VectorEnv(
            kind, num_envs, threads=threads, config=config, recipe=recipe,
            autoreset_mode=AutoresetMode.SAME_STEP if AutoresetMode is not None else "same_step",
            strict_actions=strict_actions, normalize_actions=normalize_actions or learner,
            dtype=np.float32 if learner else dtype, step_info=False, copy=True, render_mode=render_mode,
            render_env=render_env,
        )
        self._seed: Optional[int] = None
        self._actions: Optional[np.ndarray] = None
        super().__init__(self.venv.num_envs, self.venv.single_observation_space, self.venv.single_action_space)

    # -- SB3's VecEnv methods -------------------------------------------------------------------

    def reset(self) -> np.ndarray:
        """Reset every env (with the seed of ``seed()`` if one was set since the last reset) and
        return the observations, shape ``(num_envs, obs_dim)``."""
        obs, _ = self.venv.reset(seed=self._seed)
        self._seed = None
        self.reset_infos = [{} for _ in range(self.num_envs)]
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        """Remember ``actions`` (shape ``(num_envs, action_dim)``) for ``step_wait``."""
        self._actions = actions

    def step_wait(self):
        """Step every env with the actions of ``step_async``: ``(obs, rewards, dones, infos)``."""
        if self._actions is None:
            raise RuntimeError("step_wait() without step_async(actions)")
        actions, self._actions = self._actions, None
        obs, rewards, terminated, truncated, info = self.venv.step(actions)
        dones = terminated | truncated
        infos: List[dict] = [{} for _ in range(self.num_envs)]
        if dones.any():
            final, summary = info["final_obs"], info["summary"]
            for i in np.flatnonzero(dones):
                infos[i] = {
                    "terminal_observation": final[i].astype(self.observation_space.dtype),
                    "TimeLimit.truncated": bool(truncated[i] and not terminated[i]),
                    "is_success": bool(summary["success"][i]),
                    "end_reason": str(summary["end_reason"][i]),
                    "summary": {k: v[i].item() for k, v in summary.items() if not k.startswith("_")},
                }
        return obs, rewards.astype(np.float32), dones, infos

    def close(self) -> None:
        """Nothing to release (the Rust vector env is freed with this object)."""

    def seed(self, seed: Optional[int] = None) -> Sequence[Optional[int]]:
        """Seed the next ``reset()``: env i flies stream i of ``seed`` (a random seed for ``None``,
        as SB3 draws one). Returns the seed of each env (all the same: they differ by stream)."""
        if seed is None:
            seed = int(np.random.randint(0, np.iinfo(np.uint32).max, dtype=np.uint32))
        self._seed = int(seed)
        return [self._seed] * self.num_envs

    def set_options(self, options: Optional[Any] = None) -> None:
        """The native vector env takes no reset options: only ``None`` or empty ones."""
        if options and any(options if isinstance(options, (list, tuple)) else [options]):
            raise ValueError(f"invalid options = {options!r}: the flyonic vector env takes no reset options")

    def get_attr(self, attr_name: str, indices: Any = None) -> List[Any]:
        """``attr_name`` of each selected env: one of ``ATTRIBUTES`` (the same for all envs)."""
        if attr_name not in ATTRIBUTES:
            raise AttributeError(
                f"invalid attr_name = {attr_name!r}: the envs of a flyonic vector env have {list(ATTRIBUTES)}"
            )
        value = getattr(self.venv, {"observation_space": "single_observation_space",
                                    "action_space": "single_action_space"}.get(attr_name, attr_name))
        return [value for _ in self._indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        """Refused: the envs share one config in the Rust vector env; make a new one to change it."""
        raise AttributeError(
            f"cannot set {attr_name!r}: the envs of a flyonic vector env share one config (make a new FlyonicVecEnv)"
        )

    def env_method(self, method_name: str, *method_args, indices: Any = None, **method_kwargs) -> List[Any]:
        """``"render"`` of each selected env (a frame for ``render_env``, ``None`` for the others);
        the envs have no other methods to call one by one (they are stepped together in Rust)."""
        if method_name != "render":
            raise AttributeError(
                f"invalid method_name = {method_name!r}: the envs of a flyonic vector env are stepped together "
                "in Rust; only 'render' can be called (it draws env render_env)"
            )
        return [self.render() if i == self.venv.render_env else None for i in self._indices(indices)]

    def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> List[bool]:
        """No env is wrapped (there are no per-env Gymnasium objects)."""
        return [False for _ in self._indices(indices)]

    def get_images(self) -> Sequence[Optional[np.ndarray]]:
        """The frame of env ``render_env`` at its index, ``None`` for the others."""
        return self.env_method("render")

    def render(self, mode: Optional[str] = None) -> Optional[np.ndarray]:
        """The RGB frame of env ``render_env`` (``render_mode="rgb_array"``)."""
        if mode not in (None, "rgb_array"):
            raise ValueError(f"invalid mode = {mode!r}: flyonic renders 'rgb_array' frames only")
        return self.venv.render()

    # -- helpers --------------------------------------------------------------------------------

    def _indices(self, indices: Any) -> Sequence[int]:
        if indices is None:
            return range(self.num_envs)
        if isinstance(indices, (int, np.integer)):
            indices = [indices]
        for i in indices:
            if not 0 <= int(i) < self.num_envs:
                raise IndexError(f"invalid env index {i}: must be in 0..{self.num_envs - 1}")
        return [int(i) for i in indices]
