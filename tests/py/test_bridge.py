"""The device bridge: packet layout, the simulation side's safety rules, and a 1 kHz device in its own process."""

from __future__ import annotations

import json
import math
import os
import shutil
import signal
import socket
import struct
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
from live_fixtures import wait_for

from hapticsim.dci.bridge import (
    FORCE,
    STATE,
    BridgeParams,
    BridgeServer,
    DeviceClient,
    pack_force,
    pack_state,
    unpack_force,
    unpack_state,
)
from hapticsim.dci.teleop import TeleopSession
from hapticsim.viewer.commands import TELEOP_REALTIME_PRIORITY


def test_layout_is_fixed_little_endian_and_versioned() -> None:
    assert STATE.size == 72 and FORCE.size == 52
    data = pack_state(7, 123456789, [0.1, -0.2, 0.3], [1.0, 2.0, 3.0], buttons=5)
    assert data[:8] == b"HSBR\x01\x00\x01\x00" and data[8:12] == (7).to_bytes(4, "little")
    assert struct.unpack_from("<d", data, 20)[0] == 0.1
    s = unpack_state(data)
    assert (s.seq, s.send_time_ns, s.buttons) == (7, 123456789, 5)
    np.testing.assert_array_equal(s.position_m, [0.1, -0.2, 0.3])
    r = unpack_force(pack_force(1, 7, 123456789, [4.0, 5.0, 6.0], flags=1))
    assert (r.echo_seq, r.echo_time_ns, r.flags) == (7, 123456789, 1) and list(r.force_n) == [4.0, 5.0, 6.0]
    with pytest.raises(ValueError, match="72"):
        unpack_state(data[:-1])
    with pytest.raises(ValueError, match="version"):
        unpack_state(data[:4] + b"\x02\x00" + data[6:])


@pytest.fixture()
def bridge(tmp_path):  # type: ignore[no-untyped-def]
    # As `hapticsim-train teleop --device-port` runs it: real-time scheduling where the OS allows it.
    session = TeleopSession(condition="fixed", out_dir=tmp_path, realtime=True, input_kind="device-bridge",
                            realtime_priority=TELEOP_REALTIME_PRIORITY)
    server = BridgeServer(session, BridgeParams(port=0, realtime_priority=TELEOP_REALTIME_PRIORITY))
    session.start()
    server.start()
    try:
        yield session, server
    finally:
        server.close()
        session.close()


def test_bad_packets_are_counted_and_dropped_and_never_stop_the_bridge(bridge) -> None:
    session, server = bridge
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.settimeout(1.0)
    addr = ("127.0.0.1", server.port)
    tip = session.frame().tip_position_m
    t = time.monotonic_ns()
    bad = [b"", b"x" * 71, b"x" * 72, pack_state(1, t, tip, [0, 0, 0])[:4] + b"\x09\x00" + bytes(66),
           pack_state(2, t, [math.nan, 0, 0], [0, 0, 0]), pack_state(3, t, tip, [0, math.inf, 0])]
    for data in bad:
        sock.sendto(data, addr)
    for data in (pack_state(4, t, [50.0, 0, 0], [0, 0, 0]), pack_state(5, t, tip, [20.0, 0, 0])):
        sock.sendto(data, addr)
    wait_for(lambda: server.counters.received == 8, what="8 datagrams")
    assert server.counters.malformed == 6 and server.counters.out_of_range == 2 and server.counters.accepted == 0
    sock.sendto(pack_state(10, time.monotonic_ns(), tip, [0, 0, 0]), addr)
    reply = unpack_force(sock.recv(100))
    assert reply.echo_seq == 10 and server.counters.accepted == 1
    sock.sendto(pack_state(10, time.monotonic_ns(), tip, [0, 0, 0]), addr)  # duplicate
    sock.sendto(pack_state(9, time.monotonic_ns(), tip, [0, 0, 0]), addr)  # reordered
    sock.sendto(pack_state(11, time.monotonic_ns() - 50_000_000, tip, [0, 0, 0]), addr)  # 50 ms old
    wait_for(lambda: server.counters.stale == 3, what="3 stale packets")
    assert server.counters.accepted == 1
    sock.sendto(pack_state(12, time.monotonic_ns(), tip, [0, 0, 0]), addr)
    assert unpack_force(sock.recv(100)).echo_seq == 12
    sock.close()


