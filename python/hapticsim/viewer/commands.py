"""The ``view`` and ``teleop`` subcommands of ``hapticsim-train`` (registered by :mod:`hapticsim.cli`).

This module is the command line's floor (it wires a policy loaded by :mod:`hapticsim.eval` and a
:class:`hapticsim.dci.teleop.TeleopSession` into the viewer, importing them inside the handlers); the rest
of :mod:`hapticsim.viewer` imports nothing above ``demos`` / ``envs``.

``hapticsim-train view (--demo FILE.hsdemo | --run RUN_DIR | --scripted)`` and ``hapticsim-train teleop``
serve a page on 127.0.0.1:8080 (``--host``, ``--port``) and print its URL; they run until Ctrl-C (or for
``--duration`` seconds).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

# Python hands the GIL between threads every 5 ms by default; the haptic loop's thread waits for it between
# decision steps, so the teleop process asks for 0.5 ms (the loop, the bridge and the page share one process).
SWITCH_INTERVAL_S = 0.0005
# teleop's real-time priority: tried by default (a person at a device should get a 1 kHz loop that a browser
# on the same cores cannot preempt), falling back to normal scheduling with one warning where the OS refuses;
# below the kernel's threaded interrupt handlers (SCHED_FIFO 50), so the interrupts that deliver a device's
# packets still come first.
TELEOP_REALTIME_PRIORITY = 40


def _add_server_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--host", default="127.0.0.1",
                   help="address to serve on (default 127.0.0.1: this machine only; 0.0.0.0 serves the network, "
                        "and anyone on it can then drive the simulation)")
    p.add_argument("--port", type=int, default=8080, help="port (default 8080; the next free one if taken)")
    p.add_argument("--rays", action="store_true", help="draw the 64 visual rays")
    p.add_argument("--duration", type=float, default=None, help="serve this many seconds, then exit (default: "
                                                                 "until Ctrl-C)")


def add_view_parser(sub: argparse._SubParsersAction[Any]) -> argparse.ArgumentParser:
    view: argparse.ArgumentParser = sub.add_parser(
        "view", help="live 3-D view in the browser: a demonstration, a policy or the scripted controller")
    what = view.add_mutually_exclusive_group(required=True)
    what.add_argument("--demo", type=Path, default=None, help="replay this .hsdemo file")
    what.add_argument("--run", type=Path, default=None, help="play a trained policy (run folder or model .zip)")
    what.add_argument("--scripted", action="store_true", help="play the scripted controller")
    view.add_argument("--condition", default="1", help="fixed, 1 or 2 for --run/--scripted (default 1)")
    view.add_argument("--task", choices=["3d", "6d"], default="3d",
                      help="--scripted: the paper's 3-DOF task or the tilting 6-DOF one (default 3d; a "
                           "demonstration's and a policy's task come from the file)")
    view.add_argument("--seed", type=int, default=0, help="first episode's seed (default 0)")
    view.add_argument("--speed", type=float, default=1.0, help="playback speed, 0.25 to 8 (default 1)")
    view.add_argument("--deterministic", action="store_true", help="--run: take the policy's mean action")
    _add_server_args(view)
    view.set_defaults(func=run_view)
    return view


def add_teleop_parser(sub: argparse._SubParsersAction[Any]) -> argparse.ArgumentParser:
    teleop: argparse.ArgumentParser = sub.add_parser(
        "teleop", help="drive the handle yourself in the browser and record demonstrations")
    teleop.add_argument("--condition", default="1", help="start states: fixed, 1 or 2 (default 1)")
    teleop.add_argument("--out", type=Path, default=Path("demos"),
                        help="folder of the saved demonstrations (default demos/; numbering continues)")
    teleop.add_argument("--seed", type=int, default=0,
                        help="slot i's episode starts from seed + i, as collect's (default 0)")
    teleop.add_argument("--max-steps", type=int, default=None,
                        help="episode length limit in 20 ms steps (default: the environment's 1000 = 20 s)")
    teleop.add_argument("--stiffness", type=float, default=None,
                        help="virtual coupling stiffness, N/m (default 2500)")
    teleop.add_argument("--device-port", type=int, default=None,
                        help="also accept a physical device through the UDP bridge on this port of --device-host "
                             "(see hapticsim.dci.bridge; the gizmo still works)")
    teleop.add_argument("--device-host", default="127.0.0.1", help="bridge address (default 127.0.0.1)")
    teleop.add_argument("--realtime-priority", type=int, default=TELEOP_REALTIME_PRIORITY,
                        help="SCHED_FIFO priority (1-99) of the haptic loop's thread inside each step and of the "
                             "device bridge's receive thread; 0 = normal scheduling (default "
                             f"{TELEOP_REALTIME_PRIORITY}; where the OS refuses, a warning and normal priority)")
    _add_server_args(teleop)
    teleop.set_defaults(func=run_teleop)
    return teleop


def _serve(url: str, duration: float | None, closers: list[Any]) -> int:
    print(f"open {url} in a browser (Ctrl-C to stop)", flush=True)
    try:
        if duration is None:
            while True:
                time.sleep(3600)
        else:
            time.sleep(max(0.0, float(duration)))
    except KeyboardInterrupt:
        print("stopped", file=sys.stderr)
    finally:
        for close in closers:
            close()
    return 0


def _env_config(condition: str, task: str = "3d") -> Any:
    if task == "6d":
        from hapticsim.envs.pipe_insertion_6d import Env6DConfig

        return Env6DConfig(condition=condition)
    from hapticsim.envs import EnvConfig

    return EnvConfig(condition=condition)


# The 6-DOF task's observation lengths (envs.pipe_insertion_6d; lateral: one more) -> (obs_mode, distance_obs).
_LAYOUTS_6D = {14: ("force", "scalar"), 15: ("force", "lateral"), 5: ("position", "scalar"), 6: ("position", "lateral")}


def run_view(args: argparse.Namespace) -> int:
    from hapticsim.viewer.app import PlaybackApp, start_server
    from hapticsim.viewer.sources import DemoSource, scripted_source

    if not 0.25 <= args.speed <= 8.0:
        raise ValueError(f"--speed: expected 0.25 to 8, got {args.speed}")
    if args.demo is not None:
        from hapticsim.demos import read_demonstration

        source: Any = DemoSource(read_demonstration(args.demo), with_rays=args.rays)
        if source.replay_max_error != 0.0:
            print(f"note: {args.demo} replays with max observation difference {source.replay_max_error:.3g} "
                  "(recorded by another engine version?)", file=sys.stderr)
    elif args.run is not None:
        source = _policy_source(args)
    else:
        source = scripted_source(_env_config(args.condition, args.task), seed=args.seed, with_rays=args.rays)
    server, url = start_server(args.host, args.port)
    app = PlaybackApp(server, source, show_rays=args.rays, speed=args.speed)
    app.start()
    return _serve(url, args.duration, [app.close, server.stop])


def _policy_source(args: argparse.Namespace) -> Any:
    import dataclasses

    # hapticsim.eval's loader: the model through il.artifacts' pickle-free reading (no code runs from the file).
    from hapticsim.eval import load_policy
    from hapticsim.viewer.sources import PolicySource

    policy = load_policy(args.run, deterministic=True if args.deterministic else None)
    if tuple(policy.model.action_space.shape) == (6,):  # a 6-DOF policy: force and torque
        layout = _LAYOUTS_6D.get(policy.obs_dim)
        if layout is None:
            raise ValueError(f"--run: {args.run}: a 6-DOF policy with {policy.obs_dim} observations, not one of the "
                             f"6-DOF task's layouts {sorted(_LAYOUTS_6D)}")
        config_6d = dataclasses.replace(_env_config(args.condition, "6d"), obs_mode=layout[0])
        return PolicySource(policy, config_6d, seed=args.seed, with_rays=args.rays, label=f"policy {args.run}",
                            distance_obs_6d=layout[1])
    base = _env_config(args.condition)
    config = dataclasses.replace(base, obs_mode=policy.obs_mode or base.obs_mode,
                                 distance_obs=policy.distance_obs or base.distance_obs)
    return PolicySource(policy, config, seed=args.seed, with_rays=args.rays, label=f"policy {args.run}")


def run_teleop(args: argparse.Namespace) -> int:
    from hapticsim.dci.teleop import CouplingParams, TeleopSession
    from hapticsim.viewer.app import start_server
    from hapticsim.viewer.teleop_app import TeleopApp

    sys.setswitchinterval(SWITCH_INTERVAL_S)
    coupling = CouplingParams() if args.stiffness is None else CouplingParams(stiffness_n_per_m=args.stiffness)
    from hapticsim.envs import EnvConfig

    config = EnvConfig() if args.max_steps is None else EnvConfig(max_episode_steps=args.max_steps)
    session = TeleopSession(config, condition=args.condition, out_dir=args.out, seed=args.seed, coupling=coupling,
                            realtime=True, input_kind="browser-gizmo" if args.device_port is None else "device-bridge",
                            with_rays=args.rays, realtime_priority=args.realtime_priority)
    closers: list[Any] = []
    if args.device_port is not None:
        from hapticsim.dci.bridge import BridgeParams, BridgeServer

        bridge = BridgeServer(session, BridgeParams(host=args.device_host, port=args.device_port,
                                                    realtime_priority=args.realtime_priority))
        bridge.start()
        closers.append(bridge.close)
        print(f"device bridge listening on udp://{bridge.address[0]}:{bridge.port} (layout: hapticsim.dci.bridge)",
              flush=True)
    server, url = start_server(args.host, args.port)
    app = TeleopApp(server, session, show_rays=args.rays)
    session.start()
    app.start()
    print(f"demonstrations are saved to {args.out}/ (demo_NNN.hsdemo)", flush=True)
    return _serve(url, args.duration, [app.close, *closers, session.close, server.stop])
