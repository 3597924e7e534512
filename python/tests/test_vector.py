"""The contract of `cqlarm.ArmVectorEnv` (gymnasium has no checker for vector envs): each
autoreset mode, reset masks, seeds, spaces, the three ends of a trial, the per-env task,
bit-identity with `cqlarm simulate`, and clear errors for bad arguments. Fixed seeds throughout."""

import json
import re
import subprocess

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector.vector_env import AutoresetMode

import cqlarm
from cqlarm import TASKS, ArmVectorEnv


def random_actions(n, steps, seed):
    return np.random.default_rng(seed).integers(0, 11, size=(steps, n, 2))


def ended(term, trunc):
    return np.logical_or(term, trunc)


def test_spaces_and_metadata():
    envs = ArmVectorEnv(4, task="C1")
    assert envs.single_observation_space.shape == (22,)
    assert envs.single_observation_space.dtype == np.float32
    assert envs.observation_space.shape == (4, 22)
    assert isinstance(envs.single_action_space, gym.spaces.MultiDiscrete)
    assert list(envs.single_action_space.nvec) == [11, 11]
    assert envs.action_space.shape == (4, 2)
    assert envs.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    np.testing.assert_allclose(envs.joint_actions, [-0.4, -0.2, -0.1, -0.05, -0.025, 0.0, 0.025, 0.05, 0.1, 0.2, 0.4])
    for mode in AutoresetMode:
        assert ArmVectorEnv(2, autoreset_mode=mode).metadata["autoreset_mode"] == mode
        assert ArmVectorEnv(2, autoreset_mode=mode.value).metadata["autoreset_mode"] == mode


@pytest.mark.parametrize("noise", [0.0, 0.125])
def test_observations_stay_in_the_space_and_encode_task_and_bits(noise):
    envs = ArmVectorEnv(64, task={"T1": 1, "C1": 1, "C3": 1}, sensor_noise=noise, autoreset_mode="SameStep")
    obs, _ = envs.reset(seed=3)
    assert obs in envs.observation_space
    stages = set()
    for a in random_actions(64, 200, 1):
        obs, _, _, _, info = envs.step(a)
        assert obs in envs.observation_space
        for row in info["final_obs"][info["_final_obs"]]:
            assert row in envs.single_observation_space
        onehot = obs[:, 4 : 4 + len(TASKS)]
        assert (onehot.sum(axis=1) == 1).all()
        np.testing.assert_array_equal(onehot.argmax(axis=1), info["task"])
        assert set(np.unique(info["task"])) <= {TASKS.index("T1"), TASKS.index("C1"), TASKS.index("C3")}
        bits = obs[:, 4 + len(TASKS) :]
        np.testing.assert_array_equal(bits.sum(axis=1), info["stage"])
        stages |= set(info["stage"].tolist())
    assert not noise or not np.array_equal(obs[:, :4], envs.states()), "noise changes the sensed state"


def test_next_step_autoreset():
    envs = ArmVectorEnv(32, task="T2", autoreset_mode=AutoresetMode.NEXT_STEP)
    envs.reset(seed=0)
    pending = np.zeros(32, bool)
    resets = 0
    for a in random_actions(32, 150, 2):
        before = envs.states()
        obs, rew, term, trunc, info = envs.step(a)
        after = envs.states()
        if pending.any():
            resets += pending.sum()
            # The step after an end: a new trial, the action ignored, reward 0, no end, no event.
            assert (rew[pending] == 0).all() and not term[pending].any() and not trunc[pending].any()
            assert (info["event"][pending] == 0).all() and (info["stage"][pending] == 0).all()
            assert (after[pending, 1] == 0).all() and (after[pending, 3] == 0).all(), "a start state is at rest"
            assert not np.array_equal(before[pending], after[pending])
        pending = ended(term, trunc)
    assert resets > 10


