"""`evaluate`: any policy scored on `cqlarm eval`'s held-out starts, as `cqlarm eval` scores a
trained learner — the benchmark's one score for an outside learner (docs/benchmark.md).

    score = cqlarm.evaluate(lambda obs: my_policy(obs), "C1", experiment=learner.experiment)

Trial i runs from eval's held-out start i of the task, with eval's sensor noise, until it
ends (a collision, the final arrival, or the step limit); the score is the share of the
trials that succeed. Stepping, payoffs and ends are the Rust core's (`ArmVectorEnv`); this
loop only feeds the policy and counts.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import numpy.typing as npt

from . import _args
from .vector import ArmVectorEnv

Policy = Callable[[np.ndarray], Any]
"""A policy: observations (n, 22) float32 → actions (n, 2) of joint action indices (or a tuple
whose first element they are, as `Learner.act` returns)."""


def evaluate(policy: Policy, task: str, *, experiment: dict[str, Any] | None = None, starts: int | None = None) -> float:
    """The share of `starts` trials from eval's held-out starts 0..starts−1 of `task` that
    `policy` completes: for a `cqlarm.Learner`'s greedy `act`, exactly `cqlarm eval`'s
    `greedy_success[task]` at the same number of starts. `experiment`: the arm, world,
    rewards, limits and noise (default the baseline's; a manifest's `experiment`, or
    `Learner.experiment`); `starts`: default the experiment's `eval_starts` (500)."""
    if not callable(policy):
        raise TypeError(f"policy must be callable, got {policy!r}")
    if starts is None:
        starts = int((experiment or {}).get("eval_starts", 500))
    n = _args.integer("starts", starts, 1, 2**20, "2**20")
    envs = ArmVectorEnv(n, task=task, experiment=experiment, copy=True)
    try:
        obs, _ = envs.reset(options={"held_out_start": 0})
        done = np.zeros(n, dtype=bool)
        success = np.zeros(n, dtype=bool)
        while not done.all():
            actions = policy(obs)
            if isinstance(actions, tuple):
                actions = actions[0]
            obs, _, terminated, truncated, info = envs.step(_actions(actions, n))
            ends = (terminated | truncated) & ~done
            success[ends] = info["success"][ends]
            done |= ends
    finally:
        envs.close()
    return float(success.sum()) / n


def _actions(actions: Any, n: int) -> npt.NDArray[np.int64]:
    a = np.asarray(actions)
    if a.shape != (n, 2) or a.dtype.kind not in "iu":
        raise ValueError(f"the policy must return integer actions of shape ({n}, 2), got {a.dtype} {a.shape}")
    return a.astype(np.int64, copy=False)