def _hand(port: int, *extra: str) -> subprocess.Popen[str]:
    env = dict(os.environ)
    return subprocess.Popen([sys.executable, "-m", "hapticsim.dci.bridge_hand", "--port", str(port), *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)


def test_a_spring_mass_hand_in_another_process_inserts_the_pipe_through_the_bridge(bridge) -> None:
    session, server = bridge
    start = session.frame().tip_position_m
    session.record()
    # A device driver's loop runs real-time too (where allowed; the hand falls back to normal priority).
    proc = _hand(server.port, "--start", *map(str, start), "--duration", "6", "--realtime-priority",
                 str(TELEOP_REALTIME_PRIORITY))
    try:
        wait_for(lambda: session.frame().success, timeout_s=20.0, what="success through the bridge")
    finally:
        out, err = proc.communicate(timeout=30)
    report = json.loads(out.strip().splitlines()[-1])
    assert report["sent"] >= 3000 and report["received"] >= 0.95 * report["sent"], report
    assert report["rtt_us_p50"] < 5000, report  # loopback; measured under load, see benchmarks/bench_teleop.py
    c = server.counters
    assert c.replies == c.accepted and c.answer_samples == c.replies  # each datagram answered, and timed
    assert c.median_answer_us <= c.p99_answer_us <= c.max_answer_us
    path = session.save()
    from hapticsim.demos import read_demonstration

    demo = read_demonstration(path)
    assert demo.success and demo.meta["input"] == "device-bridge"
    np.testing.assert_array_equal(demo.replay("force"), demo.observations("force", include_final=True))
    assert server.counters.malformed == server.counters.out_of_range == 0


def test_killing_the_device_trips_the_watchdog_and_the_coupling_force_goes_to_zero(bridge) -> None:
    session, server = bridge
    start = session.frame().tip_position_m
    goal = start + np.array([0.0, 0.0, 0.08])
    proc = _hand(server.port, "--start", *map(str, start), "--hold", *map(str, goal), "--duration", "30")
    try:
        wait_for(lambda: np.linalg.norm(session.status().coupling_force_n) > 1.0, what="a coupling force")
        assert not server.watchdog_tripped
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
        killed = time.monotonic()
        wait_for(lambda: server.watchdog_tripped, timeout_s=1.0, what="the watchdog")
        tripped = time.monotonic()
        assert server.last_trip_delay_s >= server.params.watchdog_s
        assert server.last_trip_delay_s < server.params.watchdog_s + 0.05  # polling slack, under load
        wait_for(lambda: np.linalg.norm(session.status().coupling_force_n) == 0.0, timeout_s=1.0,
                 what="zero coupling force")
        zero = time.monotonic()
        assert zero - tripped < 0.1 and tripped - killed < 0.1
        tip = session.frame().tip_position_m.copy()
        time.sleep(0.3)  # no force: the handle's own damping stops it
        assert np.linalg.norm(session.frame().tip_position_m - tip) < 0.02
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_replies_carry_the_current_ticks_force_and_come_while_the_loop_is_mid_step(tmp_path) -> None:
    """The loop's thread answers every datagram while it steps, with the newest tick's force: a device
    pressing the pipe onto the rim gets forces that change within one 20 ms decision step."""
    session = TeleopSession(condition="fixed", out_dir=tmp_path, realtime=True, input_kind="device-bridge")
    # Generous age and watchdog: on a loaded machine no datagram of this test is dropped as stale.
    server = BridgeServer(session, BridgeParams(port=0, max_age_s=1.0, watchdog_s=1.0))
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.settimeout(2.0)
    try:
        start = session.frame().tip_position_m
        target = start + np.array([0.25, 0.0, 0.0])  # 50 mm off the axis: pushed onto the outer pipe's rim
        session.start()
        replies = []
        seq = 0
        t_end = time.monotonic() + 2.0
        while time.monotonic() < t_end:
            seq += 1
            sock.sendto(pack_state(seq, time.monotonic_ns(), target, [0, 0, 0]), ("127.0.0.1", server.port))
            replies.append((time.monotonic(), unpack_force(sock.recv(100))))
            time.sleep(0.001)
        assert server.counters.accepted == seq and server.counters.replies == seq
        stepping = [(t, r) for t, r in replies if not r.flags & 2]  # FLAG_NOT_STEPPING off: mid-episode
        assert len(stepping) > 100
        assert all(r.echo_seq == i + 1 for i, (_, r) in enumerate(replies))
        # Within some 20 ms window the replied force takes several distinct values: per tick, not per step.
        forces = [tuple(np.round(r.force_n, 9)) for _, r in stepping]
        distinct = max(len(set(forces[i:i + 10])) for i in range(0, len(forces) - 10))
        assert distinct >= 3, forces[:50]
        assert any(np.linalg.norm(r.force_n) > 0 for _, r in stepping)
    finally:
        sock.close()
        server.close()
        session.close()


def test_device_client_renders_zero_when_the_simulation_stops_answering() -> None:
    silent = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    silent.bind(("127.0.0.1", 0))
    client = DeviceClient("127.0.0.1", silent.getsockname()[1], watchdog_s=0.01)
    try:
        assert list(client.exchange([0, 0, 0], [0, 0, 0])) == [0.0, 0.0, 0.0]  # nothing heard yet
        state, addr = silent.recvfrom(100)
        silent.sendto(pack_force(1, unpack_state(state).seq, unpack_state(state).send_time_ns, [1.0, 2.0, 3.0]),
                      addr)
        time.sleep(0.002)
        f = client.exchange([0, 0, 0], [0, 0, 0])
        assert list(f) == [1.0, 2.0, 3.0] and len(client.rtt_s) == 1
        time.sleep(0.02)
        assert list(client.exchange([0, 0, 0], [0, 0, 0])) == [0.0, 0.0, 0.0]  # no reply for 10 ms
    finally:
        client.close()
        silent.close()


def _realtime_allowed() -> bool:
    """Whether this process may use SCHED_FIFO (probed on a scratch thread: Linux applies it per thread)."""
    result: list[bool] = []

    def probe() -> None:
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(1))
            result.append(True)
        except OSError:
            result.append(False)

    t = threading.Thread(target=probe)
    t.start()
    t.join()
    return result[0]


