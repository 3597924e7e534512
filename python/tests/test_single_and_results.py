"""The single env (`gymnasium.make("cqlarm/Arm-v0")`, gymnasium's `check_env`), `make_vec`
picking the native vector env, and results from Python (`cqlarm.sweep`, `report`, `load`)."""

import re
import sys
import time
import warnings

import gymnasium as gym
import tqdm
import tqdm.std
import numpy as np
import pandas as pd
from gymnasium.utils.env_checker import check_env

import cqlarm


def test_single_env_passes_check_env():
    env = gym.make("cqlarm/Arm-v0", task="C1")
    check_env(env.unwrapped)
    obs, info = env.reset(seed=4)
    assert obs.shape == (22,) and info["stage"] == 0 and info["task"] == cqlarm.TASKS.index("C1")
    obs, r, term, trunc, info = env.step(np.array([5, 5]))
    assert isinstance(r, float) and isinstance(term, bool)


def test_single_env_matches_the_vector_env():
    env = gym.make("cqlarm/Arm-v0", task="T3", sensor_noise=0.125)
    envs = cqlarm.ArmVectorEnv(1, task="T3", sensor_noise=0.125, autoreset_mode="Disabled")
    o1, _ = env.reset(seed=21)
    o2, _ = envs.reset(seed=21)
    np.testing.assert_array_equal(o1, o2[0])
    for a in np.random.default_rng(0).integers(0, 11, size=(40, 2)):
        o1, r1, t1, u1, _ = env.step(a)
        o2, r2, t2, u2, _ = envs.step(a[None])
        np.testing.assert_array_equal(o1, o2[0])
        assert (r1, t1, u1) == (float(r2[0]), bool(t2[0]), bool(u2[0]))
        if t1 or u1:
            break


def test_make_vec_uses_the_native_vector_env():
    envs = gym.make_vec("cqlarm/Arm-v0", num_envs=5, task="T2")
    assert isinstance(envs, cqlarm.ArmVectorEnv) and envs.num_envs == 5
    obs, _ = envs.reset(seed=0)
    assert obs.shape == (5, 22)


def test_sweep_report_and_load(tmp_path):
    small = {"schedule.trials_per_cycle": 40, "schedule.cycles_elemental": 3, "schedule.cycles_composite": 2, "eval_starts": 5}
    res = cqlarm.sweep(out=tmp_path / "sw", presets=["baseline"], seeds=2, set=small, progress=False)
    assert res.kind == "sweep"
    assert isinstance(res.summary, pd.DataFrame) and len(res.summary) == 2
    assert sorted(res.summary["seed"]) == [0, 1]
    assert len(res.runs) == 2 and len(res.metrics) == 2 * 5
    assert set(res.metrics["variant"]) == {"baseline"}
    assert res.manifest["plan"]["seeds"] == [0, 1]
    run = cqlarm.load(next(iter(res.runs.values())).path)
    assert run.kind == "run" and len(run.metrics) == 5 and run.summary["seed"] in (0, 1)
    rep = cqlarm.report(tmp_path / "sw")
    assert rep.kind == "report"
    # per_seed.csv is long: a row per (variant, seed, measure).
    assert rep.per_seed.groupby(["variant", "seed"]).ngroups == 2 and len(rep.tidy) == 2 * 5
    assert "agent_steps" in set(rep.per_seed["measure"])
    curves = rep.arrays["baseline_curves"]
    assert curves.shape == (2, 5, 6)
    np.testing.assert_array_equal(curves[:, :, 0], 40)
    # A resumed sweep that is already done changes nothing.
    again = cqlarm.sweep(out=tmp_path / "sw", presets=["baseline"], seeds=2, set=small, resume=True, progress=False)
    pd.testing.assert_frame_equal(again.summary.drop(columns=["seconds"]), res.summary.drop(columns=["seconds"]))


