"""The viewer's side panel: state read-outs and a live plot of |F_normal| and |F_friction|.

:func:`status_markdown` formats a frame (depth, distance, contact state, delta_coll / delta_mov, success, the
haptic loop's tick statistics) as Markdown; :class:`ForceTrace` keeps the last ``window_s`` seconds of force
magnitudes; :class:`StatusPanel` puts both into viser GUI elements (a Markdown block and a uPlot chart) and
refreshes them at most ``refresh_hz`` times a second (the scene itself is redrawn every frame).
"""

from __future__ import annotations

import time
from collections import deque
from typing import Any

import numpy as np

from hapticsim.viewer.frames import ViewFrame


def status_markdown(frame: ViewFrame, extra: dict[str, str] | None = None) -> str:
    """The read-outs of `frame` as a Markdown table (SI units, forces in N, lengths in mm)."""
    contact = "**in contact**" if frame.in_collision else "free"
    rows = [
        ("source", frame.label or "-"),
        ("time", f"{frame.time_s:.2f} s (step {frame.step})"),
        ("depth", f"{frame.depth_m * 1e3:.1f} mm"),
        ("distance from axis", f"{frame.distance_m * 1e3:.2f} mm"),
        ("contact", contact),
        ("δ_coll / δ_mov", f"{int(frame.delta_coll)} / {frame.delta_mov:+d}"),
        ("‖F_normal‖", f"{frame.normal_force_magnitude_n:.2f} N"),
        ("‖F_friction‖", f"{frame.friction_force_magnitude_n:.2f} N"),
        ("‖feedback‖", f"{float(np.linalg.norm(frame.feedback_force_n)):.2f} N"),
        *([("tilt from the bore axis", f"{np.degrees(frame.tilt_rad):.2f}°")] if frame.tilt_rad is not None else []),
        *([("‖contact torque‖", f"{float(np.linalg.norm(frame.contact_torque_n_m)):.3f} N m")]
          if frame.contact_torque_n_m is not None else []),
        *([("contact points", f"{len(frame.contact_points_world_m)}")] if frame.R_world_inner is not None else []),
        ("success", "**SUCCESS**" if frame.success else "no"),
    ]
    stats = frame.tick_stats
    if stats:
        rows.append(("ticks", f"{stats.get('ticks', 0)}"))
        if stats.get("periods", 0):
            rows.append(("tick period p50 / p99",
                         f"{stats.get('median_us', 0.0):.0f} / {stats.get('p99_us', 0.0):.0f} µs"))
            rows.append(("tick compute p50 / p99 / max",
                         f"{stats.get('median_compute_us', 0.0):.0f} / {stats.get('p99_compute_us', 0.0):.0f} / "
                         f"{stats.get('max_compute_us', 0.0):.0f} µs"))
            if "realtime_priority_applied" in stats:
                rows.append(("loop scheduling", "SCHED_FIFO" if stats["realtime_priority_applied"] else "normal"))
        rows.append(("overruns / clamped / rate-limited",
                     f"{stats.get('overruns', 0)} / {stats.get('clamped_ticks', 0)} / "
                     f"{stats.get('rate_limited_ticks', 0)}"))
    for key, value in (extra or {}).items():
        rows.append((key, value))
    lines = ["| | |", "|---|---|"] + [f"| {k} | {v} |" for k, v in rows]
    return "\n".join(lines)


class ForceTrace:
    """|F_normal| and |F_friction| over the last `window_s` seconds of simulated time."""

    def __init__(self, window_s: float = 5.0) -> None:
        self.window_s = float(window_s)
        self._t: deque[float] = deque()
        self._n: deque[float] = deque()
        self._f: deque[float] = deque()

    def add(self, frame: ViewFrame) -> None:
        if self._t and frame.time_s < self._t[-1]:
            self.clear()  # a new episode or a seek backwards
        self._t.append(frame.time_s)
        self._n.append(frame.normal_force_magnitude_n)
        self._f.append(frame.friction_force_magnitude_n)
        while self._t and self._t[0] < frame.time_s - self.window_s:
            self._t.popleft()
            self._n.popleft()
            self._f.popleft()

    def clear(self) -> None:
        self._t.clear()
        self._n.clear()
        self._f.clear()

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if not self._t:
            return np.zeros(2), np.zeros(2), np.zeros(2)
        t, n, f = (np.asarray(d, dtype=np.float64) for d in (self._t, self._n, self._f))
        if len(t) == 1:  # uPlot needs two points
            t, n, f = np.append(t, t[0] + 1e-3), np.repeat(n, 2), np.repeat(f, 2)
        return t, n, f


class StatusPanel:
    """The Markdown read-outs and the force plot in a viser GUI."""

    def __init__(self, server: Any, window_s: float = 5.0, refresh_hz: float = 10.0, order: float = 100.0) -> None:
        from viser import uplot

        self.server = server
        self.trace = ForceTrace(window_s)
        self.refresh_s = 1.0 / float(refresh_hz)
        self._last = 0.0
        self.markdown = server.gui.add_markdown("waiting for the first frame", order=order)
        t, n, f = self.trace.arrays()
        self.plot = server.gui.add_uplot(
            data=(t, n, f),
            series=(uplot.Series(label="t (s)"), uplot.Series(label="|F_normal| N", stroke="purple", width=2),
                    uplot.Series(label="|F_friction| N", stroke="teal", width=2)),
            title="contact forces, last few seconds", scales={"x": uplot.Scale(time=False, auto=True)},
            aspect=1.6, order=order + 1)
        self.updates = 0

    def update(self, frame: ViewFrame, extra: dict[str, str] | None = None, force: bool = False) -> bool:
        """Add the frame to the plot's trace; refresh the GUI if due (or `force`); True if refreshed."""
        self.trace.add(frame)
        now = time.monotonic()
        if not force and now - self._last < self.refresh_s:
            return False
        self._last = now
        self.markdown.content = status_markdown(frame, extra)
        self.plot.data = self.trace.arrays()
        self.updates += 1
        return True
