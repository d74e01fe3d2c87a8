"""`PipeInsertion6DEnv`: the 6-DOF pipe-insertion task (issue 13 §4), ``gym.make("hapticsim/PipeInsertion6D-v0")``.

A separate id rather than ``dof=6`` on the paper's id: the action and observation spaces differ, and the
3-DOF environment stays exactly as it is.

The environment is thin over the C++ task ``_core.PipeInsertion6DTask`` (cpp/include/hapticsim/env/
pipe_insertion_6d.hpp): the 6-DOF rigid-body pipe (``PipeBody6Dof``: held by the remote-centre grip, multi-point
contact wrench, 1 kHz) driven in its WRENCH mode, ``decision_period_ticks`` ticks per action (20 ms by default).
:class:`hapticsim.envs.vec_env_6d.PipeInsertion6DVecEnv` steps N of them in one C++ call, bit for bit the same.

Action: Box(-1, 1, (6,)), the force on the handle (units of ``max_action_force_n`` per axis, world frame, at
the grip's compliance centre, the tip) and the torque on it (units of ``max_action_torque_n_m``, world);
finite values outside [-1, 1] are clipped, NaN/Inf or a wrong shape raise ValueError.

Observation (float32), by ``obs_mode``:
  force (14): F_normal (3, N), F_friction (3, N), depth (m), distance (m) -- the 3-DOF layout --, then the
              contact torque about the pipe's centre of mass (3, N m), the tilt (rad) of the pipe's axis
              from the bore axis and the axis' y, z components in the outer pipe's frame O (the tilt's
              direction; sin tilt = their norm)
  visual (261): the 3-DOF task's visual sensor, 64 rays x [hit outer pipe, hit pad, hit nothing, hit
              distance (m)] flattened row-major (``RayCaster.sense_visual`` with the default
              ``VisualSensorParams``), cast from the tilted pipe's frame I (tip centre, axis +x: the rays
              turn with the pipe), then depth, distance, tilt, axis y, axis z
  position (5): depth, distance, tilt, axis y, axis z
With ``distance_obs="lateral"`` the distance is replaced by its components, the tip centre's y and z in frame O
(m), as in the 3-DOF task, and every layout grows by one (force 15, visual 262, position 6): the distance's
column(s) follow depth, the rest move up by one.
Forces and torque are the means over the step's ticks of the contact wrench's normal and friction parts
summed over the contact points (world frame); depth and distance are the 3-DOF ones (tip centre in O). On the
step that reaches the pad the mean is over the ticks run up to the pad contact, as in the 3-DOF task (the Python
version of this environment divided by all ``decision_period_ticks`` there).

Start states: conditions "fixed", 1 and 2 of the paper (start_states.py) for the tip, with the pipe's axis
tilted from the bore axis by an angle uniform in [0, ``max_initial_tilt_rad``] (3 deg by default) about a
uniformly drawn direction perpendicular to the axis ("fixed": no tilt); starts whose tilted pipe touches the
outer pipe are redrawn; an explicit start (``options={"start": ...}``) in contact is refused (ValueError).
Reward: Eq. 11 on the step's F_normal/F_friction against the previous step's, + 1 on success, - 1/MaxStep on
every other step (MaxStep = ``max_episode_steps``). terminated = the pipe touched the pad at a tick of the step
(success); truncated = ``max_episode_steps`` reached.

State out and in, as the 3-DOF environment: ``copy.deepcopy(env)`` and ``pickle`` give an independent environment
in the same state (the episode part-way, the start generator included); ``get_state()`` / ``set_state()`` give the
same as plain JSON values (the task state as ``TaskState6D.to_array()``, layout ``_core.task_state_6d_layout()``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from gymnasium import spaces

from hapticsim import _core
from hapticsim.envs.env_state import start_6d_from_json, start_6d_to_json, task_state_6d_from_list
from hapticsim.envs.start_states import (  # noqa: F401  (Start6D, rotation_about, sample_start_6d: re-exported)
    Start6D,
    normalize_condition,
    rotation_about,
    sample_start_6d,
    start_6d_from_options,
)
from hapticsim.envs.task_env import TaskEnv, info_value, resolve_config

POSITION_BOUND_M = 1000.0
FORCE_BOUND_N = 1.0e5
TORQUE_BOUND_N_M = 1.0e5
OBS_MODES_6D: dict[str, Any] = {"force": _core.ObsMode.FORCE, "visual": _core.ObsMode.VISUAL,
                                 "position": _core.ObsMode.POSITION}
DISTANCE_OBS_6D: dict[str, Any] = {"scalar": _core.DistanceObs.SCALAR, "lateral": _core.DistanceObs.LATERAL}
# The core's parameter paths, as its validation names them, and the fields here that set them.
_CORE_FIELD_6D = {"body.dt_s": "dt_s", "body.contact.impedance.friction_coefficient": "friction_coefficient"}


@dataclass
class Env6DConfig:
    obs_mode: str = "force"                 # force (14) | visual (261) | position (5)
    distance_obs: str = "scalar"            # scalar (the paper's) | lateral (+1 value: y, z of the tip, m)
    condition: str | int = 1                # "fixed" | 1 | 2 (tip start distribution, Sec. 5.2/5.3)
    decision_period_ticks: int = 20         # 1 kHz ticks per policy step (20 ms)
    max_episode_steps: int = 1000           # policy steps before truncation; also the reward's MaxStep
    max_action_force_n: float = 50.0        # action 1.0 = this force per axis (N)
    max_action_torque_n_m: float = 5.0      # action 1.0 = this torque per axis (N m)
    max_initial_tilt_rad: float = math.radians(3.0)  # start tilt drawn uniform in [0, this], < 10 deg
    dt_s: float = 0.001
    friction_coefficient: float = 0.3       # mu of every contact point (Coulomb)
    outer_bore_radius_m: float = 0.060
    inner_outer_radius_m: float = 0.055
    inner_wall_thickness_m: float = 0.005
    pad_depth_m: float = 0.5

    def __post_init__(self) -> None:
        self.validate()

    def validate(self) -> None:
        """Raise ValueError naming the first bad field."""
        if self.obs_mode not in OBS_MODES_6D:
            raise ValueError(f"obs_mode: expected one of {list(OBS_MODES_6D)}, got {self.obs_mode!r}")
        if self.distance_obs not in DISTANCE_OBS_6D:
            raise ValueError(f"distance_obs: expected one of {list(DISTANCE_OBS_6D)}, got {self.distance_obs!r}")
        self.condition = normalize_condition(self.condition)
        for f in dataclasses.fields(self):
            if f.name in ("obs_mode", "distance_obs", "condition"):
                continue
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ValueError(f"{f.name}: expected a finite number, got {value!r}")
            if f.type == "int" and not isinstance(value, int):
                raise ValueError(f"{f.name}: expected an integer, got {value!r}")
        for name in ("decision_period_ticks", "max_episode_steps"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name}: must be >= 1, got {getattr(self, name)!r}")
            if getattr(self, name) >= 2**31:
                raise ValueError(f"{name}: out of range, got {getattr(self, name)!r}")
        for name in ("max_action_force_n", "max_action_torque_n_m", "dt_s"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name}: must be > 0, got {getattr(self, name)!r}")
        if not 0.0 <= self.max_initial_tilt_rad < math.radians(10.0):
            raise ValueError(f"max_initial_tilt_rad: must be in [0, 10 deg), got {self.max_initial_tilt_rad!r}")
        if not 0.0 <= self.friction_coefficient <= 2.0:
            raise ValueError(f"friction_coefficient: must be in [0, 2], got {self.friction_coefficient!r}")
        try:
            self.task_params(_core.PipeScene(self.scene_params()))  # scene, body and task validated by the core
        except ValueError as err:
            message = str(err)
            for core, name in _CORE_FIELD_6D.items():
                message = message.replace(core, name)
            raise ValueError(message) from None

    @property
    def obs_dim(self) -> int:
        return int(_core.observation_dim_6d(OBS_MODES_6D[self.obs_mode], DISTANCE_OBS_6D[self.distance_obs]))

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    def scene_params(self) -> _core.PipeSceneParams:
        p = _core.PipeSceneParams()
        p.outer.bore_radius_m = self.outer_bore_radius_m
        p.inner.outer_radius_m = self.inner_outer_radius_m
        p.inner.wall_thickness_m = self.inner_wall_thickness_m
        p.pad_depth_m = self.pad_depth_m
        p.validate()
        return p

    def body_params(self, scene: _core.PipeScene) -> _core.PipeBody6DofParams:
        p = _core.PipeBody6DofParams()
        p.dt_s = self.dt_s
        p.contact.impedance.friction_coefficient = self.friction_coefficient
        p.validate(scene)
        return p

    def task_params(self, scene: _core.PipeScene) -> _core.PipeInsertion6DParams:
        """The C++ task's parameters for ``scene`` (validated against it)."""
        p = _core.PipeInsertion6DParams()
        p.body = self.body_params(scene)
        p.obs_mode = OBS_MODES_6D[self.obs_mode]
        p.distance_obs = DISTANCE_OBS_6D[self.distance_obs]
        p.decision_period_ticks = self.decision_period_ticks
        p.max_episode_steps = self.max_episode_steps
        p.max_action_force_n = self.max_action_force_n
        p.max_action_torque_n_m = self.max_action_torque_n_m
        p.validate(scene)
        return p


