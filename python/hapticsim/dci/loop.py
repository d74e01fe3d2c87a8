"""One demonstration: operator -> held force -> 1 kHz haptic loop (C++) -> device -> recorded arrays.

Per decision step (``env.config.decision_period_ticks`` ticks of ``dt_s``): the operator's force (N) is
sampled once and held over the step (action = force / max_action_force_n, clipped to [-1, 1]); the
``HapticLoop`` runs the task's ticks (contact, handle dynamics and the safe feedback of every tick); the
device renders the feedback (joint torques) and follows the handle by IK; the step is recorded.

Arrays (float64 unless noted; N = steps taken; observation-like fields have N + 1 rows, row i is the state
before step i and row N the final one; the others have N rows, row i describes step i):

  time_s (N+1,)                    simulated time of the row (i x step period)
  handle_pose_world (N+1, 4, 4)    the environment's handle frame (inner pipe frame I, origin at the tip)
  handle_velocity_m_per_s (N+1, 3)
  joint_positions_rad (N+1, 7)     the simulated Panda's IK solution for the row's handle
  joint_torques_n_m (N, 7)         g(q_i) + J(q_i)^T mean_tick(feedback) during step i
  action (N, 3)                    environment units, clipped to [-1, 1] (what the environment steps with)
  operator_force_n (N, 3)          action x max_action_force_n (the force applied to the handle)
  normal_force_n, friction_force_n (N+1, 3)   F_normal/F_friction of the force observation
  depth_m, distance_m (N+1,)
  lateral_offset_m (N+1, 2)        tip centre's y, z in the outer pipe's frame (distance_m is their norm)
  visual (N+1, 64, 4)              the visual observation's rays
  delta_coll (N+1,) uint8, delta_mov (N+1,) int8   of the last tick before the row (row 0: 0)
  reward (N,), success (N,) uint8
  feedback_peak_n (N,)             peak |safe feedback force| over step i's ticks

Every observation field is computed by the C++ task from its float64 state (``HapticLoop.observe``), so
replaying ``action`` from the start state reproduces them exactly.
"""

from __future__ import annotations

import logging
from typing import Any

import numpy as np

from hapticsim import _core
from hapticsim.dci.device import SimulatedPandaDevice
from hapticsim.dci.operator import SimulatedExpertOperator
from hapticsim.envs.pipe_insertion import PipeInsertionEnv, info_from_step

logger = logging.getLogger("hapticsim.dci")

ARRAY_KEYS: tuple[str, ...] = (
    "time_s", "handle_pose_world", "handle_velocity_m_per_s", "joint_positions_rad", "joint_torques_n_m",
    "action", "operator_force_n", "normal_force_n", "friction_force_n", "depth_m", "distance_m", "lateral_offset_m",
    "visual", "delta_coll", "delta_mov", "reward", "success", "feedback_peak_n",
)


def loop_params(realtime: bool = False, params: _core.HapticLoopParams | None = None,
                realtime_priority: int | None = None) -> _core.HapticLoopParams:
    """A copy of `params` (default limits if None) with ``realtime`` set, and ``realtime_priority`` (the
    stepping thread's SCHED_FIFO priority inside each step in real time, 1..99; 0 = normal scheduling) when
    given."""
    base = params if params is not None else _core.HapticLoopParams()
    priority = base.realtime_priority if realtime_priority is None else int(realtime_priority)
    return _core.HapticLoopParams(realtime=bool(realtime), feedback_limit_n=base.feedback_limit_n,
                                  feedback_rate_limit_n_per_tick=base.feedback_rate_limit_n_per_tick,
                                  tick_budget_s=base.tick_budget_s, realtime_priority=priority)


def warn_if_realtime_refused(stats: _core.TickStats, params: _core.HapticLoopParams) -> bool:
    """Log one warning when a real-time loop asked for SCHED_FIFO and the OS refused; True when it did."""
    if not (params.realtime and params.realtime_priority > 0) or stats.realtime_priority_applied \
            or not stats.realtime_priority_refusal:
        return False
    logger.warning("haptic loop: %s; the loop runs at normal priority (a busy machine can then delay its ticks)",
                   stats.realtime_priority_refusal)
    return True