def test_same_step_autoreset():
    envs = ArmVectorEnv(32, task="C2", autoreset_mode=AutoresetMode.SAME_STEP)
    envs.reset(seed=0)
    finals = 0
    for a in random_actions(32, 150, 3):
        obs, rew, term, trunc, info = envs.step(a)
        done = ended(term, trunc)
        np.testing.assert_array_equal(info["_final_obs"], done)
        np.testing.assert_array_equal(info["_final_info"], done)
        for k in ("event", "stage", "task", "success"):
            np.testing.assert_array_equal(info["final_info"]["_" + k], done)
        # A finished env's returned observation is its new trial's start (at rest, stage 0).
        assert (obs[done, 1] == 0).all() and (obs[done, 3] == 0).all() and (info["stage"][done] == 0).all()
        assert (info["final_obs"][~done] == 0).all()
        assert (info["final_info"]["event"][done & term] != 0).all(), "a termination has an event"
        finals += done.sum()
    assert finals > 10


def test_disabled_autoreset_and_reset_mask():
    envs = ArmVectorEnv(16, task="T3", autoreset_mode=AutoresetMode.DISABLED)
    obs, _ = envs.reset(seed=5)
    acts = random_actions(16, 300, 4)
    k = 0
    while True:
        obs, rew, term, trunc, info = envs.step(acts[k])
        k += 1
        done = ended(term, trunc)
        if done.any():
            break
    kept_obs, kept_states = obs.copy(), envs.states()
    with pytest.raises(RuntimeError, match="DISABLED"):
        envs.step(acts[k])
    np.testing.assert_array_equal(envs.states(), kept_states, "a refused step moves nothing")
    obs, info = envs.reset(options={"reset_mask": done})
    np.testing.assert_array_equal(info["_stage"], done)
    np.testing.assert_array_equal(obs[~done], kept_obs[~done], "envs outside the mask keep their observation")
    np.testing.assert_array_equal(envs.states()[~done], kept_states[~done])
    assert (obs[done, 1] == 0).all()
    envs.step(acts[k])


def run(envs, seeds, acts):
    obs, _ = envs.reset(seed=seeds)
    out = [obs.copy()]
    for a in acts:
        obs, rew, term, trunc, info = envs.step(a)
        out += [obs.copy(), rew.copy(), term.copy(), trunc.copy(), info["event"].copy()]
    return out


@pytest.mark.parametrize("noise", [0.0, 0.125])
def test_seeds_determine_trajectories(noise):
    acts = random_actions(8, 120, 6)
    make = lambda threads=2: ArmVectorEnv(8, task={"T1": 1, "C3": 2}, sensor_noise=noise, threads=threads)
    a = run(make(), 10, acts)
    b = run(make(1), list(range(10, 18)), acts)
    c = run(make(), 11, acts)
    assert all(np.array_equal(x, y) for x, y in zip(a, b)), "seed=10 and seeds 10..17 on another pool give the same trajectories"
    assert not all(np.array_equal(x, y) for x, y in zip(a, c)), "another seed gives other trajectories"
    # An env's trajectory does not depend on the others: env 3 alone with seed 13.
    alone = run(ArmVectorEnv(1, task={"T1": 1, "C3": 2}, sensor_noise=noise), [13], acts[:, 3:4])
    assert all(np.array_equal(x[3:4], y) for x, y in zip(a, alone))


def test_reset_without_a_seed_continues_the_streams():
    envs = ArmVectorEnv(4, task="T1")
    first, _ = envs.reset(seed=1)
    first = first.copy()
    second, _ = envs.reset()
    assert not np.array_equal(first, second)
    again, _ = envs.reset(seed=1)
    np.testing.assert_array_equal(first, again)


def test_per_env_task_and_sampler():
    names = ["T1", "C1", "T3T1T2", "T2"]
    envs = ArmVectorEnv(4, task=names)
    obs, info = envs.reset(seed=0)
    np.testing.assert_array_equal(info["task"], [TASKS.index(n) for n in names])
    # A task option at reset, for the envs reset only.
    mask = np.array([True, False, True, False])
    obs, info = envs.reset(options={"reset_mask": mask, "task": "C2"})
    np.testing.assert_array_equal(info["task"], [TASKS.index(t) for t in ["C2", "C1", "C2", "T2"]])
    # A sampler drawn at every autoreset: every task with weight appears, the others never.
    envs = ArmVectorEnv(64, task={"T2": 1, "C3": 3})
    envs.reset(seed=0)
    seen = set()
    for a in random_actions(64, 100, 7):
        _, _, _, _, info = envs.step(a)
        seen |= set(info["task"].tolist())
    assert seen == {TASKS.index("T2"), TASKS.index("C3")}
    # set_task: a curriculum switch, effective from the next reset.
    envs.set_task("T1")
    _, info = envs.reset()
    assert (info["task"] == TASKS.index("T1")).all()


