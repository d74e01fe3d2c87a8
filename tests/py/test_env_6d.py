"""The 6-DOF task hapticsim/PipeInsertion6D-v0 (issue 13 §4): spaces, starts, checkers, determinism, solvability."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import hapticsim.envs  # noqa: F401  (registers the ids)
from hapticsim.controllers_6d import Scripted6DController, run_scripted_episode
from hapticsim.envs import ENV_ID_6D, Env6DConfig, PipeInsertion6DEnv


def controller_for(env: PipeInsertion6DEnv) -> Scripted6DController:
    return Scripted6DController(env.scene.radial_clearance_m, env.config.max_action_force_n,
                                env.config.max_action_torque_n_m)


def test_make_spaces_and_layout() -> None:
    env = gym.make(ENV_ID_6D, condition=2)
    assert env.action_space.shape == (6,)
    assert env.observation_space.shape == (14,)
    obs, info = env.reset(seed=3)
    assert obs.shape == (14,) and obs.dtype == np.float32 and env.observation_space.contains(obs)
    base = env.unwrapped
    assert isinstance(base, PipeInsertion6DEnv)
    tip, axis = base.tip_in_outer_frame(), base.axis_in_outer_frame()
    assert obs[6] == pytest.approx(tip[0], abs=1e-6)
    assert obs[7] == pytest.approx(math.hypot(tip[1], tip[2]), abs=1e-6)
    assert obs[11] == pytest.approx(math.acos(axis[0]), abs=1e-5)
    assert obs[12:14] == pytest.approx(axis[1:3], abs=1e-6)
    assert gym.make(ENV_ID_6D, obs_mode="position").observation_space.shape == (5,)


def test_start_tilt_is_random_within_three_degrees_and_contact_free() -> None:
    for condition in (1, 2):
        env = PipeInsertion6DEnv(condition=condition)
        tilts = []
        for seed in range(40):
            obs, _ = env.reset(seed=seed)
            tilts.append(float(obs[11]))
            T = env.start.T_world_inner if env.start is not None else None
            assert T is not None
            result = env._query.query(env.start.T_world_outer, T)  # type: ignore[union-attr]
            assert not result.in_collision
        assert max(tilts) <= math.radians(3.0) + 1e-6
        assert max(tilts) > math.radians(2.0) and min(tilts) < math.radians(1.0)
    fixed, _ = PipeInsertion6DEnv(condition="fixed").reset(seed=0)
    assert fixed[11] == 0.0


@pytest.mark.parametrize(("obs_mode", "distance_obs"), [("force", "scalar"), ("visual", "scalar"),
                                                        ("visual", "lateral"), ("position", "lateral")])
def test_env_checkers(obs_mode: str, distance_obs: str) -> None:
    from gymnasium.utils.env_checker import check_env as gym_check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    gym_check_env(gym.make(ENV_ID_6D, condition=1, max_episode_steps=50, render_mode="rgb_array", obs_mode=obs_mode,
                           distance_obs=distance_obs).unwrapped)
    sb3_check_env(PipeInsertion6DEnv(condition=2, max_episode_steps=50, obs_mode=obs_mode, distance_obs=distance_obs),
                  warn=True)


def test_visual_and_lateral_layouts() -> None:
    """The visual rays are the 3-DOF sensor cast from the tilted pipe's frame I; every layout shares the tail."""
    from hapticsim import _core

    dims = {"force": 14, "visual": 261, "position": 5}
    obs = {}
    action = np.array([0.5, 0.1, 0.0, 0.0, 0.2, 0.0])
    for mode in dims:
        for layout in ("scalar", "lateral"):
            env = PipeInsertion6DEnv(condition=2, obs_mode=mode, distance_obs=layout)
            env.reset(seed=4)
            for _ in range(5):
                o, *_ = env.step(action)
            assert o.shape == (dims[mode] + (layout == "lateral"),) and env.observation_space.contains(o)
            obs[mode, layout] = o
    # the layout does not change the physics: the last environment's pose is every one's
    expected = _core.RayCaster(env.scene).sense_visual(np.asarray(env.state.T_world_outer), env.T_world_inner(),
                                                       _core.VisualSensorParams())
    assert np.array_equal(obs["visual", "scalar"][:256], expected.reshape(-1).astype(np.float32))
    assert (expected[:, 0] == 1.0).any()  # some rays see the outer pipe
    assert np.array_equal(obs["visual", "scalar"][256:], obs["position", "scalar"])
    assert np.array_equal(obs["visual", "lateral"][256:], obs["position", "lateral"])
    np.testing.assert_allclose(obs["position", "lateral"][1:3], env.tip_in_outer_frame()[1:3], rtol=0, atol=1e-7)
    assert np.array_equal(np.delete(obs["force", "lateral"], [7, 8]), np.delete(obs["force", "scalar"], 7))


