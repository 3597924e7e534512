"""cqlarm from Python: the batched two-link arm and its tasks as a gymnasium VectorEnv,
sweeps, and a run's or a sweep's results as pandas and numpy.

    import cqlarm, gymnasium as gym
    envs = cqlarm.ArmVectorEnv(1024, task="C1")           # or gym.make_vec("cqlarm/Arm-v0", ...)
    env = gym.make("cqlarm/Arm-v0", task="C1")            # one arm
    cqlarm.sweep(out="runs/nb", presets=["baseline"], seeds=4)
    res = cqlarm.load("runs/nb")                          # summary, runs' metrics, report arrays

Everything that moves, pays or ends a trial is the Rust core's (`cqlarm::env`, the code
training runs); this package converts and adapts.
"""

import gymnasium as _gym

from . import _cqlarm
from .results import load
from .runner import sweep
from .vector import ArmVectorEnv, TASKS, EVENTS
from .env import ArmEnv

__version__ = _cqlarm.VERSION
__all__ = ["ArmVectorEnv", "ArmEnv", "TASKS", "EVENTS", "load", "sweep", "report", "simulate"]


def simulate(case, precision="f64"):
    """`cqlarm simulate` on a case (a dict or a JSON string): a list of dicts, one per control
    period, period 0 the initial state (the same code as the command)."""
    import json

    text = case if isinstance(case, str) else json.dumps(case)
    return [json.loads(line) for line in _cqlarm.simulate(text, precision)]


def report(dirs, out=None):
    """`cqlarm report` over run and sweep directories (one or a list), into `out` (default
    `<first dir>/report`); returns `cqlarm.load(out)`."""
    from pathlib import Path

    dirs = [dirs] if isinstance(dirs, (str, Path)) else list(dirs)
    out = Path(out) if out is not None else Path(dirs[0]) / "report"
    _cqlarm.report([str(d) for d in dirs], str(out))
    return load(out)


if "cqlarm/Arm-v0" not in _gym.registry:
    _gym.register(
        id="cqlarm/Arm-v0",
        entry_point="cqlarm.env:ArmEnv",
        vector_entry_point="cqlarm.vector:ArmVectorEnv",
    )
