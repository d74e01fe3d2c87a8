"""A bridge for physical haptic devices: UDP datagrams with a fixed, versioned, little-endian layout.

A device driver's 1 kHz loop (a Panda under impedance control, a Touch, a Falcon, a Force Dimension
device) sends its handle's state and receives the force to render. The simulation side
(:class:`BridgeServer`) turns each valid state into the target of a :class:`~hapticsim.dci.teleop.TeleopSession`
(the device's handle position is the operator's target; the virtual coupling pulls the simulated handle
towards it) and answers every valid datagram at once with the newest rendered force.
:class:`DeviceClient` is the reference device side: call :meth:`DeviceClient.exchange` once per tick of
the device SDK's loop.

Layout, version 1 (``struct`` format strings, ``<`` = little-endian, no padding):

``STATE`` device -> simulation, 72 bytes, ``<4sHHIQ3d3dI``::

    magic        4s   b"HSBR"
    version      u16  1
    kind         u16  1 (STATE)
    seq          u32  the device's packet counter, +1 per packet (wraps at 2**32)
    send_time_ns u64  the device's monotonic clock at sending (echoed back; any epoch)
    position_m   3 f64  handle position, simulation world frame (m)
    velocity     3 f64  handle velocity (m/s)
    buttons      u32  button bits (bit 0: the operator's dead-man / grip button, 1 = engaged)

``FORCE`` simulation -> device, 52 bytes, ``<4sHHIIQ3dI``::

    magic, version, kind = 2 (FORCE)
    seq          u32  the simulation's reply counter
    echo_seq     u32  seq of the STATE packet this answers
    echo_time_ns u64  its send_time_ns (so the device measures the round trip on its own clock)
    force_n      3 f64  force to render on the device's handle (N, world): the loop's safe feedback
    flags        u32  bit 0: zero force by the watchdog; bit 1: no episode running

Safety on the simulation side. A datagram of the wrong size, magic, version or kind, with a non-finite
number, a position beyond ``max_position_m`` from the origin or a speed above ``max_speed_m_per_s`` is
counted (``malformed`` / ``out_of_range``) and dropped. A packet whose seq is not newer than the last
accepted one (duplicate, reordered) or that is older than ``max_age_s`` is counted as ``stale`` and
ignored; the age is the packet's one-way delay in excess of the smallest delay seen so far (receive time
minus send time, each on its own clock, so no clock synchronisation is needed). No valid packet for
``watchdog_s`` (10 ms) releases the session's input (zero coupling force from its next decision step) and
marks replies with the watchdog flag; nothing a datagram holds can raise in the receiving thread.

Force content. The haptic loop computes a decision step (20 ticks of 1 ms) at a time; the bridge plays
that step's per-tick feedback out at the tick rate over the following step, so the device receives a new
1 kHz force sample in every reply, one decision step behind the simulation.
"""

from __future__ import annotations

import math
import select
import socket
import struct
import threading
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

MAGIC = b"HSBR"
VERSION = 1
KIND_STATE = 1
KIND_FORCE = 2
STATE = struct.Struct("<4sHHIQ3d3dI")
FORCE = struct.Struct("<4sHHIIQ3dI")
FLAG_WATCHDOG = 1
FLAG_NO_EPISODE = 2
DEFAULT_PORT = 47810
assert STATE.size == 72 and FORCE.size == 52


@dataclass(frozen=True)
class DeviceState:
    seq: int
    send_time_ns: int
    position_m: np.ndarray
    velocity_m_per_s: np.ndarray
    buttons: int


@dataclass(frozen=True)
class ForceReply:
    seq: int
    echo_seq: int
    echo_time_ns: int
    force_n: np.ndarray
    flags: int


def pack_state(seq: int, send_time_ns: int, position_m: Any, velocity_m_per_s: Any, buttons: int = 1) -> bytes:
    p = [float(x) for x in np.asarray(position_m, dtype=np.float64).reshape(3)]
    v = [float(x) for x in np.asarray(velocity_m_per_s, dtype=np.float64).reshape(3)]
    return STATE.pack(MAGIC, VERSION, KIND_STATE, seq & 0xFFFFFFFF, send_time_ns & 0xFFFFFFFFFFFFFFFF, *p, *v,
                      buttons & 0xFFFFFFFF)