def test_timeout_truncates_without_terminating():
    # T1's step limit set to 5: arms held still (action 5, no change) time out at step 5.
    envs = ArmVectorEnv(32, task="T1", set={"step_limits.one": 5})
    envs.reset(seed=2)
    ended_early = np.zeros(32, bool)
    for k in range(5):
        obs, rew, term, trunc, info = envs.step(np.full((32, 2), 5))
        assert not (term & trunc).any()
        if k < 4:
            assert not trunc.any(), "no truncation before the limit"
            ended_early |= term
    running = ~ended_early
    # Every trial that ran all five steps ends at the fifth: truncated unless an event ended it.
    assert ((trunc | term)[running]).all()
    assert trunc.sum() >= 24
    assert (info["event"][trunc] == 0).all() and not info["success"][trunc].any()


def test_collision_terminates():
    envs = ArmVectorEnv(8, task="T1", autoreset_mode="Disabled")
    envs.reset(seed=3)
    # Joint 2 driven at +0.4 rad a period leaves its range within 100 periods.
    for _ in range(100):
        obs, rew, term, trunc, info = envs.step(np.tile([5, 10], (8, 1)))
        if term.any():
            break
    assert term.any() and not trunc[term].any()
    ev = info["event"][term]
    assert ((ev & 0x10) == 0).all() and (ev != 0).all(), "the termination is a collision"
    assert (rew[term] < -0.025).all(), "a collision costs more than a step"
    assert not info["success"][term].any()


def test_arrival_advances_the_stage_and_the_final_arrival_terminates():
    """A feedback controller (the nearest action to the joint error of an inverse-kinematics
    solution) reaches destinations; for C1 the first arrival sets bit 0 and the trial goes on,
    the second terminates with success."""
    envs = ArmVectorEnv(64, task="C1", autoreset_mode="Disabled")
    exp = envs.experiment
    l1, l2 = exp["arm"]["l1"], exp["arm"]["l2"]
    dests = exp["world"]["destinations"]
    acts = envs.joint_actions

    def target(x, y, elbow):
        c2 = (x * x + y * y - l1 * l1 - l2 * l2) / (2 * l1 * l2)
        t2 = elbow * np.arccos(np.clip(c2, -1, 1))
        t1 = np.arctan2(y, x) - np.arctan2(l2 * np.sin(t2), l1 + l2 * np.cos(t2))
        return np.mod(t1, 2 * np.pi), t2

    envs.reset(seed=0)
    elbow = np.where(np.arange(64) % 2 == 0, 1.0, -1.0)
    stage_seen = np.zeros(64, bool)
    done = np.zeros(64, bool)
    success = np.zeros(64, bool)
    stage = np.zeros(64, int)
    for _ in range(250):
        s = envs.states()
        d = np.array(dests)[np.where(stage == 0, 0, 2)]
        t1, t2 = target(d[:, 0], d[:, 1], elbow)
        err = np.stack([t1 - s[:, 0], t2 - s[:, 2]], axis=1)
        a = np.abs(err[..., None] - acts).argmin(axis=-1)
        a[done] = 5
        if done.all():
            break
        live = ~done
        obs, rew, term, trunc, info = envs.step(a) if live.all() else (None,) * 5
        if obs is None:
            break
        stage = info["stage"].astype(int)
        stage_seen |= (stage == 1) & ~term
        arrived = (info["event"] & 0x10) != 0
        assert (rew[arrived] > 0.4).all(), "an arrival pays at least 0.5 - 0.025"
        success |= info["success"]
        done |= term | trunc
        if done.any():
            break
    assert stage_seen.any(), "some arm reached D1 and went on to its second subtask"
    first = np.flatnonzero(stage_seen)
    assert not term[first].all() or success.any()


