"""The training and evaluation environments by task: the paper's 3-DOF task or the 6-DOF one (issue 13 §4).

A study configuration's ``hapticsim:`` section names its task with ``task: 3d`` (the default, the paper's
``hapticsim/PipeInsertion-v0``) or ``task: 6d`` (``hapticsim/PipeInsertion6D-v0``: the tilting rigid-body
pipe, 6-D force + torque action, tilted starts). With ``task: 6d`` the section's other keys are the EnvConfig
fields the 6-DOF task shares (:data:`SHARED_FIELDS`: obs_mode ``force`` or ``position``, condition,
decision_period_ticks, max_episode_steps, max_action_force_n, dt_s, friction_coefficient, the radii and the pad
depth) and ``distance_obs``; a key the 6-DOF task does not use (the 3-DOF handle and contact-model parameters,
the outer and inner lengths) is refused, naming it. The 6-DOF-only parameters (:data:`ONLY_6D_FIELDS`:
``max_action_torque_n_m``, ``max_initial_tilt_rad``) are set in the same section (:class:`Task6DSettings`,
defaults :class:`~hapticsim.envs.pipe_insertion_6d.Env6DConfig`'s; a dumped configuration lists the ones that
differ from the defaults, so the configurations and run hashes of before are unchanged); on a ``task: 3d``
configuration they are refused, naming the key. Every group trains on the 6-DOF task: ``force`` and
``force-baseline`` (14 values, 15 with ``distance_obs: lateral``), ``visual`` and ``visual-baseline`` (261, 262:
the 3-DOF task's rays cast from the tilted pipe) and ``rl`` (position: 5, 6).

A tick the 6-DOF pipe refuses (``PipeBody6Dof`` raises ValueError when a command would move a point of the pipe
faster than its tunnelling bound, e.g. a pipe spun and tilted far outside the outer pipe by a policy's torques)
ends the episode as truncated, reward 0, the last observation, ``info["tick_refused"]`` holding the message and
``is_success`` False: an exploring policy must not stop a training run, and an evaluation counts it as a failed
trial. The batched VecEnv does it in C++ (``PipeInsertion6DTask::StepOrTruncate``, the other environments step
on); a single environment raises, and :class:`TickGuard6D` gives it the same semantics.

``distance_obs: lateral`` (the guided setup's change 1) works as in the 3-DOF task: the scalar distance is
replaced by the tip centre's y, z in the outer pipe's frame (the environment's own layout,
``Env6DConfig.distance_obs``), as the 6-DOF demonstrations record it (``lateral_offset_m``).

:func:`make_vec_env` builds the VecEnv of either task, for training (``hapticsim.il.train``) and evaluation
(``hapticsim.eval``): for the 6-DOF task :class:`TrainingVecEnv6D`, the batched
:class:`~hapticsim.envs.vec_env_6d.PipeInsertion6DVecEnv` (one C++ call per step; ``get_state``/``set_state``
hold every episode in progress, so a checkpointed run resumes step for step as a 3-DOF one does; a checkpoint
written before it, which held the start generators only, still resumes, its episodes restarting with an
:class:`EpisodesRestartWarning`).
:class:`SingleEnvs6DVecEnv` is the same VecEnv over single environments (SB3's DummyVecEnv of
:class:`TickGuard6D` environments, with the same state hooks): bit for bit the same observations, rewards, dones
and infos (tests/py/test_train_6d.py trains a run through each and compares them).
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, cast

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env import DummyVecEnv

from hapticsim.envs.config import EnvConfig
from hapticsim.envs.pipe_insertion_6d import Env6DConfig, PipeInsertion6DEnv, check_action_6d, observation_space_6d
from hapticsim.envs.vec_env_6d import PipeInsertion6DVecEnv
from hapticsim.errors import UsageError
from hapticsim.il.structure import config_error, short_repr

__all__ = ["ONLY_6D_FIELDS", "SHARED_FIELDS", "TASKS", "EpisodesRestartWarning", "SingleEnvs6DVecEnv", "Task6DConfig",
           "Task6DSettings", "TickGuard6D", "TrainingVecEnv6D", "check_task", "env_config_from_dict",
           "evaluation_config", "make_env_6d", "make_vec_env", "observation_space_for", "split_task", "task_section",
           "training_env_config"]

TASK_3D, TASK_6D = "3d", "6d"
TASKS = (TASK_3D, TASK_6D)
# EnvConfig fields with the same meaning in the 6-DOF task (Env6DConfig's fields of the same name).
SHARED_FIELDS = ("obs_mode", "condition", "decision_period_ticks", "max_episode_steps", "max_action_force_n", "dt_s",
                 "friction_coefficient", "outer_bore_radius_m", "inner_outer_radius_m", "inner_wall_thickness_m",
                 "pad_depth_m")
# Env6DConfig fields of the 6-DOF task alone, set in the hapticsim: section with task: 6d (Task6DSettings).
ONLY_6D_FIELDS = ("max_action_torque_n_m", "max_initial_tilt_rad")
OBS_MODES_6D = ("force", "visual", "position")
DISTANCE_LAYOUTS = ("scalar", "lateral")
_STATE_FORMAT = "hapticsim.single_envs_6d"


@dataclass
class Task6DConfig(Env6DConfig):
    """The 6-DOF training environment's configuration: :class:`Env6DConfig` tagged with its task (``to_dict``
    records ``task: "6d"``, which :func:`env_config_from_dict` reads back)."""

    def to_dict(self) -> dict[str, Any]:
        """The fields and ``task: "6d"`` (what a run's manifest records; :func:`env_config_from_dict` reads it)."""
        return {**asdict(self), "task": TASK_6D}

    def env_config(self) -> Env6DConfig:
        """The environment's own configuration (the same fields, untagged)."""
        return Env6DConfig(**{f.name: getattr(self, f.name) for f in dataclasses.fields(Env6DConfig)})


def _default_6d(name: str) -> Any:
    return Env6DConfig.__dataclass_fields__[name].default


@dataclass
class Task6DSettings:
    """The 6-DOF-only keys of the ``hapticsim:`` section (``task: 6d``), mirroring the YAML; the defaults are
    :class:`Env6DConfig`'s. :meth:`validate` names the key of a bad value."""

    max_action_torque_n_m: float = _default_6d("max_action_torque_n_m")  # action 1.0 = this torque per axis (N m)
    max_initial_tilt_rad: float = _default_6d("max_initial_tilt_rad")    # start tilt uniform in [0, this], < 10 deg

    def __post_init__(self) -> None:
        self.validate()

    def validate(self) -> None:
        """ValueError "<field>: ..." for a value Env6DConfig refuses."""
        for name in ONLY_6D_FIELDS:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ValueError(f"{name}: expected a finite number, got {short_repr(value)}")
        Env6DConfig(**dataclasses.asdict(self))  # its ranges, naming the field

    def non_defaults(self) -> dict[str, Any]:
        """The keys set to another value than the default (what a dumped configuration writes)."""
        return {name: getattr(self, name) for name in ONLY_6D_FIELDS if getattr(self, name) != _default_6d(name)}


# ------------------------------------------------------------------------------------- configuration
def split_task(raw: Any) -> tuple[str, Any, Task6DSettings]:
    """(task, the rest of the ``hapticsim:`` section, its 6-DOF-only settings) of a raw section (a mapping or
    None); ConfigError naming the key for an unknown task, the first key the 6-DOF task does not use, a
    6-DOF-only key on a 3-DOF configuration, or a bad 6-DOF-only value."""
    task = raw.get("task", TASK_3D) if isinstance(raw, Mapping) else TASK_3D
    if task not in TASKS:
        raise config_error("task", f"expected one of {list(TASKS)}, got {short_repr(task)}")
    if not isinstance(raw, Mapping):
        return TASK_3D, raw, Task6DSettings()
    only = {k: v for k, v in raw.items() if k in ONLY_6D_FIELDS}
    rest = {k: v for k, v in raw.items() if k != "task" and k not in ONLY_6D_FIELDS}
    if task == TASK_3D and only:
        raise config_error(next(iter(only)), "a parameter of the 6-DOF task only: set task: 6d to use it")
    try:
        settings = Task6DSettings(**only)
    except ValueError as exc:
        name, sep, message = str(exc).partition(": ")
        raise config_error(name if sep else "", message if sep else str(exc)) from None
    if "task" not in raw:
        return TASK_3D, raw, settings
    if task == TASK_6D:
        for key in rest:
            if isinstance(key, str) and key in EnvConfig.__dataclass_fields__ and key not in (*SHARED_FIELDS,
                                                                                              "distance_obs"):
                raise config_error(key, "not a parameter of the 6-DOF task (task: 6d); it uses "
                                        f"{', '.join((*SHARED_FIELDS, 'distance_obs', *ONLY_6D_FIELDS))}")
    return str(task), rest, settings


def check_task(task: str, env: EnvConfig, settings_6d: Task6DSettings | None = None) -> None:
    """ConfigError naming the ``hapticsim:`` key when `env` (and `settings_6d`) do not make a valid environment
    of `task`."""
    if task != TASK_6D:
        return
    if env.obs_mode not in OBS_MODES_6D:
        raise config_error("obs_mode", f"the 6-DOF task (task: 6d) observes {' or '.join(OBS_MODES_6D)}, "
                                       f"not {env.obs_mode!r}")
    try:
        _task_6d(env, settings_6d=settings_6d)
    except ValueError as exc:
        name, sep, rest = str(exc).partition(": ")
        raise config_error(name if sep else "", rest if sep else str(exc)) from None


def task_section(task: str, env: EnvConfig, settings_6d: Task6DSettings | None = None) -> dict[str, Any]:
    """The ``hapticsim:`` section to write for (task, env): EnvConfig's fields for the 3-DOF task (no ``task``
    key, so its configurations dump as before); ``task: 6d``, the fields the 6-DOF task uses and the 6-DOF-only
    settings that differ from their defaults for it."""
    section = env.to_dict()
    if task == TASK_6D:
        section = {"task": TASK_6D, **{k: v for k, v in section.items() if k in (*SHARED_FIELDS, "distance_obs")},
                   **(settings_6d or Task6DSettings()).non_defaults()}
    return section


def _task_6d(env: EnvConfig, obs_mode: str | None = None, settings_6d: Task6DSettings | None = None
             ) -> Task6DConfig:
    values = {name: getattr(env, name) for name in SHARED_FIELDS}
    if obs_mode is not None:
        values["obs_mode"] = obs_mode
    return Task6DConfig(**values, distance_obs=env.distance_obs,
                        **dataclasses.asdict(settings_6d or Task6DSettings()))


def training_env_config(task: str, env: EnvConfig, settings_6d: Task6DSettings | None = None
                        ) -> EnvConfig | Task6DConfig:
    """The environment configuration a run of `task` trains on: `env` itself for the 3-DOF task, its shared
    fields and `settings_6d` (default: the defaults) as a :class:`Task6DConfig` for the 6-DOF one (UsageError
    for an observation mode it lacks)."""
    if task == TASK_3D:
        return env
    if task != TASK_6D:
        raise UsageError(f"task: expected one of {list(TASKS)}, got {task!r}")
    if env.obs_mode not in OBS_MODES_6D:
        raise UsageError(f"the 6-DOF task (task: 6d) has no {env.obs_mode!r} observations: it observes "
                         f"{', '.join(OBS_MODES_6D)}")
    return _task_6d(env, settings_6d=settings_6d)


def env_config_from_dict(values: Mapping[str, Any]) -> EnvConfig | Task6DConfig:
    """The configuration a run's manifest records (``EnvConfig.to_dict()`` or ``Task6DConfig.to_dict()``);
    TypeError/ValueError when it is neither."""
    if values.get("task", TASK_3D) == TASK_6D:
        return Task6DConfig(**{k: v for k, v in values.items() if k != "task"})
    return EnvConfig(**{k: v for k, v in values.items() if k != "task"})


def observation_space_for(config: EnvConfig | Task6DConfig) -> spaces.Box:
    """The observation space of a training environment of `config`."""
    if isinstance(config, Task6DConfig):
        return observation_space_6d(config)
    from hapticsim.envs.pipe_insertion import observation_space

    return observation_space(config)


def evaluation_config(policy: Any, base: EnvConfig | Task6DConfig, task: str | None = None,
                      settings_6d: Task6DSettings | None = None) -> EnvConfig | Task6DConfig:
    """The environment a loaded policy (``hapticsim.eval.LoadedPolicy``) is evaluated in: the task of its run
    (the manifest's ``env_config``), else `task` (a ``--config``'s), else the 3-DOF task; the observation
    layout the policy's input size gives (3-DOF: ``LoadedPolicy.obs_mode``/``distance_obs``), the rest
    from `base`; a 6-DOF run's torque scale and start tilts from its manifest, else from `settings_6d` (a
    ``--config``'s), else the defaults."""
    recorded = _manifest_env_config(getattr(policy, "path", None))
    if isinstance(recorded, Task6DConfig) or (recorded is None and (task == TASK_6D or isinstance(base, Task6DConfig))):
        recorded_6d = (Task6DSettings(**{k: getattr(recorded, k) for k in ONLY_6D_FIELDS})
                       if isinstance(recorded, Task6DConfig) else settings_6d)  # the run's torque scale and tilts
        config = base if isinstance(base, Task6DConfig) else _task_6d(base, _mode_6d(base.obs_mode), recorded_6d)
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

    def resume(self) -> None:
        """After the environment's ``set_state``: its episode goes on from the state set."""
        self._last_obs = self.env.unwrapped.observe()  # type: ignore[attr-defined]
        self._refused = False


def make_env_6d(config: Task6DConfig) -> TickGuard6D:
    """One 6-DOF training environment of `config`: the environment (its layout included) in :class:`TickGuard6D`."""
    return TickGuard6D(PipeInsertion6DEnv(config=config.env_config()))


class SingleEnvs6DVecEnv(DummyVecEnv):
    """``num_envs`` 6-DOF environments of `config` stepped one after the other (SB3's DummyVecEnv of
    :func:`make_env_6d` environments), with the state hooks training checkpoints use: bit for bit the
    batched VecEnv's behaviour (module docstring)."""

    def __init__(self, num_envs: int, config: Task6DConfig) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            raise ValueError(f"num_envs: expected an integer >= 1, got {num_envs!r}")
        self.config = config
        super().__init__([lambda: make_env_6d(config) for _ in range(num_envs)])

    @property
    def _rngs(self) -> list[np.random.Generator]:
        """Each environment's start generator (gymnasium's np_random)."""
        return [env.unwrapped.np_random for env in self.envs]

    @property
    def _guards(self) -> list[TickGuard6D]:
        return cast(list[TickGuard6D], self.envs)

    @property
    def _singles(self) -> list[PipeInsertion6DEnv]:
        return [cast(PipeInsertion6DEnv, env.unwrapped) for env in self.envs]

    def get_state(self) -> dict[str, Any]:
        """Plain JSON: every environment's ``get_state()`` (its episode part-way, its generator), the seeds and
        options pending for the next reset() and the pending actions."""
        for i, options in enumerate(self._options):
            if options:
                raise ValueError(f"options[{i}]: reset options are pending ({sorted(options)}); a state holds none")
        return {"format": _STATE_FORMAT, "version": 2, "num_envs": self.num_envs,
                "config": self.config.to_dict(), "envs": [env.get_state() for env in self._singles],
                "seeds": [None if s is None else int(s) for s in self._seeds],
                "actions": None if getattr(self, "actions", None) is None
                else np.asarray(self.actions, dtype=np.float64).tolist()}

    def set_state(self, state: Mapping[str, Any]) -> None:
        """Continue from a :meth:`get_state` state, every episode where it was; ValueError naming the key when
        `state` is not one of this VecEnv's (nothing changed then)."""
        if not isinstance(state, Mapping) or state.get("format") != _STATE_FORMAT or state.get("version") != 2:
            raise ValueError(f"state: not a {_STATE_FORMAT} state of version 2")
        if state.get("num_envs") != self.num_envs:
            raise ValueError(f"state.num_envs: {short_repr(state.get('num_envs'))}, this VecEnv has {self.num_envs}")
        if state.get("config") != self.config.to_dict():
            raise ValueError("state.config: another environment configuration than this VecEnv's")
        for key in ("envs", "seeds"):
            if not isinstance(state.get(key), list) or len(state[key]) != self.num_envs:
                raise ValueError(f"state.{key}: expected {self.num_envs} entries")
        for i, seed in enumerate(state["seeds"]):
            if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int)):
                raise ValueError(f"state.seeds[{i}]: expected an integer or None, got {seed!r}")
        actions = None
        if state.get("actions") is not None:
            actions = np.asarray(state["actions"], dtype=np.float64)
            if actions.shape != (self.num_envs, 6) or not np.all(np.isfinite(actions)):
                raise ValueError(f"state.actions: expected ({self.num_envs}, 6) finite numbers or None")
        backups = [env.get_state() for env in self._singles]
        try:
            for env, saved in zip(self._singles, state["envs"], strict=True):
                env.set_state(saved)
        except ValueError:
            for env, saved in zip(self._singles, backups, strict=True):
                env.set_state(saved)
            raise
        for i, guard in enumerate(self._guards):
            guard.resume()
            self._save_obs(i, guard.unwrapped.observe())  # type: ignore[attr-defined]
        self._seeds = list(state["seeds"])
        if actions is not None:
            self.actions = actions


