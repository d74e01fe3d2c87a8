"""The training and evaluation environments by task: the paper's 3-DOF task or the 6-DOF one (issue 13 §4).

A study configuration's ``hapticsim:`` section names its task with ``task: 3d`` (the default, the paper's
``hapticsim/PipeInsertion-v0``) or ``task: 6d`` (``hapticsim/PipeInsertion6D-v0``: the tilting rigid-body
pipe, 6-D force + torque action, tilted starts). With ``task: 6d`` the section's other keys are the EnvConfig
fields the 6-DOF task shares (:data:`SHARED_FIELDS`: obs_mode ``force`` or ``position``, condition,
decision_period_ticks, max_episode_steps, max_action_force_n, dt_s, friction_coefficient, the radii and the pad
depth) and ``distance_obs``; a key the 6-DOF task does not use (the 3-DOF handle and contact-model parameters,
the visual sensor, the outer and inner lengths) is refused, naming it. The 6-DOF-only parameters
(``max_action_torque_n_m``, ``max_initial_tilt_rad``) keep :class:`~hapticsim.envs.pipe_insertion_6d.Env6DConfig`'s
defaults. Groups: ``force`` (14 values, 15 with ``distance_obs: lateral``), ``rl`` (position: 5, 6 lateral)
and ``force-baseline``; the visual groups are refused (no visual mode in the 6-DOF task).

A tick the 6-DOF pipe refuses (``PipeBody6Dof`` raises ValueError when a command would move a point of the pipe
faster than its tunnelling bound, e.g. a pipe spun and tilted far outside the outer pipe by a policy's
torques) ends the episode as truncated, with ``info["tick_refused"]`` holding the message (:class:`TickGuard6D`):
an exploring policy must not stop a training run, and an evaluation counts it as a failed trial. The
environment itself raising there is the environment's to change; this guard is for training and evaluation.

``distance_obs: lateral`` (the guided setup's change 1) works as in the 3-DOF task: the scalar distance is
replaced by the tip centre's y, z in the outer pipe's frame (:class:`LateralDistance6D`, from the environment's
pose of the pipe), as the 6-DOF demonstrations record it (``lateral_offset_m``).

:func:`make_vec_env` builds the VecEnv of either task, for training (``hapticsim.il.train``) and evaluation
(``hapticsim.eval``). Until the batched 6-DOF VecEnv exists, the 6-DOF one is :class:`SingleEnvs6DVecEnv`,
SB3's DummyVecEnv over single environments (auto-reset, ``terminal_observation``, ``seed(s)`` giving env i
the seed s + i at the next reset, as ``PipeInsertionVecEnv``). Its ``get_state``/``set_state`` hold the start
generators only, not the episodes in progress (the 6-DOF environment has no state get/set yet): a 6-DOF run
resumed from a checkpoint starts fresh episodes there (a :class:`EpisodesRestartWarning` says so), so it does
not continue step for step as a 3-DOF run does. Swapping in the batched VecEnv is the one line marked in
:func:`make_vec_env`.
"""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env import DummyVecEnv

from hapticsim.envs.config import EnvConfig
from hapticsim.envs.pipe_insertion_6d import Env6DConfig, PipeInsertion6DEnv, check_action_6d, observation_space_6d
from hapticsim.errors import UsageError
from hapticsim.il.structure import config_error, short_repr

__all__ = ["SHARED_FIELDS", "TASKS", "EpisodesRestartWarning", "LateralDistance6D", "SingleEnvs6DVecEnv",
           "Task6DConfig", "TickGuard6D", "check_task", "env_config_from_dict", "evaluation_config", "make_env_6d",
           "make_vec_env", "observation_space_for", "split_task", "task_section", "training_env_config"]

TASK_3D, TASK_6D = "3d", "6d"
TASKS = (TASK_3D, TASK_6D)
# EnvConfig fields with the same meaning in the 6-DOF task (Env6DConfig's fields of the same name).
SHARED_FIELDS = ("obs_mode", "condition", "decision_period_ticks", "max_episode_steps", "max_action_force_n", "dt_s",
                 "friction_coefficient", "outer_bore_radius_m", "inner_outer_radius_m", "inner_wall_thickness_m",
                 "pad_depth_m")
OBS_MODES_6D = ("force", "position")
DISTANCE_LAYOUTS = ("scalar", "lateral")
_STATE_FORMAT = "hapticsim.single_envs_6d"


