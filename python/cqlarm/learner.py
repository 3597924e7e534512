"""`Learner`: a learner trained by `cqlarm sweep` or `cqlarm train`, as a policy.

    learner = cqlarm.Learner.load("runs/records/paper/baseline/seed-0")
    envs = cqlarm.ArmVectorEnv(40, task="C1", experiment=learner.experiment)
    obs, _ = envs.reset(options={"held_out_start": 0})   # cqlarm eval's trials 0..39
    actions, modules = learner.act(obs)

The choice is the Rust core's (`cqlarm::agent`): greedy, the gating's argmax module and its
argmax action per joint, as `cqlarm eval` chooses; with `explore=True`, the module drawn from
the gating's soft-max and the actions from P(a) ∝ exp(β q) at the checkpoint's β.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from . import _args, _cqlarm


class Learner:
    """A run directory's learner at its checkpoint (read with `cqlarm eval`'s validation)."""

    def __init__(self, core: _cqlarm.Learner, run_dir: Path):
        self._core = core
        self.run_dir = run_dir
        self.experiment: dict[str, Any] = json.loads(core.experiment_json)
        """The experiment it was trained in (a manifest's): pass it to `ArmVectorEnv(experiment=...)`
        for the learner's arm, world, rewards, limits and sensor noise."""

    @classmethod
    def load(cls, run_dir: str | os.PathLike[str], seed: int = 0) -> "Learner":
        """The learner of a run directory (one holding `manifest.json` and `checkpoint.bin`);
        `seed` seeds the draws of `act(..., explore=True)`."""
        seed = _args.integer("seed", seed, 0, 2**64, "2**64")
        return cls(_cqlarm.Learner(str(run_dir), seed), Path(run_dir))

    @property
    def tasks(self) -> tuple[str, ...]:
        """The tasks it was trained on; `act` refuses an observation of another."""
        return tuple(self._core.tasks)

    @property
    def cycles_done(self) -> int:
        return self._core.cycles_done

    @property
    def seed(self) -> int:
        """The seed it was trained with."""
        return self._core.seed

    @property
    def beta(self) -> float:
        """β of the soft-max actions: the schedule's at the checkpoint."""
        return self._core.beta

    def act(self, obs: npt.ArrayLike, explore: bool = False) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.int64]]:
        """The joint actions and the Q-module (0-based) for observations of `ArmVectorEnv` or
        `ArmEnv`: for a batch (n, OBS), an (n, 2) int64 array and an (n,) int64 array; for one
        observation (OBS,), a (2,) array and a 0-d array (`int(module)`)."""
        a = np.asarray(obs)
        if a.dtype.kind != "f":
            raise TypeError(f"obs must be float observations, got dtype {a.dtype}")
        single = a.ndim == 1
        with np.errstate(over="ignore"):  # a float64 beyond f32's range is inf, refused below
            rows = np.ascontiguousarray(a.reshape(1, -1) if single else a, dtype=np.float32)
        if rows.ndim != 2:
            raise ValueError(f"obs must have shape (n, {_cqlarm.OBS}) or ({_cqlarm.OBS},), got {a.shape}")
        actions, modules = self._core.act(rows, _args.boolean("explore", explore))
        return (actions[0], modules[0, ...]) if single else (actions, modules)

    def __repr__(self) -> str:
        e = self.experiment
        return f"Learner({str(self.run_dir)!r}: {e['variant']}, seed {self.seed}, cycle {self.cycles_done}, tasks {', '.join(self.tasks)})"
