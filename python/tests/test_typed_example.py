"""A user's training loop, written as mypy --strict wants it: `.ci/run` type-checks this file
against the package's annotations and its `_cqlarm` stub (`mypy --strict
--follow-imports=silent`), and pytest runs it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import numpy.typing as npt

import cqlarm


def collect(envs: cqlarm.ArmVectorEnv, steps: int, seed: int) -> list[tuple[npt.NDArray[np.float32], npt.NDArray[np.float32], float]]:
    """(s, s', r) of env 0 over `steps` random steps."""
    rng = np.random.default_rng(seed)
    obs, _ = envs.reset(seed=seed)
    out: list[tuple[npt.NDArray[np.float32], npt.NDArray[np.float32], float]] = []
    for _ in range(steps):
        actions = rng.integers(0, len(envs.joint_actions), size=(envs.num_envs, 2))
        next_obs, reward, terminated, truncated, info = envs.step(actions)
        out.append((obs[0], next_obs[0], float(reward[0])))
        obs = next_obs
    return out


def greedy_success(run: Path, task: str, starts: int) -> float:
    """A trained learner's greedy success over the held-out starts 0..starts-1."""
    learner = cqlarm.Learner.load(run)
    envs = cqlarm.ArmVectorEnv(starts, task=task, experiment=learner.experiment)
    obs, _ = envs.reset(options={"held_out_start": 0})
    done = np.zeros(starts, dtype=bool)
    success = np.zeros(starts, dtype=bool)
    while not done.all():
        actions, _modules = learner.act(obs)
        obs, _, terminated, truncated, info = envs.step(actions)
        ends = (terminated | truncated) & ~done
        success[ends] = info["success"][ends]
        done |= ends
    envs.close()
    return float(success.mean())


def sweep_and_report(out: Path) -> tuple[float, int, tuple[int, ...]]:
    """The documented results usage: a sweep's summary by column, a report's tidy table and
    arrays."""
    small = {"schedule.trials_per_cycle": 20, "schedule.cycles_elemental": 2, "schedule.cycles_composite": 1, "eval_starts": 4}
    res = cqlarm.sweep(out=out, presets=["baseline"], seeds=1, set=small, progress=False)
    greedy = float(res.summary["greedy_C1"].mean())
    rep = cqlarm.report(out)
    head = rep.tidy.head()
    return greedy, len(head), rep.arrays["baseline_curves"].shape


def test_the_typed_results_run(tmp_path: Path) -> None:
    greedy, rows, shape = sweep_and_report(tmp_path / "sw")
    assert 0.0 <= greedy <= 1.0 and rows == 3 and shape == (1, 3, 6)


def test_the_typed_loop_runs() -> None:
    envs = cqlarm.ArmVectorEnv(4, task="C1")
    transitions = collect(envs, 20, seed=3)
    assert len(transitions) == 20
    assert all(not np.array_equal(s[:4], s_next[:4]) for s, s_next, _ in transitions)
    frame = cqlarm.ArmEnv(task="T1", render_mode="rgb_array")
    frame.reset(seed=0)
    picture = frame.render()
    assert picture is not None and picture.shape == (256, 256, 3)