@dataclass
class Task6DConfig(Env6DConfig):
    """The 6-DOF training environment: :class:`Env6DConfig` plus the distance layout (``distance_obs``:
    "scalar", the environment's own, or "lateral", :class:`LateralDistance6D`)."""

    distance_obs: str = "scalar"

    def validate(self) -> None:
        """ValueError naming the first bad field (the environment's fields checked by Env6DConfig itself)."""
        if self.distance_obs not in DISTANCE_LAYOUTS:
            raise ValueError(f"distance_obs: expected one of {list(DISTANCE_LAYOUTS)}, got {self.distance_obs!r}")
        self.condition = self.env_config().condition  # validated and normalised there

    @property
    def obs_dim(self) -> int:
        return super().obs_dim + (1 if self.distance_obs == "lateral" else 0)

    def to_dict(self) -> dict[str, Any]:
        """The fields and ``task: "6d"`` (what a run's manifest records; :func:`env_config_from_dict` reads it)."""
        return {**asdict(self), "task": TASK_6D}

    def env_config(self) -> Env6DConfig:
        """The environment's own configuration (without the layout)."""
        return Env6DConfig(**{f.name: getattr(self, f.name) for f in dataclasses.fields(Env6DConfig)})


# ------------------------------------------------------------------------------------- configuration
def split_task(raw: Any) -> tuple[str, Any]:
    """(task, the rest of the ``hapticsim:`` section) of a raw section (a mapping or None); ConfigError
    naming ``hapticsim.task`` for an unknown task, or the first key the 6-DOF task does not use."""
    if not isinstance(raw, Mapping) or "task" not in raw:
        return TASK_3D, raw
    rest = {k: v for k, v in raw.items() if k != "task"}
    task = raw["task"]
    if task not in TASKS:
        raise config_error("task", f"expected one of {list(TASKS)}, got {short_repr(task)}")
    if task == TASK_6D:
        for key in rest:
            if isinstance(key, str) and key in EnvConfig.__dataclass_fields__ and key not in (*SHARED_FIELDS,
                                                                                              "distance_obs"):
                raise config_error(key, "not a parameter of the 6-DOF task (task: 6d); it uses "
                                        f"{', '.join((*SHARED_FIELDS, 'distance_obs'))}")
    return str(task), rest


def check_task(task: str, env: EnvConfig) -> None:
    """ConfigError naming the ``hapticsim:`` key when `env` does not make a valid environment of `task`."""
    if task != TASK_6D:
        return
    if env.obs_mode not in OBS_MODES_6D:
        raise config_error("obs_mode", f"the 6-DOF task (task: 6d) observes {' or '.join(OBS_MODES_6D)}, "
                                       f"not {env.obs_mode!r}")
    try:
        _task_6d(env)
    except ValueError as exc:
        name, sep, rest = str(exc).partition(": ")
        raise config_error(name if sep else "", rest if sep else str(exc)) from None


def task_section(task: str, env: EnvConfig) -> dict[str, Any]:
    """The ``hapticsim:`` section to write for (task, env): EnvConfig's fields for the 3-DOF task (no ``task``
    key, so its configurations dump as before); ``task: 6d`` and the fields the 6-DOF task uses for it."""
    section = env.to_dict()
    if task == TASK_6D:
        section = {"task": TASK_6D, **{k: v for k, v in section.items() if k in (*SHARED_FIELDS, "distance_obs")}}
    return section


def _task_6d(env: EnvConfig, obs_mode: str | None = None) -> Task6DConfig:
    values = {name: getattr(env, name) for name in SHARED_FIELDS}
    if obs_mode is not None:
        values["obs_mode"] = obs_mode
    return Task6DConfig(**values, distance_obs=env.distance_obs)


def training_env_config(task: str, env: EnvConfig) -> EnvConfig | Task6DConfig:
    """The environment configuration a run of `task` trains on: `env` itself for the 3-DOF task, its shared
    fields as a :class:`Task6DConfig` for the 6-DOF one (UsageError for an observation mode it lacks)."""
    if task == TASK_3D:
        return env
    if task != TASK_6D:
        raise UsageError(f"task: expected one of {list(TASKS)}, got {task!r}")
    if env.obs_mode not in OBS_MODES_6D:
        raise UsageError(f"the 6-DOF task (task: 6d) has no {env.obs_mode!r} observations: train the force, rl or "
                         "force-baseline group")
    return _task_6d(env)


def env_config_from_dict(values: Mapping[str, Any]) -> EnvConfig | Task6DConfig:
    """The configuration a run's manifest records (``EnvConfig.to_dict()`` or ``Task6DConfig.to_dict()``);
    TypeError/ValueError when it is neither."""
    if values.get("task", TASK_3D) == TASK_6D:
        return Task6DConfig(**{k: v for k, v in values.items() if k != "task"})
    return EnvConfig(**{k: v for k, v in values.items() if k != "task"})


