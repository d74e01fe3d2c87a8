"""Teleoperation benchmark: input-to-handle latency, viewer rate, haptic tick timing with a browser
connected, and the device bridge's round trip. The last line is one JSON object.

One real-time :class:`~hapticsim.dci.teleop.TeleopSession` (condition fixed) with the teleoperation page
served on 127.0.0.1 and Debian's headless Chromium connected to it, in three phases:

1. input: a thread moves the target every 50 ms (viser's client sends gizmo drags at most every 50 ms) for
   ``--input-s`` seconds; ``teleop_input_to_handle_ms_p99`` is the 99th percentile of the time from
   ``set_target`` to the first haptic tick that pushes the handle towards it (the start of the decision
   step that uses it, plus one 1 ms tick). The browser's own delay before the server receives a drag (its
   50 ms throttle and the websocket) is not in it.
2. bridge: a spring-mass hand in its own process drives an insertion at 1 kHz through the UDP bridge on
   loopback; ``device_bridge_rtt_us_p50`` / ``_p99`` are its round trips (device clock, send to reply).
3. throughout: ``viewer_updates_per_s`` is the page's scene redraws per second (server side, each batched
   by viser into its ~60 Hz messages); ``haptic_tick_compute_us_p99_with_viewer`` is the loop's longest
   tick compute (the loop reports the maximum, an upper bound of the p99) and ``haptic_overruns_with_viewer``
   its overruns, over the ticks of phase 2 (the recording's start resets the loop's statistics).

Goals: input-to-handle <= 50 ms p99, >= 30 viewer updates/s, zero overruns and tick compute <= 100 us with a
browser connected, bridge round trip p99 <= 1 ms.
"""

from __future__ import annotations

import argparse
import json
import platform
import shutil
import socket
import subprocess
import sys
import time

import numpy as np


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--input-s", type=float, default=5.0, help="seconds of target moves (default 5)")
    parser.add_argument("--bridge-s", type=float, default=6.0, help="seconds of the bridge hand (default 6)")
    args = parser.parse_args()

    from selenium import webdriver

    from hapticsim.dci.bridge import BridgeParams, BridgeServer
    from hapticsim.dci.teleop import TeleopSession
    from hapticsim.envs import EnvConfig
    from hapticsim.viewer.app import start_server
    from hapticsim.viewer.commands import SWITCH_INTERVAL_S
    from hapticsim.viewer.frames import tick_stats_dict
    from hapticsim.viewer.teleop_app import TeleopApp

    sys.setswitchinterval(SWITCH_INTERVAL_S)  # as hapticsim-train teleop does
    session = TeleopSession(EnvConfig(max_episode_steps=100000), condition="fixed", out_dir="/tmp/hsbench-teleop",
                            realtime=True)
    server, url = start_server("127.0.0.1", free_port(), log=lambda _: None)
    app = TeleopApp(server, session)
    bridge = BridgeServer(session, BridgeParams(port=0))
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

        # 2. bridge: the spring-mass hand drives an insertion at 1 kHz
        session.record()
        tip = session.frame().tip_position_m
        proc = subprocess.run([sys.executable, "-m", "hapticsim.dci.bridge_hand", "--port", str(bridge.port),
                               "--start", *map(str, tip), "--duration", str(args.bridge_s)],
                              capture_output=True, text=True, timeout=args.bridge_s + 60, check=True)
        hand = json.loads(proc.stdout.strip().splitlines()[-1])
        draw_rate = (app.draws - draws0) / (time.monotonic() - t_draw0)
        stats = tick_stats_dict(session.loop.stats)
        success = bool(session.frame().success)
    finally:
        driver.quit()
        bridge.close()
        app.close()
        session.close()
        server.stop()

    print(f"input -> handle: p50 {np.percentile(latency_ms, 50):.1f} ms, p99 {np.percentile(latency_ms, 99):.1f} ms "
          f"({len(latency_ms)} targets)")
    print(f"viewer: {draw_rate:.1f} scene updates/s with a browser connected")
    print(f"haptic loop: {stats.get('ticks')} ticks since the recording started, max compute "
          f"{stats.get('max_compute_us', 0.0):.0f} us, period p99 {stats.get('p99_us', 0.0):.0f} us, "
          f"overruns {stats.get('overruns')}")
    print(f"bridge: {hand['sent']} sent, {hand['lost']} lost, RTT p50 {hand['rtt_us_p50']:.0f} us, "
          f"p99 {hand['rtt_us_p99']:.0f} us, late device ticks {hand['late_ticks']}; insertion "
          f"{'succeeded' if success else 'did NOT succeed'}")
    print(json.dumps({
        "teleop_input_to_handle_ms_p99": round(float(np.percentile(latency_ms, 99)), 2),
        "teleop_input_to_handle_ms_p50": round(float(np.percentile(latency_ms, 50)), 2),
        "viewer_updates_per_s": round(draw_rate, 1),
        "haptic_tick_compute_us_p99_with_viewer": round(float(stats.get("max_compute_us", 0.0)), 1),
        "haptic_tick_period_us_p99_with_viewer": round(float(stats.get("p99_us", 0.0)), 1),
        "haptic_overruns_with_viewer": int(stats.get("overruns", 0)),
        "device_bridge_rtt_us_p50": round(float(hand["rtt_us_p50"]), 1),
        "device_bridge_rtt_us_p99": round(float(hand["rtt_us_p99"]), 1),
        "device_bridge_lost_packets": int(hand["lost"]),
        "bridge_insertion_success": success,
        "machine": platform.machine(),
    }))


if __name__ == "__main__":
    main()
