"""A scripted insertion that passes through every contact phase (used by the demo and benchmarks).

The path is kinematic (prescribed inner-pipe poses, one per 1 kHz tick) in the outer pipe's frame O:
free approach with a lateral offset, tip pressed on the rim face, slide across the rim to the bore
edge, drop in, insert while pressed on one side of the bore wall, a tilt that presses two opposite
sides at once, back to coaxial, free insertion to the success pad.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hapticsim._core import PipeScene


@dataclass(frozen=True)
class Segment:
    name: str
    ticks: int


def _pose(x: float, y: float, z: float = 0.0, tilt_rad: float = 0.0) -> np.ndarray:
    """Inner-pipe pose in O: translation (x, y, z), rotated by tilt_rad about O's z axis."""
    c, s = np.cos(tilt_rad), np.sin(tilt_rad)
    pose = np.eye(4)
    pose[:3, :3] = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
    pose[:3, 3] = (x, y, z)
    return pose


def scripted_insertion(scene: PipeScene, press_m: float = 2e-4) -> tuple[np.ndarray, list[Segment]]:
    """Return (poses (N, 4, 4) of frame I in frame O, the named phase segments in order).

    press_m is how far the scripted path pushes into a surface while it presses on it (m).
    """
    c = scene.radial_clearance_m
    # 30 mm off axis the inner pipe's tip face (out to 85 mm from O's axis) lands on the rim face.
    lateral = 0.03
    poses: list[np.ndarray] = []
    segments: list[Segment] = []

    def add(name: str, xs: np.ndarray, ys: np.ndarray, tilts: np.ndarray | None = None) -> None:
        tilts = np.zeros_like(xs) if tilts is None else tilts
        for x, y, t in zip(xs, ys, tilts, strict=True):
            poses.append(_pose(float(x), float(y), 0.0, float(t)))
        segments.append(Segment(name, len(xs)))

    n = 150
    add("free approach", np.linspace(-0.05, -1e-4, n), np.full(n, lateral))
    add("tip on rim face", np.linspace(0.0, press_m, 50), np.full(50, lateral))
    y_edge = c + press_m
    add("slide to bore edge", np.full(n, press_m), np.linspace(lateral, y_edge, n))
    add("drop in at bore edge", np.linspace(press_m, 0.003, 50), np.full(50, y_edge))
    add("inserted, pressed on one wall", np.linspace(0.003, 0.25, 400), np.full(400, y_edge))
    # Tilt about the point 0.15 m inside the mouth so the tip end presses +y and the body the
    # -y bore edge: the pivot stays on the axis, the tip centre moves with the tilt.
    alpha = np.arctan((c + press_m) / 0.125)
    k = 120
    tilts = np.linspace(0.0, alpha, k)
    pivot = 0.125
    xs = pivot + (0.25 - pivot) * np.cos(tilts)
    ys = (0.25 - pivot) * np.sin(tilts) + np.linspace(y_edge, 0.0, k)
    add("tilted, pressed on two opposite walls", xs, ys, tilts)
    xs_back = pivot + (0.25 - pivot) * np.cos(tilts[::-1])
    ys_back = (0.25 - pivot) * np.sin(tilts[::-1])
    add("back to coaxial", xs_back, ys_back, tilts[::-1])
    add("inserted and free", np.linspace(0.25, 0.4999, 400), np.zeros(400))
    add("touch the pad", np.linspace(0.5, 0.5005, 10), np.zeros(10))
    return np.stack(poses), segments