def observation_space_for(config: EnvConfig | Task6DConfig) -> spaces.Box:
    """The observation space of a training environment of `config`."""
    if isinstance(config, Task6DConfig):
        return _observation_space_6d(config)
    from hapticsim.envs.pipe_insertion import observation_space

    return observation_space(config)


def evaluation_config(policy: Any, base: EnvConfig | Task6DConfig, task: str | None = None
                      ) -> EnvConfig | Task6DConfig:
    """The environment a loaded policy (``hapticsim.eval.LoadedPolicy``) is evaluated in: the task of its run
    (the manifest's ``env_config``), else `task` (a ``--config``'s), else the 3-DOF task; the observation
    layout the policy's input size gives (3-DOF: ``LoadedPolicy.obs_mode``/``distance_obs``), the rest
    from `base`."""
    recorded = _manifest_env_config(getattr(policy, "path", None))
    if isinstance(recorded, Task6DConfig) or (recorded is None and (task == TASK_6D or isinstance(base, Task6DConfig))):
        config = base if isinstance(base, Task6DConfig) else _task_6d(base, obs_mode=_mode_6d(base.obs_mode))
        for obs_mode in OBS_MODES_6D:
            for distance_obs in DISTANCE_LAYOUTS:
                candidate = dataclasses.replace(config, obs_mode=obs_mode, distance_obs=distance_obs)
                if candidate.obs_dim == getattr(policy, "obs_dim", None):
                    return candidate
        return config
    if isinstance(base, Task6DConfig):
        base = EnvConfig()
    mode = getattr(policy, "obs_mode", None) or base.obs_mode
    return dataclasses.replace(base, obs_mode=mode, distance_obs=getattr(policy, "distance_obs", None)
                               or base.distance_obs)


def _mode_6d(obs_mode: str) -> str:
    return obs_mode if obs_mode in OBS_MODES_6D else "force"


def _manifest_env_config(model_path: Any) -> EnvConfig | Task6DConfig | None:
    if model_path is None:
        return None
    from hapticsim.il.artifacts import find_manifest, read_manifest

    manifest = find_manifest(Path(model_path))
    if manifest is None:
        return None
    values = read_manifest(manifest).get("env_config")
    if not isinstance(values, Mapping):
        return None
    try:
        return env_config_from_dict(values)
    except (TypeError, ValueError):
        return None


# ------------------------------------------------------------------------------------- environments
def _observation_space_6d(config: Task6DConfig) -> spaces.Box:
    space = observation_space_6d(config.env_config())
    if config.distance_obs != "lateral":
        return space
    column = _distance_column(config.obs_mode)
    low = np.concatenate([space.low[:column], [-1000.0, -1000.0], space.low[column + 1:]]).astype(np.float32)
    high = np.concatenate([space.high[:column], [1000.0, 1000.0], space.high[column + 1:]]).astype(np.float32)
    return spaces.Box(low, high, dtype=np.float32)


def _distance_column(obs_mode: str) -> int:
    """Index of the scalar distance in a 6-DOF observation (force: after F_normal, F_friction, depth)."""
    return 1 if obs_mode == "position" else 7


class LateralDistance6D(gym.ObservationWrapper[np.ndarray, np.ndarray, np.ndarray]):
    """A PipeInsertion6DEnv whose scalar distance is replaced by the tip centre's y, z in the outer pipe's
    frame (m; from the environment's pose of the pipe, float64 cast to float32): force 15, position 6 values."""

    def __init__(self, env: gym.Env[np.ndarray, np.ndarray], config: Task6DConfig) -> None:
        super().__init__(env)
        self._column = _distance_column(config.obs_mode)
        self.observation_space = _observation_space_6d(config)

    def observation(self, observation: np.ndarray) -> np.ndarray:
        tip = np.asarray(self.env.unwrapped.tip_in_outer_frame(), dtype=np.float64)  # type: ignore[attr-defined]
        out: np.ndarray = np.concatenate([observation[:self._column], tip[1:3].astype(np.float32),
                                          observation[self._column + 1:]]).astype(np.float32)
        return out


