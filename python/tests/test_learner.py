"""`cqlarm.Learner`: a trained learner as a policy, driven through `ArmVectorEnv`."""

import json
import subprocess

import numpy as np
import pytest

import cqlarm


def outside_loop(learner, task, n):
    """Each env's first trial from eval's held-out starts 0..n-1, greedy: its success."""
    envs = cqlarm.ArmVectorEnv(n, task=task, experiment=learner.experiment, copy=True)
    obs, _ = envs.reset(options={"held_out_start": 0})
    done = np.zeros(n, dtype=bool)
    success = np.zeros(n, dtype=bool)
    while not done.all():
        actions, modules = learner.act(obs)
        assert actions.shape == (n, 2) and modules.shape == (n,)
        obs, _, terminated, truncated, info = envs.step(actions)
        ends = (terminated | truncated) & ~done
        success[ends] = info["success"][ends]
        done |= ends
    envs.close()
    return success


def test_a_python_loop_finds_evals_greedy_success(cli, run):
    """Property: Learner.load(...).act stepped through ArmVectorEnv from the held-out starts
    succeeds on exactly as many of the 40 starts as `cqlarm eval` counts, on an elemental and
    a composite task where the learner succeeds on some starts but not all."""
    summary = json.loads(subprocess.run([cli, "eval", str(run)], check=True, capture_output=True, text=True).stdout)
    learner = cqlarm.Learner.load(run)
    assert learner.tasks == ("T1", "T2", "T3", "C1", "C2", "C3") and learner.cycles_done == 36 and learner.seed == 5
    for task in ["T1", "C1"]:
        rate = summary["greedy_success"][task]
        assert 0 < rate < 1, (task, rate)
        ours = outside_loop(learner, task, 40)
        assert ours.sum() == round(rate * 40), f"{task}: the loop succeeded {ours.sum()}/40, eval {rate}"


def test_act_on_one_observation_and_exploring(run):
    """One observation gives a (2,) action and an int module; explore=True draws (seeded: the
    same seed, the same draws) and mostly agrees with the greedy action at the checkpoint's β."""
    learner = cqlarm.Learner.load(run, seed=3)
    env = cqlarm.ArmEnv(task="C1", experiment=learner.experiment)
    obs, _ = env.reset(options={"held_out_start": 7})
    a, m = learner.act(obs)
    assert a.shape == (2,) and m.shape == () and 0 <= int(m) < 3
    envs = cqlarm.ArmVectorEnv(300, task="C1", experiment=learner.experiment)
    batch, _ = envs.reset(seed=1)
    greedy, _ = learner.act(batch)
    soft, _ = learner.act(batch, explore=True)
    again, _ = cqlarm.Learner.load(run, seed=3).act(batch, explore=True)
    assert (soft == again).all()
    differ = (soft != greedy).sum()
    assert 0 < differ < greedy.size / 2, differ


def test_bad_learner_input_is_refused_in_one_line(run, tmp_path):
    learner = cqlarm.Learner.load(run)
    with pytest.raises(ValueError, match="cannot read"):
        cqlarm.Learner.load(tmp_path / "none")
    with pytest.raises(ValueError, match="seed"):
        cqlarm.Learner.load(run, seed=-1)
    with pytest.raises(TypeError, match="seed must be an int"):
        cqlarm.Learner.load(run, seed=1.5)
    with pytest.raises(TypeError, match="explore must be a bool"):
        learner.act(np.zeros((1, cqlarm._cqlarm.OBS), dtype=np.float32), explore="no")
    obs = np.zeros((1, cqlarm._cqlarm.OBS), dtype=np.float32)
    with pytest.raises(ValueError, match="not a single 1"):
        learner.act(obs)
    obs[0, 4 + cqlarm.TASKS.index("T2T1")] = 1
    with pytest.raises(ValueError, match="T2T1 — the learner was trained on"):
        learner.act(obs)
    with pytest.raises(TypeError, match="float"):
        learner.act(np.zeros((1, cqlarm._cqlarm.OBS), dtype=np.int64))
    with pytest.raises(ValueError, match="shape"):
        learner.act(np.zeros((1, 5), dtype=np.float32))
    envs = cqlarm.ArmVectorEnv(2, task="C1")
    with pytest.raises(ValueError, match="not both"):
        envs.reset(seed=1, options={"held_out_start": 0})
    with pytest.raises(ValueError, match="held_out_start"):
        envs.reset(options={"held_out_start": -1})


