"""The teleoperation page (``hapticsim-train teleop``): drag a target gizmo, the handle follows, contacts show.

The page shows the scene (:mod:`hapticsim.viewer.scene`) and the panel, plus a translation gizmo (the
handle's target: where the person wants the inner pipe's tip) and the buttons New episode, Record, Stop,
Save and Discard, a success banner and the count of saved demonstrations. The session behind it is any
object with the :class:`TeleopSessionLike` methods (:class:`hapticsim.dci.teleop.TeleopSession`; the viewer
sits below ``dci`` and does not import it); its 1 kHz loop runs in its own thread and this page only samples
its newest frame at up to ``draw_hz`` per second.

Input lease. The gizmo sends an update only while it moves; the person may hold it still for a while, so
the lease is renewed by a heartbeat from the browser's connection instead: every ``heartbeat_s`` the
server pings each connected page's websocket and a pong renews the session's lease
(``TeleopSessionLike.keepalive``). A page that closes, crashes or loses the network stops answering, the
lease runs out and the coupling force falls to zero within the session's 100 ms (see
:mod:`hapticsim.dci.teleop`); a disconnect is also reported at once (``release``). The ping goes through
viser's websocket connections (``ViserServer._websock_server._live_connections``, viser 1.1.1 internals;
:func:`live_connections` fails loudly if they move).
"""

from __future__ import annotations

import asyncio
import threading
import time
from typing import Any, Protocol

import numpy as np

from hapticsim.envs.pipe_insertion import scene_geometry
from hapticsim.viewer.frames import ViewFrame
from hapticsim.viewer.panel import StatusPanel
from hapticsim.viewer.scene import SceneDrawer


class TeleopSessionLike(Protocol):
    env: Any

    def new_episode(self) -> int: ...
    def record(self) -> int: ...
    def stop(self) -> int | None: ...
    def save(self) -> Any: ...
    def discard(self) -> None: ...
    def set_target(self, position_m: Any) -> None: ...
    def keepalive(self) -> None: ...
    def release(self) -> None: ...
    def frame(self) -> ViewFrame: ...
    def status(self) -> Any: ...


def live_connections(server: Any) -> list[Any]:
    """The open websocket connections of a viser 1.1.1 server (its internals; checked)."""
    ws = getattr(server, "_websock_server", None)
    conns = getattr(ws, "_live_connections", None)
    if not isinstance(conns, dict):
        raise RuntimeError("viser internals changed: ViserServer._websock_server._live_connections not found; "
                           "the teleoperation heartbeat needs viser==1.1.1")
    return list(conns.values())


