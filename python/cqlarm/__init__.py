"""cqlarm from Python: the batched two-link arm and its tasks as a gymnasium VectorEnv,
sweeps, and a run's or a sweep's results as pandas and numpy.

    import cqlarm, gymnasium as gym
    envs = cqlarm.ArmVectorEnv(1024, task="C1")           # or gym.make_vec("cqlarm/Arm-v0", ...)
    env = gym.make("cqlarm/Arm-v0", task="C1")            # one arm
    cqlarm.sweep(out="runs/nb", presets=["baseline"], seeds=4)
    res = cqlarm.load("runs/nb")                          # summary, runs' metrics, report arrays
    learner = cqlarm.Learner.load("runs/nb/baseline/seed-0")  # a trained learner as a policy
    cqlarm.evaluate(learner.act, "C1", experiment=learner.experiment)  # eval's score, any policy

Everything that moves, pays or ends a trial is the Rust core's (`cqlarm::env`, the code
training runs); this package converts and adapts.
"""

import gymnasium as _gym

from . import _cqlarm
from .reports import report
from .results import ReportResults, Results, RunResults, SweepResults, load
from .simulation import simulate
from .sweeps import sweep
from .vector import ArmVectorEnv, TASKS, EVENTS, LABELS
from .env import ArmEnv
from .learner import Learner
from .evaluation import evaluate

__version__ = _cqlarm.VERSION
__all__ = [
    "ArmVectorEnv",
    "ArmEnv",
    "Learner",
    "evaluate",
    "TASKS",
    "EVENTS",
    "LABELS",
    "load",
    "sweep",
    "report",
    "simulate",
    "Results",
    "RunResults",
    "SweepResults",
    "ReportResults",
]


if "cqlarm/Arm-v0" not in _gym.registry:
    _gym.register(
        id="cqlarm/Arm-v0",
        entry_point="cqlarm.env:ArmEnv",
        vector_entry_point="cqlarm.vector:ArmVectorEnv",
    )