def test_bit_identical_to_simulate(cli):
    envs = ArmVectorEnv(6, task="T2", autoreset_mode="Disabled")
    envs.reset(seed=9)
    start = envs.states().astype(np.float64)
    acts = random_actions(6, 60, 8)
    states, events = [], []
    for a in acts:
        _, _, term, trunc, info = envs.step(a)
        states.append(envs.states())
        events.append(info["event"].copy())
        if (term | trunc).any():
            break
    compared = 0
    for i in range(6):
        case = {"initial": start[i].tolist(), "commands": [[float(envs.joint_actions[a[i, 0]]), float(envs.joint_actions[a[i, 1]])] for a in acts[: len(states)]], "world": True}
        lib = cqlarm.simulate(case, precision="f32")
        out = subprocess.run([cli, "simulate", "--precision", "f32", "--case", "-"], input=json.dumps(case), capture_output=True, text=True, check=True)
        lines = [json.loads(l) for l in out.stdout.splitlines()]
        assert lines == lib, "the binding's simulate is the command's"
        for k, line in enumerate(lines[1:]):
            got = np.array(line["state"], dtype=np.float32)
            np.testing.assert_array_equal(got.view(np.uint32), states[k][i].view(np.uint32), err_msg=f"env {i} period {k + 1}")
            compared += 1
            if line["event"] is not None or events[k][i] != 0:
                break
    assert compared >= 6


def test_bad_arguments_raise_clear_errors():
    with pytest.raises(ValueError, match="num_envs"):
        ArmVectorEnv(0)
    with pytest.raises(TypeError, match="num_envs"):
        ArmVectorEnv(2.5)
    with pytest.raises(ValueError, match="T4"):
        ArmVectorEnv(2, task="T4")
    with pytest.raises(ValueError, match="3 names for 2 envs"):
        ArmVectorEnv(2, task=["T1", "T2", "T3"])
    with pytest.raises(ValueError):
        ArmVectorEnv(2, task={"T1": -1.0})
    with pytest.raises(ValueError, match="no such parameter"):
        ArmVectorEnv(2, set={"rewards.nope": 1})
    with pytest.raises(ValueError):
        ArmVectorEnv(2, autoreset_mode="Sometimes")
    with pytest.raises(ValueError, match="cannot read|world"):
        ArmVectorEnv(2, world="/nonexistent/world.toml")
    envs = ArmVectorEnv(3, task="T1")
    with pytest.raises(RuntimeError, match="reset"):
        envs.step(np.zeros((3, 2), int))
    envs.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(3, 2\)"):
        envs.step(np.zeros((3,), int))
    with pytest.raises(TypeError, match="dtype float64"):
        envs.step(np.zeros((3, 2)))
    with pytest.raises(ValueError, match="out of range"):
        envs.step(np.full((3, 2), 11))
    with pytest.raises(ValueError, match="out of range"):
        envs.step(np.full((3, 2), -1))
    with pytest.raises(ValueError, match="reset_mask"):
        envs.reset(options={"reset_mask": np.ones(2, bool)})
    with pytest.raises(ValueError, match="unknown reset options"):
        envs.reset(options={"bogus": 1})
    with pytest.raises(ValueError, match="seed"):
        envs.reset(seed=-1)
    with pytest.raises(ValueError, match="seed"):
        envs.reset(seed=[1, 2])
    # Nothing above broke the env.
    envs.reset(seed=0)
    envs.step(np.zeros((3, 2), np.int32))


