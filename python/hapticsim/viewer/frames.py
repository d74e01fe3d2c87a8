"""What the viewer draws: one :class:`ViewFrame` per instant, whatever produced it.

A frame is built from the C++ task state after a decision step (:func:`frame_from_state`), so a demo
replay, a policy, the scripted controller and teleoperation all give the same fields; a 6-DOF episode's frame
comes from the 6-DOF environment (:func:`frame_from_env_6d`). Units SI, world frame. The inner pipe's frame I
has its origin at the tip centre; in the 3-DOF task it only translates (I axis-aligned with the world,
``R_world_inner`` None), in the 6-DOF task it tilts (``R_world_inner`` its rotation). The outer pipe's frame O
sits at ``T_world_outer``.

Core results are read in two places here, by field name through :func:`field` (works for the dicts the
bindings return today and for attribute classes with the same names): the HapticLoop step ``info``
(``success``, ``delta_coll``, ``delta_mov``) and the loop's tick statistics.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from dataclasses import field as dc_field
from typing import Any

import numpy as np

from hapticsim import _core

TICK_STAT_FIELDS = ("ticks", "periods", "median_us", "p99_us", "max_us", "overruns", "non_finite_events",
                    "clamped_ticks", "rate_limited_ticks", "max_compute_us", "compute_samples", "median_compute_us",
                    "p99_compute_us", "realtime_priority_applied")


def field(result: Any, name: str, default: Any = None) -> Any:
    """``result[name]`` for a dict, ``result.name`` for a bound result class; `default` when absent."""
    if isinstance(result, Mapping):
        return result.get(name, default)
    return getattr(result, name, default)


# The bound TickStats' names of the period fields (a demonstration's meta calls them *_us).
_TICK_STAT_ATTRIBUTES = {"median_us": "median_period_us", "p99_us": "p99_period_us", "max_us": "max_period_us"}


def tick_stats_dict(stats: Any) -> dict[str, Any]:
    """The loop's tick statistics (dict or the bound TickStats) as a plain dict of TICK_STAT_FIELDS."""
    if isinstance(stats, dict):
        return {k: stats[k] for k in TICK_STAT_FIELDS if k in stats}
    out: dict[str, Any] = {}
    for k in TICK_STAT_FIELDS:
        value = getattr(stats, _TICK_STAT_ATTRIBUTES.get(k, k), None)
        if value is not None:
            out[k] = value
    return out


@dataclass(frozen=True)
class ViewFrame:
    """One instant of an episode as the viewer shows it (SI units, world frame).

    feedback_force_n is the force rendered to the operator on the step's last tick (the loop's safe
    feedback; zero where no loop ran). visual_rays is (64, 4) [hit outer, hit pad, hit nothing, distance m]
    or None. target_position_m is the teleoperation target (the gizmo), None for other sources. The 6-DOF
    task's frames also carry the inner pipe's rotation R_world_inner (3, 3), its tilt from the bore axis
    (rad) and the contact torque about its centre of mass (N m); None for the 3-DOF task.
    """

    time_s: float
    step: int
    T_world_outer: np.ndarray
    tip_position_m: np.ndarray
    velocity_m_per_s: np.ndarray
    contact_points_world_m: np.ndarray
    normal_force_n: np.ndarray
    friction_force_n: np.ndarray
    feedback_force_n: np.ndarray
    applied_force_n: np.ndarray
    depth_m: float
    distance_m: float
    in_collision: bool
    delta_coll: bool
    delta_mov: int
    success: bool
    done: bool
    visual_rays: np.ndarray | None = None
    target_position_m: np.ndarray | None = None
    tick_stats: dict[str, Any] = dc_field(default_factory=dict)
    label: str = ""
    R_world_inner: np.ndarray | None = None
    tilt_rad: float | None = None
    contact_torque_n_m: np.ndarray | None = None

    @property
    def normal_force_magnitude_n(self) -> float:
        return float(np.linalg.norm(self.normal_force_n))

    @property
    def friction_force_magnitude_n(self) -> float:
        return float(np.linalg.norm(self.friction_force_n))


def visual_rays_of(loop: _core.HapticLoop, state: _core.TaskState) -> np.ndarray:
    """(64, 4) visual sensor reading of `state` (the C++ task's visual observation)."""
    obs = np.asarray(loop.observe(state, _core.ObsMode.VISUAL, _core.DistanceObs.SCALAR))
    return np.array(obs[: _core.VISUAL_RAYS * 4].reshape(_core.VISUAL_RAYS, 4), dtype=np.float64)


