"""The one drawing of the pipe-insertion scene in a viser 3-D view (every source draws through it).

What is drawn (world frame, metres, viser's +z up):

- the outer pipe (grey, half-transparent tube, frame O at ``T_world_outer``, mouth at x = 0 of O, bore R_b,
  surface R_o) and its success pad (green disc across the bore at x = pad depth);
- the inner pipe (blue tube, frame I, tip centre at the handle position, body towards -x of I; I is
  axis-aligned with the world in the 3-DOF task and tilts with the pipe in the 6-DOF task);
- the contact points (red spheres, up to ``MAX_CONTACT_SPHERES``: the 6-DOF task's two-point contact) while
  the pipes touch;
- three arrows from the tip centre: F_normal (purple), F_friction (teal) and the feedback force rendered
  to the operator (orange). Length: ``ARROW_M_PER_N`` per newton, capped at ``ARROW_MAX_M`` (those of
  :mod:`hapticsim.render`); colour: from pale (0 N) to the full hue at ``full_colour_n`` and above
  (:func:`magnitude_colour`), so the colour says how hard and the hue says which force;
- optionally the 64 visual rays (green: hit the outer pipe, yellow: the pad, grey: nothing; each drawn to
  its hit distance);
- the teleoperation target (a small yellow sphere) when the frame carries one.

The pure functions (:func:`tube_mesh`, :func:`force_arrows`, :func:`ray_segments`) are tested without a
browser; :class:`SceneDrawer` only hands their results to viser.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from hapticsim import _core
from hapticsim.render import ARROW_M_PER_N, ARROW_MAX_M, COLORS, SceneGeometry
from hapticsim.viewer.frames import ViewFrame

OUTER_COLOUR = (150, 156, 168)
OUTER_OPACITY = 0.55  # see the inner pipe and the contact inside the bore
INNER_COLOUR = COLORS["inner_wall"]
PAD_COLOUR = COLORS["pad"]
CONTACT_COLOUR = COLORS["contact"]
TARGET_COLOUR = (240, 200, 0)
FORCE_COLOURS: dict[str, tuple[int, int, int]] = {
    "normal": COLORS["normal_force"], "friction": COLORS["friction_force"], "feedback": COLORS["applied_force"]}
RAY_COLOURS = {"outer": (40, 170, 60), "pad": (230, 200, 0), "none": (170, 170, 170)}
BACKGROUND = (255, 255, 255)
MAX_CONTACT_SPHERES = 4  # contact points drawn at once (the 6-DOF task's wrench has a few; the 3-DOF one)


def tube_mesh(inner_radius_m: float, outer_radius_m: float, x0_m: float, x1_m: float, segments: int = 48
              ) -> tuple[np.ndarray, np.ndarray]:
    """A closed hollow cylinder along x from x0 to x1 (vertices (V, 3) float32, faces (F, 3) uint32):
    outer surface, inner surface and the two annular end faces, outward-facing triangles."""
    if not 0.0 < inner_radius_m < outer_radius_m or not x0_m < x1_m:
        raise ValueError(f"tube_mesh: need 0 < inner < outer radius and x0 < x1, got {inner_radius_m}, "
                         f"{outer_radius_m}, {x0_m}, {x1_m}")
    a = np.linspace(0.0, 2.0 * np.pi, segments, endpoint=False)
    c, s = np.cos(a), np.sin(a)
    rings = []
    for x, r in ((x0_m, outer_radius_m), (x1_m, outer_radius_m), (x0_m, inner_radius_m), (x1_m, inner_radius_m)):
        rings.append(np.stack([np.full(segments, x), r * c, r * s], axis=1))
    vertices = np.concatenate(rings).astype(np.float32)
    o0, o1, i0, i1 = (k * segments for k in range(4))
    faces = []
    for j in range(segments):
        k = (j + 1) % segments
        faces += [(o0 + j, o0 + k, o1 + k), (o0 + j, o1 + k, o1 + j)]      # outer surface (normal out)
        faces += [(i0 + j, i1 + k, i0 + k), (i0 + j, i1 + j, i1 + k)]      # inner surface (normal in)
        faces += [(o0 + j, i0 + k, o0 + k), (o0 + j, i0 + j, i0 + k)]      # end x0 (normal -x)
        faces += [(o1 + j, o1 + k, i1 + k), (o1 + j, i1 + k, i1 + j)]      # end x1 (normal +x)
    return vertices, np.asarray(faces, dtype=np.uint32)


def disc_mesh(radius_m: float, x_m: float, thickness_m: float = 0.004, segments: int = 48
              ) -> tuple[np.ndarray, np.ndarray]:
    """A thin solid disc (the pad) across the bore, front face at x_m."""
    return tube_mesh(radius_m * 1e-3, radius_m, x_m, x_m + thickness_m, segments)


def magnitude_colour(base: tuple[int, int, int], magnitude_n: float, full_colour_n: float) -> tuple[int, int, int]:
    """`base` blended from pale (25 % of the hue at 0 N) to the full hue at `full_colour_n` and above."""
    t = float(np.clip(magnitude_n / full_colour_n, 0.0, 1.0)) if full_colour_n > 0 else 1.0
    w = 0.25 + 0.75 * t
    return tuple(int(round(w * b + (1.0 - w) * 255.0)) for b in base)  # type: ignore[return-value]


def arrow_vector_m(force_n: np.ndarray) -> np.ndarray:
    """The drawn arrow for a force: along it, ARROW_M_PER_N per newton, at most ARROW_MAX_M long."""
    f = np.asarray(force_n, dtype=np.float64)
    magnitude = float(np.linalg.norm(f))
    if magnitude == 0.0:
        return np.zeros(3)
    return f / magnitude * min(magnitude * ARROW_M_PER_N, ARROW_MAX_M)


@dataclass(frozen=True)
class Arrow:
    kind: str
    start_m: np.ndarray
    end_m: np.ndarray
    magnitude_n: float
    colour: tuple[int, int, int]


def force_arrows(frame: ViewFrame, full_colour_n: float = 50.0, min_force_n: float = 1e-3) -> list[Arrow]:
    """The frame's force arrows from the tip centre (forces under `min_force_n` are not drawn)."""
    out = []
    for kind, force in (("normal", frame.normal_force_n), ("friction", frame.friction_force_n),
                        ("feedback", frame.feedback_force_n)):
        magnitude = float(np.linalg.norm(force))
        if magnitude < min_force_n:
            continue
        start = np.asarray(frame.tip_position_m, dtype=np.float64)
        out.append(Arrow(kind, start, start + arrow_vector_m(force), magnitude,
                         magnitude_colour(FORCE_COLOURS[kind], magnitude, full_colour_n)))
    return out


