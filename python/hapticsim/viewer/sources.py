"""Frame sources of the viewer: a recorded demonstration, a policy, the scripted controller.

Every source steps the environment's C++ task through a :class:`~hapticsim._core.HapticLoop` in simulated
time (the same physics as the environment, bit for bit) and turns each decision step into a
:class:`~hapticsim.viewer.frames.ViewFrame`; none draws anything (that is :mod:`hapticsim.viewer.scene`).
A 6-DOF source (a 6-DOF demonstration, an :class:`~hapticsim.envs.pipe_insertion_6d.Env6DConfig`) steps the
6-DOF environment itself: its task runs its own 1 kHz ticks and has no haptic loop.
Teleoperation feeds frames from its own real-time thread (:mod:`hapticsim.dci.teleop`).

- :class:`DemoSource`: a ``.hsdemo`` replayed from its recorded start with its recorded actions; all frames
  are computed up front so the time slider can seek; the replay is checked against the recorded
  observations (``replay_max_error`` is 0 for a file recorded by this engine).
- :class:`PolicySource`: ``policy_fn(obs_batch) -> actions`` (a trained policy, see
  :mod:`hapticsim.viewer.commands`), one episode after another from seeds ``seed, seed + 1, ...``.
- :func:`scripted_source`: the privileged scripted controller as a PolicySource (the 6-DOF one for an
  Env6DConfig).
"""

from __future__ import annotations

import abc
from collections.abc import Callable
from typing import Any

import numpy as np

from hapticsim import _core
from hapticsim.demos.format import Demonstration
from hapticsim.envs.config import EnvConfig
from hapticsim.envs.pipe_insertion import PipeInsertionEnv
from hapticsim.envs.pipe_insertion_6d import Env6DConfig, PipeInsertion6DEnv
from hapticsim.viewer.frames import ViewFrame, field, frame_from_env_6d, frame_from_state


class FrameSource(abc.ABC):
    """A sequence of frames. ``seekable`` sources know their length and support :meth:`seek`."""

    seekable: bool = False
    env: PipeInsertionEnv | PipeInsertion6DEnv

    @property
    def step_period_s(self) -> float:
        """Simulated time between two frames (s): one decision step."""
        return float(self.env.config.decision_period_ticks * self.env.config.dt_s)

    @property
    def length(self) -> int | None:
        """Number of frames for a seekable source, None otherwise."""
        return None

    @abc.abstractmethod
    def reset(self) -> ViewFrame:
        """Back to the first frame (a new episode for a live source)."""

    @abc.abstractmethod
    def next(self) -> ViewFrame:
        """The next frame (a seekable source stays on its last frame at the end)."""

    def seek(self, index: int) -> ViewFrame:
        raise ValueError(f"{type(self).__name__}: not seekable")

    @property
    def index(self) -> int:
        """Index of the current frame in the episode."""
        return 0


class _LoopStepper:
    """The environment's own task state stepped by a simulated-time HapticLoop, frame by frame."""

    def __init__(self, env: PipeInsertionEnv, with_rays: bool = False, label: str = "") -> None:
        self.env = env
        self.loop = _core.HapticLoop(env.task, _core.HapticLoopParams())
        self.with_rays = with_rays
        self.label = label
        self.obs = np.zeros(env.config.obs_dim)

    @property
    def state(self) -> _core.TaskState:
        return self.env._state  # the environment's state (same package): env.state/render stay consistent

    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None) -> ViewFrame:
        obs, _ = self.env.reset(seed=seed, options=options)
        self.obs = np.asarray(obs, dtype=np.float64)
        self.loop.reset_stats()
        return frame_from_state(self.state, self.loop, time_s=0.0, with_rays=self.with_rays, label=self.label,
                                tick_stats=self.loop.stats)

    def recorded_row(self, frame: ViewFrame) -> np.ndarray:
        """What a demonstration records for `frame`: the C++ task's force observation (float64, scalar distance)."""
        return np.concatenate([frame.normal_force_n, frame.friction_force_n, [frame.depth_m, frame.distance_m]])

    def step(self, action: np.ndarray) -> ViewFrame:
        a = np.clip(np.asarray(action, dtype=np.float64).reshape(3), -1.0, 1.0)
        obs, _, _, _, info, feedback = self.loop.step(self.state, a)
        self.obs = np.asarray(obs, dtype=np.float64)
        feedback = np.asarray(feedback)
        config = self.env.config
        return frame_from_state(
            self.state, self.loop, time_s=int(self.state.steps) * config.decision_period_ticks * config.dt_s,
            info=info, feedback_n=feedback[-1] if len(feedback) else None,
            applied_force_n=np.asarray(field(info, "applied_force_n", a * config.max_action_force_n)),
            with_rays=self.with_rays, tick_stats=self.loop.stats, label=self.label)