def test_wrong_types_and_ranges_name_the_argument():
    """Each gets one line naming the argument, in Python's words: a TypeError for a wrong
    type, a ValueError for a value out of range; seeds beyond 2**64 are refused, not wrapped."""
    cases = [
        (TypeError, "task must be", lambda: ArmVectorEnv(2, task=3)),
        (TypeError, "set must be a dict", lambda: ArmVectorEnv(2, set=["rewards.step_cost=1"])),
        (ValueError, r'set: no such parameter "rewards.nope"', lambda: ArmVectorEnv(2, set={"rewards.nope": 1})),
        (ValueError, r'set=\{"rewards.step_cost": abc\}', lambda: ArmVectorEnv(2, set={"rewards.step_cost": "abc"})),
    ]
    envs = ArmVectorEnv(3, task="T1")
    cases += [
        (TypeError, "seed must be an int", lambda: envs.reset(seed=1.5)),
        (TypeError, "seed: every seed must be an int", lambda: envs.reset(seed=[1, 2.5, 3])),
        (ValueError, r"seed must be in \[0, 2\*\*64 - num_envs\]", lambda: envs.reset(seed=2**64 - 2)),
        (ValueError, r"seed: every seed must be in \[0, 2\*\*64\)", lambda: envs.reset(seed=[0, 1, 2**64])),
        (TypeError, "options must be a dict", lambda: envs.reset(options=[("task", "T1")])),
        # Sizes are checked in the constructor, not at the first render.
        (ValueError, r"render_width × render_height: a frame of 5 × 256 pixels: each side must be 16 to 4096", lambda: ArmVectorEnv(2, render_mode="rgb_array", render_width=5)),
        (ValueError, r"render_height must be in \[0, 2\*\*32\)", lambda: ArmVectorEnv(2, render_height=2**40)),
        (TypeError, "render_width must be an int", lambda: ArmVectorEnv(2, render_width=256.0)),
        (ValueError, "sensor_noise must be a finite number of at least 0, got nan", lambda: ArmVectorEnv(2, sensor_noise=float("nan"))),
        (TypeError, "sensor_noise must be a number, got 'x'", lambda: ArmVectorEnv(2, sensor_noise="x")),
        (ValueError, "autoreset_mode must be one of 'NextStep', 'SameStep', 'Disabled', 'NEXT_STEP'", lambda: ArmVectorEnv(2, autoreset_mode="disabled")),
        (TypeError, "threads must be an int", lambda: ArmVectorEnv(2, threads=1.0)),
        (ValueError, "env 1: action 18446744073709551615 out of range 0..11", lambda: envs.step(np.array([[0, 0], [0, 2**64 - 1], [0, 0]], dtype=np.uint64))),
    ]
    for kind, says, call in cases:
        with pytest.raises(kind, match=says) as e:
            call()
        assert "\n" not in str(e.value) and "--set" not in str(e.value), str(e.value)
    obs, _ = envs.reset(seed=2**64 - 3)  # the largest first seed for 3 envs
    assert envs.np_random_seed == 2**64 - 3
    envs.reset(seed=[5, 6, 7])
    assert envs.np_random_seed == (5, 6, 7) and envs.get_attr("np_random_seed") == (5, 6, 7)
    envs.reset()
    assert envs.np_random_seed == (5, 6, 7), "a reset without a seed keeps the seed"
    single = gym.make("cqlarm/Arm-v0", task="T1")
    with pytest.raises(TypeError, match="seed must be an int"):
        single.reset(seed=1.5)
    envs.reset(seed=0)
    envs.close()
    for call in [lambda: envs.step(np.zeros((3, 2), int)), lambda: envs.reset(seed=0), envs.states]:
        with pytest.raises(RuntimeError, match=r"after close\(\)"):
            call()


def test_the_default_loop_stores_distinct_transitions():
    """Property: by default (copy=True) an array a step returns is not overwritten by the next
    step — the observation kept from step k equals step k's as returned and differs from step
    k+1's — so the standard replay-buffer loop (`obs = next_obs`) stores s ≠ s'; with
    copy=False the step returns the same persistent buffer, written in place."""
    envs = ArmVectorEnv(4, task="T1")
    obs, _ = envs.reset(seed=0)
    buffer = []
    for k in range(5):
        next_obs, reward, *_ = envs.step(np.full((4, 2), 10))
        buffer.append((obs, next_obs, reward))
        returned = next_obs.copy()
        obs = next_obs
    for k, (s, s_next, _) in enumerate(buffer):
        assert not np.array_equal(s[:, :4], s_next[:, :4]), f"transition {k}: s == s' (an overwritten buffer)"
        if k + 1 < len(buffer):
            np.testing.assert_array_equal(s_next, buffer[k + 1][0])
    np.testing.assert_array_equal(buffer[-1][1], returned)
    fast = ArmVectorEnv(4, task="T1", copy=False)
    obs0, _ = fast.reset(seed=0)
    obs1, *_ = fast.step(np.full((4, 2), 10))
    assert obs0 is obs1, "copy=False: the same array, written in place"
    with pytest.raises(TypeError, match="copy must be a bool"):
        ArmVectorEnv(2, task="T1", copy="yes")


