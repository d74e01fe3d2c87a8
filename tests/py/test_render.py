"""Scene rendering (``hapticsim/render.py``): frames, pixel placement, episode files, input checks.

The module is loaded from its file so that these tests run without the compiled ``hapticsim._core``.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest
from PIL import Image


def _load_render() -> ModuleType:
    path = Path(__file__).resolve().parents[2] / "python" / "hapticsim" / "render.py"
    name = "_hapticsim_render_under_test"
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # dataclasses look the module up while the class is built
    spec.loader.exec_module(module)
    return module


render = _load_render()
GEOM = render.SceneGeometry()
W, H = 640, 360


def _state(T_world_outer: np.ndarray | None = None, tip: tuple[float, float, float] = (-0.1, 0.0, 0.0),
           contacts: np.ndarray | list | None = None, normal: tuple[float, float, float] = (0.0, 0.0, 0.0),
           friction: tuple[float, float, float] = (0.0, 0.0, 0.0),
           applied: tuple[float, float, float] = (0.0, 0.0, 0.0), **kwargs: object):
    return render.FrameState(
        T_world_outer=np.eye(4) if T_world_outer is None else T_world_outer,
        inner_tip_position_m=np.array(tip),
        contact_points_world_m=np.zeros((0, 3)) if contacts is None else contacts,
        normal_force_n=np.array(normal), friction_force_n=np.array(friction), applied_force_n=np.array(applied),
        **kwargs)


def _translation(x: float, y: float, z: float) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def _pixel(frame: np.ndarray, geometry, state, point, view: str = "side") -> tuple[int, int, int]:
    col, row = render.world_to_pixel(geometry, state, np.array(point, dtype=float), view=view,
                                     width=frame.shape[1], height=frame.shape[0])
    return tuple(int(v) for v in frame[int(row), int(col)])


def _count(frame: np.ndarray, colour: tuple[int, int, int]) -> int:
    return int(np.all(frame == np.array(colour, dtype=np.uint8), axis=2).sum())


def test_shape_dtype_and_sizes() -> None:
    frame = render.render_frame(GEOM, _state())
    assert frame.shape == (H, W, 3) and frame.dtype == np.uint8
    small = render.render_frame(GEOM, _state(), width=64, height=80)
    assert small.shape == (80, 64, 3)
    # Not a blank image: the walls of both pipes are drawn.
    assert _count(frame, render.COLORS["outer_wall"]) > 1000
    assert _count(frame, render.COLORS["inner_wall"]) > 1000


def test_deterministic() -> None:
    state = _state(tip=(0.2, 0.004, -0.002), contacts=[[0.15, 0.06, 0.0]], normal=(0.0, -8.0, 0.0),
                   friction=(-2.0, 0.0, 0.0), applied=(5.0, 3.0, 0.0), step=17, reward=-0.25, in_collision=True)
    a = render.render_frame(GEOM, state)
    b = render.render_frame(GEOM, state)
    c = render.render_frame(GEOM, _state(tip=(0.2, 0.004, -0.002), contacts=[[0.15, 0.06, 0.0]],
                                         normal=(0.0, -8.0, 0.0), friction=(-2.0, 0.0, 0.0),
                                         applied=(5.0, 3.0, 0.0), step=17, reward=-0.25, in_collision=True))
    assert np.array_equal(a, b) and np.array_equal(a, c)


def test_outer_wall_and_bore_pixels() -> None:
    state = _state(tip=(-0.25, 0.0, 0.0))  # inner pipe well outside: the mouth region is clear
    frame = render.render_frame(GEOM, state)
    wall = render.COLORS["outer_wall"]
    mid_wall = 0.5 * (GEOM.outer_bore_radius_m + GEOM.outer_surface_radius_m)
    for y in (mid_wall, -mid_wall):
        assert _pixel(frame, GEOM, state, (0.05, y, 0.0)) == wall
    assert _pixel(frame, GEOM, state, (0.05, 0.0, 0.0)) != wall  # the bore
    assert _pixel(frame, GEOM, state, (0.05, 0.03, 0.0)) == render.COLORS["background"]
    assert _pixel(frame, GEOM, state, (-0.02, mid_wall, 0.0)) != wall  # before the mouth
    assert _pixel(frame, GEOM, state, (0.05, GEOM.outer_surface_radius_m + 0.01, 0.0)) != wall  # outside
    # End view: the outer annulus at the origin, its bore empty.
    assert _pixel(frame, GEOM, state, (0.0, mid_wall, 0.0), view="end") == wall
    assert _pixel(frame, GEOM, state, (0.0, 0.0, -mid_wall), view="end") == wall
    assert _pixel(frame, GEOM, state, (0.0, 0.0, 0.0), view="end") != wall


def test_mapping_is_equal_scale_with_y_and_z_up() -> None:
    state = _state(tip=(0.1, 0.0, 0.0))
    c0, r0 = render.world_to_pixel(GEOM, state, np.zeros(3))
    cx, rx = render.world_to_pixel(GEOM, state, np.array([0.1, 0.0, 0.0]))
    cy, ry = render.world_to_pixel(GEOM, state, np.array([0.0, 0.1, 0.0]))
    assert cx - c0 > 50 and rx == pytest.approx(r0)
    assert r0 - ry == pytest.approx(cx - c0) and cy == pytest.approx(c0)  # y up, same scale as x
    e0 = render.world_to_pixel(GEOM, state, np.zeros(3), view="end")
    ey = render.world_to_pixel(GEOM, state, np.array([0.0, 0.05, 0.0]), view="end")
    ez = render.world_to_pixel(GEOM, state, np.array([0.0, 0.0, 0.05]), view="end")
    assert ey[0] > e0[0] and ey[1] == pytest.approx(e0[1])  # y to the right
    assert ez[1] < e0[1] and ez[0] == pytest.approx(e0[0])  # z up
    assert c0 < W * 0.7 < e0[0]  # side view left, end view right


def test_inner_pipe_pixels_and_motion() -> None:
    wall = render.COLORS["inner_wall"]
    mid = 0.5 * (GEOM.inner_hollow_radius_m + GEOM.inner_outer_radius_m)
    state = _state(tip=(0.1, 0.002, 0.0))
    frame = render.render_frame(GEOM, state)
    assert _pixel(frame, GEOM, state, (0.05, 0.002 + mid, 0.0)) == wall
    assert _pixel(frame, GEOM, state, (0.05, 0.002 - mid, 0.0)) == wall
    assert _pixel(frame, GEOM, state, (0.05, 0.002, 0.0)) != wall  # the hollow
    assert _pixel(frame, GEOM, state, (0.13, 0.002 + mid, 0.0)) != wall  # ahead of the tip
    assert _pixel(frame, GEOM, state, (0.0, 0.002 + mid, 0.0), view="end") == wall
    moved = _state(tip=(0.3, 0.002, 0.0))
    moved_frame = render.render_frame(GEOM, moved)
    assert not np.array_equal(frame, moved_frame)
    assert _pixel(moved_frame, GEOM, moved, (0.25, 0.002 + mid, 0.0)) == wall
    # A sideways (z) move shows in the end view.
    lifted = _state(tip=(0.1, 0.002, 0.004))
    lifted_frame = render.render_frame(GEOM, lifted)
    end_left = int(W * render._SIDE_W_FRAC) + 2
    assert not np.array_equal(frame[:, end_left:], lifted_frame[:, end_left:])


def test_a_tilted_inner_pipe_is_drawn_along_its_axis() -> None:
    # The 6-DOF task's pipe, tilted 3 deg about z: its wall 0.12 m behind the tip lies 0.12 sin 3 deg = 6.3 mm
    # off the untilted wall in the side view (x, y of O).
    wall = render.COLORS["inner_wall"]
    mid = 0.5 * (GEOM.inner_hollow_radius_m + GEOM.inner_outer_radius_m)
    a = np.radians(3.0)
    Rz = np.array([[np.cos(a), -np.sin(a), 0.0], [np.sin(a), np.cos(a), 0.0], [0.0, 0.0, 1.0]])
    straight = _state(tip=(-0.02, 0.0, 0.0))
    tilted = _state(tip=(-0.02, 0.0, 0.0), R_world_inner=Rz)
    np.testing.assert_allclose(render._inner_axis_in_outer(tilted), Rz[:, 0])
    np.testing.assert_array_equal(render._inner_axis_in_outer(_state(R_world_inner=np.eye(3))),
                                  render._inner_axis_in_outer(straight))
    frame, tilted_frame = render.render_frame(GEOM, straight), render.render_frame(GEOM, tilted)
    behind = np.array([-0.02, 0.0, 0.0]) - 0.12 * Rz[:, 0]
    on_tilted_wall = behind + mid * Rz[:, 1]
    assert _pixel(tilted_frame, GEOM, tilted, on_tilted_wall) == wall
    assert _pixel(frame, GEOM, straight, on_tilted_wall) != wall


def test_drawn_in_the_outer_frame() -> None:
    # Moving both pipes together by a world translation leaves the picture unchanged ...
    base = _state(tip=(0.2, 0.003, -0.001), contacts=[[0.18, 0.06, 0.0]], normal=(0.0, -5.0, 0.0))
    shift = np.array([0.4, -0.15, 0.25])
    shifted = _state(T_world_outer=_translation(*shift), tip=tuple(np.array([0.2, 0.003, -0.001]) + shift),
                     contacts=[np.array([0.18, 0.06, 0.0]) + shift], normal=(0.0, -5.0, 0.0))
    assert np.array_equal(render.render_frame(GEOM, base), render.render_frame(GEOM, shifted))
    # ... while the outer pipe's pose alone moves the inner pipe relative to it.
    state = _state(T_world_outer=_translation(0.0, -0.1, 0.0), tip=(0.1, 0.0, 0.0))
    frame = render.render_frame(GEOM, state)
    mid = 0.5 * (GEOM.inner_hollow_radius_m + GEOM.inner_outer_radius_m)
    assert _pixel(frame, GEOM, state, (0.05, mid, 0.0)) == render.COLORS["inner_wall"]
    c_outer, _ = render.world_to_pixel(GEOM, state, np.array([0.0, -0.1, 0.0]), view="end")
    c_inner, _ = render.world_to_pixel(GEOM, state, np.array([0.0, 0.0, 0.0]), view="end")
    assert c_inner > c_outer  # the inner pipe is +0.1 m in y of O: to the right in the end view


def test_contact_dots_only_with_contacts() -> None:
    red = render.COLORS["contact"]
    legend_top = H - max(16, round(render._LEGEND_H_FRAC * H))
    without = render.render_frame(GEOM, _state(tip=(0.2, 0.005, 0.0), in_collision=True))
    assert _count(without[:legend_top], red) == 0
    point = (0.15, GEOM.outer_bore_radius_m, 0.0)
    state = _state(tip=(0.2, 0.005, 0.0), contacts=np.array([point]), in_collision=True)
    frame = render.render_frame(GEOM, state)
    assert _count(frame[:legend_top], red) >= 2 * 15  # a dot in each view
    assert _pixel(frame, GEOM, state, point) == red
    assert _pixel(frame, GEOM, state, point, view="end") == red
    assert _count(frame[:legend_top], red) < _count(
        render.render_frame(GEOM, _state(tip=(0.2, 0.005, 0.0), contacts=[point, (0.1, -0.06, 0.0)]))[:legend_top],
        red)


@pytest.mark.parametrize("name", ["normal_force", "friction_force", "applied_force"])
def test_force_arrow_pixels(name: str) -> None:
    colour = render.COLORS[name]
    legend_top = H - max(16, round(render._LEGEND_H_FRAC * H))
    tip = (0.2, 0.0, 0.0)
    none = render.render_frame(GEOM, _state(tip=tip))
    assert _count(none[:legend_top], colour) == 0
    force = {"normal": (0.0, -10.0, 0.0), "friction": (0.0, -10.0, 0.0), "applied": (0.0, -10.0, 0.0)}
    key = name.split("_")[0]
    state = _state(tip=tip, **{key: force[key]})
    frame = render.render_frame(GEOM, state)
    assert _count(frame[:legend_top], colour) > 50
    # The arrow runs from the tip towards -y: 10 N is 10 cm; its middle (5 cm below the tip) is coloured.
    assert _pixel(frame, GEOM, state, (0.2, -0.05, 0.0)) == colour
    assert _pixel(frame, GEOM, state, (0.2, +0.05, 0.0)) != colour
    # Arrow length grows with the force up to the cap.
    bigger = render.render_frame(GEOM, _state(tip=tip, **{key: (0.0, -15.0, 0.0)}))
    assert _count(bigger[:legend_top], colour) > _count(frame[:legend_top], colour)


def test_text_line_success_marks_frame() -> None:
    plain = render.render_frame(GEOM, _state(tip=(0.5, 0.0, 0.0), step=5))
    success = render.render_frame(GEOM, _state(tip=(0.5, 0.0, 0.0), step=5, success=True))
    green = render.COLORS["success"]
    assert _count(plain, green) == 0
    assert _count(success, green) > 2 * (W + H)  # the border plus the word
    other_step = render.render_frame(GEOM, _state(tip=(0.5, 0.0, 0.0), step=6))
    text_h = max(16, round(render._TEXT_H_FRAC * H))
    assert not np.array_equal(plain[:text_h], other_step[:text_h])
    assert np.array_equal(plain[text_h:], other_step[text_h:])


def test_write_gif_frame_count(tmp_path: Path) -> None:
    frames = [render.render_frame(GEOM, _state(tip=(-0.2 + 0.05 * k, 0.0, 0.0), step=k), width=160, height=96)
              for k in range(5)]
    out = render.write_episode(frames, tmp_path / "episode.gif", fps=10)
    assert out == tmp_path / "episode.gif" and out.is_file()
    with Image.open(out) as gif:
        assert gif.format == "GIF"
        assert gif.n_frames == 5
        assert gif.size == (160, 96)
        assert gif.info["duration"] == 100
        gif.seek(3)
        assert not np.array_equal(np.asarray(gif.convert("RGB")), np.zeros((96, 160, 3), np.uint8))


def test_write_mp4_without_imageio(tmp_path: Path) -> None:
    if importlib.util.find_spec("imageio") is not None and importlib.util.find_spec("imageio_ffmpeg") is not None:
        pytest.skip("imageio with ffmpeg is installed")
    frame = render.render_frame(GEOM, _state(), width=64, height=64)
    with pytest.raises(RuntimeError, match=r"imageio\[ffmpeg\].*\.gif"):
        render.write_episode([frame], tmp_path / "episode.mp4")


def test_write_episode_rejects_bad_input(tmp_path: Path) -> None:
    frame = render.render_frame(GEOM, _state(), width=64, height=64)
    with pytest.raises(ValueError, match="frames"):
        render.write_episode([], tmp_path / "a.gif")
    with pytest.raises(ValueError, match="frames"):
        render.write_episode([frame.astype(np.float32)], tmp_path / "a.gif")
    with pytest.raises(ValueError, match="frames"):
        render.write_episode([frame, frame[:32]], tmp_path / "a.gif")
    with pytest.raises(ValueError, match="fps"):
        render.write_episode([frame], tmp_path / "a.gif", fps=0)
    with pytest.raises(ValueError, match="path"):
        render.write_episode([frame], tmp_path / "a.avi")


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("T_world_outer", np.eye(3)),
        ("T_world_outer", np.full((4, 4), np.nan)),
        ("T_world_outer", np.diag([2.0, 1.0, 1.0, 1.0])),
        ("T_world_outer", np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [1, 0, 0, 1]], dtype=float)),
        ("inner_tip_position_m", np.array([0.0, np.inf, 0.0])),
        ("inner_tip_position_m", np.zeros(2)),
        ("contact_points_world_m", np.zeros((2, 2))),
        ("contact_points_world_m", np.array([[0.0, np.nan, 0.0]])),
        ("normal_force_n", np.zeros(4)),
        ("friction_force_n", np.array([np.nan, 0.0, 0.0])),
        ("applied_force_n", "push"),
        ("reward", float("nan")),
        ("step", 1.5),
        ("R_world_inner", np.diag([1.0, 1.0, -1.0])),
        ("R_world_inner", np.eye(4)),
    ],
)
def test_frame_state_rejects_bad_fields(field: str, value: object) -> None:
    kwargs = {
        "T_world_outer": np.eye(4), "inner_tip_position_m": np.zeros(3), "contact_points_world_m": np.zeros((0, 3)),
        "normal_force_n": np.zeros(3), "friction_force_n": np.zeros(3), "applied_force_n": np.zeros(3),
    }
    kwargs[field] = value
    with pytest.raises(ValueError, match=field):
        render.FrameState(**kwargs)


def test_frame_state_copies_and_accepts_lists() -> None:
    tip = np.array([0.1, 0.0, 0.0])
    state = render.FrameState(np.eye(4).tolist(), tip, [], [0, 0, 0], [0, 0, 0], [1, 0, 0])
    tip[0] = 9.0
    assert state.inner_tip_position_m[0] == 0.1
    assert state.contact_points_world_m.shape == (0, 3)
    with pytest.raises(ValueError):
        state.inner_tip_position_m[0] = 1.0  # read-only


@pytest.mark.parametrize(
    ("field", "value"),
    [("outer_bore_radius_m", 0.0), ("outer_surface_radius_m", 0.05), ("inner_hollow_radius_m", 0.06),
     ("pad_depth_m", 0.9), ("inner_length_m", float("inf")), ("outer_length_m", "long")],
)
def test_scene_geometry_rejects_bad_fields(field: str, value: object) -> None:
    with pytest.raises(ValueError, match=field):
        render.SceneGeometry(**{field: value})


def test_render_frame_rejects_bad_arguments() -> None:
    state = _state()
    with pytest.raises(ValueError, match="width"):
        render.render_frame(GEOM, state, width=63)
    with pytest.raises(ValueError, match="height"):
        render.render_frame(GEOM, state, height=10)
    with pytest.raises(ValueError, match="width"):
        render.render_frame(GEOM, state, width=100.0)
    with pytest.raises(ValueError, match="state"):
        render.render_frame(GEOM, {"T_world_outer": np.eye(4)})
    with pytest.raises(ValueError, match="geometry"):
        render.render_frame(None, state)
    with pytest.raises(ValueError, match="point_world_m"):
        render.world_to_pixel(GEOM, state, np.zeros(2))
    with pytest.raises(ValueError, match="view"):
        render.world_to_pixel(GEOM, state, np.zeros(3), view="top")
