"""The demonstration dataset API over the ``.hsdemo`` codec (:mod:`hapticsim.demos.codec`): a
:class:`Demonstration` (arrays, meta, file), loading a directory, imitation-learning pairs, the
compatibility check against an environment and the replay in a fresh C++ task.

Observations by mode (rows 0..N-1, the observation each action was chosen on; float64):
``force`` (8) = normal_force_n, friction_force_n, depth_m, distance_m; ``visual`` (258) = visual
flattened row-major, depth_m, distance_m; ``position`` (2) = depth_m, distance_m; with
``distance_obs="lateral"`` distance_m is replaced by the two columns of lateral_offset_m (9, 259, 3).
They are the C++ task's observations of that layout (the Gymnasium env returns them as float32).

6-DOF demonstrations (``Demonstration.task == "6d"``, ``hapticsim/PipeInsertion6D-v0``): ``force`` (14) =
normal_force_n, friction_force_n, depth_m, distance_m, contact_torque_n_m, tilt_rad, axis_yz; ``visual`` (261) =
the 64 x 4 visual sensor cast from the recorded pose of the pipe (tip_position_m, orientation_wxyz; the
environment's rays, float64 here, the environment's float32 values to rounding), depth_m, distance_m, tilt_rad,
axis_yz; ``position`` (5) = depth_m, distance_m, tilt_rad, axis_yz; ``distance_obs="lateral"`` replaces
distance_m by lateral_offset_m (15, 262, 6). The recorded ones are the environment's float32 observations
(stored exactly); actions are (N, 6). Replay steps a fresh PipeInsertion6DEnv from the recorded start pose.
"""

from __future__ import annotations

import math
import os
import warnings
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hapticsim import _core
from hapticsim.demos.codec import (
    FORMAT_VERSION,
    PARTIAL_SUFFIX,
    SUFFIX,
    TASK_3D,
    TASK_6D,
    TASKS,
    env_config_of,
    read_decoded,
)

OPERATOR_STYLE_KEYS = ("operator_style", "operator", "style")
# Observation dimension of each mode with the scalar distance (the lateral layout has one more).
OBS_DIMS = {"force": int(_core.FORCE_OBS_DIM), "visual": int(_core.VISUAL_OBS_DIM),
            "position": int(_core.POSITION_OBS_DIM)}
DISTANCE_LAYOUTS = ("scalar", "lateral")
# The 6-DOF task's observation dimensions with the scalar distance (Env6DConfig.obs_dim).
OBS_DIMS_6D = {"force": 14, "visual": int(_core.VISUAL_OBS_DIM_6D), "position": 5}

# EnvConfig fields that change what an observation or an action means (plus any "visual*" field).
LAYOUT_FIELDS = ("decision_period_ticks", "dt_s", "max_action_force_n", "num_normal_rays",
                 "outer_bore_radius_m", "outer_wall_thickness_m", "outer_length_m", "inner_outer_radius_m",
                 "inner_wall_thickness_m", "inner_length_m", "pad_depth_m")
# Env6DConfig fields that change what a 6-DOF observation or action means.
LAYOUT_FIELDS_6D = ("decision_period_ticks", "dt_s", "max_action_force_n", "max_action_torque_n_m",
                    "outer_bore_radius_m", "inner_outer_radius_m", "inner_wall_thickness_m", "pad_depth_m")



def _layout_of(config: Mapping[str, Any], task: str = TASK_3D) -> dict[str, Any]:
    if task == TASK_6D:
        return {k: config[k] for k in config if k in LAYOUT_FIELDS_6D}
    return {k: config[k] for k in config if k in LAYOUT_FIELDS or k.startswith("visual")}


def config_task(config: Mapping[str, Any]) -> str:
    """The task an environment configuration (dict) is for: its ``task`` key, else "6d" for an Env6DConfig's
    fields (``max_action_torque_n_m``), else "3d"."""
    task = config.get("task")
    if isinstance(task, str):
        return task
    return TASK_6D if "max_action_torque_n_m" in config else TASK_3D


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        return a == b or math.isclose(float(a), float(b), rel_tol=1e-12, abs_tol=0.0)
    return bool(a == b)