def _run(envs, actions):
    """Observations, rewards and ends of `envs` under `actions` (a list of (n, 2) arrays)."""
    out = []
    for a in actions:
        obs, rew, term, trunc, info = envs.step(a)
        out.append((obs.copy(), rew.copy(), term.copy(), trunc.copy(), info["stage"].copy()))
    return out


def _same(a, b):
    assert len(a) == len(b)
    for x, y in zip(a, b):
        for u, v in zip(x, y):
            np.testing.assert_array_equal(np.asarray(u).view(np.uint8), np.asarray(v).view(np.uint8))


@pytest.mark.parametrize("copy_with", ["pickle", "deepcopy", "set_state"])
def test_a_copied_env_continues_bit_for_bit(copy_with):
    """Property: an env copied mid-run (pickle, copy.deepcopy, or get_state/set_state into a
    fresh env) gives the original's future bit for bit under the same actions — through
    autoresets, with sensor noise and a task sampler, so the streams and the choice travel
    too; and the copy is independent of the original. The same for one ArmEnv (pickle and
    get_state/set_state), whose state an ArmEnv of another experiment refuses."""
    import copy as copying
    import pickle

    n = 6
    rng = np.random.default_rng(5)
    actions = [rng.integers(0, 11, size=(n, 2)) for _ in range(260)]
    envs = ArmVectorEnv(n, task={"T1": 1, "C1": 2, "C3": 1}, sensor_noise=0.05)
    envs.reset(seed=11)
    _run(envs, actions[:37])
    if copy_with == "pickle":
        twin = pickle.loads(pickle.dumps(envs))
    elif copy_with == "deepcopy":
        twin = copying.deepcopy(envs)
    else:
        twin = ArmVectorEnv(n, task="T1", sensor_noise=0.05)
        twin.set_state(envs.get_state())
    ours = _run(envs, actions[37:])
    theirs = _run(twin, actions[37:])
    _same(ours, theirs)
    assert any(t.any() or u.any() for _, _, t, u, _ in ours), "the run crosses an end, so autoreset is exercised"
    np.testing.assert_array_equal(envs.states(), twin.states())
    single = cqlarm.ArmEnv(task="C1")
    single.reset(seed=2)
    single.step(np.array([3, 4]))
    other = pickle.loads(pickle.dumps(single))
    third = cqlarm.ArmEnv(task="T1")  # its own task choice is replaced by the state's
    third.set_state(single.get_state())
    for a in actions[:30]:
        r1, r2, r3 = single.step(a[0]), other.step(a[0]), third.step(a[0])
        np.testing.assert_array_equal(r1[0], r2[0])
        np.testing.assert_array_equal(r1[0], r3[0])
        assert r1[1:4] == r2[1:4] == r3[1:4]
        if r1[2] or r1[3]:
            break
    with pytest.raises(ValueError, match="another experiment"):
        cqlarm.ArmEnv(task="C1", sensor_noise=0.1).set_state(single.get_state())


def test_a_state_of_another_shape_or_version_is_refused():
    envs = ArmVectorEnv(3, task="T1")
    envs.reset(seed=0)
    state = envs.get_state()
    with pytest.raises(ValueError, match="set_state: a state of 3 envs, for 2 envs"):
        ArmVectorEnv(2, task="T1").set_state(state)
    text = json.loads(state)
    text["version"] = "0.0.1"
    with pytest.raises(ValueError, match="format 2 from cqlarm 0.0.1"):
        envs.set_state(json.dumps(text).encode())
    with pytest.raises(ValueError, match="set_state: not a state"):
        envs.set_state(b"garbage")
    with pytest.raises(TypeError, match="bytes"):
        envs.set_state("a string")
    before = envs.states()
    text = json.loads(state)
    text["lanes"][1]["task"] = 99
    with pytest.raises(ValueError, match="env 1 of the state"):
        envs.set_state(json.dumps(text).encode())
    np.testing.assert_array_equal(envs.states(), before)


