"""A simulated device for the bridge: a spring-mass "hand" in its own process, at 1 kHz over UDP.

``python -m hapticsim.dci.bridge_hand --port P --start X Y Z --mouth X Y Z --pad-depth D`` plays a device
whose handle (mass ``mass_kg``) is pulled by a person's arm (a spring-damper, ``arm_stiffness_n_per_m`` /
``arm_damping_n_s_per_m``) towards a goal that moves along an insertion: from the start to a stand-off
``standoff_m`` in front of the mouth on the bore's axis, a pause, then along the axis to ``push_past_m``
beyond the pad; the force the simulation sends back pushes on the handle as a device would render it.
Each tick it calls :meth:`hapticsim.dci.bridge.DeviceClient.exchange` once, exactly as a device SDK's
1 kHz callback would. ``--hold X Y Z`` instead holds the goal at one point (for the watchdog test).
Between ticks it waits for the next slot either in ``select`` on the socket (``--wait select``, the
default: reads each reply the moment the kernel wakes it) or spinning on non-blocking reads (``--wait
spin``: no wake-up latency, one CPU busy), so the benchmark can show how much of the round trip is the
device side's own scheduling. ``--realtime-priority N`` runs the process at SCHED_FIFO N, as a device
driver's 1 kHz loop runs (libfranka's, for one); where the OS refuses, it says so on stderr and in its
report and runs at normal priority.

At the end (``--duration`` s, or SIGTERM/SIGINT) it prints one JSON object: ticks, sent, received, lost,
rtt_us_p50 / p99 / max, the late ticks (> 2 ms after their slot), the final position and whether the
real-time priority took effect.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import sys
import time
from typing import Any

import numpy as np

from hapticsim.dci.bridge import DeviceClient


def goal_at(t: float, start: np.ndarray, mouth: np.ndarray, pad_depth_m: float, standoff_m: float = 0.03,
            push_past_m: float = 0.05, approach_s: float = 1.0, pause_s: float = 0.5, push_s: float = 2.0
            ) -> np.ndarray:
    """The arm's goal at time t (world, m): outer pipe axis along world +x through `mouth`."""
    standoff = mouth + np.array([-standoff_m, 0.0, 0.0])
    deep = mouth + np.array([pad_depth_m + push_past_m, 0.0, 0.0])
    if t < approach_s:
        a = 0.5 - 0.5 * np.cos(np.pi * t / approach_s)
        return np.asarray(start + a * (standoff - start), dtype=np.float64)
    if t < approach_s + pause_s:
        return np.asarray(standoff, dtype=np.float64)
    a = min(1.0, (t - approach_s - pause_s) / push_s)
    return np.asarray(standoff + a * (deep - standoff), dtype=np.float64)


def set_realtime_priority(priority: int) -> str | None:
    """SCHED_FIFO `priority` (1..99) for this process; 0 changes nothing. None when it took effect (or was not
    asked for), else the refusal (the caller runs on at normal priority)."""
    if priority == 0:
        return None
    if not 1 <= priority <= 99:
        raise ValueError(f"realtime_priority: must be in [0, 99] (0 = normal scheduling), got {priority}")
    if not hasattr(os, "sched_setscheduler"):
        return "SCHED_FIFO is not available on this system"
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except OSError as e:
        return f"SCHED_FIFO priority {priority} refused: {e.strerror}"
    return None


def run(args: argparse.Namespace) -> dict[str, Any]:
    refusal = set_realtime_priority(args.realtime_priority)
    if refusal is not None:
        print(f"bridge_hand: {refusal}; running at normal priority", file=sys.stderr, flush=True)
    client = DeviceClient(args.host, args.port)
    start = np.asarray(args.start, dtype=np.float64)
    mouth = np.asarray(args.mouth, dtype=np.float64)
    hold = None if args.hold is None else np.asarray(args.hold, dtype=np.float64)
    x, v = start.copy(), np.zeros(3)
    dt = 0.001
    stop = {"now": False}

    def on_signal(*_: Any) -> None:
        stop["now"] = True

    signal.signal(signal.SIGTERM, on_signal)
    signal.signal(signal.SIGINT, on_signal)
    t0 = time.perf_counter()
    ticks = late = 0
    while not stop["now"] and ticks * dt < args.duration:
        slot = t0 + ticks * dt
        now = time.perf_counter()
        if now < slot:
            if args.wait == "spin":
                while time.perf_counter() < slot:
                    client.read_replies()
            else:
                client.wait(slot - now)  # reads each reply as it arrives: exact round trips
        elif now - slot > 0.002:
            late += 1
        goal = hold if hold is not None else goal_at(ticks * dt, start, mouth, args.pad_depth)
        force = client.exchange(x, v, buttons=1)
        a = (args.arm_stiffness * (goal - x) - args.arm_damping * v + force) / args.mass
        v = v + a * dt
        x = x + v * dt
        ticks += 1
    time.sleep(0.01)
    client.read_replies()
    rtt = np.asarray(client.rtt_s) * 1e6
    client.close()
    return {"ticks": ticks, "sent": client.sent, "received": client.received, "lost": client.sent - client.received,
            "rtt_us_p50": float(np.percentile(rtt, 50)) if len(rtt) else None,
            "rtt_us_p99": float(np.percentile(rtt, 99)) if len(rtt) else None,
            "rtt_us_max": float(rtt.max()) if len(rtt) else None, "late_ticks": late,
            "final_position_m": x.tolist(), "wait": args.wait, "realtime_priority": args.realtime_priority,
            "realtime_priority_applied": args.realtime_priority > 0 and refusal is None}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m hapticsim.dci.bridge_hand", description=__doc__)
    p.add_argument("--host", default="127.0.0.1")
    p.add_argument("--port", type=int, required=True)
    p.add_argument("--start", type=float, nargs=3, required=True, help="handle start (m, world)")
    p.add_argument("--mouth", type=float, nargs=3, default=[0.0, 0.0, 0.0], help="outer pipe's mouth (m, world)")
    p.add_argument("--pad-depth", type=float, default=0.5, help="pad depth behind the mouth (m)")
    p.add_argument("--hold", type=float, nargs=3, default=None, help="hold the goal here instead (m, world)")
    p.add_argument("--duration", type=float, default=6.0, help="seconds to run (default 6)")
    p.add_argument("--wait", choices=("select", "spin"), default="select",
                   help="between ticks: block in select (default) or spin on non-blocking reads")
    p.add_argument("--realtime-priority", type=int, default=0,
                   help="run at SCHED_FIFO with this priority, 1-99, as a device driver's loop does (default 0: "
                        "normal scheduling)")
    p.add_argument("--mass", type=float, default=1.0, help="handle mass (kg)")
    p.add_argument("--arm-stiffness", type=float, default=400.0, help="arm spring (N/m)")
    p.add_argument("--arm-damping", type=float, default=40.0, help="arm damping (N s/m)")
    print(json.dumps(run(p.parse_args(argv))), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