def append_observation(rows: dict[str, list[Any]], loop: _core.HapticLoop, state: _core.TaskState,
                       device: Any, time_s: float | None, delta_coll: bool, delta_mov: int) -> np.ndarray:
    """Append one decision step's observation-like rows (the N + 1 kind of ``ARRAY_KEYS``) and return the
    paper's force observation; ``time_s`` None takes the device reading's time. Recorded in the paper's
    layout plus the lateral components, so a file serves either distance_obs; the operator perceives the
    paper's force observation whatever the environment's layout."""
    scalar = _core.DistanceObs.SCALAR
    force_obs = np.asarray(loop.observe(state, _core.ObsMode.FORCE, scalar))
    visual_obs = np.asarray(loop.observe(state, _core.ObsMode.VISUAL, scalar))
    lateral = np.asarray(loop.observe(state, _core.ObsMode.POSITION, _core.DistanceObs.LATERAL))
    reading = device.read()
    rows["time_s"].append(reading.time_s if time_s is None else time_s)
    rows["handle_pose_world"].append(reading.handle_pose_world)
    rows["handle_velocity_m_per_s"].append(reading.handle_velocity_m_per_s)
    rows["joint_positions_rad"].append(device.joint_positions_rad)
    rows["normal_force_n"].append(force_obs[0:3])
    rows["friction_force_n"].append(force_obs[3:6])
    rows["depth_m"].append(force_obs[6])
    rows["distance_m"].append(force_obs[7])
    rows["lateral_offset_m"].append(lateral[1:3])
    rows["visual"].append(visual_obs[: _core.VISUAL_RAYS * 4].reshape(_core.VISUAL_RAYS, 4))
    rows["delta_coll"].append(int(bool(delta_coll)))
    rows["delta_mov"].append(int(delta_mov))
    return force_obs


def operator_view(state: _core.TaskState, env: PipeInsertionEnv) -> dict[str, Any]:
    """What the operator sees in VR (privileged geometry)."""
    T = np.asarray(state.T_world_outer)
    tip = T[:3, :3].T @ (np.asarray(state.position_m) - T[:3, 3])
    return {"tip_in_outer_m": tip, "R_world_outer": T[:3, :3].copy(), "clearance_m": env.scene.radial_clearance_m,
            "max_force_n": env.config.max_action_force_n}