def ray_segments(frame: ViewFrame, directions_inner: np.ndarray, max_range_m: float
                 ) -> tuple[np.ndarray, np.ndarray]:
    """(64, 2, 3) world segments of the visual rays from the tip to their hit (or full range), and their
    (64, 2, 3) uint8 colours. The inner pipe's frame I is axis-aligned with the world."""
    if frame.visual_rays is None:
        return np.zeros((0, 2, 3)), np.zeros((0, 2, 3), dtype=np.uint8)
    rays = np.asarray(frame.visual_rays)
    length = np.where(rays[:, 2] > 0.5, max_range_m, rays[:, 3])
    start = np.broadcast_to(frame.tip_position_m, (len(rays), 3))
    end = start + directions_inner * length[:, None]
    colours = np.where(rays[:, 0:1] > 0.5, RAY_COLOURS["outer"],
                       np.where(rays[:, 1:2] > 0.5, RAY_COLOURS["pad"], RAY_COLOURS["none"]))
    colours = np.repeat(colours[:, None, :], 2, axis=1).astype(np.uint8)
    return np.stack([start, end], axis=1), colours


def camera_pose(T_world_outer: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The initial camera (position, look-at) for a scene: beside and above the mouth, looking at a point
    0.1 m inside it, so the mouth, the pad and the inner pipe's approach are all in view."""
    T = np.asarray(T_world_outer, dtype=np.float64)
    mouth = T[:3, 3]
    look_at = mouth + T[:3, :3] @ np.array([0.1, 0.0, 0.0])
    return look_at + np.array([-0.25, -0.85, 0.40]), look_at


def _wxyz(R: np.ndarray) -> tuple[float, float, float, float]:
    import viser.transforms as vtf

    return tuple(float(v) for v in vtf.SO3.from_matrix(np.asarray(R, dtype=np.float64)).wxyz)  # type: ignore


class SceneDrawer:
    """Draws ViewFrames into a viser server's scene (all clients)."""

    def __init__(self, server: Any, geometry: SceneGeometry, show_rays: bool = False,
                 full_colour_n: float = 50.0, visual_params: _core.VisualSensorParams | None = None) -> None:
        self.server = server
        self.geometry = geometry
        self.full_colour_n = float(full_colour_n)
        self.show_rays = bool(show_rays)
        params = visual_params if visual_params is not None else _core.VisualSensorParams()
        self.ray_directions = np.asarray(_core.RayCaster.visual_ray_directions(params), dtype=np.float64)
        self.ray_range_m = float(params.max_range_m)
        scene = server.scene
        scene.configure_default_lights(cast_shadow=False)  # shadows say nothing here and cost a lot in software GL
        g = geometry
        flat = {"cast_shadow": False, "receive_shadow": False}
        v, f = tube_mesh(g.outer_bore_radius_m, g.outer_surface_radius_m, 0.0, g.outer_length_m)
        self.outer = scene.add_mesh_simple("/outer", v, f, color=OUTER_COLOUR, side="double", opacity=OUTER_OPACITY,
                                            **flat)
        v, f = disc_mesh(g.outer_bore_radius_m, g.pad_depth_m)
        self.pad = scene.add_mesh_simple("/outer/pad", v, f, color=PAD_COLOUR, side="double", **flat)
        v, f = tube_mesh(g.inner_hollow_radius_m, g.inner_outer_radius_m, -g.inner_length_m, 0.0)
        self.inner = scene.add_mesh_simple("/inner", v, f, color=INNER_COLOUR, side="double", **flat)
        self.contacts = [scene.add_icosphere(f"/contact/{k}", radius=0.008, color=CONTACT_COLOUR, visible=False,
                                             **flat) for k in range(MAX_CONTACT_SPHERES)]
        self.target = scene.add_icosphere("/target_marker", radius=0.01, color=TARGET_COLOUR, visible=False,
                                          **flat)
        self.arrows = {kind: scene.add_arrows(f"/forces/{kind}", np.zeros((1, 2, 3)), FORCE_COLOURS[kind],
                                              shaft_radius=0.004, head_radius=0.01, head_length=0.02,
                                              visible=False)
                       for kind in FORCE_COLOURS}
        self.rays = scene.add_line_segments("/rays", np.zeros((1, 2, 3)), np.zeros((1, 2, 3), dtype=np.uint8),
                                            thickness=0.002, visible=False)
        self._outer_pose: np.ndarray | None = None
        self._inner_rotation: np.ndarray | None = None
        self.frames_drawn = 0

    def set_camera(self, T_world_outer: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        position, look_at = camera_pose(T_world_outer)
        self.server.initial_camera.position = tuple(float(x) for x in position)
        self.server.initial_camera.look_at = tuple(float(x) for x in look_at)
        self.server.initial_camera.up = (0.0, 0.0, 1.0)
        return position, look_at

    def draw(self, frame: ViewFrame) -> None:
        """Update every drawn element to `frame` (batched by viser into its ~60 Hz messages)."""
        with self.server.atomic():
            T = np.asarray(frame.T_world_outer)
            if self._outer_pose is None or not np.array_equal(T, self._outer_pose):
                self.outer.position = tuple(float(x) for x in T[:3, 3])
                self.outer.wxyz = _wxyz(T[:3, :3])
                self._outer_pose = T.copy()
            self.inner.position = tuple(float(x) for x in frame.tip_position_m)
            R_inner = np.eye(3) if frame.R_world_inner is None else np.asarray(frame.R_world_inner)
            if self._inner_rotation is None or not np.array_equal(R_inner, self._inner_rotation):
                self.inner.wxyz = _wxyz(R_inner)
                self._inner_rotation = R_inner.copy()
            points = frame.contact_points_world_m
            for k, sphere in enumerate(self.contacts):
                if k < len(points):
                    sphere.position = tuple(float(x) for x in points[k])
                sphere.visible = k < len(points)
            if frame.target_position_m is not None:
                self.target.position = tuple(float(x) for x in frame.target_position_m)
                self.target.visible = True
            drawn = {a.kind: a for a in force_arrows(frame, self.full_colour_n)}
            for kind, handle in self.arrows.items():
                arrow = drawn.get(kind)
                if arrow is None:
                    handle.visible = False
                    continue
                handle.points = np.stack([arrow.start_m, arrow.end_m])[None].astype(np.float32)
                handle.colors = np.asarray(arrow.colour, dtype=np.uint8)
                handle.visible = True
            if self.show_rays and frame.visual_rays is not None:
                points, colours = ray_segments(frame, self.ray_directions, self.ray_range_m)
                self.rays.points = points.astype(np.float32)
                self.rays.colors = colours
                self.rays.visible = True
            else:
                self.rays.visible = False
        self.frames_drawn += 1