class _Env6DStepper:
    """The 6-DOF environment stepped frame by frame (the same interface as _LoopStepper). With
    ``distance_obs="lateral"`` :attr:`obs` has the distance column replaced by the tip's y, z in frame O (the
    layout of a policy trained with it, as hapticsim.il's LateralDistance6D builds it)."""

    def __init__(self, env: PipeInsertion6DEnv, label: str = "", distance_obs: str = "scalar") -> None:
        if distance_obs not in ("scalar", "lateral"):
            raise ValueError(f"distance_obs: expected 'scalar' or 'lateral', got {distance_obs!r}")
        self.env = env
        self.label = label
        self.distance_obs = distance_obs
        self._obs = np.zeros(env.config.obs_dim)

    @property
    def obs(self) -> np.ndarray:
        if self.distance_obs == "scalar":
            return self._obs
        column = 7 if self.env.config.obs_mode == "force" else 1  # the distance's column in the 6-DOF layouts
        return np.concatenate([self._obs[:column], self.env.tip_in_outer_frame()[1:3], self._obs[column + 1:]])

    @property
    def state(self) -> _core.TaskState6D:
        return self.env._state

    def _time_s(self) -> float:
        config = self.env.config
        return int(self.state.steps) * config.decision_period_ticks * config.dt_s

    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None) -> ViewFrame:
        obs, _ = self.env.reset(seed=seed, options=options)
        self._obs = np.asarray(obs, dtype=np.float64)
        return frame_from_env_6d(self.env, time_s=0.0, label=self.label)

    def recorded_row(self, frame: ViewFrame) -> np.ndarray:
        """What a 6-DOF demonstration records for `frame`: the environment's force observation (float32, exact)."""
        return self.obs

    def step(self, action: np.ndarray) -> ViewFrame:
        a = np.clip(np.asarray(action, dtype=np.float64).reshape(6), -1.0, 1.0)
        obs, _, _, _, info = self.env.step(a)
        self._obs = np.asarray(obs, dtype=np.float64)
        return frame_from_env_6d(self.env, time_s=self._time_s(), info=info, label=self.label)


def _stepper_for(config: EnvConfig | Env6DConfig, with_rays: bool, label: str,
                 distance_obs_6d: str = "scalar") -> _LoopStepper | _Env6DStepper:
    """The stepper of `config`'s task (`distance_obs_6d`: the 6-DOF observations' distance layout; the 3-DOF
    one is the EnvConfig's); ValueError for rays on the 6-DOF task (it has no visual sensor)."""
    if isinstance(config, Env6DConfig):
        if with_rays:
            raise ValueError("--rays: the 6-DOF task has no visual sensor to draw")
        return _Env6DStepper(PipeInsertion6DEnv(config=config), label=label, distance_obs=distance_obs_6d)
    return _LoopStepper(PipeInsertionEnv(config=config), with_rays=with_rays, label=label)


def _config_for(demo: Demonstration) -> EnvConfig | Env6DConfig:
    """The recorded environment configuration (force observations, scalar distance: the recorded layout)."""
    kind = Env6DConfig if demo.task == "6d" else EnvConfig
    known = set(kind.__dataclass_fields__)
    values = {k: v for k, v in {**demo.env_config, "obs_mode": "force", "distance_obs": "scalar"}.items()
              if k in known}
    return kind(**values)


class DemoSource(FrameSource):
    """A recorded demonstration, replayed in the engine from its recorded start (seekable)."""

    seekable = True

    def __init__(self, demo: Demonstration, with_rays: bool = False) -> None:
        self.demo = demo
        stepper = _stepper_for(_config_for(demo), with_rays, demo.name)
        self.env = stepper.env
        frames = [stepper.reset(options={"start": demo.start_state()})]
        replayed = [stepper.recorded_row(frames[0])]
        for action in demo.actions():
            if stepper.state.done:
                break
            frames.append(stepper.step(action))
            replayed.append(stepper.recorded_row(frames[-1]))
        self.frames = frames
        recorded = demo.observations("force", include_final=True)[: len(frames)]
        self.replay_max_error = float(np.max(np.abs(recorded - np.array(replayed)))) if len(frames) else 0.0
        self._i = 0

    @property
    def length(self) -> int:
        return len(self.frames)

    @property
    def index(self) -> int:
        return self._i

    def reset(self) -> ViewFrame:
        return self.seek(0)

    def next(self) -> ViewFrame:
        return self.seek(min(self._i + 1, len(self.frames) - 1))

    def seek(self, index: int) -> ViewFrame:
        if isinstance(index, bool) or not 0 <= int(index) < len(self.frames):
            raise ValueError(f"index: expected 0..{len(self.frames) - 1}, got {index!r}")
        self._i = int(index)
        return self.frames[self._i]


