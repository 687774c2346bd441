"""Training from Python: ``flyonic.train`` runs the Rust PPO trainer (``flyonic train``)."""

from __future__ import annotations

import json
import os
from typing import Any, Callable, Dict, Optional

from . import _native


def train(
    config: Any,
    out: Optional[Any] = None,
    resume: bool = False,
    callback: Optional[Callable[[Dict[str, Any]], Any]] = None,
    steps: Optional[int] = None,
    seed: Optional[int] = None,
    threads: Optional[int] = None,
) -> Dict[str, Any]:
    """Train (or resume) a run, as ``flyonic train CONFIG --out OUT [--resume]`` does.

    ``config``: a path to a training config (``configs/*/*.toml``), TOML text, or a dict of the same
    tables (``{"env": {"env": "quadrotor3d"}, "ppo": {...}, ...}``). ``out``: the run directory
    (default ``runs/<config file name>`` for a path; required otherwise); it receives
    ``config.toml``, ``checkpoint.safetensors``, ``train.csv``, ``eval.csv`` and ``plots/``.
    ``steps``, ``seed``, ``threads`` override ``train.total_steps`` (vector steps), ``seed`` and
    ``threads``. ``resume=True`` continues the run in ``out`` from its checkpoint.

    ``callback(row)`` is called on this thread with every row appended to ``train.csv``
    (``row["kind"] == "train"``) or ``eval.csv`` (``"eval"``), as a dict of the CSV's columns;
    training waits while it runs. Training runs without the GIL.

    Ctrl-C (``KeyboardInterrupt``) or an exception raised by the callback stops the run cleanly:
    the current step finishes, a checkpoint of exactly that state is written and the exception
    is raised (resume with ``resume=True``). Messages (resume, warm start) go to the ``flyonic``
    logger. Returns a summary dict: ``out``, ``checkpoint``, ``steps``, ``updates``, ``stopped``,
    ``steps_this_run``, ``wall_s``, ``transitions_per_s`` and ``last_eval`` (the metrics of the
    last evaluation with its ``step``, or ``None``).
    """
    if out is not None:
        out = os.fspath(out)
    if isinstance(config, os.PathLike):
        config = os.fspath(config)
    return _native.train(config, out, bool(resume), callback, steps, seed, threads)


def load_config(config: Any) -> Dict[str, Any]:
    """A training config (a path, TOML text or a dict) parsed and validated, every default filled in.

    The dict can be changed and passed to :func:`train`; unset optional entries are ``None``.
    Errors are those of ``flyonic train`` (``ValueError`` naming the field and the allowed range).
    """
    if isinstance(config, os.PathLike):
        config = os.fspath(config)
    return json.loads(_native.load_config(config))
