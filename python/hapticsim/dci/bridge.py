"""A bridge for physical haptic devices: UDP datagrams with a fixed, versioned, little-endian layout.

A device driver's 1 kHz loop (a Panda under impedance control, a Touch, a Falcon, a Force Dimension
device) sends its handle's state and receives the force to render. The simulation side
(:class:`BridgeServer`, the C++ ``DeviceBridge`` of ``hapticsim/dci/device_bridge.hpp``) answers from its
own receive thread: it blocks on the socket and answers each datagram the moment it arrives with the
force the session's 1 kHz haptic loop rendered on its newest computed tick (the loop hands each tick's
force to the bridge as soon as it is computed), whether the loop is computing a tick, waiting for the
next one or back in Python between two decision steps; between episodes it answers zero force. With
``realtime_priority`` > 0 the receive thread runs at SCHED_FIFO (where the OS refuses: one warning, normal
priority; ``BridgeServer.receiver_scheduling`` says which). The device's handle position is the operator's
target of a :class:`~hapticsim.dci.teleop.TeleopSession` (the virtual coupling pulls the simulated handle
towards it), read at the start of every decision step.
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
    flags        u32  bit 0: the watchdog had tripped before this packet (the coupling force was released;
                      it resumes from the next decision step); bit 1: no episode is being stepped
                      (waiting for the first input, or the episode is over): zero force

Safety on the simulation side (in C++, on the receive thread). A datagram of the wrong size, magic,
version or kind, with a non-finite number, a position beyond ``max_position_m`` from the origin or a speed
above ``max_speed_m_per_s`` is counted (``malformed`` / ``out_of_range``) and dropped. A packet whose seq
is not newer than the last accepted one (duplicate, reordered) or that is older than ``max_age_s`` is
counted as ``stale`` and ignored; the age is the packet's one-way delay in excess of the smallest delay
seen so far (receive time minus send time, each on its own clock, so no clock synchronisation is needed).
One device at a time: while the device (the sender of the accepted packets) is live, packets from another
address are stale; once the watchdog has tripped, a packet from a new address starts a new device session
(a restarted driver may count seq from 1 again). No valid packet for ``watchdog_s`` (10 ms) trips the
watchdog: the session's input is released (zero coupling force from its next decision step). Nothing a
datagram holds can raise in the loop.

Force content: the loop's safe feedback of the newest computed tick (N, world), so the device gets a new
1 kHz force sample in every reply: while an episode is stepped, at most one tick (1 ms) behind the
simulation; in the short gap between two decision steps (the loop's thread in Python, normally well under
a millisecond) the last tick's force is held. A reply is sent the moment its STATE packet is read, not at
the loop's next tick, so the round trip is the two sides' wake-ups and the loopback, not the tick period.
"""

from __future__ import annotations

import logging
import math
import select
import socket
import struct
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from hapticsim import _core

if TYPE_CHECKING:
    from hapticsim.dci.teleop import TeleopSession

logger = logging.getLogger("hapticsim.dci")

MAGIC = b"HSBR"
VERSION = 1
KIND_STATE = 1
KIND_FORCE = 2
STATE = struct.Struct("<4sHHIQ3d3dI")
FORCE = struct.Struct("<4sHHIIQ3dI")
FLAG_WATCHDOG = 1
FLAG_NOT_STEPPING = 2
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


@dataclass(frozen=True)
class BridgeParams:
    """Where the bridge listens and its safety bounds (module docstring); checked by the core."""

    host: str = "127.0.0.1"
    port: int = DEFAULT_PORT
    max_age_s: float = 0.005
    watchdog_s: float = 0.010
    max_position_m: float = 10.0
    max_speed_m_per_s: float = 10.0
    realtime_priority: int = 0  # the receive thread's SCHED_FIFO priority, 1..99; 0 = normal scheduling

    def __post_init__(self) -> None:
        self.to_core()  # ValueError naming the first bad field

    def to_core(self) -> _core.DeviceBridgeParams:
        return _core.DeviceBridgeParams(host=self.host, port=int(self.port), max_age_s=self.max_age_s,
                                        watchdog_s=self.watchdog_s, max_position_m=self.max_position_m,
                                        max_speed_m_per_s=self.max_speed_m_per_s,
                                        realtime_priority=int(self.realtime_priority))


class BridgeServer:
    """The simulation side (module docstring) for a :class:`~hapticsim.dci.teleop.TeleopSession`: binds the
    socket, attaches it to the session (whose loop hands it every tick's force) and starts its receive
    thread, which answers from then on."""

    def __init__(self, session: TeleopSession, params: BridgeParams | None = None) -> None:
        self.session = session
        self.params = params if params is not None else BridgeParams()
        try:
            self.core = _core.DeviceBridge(self.params.to_core())
        except RuntimeError as e:
            raise OSError(str(e)) from None
        self.address = (self.params.host, self.core.port)
        self._seen = 0
        self._trips = 0
        session.attach_device(self)
        self.core.start_receiver()
        scheduling = self.core.receiver_scheduling
        if self.params.realtime_priority > 0 and not scheduling.applied:
            logger.warning("device bridge: receive thread %s; it runs at normal priority", scheduling.refusal)

    @property
    def receiver_scheduling(self) -> _core.RealtimeScheduling:
        """Whether the receive thread runs at SCHED_FIFO ``params.realtime_priority`` (or why not)."""
        return self.core.receiver_scheduling

    @property
    def port(self) -> int:
        return int(self.core.port)

    @property
    def counters(self) -> _core.BridgeCounters:
        return self.core.counters

    @property
    def watchdog_tripped(self) -> bool:
        return bool(self.core.input().watchdog_tripped)

    @property
    def last_trip_delay_s(self) -> float:
        """The silence before the last watchdog trip (s; NaN before any)."""
        silence = float(self.core.input().last_trip_silence_s)
        return silence if self.core.counters.watchdog_trips else math.nan

    @property
    def buttons(self) -> int:
        return int(self.core.input().buttons)

    def update(self, session: TeleopSession) -> None:
        """Called by the session at every decision step (its loop thread): the newest device position becomes
        the target; a tripped watchdog releases the input."""
        state = self.core.input()  # re-evaluates the watchdog
        trips = int(self.core.counters.watchdog_trips)
        if trips != self._trips:  # a new silence: release once (other inputs, e.g. the page, stay usable)
            self._trips = trips
            session.release()
        if not state.watchdog_tripped and state.accepted != self._seen:
            self._seen = int(state.accepted)
            session.set_target(np.asarray(state.position_m))

    def start(self) -> None:
        """Nothing to start: the receive thread runs from construction (kept for symmetry with close)."""

    def close(self) -> None:
        self.session.detach_device(self)
        self.core.close()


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