def observation_space_6d(config: Env6DConfig) -> spaces.Box:
    """The Box of `config`'s layout (module docstring) with the bounds each component can take."""
    if config.distance_obs == "lateral":
        pos_low, pos_high = [-POSITION_BOUND_M] * 3, [POSITION_BOUND_M] * 3
    else:
        pos_low, pos_high = [-POSITION_BOUND_M, 0.0], [POSITION_BOUND_M, POSITION_BOUND_M]
    tilt_low, tilt_high = [0.0, -1.0, -1.0], [math.pi, 1.0, 1.0]
    if config.obs_mode == "force":
        low = [-FORCE_BOUND_N] * 6 + pos_low + [-TORQUE_BOUND_N_M] * 3 + tilt_low
        high = [FORCE_BOUND_N] * 6 + pos_high + [TORQUE_BOUND_N_M] * 3 + tilt_high
    elif config.obs_mode == "visual":
        max_range = _core.VisualSensorParams().max_range_m
        low = [0.0, 0.0, 0.0, 0.0] * _core.VISUAL_RAYS + pos_low + tilt_low
        high = [1.0, 1.0, 1.0, max_range] * _core.VISUAL_RAYS + pos_high + tilt_high
    else:
        low, high = pos_low + tilt_low, pos_high + tilt_high
    return spaces.Box(np.array(low, dtype=np.float32), np.array(high, dtype=np.float32), dtype=np.float32)


