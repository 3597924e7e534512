"""`ArmVectorEnv`: the batched arm as a gymnasium `VectorEnv` (gymnasium 1.x).

Observation (float32, `OBS` = 22 values a lane): the sensed [θ1, θ̇1, θ2, θ̇2] (rad, rad/s;
under sensor noise the true state plus N(0, σ²) per component), the task one-hot over `TASKS`
(T1, T2, T3, then the twelve composites, C1 = T1T3, C2 = T2T3, C3 = T1T2T3 first), and the
augmenting bits u (bit 0 first: which subtasks are done). The agent is told the task and u,
never the decomposition. Action: `MultiDiscrete([11, 11])`, an index into the paper's position
changes per joint (`env.joint_actions`, rad).

Rewards are the paper's (arrival 0.5 + 0.5·exp(-(|θ̇1|+|θ̇2|)), collision penalty, over-speed
penalty, minus 0.025 a step). `terminations`: a collision or the final arrival; `truncations`:
the step limit (100, 250, 400 steps by the number of subtasks); an arrival at the current
subtask's destination sets its bit and the next subtask begins. `infos` hold per env the
event code (`EVENTS`), the stage (subtasks done), the task index, success, and the labels: the
destinations the hand entered in the step (within the tolerance at some substep), bit k for
`LABELS[k]` = D(k+1) — a reward machine's events, the current subtask's arrival among them and
a pass through any other destination too (which does not end the period) — each with its
gymnasium `_key` mask.

`step` and `reset` return fresh arrays that the next call does not overwrite, as gymnasium's
vector envs do (`copy=True`). `copy=False` returns the persistent numpy buffers the core writes
in place instead (no copy and no allocation a step): then an array kept across steps must be
copied by the caller.
"""

from __future__ import annotations

import dataclasses as _dataclasses
import json as _json
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt
from gymnasium import logger, spaces
from gymnasium.vector import VectorEnv
from gymnasium.vector.utils import batch_space
from gymnasium.vector.vector_env import AutoresetMode

from . import _args, _cqlarm

TASKS: tuple[str, ...] = tuple(_cqlarm.TASKS)
"""The tasks in the observation's one-hot order."""

EVENTS: dict[int, str] = {
    0: "none",
    1: "collision_link1",
    2: "collision_link2",
    3: "collision_both",
    0x10: "arrival_D1",
    0x11: "arrival_D2",
    0x12: "arrival_D3",
    0xFF: "non_finite",
}
"""The event codes of `infos["event"]`."""

INFO_KEYS = ("event", "stage", "task", "success", "labels")

LABELS: tuple[str, ...] = ("D1", "D2", "D3")
"""The propositions of `infos["labels"]`, bit k for `LABELS[k]`: the destinations the hand
entered in the step (a reward machine's events)."""


def _observation_space() -> spaces.Box:
    a, s = np.float32(_cqlarm.ANGLE_BOUND), np.float32(_cqlarm.SPEED_BOUND)
    n_flags = _cqlarm.OBS - 4
    low = np.array([-a, -s, -a, -s] + [0.0] * n_flags, dtype=np.float32)
    high = np.array([a, s, a, s] + [1.0] * n_flags, dtype=np.float32)
    return spaces.Box(low, high, dtype=np.float32)


def _task_spec(task, num_envs: int) -> dict:
    """The core's task choice of `task`: a name (every env), a sequence of names (one per env),
    or a dict {name: weight} (a sampler, drawn at every reset and autoreset)."""
    if not isinstance(task, (str, dict, list, tuple, np.ndarray)):
        raise TypeError(f"task must be a task name, a sequence of names (one per env) or a dict {{name: weight}}, got {task!r}")
    if isinstance(task, str):
        return {"task": np.array([_cqlarm.task_index(task)], dtype=np.uint8)}
    if isinstance(task, dict):
        if not task:
            raise ValueError("task weights: an empty dict")
        weights = [0.0] * len(TASKS)
        for name, w in task.items():
            weights[_cqlarm.task_index(str(name))] += float(w)
        return {"weights": weights}
    names = list(task)
    if len(names) != num_envs:
        raise ValueError(f"task: {len(names)} names for {num_envs} envs")
    return {"task": np.array([_cqlarm.task_index(str(n)) for n in names], dtype=np.uint8)}


