"""The batched VecEnv equals N single environments bit for bit, with SB3's auto-reset semantics."""

from __future__ import annotations

import numpy as np
import pytest

from hapticsim.controllers import scripted_action
from hapticsim.envs import EnvConfig, PipeInsertionEnv
from hapticsim.envs.vec_env import PipeInsertionVecEnv


def _scripted(env: PipeInsertionEnv) -> np.ndarray:
    s = env.state
    return scripted_action(env.tip_in_outer_frame(), np.asarray(s.previous_normal_force_n),
                           np.asarray(s.T_world_outer)[:3, :3], env.scene.radial_clearance_m,
                           env.config.max_action_force_n)


@pytest.mark.parametrize(("obs_mode", "threads"), [("force", 1), ("force", 3), ("visual", 2), ("position", 1)])
def test_batched_equals_single_bit_for_bit(obs_mode: str, threads: int) -> None:
    n, seed = 4, 11
    config = EnvConfig(obs_mode=obs_mode, condition=1, max_episode_steps=250)
    vec = PipeInsertionVecEnv(n, config=config, num_threads=threads)
    vec.seed(seed)
    vobs = vec.reset()
    singles = [PipeInsertionEnv(config=config) for _ in range(n)]
    sobs = np.stack([env.reset(seed=seed + i)[0] for i, env in enumerate(singles)])
    np.testing.assert_array_equal(vobs, sobs)
    rng = np.random.default_rng(0)
    successes = truncations = 0
    for _ in range(600 if obs_mode == "force" else 260):
        actions = rng.uniform(-1.0, 1.0, (n, 3))
        actions[0] = _scripted(singles[0])  # envs 0 and 1 succeed and restart; 2 and 3 time out
        actions[1] = _scripted(singles[1])
        vobs, vrew, vdone, vinfos = vec.step(actions)
        for i, env in enumerate(singles):
            obs, reward, terminated, truncated, info = env.step(actions[i])
            assert vrew[i] == np.float32(reward)
            assert vdone[i] == (terminated or truncated)
            assert vinfos[i]["is_success"] == info["is_success"]
            if terminated or truncated:
                np.testing.assert_array_equal(vinfos[i]["terminal_observation"], obs)
                assert vinfos[i].get("TimeLimit.truncated", False) == (truncated and not terminated)
                successes += terminated
                truncations += truncated
                obs, _ = env.reset()
            else:
                assert "terminal_observation" not in vinfos[i]
            np.testing.assert_array_equal(vobs[i], obs)
    assert successes >= 2 and truncations >= 2


def test_vec_env_rejects_bad_actions_and_sizes() -> None:
    vec = PipeInsertionVecEnv(2, condition="fixed")
    vec.reset()
    with pytest.raises(ValueError, match=r"actions: expected shape \(2, 3\)"):
        vec.step(np.zeros((3, 3)))
    bad = np.zeros((2, 3))
    bad[1, 2] = np.nan
    with pytest.raises(ValueError, match=r"actions\[1\]"):
        vec.step(bad)
    with pytest.raises(ValueError, match="num_envs"):
        PipeInsertionVecEnv(0)


def test_vec_env_trains_with_sb3_ppo() -> None:
    from stable_baselines3 import PPO

    vec = PipeInsertionVecEnv(4, condition=1, max_episode_steps=50)
    model = PPO("MlpPolicy", vec, n_steps=64, batch_size=64, n_epochs=1, seed=0, device="cpu", verbose=0)
    model.learn(total_timesteps=256)
    action, _ = model.predict(vec.reset(), deterministic=True)
    assert action.shape == (4, 3)


def test_too_many_threads_is_a_prompt_value_error() -> None:
    # Checked before any thread starts (uncapped, a failing start used to hang the process).
    from hapticsim import _core

    n = max(1000, _core.BatchStepper.max_threads() + 1)
    with pytest.raises(ValueError, match=rf"num_threads: .*got {n}"):
        PipeInsertionVecEnv(2, num_threads=n)
