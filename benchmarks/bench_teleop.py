"""Teleoperation benchmark: input-to-handle latency, viewer rate, haptic tick timing with a browser
connected, and the device bridge's round trip. The last line is one JSON object.

One real-time :class:`~hapticsim.dci.teleop.TeleopSession` (condition fixed) with the teleoperation page
served on 127.0.0.1 and Debian's headless Chromium connected to it, in three phases:

1. input: a thread moves the target every 50 ms (viser's client sends gizmo drags at most every 50 ms) for
   ``--input-s`` seconds; ``teleop_input_to_handle_ms_p99`` is the 99th percentile of the time from
   ``set_target`` to the first haptic tick that pushes the handle towards it (the start of the decision
   step that uses it, plus one 1 ms tick). The browser's own delay before the server receives a drag (its
   50 ms throttle and the websocket) is not in it.
2. bridge: a spring-mass hand in its own process (:mod:`hapticsim.dci.bridge_hand`, the reference Python
   device client) drives an insertion at 1 kHz through the UDP bridge on loopback;
   ``device_bridge_rtt_us_p50`` / ``_p99`` are its round trips (device clock, send to reply read), with the
   client waiting between ticks in ``select`` as a device loop would. The split: ``device_bridge_answer_us_*``
   is the simulation side's share (the datagram's arrival at the socket, the kernel's time stamp, to its
   reply being sent, measured by the C++ bridge); a second hand (``--wait spin``, busy-polling its socket,
   ``_spin_client``) shows how much of the rest is the Python client's own wake-up and scheduling.
3. throughout: ``viewer_updates_per_s`` is the page's scene redraws per second (server side, each batched
   by viser into its ~60 Hz messages); ``haptic_tick_compute_us_p99_with_viewer`` is the 99th percentile of
   the loop's tick compute (its histogram, 1 us resolution; ``_max`` the longest),
   ``haptic_overruns_with_viewer`` its overruns (``haptic_overrun_ticks`` the first 20 overrun ticks' indices;
   a multiple of 20 is a decision step's first tick), over the ticks of phase 2's first hand (the
   recording's start resets the loop's statistics); ``haptic_ticks_per_s_with_viewer`` the ticks it ran per
   second over the last 50 decision steps of that phase (1000 when it keeps real time; fewer when its thread
   waits between steps, e.g. for Python's interpreter lock, and its schedule resynchronises).

Scheduling as ``hapticsim-train teleop`` does by default (``--realtime-priority``, default 40; 0 = normal
scheduling throughout): the session's haptic loop thread, the bridge's receive thread and the select hand (a
device driver's loop) run at SCHED_FIFO; the spinning hand
always at normal priority (a busy-polling FIFO process would take a core for itself). Whether each took
effect is in the JSON (``*_realtime_applied``), with the 1-minute load average before and after.

Goals: input-to-handle <= 50 ms p99, >= 30 viewer updates/s, zero overruns and tick compute <= 100 us with a
browser connected, bridge round trip p99 <= 1 ms.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import socket
import subprocess
import sys
import time
from typing import Any

import numpy as np


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--input-s", type=float, default=5.0, help="seconds of target moves (default 5)")
    parser.add_argument("--bridge-s", type=float, default=6.0, help="seconds of each bridge hand (default 6)")
    parser.add_argument("--realtime-priority", type=int, default=None,
                        help="SCHED_FIFO priority of the loop, the receive thread and the select hand (default: "
                             "hapticsim-train teleop's, 40; 0 = normal scheduling)")
    args = parser.parse_args()

    from selenium import webdriver

    from hapticsim.dci.bridge import BridgeParams, BridgeServer
    from hapticsim.dci.teleop import TeleopSession
    from hapticsim.envs import EnvConfig
    from hapticsim.viewer.app import start_server
    from hapticsim.viewer.commands import SWITCH_INTERVAL_S, TELEOP_REALTIME_PRIORITY
    from hapticsim.viewer.frames import tick_stats_dict
    from hapticsim.viewer.teleop_app import TeleopApp

    priority = TELEOP_REALTIME_PRIORITY if args.realtime_priority is None else int(args.realtime_priority)
    load_before = os.getloadavg()[0]
    sys.setswitchinterval(SWITCH_INTERVAL_S)  # as hapticsim-train teleop does
    session = TeleopSession(EnvConfig(max_episode_steps=100000), condition="fixed", out_dir="/tmp/hsbench-teleop",
                            realtime=True, realtime_priority=priority)
    server, url = start_server("127.0.0.1", free_port(), log=lambda _: None)
    app = TeleopApp(server, session)
    bridge = BridgeServer(session, BridgeParams(port=0, realtime_priority=priority))
    session.start()
    app.start()
    bridge.start()
    options = webdriver.ChromeOptions()
    for a in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage", "--use-angle=swiftshader",
              "--enable-unsafe-swiftshader", "--window-size=900,640"):
        options.add_argument(a)
    driver = webdriver.Chrome(options=options,
                              service=webdriver.ChromeService(executable_path=shutil.which("chromedriver")))
    try:
        driver.get(url)
        deadline = time.monotonic() + 60
        while app.heartbeats < 10 and time.monotonic() < deadline:
            time.sleep(0.05)
        if app.heartbeats < 10:
            raise RuntimeError("the browser did not connect within 60 s")
        draws0, t_draw0 = app.draws, time.monotonic()

        # 1. input: targets every 50 ms around the start, the way a drag moves it
        start = session.frame().tip_position_m.copy()
        rng = np.random.default_rng(0)
        session.input_to_step_s.clear()
        t_end = time.monotonic() + args.input_s
        while time.monotonic() < t_end:
            session.set_target(start + rng.uniform(-0.03, 0.03, 3))
            time.sleep(0.05 + rng.uniform(0.0, 0.005))
        dt = session.config.dt_s
        latency_ms = (np.asarray(session.input_to_step_s) + dt) * 1e3

        # 2. bridge: the spring-mass hand drives an insertion at 1 kHz, then the same with a spinning client
        def run_hand(wait: str) -> tuple[dict[str, Any], Any]:
            session.record()
            tip = session.frame().tip_position_m
            answered0 = bridge.counters.answer_samples
            hand_priority = priority if wait == "select" else 0
            proc = subprocess.run([sys.executable, "-m", "hapticsim.dci.bridge_hand", "--port", str(bridge.port),
                                   "--start", *map(str, tip), "--duration", str(args.bridge_s), "--wait", wait,
                                   "--realtime-priority", str(hand_priority)],
                                  capture_output=True, text=True, timeout=args.bridge_s + 60, check=True)
            assert bridge.counters.answer_samples > answered0
            return json.loads(proc.stdout.strip().splitlines()[-1]), bridge.counters

        bridge.core.reset_answer_times()
        hand, answers = run_hand("select")
        draw_rate = (app.draws - draws0) / (time.monotonic() - t_draw0)
        stats = tick_stats_dict(session.loop.stats)
        tick_rate = session.status().steps_per_s * session.config.decision_period_ticks
        overrun_ticks = [int(e.tick) for e in session.loop.events if e.kind == "overrun"]
        success = bool(session.frame().success)
        bridge.core.reset_answer_times()
        spin, spin_answers = run_hand("spin")
        spin_success = bool(session.frame().success)
        receiver = bridge.receiver_scheduling
    finally:
        driver.quit()
        bridge.close()
        app.close()
        session.close()
        server.stop()

    load_after = os.getloadavg()[0]
    print(f"scheduling: SCHED_FIFO {priority} asked; loop {'yes' if stats.get('realtime_priority_applied') else 'no'}, "
          f"receive thread {'yes' if receiver.applied else 'no'}, select hand "
          f"{'yes' if hand.get('realtime_priority_applied') else 'no'}; load average {load_before:.1f} -> "
          f"{load_after:.1f}")
    print(f"input -> handle: p50 {np.percentile(latency_ms, 50):.1f} ms, p99 {np.percentile(latency_ms, 99):.1f} ms "
          f"({len(latency_ms)} targets)")
    print(f"viewer: {draw_rate:.1f} scene updates/s with a browser connected")
    print(f"haptic loop: {stats.get('ticks')} ticks since the recording started, tick compute p50 "
          f"{stats.get('median_compute_us', 0.0):.0f} / p99 {stats.get('p99_compute_us', 0.0):.0f} / max "
          f"{stats.get('max_compute_us', 0.0):.0f} us ({stats.get('compute_samples')} ticks timed), period p99 "
          f"{stats.get('p99_us', 0.0):.0f} us, overruns {stats.get('overruns')}, {tick_rate:.0f} ticks/s (1000 in "
          "real time)")
    for name, h, a, ok in (("select client", hand, answers, success), ("spin client", spin, spin_answers,
                                                                         spin_success)):
        print(f"bridge, {name}: {h['sent']} sent, {h['lost']} lost, RTT p50 {h['rtt_us_p50']:.0f} us, "
              f"p99 {h['rtt_us_p99']:.0f} us, max {h['rtt_us_max']:.0f} us, late device ticks {h['late_ticks']}; "
              f"simulation side arrival-to-reply p50 {a.median_answer_us:.0f} / p99 {a.p99_answer_us:.0f} / max "
              f"{a.max_answer_us:.0f} us; insertion {'succeeded' if ok else 'did NOT succeed'}")
    print(json.dumps({
        "teleop_input_to_handle_ms_p99": round(float(np.percentile(latency_ms, 99)), 2),
        "teleop_input_to_handle_ms_p50": round(float(np.percentile(latency_ms, 50)), 2),
        "viewer_updates_per_s": round(draw_rate, 1),
        "haptic_tick_compute_us_p99_with_viewer": round(float(stats.get("p99_compute_us", 0.0)), 1),
        "haptic_tick_compute_us_p50_with_viewer": round(float(stats.get("median_compute_us", 0.0)), 1),
        "haptic_tick_compute_us_max_with_viewer": round(float(stats.get("max_compute_us", 0.0)), 1),
        "haptic_tick_period_us_p99_with_viewer": round(float(stats.get("p99_us", 0.0)), 1),
        "haptic_overruns_with_viewer": int(stats.get("overruns", 0)),
        "haptic_ticks_per_s_with_viewer": round(tick_rate, 1),
        "haptic_overrun_ticks": overrun_ticks[:20],
        "device_bridge_rtt_us_p50": round(float(hand["rtt_us_p50"]), 1),
        "device_bridge_rtt_us_p99": round(float(hand["rtt_us_p99"]), 1),
        "device_bridge_lost_packets": int(hand["lost"]),
        "device_bridge_late_device_ticks": int(hand["late_ticks"]),
        "device_bridge_answer_us_p50": round(float(answers.median_answer_us), 1),
        "device_bridge_answer_us_p99": round(float(answers.p99_answer_us), 1),
        "device_bridge_rtt_us_p50_spin_client": round(float(spin["rtt_us_p50"]), 1),
        "device_bridge_rtt_us_p99_spin_client": round(float(spin["rtt_us_p99"]), 1),
        "device_bridge_answer_us_p99_spin_client": round(float(spin_answers.p99_answer_us), 1),
        "bridge_insertion_success": success and spin_success,
        "realtime_priority": priority,
        "haptic_loop_realtime_applied": bool(stats.get("realtime_priority_applied", False)),
        "bridge_receiver_realtime_applied": bool(receiver.applied),
        "device_hand_realtime_applied": bool(hand.get("realtime_priority_applied", False)),
        "load_average_1min_before": round(load_before, 2),
        "load_average_1min_after": round(load_after, 2),
        "machine": platform.machine(),
    }))


if __name__ == "__main__":
    main()
