"""`PipeInsertionVecEnv`: N pipe-insertion environments on the C++ batch stepper, as an SB3 VecEnv.

One `step_wait` advances all N environments in one C++ call (GIL released, optional worker
threads). SB3's auto-reset semantics: an environment that terminates or truncates is reset at once,
the returned observation is the new episode's first one, and the last observation of the finished
episode is in ``infos[i]["terminal_observation"]``; ``infos[i]["TimeLimit.truncated"]`` marks
truncation. Seeding follows SB3: ``seed(s)`` makes environment i's next reset use seed s + i, and
environment i then behaves bit for bit like ``PipeInsertionEnv(...)`` reset with seed s + i.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.utils import seeding
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices, VecEnvObs, VecEnvStepReturn

from hapticsim import _core
from hapticsim.envs.config import EnvConfig
from hapticsim.envs.pipe_insertion import check_action, observation_space, scene_geometry
from hapticsim.envs.start_states import Start, start_from_options


class PipeInsertionVecEnv(VecEnv):
    def __init__(self, num_envs: int, config: EnvConfig | None = None, num_threads: int = 1,
                 render_mode: str | None = None, **overrides: Any) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            raise ValueError(f"num_envs: expected an integer >= 1, got {num_envs!r}")
        if config is None:
            config = EnvConfig(**overrides)
        elif overrides:
            raise ValueError(f"pass either config or keyword overrides, not both (got {sorted(overrides)})")
        self.config = config
        self.scene = _core.PipeScene(config.scene_params())
        self.batch = _core.BatchStepper(self.scene, config.task_params(), num_envs, num_threads)
        self._query = _core.ContactQuery(self.scene)
        if render_mode is not None and render_mode != "rgb_array":
            raise ValueError(f"render_mode: expected None or 'rgb_array', got {render_mode!r}")
        self.render_mode = render_mode
        super().__init__(num_envs, observation_space(config), gym.spaces.Box(-1.0, 1.0, (3,), dtype=np.float32))
        self._rngs: list[np.random.Generator] = [seeding.np_random(None)[0] for _ in range(num_envs)]
        self._actions = np.zeros((num_envs, 3))
        self._obs = np.zeros((num_envs, self.batch.obs_dim), dtype=np.float32)
        self.starts: list[Start | None] = [None] * num_envs

    # ------------------------------------------------------------------------------------- VecEnv
    def _reset_env(self, i: int, options: dict[str, Any] | None = None) -> np.ndarray:
        start = start_from_options(options, self._rngs[i], self.config.condition, self.scene, self._query)
        self.starts[i] = start
        return self.batch.reset(i, start.to_core()).astype(np.float32)

    def reset(self) -> VecEnvObs:
        """Reset every environment; seeds set by seed() and options by set_options() apply to this reset."""
        for i in range(self.num_envs):
            if self._seeds[i] is not None:
                self._rngs[i] = seeding.np_random(self._seeds[i])[0]
            self._obs[i] = self._reset_env(i, self._options[i])
        self._reset_seeds()
        self._reset_options()
        return self._obs.copy()

    def step_async(self, actions: np.ndarray) -> None:
        a = np.asarray(actions, dtype=np.float64)
        if a.shape != (self.num_envs, 3):
            raise ValueError(f"actions: expected shape ({self.num_envs}, 3), got {a.shape}")
        for i in range(self.num_envs):
            check_action(a[i], name=f"actions[{i}]")
        self._actions = a

    def step_wait(self) -> VecEnvStepReturn:
        out = self.batch.step(self._actions)
        obs = out.obs.astype(np.float32)
        rewards = out.reward.astype(np.float32)
        terminated = out.terminated
        truncated = out.truncated
        success, contact_ticks, max_depth_m = out.success, out.contact_ticks, out.max_depth_m
        dones = np.logical_or(terminated, truncated)
        infos: list[dict[str, Any]] = []
        for i in range(self.num_envs):
            info: dict[str, Any] = {
                "is_success": bool(success[i]),
                "contact_ticks": int(contact_ticks[i]),
                "max_depth_m": float(max_depth_m[i]),
            }
            if dones[i]:
                info["terminal_observation"] = obs[i].copy()
                if truncated[i] and not terminated[i]:
                    info["TimeLimit.truncated"] = True
                obs[i] = self._reset_env(i)
            infos.append(info)
        self._obs = obs
        return obs.copy(), rewards, dones, infos

    def close(self) -> None:
        pass

    def get_images(self) -> Sequence[np.ndarray | None]:
        from hapticsim import render

        geometry = scene_geometry(self.scene)
        return [render.render_frame(geometry, _frame_state(self.batch.state(i))) for i in range(self.num_envs)]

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


def _frame_state(s: _core.TaskState) -> Any:
    from hapticsim import render

    points = np.asarray(s.contact_point_world_m).reshape(1, 3) if s.in_collision else np.zeros((0, 3))
    return render.FrameState(
        T_world_outer=np.asarray(s.T_world_outer), inner_tip_position_m=np.asarray(s.position_m),
        contact_points_world_m=points, normal_force_n=np.asarray(s.previous_normal_force_n),
        friction_force_n=np.asarray(s.previous_friction_force_n), applied_force_n=np.zeros(3),
        step=int(s.steps), in_collision=bool(s.in_collision))