def test_a_reward_machine_is_a_policy_like_any_other(cli, tmp_path):
    """Property: a `reward-machine` learner (a Q-module per destination, told the
    decomposition) is loaded, acted and greedy-evaluated from Python like any other: its
    module in control is the current subtask's destination (C1 = T1 then T3: module 0 at
    bits 000, module 2 at 001), the Python loop over eval's held-out starts counts exactly
    eval's successes on T1 and C1, and `cqlarm render` draws its episodes."""
    out = tmp_path / "rm"
    args = [cli, "train", "--seed", "3", "--preset", "reward-machine", "--scale", "quick"]
    args += ["--cycles-elemental", "40", "--cycles-composite", "2", "--eval-starts", "40", "--quiet", "--out", str(out)]
    subprocess.run(args, check=True, capture_output=True)
    summary = json.loads(subprocess.run([cli, "eval", str(out)], check=True, capture_output=True, text=True).stdout)
    learner = cqlarm.Learner.load(out)
    assert learner.experiment["learner"]["architecture"] == "reward-machine"
    envs = cqlarm.ArmVectorEnv(4, task="C1", experiment=learner.experiment)
    obs, _ = envs.reset(seed=0)
    _, modules = learner.act(obs)
    assert (modules == 0).all(), modules
    obs[:, -3:] = [1.0, 0.0, 0.0]
    _, modules = learner.act(obs)
    assert (modules == 2).all(), modules
    for task in ["T1", "C1"]:
        rate = summary["greedy_success"][task]
        ours = outside_loop(learner, task, 40)
        assert ours.sum() == round(rate * 40), f"{task}: the loop succeeded {ours.sum()}/40, eval {rate}"
    assert 0 < summary["greedy_success"]["C1"], summary
    assert cqlarm.evaluate(learner.act, "C1", experiment=learner.experiment) == summary["greedy_success"]["C1"]
    gif = tmp_path / "rm.gif"
    subprocess.run([cli, "render", str(out), "--task", "C1", "--episodes", "1", "--out", str(gif)], check=True, capture_output=True)
    assert gif.read_bytes()[:6] == b"GIF89a"


def test_evaluate_scores_any_policy_as_eval_scores_a_learner(cli, run):
    """Property: `cqlarm.evaluate` of a loaded learner's greedy `act` is exactly `cqlarm eval`'s
    greedy success on every one of the six tasks (40 held-out starts, the run's own), and a
    policy that always commands no change scores below it on T1; a policy that returns the
    wrong shape is refused in one line."""
    summary = json.loads(subprocess.run([cli, "eval", str(run)], check=True, capture_output=True, text=True).stdout)
    learner = cqlarm.Learner.load(run)
    for task in learner.tasks:
        got = cqlarm.evaluate(learner.act, task, experiment=learner.experiment)
        assert got == summary["greedy_success"][task], (task, got, summary["greedy_success"][task])
    still = cqlarm.evaluate(lambda obs: np.full((len(obs), 2), 5), "T1", experiment=learner.experiment)
    assert still < summary["greedy_success"]["T1"]
    with pytest.raises(ValueError, match=r"shape \(40, 2\)"):
        cqlarm.evaluate(lambda obs: np.zeros(3, dtype=int), "T1", experiment=learner.experiment)
    with pytest.raises(TypeError, match="callable"):
        cqlarm.evaluate(3, "T1")