def frame_from_state(state: _core.TaskState, loop: _core.HapticLoop, *, time_s: float,
                     info: Any = None, feedback_n: np.ndarray | None = None,
                     applied_force_n: np.ndarray | None = None, with_rays: bool = False,
                     target_position_m: np.ndarray | None = None, tick_stats: Any = None,
                     label: str = "") -> ViewFrame:
    """The frame of `state` after a step whose HapticLoop `info` (None before the first step) and
    rendered `feedback_n` (last tick) are given."""
    position = np.asarray(loop.observe(state, _core.ObsMode.POSITION, _core.DistanceObs.SCALAR))
    in_collision = bool(state.in_collision)
    points = np.asarray(state.contact_point_world_m, dtype=np.float64).reshape(1, 3) if in_collision \
        else np.zeros((0, 3))
    zeros = np.zeros(3)
    return ViewFrame(
        time_s=float(time_s), step=int(state.steps),
        T_world_outer=np.asarray(state.T_world_outer, dtype=np.float64).copy(),
        tip_position_m=np.asarray(state.position_m, dtype=np.float64).copy(),
        velocity_m_per_s=np.asarray(state.velocity_m_per_s, dtype=np.float64).copy(),
        contact_points_world_m=points,
        normal_force_n=np.asarray(state.previous_normal_force_n, dtype=np.float64).copy(),
        friction_force_n=np.asarray(state.previous_friction_force_n, dtype=np.float64).copy(),
        feedback_force_n=zeros if feedback_n is None else np.asarray(feedback_n, dtype=np.float64).copy(),
        applied_force_n=zeros if applied_force_n is None else np.asarray(applied_force_n, dtype=np.float64).copy(),
        depth_m=float(position[0]), distance_m=float(position[1]), in_collision=in_collision,
        # the indicators of the step's last tick (HapticLoop.step leaves them in state.last_tick)
        delta_coll=bool(state.last_tick.in_collision) if info is not None else False,
        delta_mov=int(state.last_tick.delta_mov) if info is not None else 0,
        success=bool(field(info, "success", False)) if info is not None else False,
        done=bool(state.done),
        visual_rays=visual_rays_of(loop, state) if with_rays else None,
        target_position_m=None if target_position_m is None else np.asarray(target_position_m, dtype=np.float64),
        tick_stats=tick_stats_dict(tick_stats) if tick_stats is not None else {},
        label=label)


def frame_from_env_6d(env: Any, *, time_s: float, info: Mapping[str, Any] | None = None,
                      label: str = "") -> ViewFrame:
    """The frame of a :class:`hapticsim.envs.PipeInsertion6DEnv` after a step whose `info` is given (None
    before the first step). Every contact point is drawn; depth and distance are the tip centre's in O (the
    3-DOF definitions); the 6-DOF task has no δ_mov gate (0) and renders no feedback through a loop (zero)."""
    state = env._state  # the environment's own state (same package, read-only here)
    T_inner = np.asarray(env.T_world_inner(), dtype=np.float64)
    tip_o = np.asarray(env.tip_in_outer_frame(), dtype=np.float64)
    axis_o = np.asarray(env.axis_in_outer_frame(), dtype=np.float64)
    points = np.asarray(state.contact_points_world_m, dtype=np.float64).reshape(-1, 3).copy()
    zeros = np.zeros(3)
    applied = np.asarray(info["applied_force_n"], dtype=np.float64) if info is not None else zeros
    return ViewFrame(
        time_s=float(time_s), step=int(state.steps),
        T_world_outer=np.asarray(state.T_world_outer, dtype=np.float64).copy(),
        tip_position_m=T_inner[:3, 3].copy(),
        velocity_m_per_s=np.asarray(state.body.pipe.velocity_m_per_s, dtype=np.float64).copy(),
        contact_points_world_m=points,
        normal_force_n=np.asarray(state.previous_normal_force_n, dtype=np.float64).copy(),
        friction_force_n=np.asarray(state.previous_friction_force_n, dtype=np.float64).copy(),
        feedback_force_n=zeros, applied_force_n=applied.copy(),
        depth_m=float(tip_o[0]), distance_m=float(np.hypot(tip_o[1], tip_o[2])),
        in_collision=bool(state.in_collision), delta_coll=info is not None and bool(state.in_collision), delta_mov=0,
        success=bool(info is not None and info["is_success"]), done=bool(state.done),
        label=label, R_world_inner=T_inner[:3, :3].copy(),
        tilt_rad=float(np.arccos(np.clip(axis_o[0], -1.0, 1.0))),
        contact_torque_n_m=np.asarray(state.previous_contact_torque_n_m, dtype=np.float64).copy())
