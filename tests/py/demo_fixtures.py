"""Demonstrations for the recording tests: synthetic ones of the exact recorded layout, and real
environment rollouts recorded from the C++ task's float64 observations (until hapticsim.dci lands)."""

from __future__ import annotations

from typing import Any

import numpy as np

from hapticsim import _core
from hapticsim.controllers import scripted_action
from hapticsim.envs import EnvConfig, PipeInsertionEnv


def synthetic_demonstration(n: int = 12, seed: int = 0) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """A random but valid demonstration of `n` steps: (arrays, meta)."""
    rng = np.random.default_rng(seed)
    m = n + 1
    pose = np.tile(np.eye(4), (m, 1, 1))
    pose[:, :3, 3] = rng.normal(size=(m, 3))
    visual = np.zeros((m, 64, 4))
    visual[:, :, 0] = 1.0
    visual[:, :, 3] = rng.uniform(0.0, 1.5, size=(m, 64))
    arrays = {
        "time_s": np.arange(m) * 0.02,
        "handle_pose_world": pose,
        "handle_velocity_m_per_s": rng.normal(size=(m, 3)),
        "joint_positions_rad": rng.normal(size=(m, 7)),
        "joint_torques_n_m": rng.normal(size=(n, 7)),
        "action": rng.uniform(-1, 1, size=(n, 3)),
        "operator_force_n": rng.uniform(-50, 50, size=(n, 3)),
        "normal_force_n": rng.normal(size=(m, 3)) * 10,
        "friction_force_n": rng.normal(size=(m, 3)),
        "depth_m": np.linspace(-0.2, 0.5, m),
        "distance_m": rng.uniform(0, 0.01, size=m),
        "visual": visual,
        "delta_coll": rng.integers(0, 2, size=m).astype(np.uint8),
        "delta_mov": rng.integers(-1, 2, size=m).astype(np.int8),
        "reward": rng.normal(size=n) * 1e-3,
        "success": np.r_[np.zeros(n - 1), 1].astype(np.uint8),
        "feedback_peak_n": rng.uniform(0, 30, size=n),
    }
    meta = {
        "seed": seed,
        "condition": 1,
        "start": {"T_world_outer": np.eye(4).tolist(), "inner_tip_position_m": [-0.2, 0.05, 0.0]},
        "operator_style": {"reaction_delay_s": 0.05, "force_noise_n": 1.0, "skill": 0.9},
        "env_config": EnvConfig().to_dict(),
        "success": True,
        "length": n,
        "tick_stats": {"ticks": 20 * n, "median_period_us": 0.0},
    }
    return arrays, meta


def record_rollout(condition: int | str = 1, seed: int = 0, max_steps: int | None = None, noise: float = 0.0,
                   bias_m: float = 0.0) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """A scripted episode of the environment recorded in the demonstration layout (no Panda: joint
    fields are zero), with seeded action noise and a lateral misjudgement `bias_m` (so that it touches
    the rim and the walls). Observations are the C++ task's float64 ones of a force-mode and a
    visual-mode task stepped side by side."""
    rng = np.random.default_rng([seed, 7])
    env = PipeInsertionEnv(obs_mode="force", condition=condition)
    env.reset(seed=seed)
    start = env.start
    assert start is not None
    visual_params = env.config.task_params()
    visual_params.obs_mode = _core.ObsMode.VISUAL
    visual_task = _core.PipeInsertionTask(env.scene, visual_params)
    vstate = _core.TaskState()
    state = _core.TaskState()
    obs = env.task.reset(state, start.to_core())
    vobs = visual_task.reset(vstate, start.to_core())
    cfg = env.config
    rows: dict[str, list[Any]] = {k: [] for k in ("time_s", "handle_pose_world", "handle_velocity_m_per_s",
                                                   "normal_force_n", "friction_force_n", "depth_m", "distance_m",
                                                   "visual", "delta_coll")}
    steps: dict[str, list[Any]] = {k: [] for k in ("action", "operator_force_n", "reward", "success",
                                                    "feedback_peak_n")}

    def observe(t: float) -> None:
        rows["time_s"].append(t)
        rows["handle_pose_world"].append(np.asarray(state.T_world_inner))
        rows["handle_velocity_m_per_s"].append(np.asarray(state.velocity_m_per_s))
        rows["normal_force_n"].append(obs[0:3])
        rows["friction_force_n"].append(obs[3:6])
        rows["depth_m"].append(obs[6])
        rows["distance_m"].append(obs[7])
        rows["visual"].append(vobs[:256].reshape(64, 4))
        rows["delta_coll"].append(int(state.in_collision))

    limit = max_steps if max_steps is not None else cfg.max_episode_steps
    observe(0.0)
    success = False
    for k in range(limit):
        T = np.asarray(state.T_world_outer)
        tip = T[:3, :3].T @ (np.asarray(state.position_m) - T[:3, 3])
        action = scripted_action(tip + np.array([0.0, bias_m, 0.0]), obs[:3], T[:3, :3],
                                 env.scene.radial_clearance_m, cfg.max_action_force_n)
        action = np.clip(action + rng.normal(0.0, noise, 3), -1.0, 1.0) if noise > 0 else action
        obs, reward, terminated, truncated, info = env.task.step(state, action)
        vobs, *_ = visual_task.step(vstate, action)
        steps["action"].append(action)
        steps["operator_force_n"].append(action * cfg.max_action_force_n)
        steps["reward"].append(reward)
        steps["success"].append(int(info.success))
        steps["feedback_peak_n"].append(float(np.linalg.norm(info.normal_force_n)))
        observe((k + 1) * cfg.decision_period_ticks * cfg.dt_s)
        if terminated or truncated:
            success = bool(info.success)
            break
    n = len(steps["action"])
    arrays = {k: np.asarray(v, dtype=np.float64) for k, v in {**rows, **steps}.items()}
    arrays["delta_coll"] = arrays["delta_coll"].astype(np.uint8)
    arrays["success"] = arrays["success"].astype(np.uint8)
    arrays["delta_mov"] = np.zeros(n + 1, dtype=np.int8)
    arrays["joint_positions_rad"] = np.zeros((n + 1, 7))
    arrays["joint_torques_n_m"] = np.zeros((n, 7))
    meta = {
        "seed": seed, "condition": condition,
        "start": {"T_world_outer": start.T_world_outer.tolist(),
                  "inner_tip_position_m": start.inner_tip_position_m.tolist()},
        "operator_style": {"scripted": True}, "env_config": cfg.to_dict(), "success": success, "length": n,
        "tick_stats": {},
    }
    return arrays, meta
