"""Drawing the pipe-insertion scene as RGB frames, and writing an episode as a GIF or MP4.

This module is numpy in, numpy out; it depends on numpy and Pillow only (not on ``hapticsim._core``),
so it can be used and tested without the compiled extension. ``render_frame`` draws one instant
(``FrameState``) of the scene (``SceneGeometry``) into an ``(H, W, 3)`` uint8 array; ``write_episode``
writes a sequence of such frames to a file.

A frame has a text line at the top, two panels and a legend strip at the bottom:

* **Side view** (left, about two thirds of the width): the outer pipe's frame O with x to the right and
  y up, equal scale on both axes. It shows each pipe's wall section through its own axis: the outer
  pipe's wall as two long grey rectangles (y in [R_b, R_o] and [-R_o, -R_b], x in [0, L_o]) with the
  bore between them, the success pad as a green bar across the bore at x = pad depth, the inner pipe's
  wall as two blue rectangles (at its axis' y offset, radii [a_i, a_o], from the tip back to -L_i),
  contact points as red dots, and the three force vectors as arrows from the centre of the inner
  pipe's tip: normal force (purple), friction (teal), applied force (orange). An arrow is 1 cm long per
  newton of the force's full magnitude, capped at 20 cm (``ARROW_M_PER_N``, ``ARROW_MAX_M``), and drawn
  as the projection of that 3D arrow onto the view plane. The view window follows the action: it
  always covers the outer pipe's mouth region and the inner pipe's tip (with some of the inner body
  behind it and room ahead of it), and the pad once the tip nears it. A scale bar in cm sits in the
  legend strip.
* **End view** (right): looking down -x (y to the right, z up), the outer pipe's annulus at the
  origin, the inner pipe's annulus at its tip's (y, z) offset, the contact points and the normal and
  friction force arrows projected onto the y-z plane.
* **Text line**: step, reward, contact yes/no (``in_collision`` or any contact point given), |F_n|,
  |F_f| (N), and SUCCESS (green, plus a green border) when ``success``.

Frames. Everything is drawn in the outer pipe's frame O: world points and vectors are transformed by
the inverse of ``T_world_outer``, so the outer pipe may be anywhere. The inner pipe's axis is world +x
(``FrameState``); the task only translates the pipes, so O's axes stay parallel to the world's and
the drawing is exact. For a rotated outer pipe the inner pipe is drawn along its axis projected onto
O's x-y plane and its end-view annulus is drawn unprojected at the tip (an approximation).

Output is deterministic: the same inputs give the same pixels (no anti-aliasing of shapes; text uses
Pillow's default font, so pixels may differ between Pillow versions, never between runs).
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw, ImageFont

__all__ = [
    "ARROW_MAX_M",
    "ARROW_M_PER_N",
    "COLORS",
    "FrameState",
    "SceneGeometry",
    "render_frame",
    "world_to_pixel",
    "write_episode",
]

ARROW_M_PER_N: float = 0.01
"""Force arrow length per newton of force magnitude (m/N): 1 cm per N."""
ARROW_MAX_M: float = 0.20
"""Longest force arrow (m): forces above ``ARROW_MAX_M / ARROW_M_PER_N`` = 20 N are drawn at this length."""

MIN_SIZE_PX: int = 64
"""Smallest accepted frame width and height (pixels)."""

COLORS: dict[str, tuple[int, int, int]] = {
    "background": (255, 255, 255),
    "panel_border": (200, 200, 200),
    "axis": (215, 215, 215),
    "outer_wall": (120, 128, 140),
    "pad": (0, 150, 60),
    "inner_wall": (50, 100, 210),
    "contact": (230, 0, 0),
    "normal_force": (170, 0, 200),
    "friction_force": (0, 165, 165),
    "applied_force": (245, 140, 0),
    "text": (20, 20, 20),
    "success": (0, 160, 0),
}
"""RGB colour of each drawn element (also what the tests look for)."""

_TEXT_H_FRAC = 0.06  # share of the height for the text line (at least 16 px)
_LEGEND_H_FRAC = 0.06  # share of the height for the legend strip (at least 16 px)
_SIDE_W_FRAC = 0.64  # share of the width for the side view
_PANEL_PAD_PX = 6  # inner padding of a panel (pixels)


@dataclass(frozen=True)
class SceneGeometry:
    """Dimensions of the two pipes (SI units, metres); the defaults are the task's (``geometry/pipe.hpp``).

    Attributes:
        outer_bore_radius_m: outer pipe's bore (inner) radius R_b (m).
        outer_surface_radius_m: outer pipe's outer surface radius R_o > R_b (m).
        outer_length_m: outer pipe's length L_o along +x of frame O, mouth at x = 0 (m).
        inner_outer_radius_m: inner pipe's outer radius a_o (m).
        inner_hollow_radius_m: inner pipe's hollow radius a_i < a_o (m).
        inner_length_m: inner pipe's length L_i; its body extends from the tip at x = 0 to x = -L_i in
            frame I (m).
        pad_depth_m: front face of the success pad at x = pad_depth_m in frame O, 0 < it < L_o (m).
    """

    outer_bore_radius_m: float = 0.060
    outer_surface_radius_m: float = 0.070
    outer_length_m: float = 0.70
    inner_outer_radius_m: float = 0.055
    inner_hollow_radius_m: float = 0.050
    inner_length_m: float = 0.80
    pad_depth_m: float = 0.5

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
                raise ValueError(f"{f.name}: must be a real number in metres, got {value!r}")
            if not math.isfinite(float(value)) or float(value) <= 0.0:
                raise ValueError(f"{f.name}: must be finite and > 0 m, got {value!r}")
            object.__setattr__(self, f.name, float(value))
        if self.outer_surface_radius_m <= self.outer_bore_radius_m:
            raise ValueError(f"outer_surface_radius_m: must exceed outer_bore_radius_m "
                             f"({self.outer_bore_radius_m} m), got {self.outer_surface_radius_m} m")
        if self.inner_hollow_radius_m >= self.inner_outer_radius_m:
            raise ValueError(f"inner_hollow_radius_m: must be below inner_outer_radius_m "
                             f"({self.inner_outer_radius_m} m), got {self.inner_hollow_radius_m} m")
        if self.pad_depth_m >= self.outer_length_m:
            raise ValueError(f"pad_depth_m: must be below outer_length_m ({self.outer_length_m} m), "
                             f"got {self.pad_depth_m} m")


def _as_finite_array(name: str, value: object, shape: tuple[int | None, ...]) -> np.ndarray:
    """``value`` as a read-only float64 array of ``shape`` (None: any length), else ValueError naming it."""
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}: must be a numeric array of shape {_shape_text(shape)}, got {value!r}") from exc
    if arr.ndim != len(shape) or any(w is not None and g != w for g, w in zip(arr.shape, shape, strict=True)):
        raise ValueError(f"{name}: must have shape {_shape_text(shape)}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: must be finite (no NaN or Inf)")
    arr.setflags(write=False)
    return arr


def _shape_text(shape: tuple[int | None, ...]) -> str:
    return "(" + ", ".join("K" if s is None else str(s) for s in shape) + ("," if len(shape) == 1 else "") + ")"


@dataclass(frozen=True)
class FrameState:
    """One instant of an episode, in world coordinates (SI units). Arrays are copied, validated, read-only.

    Attributes:
        T_world_outer: (4, 4) rigid transform of the outer pipe's frame O in the world (m for the
            translation); its last row must be (0, 0, 0, 1) and its rotation orthonormal.
        inner_tip_position_m: (3,) world position of the centre of the inner pipe's tip (the origin
            of frame I); the inner pipe's axis is I's +x, its body extending towards -x (m).
        contact_points_world_m: (K, 3) world contact points, K >= 0 (m); (0, 3) or an empty list for none.
        normal_force_n: (3,) world normal contact force on the inner pipe (N).
        friction_force_n: (3,) world friction force on the inner pipe (N).
        applied_force_n: (3,) world force commanded by the policy / handle (N).
        step: environment step number.
        reward: the step's reward.
        success: the inner pipe touched the pad.
        in_collision: the pipes are in contact.
        R_world_inner: (3, 3) rotation of frame I in the world (the 6-DOF task's tilting pipe), orthonormal
            with determinant +1; None (the default) for the 3-DOF task, whose I is axis-aligned with the world.
    """

    T_world_outer: np.ndarray
    inner_tip_position_m: np.ndarray
    contact_points_world_m: np.ndarray
    normal_force_n: np.ndarray
    friction_force_n: np.ndarray
    applied_force_n: np.ndarray
    step: int = 0
    reward: float = 0.0
    success: bool = False
    in_collision: bool = False
    R_world_inner: np.ndarray | None = None

    def __post_init__(self) -> None:
        T = _as_finite_array("T_world_outer", self.T_world_outer, (4, 4))
        if not np.allclose(T[3], (0.0, 0.0, 0.0, 1.0), atol=1e-9):
            raise ValueError(f"T_world_outer: last row must be (0, 0, 0, 1), got {T[3]}")
        _check_rotation("T_world_outer: rotation part", T[:3, :3])
        object.__setattr__(self, "T_world_outer", T)
        if self.R_world_inner is not None:
            R = _as_finite_array("R_world_inner", self.R_world_inner, (3, 3))
            _check_rotation("R_world_inner", R)
            object.__setattr__(self, "R_world_inner", R)
        object.__setattr__(self, "inner_tip_position_m",
                           _as_finite_array("inner_tip_position_m", self.inner_tip_position_m, (3,)))
        contacts = self.contact_points_world_m
        if isinstance(contacts, (list, tuple)) and len(contacts) == 0:
            contacts = np.zeros((0, 3))
        object.__setattr__(self, "contact_points_world_m",
                           _as_finite_array("contact_points_world_m", contacts, (None, 3)))
        for name in ("normal_force_n", "friction_force_n", "applied_force_n"):
            object.__setattr__(self, name, _as_finite_array(name, getattr(self, name), (3,)))
        if isinstance(self.step, bool) or not isinstance(self.step, (int, np.integer)):
            raise ValueError(f"step: must be an integer, got {self.step!r}")
        object.__setattr__(self, "step", int(self.step))
        try:
            reward = float(self.reward)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"reward: must be a real number, got {self.reward!r}") from exc
        if not math.isfinite(reward):
            raise ValueError(f"reward: must be finite, got {reward}")
        object.__setattr__(self, "reward", reward)
        object.__setattr__(self, "success", bool(self.success))
        object.__setattr__(self, "in_collision", bool(self.in_collision))


@dataclass(frozen=True)
class _Panel:
    """A view panel: a pixel box and a similarity map from view coordinates (u right, v up; m) to pixels."""

    left: int
    top: int
    width: int
    height: int
    centre_u: float
    centre_v: float
    px_per_m: float

    def to_px(self, u: float, v: float) -> tuple[float, float]:
        """Pixel (column, row) of view point (u, v) in metres, in the whole frame's pixel coordinates."""
        col = self.left + 0.5 * self.width + (u - self.centre_u) * self.px_per_m
        row = self.top + 0.5 * self.height - (v - self.centre_v) * self.px_per_m
        return col, row


@dataclass(frozen=True)
class _Layout:
    text_h: int
    legend_top: int
    side: _Panel
    end: _Panel


def _fit_panel(left: int, top: int, width: int, height: int,
               u_range: tuple[float, float], v_range: tuple[float, float]) -> _Panel:
    """The panel showing at least ``u_range`` x ``v_range`` (m) centred, at equal scale on both axes."""
    pad = min(_PANEL_PAD_PX, max(width, height) // 8)
    usable_w = max(width - 2 * pad, 1)
    usable_h = max(height - 2 * pad, 1)
    span_u = max(u_range[1] - u_range[0], 1e-6)
    span_v = max(v_range[1] - v_range[0], 1e-6)
    scale = min(usable_w / span_u, usable_h / span_v)
    return _Panel(left, top, width, height, 0.5 * (u_range[0] + u_range[1]), 0.5 * (v_range[0] + v_range[1]), scale)


def _to_outer(state: FrameState) -> tuple[np.ndarray, np.ndarray]:
    """(R, t) with p_O = R @ (p_world - t): the world-to-O rotation and O's world origin."""
    T = state.T_world_outer
    return T[:3, :3].T, T[:3, 3]


def _check_rotation(name: str, R: np.ndarray) -> None:
    if not np.allclose(R.T @ R, np.eye(3), atol=1e-6) or np.linalg.det(R) <= 0.0:
        raise ValueError(f"{name} must be orthonormal with determinant +1")


def _inner_axis_in_outer(state: FrameState) -> np.ndarray:
    """Unit direction of the inner pipe's axis (I's +x: world +x unless R_world_inner says otherwise) in O."""
    R, _ = _to_outer(state)
    axis_world = np.array([1.0, 0.0, 0.0]) if state.R_world_inner is None else state.R_world_inner[:, 0]
    axis: np.ndarray = R @ axis_world
    return axis


def _layout(geometry: SceneGeometry, state: FrameState, width: int, height: int) -> _Layout:
    text_h = max(16, round(_TEXT_H_FRAC * height))
    legend_h = max(16, round(_LEGEND_H_FRAC * height))
    body_top = text_h
    body_h = max(height - text_h - legend_h, 8)
    side_w = round(_SIDE_W_FRAC * width)
    end_w = width - side_w

    R, t = _to_outer(state)
    tip = R @ (state.inner_tip_position_m - t)
    axis = _inner_axis_in_outer(state)
    r_o = geometry.outer_surface_radius_m
    a_o = geometry.inner_outer_radius_m

    # Side view window (x, y of O): the mouth region, the tip with 12 cm of the body behind it and 8 cm
    # ahead, the pad once the tip is within 8 cm of it, both pipes' walls at the tip.
    ahead = tip[:2] + 0.08 * axis[:2]
    behind = tip[:2] - 0.12 * axis[:2]
    x_lo = min(-0.06, ahead[0], behind[0])
    x_hi = max(0.18, ahead[0], behind[0])
    y_lo = min(-r_o, tip[1] - a_o, behind[1] - a_o) - 0.03
    y_hi = max(r_o, tip[1] + a_o, behind[1] + a_o) + 0.03
    side = _fit_panel(0, body_top, side_w, body_h, (x_lo, x_hi), (y_lo, y_hi))

    # End view window (y, z of O): both annuli.
    margin = 0.02
    u_lo = min(-r_o, tip[1] - a_o) - margin
    u_hi = max(r_o, tip[1] + a_o) + margin
    v_lo = min(-r_o, tip[2] - a_o) - margin
    v_hi = max(r_o, tip[2] + a_o) + margin
    end = _fit_panel(side_w, body_top, end_w, body_h, (u_lo, u_hi), (v_lo, v_hi))
    return _Layout(text_h=text_h, legend_top=body_top + body_h, side=side, end=end)


def _check_size(width: int, height: int) -> None:
    for name, value in (("width", width), ("height", height)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
            raise ValueError(f"{name}: must be an integer number of pixels, got {value!r}")
        if value < MIN_SIZE_PX:
            raise ValueError(f"{name}: must be >= {MIN_SIZE_PX} px, got {value}")


def _check_inputs(geometry: SceneGeometry, state: FrameState) -> None:
    if not isinstance(geometry, SceneGeometry):
        raise ValueError(f"geometry: must be a SceneGeometry, got {type(geometry).__name__}")
    if not isinstance(state, FrameState):
        raise ValueError(f"state: must be a FrameState, got {type(state).__name__}")


def world_to_pixel(geometry: SceneGeometry, state: FrameState, point_world_m: np.ndarray, view: str = "side",
                   width: int = 640, height: int = 360) -> tuple[float, float]:
    """Pixel (column, row) where ``render_frame`` draws the world point ``point_world_m`` (m).

    ``view="side"`` uses the point's (x, y) in frame O, ``view="end"`` its (y, z). Columns grow to the
    right, rows downwards; pixel (c, r) of the frame is ``frame[int(r), int(c)]``.
    """
    _check_inputs(geometry, state)
    _check_size(width, height)
    p = _as_finite_array("point_world_m", point_world_m, (3,))
    if view not in ("side", "end"):
        raise ValueError(f"view: must be 'side' or 'end', got {view!r}")
    layout = _layout(geometry, state, width, height)
    R, t = _to_outer(state)
    q = R @ (p - t)
    return layout.side.to_px(q[0], q[1]) if view == "side" else layout.end.to_px(q[1], q[2])


def _font(size: int) -> ImageFont.FreeTypeFont | ImageFont.ImageFont:
    try:
        return ImageFont.load_default(size=size)
    except (TypeError, OSError):  # Pillow < 10.1 or no FreeType: the fixed bitmap font
        return ImageFont.load_default()


def _polygon(draw: ImageDraw.ImageDraw, points: list[tuple[float, float]], fill: tuple[int, int, int]) -> None:
    draw.polygon([(round(c), round(r)) for c, r in points], fill=fill)


def _dot(draw: ImageDraw.ImageDraw, c: float, r: float, radius: int, fill: tuple[int, int, int]) -> None:
    c, r = round(c), round(r)
    draw.ellipse((c - radius, r - radius, c + radius, r + radius), fill=fill, outline=(110, 0, 0))


def _arrow(draw: ImageDraw.ImageDraw, start: tuple[float, float], end: tuple[float, float],
           fill: tuple[int, int, int], width: int = 3) -> None:
    """An arrow from ``start`` to ``end`` (pixels); nothing when shorter than a pixel."""
    dc, dr = end[0] - start[0], end[1] - start[1]
    length = math.hypot(dc, dr)
    if length < 1.0:
        return
    uc, ur = dc / length, dr / length
    head = min(9.0, 0.5 * length + 2.0)
    base = (end[0] - uc * head, end[1] - ur * head)
    draw.line([(round(start[0]), round(start[1])), (round(base[0]), round(base[1]))], fill=fill, width=width)
    half = 0.5 * head
    _polygon(draw, [end, (base[0] - ur * half, base[1] + uc * half), (base[0] + ur * half, base[1] - uc * half)], fill)


def _force_arrow_m(force_o: np.ndarray) -> np.ndarray:
    """3D arrow (m) of a force (N): along the force, ARROW_M_PER_N per N of |F|, capped at ARROW_MAX_M."""
    magnitude = float(np.linalg.norm(force_o))
    if magnitude == 0.0:
        return np.zeros(3)
    arrow_m: np.ndarray = force_o / magnitude * min(magnitude * ARROW_M_PER_N, ARROW_MAX_M)
    return arrow_m


def _nice_bar_m(max_m: float) -> float:
    """The longest of 1, 2, 5, 10, 20, 50, 100 cm not above ``max_m`` (at least 1 cm)."""
    best = 0.01
    for cm in (1, 2, 5, 10, 20, 50, 100):
        if cm / 100.0 <= max_m:
            best = cm / 100.0
    return best


def _draw_side(draw: ImageDraw.ImageDraw, panel: _Panel, geometry: SceneGeometry, tip: np.ndarray,
               axis: np.ndarray, contacts: np.ndarray, forces: list[tuple[np.ndarray, str]]) -> None:
    px = panel.to_px
    g = geometry
    # Outer pipe's axis (light) and wall sections: x in [0, L_o], |y| in [R_b, R_o].
    draw.line([px(-10.0, 0.0), px(10.0, 0.0)], fill=COLORS["axis"], width=1)
    for sign in (1.0, -1.0):
        y0, y1 = sign * g.outer_bore_radius_m, sign * g.outer_surface_radius_m
        _polygon(draw, [px(0.0, y0), px(g.outer_length_m, y0), px(g.outer_length_m, y1), px(0.0, y1)],
                 COLORS["outer_wall"])
    # Pad across the bore, at least 3 px thick.
    c0, r0 = px(g.pad_depth_m, g.outer_bore_radius_m)
    _, r1 = px(g.pad_depth_m, -g.outer_bore_radius_m)
    half = max(1, round(0.001 * panel.px_per_m))
    draw.rectangle((round(c0) - half, round(r0), round(c0) + half, round(r1)), fill=COLORS["pad"])
    # Inner pipe's wall sections along its (projected) axis, from the tip back to -L_i.
    u = axis[:2]
    norm = float(np.hypot(u[0], u[1]))
    u = u / norm if norm > 1e-9 else np.array([1.0, 0.0])
    n = np.array([-u[1], u[0]])
    tail = tip[:2] - g.inner_length_m * u
    for sign in (1.0, -1.0):
        a0, a1 = sign * g.inner_hollow_radius_m, sign * g.inner_outer_radius_m
        corners = [tip[:2] + a0 * n, tail + a0 * n, tail + a1 * n, tip[:2] + a1 * n]
        _polygon(draw, [px(float(p[0]), float(p[1])) for p in corners], COLORS["inner_wall"])
    draw.line([px(float(tip[0]), float(tip[1])), px(float(tail[0]), float(tail[1]))], fill=COLORS["axis"], width=1)
    for p in contacts:
        _dot(draw, *px(float(p[0]), float(p[1])), radius=3, fill=COLORS["contact"])
    start = px(float(tip[0]), float(tip[1]))
    for arrow_m, colour in forces:
        _arrow(draw, start, px(float(tip[0] + arrow_m[0]), float(tip[1] + arrow_m[1])), COLORS[colour])


def _draw_end(draw: ImageDraw.ImageDraw, panel: _Panel, geometry: SceneGeometry, tip: np.ndarray,
              contacts: np.ndarray, forces: list[tuple[np.ndarray, str]]) -> None:
    px = panel.to_px
    g = geometry

    def annulus(cu: float, cv: float, r_in: float, r_out: float, colour: tuple[int, int, int]) -> None:
        # A ring (outline only), so that one annulus never erases the other where they overlap.
        c, r = px(cu, cv)
        ro = r_out * panel.px_per_m
        ring = max(1, round((r_out - r_in) * panel.px_per_m))
        draw.ellipse((round(c - ro), round(r - ro), round(c + ro), round(r + ro)), outline=colour, width=ring)

    draw.line([px(-10.0, 0.0), px(10.0, 0.0)], fill=COLORS["axis"], width=1)
    draw.line([px(0.0, -10.0), px(0.0, 10.0)], fill=COLORS["axis"], width=1)
    annulus(0.0, 0.0, g.outer_bore_radius_m, g.outer_surface_radius_m, COLORS["outer_wall"])
    annulus(float(tip[1]), float(tip[2]), g.inner_hollow_radius_m, g.inner_outer_radius_m, COLORS["inner_wall"])
    for p in contacts:
        _dot(draw, *px(float(p[1]), float(p[2])), radius=3, fill=COLORS["contact"])
    start = px(float(tip[1]), float(tip[2]))
    for arrow_m, colour in forces:
        _arrow(draw, start, px(float(tip[1] + arrow_m[1]), float(tip[2] + arrow_m[2])), COLORS[colour])


def render_frame(geometry: SceneGeometry, state: FrameState, width: int = 640, height: int = 360) -> np.ndarray:
    """Draw one instant of the scene (see the module docstring for what a frame shows).

    Args:
        geometry: the pipes' dimensions (m).
        state: the instant to draw (world coordinates, m and N).
        width, height: frame size in pixels, each >= 64.

    Returns:
        An (height, width, 3) uint8 RGB array; the same inputs give the same pixels.

    Raises:
        ValueError: a bad argument, named in the message.
    """
    _check_inputs(geometry, state)
    _check_size(width, height)
    width, height = int(width), int(height)
    layout = _layout(geometry, state, width, height)
    R, t = _to_outer(state)
    tip = R @ (state.inner_tip_position_m - t)
    axis = _inner_axis_in_outer(state)
    contacts = (state.contact_points_world_m - t) @ R.T
    forces_o = {name: R @ getattr(state, name) for name in ("normal_force_n", "friction_force_n", "applied_force_n")}
    side_forces = [(_force_arrow_m(forces_o["applied_force_n"]), "applied_force"),
                   (_force_arrow_m(forces_o["friction_force_n"]), "friction_force"),
                   (_force_arrow_m(forces_o["normal_force_n"]), "normal_force")]
    end_forces = side_forces[1:]

    font_size = max(8, min(13, round(0.036 * height)))
    font = _font(font_size)
    small_px = max(8, font_size - 2)
    small = _font(small_px)

    # Each panel is drawn on its own image so that nothing spills into its neighbour.
    image = Image.new("RGB", (width, height), COLORS["background"])
    for panel, painter in ((layout.side, "side"), (layout.end, "end")):
        sub = Image.new("RGB", (panel.width, panel.height), COLORS["background"])
        local = _Panel(0, 0, panel.width, panel.height, panel.centre_u, panel.centre_v, panel.px_per_m)
        sub_draw = ImageDraw.Draw(sub)
        if painter == "side":
            _draw_side(sub_draw, local, geometry, tip, axis, contacts, side_forces)
            label = "side: x right, y up (sections through the axes)"
        else:
            _draw_end(sub_draw, local, geometry, tip, contacts, end_forces)
            label = "end: looking down -x, y right, z up"
        sub_draw.text((4, 2), label, fill=COLORS["text"], font=small)
        sub_draw.rectangle((0, 0, panel.width - 1, panel.height - 1), outline=COLORS["panel_border"])
        image.paste(sub, (panel.left, panel.top))

    draw = ImageDraw.Draw(image)
    # Text line.
    contact = state.in_collision or len(state.contact_points_world_m) > 0
    fn = float(np.linalg.norm(state.normal_force_n))
    ff = float(np.linalg.norm(state.friction_force_n))
    line = (f"step {state.step}   reward {state.reward:+.4f}   contact {'yes' if contact else 'no'}   "
            f"|F_n| {fn:.2f} N   |F_f| {ff:.2f} N")
    text_row = max(0, (layout.text_h - font_size) // 2 - 1)
    draw.text((6, text_row), line, fill=COLORS["text"], font=font)
    if state.success:
        text_right = 6 + draw.textlength(line, font=font)
        draw.text((round(text_right) + 12, text_row), "SUCCESS", fill=COLORS["success"], font=font)
        draw.rectangle((0, 0, width - 1, height - 1), outline=COLORS["success"], width=3)

    # Legend strip: scale bar (side view), force colours, contact dot.
    mid = layout.legend_top + (height - layout.legend_top) // 2
    bar_m = _nice_bar_m(0.2 * layout.side.width / layout.side.px_per_m)
    bar_px = round(bar_m * layout.side.px_per_m)
    x = 8
    draw.line([(x, mid), (x + bar_px, mid)], fill=COLORS["text"], width=2)
    draw.line([(x, mid - 4), (x, mid + 4)], fill=COLORS["text"], width=1)
    draw.line([(x + bar_px, mid - 4), (x + bar_px, mid + 4)], fill=COLORS["text"], width=1)
    x += bar_px + 5
    bar_text = f"{bar_m * 100:.0f} cm"
    draw.text((x, mid - small_px // 2 - 1), bar_text, fill=COLORS["text"], font=small)
    x += round(draw.textlength(bar_text, font=small)) + 14
    for colour, text in (("normal_force", "normal"), ("friction_force", "friction"), ("applied_force", "applied")):
        draw.line([(x, mid), (x + 14, mid)], fill=COLORS[colour], width=3)
        x += 18
        draw.text((x, mid - small_px // 2 - 1), text, fill=COLORS["text"], font=small)
        x += round(draw.textlength(text, font=small)) + 10
    scale_text = f"({ARROW_M_PER_N * 100:.0f} cm/N, max {ARROW_MAX_M * 100:.0f} cm)"
    draw.text((x, mid - small_px // 2 - 1), scale_text, fill=COLORS["text"], font=small)
    x += round(draw.textlength(scale_text, font=small)) + 14
    _dot(draw, x + 3, mid, radius=3, fill=COLORS["contact"])
    draw.text((x + 11, mid - small_px // 2 - 1), "contact", fill=COLORS["text"], font=small)
    return np.array(image, dtype=np.uint8)  # a copy of the pixels


def _check_frames(frames: Sequence[np.ndarray]) -> list[np.ndarray]:
    if isinstance(frames, np.ndarray) and frames.ndim == 4:
        frames = list(frames)
    if not isinstance(frames, Sequence) or isinstance(frames, (str, bytes)) or len(frames) == 0:
        raise ValueError("frames: must be a non-empty sequence of (H, W, 3) uint8 arrays")
    out: list[np.ndarray] = []
    for i, frame in enumerate(frames):
        arr = np.asarray(frame)
        if arr.dtype != np.uint8 or arr.ndim != 3 or arr.shape[2] != 3:
            raise ValueError(f"frames: frame {i} must be an (H, W, 3) uint8 array, got {arr.dtype} {arr.shape}")
        if out and arr.shape != out[0].shape:
            raise ValueError(f"frames: frame {i} has shape {arr.shape}, frame 0 has {out[0].shape}")
        out.append(np.ascontiguousarray(arr))
    return out


def write_episode(frames: Sequence[np.ndarray], path: str | os.PathLike[str], fps: int = 25) -> Path:
    """Write frames from ``render_frame`` as an animation; the format follows the suffix of ``path``.

    * ``.gif``: with Pillow, looping, each frame shown 1/fps s (GIF stores centiseconds, so the delay is
      rounded to 10 ms). Pillow merges a frame identical to the one before it into that one (adding its
      delay), so the file may hold fewer frames than given while playing as long.
    * ``.mp4``: H.264 through ``imageio`` with its ffmpeg plugin (``pip install "imageio[ffmpeg]"``);
      without them a RuntimeError says so (or use ``.gif``). imageio scales an odd width or height up
      to even (with a warning); the default 640 x 360 needs no change.

    Args:
        frames: non-empty sequence of (H, W, 3) uint8 arrays of one shape.
        path: output file; its directory must exist.
        fps: frames per second, an integer >= 1.

    Returns:
        ``path`` as a Path.

    Raises:
        ValueError: bad frames, fps or suffix (named in the message).
        RuntimeError: ``.mp4`` requested without imageio and imageio-ffmpeg.
    """
    checked = _check_frames(frames)
    if isinstance(fps, bool) or not isinstance(fps, (int, np.integer)) or fps < 1:
        raise ValueError(f"fps: must be an integer >= 1, got {fps!r}")
    out = Path(path)
    suffix = out.suffix.lower()
    if suffix == ".gif":
        images = [Image.fromarray(f) for f in checked]
        images[0].save(out, format="GIF", save_all=True, append_images=images[1:],
                       duration=max(10, round(1000 / int(fps))), loop=0)
        return out
    if suffix == ".mp4":
        try:
            import imageio.v2 as imageio  # optional dependency
            import imageio_ffmpeg  # type: ignore[import-not-found]  # noqa: F401  (ffmpeg plugin for .mp4)
        except ImportError as exc:
            raise RuntimeError(
                "write_episode: writing .mp4 needs imageio with ffmpeg; install it with "
                "pip install 'imageio[ffmpeg]', or write a .gif instead") from exc
        writer = imageio.get_writer(str(out), format="FFMPEG", mode="I", fps=int(fps), codec="libx264",
                                    macro_block_size=2)
        try:
            for f in checked:
                writer.append_data(f)
        finally:
            writer.close()
        return out
    raise ValueError(f"path: suffix must be .gif or .mp4, got {out.suffix!r}")
