"""Rendering an environment episode: rgb_array frames and the GIF helper."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from hapticsim.cli import main
from hapticsim.envs import PipeInsertionEnv
from hapticsim.envs.recording import record_episode, scripted_policy
from hapticsim.envs.vec_env import PipeInsertionVecEnv


def test_rgb_array_frames_change_as_the_pipe_moves() -> None:
    env = PipeInsertionEnv(condition="fixed", render_mode="rgb_array")
    env.reset(seed=0)
    first = env.render()
    assert first is not None and first.shape == (360, 640, 3) and first.dtype == np.uint8
    for _ in range(5):
        env.step(np.array([1.0, -1.0, 0.0]))
    assert not np.array_equal(first, env.render())
    with pytest.warns(UserWarning, match="render_mode"):
        assert PipeInsertionEnv(condition="fixed").render() is None  # no render_mode: nothing drawn


def test_record_episode_writes_a_gif(tmp_path: Path) -> None:
    env = PipeInsertionEnv(condition=1, render_mode="rgb_array", max_episode_steps=40)
    path, steps, success = record_episode(env, scripted_policy, tmp_path / "ep.gif", seed=2, every=5)
    assert steps == 40 and not success  # too short to reach the pad
    with Image.open(path) as gif:
        assert gif.n_frames >= 2


def test_watch_cli_and_vec_env_images(tmp_path: Path) -> None:
    out = tmp_path / "watch.gif"
    assert main(["watch", "--condition", "fixed", "--out", str(out), "--every", "20"]) == 0
    assert out.exists()
    images = PipeInsertionVecEnv(2, condition=1, render_mode="rgb_array").get_images()
    assert len(images) == 2 and images[0].shape == (360, 640, 3)