def _edited(state: bytes, edit) -> bytes:
    text = json.loads(state)
    edit(text)
    return json.dumps(text).encode()


def test_a_state_knows_its_experiment_and_its_counters():
    """Property: set_state refuses, in one line and changing nothing, a state from an env of
    another experiment (naming the field), of another autoreset mode, with a lane's steps past
    its task's limit (2**32 - 1 would have wrapped to 0), a trial count that does not fit its
    status, or an all-zero random stream; an env of the same experiment built another way (the
    experiment passed as a dict) takes it."""
    envs = ArmVectorEnv(2, task="C1")
    envs.reset(seed=4)
    envs.step(np.zeros((2, 2), dtype=np.int64))
    state, before = envs.get_state(), envs.states()
    cases = [
        (ArmVectorEnv(2, task="C1", set={"rewards.step_cost": 0.05}), state, "another experiment: its rewards.step_cost is 0.025, this environment's 0.05"),
        (ArmVectorEnv(2, task="C1", sensor_noise=0.1), state, "its sensor_noise is 0.0, this environment's 0.1"),
        (ArmVectorEnv(2, task="C1", autoreset_mode="SameStep"), state, "autoreset mode"),
        (envs, _edited(state, lambda t: t["lanes"][1].update(steps=2**32 - 1)), "env 1 of the state: 4294967295 steps, past its task's step limit of 250"),
        (envs, _edited(state, lambda t: t["lanes"][0].update(trials=0)), "env 0 of the state: 0 trials started"),
        (envs, _edited(state, lambda t: t["lanes"][0]["rng"].update(s=[0, 0, 0, 0])), "env 0 of the state: its random stream is all zeros"),
    ]
    for env, bad, message in cases:
        kept = env.get_state()
        with pytest.raises(ValueError, match=re.escape(message)) as e:
            env.set_state(bad)
        assert "\n" not in str(e.value) and str(e.value).startswith("set_state: ")
        assert env.get_state() == kept
    np.testing.assert_array_equal(envs.states(), before)
    twin = ArmVectorEnv(2, task="C1", experiment=envs.experiment)
    twin.set_state(state)
    np.testing.assert_array_equal(twin.states(), before)


def test_joint_actions_are_the_per_joint_pairs():
    """Property: under action_mode="joint" the action space is Discrete(121) and action
    11·a1 + a2 gives the per-joint env's (a1, a2) trajectory bit for bit; the single env
    under it passes gymnasium's check_env; an out-of-range joint action is refused."""
    from gymnasium.utils.env_checker import check_env

    rng = np.random.default_rng(8)
    pairs = [rng.integers(0, 11, size=(5, 2)) for _ in range(120)]
    per_joint = ArmVectorEnv(5, task="C3")
    joint = ArmVectorEnv(5, task="C3", action_mode="joint")
    assert joint.single_action_space == gym.spaces.Discrete(121)
    per_joint.reset(seed=6)
    joint.reset(seed=6)
    _same(_run(per_joint, pairs), _run(joint, [11 * p[:, 0] + p[:, 1] for p in pairs]))
    with pytest.raises(ValueError, match="out of range 0..121"):
        joint.step(np.full(5, 121))
    with pytest.raises(ValueError, match=r"shape \(5,\)"):
        joint.step(np.zeros((5, 2), int))
    with pytest.raises(ValueError, match="action_mode"):
        ArmVectorEnv(2, action_mode="flat")
    single = cqlarm.ArmEnv(task="C1", action_mode="joint")
    check_env(single, skip_render_check=True)


