"""flyonic: the Flyonic drone simulator and its PPO training, in Rust, for Python.

Gymnasium environments (``flyonic/Quadrotor3d-v0``, ``flyonic/Vtol2d-v0``, ``flyonic/Office-v0``,
``flyonic/Vtol3d-v0``, registered on import), a native vector environment, trained policies, the paper's evaluation
protocol and training. Everything runs in the Rust library; see docs/python.md.
"""

from ._native import __version__

# Environments and registration (flyonic/envs.py, flyonic/vector.py, flyonic/render.py)
from .envs import ENV_IDS, RECIPES, FlyonicEnv, make, make_vec, register_envs
from .vector import VectorEnv

register_envs()

# Policies, evaluation and training (flyonic/policy.py, flyonic/evaluation.py, flyonic/training.py)
from .policy import Policy
from .evaluation import evaluate
from .training import load_config, train
from .controller import PidController
from ._native import Transition
from . import errors
from .errors import FlyonicError

# flyonic.sb3 (a Stable-Baselines3 VecEnv) is imported on its own: `import flyonic.sb3`.

__all__ = ["__version__", "ENV_IDS", "RECIPES", "FlyonicEnv", "VectorEnv", "make", "make_vec", "Policy", "evaluate", "load_config", "train", "PidController", "Transition", "errors", "FlyonicError"]