def unpack_state(data: bytes) -> DeviceState:
    """The STATE datagram `data`, or ValueError (wrong size, magic, version or kind)."""
    if len(data) != STATE.size:
        raise ValueError(f"state packet: {len(data)} bytes, expected {STATE.size}")
    magic, version, kind, seq, t, px, py, pz, vx, vy, vz, buttons = STATE.unpack(data)
    if magic != MAGIC or version != VERSION or kind != KIND_STATE:
        raise ValueError(f"state packet: magic {magic!r}, version {version}, kind {kind} (expected {MAGIC!r}, "
                         f"{VERSION}, {KIND_STATE})")
    return DeviceState(seq, t, np.array([px, py, pz]), np.array([vx, vy, vz]), buttons)


def pack_force(seq: int, echo_seq: int, echo_time_ns: int, force_n: Any, flags: int = 0) -> bytes:
    f = [float(x) for x in np.asarray(force_n, dtype=np.float64).reshape(3)]
    return FORCE.pack(MAGIC, VERSION, KIND_FORCE, seq & 0xFFFFFFFF, echo_seq & 0xFFFFFFFF,
                      echo_time_ns & 0xFFFFFFFFFFFFFFFF, *f, flags & 0xFFFFFFFF)


def unpack_force(data: bytes) -> ForceReply:
    if len(data) != FORCE.size:
        raise ValueError(f"force packet: {len(data)} bytes, expected {FORCE.size}")
    magic, version, kind, seq, echo_seq, echo_t, fx, fy, fz, flags = FORCE.unpack(data)
    if magic != MAGIC or version != VERSION or kind != KIND_FORCE:
        raise ValueError(f"force packet: magic {magic!r}, version {version}, kind {kind}")
    return ForceReply(seq, echo_seq, echo_t, np.array([fx, fy, fz]), flags)


@dataclass
class BridgeCounters:
    received: int = 0
    accepted: int = 0
    malformed: int = 0
    out_of_range: int = 0
    stale: int = 0
    replies: int = 0
    watchdog_trips: int = 0

    def to_dict(self) -> dict[str, int]:
        return dict(self.__dict__)


@dataclass
class BridgeParams:
    host: str = "127.0.0.1"
    port: int = DEFAULT_PORT
    max_age_s: float = 0.005
    watchdog_s: float = 0.010
    max_position_m: float = 10.0
    max_speed_m_per_s: float = 10.0

    def __post_init__(self) -> None:
        for name in ("max_age_s", "watchdog_s", "max_position_m", "max_speed_m_per_s"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name}: expected a finite number > 0, got {value!r}")


class BridgeServer:
    """The simulation side (module docstring) for a session with ``set_target``, ``release``, ``frame``,
    ``config`` and ``feedback_ticks()`` (a :class:`~hapticsim.dci.teleop.TeleopSession`)."""

    def __init__(self, session: Any, params: BridgeParams | None = None) -> None:
        self.session = session
        self.params = params if params is not None else BridgeParams()
        self.counters = BridgeCounters()
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind((self.params.host, int(self.params.port)))
        self.sock.settimeout(0.001)
        self.address = self.sock.getsockname()
        self._last_seq: int | None = None
        self._min_delay_ns: int | None = None
        self._last_valid = -math.inf
        self._watchdog_tripped = True
        self._reply_seq = 0
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.buttons = 0
        self.last_trip_delay_s = math.nan  # silence before the last watchdog trip (s): watchdog_s + polling

    @property
    def port(self) -> int:
        return int(self.address[1])

    def _check(self, data: bytes, now_ns: int) -> DeviceState | None:
        c = self.counters
        try:
            state = unpack_state(data)
        except (ValueError, struct.error):
            c.malformed += 1
            return None
        p, v = state.position_m, state.velocity_m_per_s
        if not (np.all(np.isfinite(p)) and np.all(np.isfinite(v))):
            c.malformed += 1
            return None
        if float(np.linalg.norm(p)) > self.params.max_position_m or \
                float(np.linalg.norm(v)) > self.params.max_speed_m_per_s:
            c.out_of_range += 1
            return None
        if self._last_seq is not None:
            ahead = (state.seq - self._last_seq) & 0xFFFFFFFF
            if ahead == 0 or ahead >= 0x80000000:  # a duplicate or an older packet (seq wraps at 2**32)
                c.stale += 1
                return None
        delay = now_ns - int(state.send_time_ns)
        if self._min_delay_ns is None or delay < self._min_delay_ns:
            self._min_delay_ns = delay
        if (delay - self._min_delay_ns) * 1e-9 > self.params.max_age_s:
            c.stale += 1
            return None
        return state

    def _force(self) -> np.ndarray:
        """The tick of the newest step's feedback due now (the step's ticks played out at dt_s each)."""
        ticks, ended = self.session.feedback_ticks()
        if len(ticks) == 0:
            return np.zeros(3)
        k = int((time.monotonic() - ended) / self.session.config.dt_s)
        return np.asarray(ticks[min(max(k, 0), len(ticks) - 1)], dtype=np.float64)

    def poll(self) -> None:
        """Receive what is waiting (up to ~1 ms), answer valid packets, run the watchdog."""
        try:
            data, addr = self.sock.recvfrom(2048)
        except TimeoutError:
            data, addr = b"", None
        except OSError:
            data, addr = b"", None
        now = time.monotonic()
        if addr is not None:
            self.counters.received += 1
            state = self._check(data, time.monotonic_ns())
            if state is not None:
                self.counters.accepted += 1
                self._last_seq = state.seq
                self._last_valid = now
                self._watchdog_tripped = False
                self.buttons = state.buttons
                self.session.set_target(state.position_m)
                frame = self.session.frame()
                flags = FLAG_NO_EPISODE if frame.done else 0
                self._reply_seq += 1
                try:
                    self.sock.sendto(pack_force(self._reply_seq, state.seq, state.send_time_ns, self._force(), flags),
                                     addr)
                    self.counters.replies += 1
                except OSError:
                    pass
        if not self._watchdog_tripped and now - self._last_valid > self.params.watchdog_s:
            self._watchdog_tripped = True
            self.counters.watchdog_trips += 1
            self.last_trip_delay_s = now - self._last_valid
            self.session.release()

    @property
    def watchdog_tripped(self) -> bool:
        return self._watchdog_tripped

    def _run(self) -> None:
        while not self._stop.is_set():
            try:
                self.poll()
            except Exception:  # noqa: BLE001 - never let a datagram end the bridge; counted as malformed
                self.counters.malformed += 1

    def start(self) -> None:
        self._thread = threading.Thread(target=self._run, name="hapticsim-bridge", daemon=True)
        self._thread.start()

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        self.sock.close()


