"""`ArmEnv` (`gymnasium.make("cqlarm/Arm-v0", task="C1")`): one arm, a `gymnasium.Env` over a
one-lane `ArmVectorEnv` (the same core, spaces, rewards and ends; see `cqlarm.vector`).
`gymnasium.make_vec("cqlarm/Arm-v0", num_envs=n)` picks the native `ArmVectorEnv`."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np
import numpy.typing as npt
from gymnasium.vector.vector_env import AutoresetMode

from .vector import INFO_KEYS, ArmVectorEnv, _check_render_mode, _seed, _task_text, _with_step_limit


class ArmEnv(gym.Env):
    metadata = {"render_modes": ["rgb_array"], "render_fps": 20}

    def __init__(
        self,
        task: str | Mapping[str, float] = "C1",
        world: str | None = None,
        sensor_noise: float | None = None,
        set: Mapping[str, Any] | None = None,
        render_mode: str | None = None,
        render_width: int = 256,
        render_height: int = 256,
        experiment: dict[str, Any] | None = None,
        action_mode: str = "per_joint",
    ) -> None:
        _check_render_mode(render_mode)
        self._vec = ArmVectorEnv(
            1,
            task=task,
            world=world,
            sensor_noise=sensor_noise,
            set=set,
            experiment=experiment,
            action_mode=action_mode,
            threads=1,
            autoreset_mode=AutoresetMode.DISABLED,
            copy=True,
            render_mode=render_mode,
            render_width=render_width,
            render_height=render_height,
        )
        self.metadata = {**type(self).metadata, "render_fps": self._vec.metadata["render_fps"]}
        self.observation_space = self._vec.single_observation_space
        self.action_space = self._vec.single_action_space
        self.joint_actions = self._vec.joint_actions
        self.render_mode = render_mode
        self._started = False
        self._task_text = _task_text(task)
        self._spec = None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        if seed is not None:
            seed = _seed(seed)
        super().reset(seed=seed)
        held_out = (options or {}).get("held_out_start") is not None
        if seed is None and not self._started and not held_out:
            # The first reset without a seed: one from the env's np_random (seeded from the OS).
            seed = int(self.np_random.integers(0, 2**63 - 1))
        obs, info = self._vec.reset(seed=None if seed is None else [seed], options=options)
        # A held-out start is not a seed: the next reset without one goes on from its stream.
        self._started = True
        return obs[0], self._one(info)

    def step(self, action: npt.ArrayLike) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        a = np.asarray(action)
        if a.dtype.kind not in "iu":
            raise TypeError(f"action must be integer action indices, got dtype {a.dtype}")
        want = (2,) if self._vec.action_mode == "per_joint" else ()
        if a.shape != want:
            raise ValueError(f"action must have shape {want} under action_mode={self._vec.action_mode!r}, got {a.shape}")
        obs, reward, terminated, truncated, info = self._vec.step(a.reshape(1, *want))
        return obs[0], float(reward[0]), bool(terminated[0]), bool(truncated[0]), self._one(info)

    def render(self) -> np.ndarray | None:
        """The frame now: a new (height, width, 3) uint8 array (`render_mode="rgb_array"`)."""
        if self.render_mode is None:
            return self._vec.render()
        return self._vec.render([0])[0]

    def close(self) -> None:
        self._vec.close()
        super().close()

    # -- beyond gymnasium, as the vector env -------------------------------------------------

    @property
    def experiment(self) -> dict[str, Any]:
        """The arm, world, rewards, step limits and noise the env runs (a manifest's experiment)."""
        return self._vec.experiment

    def set_task(self, task: str | Mapping[str, float]) -> None:
        """The task choice (a name, or {name: weight}) from the next reset."""
        self._vec.set_task(task)
        self._task_text = _task_text(task)

    def get_state(self) -> bytes:
        """The env's full state as bytes (`ArmVectorEnv.get_state`'s, for one env): the true
        arm state to the bit, the trial, the task choice and the random stream."""
        return self._vec.get_state()

    def set_state(self, state: bytes) -> None:
        """Puts the env in `state` (from `get_state` of an `ArmEnv` of the same experiment):
        from here it runs as that env would under the same actions. A state of another
        experiment, format or version, or with counters out of range, is refused with a
        one-line ValueError, changing nothing."""
        self._vec.set_state(state)
        self._started = True

    @property
    def spec(self) -> Any:
        """The registration's EnvSpec (set by `gymnasium.make`), with `max_episode_steps` the
        longest trial of any task (`step_limits`) unless one was given."""
        return self._spec

    @spec.setter
    def spec(self, value: Any) -> None:
        self._spec = _with_step_limit(value, self.experiment)

    def __repr__(self) -> str:
        return f"ArmEnv(task={self._task_text}, action_mode={self._vec.action_mode!r}, render_mode={self.render_mode!r})"

    def state(self) -> np.ndarray:
        """The true (noise-free) [θ1, θ̇1, θ2, θ̇2], a new (4,) array."""
        return self._vec.states()[0]

    @staticmethod
    def _one(info):
        return {k: info[k][0].item() for k in INFO_KEYS}
