"""`PipeInsertionVecEnv`: N pipe-insertion environments on the C++ batch stepper, as an SB3 VecEnv.

One `step_wait` advances all N environments in one C++ call (GIL released, optional worker
threads). SB3's auto-reset semantics: an environment that terminates or truncates is reset at once,
the returned observation is the new episode's first one, and the last observation of the finished
episode is in ``infos[i]["terminal_observation"]``; ``infos[i]["TimeLimit.truncated"]`` marks
truncation. Seeding follows SB3: ``seed(s)`` makes environment i's next reset use seed s + i, and
environment i then behaves bit for bit like ``PipeInsertionEnv(...)`` reset with seed s + i.

State out and in: ``copy.deepcopy(venv)`` and ``pickle.loads(pickle.dumps(venv))`` give an independent VecEnv in
the same state (every episode part-way, every generator, the pending seeds and options), and ``get_state()`` /
``set_state()`` the same as plain JSON values (:mod:`hapticsim.envs.env_state`), which a training checkpoint
stores to resume episodes mid-way.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.utils import seeding
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices, VecEnvObs, VecEnvStepReturn

from hapticsim import _core
from hapticsim.envs.config import EnvConfig
from hapticsim.envs.env_state import (
    ENV_STATE_FORMAT,
    check_config,
    check_format,
    finite_array,
    rng_from_state,
    rng_state,
    start_to_json,
    task_state_from_list,
)
from hapticsim.envs.pipe_insertion import check_action, observation_space, scene_geometry
from hapticsim.envs.start_states import Start, check_start, start_from_options

_STATE_KEYS = ("num_envs", "config", "task_states", "rngs", "seeds", "options", "starts", "obs", "actions")


class BatchVecEnv(VecEnv):
    """An SB3 VecEnv over a C++ batched stepper (``BatchStepper`` or ``BatchStepper6D``): the auto-reset step,
    the seeds, the state out and in and SB3's attribute plumbing, shared by :class:`PipeInsertionVecEnv` and
    ``PipeInsertion6DVecEnv``. A subclass builds ``self.batch`` and calls :meth:`_setup`, sets ``STATE_KIND``
    and ``STATE_SIZE`` (its task state's array length) and implements the hooks below."""

    STATE_KIND: str
    STATE_SIZE: int
    config: Any
    scene: _core.PipeScene
    batch: Any

    def _setup(self, num_envs: int, observation_space: gym.spaces.Space[Any], action_dim: int,
               render_mode: str | None) -> None:
        if render_mode is not None and render_mode != "rgb_array":
            raise ValueError(f"render_mode: expected None or 'rgb_array', got {render_mode!r}")
        self.render_mode = render_mode
        self._query = _core.ContactQuery(self.scene)
        self.action_dim = action_dim
        super().__init__(num_envs, observation_space, gym.spaces.Box(-1.0, 1.0, (action_dim,), dtype=np.float32))
        self._rngs: list[np.random.Generator] = [seeding.np_random(None)[0] for _ in range(num_envs)]
        self._actions = np.zeros((num_envs, action_dim))
        self._obs: np.ndarray = np.zeros((num_envs, self.batch.obs_dim), dtype=np.float32)
        self.starts: list[Any] = [None] * num_envs

    # ------------------------------------------------------------------------------------- hooks
    def _draw_start(self, options: dict[str, Any] | None, rng: np.random.Generator) -> Any:
        """The next episode's start (a Python start with ``to_core()``) from reset options and the env's generator."""
        raise NotImplementedError

    def _check_action(self, action: np.ndarray, name: str) -> None:
        """Raise ValueError naming ``name`` for a bad action row. Called for each row only when the batch holds a
        non-finite value (step_async checks the shape of all rows and the finiteness of the batch first)."""
        raise NotImplementedError

    def _info(self, out: Any, i: int) -> dict[str, Any]:
        """Environment i's step info from the batch's step result (no terminal keys)."""
        raise NotImplementedError

    def _infos(self, out: Any) -> list[dict[str, Any]]:
        """Every environment's step info (no terminal keys): :meth:`_info` for each unless a subclass builds them
        from the result's columns at once."""
        return [self._info(out, i) for i in range(self.num_envs)]

    def _check_start(self, value: Any, name: str) -> Any:
        raise NotImplementedError

    def _start_to_json(self, start: Any) -> dict[str, Any] | None:
        raise NotImplementedError

    def _task_state_from_list(self, values: Any, name: str) -> Any:
        raise NotImplementedError

    def _frame_state(self, i: int) -> Any:
        raise NotImplementedError

    # ------------------------------------------------------------------------------------- VecEnv
    def _reset_env(self, i: int, options: dict[str, Any] | None = None) -> np.ndarray:
        start = self._draw_start(options, self._rngs[i])
        obs = self.batch.reset(i, start.to_core()).astype(np.float32)
        self.starts[i] = start
        return obs  # type: ignore[no-any-return]

    def reset(self) -> VecEnvObs:
        """Reset every environment; seeds set by seed() and options by set_options() apply to this reset."""
        for i in range(self.num_envs):
            if self._seeds[i] is not None:
                self._rngs[i] = seeding.np_random(self._seeds[i])[0]
            self._obs[i] = self._reset_env(i, self._options[i])
        self._reset_seeds()
        self._reset_options()
        obs: np.ndarray = self._obs.copy()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        a = np.asarray(actions, dtype=np.float64)
        if a.shape != (self.num_envs, self.action_dim):
            raise ValueError(f"actions: expected shape ({self.num_envs}, {self.action_dim}), got {a.shape}")
        if not np.isfinite(a).all():  # the rows' own checks name the first bad one
            for i in range(self.num_envs):
                self._check_action(a[i], f"actions[{i}]")
        self._actions = a

    def step_wait(self) -> VecEnvStepReturn:
        out = self.batch.step(self._actions)
        obs = out.obs.astype(np.float32)
        rewards = out.reward.astype(np.float32)
        terminated = out.terminated
        truncated = out.truncated
        dones = np.logical_or(terminated, truncated)
        infos = self._infos(out)
        for i in np.flatnonzero(dones).tolist():  # only the finished episodes need more than the step info
            info = infos[i]
            info["terminal_observation"] = obs[i].copy()
            if truncated[i] and not terminated[i]:
                info["TimeLimit.truncated"] = True
            obs[i] = self._reset_env(i)
        self._obs = obs
        return obs.copy(), rewards, dones, infos

    def close(self) -> None:
        pass

    # ------------------------------------------------------------------------------ state out and in
    def get_state(self) -> dict[str, Any]:
        """Every environment's state as plain JSON values: the C++ task states (``batch.get_states()`` rows,
        episodes part-way), the start generators, the seeds and options pending for the next reset(), each
        episode's start, the last observations and the pending actions. :meth:`set_state` on a VecEnv built with
        the same number of environments and configuration continues from here bit for bit."""
        return {
            "format": ENV_STATE_FORMAT, "kind": self.STATE_KIND, "num_envs": self.num_envs,
            "config": self.config.to_dict(), "task_states": self.batch.get_states().tolist(),
            "rngs": [rng_state(g) for g in self._rngs],
            "seeds": [None if s is None else int(s) for s in self._seeds],
            "options": [self._options_to_json(o, i) for i, o in enumerate(self._options)],
            "starts": [self._start_to_json(s) for s in self.starts],
            "obs": self._obs.tolist(), "actions": np.asarray(self._actions, dtype=np.float64).tolist(),
        }

    def set_state(self, state: Mapping[str, Any]) -> None:
        """Put the VecEnv in a :meth:`get_state` state (also after ``json.dumps`` / ``json.loads``). ValueError
        naming the key when it is not one, or was taken with another size or configuration; nothing is changed
        then."""
        name = f"{self.STATE_KIND} state"
        s = check_format(state, self.STATE_KIND, _STATE_KEYS)
        n = self.num_envs
        if s["num_envs"] != n:
            raise ValueError(f"{name}: taken with num_envs={s['num_envs']!r}, this VecEnv has {n}")
        check_config(s["config"], self.config, name)
        for key in ("rngs", "seeds", "options", "starts"):
            if not isinstance(s[key], list) or len(s[key]) != n:
                raise ValueError(f"{name}.{key}: expected a list of {n} entries")
        size = self.STATE_SIZE
        try:
            states = np.asarray(s["task_states"], dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(f"{name}.task_states: expected ({n}, {size}) numbers") from None
        if states.shape != (n, size):
            raise ValueError(f"{name}.task_states: expected shape ({n}, {size}), got {states.shape}")
        for i in range(n):  # every row checked before the batch is touched
            self._task_state_from_list(states[i], f"{name}.task_states[{i}]")
        rngs = [rng_from_state(g, f"{name}.rngs[{i}]") for i, g in enumerate(s["rngs"])]
        seeds: list[int | None] = []
        for i, seed in enumerate(s["seeds"]):
            if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int)):
                raise ValueError(f"{name}.seeds[{i}]: expected an integer or None, got {seed!r}")
            seeds.append(seed)
        options = [self._options_from_json(o, f"{name}.options[{i}]") for i, o in enumerate(s["options"])]
        starts = [None if v is None else self._check_start(v, f"{name}.starts[{i}]") for i, v in enumerate(s["starts"])]
        obs = finite_array(s["obs"], (n, self.batch.obs_dim), f"{name}.obs", np.float32)
        actions = finite_array(s["actions"], (n, self.action_dim), f"{name}.actions")
        self.batch.set_states(states)
        self._rngs = rngs
        self._seeds = seeds
        self._options = options
        self.starts = starts
        self._obs = obs
        self._actions = actions

    def _options_to_json(self, options: dict[str, Any], i: int) -> dict[str, Any]:
        """Reset options pending for environment i, with an explicit start as plain lists."""
        out = dict(options)
        if "start" in out:
            out["start"] = self._start_to_json(self._check_start(out["start"], f"options[{i}]['start']"))
        return out

    def _options_from_json(self, value: Any, name: str) -> dict[str, Any]:
        if not isinstance(value, Mapping):
            raise ValueError(f"{name}: expected a dict, got {type(value).__name__}")
        out = dict(value)
        if "start" in out:
            out["start"] = self._check_start(out["start"], f"{name}['start']")
        return out

    def get_images(self) -> Sequence[np.ndarray | None]:
        from hapticsim import render

        geometry = scene_geometry(self.scene)
        return [render.render_frame(geometry, self._frame_state(i)) for i in range(self.num_envs)]

    # SB3's attribute plumbing: every environment shares one configuration object here.
    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        return [getattr(self, attr_name) for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        raise AttributeError(f"set_attr({attr_name!r}): the batched environments share one immutable task")

    def env_method(self, method_name: str, *method_args: Any, indices: VecEnvIndices = None,
                   **method_kwargs: Any) -> list[Any]:
        raise AttributeError(f"env_method({method_name!r}): the batched environments have no per-env objects")

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]