_REALTIME_SCRIPT = """
import json, logging, os, time
from hapticsim.dci.bridge import BridgeParams, BridgeServer
from hapticsim.dci.teleop import TeleopSession
records = []
class Keep(logging.Handler):
    def emit(self, record):
        records.append(record.getMessage())
logging.getLogger("hapticsim.dci").addHandler(Keep())
session = TeleopSession(condition="fixed", out_dir={out!r}, realtime=True, realtime_priority=20)
server = BridgeServer(session, BridgeParams(port=0, realtime_priority=21))
session.set_target(session.frame().tip_position_m)
for _ in range(3):
    session.step()
stats = session.loop.stats
session.new_episode()  # waits for its first target: the thread idles, outside any C++ step
session.start()  # the session's own loop thread: real-time for its whole life, not only inside steps
time.sleep(0.2)
thread_fifo = os.sched_getscheduler(session._thread.native_id) == os.SCHED_FIFO
print(json.dumps({{"loop": stats.realtime_priority_applied, "loop_refusal": stats.realtime_priority_refusal,
                  "ticks": stats.ticks, "receiver": server.receiver_scheduling.applied,
                  "receiver_refusal": server.receiver_scheduling.refusal, "thread_fifo": thread_fifo,
                  "warnings": records}}))
server.close()
session.close()
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="SCHED_FIFO and setpriv are Linux")
def test_realtime_priority_takes_effect_or_is_refused_with_one_warning_each(tmp_path) -> None:
    # Where allowed (this process), both threads run at SCHED_FIFO and nothing is logged.
    script = _REALTIME_SCRIPT.format(out=str(tmp_path))
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120, check=True)
    report = json.loads(out.stdout.strip().splitlines()[-1])
    allowed = _realtime_allowed()
    assert report["ticks"] == 3 * 20
    assert report["loop"] is allowed and report["receiver"] is allowed and report["thread_fifo"] is allowed, report
    assert (report["loop_refusal"] == "" and report["receiver_refusal"] == "") is allowed, report
    if allowed:
        assert report["warnings"] == [], report
    # Without CAP_SYS_NICE and with RLIMIT_RTPRIO 0 the OS refuses: one warning from each, and the loop runs.
    if shutil.which("setpriv") is None or shutil.which("prlimit") is None:
        pytest.skip("setpriv/prlimit (util-linux) not installed: the refusal is tested in C++ only")
    out = subprocess.run(["prlimit", "--rtprio=0", "setpriv", "--bounding-set", "-sys_nice", sys.executable, "-c",
                          script], capture_output=True, text=True, timeout=120, check=True)
    report = json.loads(out.stdout.strip().splitlines()[-1])
    assert report["ticks"] == 3 * 20 and report["loop"] is False and report["receiver"] is False, report
    assert report["thread_fifo"] is False, report
    assert "SCHED_FIFO priority 20 refused" in report["loop_refusal"], report
    assert "SCHED_FIFO priority 21 refused" in report["receiver_refusal"], report
    warnings = report["warnings"]
    assert len(warnings) == 2, warnings  # once each, not once per step
    assert any(w.startswith("device bridge: receive thread SCHED_FIFO priority 21 refused") for w in warnings)
    assert any(w.startswith("haptic loop: SCHED_FIFO priority 20 refused") for w in warnings)


def test_a_bad_realtime_priority_is_rejected_naming_the_field(tmp_path) -> None:
    with pytest.raises(ValueError, match="realtime_priority"):
        BridgeParams(port=0, realtime_priority=100)
    with pytest.raises(ValueError, match="realtime_priority"):
        TeleopSession(condition="fixed", out_dir=tmp_path, realtime=True, realtime_priority=-1)
