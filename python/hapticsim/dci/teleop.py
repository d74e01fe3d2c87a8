"""Teleoperation: a person (or a device) drives the handle through a virtual coupling, recorded as a demo.

The operator sets a *target* position for the handle (the inner pipe's tip centre, world frame, m): in the
browser by dragging a gizmo (:mod:`hapticsim.viewer.teleop_app`), from a physical device through the UDP
bridge (:mod:`hapticsim.dci.bridge`), or from code (:meth:`TeleopSession.set_target`).

Virtual coupling (:func:`coupling_force`): a spring-damper between target and handle,

    F = g(age) * sat( K (x_target - x_handle) - B v_handle ),   sat: each axis clipped to [-F_max, F_max],

with K = ``stiffness_n_per_m``, B = ``damping_n_s_per_m`` (on top of the handle's own damping), F_max the
environment's ``max_action_force_n`` (per axis, as the action: F / F_max is the action, inside its box;
a far target along the pipe's axis does not weaken the lateral pull that keeps the pipe aligned)
and g the input lease: 1 while the last input (target or keep-alive) is at most ``hold_s`` old, falling
linearly to 0 at ``hold_s + fade_s``. The force is computed once per decision step and held over its ticks
(the environment's action contract), so it is exactly zero from the first step starting more than
``hold_s + fade_s`` after the last input: with the defaults (50 + 25 ms, 20 ms steps) an operator that
stops sending stops pushing within 100 ms. The haptic loop's feedback clamp, rate limit and overrun
watchdog act on the rendered force as in :mod:`hapticsim.dci.loop`.

Threading: :meth:`TeleopSession.start` runs the loop in its own thread in real time (the C++
``HapticLoop`` paces its 1 kHz ticks and releases the GIL while it does); inputs may come from any thread
at any rate. ``realtime_priority`` (1..99; None or 0 = normal scheduling, the default) runs that thread at
SCHED_FIFO for its whole life in real time: inside every decision step (the C++ loop), so a browser or a
device process on the same cores cannot preempt a tick, and between steps too, where it runs Python and
must take the interpreter lock back from the viewer's threads (at normal priority it would also wait behind
every runnable process for a CPU there; README, teleoperation figures). The lock can still keep it waiting
while a viewer thread holding it waits for a CPU; the loop's schedule then resynchronises (ticks are
skipped, never bunched). Where the OS refuses, one warning is logged (``hapticsim.dci``) and the loop runs
at normal priority (the tick statistics' ``realtime_priority_applied`` says which). Without :meth:`start`,
:meth:`TeleopSession.step` runs one decision step synchronously (in simulated time unless ``realtime``),
which the tests use.

Episodes and recording. An episode does not run until its first target arrives (a person may look at the scene
first; nothing is stepped, so the recording starts when the operator does). :meth:`new_episode` starts a
practice episode from the condition's start distribution (seeds ``seed + 100000 + k``). :meth:`record` starts
the episode of the next free file slot i (``demo_{i:03d}.hsdemo`` in ``out_dir``, i = one past the highest
there) from seed ``seed + i``, the start ``collect`` would give slot i, and records it; the recording stops at
success, at the step limit or at :meth:`stop`; :meth:`save` writes it with
:func:`hapticsim.demos.write_demonstration`, :meth:`discard` drops it. A saved file is an ordinary
demonstration (arrays as :mod:`hapticsim.dci.loop` records them; the action is the coupling force / F_max of
each step; meta ``operator_style: "human"``, ``input`` the input kind, ``coupling`` the parameters,
``tick_stats`` of the loop), so it replays exactly, trains like any other, and ``collect --seed S`` in the
same folder keeps it (same seed, condition) and numbers on after it.
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hapticsim import _core
from hapticsim.dci.device import SimulatedPandaDevice
from hapticsim.dci.loop import ARRAY_KEYS, _to_arrays, append_observation, loop_params, warn_if_realtime_refused
from hapticsim.demos.format import write_demonstration
from hapticsim.envs.config import EnvConfig
from hapticsim.envs.pipe_insertion import PipeInsertionEnv, info_from_step
from hapticsim.envs.start_states import normalize_condition
from hapticsim.viewer.frames import ViewFrame, field, frame_from_state, tick_stats_dict

PRACTICE_SEED_OFFSET = 100000
STATS_EVERY_STEPS = 10  # the published frame's tick statistics are refreshed every 10 steps (0.2 s)
_SLOT = re.compile(r"^demo_(\d+)\.hsdemo$")


@dataclass(frozen=True)
class CouplingParams:
    """Virtual coupling between the operator's target and the handle (module docstring)."""

    stiffness_n_per_m: float = 2500.0
    damping_n_s_per_m: float = 0.0
    hold_s: float = 0.05
    fade_s: float = 0.025

    def __post_init__(self) -> None:
        for name in ("stiffness_n_per_m", "damping_n_s_per_m", "hold_s", "fade_s"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
                    or value < 0:
                raise ValueError(f"{name}: expected a finite number >= 0, got {value!r}")
        if self.stiffness_n_per_m <= 0:
            raise ValueError(f"stiffness_n_per_m: must be > 0, got {self.stiffness_n_per_m!r}")

    def lease_gain(self, age_s: float) -> float:
        """g(age): 1 up to hold_s, linear to 0 at hold_s + fade_s, 0 after (and for no input at all)."""
        if not math.isfinite(age_s) or age_s < 0:
            return 0.0
        if age_s <= self.hold_s:
            return 1.0
        if self.fade_s <= 0 or age_s >= self.hold_s + self.fade_s:
            return 0.0
        return 1.0 - (age_s - self.hold_s) / self.fade_s

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def coupling_force(target_m: np.ndarray, handle_m: np.ndarray, handle_velocity_m_per_s: np.ndarray,
                   params: CouplingParams, max_force_n: float, gain: float = 1.0) -> np.ndarray:
    """F = gain * sat(K (target - handle) - B v) (N, world), each axis within +-max_force_n."""
    f = params.stiffness_n_per_m * (np.asarray(target_m, dtype=np.float64) - np.asarray(handle_m, dtype=np.float64))
    f = f - params.damping_n_s_per_m * np.asarray(handle_velocity_m_per_s, dtype=np.float64)
    return np.clip(f, -max_force_n, max_force_n) * float(gain)


def next_slot(out_dir: str | os.PathLike[str]) -> int:
    """One past the highest ``demo_NNN.hsdemo`` index in `out_dir` (0 for none)."""
    d = Path(out_dir)
    indices = [int(m.group(1)) for p in d.glob("demo_*.hsdemo") if (m := _SLOT.match(p.name))] if d.is_dir() else []
    return max(indices) + 1 if indices else 0


@dataclass(frozen=True)
class SessionStatus:
    """What the page shows besides the scene."""

    episode_seed: int
    recording: bool
    pending_steps: int | None   # a finished recording waiting for Save/Discard (its steps), else None
    saved: int
    last_saved: str | None
    success: bool
    done: bool
    coupling_force_n: np.ndarray
    input_age_s: float
    steps_per_s: float


class TeleopSession:
    """One operator's session: episodes, the virtual coupling, the loop and the recorder (module docstring)."""

    def __init__(self, config: EnvConfig | None = None, condition: str | int | None = None,
                 out_dir: str | os.PathLike[str] = "demos", seed: int = 0,
                 coupling: CouplingParams | None = None, loop: _core.HapticLoopParams | None = None,
                 realtime: bool = False, input_kind: str = "browser-gizmo",
                 clock: Callable[[], float] = time.monotonic, with_rays: bool = False,
                 realtime_priority: int | None = None) -> None:
        base = config if config is not None else EnvConfig()
        if condition is not None:
            base = dataclasses.replace(base, condition=normalize_condition(condition))
        self.config = dataclasses.replace(base, obs_mode="force", distance_obs="scalar")
        self.env = PipeInsertionEnv(config=self.config)
        self.coupling = coupling if coupling is not None else CouplingParams()
        self.realtime = bool(realtime)
        self.loop = _core.HapticLoop(self.env.task, loop_params(realtime=self.realtime, params=loop,
                                                                realtime_priority=realtime_priority))
        self._scheduling_checked = False
        self.device = SimulatedPandaDevice(self.env)
        self.out_dir = Path(out_dir)
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ValueError(f"seed: expected a non-negative integer, got {seed!r}")
        self.seed = int(seed)
        self.input_kind = str(input_kind)
        self.clock = clock
        self.with_rays = bool(with_rays)
        self.max_force_n = float(self.config.max_action_force_n)
        self.step_period_s = float(self.config.decision_period_ticks * self.config.dt_s)
        self._lock = threading.RLock()       # episode state: held for a whole step
        self._input_lock = threading.Lock()  # target and lease: held for microseconds
        self._frame_lock = threading.Lock()
        self._target = np.zeros(3)
        self._last_input = -math.inf
        self._practice = 0
        self._episode_seed = 0
        self._recording = False
        self._rows: dict[str, list[Any]] | None = None
        self._pending: tuple[dict[str, np.ndarray], dict[str, Any]] | None = None
        self._start: Any = None
        self._saved: list[Path] = []
        self._force = np.zeros(3)
        self._frame: ViewFrame | None = None
        self._device: Any = None  # a BridgeServer answered by this session's loop thread
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self._step_times: list[float] = []
        self.input_to_step_s: deque[float] = deque(maxlen=10000)  # age of the newest target when a step used it
        self.lease_log: deque[tuple[float, float]] = deque(maxlen=5000)  # (step start on clock, lease gain)
        self._fresh_input_at: float | None = None
        self._armed = False
        self._stats: dict[str, Any] | None = None
        self.new_episode()

    # ------------------------------------------------------------------------------------ inputs
    def set_target(self, position_m: Any) -> None:
        """The operator's target for the handle (tip centre, world, m); renews the input lease."""
        p = np.asarray(position_m, dtype=np.float64)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise ValueError(f"position_m: expected a finite (3,) position, got {position_m!r}")
        now = self.clock()
        with self._input_lock:
            self._target = p.copy()
            self._last_input = now
            self._fresh_input_at = now
            self._armed = True

    def keepalive(self) -> None:
        """The input is alive (the operator holds the target where it is): renews the lease."""
        now = self.clock()
        with self._input_lock:
            self._last_input = now

    def release(self) -> None:
        """The input is gone (e.g. the browser disconnected): zero coupling force from the next step."""
        with self._input_lock:
            self._last_input = -math.inf

    @property
    def target_m(self) -> np.ndarray:
        with self._input_lock:
            return np.array(self._target, dtype=np.float64)

    # ---------------------------------------------------------------------------------- episodes
    def _reset(self, seed: int) -> None:
        _, info = self.env.reset(seed=int(seed))
        self._start = info["start"]
        state = self.env._state
        self.loop.reset_stats()
        self._stats = None
        self.device.reset(state, time_s=0.0)
        self._force = np.zeros(3)
        with self._input_lock:
            self._armed = False  # the episode's clock starts with the operator's first target
            self._target = np.asarray(state.position_m, dtype=np.float64).copy()  # no pull at the start
        self._publish(None, None)
        self._episode_seed = int(seed)  # after the frame: a status showing the new seed shows its frame too

    def new_episode(self) -> int:
        """A practice episode from the next start of the condition (not recorded); returns its seed."""
        with self._lock:
            self._recording = False
            self._rows = None
            seed = self.seed + PRACTICE_SEED_OFFSET + self._practice
            self._practice += 1
            self._reset(seed)
            return seed

    def record(self) -> int:
        """Start recording the next slot's episode (from its start); returns the slot index. A finished
        recording not saved yet is discarded."""
        with self._lock:
            slot = next_slot(self.out_dir)
            self._pending = None
            self._reset(self.seed + slot)
            self._recording = True
            self._rows = {k: [] for k in ARRAY_KEYS}
            self._record_observation(False, 0)
            return slot

    def stop(self) -> int | None:
        """Stop the recording (the episode so far becomes the pending demonstration); returns its steps."""
        with self._lock:
            if self._recording:
                self._finish_recording()
            return None if self._pending is None else int(self._pending[1]["length"])

    def save(self) -> Path:
        """Write the pending demonstration to the next free slot of out_dir; returns the file."""
        with self._lock:
            if self._recording:
                self._finish_recording()
            if self._pending is None:
                raise ValueError("save: nothing recorded (press Record, drive, then Save)")
            arrays, meta = self._pending
            slot = next_slot(self.out_dir)
            if slot != meta["demo_index"]:
                raise ValueError(f"save: slot {meta['demo_index']} of {self.out_dir} was taken meanwhile "
                                 f"(next free: {slot}); record again")
            path = write_demonstration(self.out_dir / f"demo_{slot:03d}.hsdemo", arrays, meta)
            self._pending = None
            self._saved.append(path)
            return path

    def discard(self) -> None:
        with self._lock:
            self._recording = False
            self._rows = None
            self._pending = None

    @property
    def saved(self) -> list[Path]:
        return list(self._saved)

    # ------------------------------------------------------------------------------------- steps
    @property
    def waiting_for_input(self) -> bool:
        """True until the episode's first target arrives (the episode does not run before it)."""
        with self._input_lock:
            return not self._armed

    def step(self) -> ViewFrame | None:
        """One decision step with the coupling force of now; None when the episode is over. Before the
        episode's first target (:meth:`set_target`) nothing is stepped and the current frame is returned."""
        with self._lock:
            self._poll_device()
            state = self.env._state
            if state.done:
                return None
            now = self.clock()
            with self._input_lock:
                if not self._armed:
                    return self.frame()
                target = self._target.copy()
                age = now - self._last_input
                fresh = self._fresh_input_at
                self._fresh_input_at = None
            if fresh is not None:
                self.input_to_step_s.append(now - fresh)
            gain = self.coupling.lease_gain(age)
            self.lease_log.append((now, gain))
            force = coupling_force(target, np.asarray(state.position_m), np.asarray(state.velocity_m_per_s),
                                   self.coupling, self.max_force_n, gain)
            action = np.clip(force / self.max_force_n, -1.0, 1.0)
            applied = action * self.max_force_n
            self.device.set_operator_force(applied)
            _, reward, terminated, truncated, info, feedback = self.loop.step(state, action)
            feedback = np.asarray(feedback)
            if not self._scheduling_checked:  # a refused real-time priority is said once per session
                self._scheduling_checked = True
                warn_if_realtime_refused(self.loop.stats, self.loop.params)
            self._force = applied
            self.env._last_info = info_from_step(info, terminated, truncated)
            self.env._last_reward = float(reward)
            if self._recording and self._rows is not None:
                # the simulated Panda (joint torques and IK) only matters for the recording
                torques = self.device.render_step(feedback)
                self.device.track(state, time_s=int(state.steps) * self.step_period_s)
                rows = self._rows
                rows["joint_torques_n_m"].append(torques)
                rows["action"].append(action)
                rows["operator_force_n"].append(applied)
                rows["reward"].append(float(reward))
                rows["success"].append(int(bool(field(info, "success"))))
                rows["feedback_peak_n"].append(float(np.linalg.norm(feedback, axis=1).max()) if len(feedback)
                                               else 0.0)
                self._record_observation(bool(state.last_tick.in_collision), int(state.last_tick.delta_mov))
                if terminated or truncated:
                    self._finish_recording()
            self._step_times.append(time.perf_counter())
            if len(self._step_times) > 100:
                del self._step_times[:-100]
            return self._publish(info, feedback[-1] if len(feedback) else None)

    def _record_observation(self, delta_coll: bool, delta_mov: int) -> None:
        # The same fields and layouts as hapticsim.dci.loop.run_demonstration records.
        assert self._rows is not None
        state = self.env._state
        append_observation(self._rows, self.loop, state, self.device, int(state.steps) * self.step_period_s,
                           delta_coll, delta_mov)

    def _finish_recording(self) -> None:
        rows, self._rows = self._rows, None
        self._recording = False
        if rows is None or not rows["action"]:
            return  # nothing driven: nothing to save
        arrays = _to_arrays(rows)
        stats = tick_stats_dict(self.loop.stats)
        stats["realtime"] = self.realtime
        start = self._start
        meta: dict[str, Any] = {
            "seed": self._episode_seed,
            "condition": self.config.condition,
            "start": {"T_world_outer": np.asarray(start.T_world_outer, dtype=np.float64).tolist(),
                      "inner_tip_position_m": np.asarray(start.inner_tip_position_m, dtype=np.float64).tolist()},
            "operator_style": "human",
            "input": self.input_kind,
            "coupling": self.coupling.to_dict(),
            "env_config": self.config.to_dict(),
            "success": bool(arrays["success"][-1]) if len(arrays["success"]) else False,
            "length": int(len(arrays["action"])),
            "tick_stats": stats,
            "device": self.device.info(),
            "demo_index": self._episode_seed - self.seed,
        }
        self._pending = (arrays, meta)

    def _publish(self, info: Any, feedback: np.ndarray | None) -> ViewFrame:
        state = self.env._state
        steps = int(state.steps)
        if steps % STATS_EVERY_STEPS == 0 or state.done or self._stats is None:
            self._stats = tick_stats_dict(self.loop.stats)  # sorts every tick period: not on every step
        frame = frame_from_state(state, self.loop, time_s=steps * self.step_period_s, info=info,
                                 feedback_n=feedback, applied_force_n=self._force, with_rays=self.with_rays,
                                 target_position_m=self.target_m, tick_stats=self._stats,
                                 label="teleoperation")
        with self._frame_lock:
            self._frame = frame
        return frame

    def frame(self) -> ViewFrame:
        """The newest frame (never blocks on a running step)."""
        with self._frame_lock:
            assert self._frame is not None
            return self._frame

    def status(self) -> SessionStatus:
        with self._input_lock:
            age = self.clock() - self._last_input
        frame = self.frame()
        times = self._step_times[-50:]
        rate = (len(times) - 1) / (times[-1] - times[0]) if len(times) > 1 and times[-1] > times[0] else 0.0
        pending = self._pending
        return SessionStatus(
            episode_seed=self._episode_seed, recording=self._recording,
            pending_steps=None if pending is None else int(pending[1]["length"]), saved=len(self._saved),
            last_saved=self._saved[-1].name if self._saved else None, success=frame.success, done=frame.done,
            coupling_force_n=self._force.copy(), input_age_s=float(age), steps_per_s=float(rate))

    # ------------------------------------------------------------------------------------ thread
    def start(self) -> None:
        """Run the loop in its own thread (real time when the session is realtime)."""
        if self._thread is not None:
            return
        self._stop.clear()
        self._thread = threading.Thread(target=self._run, name="hapticsim-teleop-loop", daemon=True)
        self._thread.start()

    def attach_device(self, device: Any) -> None:
        """Hand `device` (a :class:`~hapticsim.dci.bridge.BridgeServer`) every tick's rendered force (zero
        while idling) for its receive thread's replies; ``device.update(self)`` runs at every decision step
        (and every idle millisecond) to take its input."""
        with self._lock:
            self._device = device
            self.loop.attach_bridge(device.core)

    def detach_device(self, device: Any) -> None:
        with self._lock:
            if self._device is device:
                self._device = None
                self.loop.detach_bridge()

    def _poll_device(self) -> None:
        if self._device is not None:
            self._device.update(self)

    def _idle(self, seconds: float) -> None:
        """Wait without stepping; an attached device is answered meanwhile (zero force)."""
        with self._lock:
            self._poll_device()
            self.loop.idle(seconds)

    def _run(self) -> None:
        priority = int(self.loop.params.realtime_priority)
        if self.realtime and priority > 0 and hasattr(os, "sched_setscheduler"):
            # The whole thread, not only the C++ steps: between two steps it must take the interpreter lock
            # back the moment it is released (see the module docstring). Linux applies this to the calling
            # thread only. A refusal is not an error: the loop's statistics report it and step() warns once.
            try:
                os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
            except OSError:
                pass
        while not self._stop.is_set():
            if self.waiting_for_input:
                self._idle(0.001)  # wait for the first target (the device's first packet arms the episode)
            elif self.step() is None:
                self._idle(0.001 if self.realtime else self.step_period_s)  # the episode is over
            elif not self.realtime:
                time.sleep(0)  # simulated time: let input threads in

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            self._thread = None
        self.env.close()

    def __enter__(self) -> TeleopSession:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()
