"""PipeInsertionEnv: spaces, seeding, conditions, bad input, env checkers, registration."""

from __future__ import annotations

import warnings
from dataclasses import fields

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

from hapticsim import _core
from hapticsim.envs import ENV_ID, EnvConfig, PipeInsertionEnv, Start
from hapticsim.envs.config import DISTANCE_OBS

DIMS = {"force": 8, "visual": 258, "position": 2}


@pytest.mark.parametrize("obs_mode", sorted(DIMS))
def test_spaces_and_checkers(obs_mode: str) -> None:
    env = PipeInsertionEnv(obs_mode=obs_mode, condition=1)
    assert env.observation_space.shape == (DIMS[obs_mode],)
    assert env.action_space.shape == (3,)
    with warnings.catch_warnings():
        warnings.simplefilter("error", category=UserWarning)  # the checkers warn on every soft problem
        gym_check_env(env, skip_render_check=True)
    sb3_check_env(PipeInsertionEnv(obs_mode=obs_mode, condition=1), warn=True)


@pytest.mark.parametrize("obs_mode", sorted(DIMS))
def test_lateral_distance_layout(obs_mode: str) -> None:
    """distance_obs="lateral" replaces the scalar distance by the tip's (y, z) in the outer pipe's frame:
    one more value, the rest of the observation, the rewards and the physics unchanged."""
    scalar = PipeInsertionEnv(obs_mode=obs_mode, condition=2)
    lateral = PipeInsertionEnv(obs_mode=obs_mode, condition=2, distance_obs="lateral")
    assert lateral.observation_space.shape == (DIMS[obs_mode] + 1,)
    assert lateral.config.obs_dim == DIMS[obs_mode] + 1 and scalar.config.obs_dim == DIMS[obs_mode]
    with warnings.catch_warnings():
        warnings.simplefilter("error", category=UserWarning)
        gym_check_env(PipeInsertionEnv(obs_mode=obs_mode, distance_obs="lateral"), skip_render_check=True)
    oa, _ = scalar.reset(seed=11)
    ob, _ = lateral.reset(seed=11)
    T = np.asarray(lateral.start.T_world_outer)
    tip_O = T[:3, :3].T @ (np.asarray(lateral.start.inner_tip_position_m) - T[:3, 3])
    np.testing.assert_allclose(ob[-2:], tip_O[1:], rtol=0, atol=1e-6)  # float32 of frame-O components
    rng = np.random.default_rng(0)
    for _ in range(60):
        np.testing.assert_array_equal(oa[:-1], ob[:-2])
        assert abs(np.hypot(*ob[-2:].astype(np.float64)) - oa[-1]) <= 1e-6
        assert lateral.observation_space.contains(ob)
        action = rng.uniform(-1, 1, 3)
        oa, ra, ta, tra, _ = scalar.step(action)
        ob, rb, tb, trb, _ = lateral.step(action)
        assert (ra, ta, tra) == (rb, tb, trb)
        if ta or tra:
            break
    with pytest.raises(ValueError, match="distance_obs: expected one of \\['lateral', 'scalar'\\], got 'vector'"):
        EnvConfig(distance_obs="vector")


def test_config_defaults_match_the_core() -> None:
    c = EnvConfig()
    p = _core.PipeInsertionParams()
    s = _core.PipeSceneParams()
    assert c.decision_period_ticks == p.decision_period_ticks
    assert c.max_episode_steps == p.max_episode_steps
    assert c.max_action_force_n == p.max_action_force_n
    assert c.dt_s == p.dynamics.dt_s
    assert c.handle_mass_kg == p.dynamics.mass_kg
    assert c.handle_damping_n_s_per_m == p.dynamics.damping_n_s_per_m
    assert c.contact_stiffness_n_per_m == p.dynamics.contact.stiffness_n_per_m
    assert c.contact_damping_n_s_per_m == p.dynamics.contact.damping_n_s_per_m
    assert c.friction_coefficient == p.dynamics.contact.friction_coefficient
    assert c.num_normal_rays == p.normal_estimator.num_rays
    assert (c.outer_bore_radius_m, c.outer_wall_thickness_m, c.outer_length_m) == (
        s.outer.bore_radius_m, s.outer.wall_thickness_m, s.outer.length_m)
    assert (c.inner_outer_radius_m, c.inner_wall_thickness_m, c.inner_length_m, c.pad_depth_m) == (
        s.inner.outer_radius_m, s.inner.wall_thickness_m, s.inner.length_m, s.pad_depth_m)
    assert DISTANCE_OBS[c.distance_obs] == p.distance_obs
    assert len(fields(c)) == 20