def run_demonstration(env: PipeInsertionEnv, operator: SimulatedExpertOperator, device: SimulatedPandaDevice,
                      seed: int, realtime: bool = False, loop_params: _core.HapticLoopParams | None = None
                      ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Run one demonstration from ``env.reset(seed=seed)`` until success or truncation.

    `env` is driven through its own task state (so ``env.state``/``render`` show the demonstration);
    realtime=True paces the ticks at 1 kHz (wall clock), else it runs as fast as possible (deterministic:
    the same seed, operator and device give the same arrays). Returns (arrays, meta); see the module
    docstring for the arrays; meta: seed, condition, start {T_world_outer, inner_tip_position_m},
    operator_style, env_config, success, length, tick_stats, device.
    """
    params = _make_params(realtime, loop_params)
    _, reset_info = env.reset(seed=int(seed))
    start = reset_info["start"]
    state = env._state  # step the environment's own state (same package), so the env stays consistent
    loop = _core.HapticLoop(env.task, params)
    config = env.config
    max_force = float(config.max_action_force_n)
    step_time = config.decision_period_ticks * config.dt_s
    operator.reset(seed=int(seed))
    device.reset(state, time_s=0.0)

    rows: dict[str, list[Any]] = {k: [] for k in ARRAY_KEYS}

    def record_observation(delta_coll: bool, delta_mov: int) -> np.ndarray:
        return append_observation(rows, loop, state, device, None, delta_coll, delta_mov)

    force_obs = record_observation(False, 0)
    success = False
    for step in range(config.max_episode_steps):
        force = np.asarray(operator.act(force_obs, operator_view(state, env)), dtype=np.float64)
        if force.shape != (3,) or not np.all(np.isfinite(force)):
            raise ValueError(f"operator.act: expected a finite force (3,) N, got {force!r}")
        action = np.clip(force / max_force, -1.0, 1.0)  # sampled once, held over the step's ticks
        applied = action * max_force
        device.set_operator_force(applied)
        _, reward, terminated, truncated, result, feedback = loop.step(state, action)
        feedback = np.asarray(feedback)
        rows["joint_torques_n_m"].append(device.render_step(feedback))
        device.track(state, time_s=(step + 1) * step_time)
        rows["action"].append(action)
        rows["operator_force_n"].append(applied)
        rows["reward"].append(float(reward))
        rows["success"].append(int(bool(result.success)))
        rows["feedback_peak_n"].append(float(np.linalg.norm(feedback, axis=1).max()) if len(feedback) else 0.0)
        force_obs = record_observation(state.last_tick.in_collision, state.last_tick.delta_mov)
        env._last_info = info_from_step(result, terminated, truncated)
        env._last_reward = float(reward)
        if terminated or truncated:
            success = bool(result.success)
            break

    stats = tick_stats_meta(loop.stats, bool(params.realtime))
    warn_if_realtime_refused(loop.stats, params)
    for event in loop.events:
        logger.warning("haptic loop: %s at tick %d (%.1f us): rendered zero force", event.kind, event.tick,
                       event.value)
    arrays = _to_arrays(rows)
    meta: dict[str, Any] = {
        "seed": int(seed),
        "condition": config.condition,
        "start": {"T_world_outer": np.asarray(start.T_world_outer, dtype=np.float64).tolist(),
                  "inner_tip_position_m": np.asarray(start.inner_tip_position_m, dtype=np.float64).tolist()},
        "operator_style": operator.style.to_dict(),
        "env_config": config.to_dict(),
        "success": success,
        "length": int(len(rows["action"])),
        "tick_stats": stats,
        "device": device.info(),
    }
    return arrays, meta


def tick_stats_meta(stats: _core.TickStats, realtime: bool) -> dict[str, Any]:
    """The ``tick_stats`` meta of a demonstration file (keys of format version 1: periods as ``*_us``; tick
    compute percentiles ``median_compute_us`` / ``p99_compute_us`` with 1 us resolution;
    ``realtime_priority_applied`` whether the loop's thread ran at SCHED_FIFO)."""
    return {"ticks": stats.ticks, "periods": stats.periods, "median_us": stats.median_period_us,
            "p99_us": stats.p99_period_us, "max_us": stats.max_period_us, "overruns": stats.overruns,
            "non_finite_events": stats.non_finite_events, "clamped_ticks": stats.clamped_ticks,
            "rate_limited_ticks": stats.rate_limited_ticks, "max_compute_us": stats.max_compute_us,
            "compute_samples": stats.compute_samples, "median_compute_us": stats.median_compute_us,
            "p99_compute_us": stats.p99_compute_us, "realtime_priority_applied": stats.realtime_priority_applied,
            "realtime": realtime}


def _make_params(realtime: bool, params: _core.HapticLoopParams | None) -> _core.HapticLoopParams:
    return loop_params(realtime=realtime or (params is not None and params.realtime), params=params)


def _to_arrays(rows: dict[str, list[Any]]) -> dict[str, np.ndarray]:
    n = len(rows["action"])
    shapes = {"handle_pose_world": (4, 4), "handle_velocity_m_per_s": (3,), "joint_positions_rad": (7,),
              "joint_torques_n_m": (7,), "action": (3,), "operator_force_n": (3,), "normal_force_n": (3,),
              "friction_force_n": (3,), "lateral_offset_m": (2,), "visual": (_core.VISUAL_RAYS, 4)}
    dtypes = {"delta_coll": np.uint8, "delta_mov": np.int8, "success": np.uint8}
    out: dict[str, np.ndarray] = {}
    for key in ARRAY_KEYS:
        dtype = dtypes.get(key, np.float64)
        values = rows[key]
        if values:
            out[key] = np.asarray(values, dtype=dtype)
        else:
            out[key] = np.zeros((0, *shapes.get(key, ())), dtype=dtype)
    for key in ("joint_torques_n_m", "action", "operator_force_n", "reward", "success", "feedback_peak_n"):
        assert out[key].shape[0] == n, key
    return out
