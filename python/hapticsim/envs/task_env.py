"""What the single environments over a C++ task share (:class:`PipeInsertionEnv`, :class:`PipeInsertion6DEnv`):
the configuration-or-keywords constructor, the render mode, the scene, rendering, and the state out and in as plain
JSON values (:mod:`hapticsim.envs.env_state`).

Gymnasium's reset and step, ``set_max_episode_steps`` and ``observe`` are here too. A subclass sets ``STATE_KIND``
(the ``kind`` of its states) and ``INFO_FIELDS`` (its step info's keys and their kinds), builds its task
(``_make_task``) after :meth:`TaskEnv._setup`, keeps the task state in ``self._state`` (a ``TaskState`` or
``TaskState6D``) and implements :meth:`frame_state` and the few hooks below.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any, ClassVar, Protocol, TypeVar

import gymnasium as gym
import numpy as np

from hapticsim import _core
from hapticsim.envs.env_state import (
    ENV_STATE_FORMAT,
    check_config,
    check_format,
    require_mapping,
    rng_from_state,
    rng_state,
)

_STATE_KEYS = ("config", "task_state", "rng", "np_random_seed", "start", "last_reward", "last_info")
# How an info value is written to JSON and read back: bool, int, float or a (3,) float64 vector.
INFO_KINDS = ("bool", "int", "float", "vector3")


class TaskConfig(Protocol):
    dt_s: float
    decision_period_ticks: int

    def to_dict(self) -> dict[str, Any]: ...

    def scene_params(self) -> _core.PipeSceneParams: ...


C = TypeVar("C", bound=TaskConfig)


def resolve_config(config_type: type[C], config: C | None, overrides: Mapping[str, Any], **named: Any) -> C:
    """``config`` as given, or one built from the named arguments and the keyword overrides; ValueError if both
    a configuration and overrides are passed."""
    if config is None:
        return config_type(**named, **overrides)
    if overrides:
        raise ValueError(f"pass either config or keyword overrides, not both (got {sorted(overrides)})")
    return config


def scene_geometry(scene: _core.PipeScene) -> Any:
    """The renderer's description of `scene`."""
    from hapticsim import render

    p = scene.params
    return render.SceneGeometry(
        outer_bore_radius_m=scene.outer_bore_radius_m, outer_surface_radius_m=scene.outer_surface_radius_m,
        outer_length_m=p.outer.length_m, inner_outer_radius_m=scene.inner_outer_radius_m,
        inner_hollow_radius_m=scene.inner_hollow_radius_m, inner_length_m=p.inner.length_m,
        pad_depth_m=p.pad_depth_m)


def info_value(kind: str, value: Any) -> Any:
    """An info value as the step returns it (and as its JSON form reads back)."""
    if kind == "bool":
        return bool(value)
    if kind == "int":
        return int(value)
    if kind == "float":
        return float(value)
    return np.array(value, dtype=np.float64).reshape(3)  # a copy: never a view of a result's read-only column


