"""The viewer's server and the playback page (``hapticsim-train view``).

:func:`start_server` starts viser on 127.0.0.1 unless told otherwise (``host="0.0.0.0"`` prints a warning:
anyone who can reach the port can then watch and drive the simulation) and returns the server and its URL.
:class:`PlaybackApp` shows a :class:`~hapticsim.viewer.sources.FrameSource` with Play/Pause, Step, a speed
choice (0.25x to 8x of real time) and, for a recorded file, a time slider. Its thread advances the source at
``speed`` times real time and draws at most ``max_draw_hz`` frames a second (at 8x a 20 ms step period
gives 400 frames/s; the ones in between are stepped, not drawn).
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Callable
from typing import Any

from hapticsim.envs.pipe_insertion import scene_geometry
from hapticsim.viewer.frames import ViewFrame
from hapticsim.viewer.panel import StatusPanel
from hapticsim.viewer.scene import SceneDrawer
from hapticsim.viewer.sources import FrameSource

SPEEDS = ("0.25x", "0.5x", "1x", "2x", "4x", "8x")
LOCAL_HOSTS = ("127.0.0.1", "localhost", "::1")
NETWORK_WARNING = ("WARNING: serving on {host}: anyone who can reach port {port} of this machine can watch and "
                   "drive the simulation (start episodes, record and save demonstrations). The default host "
                   "127.0.0.1 serves this machine only.")


def start_server(host: str = "127.0.0.1", port: int = 8080, log: Callable[[str], None] | None = None
                 ) -> tuple[Any, str]:
    """A viser server on host:port (viser takes the next free port if that one is busy); (server, url)."""
    try:
        import viser
    except ImportError:
        raise ValueError("the viewer needs viser: pip install 'hapticsim[viewer]' (viser==1.1.1)") from None

    log = log if log is not None else (lambda text: print(text, file=sys.stderr, flush=True))
    if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
        raise ValueError(f"port: expected 0..65535, got {port!r}")
    if host not in LOCAL_HOSTS:
        log(NETWORK_WARNING.format(host=host, port=port))
    server = viser.ViserServer(host=host, port=port, verbose=False)
    shown = "127.0.0.1" if host in ("0.0.0.0", "::") else host
    return server, f"http://{shown}:{server.get_port()}"


def parse_speed(text: str) -> float:
    value = float(text.rstrip("x"))
    if not 0.25 <= value <= 8.0:
        raise ValueError(f"speed: expected 0.25x to 8x, got {text!r}")
    return value


class PlaybackApp:
    """A frame source in the page, with playback controls (module docstring)."""

    def __init__(self, server: Any, source: FrameSource, show_rays: bool = False, speed: float = 1.0,
                 max_draw_hz: float = 60.0, playing: bool = True) -> None:
        self.server = server
        self.source = source
        self.drawer = SceneDrawer(server, scene_geometry(source.env.scene), show_rays=show_rays,
                                  full_colour_n=source.env.config.max_action_force_n)
        first = source.reset()
        self.drawer.set_camera(first.T_world_outer)
        self.panel = StatusPanel(server)
        gui = server.gui
        self.play_button = gui.add_button("Pause" if playing else "Play", order=1)
        self.step_button = gui.add_button("Step", order=2)
        self.speed = gui.add_dropdown("Speed", SPEEDS, initial_value=f"{speed:g}x" if f"{speed:g}x" in SPEEDS
                                      else "1x", order=3)
        self.slider = None
        if source.seekable and source.length is not None:
            self.slider = gui.add_slider("Step", min=0, max=max(source.length - 1, 1), step=1, initial_value=0,
                                         order=4)
            self.slider.on_update(self._on_slider)
        self.playing = bool(playing)
        self.max_draw_s = 1.0 / float(max_draw_hz)
        self.frame = first
        self._lock = threading.Lock()
        self._setting_slider = False
        self._pending_steps = 0
        self.play_button.on_click(lambda _: self.toggle())
        self.step_button.on_click(lambda _: self.request_step())
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._show(first, force=True)

    # ----------------------------------------------------------------------------------- controls
    def toggle(self) -> None:
        self.playing = not self.playing
        self.play_button.label = "Pause" if self.playing else "Play"

    def request_step(self) -> None:
        with self._lock:
            self.playing = False
            self.play_button.label = "Play"
            self._pending_steps += 1

    def _on_slider(self, _: Any) -> None:
        if self._setting_slider or self.slider is None:
            return
        with self._lock:
            self._show(self.source.seek(int(self.slider.value)), force=True)

    # --------------------------------------------------------------------------------------- loop
    def _show(self, frame: ViewFrame, force: bool = False) -> None:
        self.frame = frame
        self.drawer.draw(frame)
        self.panel.update(frame, {"speed": self.speed.value, "playing": "yes" if self.playing else "no"},
                          force=force)
        if self.slider is not None and int(self.slider.value) != self.source.index:
            self._setting_slider = True
            try:
                self.slider.value = self.source.index
            finally:
                self._setting_slider = False

    def advance(self, frames: int) -> ViewFrame:
        """Step the source `frames` times and draw the last frame."""
        frame = self.frame
        for _ in range(max(1, int(frames))):
            frame = self.source.next()
        self._show(frame)
        return frame

    def run(self) -> None:
        """Play until :meth:`close` (call in a thread or as the main loop)."""
        owed = 0.0
        last = time.monotonic()
        while not self._stop.is_set():
            now = time.monotonic()
            elapsed, last = now - last, now
            with self._lock:
                if self._pending_steps:
                    self._pending_steps -= 1
                    self.advance(1)
                elif self.playing:
                    owed += elapsed * parse_speed(self.speed.value) / self.source.step_period_s
                    if owed >= 1.0:
                        n = int(owed)
                        owed -= n
                        self.advance(n)
                else:
                    owed = 0.0
            time.sleep(self.max_draw_s)

    def start(self) -> None:
        self._thread = threading.Thread(target=self.run, name="hapticsim-viewer", daemon=True)
        self._thread.start()

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
