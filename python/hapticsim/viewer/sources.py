"""Frame sources of the viewer: a recorded demonstration, a policy, the scripted controller.

Every source steps the environment's C++ task through a :class:`~hapticsim._core.HapticLoop` in simulated
time (the same physics as the environment, bit for bit) and turns each decision step into a
:class:`~hapticsim.viewer.frames.ViewFrame`; none draws anything (that is :mod:`hapticsim.viewer.scene`).
Teleoperation feeds frames from its own real-time thread (:mod:`hapticsim.dci.teleop`).

- :class:`DemoSource`: a ``.hsdemo`` replayed from its recorded start with its recorded actions; all frames
  are computed up front so the time slider can seek; the replay is checked against the recorded
  observations (``replay_max_error`` is 0 for a file recorded by this engine).
- :class:`PolicySource`: ``policy_fn(obs_batch) -> actions`` (a trained policy, see
  :mod:`hapticsim.viewer.commands`), one episode after another from seeds ``seed, seed + 1, ...``.
- :func:`scripted_source`: the privileged scripted controller as a PolicySource.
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
from hapticsim.viewer.frames import ViewFrame, field, frame_from_state


class FrameSource(abc.ABC):
    """A sequence of frames. ``seekable`` sources know their length and support :meth:`seek`."""

    seekable: bool = False
    env: PipeInsertionEnv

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


def _env_for(env_config: dict[str, Any]) -> PipeInsertionEnv:
    known = set(EnvConfig.__dataclass_fields__)
    return PipeInsertionEnv(config=EnvConfig(**{k: v for k, v in env_config.items() if k in known}))


class DemoSource(FrameSource):
    """A recorded demonstration, replayed in the engine from its recorded start (seekable)."""

    seekable = True

    def __init__(self, demo: Demonstration, with_rays: bool = False) -> None:
        self.demo = demo
        self.env = _env_for({**demo.env_config, "obs_mode": "force", "distance_obs": "scalar"})
        stepper = _LoopStepper(self.env, with_rays=with_rays, label=demo.name)
        start = demo.start_state()
        frames = [stepper.reset(options={"start": start})]
        for action in demo.actions():
            if stepper.state.done:
                break
            frames.append(stepper.step(action))
        self.frames = frames
        recorded = demo.observations("force", include_final=True)[: len(frames)]
        replayed = np.array([np.concatenate([f.normal_force_n, f.friction_force_n, [f.depth_m, f.distance_m]])
                             for f in frames])
        self.replay_max_error = float(np.max(np.abs(recorded - replayed))) if len(frames) else 0.0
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


class PolicySource(FrameSource):
    """Episodes of ``policy_fn`` (batch in, batch out: (1, obs_dim) -> (1, 3)) from seeds seed, seed + 1, ...

    A sampling policy (``policy_fn.deterministic`` false) gets standard-normal noise from a generator seeded
    per episode. After an episode ends, :meth:`next` shows its last frame ``hold_steps`` more times, then
    starts the next episode."""

    def __init__(self, policy_fn: PolicyFn, env_config: EnvConfig, seed: int = 0, with_rays: bool = False,
                 label: str = "policy", hold_steps: int = 25,
                 env_policy: Callable[[np.ndarray, PipeInsertionEnv], np.ndarray] | None = None) -> None:
        self.policy_fn = policy_fn
        self.env_policy = env_policy
        self.env = PipeInsertionEnv(config=env_config)
        self.seed = int(seed)
        self.episode = -1
        self.hold_steps = int(hold_steps)
        self._stepper = _LoopStepper(self.env, with_rays=with_rays, label=label)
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
        self._frame = self._stepper.reset(seed=seed)
        return self._frame

    def _action(self) -> np.ndarray:
        obs = self._stepper.obs.astype(np.float32)
        if self.env_policy is not None:
            return np.asarray(self.env_policy(obs, self.env), dtype=np.float64)
        if getattr(self.policy_fn, "deterministic", True):
            out = self.policy_fn(obs[None, :])
        else:
            out = self.policy_fn(obs[None, :], self._rng.standard_normal((1, 3)))
        return np.asarray(out, dtype=np.float64).reshape(3)

    def next(self) -> ViewFrame:
        if self._frame is None:
            return self.reset()
        if self._stepper.state.done:
            self._held += 1
            return self.reset() if self._held > self.hold_steps else self._frame
        self._frame = self._stepper.step(self._action())
        return self._frame


def scripted_source(env_config: EnvConfig, seed: int = 0, with_rays: bool = False) -> PolicySource:
    """The scripted controller (privileged: it reads the tip's position) as a frame source."""
    from hapticsim.envs.recording import scripted_policy

    def unused(obs: np.ndarray) -> np.ndarray:
        raise AssertionError("the scripted source acts through env_policy")

    return PolicySource(unused, env_config, seed=seed, with_rays=with_rays, label="scripted controller",
                        env_policy=scripted_policy)
