"""Property-based checks of the Python face (hypothesis, derandomised: a fixed seed and a
bounded number of examples, so `.ci/run` sees the same cases every time).

The property, for the constructors, `reset`, `step`, `render`, `set_state`, `Learner.act` and
`sweep`, each given arbitrary values for one argument at a time: the call either returns what
the docs allow, or raises a one-line TypeError, ValueError or MemoryError that names the
argument. Anything else — an OverflowError, a KeyError, a Rust panic, a dead interpreter —
fails the test."""

import json

import hypothesis.strategies as st
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings

import cqlarm
from cqlarm import ArmVectorEnv

SETTINGS = settings(derandomize=True, max_examples=150, deadline=None, suppress_health_check=list(HealthCheck), database=None)

# Values of every kind a caller might pass by mistake. Integers avoid the band where a valid
# size would only be slow (a million envs or threads, a thousand-learner sweep): those are
# valid, and not what this test is about.
INTS = st.one_of(st.integers(-(2**70), 8), st.integers(2**24 + 1, 2**70), st.sampled_from([2**31, 2**32, 2**63, 2**64, 2**64 - 1]))
ANYTHING = st.one_of(
    st.none(),
    st.booleans(),
    INTS,
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=6),
    st.lists(st.integers(-3, 30), max_size=4),
    st.dictionaries(st.text(max_size=4), st.integers(-2, 2), max_size=2),
    st.sampled_from([np.float32(1.5), np.int64(3), np.uint64(2**64 - 1), np.bool_(True), np.array([1, 2]), b"bytes", 1j]),
)


# What a JSON file can hold.
JSON = st.one_of(st.none(), st.booleans(), INTS, st.floats(allow_nan=False), st.text(max_size=6), st.lists(st.integers(-3, 30), max_size=4))


def outcome(call, *names):
    """call(), or the exception it raised, after checking that the exception is one the
    property allows: TypeError, ValueError or MemoryError, one line, naming one of `names`."""
    try:
        return call()
    except (TypeError, ValueError, MemoryError) as e:
        message = str(e)
        assert type(e) in (TypeError, ValueError, MemoryError), f"{type(e).__name__}: {message}"
        assert "\n" not in message, f"{names}: a message of more than one line: {message!r}"
        assert any(n in message for n in names), f"none of {names} is named in {type(e).__name__}: {message!r}"
        return e


CONSTRUCTOR = {
    "num_envs": INTS,
    "task": st.one_of(ANYTHING, st.sampled_from(["T4", "C9", "", "T1T1", ["T1", "T2"], {"T1": -1}, {"T9": 1}, {}])),
    "sensor_noise": ANYTHING,
    "threads": ANYTHING,
    "autoreset_mode": ANYTHING,
    "copy": ANYTHING,
    "render_mode": ANYTHING,
    "render_width": ANYTHING,
    "render_height": ANYTHING,
    "action_mode": ANYTHING,
    "set": st.one_of(ANYTHING, st.dictionaries(st.sampled_from(["rewards.step_cost", "step_limits.one", "arm.l1", "nope"]), ANYTHING, min_size=1, max_size=1)),
    "world": st.one_of(st.none(), st.text(max_size=6), st.just("/nonexistent.toml")),
    "experiment": st.one_of(ANYTHING, st.just({"arm": 1})),
}


@SETTINGS
@given(st.sampled_from(sorted(CONSTRUCTOR)).flatmap(lambda name: st.tuples(st.just(name), CONSTRUCTOR[name])))
def test_the_constructor_names_a_bad_argument(case):
    name, value = case
    args = {"num_envs": 2, name: value}
    env = outcome(lambda: ArmVectorEnv(**args), name)
    if isinstance(env, ArmVectorEnv):
        obs, _ = env.reset(seed=0)
        assert obs.shape == (env.num_envs, cqlarm._cqlarm.OBS)
        env.close()


@pytest.fixture(scope="module")
def envs():
    e = ArmVectorEnv(3, task="C1", render_mode="rgb_array", render_width=32, render_height=32)
    e.reset(seed=0)
    return e


@SETTINGS
@given(st.one_of(ANYTHING, st.lists(INTS, min_size=3, max_size=3)))
def test_reset_names_a_bad_seed(envs, seed):
    got = outcome(lambda: envs.reset(seed=seed), "seed")
    if not isinstance(got, Exception):
        assert got[0].shape == (3, cqlarm._cqlarm.OBS)


OPTIONS = st.one_of(ANYTHING, st.dictionaries(st.sampled_from(["reset_mask", "task", "held_out_start", "x"]), ANYTHING, min_size=1, max_size=1))


@SETTINGS
@given(OPTIONS)
def test_reset_names_a_bad_option(envs, options):
    # A bad option is named by its key or as one of the options.
    keys = [k for k in options if isinstance(k, str)] if isinstance(options, dict) else []
    seed = None if isinstance(options, dict) and "held_out_start" in options else 0
    got = outcome(lambda: envs.reset(seed=seed, options=options), "options", *keys)
    if not isinstance(got, Exception):
        assert got[0].shape == (3, cqlarm._cqlarm.OBS)
    envs.reset(seed=0)


def _array(dtype, shape, value):
    """An array of `shape` filled with `value`, clipped to what `dtype` holds."""
    kind = np.dtype(dtype).kind
    if kind in "iu":
        info = np.iinfo(dtype)
        return np.full(shape, min(max(value, int(info.min)), int(info.max)), dtype=dtype)
    return np.full(shape, value % 13 if kind == "f" else value % 2, dtype=dtype)


