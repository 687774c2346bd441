"""Flyonic's cascaded Crazyflie PID as a policy: ``flyonic.PidController("pid-tuned")``.

The controller is the Rust port (``flyonic::control``, docs/controller.md): position PID,
body-frame velocity PID, attitude PID on ZYX Euler angles, rate PID, legacy motor mixing, with one
of the named gain sets. ``act(obs)`` gives the env action (PWM / 22000) for one quadrotor
observation and keeps the controller state between calls (``reset()`` at each new episode);
``flyonic.evaluate(PidController(...), "office")`` flies it by the paper's protocol exactly as
``flyonic eval --controller NAME`` does, with one fresh controller per env.
"""

from __future__ import annotations

import numpy as np

from ._native import NativePid

PRESETS = ("pid", "pid-tuned", "pid-notebook")


class PidController:
    """One PID preset: ``"pid"`` (upstream Flyonic's gains), ``"pid-tuned"`` (gains searched here
    for speed on the office track) or ``"pid-notebook"``; ``dt`` is the env's step, 0.025 s."""

    def __init__(self, preset: str = "pid-tuned", dt: float = 0.025):
        self._native = NativePid(str(preset), float(dt))

    @property
    def name(self) -> str:
        return self._native.name

    def reset(self) -> None:
        """Zero the controller state (integrals, previous errors) for a new episode."""
        self._native.reset()

    def act(self, obs) -> np.ndarray:
        """The action (4 values, PWM / 22000) for one 21-value quadrotor observation.

        These are the cascade's raw commands, as ``flyonic fly --controller`` applies them: they
        may leave the action space (the env clamps the PWM to [0, 65535]). Step an env made with
        ``strict_actions=False``, or clip to ``env.action_space`` (the same PWM results)."""
        return self._native.act(np.ascontiguousarray(obs, dtype=np.float64))

    __call__ = act

    def __repr__(self) -> str:
        return f"PidController({self.name!r})"