class TickGuard6D(gym.Wrapper[np.ndarray, np.ndarray, np.ndarray, np.ndarray]):
    """Ends an episode as truncated when the 6-DOF pipe refuses a tick (module docstring): the last observation,
    reward 0, ``info["tick_refused"]`` = the message, ``is_success`` False. Bad actions (wrong shape, NaN) are
    still refused with ValueError, before the environment is stepped."""

    def __init__(self, env: PipeInsertion6DEnv) -> None:
        super().__init__(env)
        self._last_obs: np.ndarray | None = None
        self._refused = False
        self.refused_ticks = 0

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        obs, info = self.env.reset(seed=seed, options=options)
        self._last_obs = obs
        self._refused = False
        return obs, info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        checked = check_action_6d(action)  # a bad action is the caller's error, not a refused tick
        if self._refused:
            raise RuntimeError("step() called on an episode ended by a refused tick: call reset() first")
        try:
            obs, reward, terminated, truncated, info = self.env.step(checked)
        except ValueError as exc:
            if self._last_obs is None:
                raise
            self.refused_ticks += 1
            self._refused = True  # the episode cannot go on
            return self._last_obs, 0.0, False, True, {"is_success": False, "tick_refused": str(exc),
                                                      "TimeLimit.truncated": True}
        self._last_obs = obs
        return obs, float(reward), bool(terminated), bool(truncated), info


def make_env_6d(config: Task6DConfig) -> gym.Env[np.ndarray, np.ndarray]:
    """One 6-DOF training environment of `config`: the environment, :class:`TickGuard6D`, and the lateral
    layout when it asks for it."""
    env: gym.Env[np.ndarray, np.ndarray] = TickGuard6D(PipeInsertion6DEnv(config=config.env_config()))
    if config.distance_obs == "lateral":
        return LateralDistance6D(env, config)
    return env


class EpisodesRestartWarning(UserWarning):
    """A 6-DOF VecEnv's state was set: its episodes in progress restart (module docstring)."""


class SingleEnvs6DVecEnv(DummyVecEnv):
    """``num_envs`` 6-DOF environments of `config` stepped one after the other (SB3's DummyVecEnv), with the
    state hooks training checkpoints use (module docstring: the episodes in progress are not part of it)."""

    def __init__(self, num_envs: int, config: Task6DConfig) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            raise ValueError(f"num_envs: expected an integer >= 1, got {num_envs!r}")
        self.config = config
        super().__init__([lambda: make_env_6d(config) for _ in range(num_envs)])

    @property
    def _rngs(self) -> list[np.random.Generator]:
        """Each environment's start generator (gymnasium's np_random)."""
        return [env.unwrapped.np_random for env in self.envs]

    def get_state(self) -> dict[str, Any]:
        """Plain JSON: the start generators' states (not the episodes in progress)."""
        return {"format": _STATE_FORMAT, "version": 1, "num_envs": self.num_envs,
                "config": self.config.to_dict(), "rngs": [g.bit_generator.state for g in self._rngs]}

    def set_state(self, state: Mapping[str, Any]) -> None:
        """Restore :meth:`get_state`'s generators and start fresh episodes from them (EpisodesRestartWarning);
        ValueError naming the key when `state` is not one of this VecEnv's."""
        if not isinstance(state, Mapping) or state.get("format") != _STATE_FORMAT or state.get("version") != 1:
            raise ValueError(f"state: not a {_STATE_FORMAT} state of version 1")
        if state.get("num_envs") != self.num_envs:
            raise ValueError(f"state.num_envs: {short_repr(state.get('num_envs'))}, this VecEnv has {self.num_envs}")
        if state.get("config") != self.config.to_dict():
            raise ValueError("state.config: another environment configuration than this VecEnv's")
        rngs = state.get("rngs")
        if not isinstance(rngs, list) or len(rngs) != self.num_envs:
            raise ValueError(f"state.rngs: expected {self.num_envs} generator states")
        for generator, saved in zip(self._rngs, rngs, strict=True):
            generator.bit_generator.state = saved
        self._reset_seeds()
        self.reset()
        warnings.warn("the 6-DOF environments start fresh episodes here: their episodes in progress are not part "
                      "of a checkpoint until the batched 6-DOF VecEnv with state get/set replaces "
                      "SingleEnvs6DVecEnv", EpisodesRestartWarning, stacklevel=2)


def make_vec_env(num_envs: int, config: EnvConfig | Task6DConfig, num_threads: int = 1) -> Any:
    """The VecEnv of `config`'s task: ``PipeInsertionVecEnv`` for an EnvConfig, the 6-DOF VecEnv for a
    :class:`Task6DConfig` (typed Any: train and evaluate use the two through the same interface)."""
    if isinstance(config, Task6DConfig):
        # Swap for the batched 6-DOF VecEnv here (same interface as PipeInsertionVecEnv; the lateral layout
        # needs LateralDistance6D's columns there too).
        return SingleEnvs6DVecEnv(num_envs, config)
    from hapticsim.envs.vec_env import PipeInsertionVecEnv

    return PipeInsertionVecEnv(num_envs, config=config, num_threads=num_threads)