def _config_dict(env_config: Any) -> dict[str, Any]:
    if hasattr(env_config, "unwrapped") and not isinstance(env_config, Mapping):
        env_config = env_config.unwrapped  # a (wrapped) Gymnasium environment
    if hasattr(env_config, "config") and not isinstance(env_config, Mapping):
        env_config = env_config.config
    if hasattr(env_config, "to_dict"):
        env_config = env_config.to_dict()
    if not isinstance(env_config, Mapping):
        raise TypeError(f"env_config: expected an EnvConfig, a dict or an environment, got {type(env_config)}")
    return dict(env_config)


@dataclass
class Demonstration:
    """One recorded demonstration: its arrays (see the module docstring), meta and file."""

    arrays: dict[str, np.ndarray]
    meta: dict[str, Any]
    path: Path | None = field(default=None)
    task: str = TASK_3D              # "3d" (hapticsim/PipeInsertion-v0) or "6d" (hapticsim/PipeInsertion6D-v0)
    version: int = FORMAT_VERSION    # the file's format version

    def __post_init__(self) -> None:
        if self.task not in TASKS:
            raise ValueError(f"task: expected one of {list(TASKS)}, got {self.task!r}")

    @property
    def length(self) -> int:
        return int(self.arrays["action"].shape[0])

    @property
    def success(self) -> bool:
        return bool(self.meta["success"])

    @property
    def env_config(self) -> dict[str, Any]:
        config = env_config_of(self.meta)
        assert config is not None  # validated on read
        return config

    @property
    def operator_style(self) -> dict[str, Any] | None:
        for key in OPERATOR_STYLE_KEYS:
            if isinstance(self.meta.get(key), Mapping):
                return dict(self.meta[key])
        return None

    @property
    def name(self) -> str:
        return self.path.name if self.path is not None else "<demonstration>"

    def summary(self) -> dict[str, Any]:
        """name, seed, condition, success, length, duration_s and the peak |F_normal|, |F_friction| and
        rendered feedback (N) over the demonstration (feedback: NaN for a 6-DOF one, recorded without a device)."""
        a = self.arrays
        return {
            "name": self.name, "seed": self.meta.get("seed"), "condition": self.meta.get("condition"),
            "success": self.success, "length": self.length,
            "duration_s": float(a["time_s"][-1] - a["time_s"][0]),
            "peak_normal_force_n": float(np.max(np.linalg.norm(a["normal_force_n"], axis=1))),
            "peak_friction_force_n": float(np.max(np.linalg.norm(a["friction_force_n"], axis=1))),
            "peak_feedback_n": float(np.max(a["feedback_peak_n"])) if "feedback_peak_n" in a else math.nan,
        }

    def observations(self, obs_mode: str = "force", include_final: bool = False,
                     distance_obs: str = "scalar") -> np.ndarray:
        """(N, D) float64 observations each action was chosen on ((N + 1, D) with the final one), in the
        layout of `obs_mode` and `distance_obs` ("scalar" or "lateral"; "lateral" needs lateral_offset_m)."""
        a = self.arrays
        rows = self.length + 1 if include_final else self.length
        if self.task == TASK_6D:
            return self._observations_6d(obs_mode, rows, distance_obs)
        if distance_obs == "scalar":
            tail = np.stack([a["depth_m"], a["distance_m"]], axis=1)
        elif distance_obs == "lateral":
            if "lateral_offset_m" not in a:
                raise ValueError(f"{self.name}: no lateral_offset_m recorded (a file written before the lateral "
                                 "layout existed) so it has no distance_obs='lateral' observations; re-collect it")
            tail = np.concatenate([a["depth_m"][:, None], a["lateral_offset_m"]], axis=1)
        else:
            raise ValueError(f"distance_obs: expected one of {list(DISTANCE_LAYOUTS)}, got {distance_obs!r}")
        if obs_mode == "force":
            obs = np.concatenate([a["normal_force_n"], a["friction_force_n"], tail], axis=1)
        elif obs_mode == "visual":
            obs = np.concatenate([a["visual"].reshape(a["visual"].shape[0], -1), tail], axis=1)
        elif obs_mode == "position":
            obs = tail
        else:
            raise ValueError(f"obs_mode: expected one of {sorted(OBS_DIMS)}, got {obs_mode!r}")
        return np.ascontiguousarray(obs[:rows], dtype=np.float64)

    def _observations_6d(self, obs_mode: str, rows: int, distance_obs: str) -> np.ndarray:
        a = self.arrays
        if distance_obs == "scalar":
            distance = a["distance_m"][:, None]
        elif distance_obs == "lateral":
            distance = a["lateral_offset_m"]
        else:
            raise ValueError(f"distance_obs: expected one of {list(DISTANCE_LAYOUTS)}, got {distance_obs!r}")
        tilt = np.concatenate([a["tilt_rad"][:, None], a["axis_yz"]], axis=1)
        if obs_mode == "force":
            obs = np.concatenate([a["normal_force_n"], a["friction_force_n"], a["depth_m"][:, None], distance,
                                  a["contact_torque_n_m"], tilt], axis=1)
        elif obs_mode == "visual":
            obs = np.concatenate([self._visual_6d(rows), a["depth_m"][:rows, None], distance[:rows], tilt[:rows]],
                                 axis=1)
        elif obs_mode == "position":
            obs = np.concatenate([a["depth_m"][:, None], distance, tilt], axis=1)
        else:
            raise ValueError(f"obs_mode: a 6-DOF demonstration has {sorted(OBS_DIMS_6D)} observations, not "
                             f"{obs_mode!r}")
        return np.ascontiguousarray(obs[:rows], dtype=np.float64)

    def _visual_6d(self, rows: int) -> np.ndarray:
        """(rows, 256) the 6-DOF environment's visual sensor (default VisualSensorParams) cast from the recorded
        poses of frame I (tip_position_m, orientation_wxyz) in the recorded scene."""
        from hapticsim.envs.pipe_insertion_6d import Env6DConfig

        a = self.arrays
        known = set(Env6DConfig.__dataclass_fields__)
        config = Env6DConfig(**{k: v for k, v in self.env_config.items() if k in known})
        q = np.asarray(a["orientation_wxyz"][:rows], dtype=np.float64)
        w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
        poses = np.zeros((rows, 4, 4))
        poses[:, 0] = np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y), 0 * w], axis=1)
        poses[:, 1] = np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x), 0 * w], axis=1)
        poses[:, 2] = np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y), 0 * w], axis=1)
        poses[:, :3, 3] = a["tip_position_m"][:rows]
        poses[:, 3, 3] = 1.0
        rays = _core.RayCaster(_core.PipeScene(config.scene_params()))
        visual, _ = _core.run_visual(rays, np.asarray(self.meta["start"]["T_world_outer"], dtype=np.float64), poses)
        return np.asarray(visual, dtype=np.float64).reshape(rows, -1)

    def actions(self) -> np.ndarray:
        """(N, 3) float64 actions in the environment's units (1.0 = max_action_force_n per axis); (N, 6) for a
        6-DOF demonstration (force, then torque in units of max_action_torque_n_m)."""
        return np.array(self.arrays["action"], dtype=np.float64)

    def pairs(self, obs_mode: str = "force", distance_obs: str = "scalar") -> tuple[np.ndarray, np.ndarray]:
        """(observations (N, D), actions (N, 3) or (N, 6)): the imitation-learning pairs of that layout."""
        return self.observations(obs_mode, distance_obs=distance_obs), self.actions()

    def start_state(self) -> Any:
        """The episode's start as an :class:`hapticsim.envs.Start` (a 6-DOF one: a
        :class:`hapticsim.envs.pipe_insertion_6d.Start6D`)."""
        from hapticsim.envs.start_states import Start, Start6D

        start = self.meta["start"]
        if self.task == TASK_6D:
            return Start6D(np.asarray(start["T_world_outer"], dtype=np.float64),
                           np.asarray(start["T_world_inner"], dtype=np.float64))
        return Start(np.asarray(start["T_world_outer"], dtype=np.float64),
                     np.asarray(start["inner_tip_position_m"], dtype=np.float64))

    def replay(self, obs_mode: str = "force", distance_obs: str = "scalar") -> np.ndarray:
        """Replay the recorded actions in a fresh C++ task of the recorded EnvConfig from the recorded
        start; returns its (N + 1, D) float64 observations (to compare with
        ``observations(obs_mode, include_final=True, distance_obs=distance_obs)``). Stops early if the
        episode ends early. A 6-DOF demonstration is replayed in a fresh PipeInsertion6DEnv (float32 observations
        returned as float64; the lateral columns from the tip's pose, as recorded)."""
        if self.task == TASK_6D:
            return self._replay_6d(obs_mode, distance_obs)
        from hapticsim.envs.config import EnvConfig

        known = {f for f in EnvConfig.__dataclass_fields__}
        config = EnvConfig(**{k: v for k, v in self.env_config.items()
                              if k in known and k not in ("obs_mode", "distance_obs")},
                           obs_mode=obs_mode, distance_obs=distance_obs)
        scene = _core.PipeScene(config.scene_params())
        task = _core.PipeInsertionTask(scene, config.task_params())
        state = _core.TaskState()
        rows = [np.asarray(task.reset(state, self.start_state().to_core()), dtype=np.float64)]
        for action in self.actions():
            if state.done:
                break
            obs, *_ = task.step(state, action)
            rows.append(np.asarray(obs, dtype=np.float64))
        return np.stack(rows)

    def _replay_6d(self, obs_mode: str, distance_obs: str) -> np.ndarray:
        from hapticsim.envs.pipe_insertion_6d import Env6DConfig, PipeInsertion6DEnv

        if distance_obs not in DISTANCE_LAYOUTS:
            raise ValueError(f"distance_obs: expected one of {list(DISTANCE_LAYOUTS)}, got {distance_obs!r}")
        known = set(Env6DConfig.__dataclass_fields__)
        config = Env6DConfig(**{k: v for k, v in self.env_config.items() if k in known and k != "obs_mode"},
                             obs_mode=obs_mode)
        env = PipeInsertion6DEnv(config=config)

        distance_column = {"force": 7, "visual": 4 * int(_core.VISUAL_RAYS) + 1, "position": 1}[obs_mode]

        def row(obs: np.ndarray) -> np.ndarray:
            values = np.asarray(obs, dtype=np.float64)
            if distance_obs == "lateral":  # the distance column replaced by the tip's y, z in frame O
                values = np.concatenate([values[:distance_column], env.tip_in_outer_frame()[1:3],
                                         values[distance_column + 1:]])
            return values

        obs, _ = env.reset(options={"start": self.start_state()})
        rows = [row(obs)]
        for action in self.actions():
            obs, _, terminated, truncated, _ = env.step(action)
            rows.append(row(obs))
            if terminated or truncated:
                break
        env.close()
        return np.stack(rows)

    def check_compatible(self, env_config: Any) -> list[str]:
        """Raise ValueError when this recording's observation/action layout differs from `env_config`'s
        (an EnvConfig, its dict or an environment). Returns the other (dynamics) fields that differ."""
        current = _config_dict(env_config)
        recorded = self.env_config
        problems = []
        obs_mode = current.get("obs_mode", "force")
        distance_obs = current.get("distance_obs", "scalar")
        env_task = config_task(current)
        if env_task != self.task:
            names = {TASK_3D: "the 3-DOF task", TASK_6D: "the 6-DOF task"}
            raise ValueError(f"{self.name}: recorded on {names.get(self.task, self.task)}, the environment is "
                             f"{names.get(env_task, repr(env_task))}")
        if self.task == TASK_6D:
            if obs_mode not in OBS_DIMS_6D:
                problems.append(f"obs_mode {obs_mode!r} is not one of {sorted(OBS_DIMS_6D)} (6-DOF task)")
            elif distance_obs not in DISTANCE_LAYOUTS:
                problems.append(f"distance_obs {distance_obs!r} is not one of {list(DISTANCE_LAYOUTS)}")
        elif obs_mode not in OBS_DIMS:
            problems.append(f"obs_mode {obs_mode!r} is not one of {sorted(OBS_DIMS)}")
        elif distance_obs not in DISTANCE_LAYOUTS:
            problems.append(f"distance_obs {distance_obs!r} is not one of {list(DISTANCE_LAYOUTS)}")
        elif distance_obs == "lateral" and "lateral_offset_m" not in self.arrays:
            problems.append("distance_obs 'lateral' needs lateral_offset_m, not recorded in this file "
                            "(written before the lateral layout existed; re-collect it)")
        else:
            from hapticsim.envs.config import DISTANCE_OBS, OBS_MODES

            env_dim = int(_core.observation_dim(OBS_MODES[obs_mode], DISTANCE_OBS[distance_obs]))
            rec_dim = int(self.observations(obs_mode, distance_obs=distance_obs).shape[1])
            if env_dim != rec_dim:
                problems.append(f"{obs_mode} observation has {rec_dim} values recorded, {env_dim} in the environment")
        rec_layout, cur_layout = _layout_of(recorded, self.task), _layout_of(current, self.task)
        for key in sorted(set(rec_layout) | set(cur_layout)):
            if key not in rec_layout:
                if key in (LAYOUT_FIELDS_6D if self.task == TASK_6D else LAYOUT_FIELDS):
                    problems.append(f"{key} not recorded (environment: {cur_layout[key]!r})")
                continue
            if key not in cur_layout:
                problems.append(f"{key} = {rec_layout[key]!r} recorded, unknown to the environment")
                continue
            if not _same(rec_layout[key], cur_layout[key]):
                problems.append(f"{key} = {rec_layout[key]!r} recorded, {cur_layout[key]!r} in the environment")
        if problems:
            raise ValueError(f"{self.name}: recorded for another observation layout than this environment's: "
                             + "; ".join(problems))
        return sorted(k for k in set(recorded) & set(current)
                      if k not in rec_layout
                      and k not in ("obs_mode", "distance_obs", "condition", "max_episode_steps", "task")
                      and not _same(recorded[k], current[k]))