def check_action_6d(action: Any, name: str = "action") -> np.ndarray:
    """(6,) float64 copy of `action`, or ValueError for a wrong shape or a non-finite value (the task clips)."""
    a = np.asarray(action, dtype=np.float64)
    if a.shape != (6,):
        raise ValueError(f"{name}: expected shape (6,), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name}: non-finite value in {a.tolist()}")
    return a


# The step info's keys (the StepResult6D attributes they are read from) and their kinds.
INFO_FIELDS_6D = (("is_success", "bool"), ("contact_ticks", "int"), ("max_depth_m", "float"), ("num_contacts", "int"),
                  ("tilt_rad", "float"), ("applied_force_n", "vector3"), ("applied_torque_n_m", "vector3"))


def frame_state_6d(task: _core.PipeInsertion6DTask, state: _core.TaskState6D, applied_force_n: np.ndarray,
                   reward: float = 0.0, success: bool = False) -> Any:
    """The renderer's FrameState of a 6-DOF task state (the pipe drawn at its tip, along its tilted axis)."""
    from hapticsim import render

    points = np.asarray(state.contact_points_world_m, dtype=np.float64).reshape(-1, 3)
    T_inner = np.asarray(task.T_world_inner(state), dtype=np.float64)
    return render.FrameState(
        T_world_outer=np.asarray(state.T_world_outer), inner_tip_position_m=T_inner[:3, 3],
        R_world_inner=T_inner[:3, :3],
        contact_points_world_m=points, normal_force_n=np.asarray(state.previous_normal_force_n),
        friction_force_n=np.asarray(state.previous_friction_force_n), applied_force_n=applied_force_n,
        step=int(state.steps), reward=reward, success=success, in_collision=len(points) > 0)