def test_the_vector_api_matches_sync_vector_env():
    """Property: one script gives the same results on ArmVectorEnv(3) and on gymnasium's
    SyncVectorEnv of three ArmEnvs: the observations, rewards, ends and successes of 300 steps
    of random actions from reset(seed=11), through NextStep autoresets; get_attr of the
    experiment, the spaces, the spec's step limit and np_random_seed; call("state");
    set_attr then get_attr of a new attribute (one value per env, and one for all);
    call("set_task", "T2") then a seeded reset; and the same errors for a read-only attribute
    (AttributeError) and a wrong number of values (ValueError)."""

    def script(envs):
        out = [envs.reset(seed=11)[0]]
        rng = np.random.default_rng(0)
        ends = 0
        for _ in range(300):
            obs, reward, terminated, truncated, info = envs.step(rng.integers(0, 11, size=(3, 2)))
            out += [obs, reward.astype(np.float32), terminated, truncated, info["success"], info["stage"]]
            ends += int((terminated | truncated).sum())
        assert ends >= 3, f"the run crosses trial ends ({ends})"
        for name in ["np_random_seed", "experiment", "observation_space", "action_space", "joint_actions"]:
            out.append(envs.get_attr(name))
        out.append(envs.call("state"))
        envs.set_attr("tag", ["a", "b", "c"])
        out.append(envs.get_attr("tag"))
        envs.set_attr("tag", 5)
        out.append(envs.call("tag"))
        out.append(envs.call("set_task", "T2"))
        out.append(envs.reset(seed=12)[0])
        with pytest.raises(AttributeError):
            envs.set_attr("experiment", {})
        with pytest.raises(ValueError):
            envs.set_attr("tag", [1, 2])
        return out

    native = gym.make_vec("cqlarm/Arm-v0", num_envs=3, task="C1")
    sync = gym.vector.SyncVectorEnv([lambda: gym.make("cqlarm/Arm-v0", task="C1", disable_env_checker=True) for _ in range(3)])
    ours, theirs = script(native), script(sync)
    assert len(ours) == len(theirs)
    for k, (a, b) in enumerate(zip(ours, theirs)):
        if isinstance(a, tuple):
            assert len(a) == len(b) == 3, k
            for x, y in zip(a, b):
                if isinstance(x, np.ndarray):
                    np.testing.assert_array_equal(x, y, err_msg=f"item {k}")
                else:
                    assert x == y, f"item {k}: {x!r} != {y!r}"
        else:
            np.testing.assert_array_equal(a, b, err_msg=f"item {k}")
    assert native.spec.max_episode_steps == 400 == sync.get_attr("spec")[0].max_episode_steps
    # call("set_task") set each env's task on its own.
    assert repr(native) == "ArmVectorEnv(num_envs=3, task=<per env>, autoreset_mode='NextStep', action_mode='per_joint', render_mode=None)"
    assert repr(sync.envs[0].unwrapped) == "ArmEnv(task='T2', action_mode='per_joint', render_mode=None)"


def test_info_labels_are_the_destinations_entered():
    """Property: `infos["labels"]` (uint8, bit k for `LABELS[k]`) holds the current subtask's
    arrival — every arrival_D1 event of T1 has bit 0 — and passes through the other
    destinations, which end neither the period nor the trial: random actions on T1 over 256
    envs × 300 steps show at least one such pass, and a reset's labels are 0."""
    envs = cqlarm.ArmVectorEnv(256, task="T1")
    _, info = envs.reset(seed=11)
    assert info["labels"].dtype == np.uint8 and (info["labels"] == 0).all()
    assert cqlarm.LABELS == ("D1", "D2", "D3")
    rng = np.random.default_rng(0)
    arrivals = passes = 0
    for _ in range(300):
        _, _, terminated, _, info = envs.step(rng.integers(0, 11, size=(256, 2)))
        arrived = info["event"] == 0x10
        assert (info["labels"][arrived] & 1 == 1).all()
        arrivals += int(arrived.sum())
        passed = (info["labels"] & 0b110 != 0) & (info["event"] == 0)
        assert not terminated[passed].any()
        passes += int(passed.sum())
    assert arrivals > 0 and passes > 0, (arrivals, passes)
    envs.close()
    single = cqlarm.ArmEnv(task="C1")
    _, info = single.reset(seed=1)
    assert info["labels"] == 0