ACTIONS = st.one_of(
    ANYTHING,
    st.builds(
        _array,
        st.sampled_from([np.int8, np.int64, np.uint64, np.uint8, np.float32, np.bool_]),
        st.sampled_from([(3, 2), (3,), (2, 2), (3, 2, 1), ()]),
        st.one_of(st.integers(-2, 12), st.integers(-(2**64), 2**64)),
    ),
)


@SETTINGS
@given(ACTIONS)
def test_step_names_a_bad_action(envs, actions):
    got = outcome(lambda: envs.step(actions), "action")
    if not isinstance(got, Exception):
        obs, reward, terminated, truncated, info = got
        assert obs.shape == (3, cqlarm._cqlarm.OBS) and reward.shape == (3,)


@SETTINGS
@given(st.one_of(ANYTHING, st.lists(INTS, max_size=3)))
def test_render_names_a_bad_env_id(envs, env_ids):
    got = outcome(lambda: envs.render(env_ids), "env")
    if not isinstance(got, Exception):
        assert got.dtype == np.uint8 and got.shape[1:] == (32, 32, 3)


def _edits(state: bytes):
    """A state with one field of its JSON replaced by an arbitrary value."""
    text = json.loads(state)
    paths = [("format",), ("version",), ("autoreset",), ("rules", "sensor_noise"), ("rules", "arm", "l1"), ("lanes",)]
    for field in ["task", "augm", "steps", "fixed_task", "cumulative_weights", "status", "trials", "state_bits", "rng"]:
        paths.append(("lanes", 1, field))
    values = st.one_of(JSON, st.just([0, 0, 0, 0]), st.just({"s": [0, 0, 0, 0]}), st.just(2**32 - 1), st.just(2**64))

    def edit(path_value):
        path, value = path_value
        t = json.loads(json.dumps(text))
        at = t
        for k in path[:-1]:
            at = at[k]
        at[path[-1]] = value
        return json.dumps(t).encode()

    return st.tuples(st.sampled_from(paths), values).map(edit)


@SETTINGS
@given(st.data())
def test_set_state_refuses_an_edited_state_in_one_line(envs, data):
    envs.reset(seed=0)
    state = envs.get_state()
    bad = data.draw(st.one_of(_edits(state), ANYTHING))
    got = outcome(lambda: envs.set_state(bad), "state")
    if isinstance(got, Exception):
        assert envs.get_state() == state, "a refused state changes nothing"


@pytest.fixture(scope="module")
def learner(run):
    return cqlarm.Learner.load(run)


OBS = st.one_of(
    ANYTHING,
    st.tuples(st.sampled_from([np.float32, np.float64, np.int64]), st.sampled_from([(2, 22), (22,), (2, 21), (0, 22), (2, 22, 1)]), st.floats(allow_nan=True)).map(
        lambda t: np.full(t[1], 0 if np.dtype(t[0]).kind == "i" and not np.isfinite(t[2]) else t[2]).astype(t[0])
    ),
)


@SETTINGS
@given(st.one_of(st.tuples(st.just("obs"), OBS), st.tuples(st.just("explore"), ANYTHING)))
def test_act_names_a_bad_argument(learner, case):
    name, value = case
    args = {"obs": np.zeros((2, 22), np.float32), "explore": False, name: value}
    if name == "explore":
        args["obs"][:, 4 + cqlarm.TASKS.index("C1")] = 1.0
    got = outcome(lambda: learner.act(**args), name)
    if not isinstance(got, Exception):
        actions, modules = got
        assert actions.shape == (len(modules), 2)


SWEEP = {
    "seeds": st.one_of(ANYTHING, st.sampled_from([0, 1, 100_001, 2**64])),
    "first_seed": st.one_of(ANYTHING, st.sampled_from([2**64 - 1, 2**64])),
    "scale": ANYTHING,
    "checkpoint_every": ANYTHING,
    "threads": ANYTHING,
    "shard": st.one_of(ANYTHING, st.sampled_from(["1/2", "0/2", "3/2", "a/b", "1/0"])),
    "presets": st.one_of(ANYTHING, st.sampled_from(["nope", ["baseline", "nope"], []])),
    "set": st.one_of(ANYTHING, st.dictionaries(st.sampled_from(["schedule.trials_per_cycle", "eval_starts", "nope"]), ANYTHING, min_size=1, max_size=1)),
    "resume": ANYTHING,
    "progress": ANYTHING,
}
TINY = {"schedule.trials_per_cycle": 4, "schedule.cycles_elemental": 1, "schedule.cycles_composite": 1, "eval_starts": 1}


@settings(SETTINGS, max_examples=60)
@given(st.sampled_from(sorted(SWEEP)).flatmap(lambda name: st.tuples(st.just(name), SWEEP[name])))
def test_sweep_names_a_bad_argument(tmp_path_factory, case):
    name, value = case
    args = {"out": tmp_path_factory.mktemp("sweep"), "presets": ["baseline"], "seeds": 1, "set": TINY, "progress": False, name: value}
    if name == "set" and isinstance(value, dict):
        args["set"] = {**TINY, **value}
    if name == "seeds" and isinstance(value, int) and not isinstance(value, bool) and 1 < value <= 100_000:
        args["seeds"] = 2
    got = outcome(lambda: cqlarm.sweep(**args), name)
    if not isinstance(got, Exception):
        assert got.kind == "sweep"