def read_demonstration(path: str | os.PathLike[str]) -> Demonstration:
    """Read and validate one ``.hsdemo`` file (:func:`hapticsim.demos.codec.read_file`); DemoFormatError
    naming the file and the problem otherwise."""
    decoded = read_decoded(path)
    return Demonstration(arrays=decoded.arrays, meta=decoded.meta, path=Path(path), task=decoded.task,
                         version=decoded.version)


def load_directory(directory: str | os.PathLike[str]) -> list[Demonstration]:
    """Every ``*.hsdemo`` in `directory`, sorted by file name; leftover ``.partial`` files are skipped
    with a warning, a damaged complete file raises DemoFormatError."""
    directory = Path(directory)
    if not directory.is_dir():
        raise ValueError(f"{directory}: not a directory")
    for partial in sorted(directory.glob(f"*{SUFFIX}{PARTIAL_SUFFIX}")):
        warnings.warn(f"{partial}: incomplete demonstration (a write that did not finish), skipped",
                      RuntimeWarning, stacklevel=2)
    return [read_demonstration(p) for p in sorted(directory.glob(f"*{SUFFIX}")) if p.is_file()]


def _as_demonstrations(paths_or_dir: Any) -> list[Demonstration]:
    if isinstance(paths_or_dir, Demonstration):
        return [paths_or_dir]
    if isinstance(paths_or_dir, (str, os.PathLike)):
        p = Path(paths_or_dir)
        return load_directory(p) if p.is_dir() else [read_demonstration(p)]
    if isinstance(paths_or_dir, Iterable):
        out: list[Demonstration] = []
        for item in paths_or_dir:
            out.extend(_as_demonstrations(item))
        return out
    raise TypeError(f"expected a directory, file paths or Demonstrations, got {type(paths_or_dir).__name__}")


