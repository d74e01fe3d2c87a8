"""Episode start states of the three experimental conditions (paper Sec. 5.2, 5.3).

World frame: the outer pipe's frame O sits at ``T_world_outer``; its axis is +x, its mouth at x = 0,
the target (the success pad) at x = pad_depth_m on its axis. The inner pipe starts at rest,
axis-aligned with +x, its tip centre at ``inner_tip_position_m``.

- ``"fixed"``: outer pipe at the origin; tip 0.7 m from the target along x and 50 mm off axis in y,
  i.e. at (pad_depth - 0.7, 0.05, 0) = (-0.2, 0.05, 0) m.
- ``1`` (Sec. 5.2, randomised inner pipe): outer pipe at the origin, target fixed; the tip starts
  0.6-0.8 m from the target along x (uniform) and uniformly within a 0.15 m-radius disc in y-z.
- ``2`` (Sec. 5.3, randomised outer pipe and target): the outer pipe is translated uniformly within
  a 0.2 m cube centred on the origin, and the tip starts 0.4-1.0 m from the target along x and within
  a 0.2 m-radius disc in y-z around the target's axis. Starts within 0.5 m of the target put the tip
  past the mouth plane; a start whose inner pipe would overlap the outer pipe's wall is rejected and
  redrawn (beside the pipe or inside the bore are kept), so every episode starts contact-free.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from hapticsim import _core

CONDITIONS: tuple[str | int, ...] = ("fixed", 1, 2)
_MAX_DRAWS = 1000
# Explicit starts lie within this distance of the world origin on every axis (m): far enough for any scene,
# near enough that an episode's positions stay well inside the observation's float32 bounds.
START_BOUND_M = 100.0
_START_KEYS = ("T_world_outer", "inner_tip_position_m")


@dataclass(frozen=True)
class Start:
    """An episode start: the outer pipe's pose (4, 4) and the inner pipe's tip position (3,), metres."""

    T_world_outer: np.ndarray
    inner_tip_position_m: np.ndarray

    def to_core(self) -> _core.StartState:
        return _core.StartState(T_world_outer=self.T_world_outer, inner_tip_position_m=self.inner_tip_position_m)


def _array(value: Any, shape: tuple[int, ...], name: str) -> np.ndarray:
    try:
        a = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected numbers of shape {shape}, got {value!r}") from None
    if a.shape != shape:
        raise ValueError(f"{name}: expected shape {shape}, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name}: non-finite value in {a.tolist()}")
    return a


def _start_fields(start: Any, start_type: type, keys: tuple[str, ...], name: str) -> list[Any]:
    """The values of ``keys`` from a ``start_type`` instance or a mapping holding exactly those keys; ValueError
    naming ``name`` otherwise."""
    if isinstance(start, start_type):
        return [getattr(start, k) for k in keys]
    if not isinstance(start, Mapping):
        raise ValueError(f"{name}: expected a {start_type.__name__} or a dict, got {type(start).__name__}")
    unknown = sorted(str(k) for k in start if k not in keys)
    if unknown:
        raise ValueError(f"{name}: unknown keys {unknown} (expected {list(keys)})")
    missing = [k for k in keys if k not in start]
    if missing:
        raise ValueError(f"{name}: missing {', '.join(repr(k) for k in missing)} (expected {list(keys)})")
    return [start[k] for k in keys]


def _check_bound(position: np.ndarray, name: str) -> None:
    if np.any(np.abs(position) > START_BOUND_M):
        raise ValueError(f"{name}: position {position.tolist()} m is more than {START_BOUND_M:g} m from the origin")


def check_start(start: Any, name: str = "options['start']") -> Start:
    """``start`` (a :class:`Start` or a mapping with keys T_world_outer (4, 4) and inner_tip_position_m (3,))
    checked: both present, the right shapes, finite, positions within ``START_BOUND_M`` of the origin; the
    pose's rigidity is checked by the core at reset. Raises ValueError naming the key."""
    pose, tip = _start_fields(start, Start, _START_KEYS, name)
    pose = _array(pose, (4, 4), f"{name}.T_world_outer")
    tip = _array(tip, (3,), f"{name}.inner_tip_position_m")
    _check_bound(pose[:3, 3], f"{name}.T_world_outer")
    _check_bound(tip, f"{name}.inner_tip_position_m")
    return Start(pose, tip)


def start_from_options(options: dict[str, Any] | None, rng: np.random.Generator, condition: str | int,
                       scene: _core.PipeScene, query: _core.ContactQuery | None = None) -> Start:
    """The start of the next episode given reset options: {"start": Start | dict} (keys T_world_outer (4, 4),
    inner_tip_position_m (3,)) starts there, {"condition": ...} draws from that condition for this episode,
    no options draws from `condition`. Anything else (not a mapping, unknown keys, a bad start) raises
    ValueError naming it."""
    opts = _check_options(options)
    if "start" in opts:
        return check_start(opts["start"])
    return sample_start(rng, opts.get("condition", condition), scene, query)


def _check_options(options: Any) -> Mapping[str, Any]:
    """Reset options as a mapping with no keys but "condition" and "start"; ValueError otherwise."""
    if options is None:
        return {}
    if not isinstance(options, Mapping):
        raise ValueError(f"options: expected a dict with keys 'condition' or 'start', got {options!r}")
    unknown = sorted(str(k) for k in options if k not in ("condition", "start"))
    if unknown:
        raise ValueError(f"options: unknown keys {unknown} (expected 'condition' or 'start')")
    return options