def test_bad_config_names_the_field() -> None:
    with pytest.raises(ValueError, match="obs_mode"):
        EnvConfig(obs_mode="pixels")
    with pytest.raises(ValueError, match="condition"):
        EnvConfig(condition=3)
    with pytest.raises(ValueError, match="max_action_force_n"):
        EnvConfig(max_action_force_n=float("nan"))
    with pytest.raises(ValueError, match="max_action_force_n"):
        PipeInsertionEnv(max_action_force_n=-1.0)
    with pytest.raises(ValueError, match="decision_period_ticks"):
        EnvConfig(decision_period_ticks=2.5)


def test_same_seed_same_episode_bit_for_bit() -> None:
    def rollout(seed: int) -> list[np.ndarray]:
        env = PipeInsertionEnv(obs_mode="force", condition=2)
        obs, _ = env.reset(seed=seed)
        rng = np.random.default_rng(7)
        out = [obs]
        for _ in range(60):
            obs, reward, terminated, truncated, _ = env.step(rng.uniform(-1, 1, 3))
            out.append(np.append(obs, reward))
            if terminated or truncated:
                break
        return out

    a, b, c = rollout(3), rollout(3), rollout(4)
    assert len(a) == len(b) and all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    assert not np.array_equal(a[0], c[0])


def test_conditions_and_reset_options() -> None:
    env = PipeInsertionEnv(condition="fixed")
    env.reset(seed=0)
    np.testing.assert_allclose(env.tip_in_outer_frame(), [-0.2, 0.05, 0.0])
    for seed in range(20):
        _, info = env.reset(seed=seed, options={"condition": 1})
        tip = env.tip_in_outer_frame()
        assert 0.6 <= 0.5 - tip[0] <= 0.8
        assert np.hypot(tip[1], tip[2]) <= 0.15
        np.testing.assert_array_equal(info["start"].T_world_outer, np.eye(4))
    moved = 0
    for seed in range(20):
        _, info = env.reset(seed=seed, options={"condition": 2})
        target = info["start"].T_world_outer[:3, 3] + [0.5, 0.0, 0.0]
        rel = target - info["start"].inner_tip_position_m
        assert 0.4 <= rel[0] <= 1.0 and np.hypot(rel[1], rel[2]) <= 0.2 + 1e-12
        moved += not np.array_equal(info["start"].T_world_outer, np.eye(4))
        assert not env.state.in_collision
    assert moved == 20
    env.reset(options={"start": {"T_world_outer": np.eye(4), "inner_tip_position_m": [-0.1, 0.0, 0.0]}})
    np.testing.assert_allclose(env.tip_in_outer_frame(), [-0.1, 0.0, 0.0])
    with pytest.raises(ValueError, match="options"):
        env.reset(options={"colour": "red"})
    with pytest.raises(ValueError):
        env.reset(options={"start": Start(np.eye(4), np.array([0.1, 0.06, 0.0]))})  # inside the wall


def test_bad_actions_and_clipping() -> None:
    env = PipeInsertionEnv(condition="fixed")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(2))
    with pytest.raises(ValueError, match="non-finite"):
        env.step(np.array([0.0, np.nan, 0.0]))
    with pytest.raises(ValueError, match="non-finite"):
        env.step(np.array([np.inf, 0.0, 0.0]))
    clipped = PipeInsertionEnv(condition="fixed")
    clipped.reset(seed=0)
    o1, r1, *_ = env.step(np.array([5.0, -7.0, 0.5]))
    o2, r2, *_ = clipped.step(np.array([1.0, -1.0, 0.5]))
    np.testing.assert_array_equal(o1, o2)
    assert r1 == r2


def test_step_after_the_end_is_refused() -> None:
    env = PipeInsertionEnv(condition="fixed", max_episode_steps=3)
    env.reset(seed=0)
    for _ in range(3):
        _, _, terminated, truncated, info = env.step(np.zeros(3))
    assert truncated and not terminated and info["TimeLimit.truncated"]
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(3))


def test_registered_with_gymnasium() -> None:
    env = gym.make(ENV_ID, obs_mode="position", condition="fixed")
    obs, _ = env.reset(seed=1)
    assert obs.shape == (2,)
    assert env.spec is not None and env.spec.id == ENV_ID


def _run_to_truncation(env: gym.Env) -> tuple[int, list[float]]:
    env.reset(seed=0)
    rewards: list[float] = []
    while True:
        _, reward, terminated, truncated, _ = env.step(np.zeros(3))
        assert not terminated  # the fixed start at rest never reaches the pad
        rewards.append(float(reward))
        if truncated:
            return len(rewards), rewards