PolicyFn = Callable[..., np.ndarray]


EnvPolicy = Callable[[np.ndarray, Any], np.ndarray]  # (obs, the unwrapped environment) -> action


class PolicySource(FrameSource):
    """Episodes of ``policy_fn`` (batch in, batch out: (1, obs_dim) -> (1, action_dim)) from seeds seed, seed + 1,
    ... on the task of `env_config` (an EnvConfig: the paper's task; an Env6DConfig: the 6-DOF task, whose
    observations' distance layout is `distance_obs_6d`).

    A sampling policy (``policy_fn.deterministic`` false) gets standard-normal noise from a generator seeded
    per episode. `env_policy(obs, env)` acts instead of `policy_fn` where given (the privileged scripted
    controllers), `episode_start()` runs before every episode (a stateful controller's reset). After an
    episode ends, :meth:`next` shows its last frame ``hold_steps`` more times, then starts the next episode."""

    def __init__(self, policy_fn: PolicyFn, env_config: EnvConfig | Env6DConfig, seed: int = 0,
                 with_rays: bool = False, label: str = "policy", hold_steps: int = 25,
                 env_policy: EnvPolicy | None = None, episode_start: Callable[[], None] | None = None,
                 distance_obs_6d: str = "scalar") -> None:
        self.policy_fn = policy_fn
        self.env_policy = env_policy
        self.episode_start = episode_start
        self._stepper = _stepper_for(env_config, with_rays, label, distance_obs_6d)
        self.env = self._stepper.env
        self._action_dim = int(self.env.action_space.shape[0])  # type: ignore[index]
        self.seed = int(seed)
        self.episode = -1
        self.hold_steps = int(hold_steps)
        self._held = 0
        self._frame: ViewFrame | None = None
        self._rng = np.random.default_rng(0)

    @property
    def index(self) -> int:
        return int(self._stepper.state.steps)

    def reset(self) -> ViewFrame:
        self.episode += 1
        seed = self.seed + self.episode
        self._rng = np.random.default_rng((seed, 1))
        self._held = 0
        if self.episode_start is not None:
            self.episode_start()
        self._frame = self._stepper.reset(seed=seed)
        return self._frame

    def _action(self) -> np.ndarray:
        obs = self._stepper.obs.astype(np.float32)
        if self.env_policy is not None:
            return np.asarray(self.env_policy(obs, self.env), dtype=np.float64)
        if getattr(self.policy_fn, "deterministic", True):
            out = self.policy_fn(obs[None, :])
        else:
            out = self.policy_fn(obs[None, :], self._rng.standard_normal((1, self._action_dim)))
        return np.asarray(out, dtype=np.float64).reshape(self._action_dim)

    def next(self) -> ViewFrame:
        if self._frame is None:
            return self.reset()
        if self._stepper.state.done:
            self._held += 1
            return self.reset() if self._held > self.hold_steps else self._frame
        self._frame = self._stepper.step(self._action())
        return self._frame


def scripted_source(env_config: EnvConfig | Env6DConfig, seed: int = 0, with_rays: bool = False) -> PolicySource:
    """The scripted controller (privileged: it reads the tip's pose) as a frame source: the 3-DOF one for an
    EnvConfig, the 6-DOF one (aligning from the measured torque, backing off when jammed) for an Env6DConfig."""

    def unused(obs: np.ndarray) -> np.ndarray:
        raise AssertionError("the scripted source acts through env_policy")

    if isinstance(env_config, Env6DConfig):
        from hapticsim.controllers_6d import Scripted6DController

        c = env_config
        controller = Scripted6DController(c.outer_bore_radius_m - c.inner_outer_radius_m, c.max_action_force_n,
                                          c.max_action_torque_n_m)

        def act_6d(obs: np.ndarray, env: Any) -> np.ndarray:
            # The force observation's layout (envs.pipe_insertion_6d): F_normal 0:3, contact torque 8:11.
            return controller.act(env.tip_in_outer_frame(), env.axis_in_outer_frame(), obs[0:3], obs[8:11],
                                  env.R_world_outer, bool(np.any(obs[0:6] != 0.0)))

        return PolicySource(unused, env_config, seed=seed, with_rays=with_rays, label="scripted controller (6-DOF)",
                            env_policy=act_6d, episode_start=controller.reset)
    from hapticsim.envs.recording import scripted_policy

    return PolicySource(unused, env_config, seed=seed, with_rays=with_rays, label="scripted controller",
                        env_policy=scripted_policy)
