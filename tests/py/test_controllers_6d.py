"""The scripted 6-DOF controller against random actions, with tilted starts in conditions 1 and 2, over enough
episodes that the bounds say something (issue 13 §4: scripted >= 95 %, random < 5 %)."""

from __future__ import annotations

import numpy as np
import pytest

from hapticsim.controllers_6d import Scripted6DController, run_scripted_episode
from hapticsim.envs.pipe_insertion_6d import PipeInsertion6DEnv

# 60 of 60 successful puts the one-sided 95 % lower confidence bound at 95 % (rule of three); 3 failures are
# allowed (95 %).
SCRIPTED_EPISODES = 60
# 0 of 60 random episodes puts the one-sided 95 % upper bound at 5 % (rule of three); 1 success is allowed.
RANDOM_EPISODES_PER_CONDITION = 30


@pytest.mark.parametrize("condition", [1, 2])
def test_scripted_controller_succeeds_with_tilt(condition: int) -> None:
    env = PipeInsertion6DEnv(condition=condition)
    controller = Scripted6DController(env.scene.radial_clearance_m, env.config.max_action_force_n,
                                      env.config.max_action_torque_n_m)
    results = [run_scripted_episode(env, controller, seed=5000 + i) for i in range(SCRIPTED_EPISODES)]
    successes = sum(r["success"] for r in results)
    assert successes >= SCRIPTED_EPISODES - 3, f"condition {condition}: {successes}/{SCRIPTED_EPISODES}"
    assert np.mean([r["steps"] for r in results if r["success"]]) < 400


def test_random_actions_rarely_succeed() -> None:
    rng = np.random.default_rng(11)
    successes = 0
    for condition in (1, 2):
        env = PipeInsertion6DEnv(condition=condition)
        for seed in range(RANDOM_EPISODES_PER_CONDITION):
            env.reset(seed=7000 + seed)
            while True:
                _, _, terminated, truncated, info = env.step(rng.uniform(-1.0, 1.0, 6))
                if terminated or truncated:
                    break
            assert truncated or terminated
            successes += int(info["is_success"])
    assert successes <= 1, f"{successes}/{2 * RANDOM_EPISODES_PER_CONDITION} random episodes succeeded"