class DeviceClient:
    """The reference device side: one :meth:`exchange` per tick of the device's own loop.

    ``exchange`` sends the handle's state, reads every reply that has arrived (non-blocking) and returns the
    force to render: the newest reply's, or zero when the newest reply is older than ``watchdog_s`` (the
    device-side watchdog: a simulation that stops answering renders nothing). Round trips (s) of the
    answered packets are kept in ``rtt_s`` (taken when a reply is read: call :meth:`wait` between ticks to
    read them as they arrive)."""

    def __init__(self, host: str = "127.0.0.1", port: int = DEFAULT_PORT, watchdog_s: float = 0.010) -> None:
        self.address = (host, int(port))
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setblocking(False)
        self.watchdog_s = float(watchdog_s)
        self.seq = 0
        self.sent = 0
        self.received = 0
        self.rtt_s: list[float] = []
        self.force_n = np.zeros(3)
        self.flags = 0
        self._last_reply = -math.inf

    def exchange(self, position_m: Any, velocity_m_per_s: Any, buttons: int = 1) -> np.ndarray:
        self.seq = (self.seq + 1) & 0xFFFFFFFF
        self.sock.sendto(pack_state(self.seq, time.monotonic_ns(), position_m, velocity_m_per_s, buttons),
                         self.address)
        self.sent += 1
        self.read_replies()
        if time.monotonic() - self._last_reply > self.watchdog_s:
            return np.zeros(3)
        return np.array(self.force_n, dtype=np.float64)

    def wait(self, timeout_s: float) -> None:
        """Sleep up to `timeout_s`, reading each reply the moment it arrives (so its round trip is exact).
        For a client that owns its loop; a device SDK's callback just calls :meth:`exchange`."""
        deadline = time.perf_counter() + max(0.0, float(timeout_s))
        while True:
            remaining = deadline - time.perf_counter()
            if remaining <= 0:
                return
            ready, _, _ = select.select([self.sock], [], [], remaining)
            if ready:
                self.read_replies()

    def read_replies(self) -> None:
        while True:
            try:
                data = self.sock.recv(2048)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:
                return
            try:
                reply = unpack_force(data)
            except ValueError:
                continue
            now_ns = time.monotonic_ns()
            self.received += 1
            self.rtt_s.append((now_ns - reply.echo_time_ns) * 1e-9)
            self.force_n = reply.force_n
            self.flags = reply.flags
            self._last_reply = time.monotonic()

    def close(self) -> None:
        self.sock.close()