class TeleopApp:
    """The teleoperation page over a session (module docstring)."""

    def __init__(self, server: Any, session: TeleopSessionLike, show_rays: bool = False, draw_hz: float = 60.0,
                 heartbeat_s: float = 0.02, gizmo_scale: float = 0.2) -> None:
        self.server = server
        self.session = session
        env = session.env
        self.drawer = SceneDrawer(server, scene_geometry(env.scene), show_rays=show_rays,
                                  full_colour_n=env.config.max_action_force_n)
        frame = session.frame()
        self.drawer.set_camera(frame.T_world_outer)
        gui = server.gui
        self.banner = gui.add_markdown("", order=0)
        self.new_button = gui.add_button("New episode", order=1)
        self.record_button = gui.add_button("Record", order=2)
        self.stop_button = gui.add_button("Stop", order=3)
        self.save_button = gui.add_button("Save", order=4)
        self.discard_button = gui.add_button("Discard", order=5)
        self.saved_text = gui.add_markdown("saved: 0", order=6)
        self.panel = StatusPanel(server, order=10)
        self.gizmo = server.scene.add_transform_controls(
            "/target", scale=gizmo_scale, disable_rotations=True, depth_test=False,
            position=tuple(float(x) for x in frame.tip_position_m))
        self.gizmo.on_update(self._on_gizmo)
        self.new_button.on_click(lambda _: self._do(self.session.new_episode))
        self.record_button.on_click(lambda _: self._do(self.session.record))
        self.stop_button.on_click(lambda _: self._do(self.session.stop))
        self.save_button.on_click(lambda _: self._do(self.session.save))
        self.discard_button.on_click(lambda _: self._do(self.session.discard))
        server.on_client_disconnect(lambda _: self._on_disconnect())
        self.message = ""
        self.draw_s = 1.0 / float(draw_hz)
        self.heartbeat_s = float(heartbeat_s)
        self.heartbeats = 0
        self.last_heartbeat_at = float("-inf")  # time.monotonic() of the last answered ping
        self.gizmo_updates = 0
        self.draws = 0
        self._stop = threading.Event()
        self._threads: list[threading.Thread] = []
        self._heartbeat_future: Any = None
        self._episode_seed = None

    # ----------------------------------------------------------------------------------- inputs
    def _on_gizmo(self, event: Any) -> None:
        self.gizmo_updates += 1
        self.session.set_target(np.asarray(self.gizmo.position, dtype=np.float64))

    def _on_disconnect(self) -> None:
        if not live_connections(self.server):
            self.session.release()

    def _do(self, action: Any) -> None:
        try:
            result = action()
        except ValueError as err:
            self.message = f"⚠ {err}"
            return
        name = getattr(action, "__name__", "")
        if name == "save":
            self.message = f"saved {getattr(result, 'name', result)}"
        elif name == "record":
            self.message = f"recording slot {result}: drive the pipe in, it stops at success"
        elif name == "stop":
            self.message = "stopped" + (f": {result} steps to Save or Discard" if result else "")
        elif name == "discard":
            self.message = "discarded"
        else:
            self.message = "new episode"
        if name in ("new_episode", "record"):
            self.reset_gizmo()

    def reset_gizmo(self) -> None:
        """Put the gizmo on the handle (a new episode starts with no pull)."""
        self.gizmo.position = tuple(float(x) for x in self.session.frame().tip_position_m)

    # ------------------------------------------------------------------------------------ loops
    async def _heartbeat(self) -> None:
        while not self._stop.is_set():
            alive = False
            for conn in live_connections(self.server):
                try:
                    waiter = await conn.ping()
                    await asyncio.wait_for(waiter, timeout=self.heartbeat_s * 2.5)
                    alive = True
                except Exception:  # noqa: BLE001 - a closed or silent connection is simply not alive
                    continue
            if alive:
                self.heartbeats += 1
                self.last_heartbeat_at = time.monotonic()
                self.session.keepalive()
            await asyncio.sleep(self.heartbeat_s)

    def draw_once(self) -> ViewFrame:
        frame = self.session.frame()
        self.drawer.draw(frame)
        status = self.session.status()
        extra = {"coupling force": f"{float(np.linalg.norm(status.coupling_force_n)):.1f} N",
                 "input age": f"{min(status.input_age_s, 99.0) * 1e3:.0f} ms",
                 "loop steps/s": f"{status.steps_per_s:.1f}"}
        self.panel.update(frame, extra)
        if frame.success:
            banner = "## ✅ SUCCESS: the pipe touched the pad"
        elif status.recording:
            banner = "## ⏺ recording"
        elif frame.done:
            banner = "## episode over (step limit): New episode or Record"
        else:
            banner = "### drag the gizmo: the pipe's tip follows it"
        if self.banner.content != banner:
            self.banner.content = banner
        pending = f", {status.pending_steps} steps waiting for Save/Discard" if status.pending_steps else ""
        saved = f"saved: {status.saved}" + (f" (last {status.last_saved})" if status.last_saved else "") + pending
        if self.message:
            saved += f"\n\n{self.message}"
        if self.saved_text.content != saved:
            self.saved_text.content = saved
        self.draws += 1
        return frame

    def _draw_loop(self) -> None:
        while not self._stop.is_set():
            started = time.monotonic()
            self.draw_once()
            time.sleep(max(0.0, self.draw_s - (time.monotonic() - started)))

    def start(self) -> None:
        loop = self.server._websock_server._background_event_loop
        self._heartbeat_future = asyncio.run_coroutine_threadsafe(self._heartbeat(), loop)
        t = threading.Thread(target=self._draw_loop, name="hapticsim-teleop-draw", daemon=True)
        t.start()
        self._threads.append(t)

    def close(self) -> None:
        self._stop.set()
        for t in self._threads:
            t.join(timeout=2.0)
        if self._heartbeat_future is not None:
            self._heartbeat_future.cancel()