def _seed(value: Any, what: str = "seed") -> int:
    """`value` as a seed: an int (not a bool) in [0, 2**64); a TypeError or ValueError naming
    `what` otherwise."""
    return _args.integer(what, value, 0, 2**64, "2**64")


def _experiment_json(experiment: Any) -> str:
    """An experiment dict (a manifest's `experiment`, `env.experiment`) as the core reads it."""
    if not isinstance(experiment, dict):
        raise TypeError(f"experiment must be a dict (a manifest's experiment, e.g. Learner.experiment), got {experiment!r}")
    try:
        return _json.dumps(experiment, allow_nan=False)
    except (TypeError, ValueError) as e:
        raise ValueError(f"experiment: not an experiment as JSON ({e})") from None


def _autoreset_mode(value: Any) -> AutoresetMode:
    """gymnasium's AutoresetMode: a member, its value ("NextStep") or its name ("NEXT_STEP")."""
    if isinstance(value, AutoresetMode):
        return value
    names = {m.value: m for m in AutoresetMode} | {m.name: m for m in AutoresetMode}
    return _args.choice("autoreset_mode", value, names)


def _check_render_mode(render_mode):
    if render_mode is not None and not (isinstance(render_mode, str) and render_mode == "rgb_array"):
        raise ValueError(
            f"render_mode {render_mode!r} is not offered: 'rgb_array' (frames as arrays, e.g. for "
            "gymnasium.wrappers.RecordVideo) or None; no window of its own ('human': gymnasium.make(..., "
            "render_mode='human') shows the rgb_array frames through gymnasium's HumanRendering, which needs pygame)"
        )


