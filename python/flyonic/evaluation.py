"""The paper's evaluation protocol, for a trained policy or any Python callable.

``flyonic.evaluate`` flies a fixed, seeded test set of episodes in the Rust vector env and returns
the metrics of ``flyonic eval --json`` (success rate, average velocity and completion times of the
successful flights, mean return). See docs/python.md and docs/training.md.
"""

from __future__ import annotations

from typing import Any, Callable, Dict, Optional, Union

from . import _native
from .controller import PidController
from .policy import Policy


def evaluate(
    policy: Union[Policy, Callable[[Any], Any]],
    env: Any = None,
    episodes: Optional[int] = None,
    seed: Optional[int] = None,
    deterministic: bool = False,
    threads: Optional[int] = None,
    num_envs: Optional[int] = None,
    strict_actions: bool = True,
    normalize_actions: bool = False,
) -> Dict[str, Any]:
    """Evaluate ``policy`` on ``episodes`` test episodes; returns the dict of ``flyonic eval --json``.

    ``policy``: a :class:`flyonic.Policy` (flown by the Rust forward pass exactly as ``flyonic eval``
    does), a :class:`flyonic.PidController` (as ``flyonic eval --controller NAME``, one fresh
    controller per env) or a callable taking a float64 array of observations of shape ``(num_envs, obs_dim)`` and
    returning actions of shape ``(num_envs, action_dim)``; it is called once per vector step. Its
    actions follow the env's rule: with ``strict_actions`` (default) an action outside the action
    space (in its own precision) is a ``ValueError`` naming ``actions[i][j]``, without it goes to the
    env unchanged; ``normalize_actions=True`` takes them in [-1, 1] (as an env made with it).

    ``env``: ``None`` (a Policy's own training env), a kind (``"quadrotor3d"``, ``"vtol2d"``,
    ``"office"``, ``"point_mass"``; a Policy's trained phase and observation layout,
    ``final_lookahead``, ``lookahead_targets`` and ``velocity_frame``, are kept), or an env config: a dict,
    TOML text or a path to a TOML file with the keys of a config's ``[env]`` table; without the
    ``env`` key it is the Policy's kind (for a callable ``"quadrotor3d"``), as ``flyonic.make(kind,
    config)`` takes the kind apart from the config.

    Defaults come from a Policy's training config (``eval.episodes``, ``eval.seed``,
    ``ppo.num_envs``, ``threads``) and, for a callable, from the built-in 3D slow config
    (200 episodes, seed 1000003, 8 envs). ``deterministic`` flies a Policy's mean action (a
    callable decides for itself). The courses flown depend on ``seed`` and ``num_envs`` only.

    Returns ``{"episodes", "success_rate", "avg_velocity", "avg_completion_time",
    "best_completion_time", "mean_return"}``; values without a successful episode are ``None``.
    Also ``"end_reasons"``, the count of episodes per end reason (``{"success": 198, "off_path": 2}``).
    On the flight envs (quadrotor3d, office) also ``"optimality_gap"``: ``{"mean", "min", "reference",
    "gap"}``, each success's completion time over the point-mass reference of its course (the
    fastest point-mass plan ``flyonic plan``'s local search finds, not a proven bound; docs/planning.md),
    the lists with one entry per episode (``None`` for failures); absent when the env randomises
    the vehicle.
    """
    actor = policy._native if isinstance(policy, (Policy, PidController)) else policy
    return _native.evaluate(
        actor, env, episodes, seed, bool(deterministic), threads, num_envs, bool(strict_actions), bool(normalize_actions)
    )
