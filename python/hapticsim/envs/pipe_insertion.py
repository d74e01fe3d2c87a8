"""`PipeInsertionEnv`: the Gymnasium environment of the paper's learning phase, thin over the C++ task.

Observation (float32), by ``obs_mode`` (Sec. 4; layouts in cpp/include/hapticsim/task/pipe_insertion.hpp):
  force (8): F_normal (3, N), F_friction (3, N), depth (m), distance (m)
  visual (258): 64 rays x [hit outer pipe, hit pad, hit nothing, hit distance (m)], depth, distance
  position (2): depth, distance
depth = x of the inner pipe's tip centre in the outer pipe's frame (0 at the mouth, 0.5 m at the pad);
distance = distance of the tip centre from the outer pipe's centre line. With ``distance_obs="lateral"``
(an extension, not in the paper) the distance is replaced by its components, the tip centre's y and z in
the outer pipe's frame (m), and every layout grows by one (force 9, visual 259, position 3).
Action: Box(-1, 1, (3,)), the Cartesian force on the handle in units of ``max_action_force_n`` per axis;
finite values outside [-1, 1] are clipped, NaN/Inf or a wrong shape raise ValueError.
Reward: Eq. 11 + 1 on success - 1/MaxStep per other step. terminated = the pad is touched (success);
truncated = ``max_episode_steps`` reached. One step = ``decision_period_ticks`` haptic ticks (20 ms).

State out and in: ``copy.deepcopy(env)`` and ``pickle.loads(pickle.dumps(env))`` give an independent environment
in the same state (the episode part-way, the start-sampling generator included), whose next observations equal
the original's for the same actions. ``get_state()`` / ``set_state()`` give the same state as plain JSON values
(no pickle on disk; see :mod:`hapticsim.envs.env_state`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

from hapticsim import _core
from hapticsim.envs.config import EnvConfig
from hapticsim.envs.env_state import start_from_json, start_to_json, task_state_from_list
from hapticsim.envs.start_states import Start, start_from_options
from hapticsim.envs.task_env import TaskEnv, resolve_config
from hapticsim.envs.task_env import scene_geometry as scene_geometry  # re-exported: the viewers import it from here

# Finite bounds that no episode reaches: the handle moves at most 0.43 m/s (max force / damping), so
# 10,000 steps of 20 ms cover under 90 m; contact forces stay under 2 kN (K_c x 2 mm + B_c x 0.43 m/s).
POSITION_BOUND_M = 1000.0
FORCE_BOUND_N = 1.0e5



def observation_space(config: EnvConfig) -> spaces.Box:
    """The Box of ``config.obs_mode`` with the bounds each component can take."""
    if config.distance_obs == "lateral":
        depth_distance_low = [-POSITION_BOUND_M] * 3
        depth_distance_high = [POSITION_BOUND_M] * 3
    else:
        depth_distance_low, depth_distance_high = [-POSITION_BOUND_M, 0.0], [POSITION_BOUND_M, POSITION_BOUND_M]
    if config.obs_mode == "force":
        low = [-FORCE_BOUND_N] * 6 + depth_distance_low
        high = [FORCE_BOUND_N] * 6 + depth_distance_high
    elif config.obs_mode == "visual":
        max_range = _core.VisualSensorParams().max_range_m
        low = [0.0, 0.0, 0.0, 0.0] * _core.VISUAL_RAYS + depth_distance_low
        high = [1.0, 1.0, 1.0, max_range] * _core.VISUAL_RAYS + depth_distance_high
    else:
        low, high = depth_distance_low, depth_distance_high
    return spaces.Box(np.array(low, dtype=np.float32), np.array(high, dtype=np.float32), dtype=np.float32)


def check_action(action: Any, name: str = "action") -> np.ndarray:
    """(3,) float64 copy of `action`, or ValueError for a wrong shape or a non-finite value."""
    a = np.asarray(action, dtype=np.float64)
    if a.shape != (3,):
        raise ValueError(f"{name}: expected shape (3,), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name}: non-finite value in {a.tolist()}")
    return a


def info_from_step(result: _core.StepResult, terminated: bool, truncated: bool) -> dict[str, Any]:
    out = {
        "is_success": bool(result.success),
        "contact_ticks": int(result.contact_ticks),
        "max_depth_m": float(result.max_depth_m),
        "applied_force_n": np.asarray(result.applied_force_n, dtype=np.float64),
    }
    if truncated and not terminated:
        out["TimeLimit.truncated"] = True
    return out


class PipeInsertionEnv(TaskEnv):
    """Insert the inner pipe into the outer pipe until it touches the pad at 0.5 m depth."""

    STATE_KIND = "PipeInsertionEnv"
    _state: _core.TaskState
    INFO_FIELDS = (("is_success", "bool"), ("contact_ticks", "int"), ("max_depth_m", "float"),
                   ("applied_force_n", "vector3"))

    def __init__(self, obs_mode: str = "force", condition: str | int = 1, render_mode: str | None = None,
                 config: EnvConfig | None = None, **overrides: Any) -> None:
        super().__init__()
        config = resolve_config(EnvConfig, config, overrides, obs_mode=obs_mode, condition=condition)
        self._setup(config, render_mode)
        self.config: EnvConfig = config
        self.task = self._make_task(config)
        self._state = _core.TaskState()
        self.observation_space = observation_space(config)
        self.action_space = spaces.Box(-1.0, 1.0, (3,), dtype=np.float32)
        self.start: Start | None = None

    # ----------------------------------------------------------------------------------- hooks
    def _make_task(self, config: EnvConfig) -> _core.PipeInsertionTask:
        return _core.PipeInsertionTask(self.scene, config.task_params())

    def _draw_start(self, options: dict[str, Any] | None) -> Start:
        """{"start": Start | dict} keys: T_world_outer (4, 4), inner_tip_position_m (3,)."""
        return start_from_options(options, self.np_random, self.config.condition, self.scene, self._query)

    def _check_action(self, action: Any) -> np.ndarray:
        return check_action(action)

    def _step_info(self, result: Any, terminated: bool, truncated: bool) -> dict[str, Any]:
        return info_from_step(result, terminated, truncated)

    # ------------------------------------------------------------------------------ state out and in
    def _start_to_json(self, start: Any) -> dict[str, Any] | None:
        return start_to_json(start)

    def _start_from_json(self, value: Any, name: str) -> Start | None:
        return start_from_json(value, name)

    def _task_state_from_list(self, values: Any, name: str) -> _core.TaskState:
        return task_state_from_list(values, name)

    # --------------------------------------------------------------------------------- inspection
    @property
    def state(self) -> _core.TaskState:
        """The C++ task state (read-only copy): positions, velocity, contact of the last tick."""
        return self._state.copy()

    def tip_in_outer_frame(self) -> np.ndarray:
        """(3,) position of the inner pipe's tip centre in the outer pipe's frame O (privileged)."""
        T = np.asarray(self._state.T_world_outer)
        tip: np.ndarray = T[:3, :3].T @ (np.asarray(self._state.position_m) - T[:3, 3])
        return tip

    def frame_state(self) -> Any:
        from hapticsim import render

        s = self._state
        points = np.asarray(s.contact_point_world_m).reshape(1, 3) if s.in_collision else np.zeros((0, 3))
        return render.FrameState(
            T_world_outer=np.asarray(s.T_world_outer), inner_tip_position_m=np.asarray(s.position_m),
            contact_points_world_m=points, normal_force_n=np.asarray(s.previous_normal_force_n),
            friction_force_n=np.asarray(s.previous_friction_force_n),
            applied_force_n=np.asarray(self._last_info.get("applied_force_n", np.zeros(3))),
            step=int(s.steps), reward=self._last_reward, success=bool(self._last_info.get("is_success", False)),
            in_collision=bool(s.in_collision))