def normalize_condition(condition: str | int) -> str | int:
    """Accept "fixed", 1, 2 (or "1", "2"); raise ValueError naming the bad value otherwise."""
    if isinstance(condition, str) and condition.strip() in ("1", "2"):
        return int(condition)
    if condition in CONDITIONS and not isinstance(condition, bool):
        return condition
    raise ValueError(f"condition: expected one of 'fixed', 1, 2, got {condition!r}")


def _disc(rng: np.random.Generator, radius_m: float) -> tuple[float, float]:
    r = radius_m * np.sqrt(rng.uniform(0.0, 1.0))
    phi = rng.uniform(0.0, 2.0 * np.pi)
    return float(r * np.cos(phi)), float(r * np.sin(phi))


def sample_start(rng: np.random.Generator, condition: str | int, scene: _core.PipeScene,
                 query: _core.ContactQuery | None = None) -> Start:
    """Draw a start of `condition` from `rng` (deterministic for a given generator state)."""
    condition = normalize_condition(condition)
    pad = scene.params.pad_depth_m
    if condition == "fixed":
        return Start(np.eye(4), np.array([pad - 0.7, 0.05, 0.0]))
    if condition == 1:
        dx = rng.uniform(0.6, 0.8)
        y, z = _disc(rng, 0.15)
        return Start(np.eye(4), np.array([pad - dx, y, z]))
    query = query if query is not None else _core.ContactQuery(scene)
    for _ in range(_MAX_DRAWS):
        outer = np.eye(4)
        outer[:3, 3] = rng.uniform(-0.1, 0.1, size=3)
        dx = rng.uniform(0.4, 1.0)
        y, z = _disc(rng, 0.2)
        target = outer[:3, 3] + np.array([pad, 0.0, 0.0])
        tip = target - np.array([dx, y, z])
        inner = np.eye(4)
        inner[:3, 3] = tip
        result = query.query(outer, inner)
        if not result.in_collision and not result.pad_contact:
            return Start(outer, tip)
    raise RuntimeError(f"condition 2: no contact-free start in {_MAX_DRAWS} draws (check the scene parameters)")


# ---------------------------------------------------------------------------------------------- 6-DOF
_START_6D_KEYS = ("T_world_outer", "T_world_inner")


@dataclass(frozen=True)
class Start6D:
    """A 6-DOF episode start: the outer pipe's pose (4, 4) and the inner pipe's frame I (4, 4: tip centre, axis
    +x), world."""

    T_world_outer: np.ndarray
    T_world_inner: np.ndarray

    def to_core(self) -> _core.StartState6D:
        return _core.StartState6D(T_world_outer=self.T_world_outer, T_world_inner=self.T_world_inner)


def check_start_6d(start: Any, name: str = "options['start']") -> Start6D:
    """``start`` (a :class:`Start6D` or a mapping with keys T_world_outer (4, 4) and T_world_inner (4, 4))
    checked as :func:`check_start` checks a 3-DOF one (rigidity by the core at reset). ValueError naming the key."""
    poses = [_array(pose, (4, 4), f"{name}.{key}")
             for key, pose in zip(_START_6D_KEYS, _start_fields(start, Start6D, _START_6D_KEYS, name), strict=True)]
    for key, pose in zip(_START_6D_KEYS, poses, strict=True):
        _check_bound(pose[:3, 3], f"{name}.{key}")
    return Start6D(poses[0], poses[1])


def rotation_about(axis: np.ndarray, angle_rad: float) -> np.ndarray:
    """Rodrigues: the rotation matrix of `angle_rad` about the unit vector `axis`."""
    k = np.asarray(axis, dtype=np.float64)
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    R: np.ndarray = np.eye(3) + math.sin(angle_rad) * K + (1.0 - math.cos(angle_rad)) * (K @ K)
    return R


def sample_start_6d(rng: np.random.Generator, condition: str | int, max_tilt_rad: float, scene: _core.PipeScene,
                    query: _core.ContactQuery) -> Start6D:
    """A start of `condition` (the 3-DOF tip distribution) with the pipe's axis tilted from the bore axis by an angle
    uniform in [0, max_tilt_rad] about a uniformly drawn direction perpendicular to it, about the tip centre ("fixed":
    no tilt); a start whose tilted pipe touches the outer pipe or the pad is redrawn."""
    condition = normalize_condition(condition)
    for _ in range(_MAX_DRAWS):
        base = sample_start(rng, condition, scene, query)
        inner = np.eye(4)
        inner[:3, 3] = base.inner_tip_position_m
        if condition != "fixed" and max_tilt_rad > 0.0:
            tilt = float(rng.uniform(0.0, max_tilt_rad))
            phi = float(rng.uniform(0.0, 2.0 * math.pi))
            R_outer = base.T_world_outer[:3, :3]
            axis = R_outer @ np.array([0.0, math.cos(phi), math.sin(phi)])
            inner[:3, :3] = rotation_about(axis, tilt) @ R_outer
        result = query.query(base.T_world_outer, inner)
        if not result.in_collision and not result.pad_contact:
            return Start6D(np.array(base.T_world_outer, dtype=np.float64), inner)
    raise RuntimeError(f"condition {condition!r}: no contact-free tilted start in {_MAX_DRAWS} draws")


def start_6d_from_options(options: dict[str, Any] | None, rng: np.random.Generator, condition: str | int,
                          max_tilt_rad: float, scene: _core.PipeScene, query: _core.ContactQuery) -> Start6D:
    """:func:`start_from_options` for the 6-DOF task: {"start": Start6D | dict} (keys T_world_outer, T_world_inner,
    both (4, 4)) starts there, {"condition": ...} draws from that condition for this episode, none draws from
    `condition`; ValueError naming anything else."""
    opts = _check_options(options)
    if "start" in opts:
        return check_start_6d(opts["start"])
    return sample_start_6d(rng, opts.get("condition", condition), max_tilt_rad, scene, query)