def load_pairs(paths_or_dir: Any, obs_mode: str | None = None, env_config: Any = None
               ) -> tuple[np.ndarray, np.ndarray]:
    """Concatenated (observations (M, D), actions (M, 3), (M, 6) for the 6-DOF task) float64 of every
    demonstration given (a
    directory, files or Demonstrations), in the layout of `env_config` (an EnvConfig, its dict or an
    environment: its obs_mode and distance_obs) or, without one, of `obs_mode` (default "force") and the
    paper's scalar distance. With `env_config` each demonstration must match its layout, and `obs_mode`,
    if given, must be its obs_mode; without, they must match each other's. ValueError otherwise, or when
    there is nothing to load."""
    demos = _as_demonstrations(paths_or_dir)
    if not demos:
        raise ValueError(f"{paths_or_dir}: no demonstrations to load")
    if env_config is not None:
        reference = _config_dict(env_config)
        env_mode = reference.get("obs_mode", "force")
        if obs_mode is not None and obs_mode != env_mode:
            raise ValueError(f"obs_mode {obs_mode!r} differs from the environment's obs_mode {env_mode!r}: the "
                             "pairs would not fit its observations (give one of them, or the same)")
        obs_mode = env_mode
    else:
        obs_mode = "force" if obs_mode is None else obs_mode
        reference = {**demos[0].env_config, "obs_mode": obs_mode, "distance_obs": "scalar", "task": demos[0].task}
    distance_obs = reference.get("distance_obs", "scalar")
    observations, actions = [], []
    for demo in demos:
        differing = demo.check_compatible(reference)
        if differing and env_config is not None:
            warnings.warn(f"{demo.name}: recorded with other dynamics than the environment's ({differing})",
                          RuntimeWarning, stacklevel=2)
        obs, act = demo.pairs(obs_mode, distance_obs=distance_obs)
        observations.append(obs)
        actions.append(act)
    return np.concatenate(observations), np.concatenate(actions)
