# Type stubs of the extension module flyonic._native (python/src/*.rs). Use the Gymnasium classes
# in flyonic.envs / flyonic.vector; these are the thin Rust layer under them.
from typing import Any, Optional

import numpy as np
import numpy.typing as npt

__version__: str
QUICKSTART_CONFIG: str

def read_config_text(path: str) -> str: ...

class Env:
    def __init__(
        self,
        kind: str,
        config: Optional[Any] = None,
        origin: str = "config",
        strict_actions: bool = True,
        normalize_actions: bool = False,
    ) -> None: ...
    def spec(self) -> dict[str, Any]: ...
    def get_state(self) -> str: ...
    def set_state(self, state: str) -> None: ...
    def reset(
        self, seed: Optional[int] = None, stream: int = 0, waypoints: Optional[npt.NDArray[np.float64]] = None
    ) -> tuple[npt.NDArray[np.float64], dict[str, Any]]: ...
    def step(self, action: npt.ArrayLike) -> tuple[npt.NDArray[np.float64], float, bool, bool, dict[str, Any]]: ...
    def position(self) -> npt.NDArray[np.float64]: ...
    def course(self) -> tuple[npt.NDArray[np.float64], list[bool]]: ...

class VecEnv:
    num_envs: int
    threads: int
    def __init__(
        self,
        kind: str,
        num_envs: int,
        threads: int = 1,
        config: Optional[Any] = None,
        origin: str = "config",
        autoreset: str = "next_step",
        strict_actions: bool = True,
        step_info: bool = True,
        normalize_actions: bool = False,
    ) -> None: ...
    def spec(self) -> dict[str, Any]: ...
    def get_state(self) -> Optional[str]: ...
    def set_state(self, state: str) -> None: ...
    def position(self, i: int) -> npt.NDArray[np.float64]: ...
    def course(self, i: int) -> tuple[npt.NDArray[np.float64], list[bool]]: ...
    def reset(self, seed: Optional[int] = None) -> tuple[npt.NDArray[np.float64], dict[str, Any]]: ...
    def step(
        self, actions: npt.ArrayLike
    ) -> tuple[
        npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.bool_], npt.NDArray[np.bool_], dict[str, Any]
    ]: ...