class EpisodesRestartWarning(UserWarning):
    """A checkpoint of a 6-DOF run written before the batched VecEnv was resumed: its state holds the start
    generators only (SingleEnvs6DVecEnv's state version 1), so the episodes in progress restart there."""


class TrainingVecEnv6D(PipeInsertion6DVecEnv):
    """The 6-DOF training and evaluation VecEnv: :class:`PipeInsertion6DVecEnv`, whose ``set_state`` also takes
    the state the 6-DOF checkpoints of before held (version 1 of :class:`SingleEnvs6DVecEnv`'s: the start
    generators, not the episodes), restoring the generators and starting fresh episodes from them with an
    :class:`EpisodesRestartWarning`, as those runs resumed then."""

    def set_state(self, state: Mapping[str, Any]) -> None:
        if not (isinstance(state, Mapping) and state.get("format") == _STATE_FORMAT and state.get("version") == 1):
            super().set_state(state)
            return
        if state.get("num_envs") != self.num_envs:
            raise ValueError(f"state.num_envs: {short_repr(state.get('num_envs'))}, this VecEnv has {self.num_envs}")
        config = state.get("config")
        if not isinstance(config, Mapping) or {k: v for k, v in config.items() if k != "task"} != self.config.to_dict():
            raise ValueError("state.config: another environment configuration than this VecEnv's")
        rngs = state.get("rngs")
        if not isinstance(rngs, list) or len(rngs) != self.num_envs:
            raise ValueError(f"state.rngs: expected {self.num_envs} generator states")
        generators = [np.random.Generator(np.random.PCG64()) for _ in rngs]
        for generator, saved in zip(generators, rngs, strict=True):
            generator.bit_generator.state = saved
        self._rngs = generators
        self._reset_seeds()
        self.reset()
        warnings.warn("a 6-DOF checkpoint written before the batched VecEnv: its episodes in progress are not in "
                      "it, the environments start fresh episodes here", EpisodesRestartWarning, stacklevel=2)


def make_vec_env(num_envs: int, config: EnvConfig | Task6DConfig, num_threads: int = 1) -> Any:
    """The VecEnv of `config`'s task: ``PipeInsertionVecEnv`` for an EnvConfig, :class:`TrainingVecEnv6D` (the
    batched ``PipeInsertion6DVecEnv``) for a :class:`Task6DConfig` (typed Any: train and evaluate use the two
    through the same interface)."""
    if isinstance(config, Task6DConfig):
        return TrainingVecEnv6D(num_envs, config=config.env_config(), num_threads=num_threads)
    from hapticsim.envs.vec_env import PipeInsertionVecEnv

    return PipeInsertionVecEnv(num_envs, config=config, num_threads=num_threads)
