"""Types of the extension module `cqlarm._cqlarm` (python/src/lib.rs): the Rust core seen from
Python. The package's modules put gymnasium's face on it; use those."""

from collections.abc import Callable

import numpy as np
import numpy.typing as npt

OBS: int
TASKS: list[str]
ANGLE_BOUND: float
SPEED_BOUND: float
VERSION: str

class VecEnv:
    def __init__(
        self,
        num_envs: int,
        task: int | None = None,
        weights: list[float] | None = None,
        autoreset: str = "NextStep",
        sensor_noise: float | None = None,
        world: str | None = None,
        sets: list[str] = ...,
        threads: int | None = None,
        experiment_json: str | None = None,
        frame_size: tuple[int, int] = (256, 256),
    ) -> None: ...
    @property
    def num_envs(self) -> int: ...
    @property
    def experiment_json(self) -> str: ...
    @property
    def actions(self) -> list[float]: ...
    def reset(
        self,
        seeds: npt.NDArray[np.uint64] | None = None,
        mask: npt.NDArray[np.bool_] | None = None,
        held_out_start: int | None = None,
    ) -> None: ...
    def step(self, actions: npt.NDArray[np.int64]) -> None: ...
    def set_task(
        self,
        mask: npt.NDArray[np.bool_] | None = None,
        task: npt.NDArray[np.uint8] | None = None,
        weights: list[float] | None = None,
    ) -> None: ...
    def states(self) -> npt.NDArray[np.float32]: ...
    def render(self, env_ids: list[int]) -> npt.NDArray[np.uint8]: ...
    def buffers(self) -> dict[str, npt.NDArray[np.generic]]: ...
    def get_state(self) -> bytes: ...
    def set_state(self, state: bytes) -> None: ...

class Learner:
    def __init__(self, run_dir: str, seed: int = 0) -> None: ...
    def act(self, obs: npt.NDArray[np.float32], explore: bool = False) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.int64]]: ...
    @property
    def experiment_json(self) -> str: ...
    @property
    def tasks(self) -> list[str]: ...
    @property
    def cycles_done(self) -> int: ...
    @property
    def seed(self) -> int: ...
    @property
    def beta(self) -> float: ...

def simulate(case_json: str, precision: str = "f64") -> list[str]: ...
def sweep(
    out: str,
    presets: list[str],
    plan: str | None,
    seeds: int,
    first_seed: int,
    scale: str,
    sets: list[str],
    resume: bool,
    checkpoint_every: int,
    progress: Callable[[int, int, float, float], object] | None,
    threads: int | None,
    shard: str | None,
) -> str: ...
def report(dirs: list[str], out: str) -> list[str]: ...
def task_index(name: str) -> int: ...