def test_a_sweep_shard_on_its_own_threads_is_that_shard_of_the_sweep(tmp_path):
    """shard="1/2" runs learner 1 of the two (seed 1), on one thread, bit for bit as the whole
    sweep's learner of that seed; a bad shard or thread count is one line in Python's words."""
    import pytest

    small = {"schedule.trials_per_cycle": 40, "schedule.cycles_elemental": 3, "schedule.cycles_composite": 2, "eval_starts": 5}
    whole = cqlarm.sweep(out=tmp_path / "whole", presets=["baseline"], seeds=2, set=small, progress=False)
    part = cqlarm.sweep(out=tmp_path / "part", presets=["baseline"], seeds=2, set=small, threads=1, shard="1/2", progress=False)
    assert list(part.summary["seed"]) == [1]
    one = whole.summary[whole.summary["seed"] == 1].drop(columns=["seconds"]).reset_index(drop=True)
    pd.testing.assert_frame_equal(part.summary.drop(columns=["seconds"]), one)
    with pytest.raises(ValueError, match="shard=3: expected i/n"):
        cqlarm.sweep(out=tmp_path / "bad", presets=["baseline"], seeds=2, set=small, shard="3", progress=False)
    with pytest.raises(ValueError, match="threads must be at least 1"):
        cqlarm.sweep(out=tmp_path / "bad", presets=["baseline"], seeds=2, set=small, threads=0, progress=False)


def test_load_refuses_what_is_not_results(tmp_path):
    import pytest

    with pytest.raises(FileNotFoundError):
        cqlarm.load(tmp_path / "missing")
    with pytest.raises(ValueError, match="not a run, sweep or report"):
        cqlarm.load(tmp_path)


def test_the_single_env_has_the_vector_envs_accessors():
    """`experiment`, `set_task` and the true state, as the vector env's: the state is the
    vector env's lane 0 under the same seed, and set_task takes effect at the next reset."""
    env = cqlarm.ArmEnv(task="T1")
    vec = cqlarm.ArmVectorEnv(1, task="T1")
    env.reset(seed=4)
    vec.reset(seed=4)
    np.testing.assert_array_equal(env.state(), vec.states()[0])
    assert env.experiment == vec.experiment
    env.set_task("C2")
    _, info = env.reset(seed=4)
    assert cqlarm.TASKS[info["task"]] == "C2"


def test_a_sweeps_progress_bar_shows_its_rates_and_draws_its_last_line_once(tmp_path, capsys, monkeypatch):
    """As in a notebook without ipywidgets: no warning; the text bar's final line ("100%") is
    drawn once; its learner-cycles/s is this call's (10 cycles over at most the call's time,
    at least a fifth of it); resuming a finished sweep draws nothing."""
    monkeypatch.setitem(sys.modules, "ipywidgets", None)  # `import ipywidgets` raises ImportError
    assert cqlarm.sweeps._progress_bar() is tqdm.std.tqdm  # not tqdm.auto's notebook bar, which warns
    small = {"schedule.trials_per_cycle": 400, "schedule.cycles_elemental": 3, "schedule.cycles_composite": 2, "eval_starts": 5}
    with warnings.catch_warnings():
        warnings.simplefilter("error", tqdm.TqdmWarning)
        t0 = time.perf_counter()
        cqlarm.sweep(out=tmp_path / "sw", presets=["baseline"], seeds=2, set=small, threads=1)
        wall = time.perf_counter() - t0
    frames = [f for f in re.split(r"[\r\n]", capsys.readouterr().err) if f.strip()]
    final = [f for f in frames if "100%" in f]
    assert len(final) == 1, frames
    assert "10/10 learner-cycles" in final[0]
    rate = float(re.search(r"([0-9.]+) learner-cycles/s", final[0]).group(1))
    assert 10 / wall <= rate + 0.005 and rate * wall <= 10 * 5, (rate, wall)  # printed to 2 decimals
    assert re.search(r"[0-9]+k agent steps/s", final[0])
    cqlarm.sweep(out=tmp_path / "sw", presets=["baseline"], seeds=2, set=small, resume=True)
    assert capsys.readouterr().err == ""  # nothing left to run: no bar


