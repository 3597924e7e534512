"""Frames from Python (`render_mode="rgb_array"`): the single env's (H, W, 3) frame, the vector
env's batch-first frames, gymnasium's RecordVideo writing a video, and the errors."""

import gymnasium as gym
import numpy as np
import pytest

import cqlarm


def test_single_env_renders_rgb_frames_at_the_control_rate():
    env = gym.make("cqlarm/Arm-v0", task="C1", render_mode="rgb_array")
    assert env.metadata["render_fps"] == 20
    env.reset(seed=3)
    first = env.render()
    assert first.shape == (256, 256, 3) and first.dtype == np.uint8
    for _ in range(5):
        env.step(np.array([10, 0]))
    moved = env.render()
    assert (moved != first).any(), "the arm moved, and so did its picture"
    again = gym.make("cqlarm/Arm-v0", task="C1", render_mode="rgb_array")
    again.reset(seed=3)
    np.testing.assert_array_equal(again.render(), first)


def test_vector_env_renders_batch_first():
    envs = cqlarm.ArmVectorEnv(4, task=["T1", "T2", "C1", "C3"], render_mode="rgb_array", render_width=96, render_height=64)
    assert envs.metadata["render_fps"] == 20
    envs.reset(seed=0)
    frames = envs.render([1, 3])
    assert frames.shape == (2, 64, 96, 3) and frames.dtype == np.uint8
    assert envs.render().shape == (1, 64, 96, 3), "env 0 by default"
    np.testing.assert_array_equal(envs.render([3])[0], frames[1])
    with pytest.raises(ValueError, match="out of range"):
        envs.render([4])
    # An id is an int: 1.7 and True are refused, not read as env 1.
    for bad in (1.7, True, [0.0], np.array([1.0])):
        with pytest.raises(TypeError, match="env_ids must be ints"):
            envs.render(bad)
    assert envs.render(np.int64(3)).shape == (1, 64, 96, 3)


def test_render_without_a_mode_gives_none_and_human_is_refused():
    envs = cqlarm.ArmVectorEnv(2, task="T1")
    envs.reset(seed=0)
    with pytest.warns(UserWarning):
        assert envs.render() is None
    # No window of its own: gym.make(render_mode="human") wraps the rgb_array frames in
    # gymnasium's HumanRendering (pygame), as for any env that offers only rgb_array.
    for make in (lambda: cqlarm.ArmVectorEnv(2, render_mode="human"), lambda: cqlarm.ArmEnv(render_mode="human")):
        with pytest.raises(ValueError, match="not offered"):
            make()


def test_record_video_writes_a_video(tmp_path):
    pytest.importorskip("moviepy", reason="RecordVideo needs moviepy (the test extra)")
    env = gym.wrappers.RecordVideo(
        gym.make("cqlarm/Arm-v0", task="T1", render_mode="rgb_array"), str(tmp_path), episode_trigger=lambda e: True, disable_logger=True
    )
    env.reset(seed=1)
    for _ in range(30):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            break
    env.close()
    videos = list(tmp_path.glob("*.mp4"))
    assert videos and videos[0].stat().st_size > 1000, videos