def test_render_draws_the_scene() -> None:
    env = PipeInsertion6DEnv(condition=1, render_mode="rgb_array")
    env.reset(seed=0)
    env.step(np.zeros(6, dtype=np.float32))
    frame = env.render()
    assert frame is not None and frame.ndim == 3 and frame.shape[2] == 3 and frame.dtype == np.uint8
    assert frame.std() > 0


def test_deterministic_under_seeds() -> None:
    def rollout(seed: int) -> np.ndarray:
        env = PipeInsertion6DEnv(condition=2, max_episode_steps=40)
        obs, _ = env.reset(seed=seed)
        rng = np.random.default_rng(7)
        rows = [obs]
        for _ in range(40):
            obs, reward, terminated, truncated, _ = env.step(rng.uniform(-1, 1, 6).astype(np.float32))
            rows.append(np.append(obs, reward))
            if terminated or truncated:
                break
        return np.concatenate(rows)

    np.testing.assert_array_equal(rollout(5), rollout(5))
    assert not np.array_equal(rollout(5), rollout(6))


def test_errors_and_episode_end() -> None:
    env = PipeInsertion6DEnv(max_episode_steps=3)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(3))
    with pytest.raises(ValueError, match="non-finite"):
        env.step(np.array([0, 0, 0, np.nan, 0, 0]))
    for _ in range(2):
        assert env.step(np.zeros(6))[3] is False
    _, reward, terminated, truncated, info = env.step(np.zeros(6))
    assert truncated and not terminated and info["TimeLimit.truncated"]
    assert reward == pytest.approx(-1.0 / 3.0)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(6))
    with pytest.raises(ValueError, match="max_initial_tilt_rad"):
        Env6DConfig(max_initial_tilt_rad=1.0)
    with pytest.raises(ValueError, match="obs_mode"):
        Env6DConfig(obs_mode="camera")
    with pytest.raises(ValueError, match="distance_obs"):
        Env6DConfig(distance_obs="vector")
    limited = gym.make(ENV_ID_6D, max_episode_steps=7)
    assert limited.unwrapped.config.max_episode_steps == 7  # type: ignore[attr-defined]


@pytest.mark.parametrize("condition", [1, 2])
def test_scripted_controller_handles_tilt(condition: int) -> None:
    env = PipeInsertion6DEnv(condition=condition, max_episode_steps=600)
    controller = controller_for(env)
    results = [run_scripted_episode(env, controller, seed=100 + i) for i in range(10)]
    successes = sum(r["success"] for r in results)
    assert successes >= 9, results
    # A success means the pad was reached, and coaxially enough to pass the bore.
    assert float(np.mean([r["steps"] for r in results if r["success"]])) < 600


def test_random_actions_rarely_succeed() -> None:
    env = PipeInsertion6DEnv(condition=1, max_episode_steps=300)
    rng = np.random.default_rng(0)
    wins = 0
    for seed in range(10):
        env.reset(seed=seed)
        while True:
            _, _, terminated, truncated, info = env.step(rng.uniform(-1, 1, 6).astype(np.float32))
            if terminated or truncated:
                wins += int(info["is_success"])
                break
    assert wins == 0


def test_tilt_terms_avoid_jams_in_a_tight_bore() -> None:
    from hapticsim.controllers_6d import Scripted6DParams

    env = PipeInsertion6DEnv(condition=1, max_episode_steps=1000, outer_bore_radius_m=0.0555)  # 0.5 mm clearance
    full = [run_scripted_episode(env, controller_for(env), seed=1000 + i) for i in range(3)]
    assert all(r["success"] for r in full) and sum(r["jams"] for r in full) == 0, full
    blind = Scripted6DController(env.scene.radial_clearance_m, env.config.max_action_force_n,
                                 env.config.max_action_torque_n_m,
                                 Scripted6DParams(tilt_gain_n_m_per_rad=0.0, tilt_rate_gain_n_m_s_per_rad=0.0,
                                                  torque_yield=0.0, align_tilt_per_clearance_rad_per_m=float("inf")))
    pushed_tilted = [run_scripted_episode(env, blind, seed=1000 + i) for i in range(3)]
    assert sum(r["jams"] for r in pushed_tilted) >= 3, pushed_tilted
    assert sum(r["contact_steps"] for r in pushed_tilted) > sum(r["contact_steps"] for r in full) + 100
