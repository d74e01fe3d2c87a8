"""The task is solvable and the success logic right: a scripted controller succeeds, random does not."""

from __future__ import annotations

import numpy as np

from hapticsim.controllers import scripted_action
from hapticsim.envs import PipeInsertionEnv
from hapticsim.envs.vec_env import PipeInsertionVecEnv


def _scripted_successes(condition: int, episodes: int) -> tuple[int, list[int]]:
    env = PipeInsertionEnv(obs_mode="force", condition=condition)
    successes, lengths = 0, []
    for seed in range(episodes):
        obs, _ = env.reset(seed=1000 + seed)
        for step in range(env.config.max_episode_steps):
            s = env.state
            action = scripted_action(env.tip_in_outer_frame(), obs[:3], np.asarray(s.T_world_outer)[:3, :3],
                                     env.scene.radial_clearance_m, env.config.max_action_force_n)
            obs, _, terminated, truncated, info = env.step(action)
            if terminated or truncated:
                successes += bool(info["is_success"])
                lengths.append(step + 1)
                break
    return successes, lengths


def test_scripted_controller_condition_1() -> None:
    successes, lengths = _scripted_successes(1, 100)
    print(f"condition 1: {successes}/100, mean length {np.mean(lengths):.0f} steps")
    assert successes >= 99


def test_scripted_controller_condition_2() -> None:
    successes, lengths = _scripted_successes(2, 100)
    print(f"condition 2: {successes}/100, mean length {np.mean(lengths):.0f} steps")
    assert successes >= 95


def test_random_policy_rarely_succeeds() -> None:
    vec = PipeInsertionVecEnv(100, condition=1, num_threads=2)
    vec.seed(5)
    vec.reset()
    rng = np.random.default_rng(5)
    finished = np.zeros(100, dtype=bool)
    succeeded = np.zeros(100, dtype=bool)
    for _ in range(vec.config.max_episode_steps):
        _, _, dones, infos = vec.step(rng.uniform(-1.0, 1.0, (100, 3)))
        for i in np.flatnonzero(dones & ~finished):
            finished[i] = True
            succeeded[i] = infos[i]["is_success"]
    assert finished.all()  # every first episode ended within max_episode_steps
    print(f"random policy: {int(succeeded.sum())}/100")
    assert succeeded.sum() < 5