class PipeInsertionVecEnv(BatchVecEnv):
    STATE_KIND = "PipeInsertionVecEnv"
    STATE_SIZE = _core.TASK_STATE_SIZE

    def __init__(self, num_envs: int, config: EnvConfig | None = None, num_threads: int = 1,
                 render_mode: str | None = None, **overrides: Any) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            raise ValueError(f"num_envs: expected an integer >= 1, got {num_envs!r}")
        if config is None:
            config = EnvConfig(**overrides)
        elif overrides:
            raise ValueError(f"pass either config or keyword overrides, not both (got {sorted(overrides)})")
        self.config: EnvConfig = config
        self.scene = _core.PipeScene(config.scene_params())
        self.batch = _core.BatchStepper(self.scene, config.task_params(), num_envs, num_threads)
        self._setup(num_envs, observation_space(config), 3, render_mode)

    def _draw_start(self, options: dict[str, Any] | None, rng: np.random.Generator) -> Start:
        return start_from_options(options, rng, self.config.condition, self.scene, self._query)

    def _check_action(self, action: np.ndarray, name: str) -> None:
        check_action(action, name=name)

    def _info(self, out: Any, i: int) -> dict[str, Any]:
        return {"is_success": bool(out.success[i]), "contact_ticks": int(out.contact_ticks[i]),
                "max_depth_m": float(out.max_depth_m[i])}

    def _infos(self, out: Any) -> list[dict[str, Any]]:
        # the columns as Python values at once (tolist gives what bool(), int() and float() of the items give)
        return [{"is_success": s, "contact_ticks": c, "max_depth_m": d} for s, c, d in
                zip(out.success.tolist(), out.contact_ticks.tolist(), out.max_depth_m.tolist(), strict=True)]

    def _check_start(self, value: Any, name: str) -> Start:
        return check_start(value, name)

    def _start_to_json(self, start: Any) -> dict[str, Any] | None:
        return start_to_json(start)

    def _task_state_from_list(self, values: Any, name: str) -> _core.TaskState:
        return task_state_from_list(values, name)

    def _frame_state(self, i: int) -> Any:
        return _frame_state(self.batch.state(i))


def _frame_state(s: _core.TaskState) -> Any:
    from hapticsim import render

    points = np.asarray(s.contact_point_world_m).reshape(1, 3) if s.in_collision else np.zeros((0, 3))
    return render.FrameState(
        T_world_outer=np.asarray(s.T_world_outer), inner_tip_position_m=np.asarray(s.position_m),
        contact_points_world_m=points, normal_force_n=np.asarray(s.previous_normal_force_n),
        friction_force_n=np.asarray(s.previous_friction_force_n), applied_force_n=np.zeros(3),
        step=int(s.steps), in_collision=bool(s.in_collision))
