"""`PipeInsertion6DVecEnv`: N 6-DOF pipe-insertion environments on the C++ ``BatchStepper6D``, as an SB3 VecEnv.

The same interface and semantics as :class:`hapticsim.envs.vec_env.PipeInsertionVecEnv` (one C++ call per step,
GIL released, optional worker threads; SB3's auto-reset with ``terminal_observation`` and ``TimeLimit.truncated``;
``seed(s)`` makes environment i behave bit for bit like ``PipeInsertion6DEnv(...)`` reset with seed s + i, its
observations, rewards, dones and infos included; deepcopy, pickle and ``get_state()`` / ``set_state()`` as plain
JSON values). Each step's infos carry the single environment's keys: ``is_success``, ``contact_ticks``,
``max_depth_m``, ``num_contacts``, ``tilt_rad``, ``applied_force_n``, ``applied_torque_n_m``.

A tick the 6-DOF pipe refuses (its speed guard, where a single environment's step raises ValueError) ends that
environment's episode as truncated, the others step on: reward 0, the observation of the state before the step
as ``terminal_observation``, and the info ``{"is_success": False, "tick_refused": <the message>,
"TimeLimit.truncated": True}`` (the semantics of ``hapticsim.il.env_factory_6d.TickGuard6D`` on a single
environment); the environment is then reset as after any episode end.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from hapticsim import _core
from hapticsim.envs.env_state import start_6d_to_json, task_state_6d_from_list
from hapticsim.envs.pipe_insertion_6d import (
    Env6DConfig,
    check_action_6d,
    frame_state_6d,
    info_from_step_6d,
    observation_space_6d,
)
from hapticsim.envs.start_states import Start6D, check_start_6d, start_6d_from_options
from hapticsim.envs.task_env import resolve_config
from hapticsim.envs.vec_env import BatchVecEnv


class _Row:
    """Environment i's row of a BatchStepResult6D, read as a StepResult6D's attributes."""

    def __init__(self, out: Any, i: int) -> None:
        self._out, self._i = out, i

    def __getattr__(self, name: str) -> Any:
        return getattr(self._out, name)[self._i]


class PipeInsertion6DVecEnv(BatchVecEnv):
    STATE_KIND = "PipeInsertion6DVecEnv"
    STATE_SIZE = _core.TASK_STATE_6D_SIZE

    def __init__(self, num_envs: int, config: Env6DConfig | None = None, num_threads: int = 1,
                 render_mode: str | None = None, **overrides: Any) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            raise ValueError(f"num_envs: expected an integer >= 1, got {num_envs!r}")
        config = resolve_config(Env6DConfig, config, overrides)
        self.config: Env6DConfig = config
        self.scene = _core.PipeScene(config.scene_params())
        params = config.task_params(self.scene)
        self.batch = _core.BatchStepper6D(self.scene, params, num_envs, num_threads)
        self.task = _core.PipeInsertion6DTask(self.scene, params)  # inspection and rendering of the batch's states
        self._setup(num_envs, observation_space_6d(config), _core.ACTION_DIM_6D, render_mode)

    def _draw_start(self, options: dict[str, Any] | None, rng: np.random.Generator) -> Start6D:
        c = self.config
        return start_6d_from_options(options, rng, c.condition, c.max_initial_tilt_rad, self.scene, self._query)

    def _check_action(self, action: np.ndarray, name: str) -> None:
        check_action_6d(action, name=name)

    def _info(self, out: Any, i: int) -> dict[str, Any]:
        if out.tick_refused[i]:
            return {"is_success": False, "tick_refused": out.refusals[i]}  # TimeLimit.truncated: step_wait
        return info_from_step_6d(_Row(out, i), terminated=True, truncated=False)  # the terminal keys: step_wait

    def _check_start(self, value: Any, name: str) -> Start6D:
        return check_start_6d(value, name)

    def _start_to_json(self, start: Any) -> dict[str, Any] | None:
        return start_6d_to_json(start)

    def _task_state_from_list(self, values: Any, name: str) -> _core.TaskState6D:
        return task_state_6d_from_list(values, name)

    def _frame_state(self, i: int) -> Any:
        return frame_state_6d(self.task, self.batch.state(i), np.zeros(3))

    def T_world_inner(self, i: int) -> np.ndarray:
        """(4, 4) frame I (tip centre, axis +x) of environment i's pipe, world (privileged)."""
        return np.asarray(self.task.T_world_inner(self.batch.state(i)), dtype=np.float64)