class TaskEnv(gym.Env[np.ndarray, np.ndarray]):
    """Base of the single pipe-insertion environments (module docstring)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}
    STATE_KIND: ClassVar[str]
    INFO_FIELDS: ClassVar[tuple[tuple[str, str], ...]]
    config: Any
    task: Any
    _state: Any

    def _setup(self, config: TaskConfig, render_mode: str | None) -> None:
        """The configuration, the render mode (None or "rgb_array"; ValueError otherwise), the render rate of one
        policy step, the scene and its contact query (for start draws), and an empty last step."""
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode: expected None or 'rgb_array', got {render_mode!r}")
        self.config = config
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "render_fps": int(round(1.0 / (config.dt_s * config.decision_period_ticks)))}
        self.scene = _core.PipeScene(config.scene_params())
        self._query = _core.ContactQuery(self.scene)
        self._last_info: dict[str, Any] = {}
        self._last_reward = 0.0

    def _zero_info(self) -> dict[str, Any]:
        """The info of no step yet (after reset)."""
        return {key: info_value(kind, np.zeros(3) if kind == "vector3" else 0) for key, kind in self.INFO_FIELDS}

    # ----------------------------------------------------------------------------------- hooks
    def _make_task(self, config: Any) -> Any:
        """The C++ task of ``config`` on ``self.scene``."""
        raise NotImplementedError

    def _draw_start(self, options: dict[str, Any] | None) -> Any:
        """The episode's start (with ``to_core()``) from reset options and ``self.np_random``."""
        raise NotImplementedError

    def _check_action(self, action: Any) -> np.ndarray:
        """The action as a float64 array, or ValueError for a wrong shape or a non-finite value."""
        raise NotImplementedError

    def _step_info(self, result: Any, terminated: bool, truncated: bool) -> dict[str, Any]:
        raise NotImplementedError

    # ----------------------------------------------------------------------------------- Gymnasium
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        """options: {"condition": "fixed" | 1 | 2} for this episode only, or {"start": ...} to start from an
        explicit state (the environment's start type, or a dict of its fields; ValueError if it is not one or
        the pipe starts in contact). The info holds the episode's start."""
        super().reset(seed=seed)
        start = self._draw_start(options)
        obs = self.task.reset(self._state, start.to_core())
        self.start = start
        self._last_info = self._zero_info()
        self._last_reward = 0.0
        return obs.astype(np.float32), {"start": start}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        a = self._check_action(action)
        if self._state.done:
            raise RuntimeError("step() called on a finished episode: call reset() first")
        obs, reward, terminated, truncated, result = self.task.step(self._state, a)
        self._last_info = self._step_info(result, bool(terminated), bool(truncated))
        self._last_reward = float(reward)
        return obs.astype(np.float32), float(reward), bool(terminated), bool(truncated), dict(self._last_info)

    def set_max_episode_steps(self, steps: int) -> None:
        """Truncate episodes after ``steps`` policy steps, also Eq. 11's MaxStep, from the next reset() on
        (``gym.make(..., max_episode_steps=steps)`` calls it; see ``hapticsim.envs.EpisodeLimitSync``)."""
        config = dataclasses.replace(self.config, max_episode_steps=steps)  # validated
        self.task = self._make_task(config)
        self.config = config

    def observe(self) -> np.ndarray:
        """The observation of the current state (float32, no physics): after :meth:`set_state`, the
        observation the last step returned."""
        obs: np.ndarray = self.task.observe(self._state).astype(np.float32)
        return obs

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn("render() called without render_mode='rgb_array'; nothing is drawn")
            return None
        from hapticsim import render

        return render.render_frame(scene_geometry(self.scene), self.frame_state())

    def frame_state(self) -> Any:
        """The renderer's FrameState of the current state."""
        raise NotImplementedError

    # ------------------------------------------------------------------------------ state out and in
    def _start_to_json(self, start: Any) -> dict[str, Any] | None:
        raise NotImplementedError

    def _start_from_json(self, value: Any, name: str) -> Any:
        raise NotImplementedError

    def _task_state_from_list(self, values: Any, name: str) -> Any:
        raise NotImplementedError

    def get_state(self) -> dict[str, Any]:
        """The environment's state as plain JSON values: the configuration, the C++ task state (``to_array()``,
        the episode part-way), the start-sampling generator's state, the episode's start and the last step's
        reward and info. :meth:`set_state` on an environment built with the same configuration continues from
        here bit for bit."""
        info = self._last_info
        last_info: dict[str, Any] | None = None
        if info:
            last_info = {key: np.asarray(info[key]).tolist() if kind == "vector3" else info_value(kind, info[key])
                         for key, kind in self.INFO_FIELDS}
            last_info["TimeLimit.truncated"] = bool(info.get("TimeLimit.truncated", False))
        return {
            "format": ENV_STATE_FORMAT, "kind": self.STATE_KIND, "config": self.config.to_dict(),
            "task_state": self._state.to_array().tolist(),
            "rng": None if self._np_random is None else rng_state(self._np_random),
            "np_random_seed": self._np_random_seed,
            "start": self._start_to_json(getattr(self, "start", None)),
            "last_reward": float(self._last_reward),
            "last_info": last_info,
        }

    def set_state(self, state: Mapping[str, Any]) -> None:
        """Put the environment in a :meth:`get_state` state (also after ``json.dumps`` / ``json.loads``).
        ValueError naming the key when the state is not one, or was taken with another configuration; the
        environment is unchanged then."""
        kind = self.STATE_KIND
        s = check_format(state, kind, _STATE_KEYS)
        check_config(s["config"], self.config, f"{kind} state")
        task_state = self._task_state_from_list(s["task_state"], f"{kind} state.task_state")
        rng = None if s["rng"] is None else rng_from_state(s["rng"], f"{kind} state.rng")
        seed = s["np_random_seed"]
        if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int)):
            raise ValueError(f"{kind} state.np_random_seed: expected an integer or None, got {seed!r}")
        start = self._start_from_json(s["start"], f"{kind} state.start")
        last_info: dict[str, Any] = {}
        if s["last_info"] is not None:
            i = require_mapping(s["last_info"], f"{kind} state.last_info", tuple(k for k, _ in self.INFO_FIELDS))
            last_info = {key: info_value(k, i[key]) for key, k in self.INFO_FIELDS}
            if i.get("TimeLimit.truncated", False):
                last_info["TimeLimit.truncated"] = True
        last_reward = float(s["last_reward"])
        self._state = task_state
        self._np_random, self._np_random_seed = rng, seed
        self.start = start
        self._last_info = last_info
        self._last_reward = last_reward
