"""Record an episode of PipeInsertionEnv as a GIF (or MP4 with imageio-ffmpeg installed)."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

import numpy as np

from hapticsim.controllers import scripted_action
from hapticsim.envs.pipe_insertion import PipeInsertionEnv

Policy = Callable[[np.ndarray, PipeInsertionEnv], np.ndarray]


def scripted_policy(obs: np.ndarray, env: PipeInsertionEnv) -> np.ndarray:
    """The privileged scripted controller as a policy (force-mode obs[:3] is the felt normal force)."""
    normal = obs[:3] if env.config.obs_mode == "force" else np.asarray(env.state.previous_normal_force_n)
    return scripted_action(env.tip_in_outer_frame(), normal, np.asarray(env.state.T_world_outer)[:3, :3],
                           env.scene.radial_clearance_m, env.config.max_action_force_n)


def random_policy(seed: int = 0) -> Policy:
    rng = np.random.default_rng(seed)
    return lambda obs, env: rng.uniform(-1.0, 1.0, 3)


def record_episode(env: PipeInsertionEnv, policy: Policy, path: str | os.PathLike[str], seed: int | None = None,
                   every: int = 1, fps: int | None = None) -> tuple[Path, int, bool]:
    """Run one episode with `policy`, drawing every `every`-th step; returns (path, steps, success)."""
    from hapticsim import render

    if env.render_mode != "rgb_array":
        raise ValueError("env: create it with render_mode='rgb_array' to record")
    if every < 1:
        raise ValueError(f"every: must be >= 1, got {every}")
    obs, _ = env.reset(seed=seed)
    frames = [env.render()]
    steps, success = 0, False
    while True:
        obs, _, terminated, truncated, info = env.step(policy(obs, env))
        steps += 1
        if steps % every == 0 or terminated or truncated:
            frames.append(env.render())
        if terminated or truncated:
            success = bool(info["is_success"])
            break
    rate = fps if fps is not None else max(1, env.metadata["render_fps"] // every)
    out = render.write_episode([f for f in frames if f is not None], path, fps=rate)
    return out, steps, success
