"""One 6-DOF demonstration: the simulated operator on ``hapticsim/PipeInsertion6D-v0``, recorded in the
``.hsdemo`` 6-DOF layout (task ``"6d"``, format version 2; :mod:`hapticsim.demos.codec`).

Per decision step the operator's force and torque are sampled once and held over the step's
``decision_period_ticks`` 1 kHz ticks (action = force / max_action_force_n, torque / max_action_torque_n_m,
clipped to [-1, 1]); the environment steps the 6-DOF rigid-body pipe. The 6-DOF task has no haptic loop or
device model yet (no C++ 1 kHz loop over ``PipeBody6Dof``, no 6-DOF simulated Panda): the operator acts on the
environment directly, so no joint or feedback arrays are recorded.

Arrays (N = steps taken; observation-like ones have N + 1 rows, row i before step i and row N the final state):
the environment's observation values (float32, stored exactly as float64) split into normal_force_n,
friction_force_n, depth_m, distance_m, contact_torque_n_m, tilt_rad, axis_yz; the pose of the inner pipe's
frame I (float64): tip_position_m (world), orientation_wxyz (unit quaternion, w >= 0), lateral_offset_m (the
tip's y, z in the outer pipe's frame); time_s; delta_coll (the step before the row had a contact tick); per
step: action (6), operator_force_n, operator_torque_n_m, reward, success. Replaying ``action`` from the start
in a fresh environment reproduces every row (``Demonstration.replay``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from hapticsim.dci.operator_6d import SimulatedOperator6D, operator_action_6d, operator_view_6d

OBS_KEYS_6D = ("time_s", "normal_force_n", "friction_force_n", "depth_m", "distance_m", "contact_torque_n_m",
               "tilt_rad", "axis_yz", "lateral_offset_m", "tip_position_m", "orientation_wxyz", "delta_coll")
STEP_KEYS_6D = ("action", "operator_force_n", "operator_torque_n_m", "reward", "success")


def quaternion_wxyz(R: np.ndarray) -> np.ndarray:
    """The unit quaternion (w, x, y, z), w >= 0, of the rotation matrix `R` (Shepperd's method: the largest
    of the four squared components is computed first, so the division is well conditioned)."""
    m = np.asarray(R, dtype=np.float64)
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    candidates = (trace, m[0, 0], m[1, 1], m[2, 2])
    k = int(np.argmax(candidates))
    if k == 0:
        s = 2.0 * math.sqrt(1.0 + trace)
        q = [0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s]
    elif k == 1:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = [(m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s]
    elif k == 2:
        s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = [(m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s]
    else:
        s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = [(m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s]
    out = np.asarray(q, dtype=np.float64)
    out /= np.linalg.norm(out)
    result: np.ndarray = -out if out[0] < 0.0 else out
    return result


def record_observation_6d(rows: dict[str, list[Any]], env: Any, obs: np.ndarray, time_s: float,
                          in_contact: bool) -> None:
    """Append one row of the observation-like arrays: the force observation `obs` (14,) split into its
    fields, the pipe's pose from the environment (float64)."""
    o = np.asarray(obs, dtype=np.float64)
    if o.shape != (14,):
        raise ValueError(f"obs: expected the 6-DOF force observation (14,), got shape {o.shape}")
    base = env.unwrapped
    T = np.asarray(base.T_world_inner(), dtype=np.float64)
    rows["time_s"].append(time_s)
    rows["normal_force_n"].append(o[0:3])
    rows["friction_force_n"].append(o[3:6])
    rows["depth_m"].append(o[6])
    rows["distance_m"].append(o[7])
    rows["contact_torque_n_m"].append(o[8:11])
    rows["tilt_rad"].append(o[11])
    rows["axis_yz"].append(o[12:14])
    rows["lateral_offset_m"].append(np.asarray(base.tip_in_outer_frame(), dtype=np.float64)[1:3])
    rows["tip_position_m"].append(T[:3, 3])
    rows["orientation_wxyz"].append(quaternion_wxyz(T[:3, :3]))
    rows["delta_coll"].append(int(bool(in_contact)))


def run_demonstration_6d(env: Any, operator: SimulatedOperator6D, seed: int
                         ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Run one demonstration from ``env.reset(seed=seed)`` (a PipeInsertion6DEnv of obs_mode "force") until
    success or truncation; deterministic (the same seed and operator give the same arrays). Returns (arrays,
    meta) for :func:`hapticsim.demos.codec.write_demonstration` with ``task="6d"``; meta: seed, condition, start
    {T_world_outer, inner_tip_position_m, T_world_inner}, operator_style, env_config, success, length, jams,
    rim_touches, torque_touches."""
    base = env.unwrapped
    config = base.config
    if config.obs_mode != "force":
        raise ValueError(f"obs_mode: the operator feels the force observation; record with obs_mode 'force' "
                         f"(every layout is recorded), got {config.obs_mode!r}")
    obs, info = env.reset(seed=int(seed))
    start = info["start"]
    operator.reset(seed=int(seed))
    step_time = config.decision_period_ticks * config.dt_s
    max_force, max_torque = float(config.max_action_force_n), float(config.max_action_torque_n_m)
    rows: dict[str, list[Any]] = {k: [] for k in (*OBS_KEYS_6D, *STEP_KEYS_6D)}
    record_observation_6d(rows, env, obs, 0.0, False)
    success = False
    step = 0
    while True:
        force, torque = operator.act(obs, operator_view_6d(env))
        action = operator_action_6d(force, torque, max_force, max_torque)  # sampled once, held over the step
        obs, reward, terminated, truncated, info = env.step(action)
        step += 1
        rows["action"].append(action)
        rows["operator_force_n"].append(action[:3] * max_force)
        rows["operator_torque_n_m"].append(action[3:] * max_torque)
        rows["reward"].append(float(reward))
        rows["success"].append(int(bool(info["is_success"])))
        record_observation_6d(rows, env, obs, step * step_time, info["contact_ticks"] > 0)
        if terminated or truncated:
            success = bool(info["is_success"])
            break
    arrays = _to_arrays(rows)
    meta: dict[str, Any] = {
        "seed": int(seed),
        "condition": config.condition,
        "start": {"T_world_outer": np.asarray(start.T_world_outer, dtype=np.float64).tolist(),
                  "inner_tip_position_m": np.asarray(start.T_world_inner, dtype=np.float64)[:3, 3].tolist(),
                  "T_world_inner": np.asarray(start.T_world_inner, dtype=np.float64).tolist()},
        "operator_style": operator.style.to_dict(),
        "env_config": config.to_dict(),
        "success": success,
        "length": step,
        "jams": int(operator.jams),
        "rim_touches": int(operator.rim_touches),
        "torque_touches": int(operator.torque_touches),
    }
    return arrays, meta


def _to_arrays(rows: dict[str, list[Any]]) -> dict[str, np.ndarray]:
    dtypes = {"delta_coll": np.uint8, "success": np.uint8}
    return {key: np.asarray(values, dtype=dtypes.get(key, np.float64)) for key, values in rows.items()}