class PipeInsertion6DEnv(TaskEnv):
    """Insert the tilting 6-DOF inner pipe into the outer pipe until it touches the pad."""

    STATE_KIND = "PipeInsertion6DEnv"
    _state: _core.TaskState6D
    INFO_FIELDS = INFO_FIELDS_6D

    def __init__(self, obs_mode: str = "force", condition: str | int = 1, render_mode: str | None = None,
                 config: Env6DConfig | None = None, **overrides: Any) -> None:
        super().__init__()
        config = resolve_config(Env6DConfig, config, overrides, obs_mode=obs_mode, condition=condition)
        self._setup(config, render_mode)
        self.config: Env6DConfig = config
        self.task = self._make_task(config)
        self._state = _core.TaskState6D()
        self.observation_space = observation_space_6d(config)
        self.action_space = spaces.Box(-1.0, 1.0, (6,), dtype=np.float32)
        self.start: Start6D | None = None

    # ----------------------------------------------------------------------------------- hooks
    def _make_task(self, config: Env6DConfig) -> _core.PipeInsertion6DTask:
        return _core.PipeInsertion6DTask(self.scene, config.task_params(self.scene))

    def _draw_start(self, options: dict[str, Any] | None) -> Start6D:
        """{"start": Start6D | dict} keys: T_world_outer, T_world_inner, both (4, 4)."""
        c = self.config
        return start_6d_from_options(options, self.np_random, c.condition, c.max_initial_tilt_rad, self.scene,
                                     self._query)

    def _check_action(self, action: Any) -> np.ndarray:
        return check_action_6d(action)

    def _step_info(self, result: Any, terminated: bool, truncated: bool) -> dict[str, Any]:
        return info_from_step_6d(result, terminated, truncated)

    # ------------------------------------------------------------------------------ state out and in
    def _start_to_json(self, start: Any) -> dict[str, Any] | None:
        return start_6d_to_json(start)

    def _start_from_json(self, value: Any, name: str) -> Start6D | None:
        return start_6d_from_json(value, name)

    def _task_state_from_list(self, values: Any, name: str) -> _core.TaskState6D:
        return task_state_6d_from_list(values, name)

    # --------------------------------------------------------------------------------- inspection
    @property
    def state(self) -> _core.TaskState6D:
        """The C++ task state (read-only copy): the pipe, the grip, the contact points, the episode counters."""
        return self._state.copy()

    def T_world_inner(self) -> np.ndarray:
        """(4, 4) pose of the inner pipe's frame I (tip centre, axis +x), world (privileged)."""
        return np.asarray(self.task.T_world_inner(self._state), dtype=np.float64)

    def tip_in_outer_frame(self) -> np.ndarray:
        """(3,) tip centre in the outer pipe's frame O (privileged)."""
        T = self._T_outer()
        tip: np.ndarray = T[:3, :3].T @ (self.T_world_inner()[:3, 3] - T[:3, 3])
        return tip

    def axis_in_outer_frame(self) -> np.ndarray:
        """(3,) unit axis of the inner pipe in frame O ((1, 0, 0) when coaxial)."""
        axis: np.ndarray = self._T_outer()[:3, :3].T @ self.T_world_inner()[:3, 0]
        return axis

    @property
    def R_world_outer(self) -> np.ndarray:
        R: np.ndarray = self._T_outer()[:3, :3].copy()
        return R

    def _T_outer(self) -> np.ndarray:
        return np.asarray(self._state.T_world_outer, dtype=np.float64)

    def frame_state(self) -> Any:
        info = self._last_info
        return frame_state_6d(self.task, self._state, np.asarray(info.get("applied_force_n", np.zeros(3))),
                              self._last_reward, bool(info.get("is_success", False)))


def info_from_step_6d(result: Any, terminated: bool, truncated: bool) -> dict[str, Any]:
    """The step info of a StepResult6D (or of any object with its attributes; ``is_success`` from ``success``),
    with ``TimeLimit.truncated`` on truncation."""
    info = {key: info_value(kind, getattr(result, "success" if key == "is_success" else key))
            for key, kind in INFO_FIELDS_6D}
    if truncated and not terminated:
        info["TimeLimit.truncated"] = True
    return info