class ArmVectorEnv(VectorEnv):
    """`num_envs` two-link arms, each in a trial of its task, stepped in lockstep by the Rust
    core on `threads` threads with the GIL released.

    task: a name ("T1".."T3", "C1".."C3", a sequence such as "T2T1"), one name per env, or a
        dict {name: weight} drawn from at every reset (a sampler; curriculum: change it with
        `set_task` or `reset(options={"task": ...})`).
    world: a world file (TOML); the paper's world without one.
    sensor_noise: σ of the Gaussian noise on each sensed component (default: the experiment's;
        the paper's baseline has none).
    threads: the rayon pool's size (default: every core).
    autoreset_mode: gymnasium's NEXT_STEP (default), SAME_STEP or DISABLED.
    set: {"rewards.step_cost": 0.05, ...}: any experiment parameter (`cqlarm sweep --set`).
    copy: True (the default): fresh arrays from every step and reset; False: the persistent
        buffers, overwritten by the next call (faster; copy what you keep).
    action_mode: "per_joint" (MultiDiscrete([11, 11]), an action index per joint) or "joint"
        (Discrete(121): 11·a1 + a2, for off-the-shelf DQN code).
    experiment: the experiment to take the arm, world, rewards, step limits and noise from (a
        manifest's `experiment`, e.g. `Learner.experiment`); the paper's baseline without one.
        `world`, `sensor_noise` and `set` apply on top of it.
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": ["rgb_array"], "render_fps": 20}

    def __init__(
        self,
        num_envs: int,
        task: str | Sequence[str] | Mapping[str, float] = "C1",
        world: str | None = None,
        sensor_noise: float | None = None,
        threads: int | None = None,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        set: Mapping[str, Any] | None = None,
        copy: bool = True,
        render_mode: str | None = None,
        render_width: int = 256,
        render_height: int = 256,
        experiment: dict[str, Any] | None = None,
        action_mode: str = "per_joint",
    ) -> None:
        num_envs = _args.integer("num_envs", num_envs, 1, 2**63, "2**63")
        _check_render_mode(render_mode)
        mode = _autoreset_mode(autoreset_mode)
        size = (_args.integer("render_width", render_width, 0, 2**32, "2**32"), _args.integer("render_height", render_height, 0, 2**32, "2**32"))
        noise = None if sensor_noise is None else _args.number("sensor_noise", sensor_noise)
        if threads is not None:
            threads = _args.integer("threads", threads, 1, 2**32, "2**32")
        action_mode = _args.choice("action_mode", action_mode, {"per_joint": "per_joint", "joint": "joint"})
        _args.boolean("copy", copy)
        if set is not None and not isinstance(set, dict):
            raise TypeError(f"set must be a dict {{parameter: value}}, got {set!r}")
        spec = _task_spec(task, int(num_envs)) if int(num_envs) > 0 else {}
        sets = [f"{k}={v}" for k, v in (set or {}).items()]
        first = {"task": int(spec["task"][0])} if "task" in spec else {"weights": spec.get("weights")}
        self._core = _cqlarm.VecEnv(
            int(num_envs),
            autoreset=mode.value,
            sensor_noise=noise,
            world=None if world is None else str(world),
            sets=sets,
            threads=threads,
            experiment_json=None if experiment is None else _experiment_json(experiment),
            frame_size=size,
            **first,
        )
        if "task" in spec and len(spec["task"]) > 1:
            self._core.set_task(task=spec["task"])
        self.num_envs = int(num_envs)
        self.render_mode = render_mode
        self.copy = copy
        self.single_observation_space = _observation_space()
        per_joint = len(self._core.actions)
        self.action_mode = action_mode
        self.single_action_space: spaces.Space[Any] = (
            spaces.MultiDiscrete([per_joint] * 2) if action_mode == "per_joint" else spaces.Discrete(per_joint * per_joint)
        )
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.joint_actions = np.array(self._core.actions, dtype=np.float32)
        self.experiment = _json.loads(self._core.experiment_json)
        """The arm, world, rewards, step limits and noise the envs run (as a manifest's experiment)."""
        # Frames at the control rate: one a step, in the arm's real time.
        fps = 1.0 / self.experiment["arm"]["control_period"]
        self.metadata = {**type(self).metadata, "autoreset_mode": mode, "render_fps": int(round(fps))}
        self._buf = self._core.buffers()
        self._all = np.ones(self.num_envs, dtype=bool)
        self._seeded = False
        # Each env's seed (of its last seeded reset), for get_attr("np_random_seed").
        self._env_seeds = np.zeros(self.num_envs, dtype=np.uint64)
        self._views: list[_EnvView] | None = None
        self._task_text = _task_text(task)
        self._spec = None
        # What rebuilds this env (pickle, deepcopy): its resolved experiment stands for the
        # world, the noise and the overrides; the task choice travels in the state.
        self._args = dict(
            num_envs=self.num_envs,
            threads=threads,
            autoreset_mode=mode,
            copy=copy,
            render_mode=render_mode,
            render_width=size[0],
            render_height=size[1],
            experiment=self.experiment,
            action_mode=action_mode,
        )

    # -- gymnasium's API ---------------------------------------------------------------------

    def reset(self, *, seed: int | list[int] | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Starts a trial on every env (or those of `options["reset_mask"]`). `seed`: an int
        (env i gets seed + i), or one int per env; without one a lane's stream goes on (the first
        reset draws seeds from the OS). `options["task"]`: as the constructor's `task`, for the
        envs reset. `options["held_out_start"]`: k puts env i on `cqlarm eval`'s held-out start
        k + i of its task, with eval's sensor noise (instead of a seed): a learner's greedy
        actions then run eval's trials (`cqlarm.Learner`)."""
        self._live("reset")
        if options is not None and not isinstance(options, dict):
            raise TypeError(f"options must be a dict, got {options!r}")
        options = dict(options or {})
        mask = options.pop("reset_mask", None)
        task = options.pop("task", None)
        held_out = options.pop("held_out_start", None)
        if options:
            raise ValueError(f"unknown reset options {sorted(options)}: reset_mask, task and held_out_start")
        if held_out is not None:
            if seed is not None:
                raise ValueError("reset: give a seed or options['held_out_start'], not both")
            if isinstance(held_out, bool) or not isinstance(held_out, (int, np.integer)) or held_out < 0:
                raise ValueError(f"options['held_out_start'] must be a non-negative int, got {held_out!r}")
            seeds = None
        else:
            seeds = self._seeds(seed)
        if isinstance(seed, (int, np.integer)) and not isinstance(seed, (bool, np.bool_)):
            super().reset(seed=int(seed))
        elif seed is not None:
            # One seed per env: np_random from all of them, np_random_seed the tuple of them.
            values = [int(v) for v in seeds]
            self._np_random = np.random.Generator(np.random.PCG64(np.random.SeedSequence(values)))
            self._np_random_seed = tuple(values)  # type: ignore[assignment]
        if mask is not None:
            mask = np.asarray(mask)
            if mask.dtype != np.bool_ or mask.shape != (self.num_envs,):
                raise ValueError(f"reset_mask must be a bool array of shape ({self.num_envs},), got {mask.dtype} {mask.shape}")
            mask = np.ascontiguousarray(mask)
        if task is not None:
            self.set_task(task, mask)
        if held_out is not None:
            self._core.reset(mask=mask, held_out_start=int(held_out))
        else:
            self._core.reset(seeds=seeds, mask=mask)
            if seeds is not None:
                self._env_seeds = np.where(self._all if mask is None else mask, seeds, self._env_seeds)
        self._seeded = True
        b = self._buf
        which = self._all if mask is None else mask
        info = {}
        for k in INFO_KEYS:
            info[k] = self._out(b[k])
            info["_" + k] = which.copy() if mask is not None else self._out(self._all)
        return self._out(b["obs"]), info

    def step(self, actions: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """One control period (0.05 s, 25 RK4 substeps) of every env; `actions` an integer
        array of shape (num_envs, 2), or (num_envs,) of joint indices 11·a1 + a2 under
        `action_mode="joint"`."""
        self._live("step")
        a = np.asarray(actions)
        if a.dtype.kind not in "iu":
            raise TypeError(f"actions must be integer action indices, got dtype {a.dtype}")
        if self.action_mode == "joint":
            if a.shape != (self.num_envs,):
                raise ValueError(f"actions must have shape ({self.num_envs},) under action_mode='joint', got {a.shape}")
            n = len(self.joint_actions)
            if ((a < 0) | (a >= n * n)).any():
                raise ValueError(f"a joint action out of range 0..{n * n}: {a[(a < 0) | (a >= n * n)][0]}")
            a = np.stack([a // n, a % n], axis=1)
        if a.shape != (self.num_envs, 2):
            raise ValueError(f"actions must have shape ({self.num_envs}, 2), got {a.shape}")
        if a.dtype.kind == "u" and a.size and a.max() > np.iinfo(np.int64).max:
            k = int(np.argmax(a.reshape(-1) > np.iinfo(np.int64).max))
            raise ValueError(f"env {k // 2}: action {a.reshape(-1)[k]} out of range 0..{len(self.joint_actions)}")
        self._core.step(np.ascontiguousarray(a, dtype=np.int64))
        b = self._buf
        info = {}
        for k in INFO_KEYS:
            info[k] = self._out(b[k])
            info["_" + k] = self._out(self._all)
        if self.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP:
            m = self._out(b["final_mask"])
            info["final_obs"] = self._out(b["final_obs"])
            info["_final_obs"] = m
            final = {}
            for k in INFO_KEYS:
                final[k] = self._out(b["final_" + k])
                final["_" + k] = m
            info["final_info"] = final
            info["_final_info"] = m
        return self._out(b["obs"]), self._out(b["reward"]), self._out(b["terminated"]), self._out(b["truncated"]), info

    def render(self, env_ids: int | Sequence[int] | np.ndarray | None = None) -> np.ndarray | None:
        """The frames of the envs `env_ids` (default: env 0) now, batch-first: a new
        (len(env_ids), height, width, 3) uint8 array (EnvPool's shape), drawn by the Rust core
        on the CPU. Each shows the arm, the obstacles, the destinations with the current one
        ringed, the task and stage, and the end effector's trail over the frames rendered since
        the env's trial began. `None` without `render_mode="rgb_array"`, as gymnasium's envs."""
        if self.render_mode is None:
            logger.warn("render() without a render_mode: pass render_mode='rgb_array' to the constructor")
            return None
        self._live("render")
        ids = [0] if env_ids is None else _args.ids("env_ids", env_ids, self.num_envs)
        return self._core.render(ids)

    def close_extras(self, **kwargs):
        self._core = None

    def call(self, name: str, *args: Any, **kwargs: Any) -> tuple[Any, ...]:
        """gymnasium's `call`: for every env, its attribute `name` as an `ArmEnv` would have
        it, called with `args` and `kwargs` where it is a method (e.g. `call("state")`,
        `call("set_task", "T2")`, `call("render")`), else its value. An attribute set with
        `set_attr` is returned as set."""
        self._live("call")
        return tuple(_attribute(view, name, args, kwargs) for view in self._env_views())

    def get_attr(self, name: str) -> tuple[Any, ...]:
        """gymnasium's `get_attr`: every env's attribute `name` (see `call`)."""
        return self.call(name)

    def set_attr(self, name: str, values: list[Any] | tuple[Any, ...] | Any) -> None:
        """gymnasium's `set_attr`: sets attribute `name` of every env (one value per env in a
        list or tuple, else the same value for all). An `ArmEnv` attribute that cannot be set
        (`experiment`, `observation_space`, ...) raises AttributeError, as on an `ArmEnv`."""
        self._live("set_attr")
        if not isinstance(values, (list, tuple)):
            values = [values] * self.num_envs
        if len(values) != self.num_envs:
            raise ValueError(f"set_attr: {len(values)} values for {self.num_envs} envs (one per env, or a single value)")
        for view, value in zip(self._env_views(), values):
            setattr(view, name, value)

    @property
    def spec(self) -> Any:
        """The registration's EnvSpec (set by `gymnasium.make_vec`), with `max_episode_steps`
        the longest trial of any task (`step_limits`) unless one was given."""
        return self._spec

    @spec.setter
    def spec(self, value: Any) -> None:
        self._spec = _with_step_limit(value, self.experiment)

    def __repr__(self) -> str:
        return (
            f"ArmVectorEnv(num_envs={self.num_envs}, task={self._task_text}, autoreset_mode="
            f"{self.metadata['autoreset_mode'].value!r}, action_mode={self.action_mode!r}, render_mode={self.render_mode!r})"
        )

    # -- beyond gymnasium --------------------------------------------------------------------

    def set_task(self, task: str | Sequence[str] | Mapping[str, float], mask: npt.ArrayLike | None = None) -> None:
        """Sets the task choice (a name, one name per env, or {name: weight}) of the envs in
        `mask` (every env without one), from their next reset or autoreset."""
        self._live("set_task")
        spec = _task_spec(task, self.num_envs)
        if mask is not None:
            mask = np.ascontiguousarray(np.asarray(mask, dtype=bool))
        self._core.set_task(mask=mask, **spec)
        self._task_text = _task_text(task) if mask is None or mask.all() else "<per env>"

    def states(self) -> np.ndarray:
        """The true (noise-free) [θ1, θ̇1, θ2, θ̇2] of every env, a new (num_envs, 4) array."""
        self._live("states")
        return self._core.states()

    def get_state(self) -> bytes:
        """Every env's full state — the true arm state (to the bit), the trial (task, stage
        bits, steps), the task choice, the random stream and whether it must reset — as bytes
        (`cqlarm::env::EnvState`, JSON, format 1). `set_state` on an env of the same
        experiment and number of envs continues exactly as this one would under the same
        actions."""
        self._live("get_state")
        return self._core.get_state()

    def set_state(self, state: bytes) -> None:
        """Puts every env in `state` (from `get_state`). A state of another format, cqlarm
        version or number of envs is refused with a one-line ValueError, changing nothing.
        Frame trails start afresh."""
        self._live("set_state")
        if not isinstance(state, (bytes, bytearray)):
            raise TypeError(f"state must be the bytes get_state returned, got {type(state).__name__}")
        self._core.set_state(bytes(state))
        self._seeded = True

    def __getstate__(self) -> dict[str, Any]:
        """Pickle and deepcopy: the constructor's arguments, the state, the np_random."""
        self._live("pickle")
        return {
            "args": self._args,
            "state": self.get_state(),
            "np_random": getattr(self, "_np_random", None),
            "np_random_seed": getattr(self, "_np_random_seed", None),
            "seeded": self._seeded,
            "env_seeds": self._env_seeds,
            "task_text": self._task_text,
            "spec": self._spec,
        }

    def __setstate__(self, d: dict[str, Any]) -> None:
        self.__init__(**d["args"])  # type: ignore[misc]
        self.set_state(d["state"])
        self._seeded = d["seeded"]
        if d["np_random"] is not None:
            self._np_random = d["np_random"]
        self._np_random_seed = d["np_random_seed"]
        self._env_seeds, self._task_text, self._spec = d["env_seeds"].copy(), d["task_text"], d["spec"]

    def _seeds(self, seed):
        if seed is None:
            if self._seeded:
                return None
            seed = int(np.random.SeedSequence().generate_state(1, np.uint64)[0] >> np.uint64(1))
        if isinstance(seed, (int, np.integer)) and not isinstance(seed, (bool, np.bool_)):
            seed = int(seed)
            if not 0 <= seed <= 2**64 - self.num_envs:
                raise ValueError(
                    f"seed must be in [0, 2**64 - num_envs] (env i gets seed + i, below 2**64), got {seed} for {self.num_envs} envs"
                )
            seeds = np.arange(self.num_envs, dtype=np.uint64) + np.uint64(seed)
        elif isinstance(seed, (list, tuple, np.ndarray)):
            values = list(seed)
            if len(values) != self.num_envs:
                raise ValueError(f"seed: {len(values)} seeds for {self.num_envs} envs")
            seeds = np.array([_seed(v, "seed: every seed") for v in values], dtype=np.uint64)
        else:
            raise TypeError(f"seed must be an int, one int per env, or None, got {seed!r}")
        return np.ascontiguousarray(seeds)

    def _env_views(self) -> list[_EnvView]:
        if self._views is None:
            self._views = [_EnvView(self, i) for i in range(self.num_envs)]
        return self._views

    def _live(self, what: str):
        if self._core is None:
            raise RuntimeError(f"{what}() after close(): the environment is closed")

    def _out(self, a):
        return a.copy() if self.copy else a


def _task_text(task: Any) -> str:
    """A task choice as a repr shows it."""
    text = repr(list(task) if isinstance(task, (tuple, np.ndarray)) else task)
    return text if len(text) <= 60 else text[:56] + " ...]"


def _with_step_limit(spec: Any, experiment: dict[str, Any]) -> Any:
    """`spec` with `max_episode_steps` the longest trial of the experiment's step limits,
    where it has none (a trial of a shorter task ends before it, truncated)."""
    if spec is None or spec.max_episode_steps is not None:
        return spec
    return _dataclasses.replace(spec, max_episode_steps=max(experiment["step_limits"].values()))


def _attribute(view: Any, name: str, args: tuple[Any, ...], kwargs: dict[str, Any]) -> Any:
    if name.startswith("_"):
        raise AttributeError(f"{name!r} is private")
    value = getattr(view, name)
    return value(*args, **kwargs) if callable(value) else value


class _EnvView:
    """Env i of an `ArmVectorEnv` as `call`, `get_attr` and `set_attr` see it: the attributes
    and methods an `ArmEnv` has, answered for that env, and any attribute set on it."""

    def __init__(self, vec: ArmVectorEnv, i: int) -> None:
        self._vec, self._i = vec, i

    @property
    def experiment(self) -> dict[str, Any]:
        return self._vec.experiment

    @property
    def joint_actions(self) -> np.ndarray:
        return self._vec.joint_actions

    @property
    def observation_space(self) -> spaces.Space[Any]:
        return self._vec.single_observation_space

    @property
    def action_space(self) -> spaces.Space[Any]:
        return self._vec.single_action_space

    @property
    def render_mode(self) -> str | None:
        return self._vec.render_mode

    @property
    def metadata(self) -> dict[str, Any]:
        return {"render_modes": ["rgb_array"], "render_fps": self._vec.metadata["render_fps"]}

    @property
    def spec(self) -> Any:
        return self._vec.spec

    @property
    def np_random_seed(self) -> int:
        """The seed of the env's last seeded reset."""
        return int(self._vec._env_seeds[self._i])

    def state(self) -> np.ndarray:
        """The env's true [θ1, θ̇1, θ2, θ̇2] (as `ArmEnv.state`)."""
        return self._vec.states()[self._i]

    def render(self) -> np.ndarray | None:
        """The env's frame now (as `ArmEnv.render`)."""
        if self._vec.render_mode is None:
            return self._vec.render()
        return self._vec.render([self._i])[0]

    def set_task(self, task: str | Mapping[str, float]) -> None:
        """The env's task choice from its next reset (as `ArmEnv.set_task`)."""
        mask = np.zeros(self._vec.num_envs, dtype=bool)
        mask[self._i] = True
        self._vec.set_task(task, mask)