def test_max_episode_steps_through_gym_make() -> None:
    """gym.make's max_episode_steps (taken by Gymnasium for its TimeLimit) is the env's episode length:
    truncation and Eq. 11's MaxStep (-1/MaxStep per step in free space at rest)."""
    fast = {"condition": "fixed", "obs_mode": "position", "decision_period_ticks": 1}
    env = gym.make(ENV_ID, max_episode_steps=10000, **fast)
    assert env.unwrapped.config.max_episode_steps == 10000
    assert env.spec is not None and env.spec.max_episode_steps == 10000
    steps, rewards = _run_to_truncation(env)
    assert steps == 10000
    assert rewards[0] == pytest.approx(-1.0 / 10000, rel=1e-12) and rewards[-1] == pytest.approx(-1.0 / 10000)
    # The same through the configuration, and a spec recreated from the env's own keeps it.
    direct = PipeInsertionEnv(config=EnvConfig(max_episode_steps=10000, **fast))
    assert _run_to_truncation(direct) == (steps, rewards)
    assert gym.make(env.spec).unwrapped.config.max_episode_steps == 10000
    # Without the keyword (or with -1, no TimeLimit) the configuration's value holds: 1000 by default.
    default = gym.make(ENV_ID, **fast)
    assert default.spec is not None and default.spec.max_episode_steps is None
    steps, rewards = _run_to_truncation(default)
    assert steps == 1000 and rewards[0] == pytest.approx(-1.0 / 1000, rel=1e-12)
    assert gym.make(ENV_ID, max_episode_steps=-1, config=EnvConfig(max_episode_steps=7, **fast)
                    ).unwrapped.config.max_episode_steps == 7
    with pytest.raises(ValueError, match="max_episode_steps"):
        gym.make(ENV_ID, max_episode_steps=0)


@pytest.mark.parametrize(("field", "value"), [("dt_s", 0.0), ("dt_s", -0.001), ("decision_period_ticks", 0),
                                              ("max_episode_steps", 0), ("decision_period_ticks", 2**40),
                                              ("handle_mass_kg", 0.0), ("num_normal_rays", 1),
                                              ("inner_outer_radius_m", 0.07)])
def test_bad_config_is_a_value_error_naming_the_field(field: str, value: float) -> None:
    """The core's own range checks run at construction, before anything divides by a field, and name the
    field as EnvConfig spells it."""
    with pytest.raises(ValueError, match=f"^{field}: "):
        EnvConfig(**{field: value})
    with pytest.raises(ValueError, match=f"^{field}: "):
        PipeInsertionEnv(**{field: value})
    # gym.make takes max_episode_steps for its TimeLimit, whose own check names it.
    with pytest.raises(ValueError, match=f"^{field}: " if field != "max_episode_steps" else field):
        gym.make(ENV_ID, **{field: value})


def test_bad_reset_options_are_value_errors_naming_the_key() -> None:
    env = PipeInsertionEnv(condition="fixed")
    tip = [-0.1, 0.0, 0.0]
    cases = [
        ("bogus", r"^options: expected a dict"),
        ({"start": {"inner_tip_position_m": tip}}, r"options\['start'\]: missing 'T_world_outer'"),
        ({"start": {"T_world_outer": np.eye(4)}}, r"options\['start'\]: missing 'inner_tip_position_m'"),
        ({"start": {"T_world_outer": np.eye(4), "inner_tip_position_m": tip, "speed": 1}},
         r"unknown keys \['speed'\]"),
        ({"start": {"T_world_outer": np.eye(3), "inner_tip_position_m": tip}},
         r"T_world_outer: expected shape \(4, 4\)"),
        ({"start": {"T_world_outer": np.eye(4), "inner_tip_position_m": "here"}}, r"inner_tip_position_m: expected"),
        ({"start": {"T_world_outer": np.eye(4), "inner_tip_position_m": [1e39, 0.0, 0.0]}},
         r"inner_tip_position_m: position .* more than 100 m"),
        ({"start": Start(np.eye(4), np.array([np.inf, 0.0, 0.0]))}, r"inner_tip_position_m: non-finite"),
        ({"start": 3}, r"options\['start'\]: expected a Start or a dict, got int"),
        ({"condition": 5}, r"condition: expected one of"),
    ]
    far = np.eye(4)
    far[0, 3] = 1e39
    cases.append(({"start": {"T_world_outer": far, "inner_tip_position_m": tip}}, r"T_world_outer: position"))
    for options, message in cases:
        with pytest.raises(ValueError, match=message):
            env.reset(seed=0, options=options)  # type: ignore[arg-type]
    # Nothing above changed the env: a good start still works, at the edge of the bound too.
    obs, _ = env.reset(options={"start": {"T_world_outer": np.eye(4), "inner_tip_position_m": [-99.0, 0.0, 0.0]}})
    assert np.all(np.isfinite(obs)) and env.observation_space.contains(obs)