def test_sweep_refuses_scalars_of_the_wrong_type_instead_of_truncating_them(tmp_path):
    """seeds="1", 1.9 or True, a float first_seed or checkpoint_every, checkpoint_every 0, a
    string for resume: each a TypeError or ValueError naming the argument, before anything is
    written."""
    import pytest

    cases = [
        (TypeError, "seeds must be an int", {"seeds": "1"}),
        (TypeError, "seeds must be an int", {"seeds": 1.9}),
        (TypeError, "seeds must be an int", {"seeds": True}),
        (ValueError, "seeds must be in", {"seeds": 0}),
        (TypeError, "first_seed must be an int", {"first_seed": 2.7}),
        (TypeError, "checkpoint_every must be an int", {"checkpoint_every": 2.5}),
        (ValueError, r"checkpoint_every must be in \[1, 2\*\*32\), got 0", {"checkpoint_every": 0}),
        (TypeError, "threads must be an int", {"threads": 1.0}),
        (TypeError, "resume must be a bool", {"resume": "no"}),
        (TypeError, "progress must be a bool", {"progress": 0}),
    ]
    for error, match, kwargs in cases:
        with pytest.raises(error, match=match):
            cqlarm.sweep(out=tmp_path / "bad", presets=["baseline"], **{"progress": False, **kwargs})
        assert not (tmp_path / "bad").exists(), kwargs


def test_an_interrupted_sweep_raises_and_resumes_to_the_uninterrupted_result(tmp_path):
    """The progress callback's own exception stops the sweep (every learner at the end of its
    cycle) and is raised as it is; Ctrl-C (SIGINT, in a child process) raises
    KeyboardInterrupt saying how far it got and to go on with resume=True. resume=True then
    finishes each to the uninterrupted sweep's summary; a new sweep into a directory that
    holds one is refused in Python's words."""
    import os
    import subprocess
    import pytest
    from cqlarm import _cqlarm

    small = {"schedule.trials_per_cycle": 200, "schedule.cycles_elemental": 30, "schedule.cycles_composite": 2, "eval_starts": 5}
    sets = [f"{k}={v}" for k, v in small.items()]
    whole = cqlarm.sweep(out=tmp_path / "whole", presets=["baseline"], seeds=2, set=small, progress=False)
    expected = whole.summary.drop(columns=["seconds"])
    with pytest.raises(ValueError, match=r"already holds a sweep \(manifest.json\): continue it with resume=True, or choose another out"):
        cqlarm.sweep(out=tmp_path / "whole", presets=["baseline"], seeds=2, set=small, progress=False)

    def enough(done, total, steps, cycles):
        raise RuntimeError("enough")

    with pytest.raises(RuntimeError, match="^enough$"):
        _cqlarm.sweep(str(tmp_path / "raised"), ["baseline"], None, 2, 0, "quick", sets, False, 10, enough, None, None)
    child = (
        "import os, signal, sys\n"
        "from cqlarm import _cqlarm\n"
        "def poll(done, total, steps, cycles):\n"
        "    os.kill(os.getpid(), signal.SIGINT)\n"
        "try:\n"
        f"    _cqlarm.sweep(sys.argv[1], ['baseline'], None, 2, 0, 'quick', {sets!r}, False, 10, poll, None, None)\n"
        "except KeyboardInterrupt as e:\n"
        "    print(e)\n"
    )
    out = subprocess.run([sys.executable, "-c", child, str(tmp_path / "interrupted")], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert re.fullmatch(
        r"stopped: every learner at the end of a cycle \(\d+ of 64 learner-cycles done\), checkpointed there: continue with resume=True\n",
        out.stdout,
    ), out.stdout
    for name in ["raised", "interrupted"]:
        assert (tmp_path / name / "manifest.json").exists() and not (tmp_path / name / "summary.csv").exists()
        again = cqlarm.sweep(out=tmp_path / name, presets=["baseline"], seeds=2, set=small, resume=True, progress=False)
        pd.testing.assert_frame_equal(again.summary.drop(columns=["seconds"]), expected)
