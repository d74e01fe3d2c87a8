"""The demonstration file format (``.hsdemo``): one recorded demonstration per file, pickle-free.

Layout of a file (all integers little-endian)::

    offset  size  content
    0       10    magic  b"HSDEMO\\r\\n\\x1a\\n"
    10      4     format version, uint32 (this module writes and reads version 1)
    14      8     H = header length in bytes, uint64
    22      H     header: UTF-8 JSON object, keys sorted, no whitespace (see below)
    22+H    ...   zero padding up to a multiple of 64 bytes: the data section starts there (D)
    D+off   ...   each array's raw bytes, C order, little-endian, at its header `offset` (multiple of 64,
                  zero padding between arrays)
    end-32  32    SHA-256 of every byte before it

Header: ``{"arrays": [{"dtype", "name", "nbytes", "offset", "shape"}, ...], "format": "hapticsim.demonstration",
"length": N, "meta": {...}, "version": 1}``; arrays are listed by name (sorted), ``dtype`` is numpy's
type string (``"<f8"``, ``"|u1"``, ``"|i1"``), ``offset`` counts from D. ``meta`` is the demonstration's
metadata as JSON (tuples become lists, numpy scalars and arrays plain numbers and lists; non-finite
floats are written as Python's json does, ``NaN``/``Infinity``). No timestamps or host data: the same
arrays and meta always give a byte-identical file.

Arrays of a demonstration of N decision steps (float64 unless noted; "observation-like" fields have
N + 1 rows, the state before each step plus the final one):

    time_s (N+1,)                 handle_pose_world (N+1, 4, 4)     handle_velocity_m_per_s (N+1, 3)
    joint_positions_rad (N+1, 7)  joint_torques_n_m (N, 7)          action (N, 3)  [env action units]
    operator_force_n (N, 3)       normal_force_n (N+1, 3)           friction_force_n (N+1, 3)
    depth_m (N+1,)                distance_m (N+1,)                 visual (N+1, 64, 4)
    delta_coll (N+1,) uint8       delta_mov (N+1,) int8             reward (N,)
    success (N,) uint8            feedback_peak_n (N,)

Optional (validated when present): lateral_offset_m (N+1, 2), the tip centre's y, z in the outer pipe's
frame (m), recorded by the collector since the ``distance_obs="lateral"`` layout; a file without it gives
only the paper's scalar-distance observations. Further arrays may be stored (readers ignore what they do
not know). Required meta keys: ``seed``,
``condition``, ``start`` ({``T_world_outer`` 4x4, ``inner_tip_position_m`` 3}), ``success``, ``length``
(= N) and the environment's ``EnvConfig.to_dict()`` under ``env_config`` (``env`` or ``config`` are
accepted too); ``operator_style`` and ``tick_stats`` are recorded by the collector.

Crash safety: a file is written as ``<name>.hsdemo.partial``, flushed and fsync'ed, renamed atomically to
``<name>.hsdemo`` and the directory fsync'ed; a ``.partial`` left by a killed writer is skipped with a
warning by :func:`load_directory`. Reading validates everything and raises :class:`DemoFormatError`
(a ValueError) naming the file and the problem.

Observations by mode (rows 0..N-1, the observation each action was chosen on; float64):
``force`` (8) = normal_force_n, friction_force_n, depth_m, distance_m; ``visual`` (258) = visual
flattened row-major, depth_m, distance_m; ``position`` (2) = depth_m, distance_m; with
``distance_obs="lateral"`` distance_m is replaced by the two columns of lateral_offset_m (9, 259, 3).
They are the C++ task's observations of that layout (the Gymnasium env returns them as float32).
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import struct
import warnings
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

MAGIC = b"HSDEMO\r\n\x1a\n"
FORMAT_VERSION = 1
FORMAT_NAME = "hapticsim.demonstration"
SUFFIX = ".hsdemo"
PARTIAL_SUFFIX = ".partial"
ALIGN = 64
DIGEST_BYTES = 32
_PREAMBLE = struct.Struct("<10sIQ")  # magic, version, header length
VISUAL_RAYS = 64

# name -> (dtype, shape after the row dimension, rows: "obs" = N + 1, "step" = N)
ARRAY_SCHEMA: dict[str, tuple[str, tuple[int, ...], str]] = {
    "time_s": ("<f8", (), "obs"),
    "handle_pose_world": ("<f8", (4, 4), "obs"),
    "handle_velocity_m_per_s": ("<f8", (3,), "obs"),
    "joint_positions_rad": ("<f8", (7,), "obs"),
    "joint_torques_n_m": ("<f8", (7,), "step"),
    "action": ("<f8", (3,), "step"),
    "operator_force_n": ("<f8", (3,), "step"),
    "normal_force_n": ("<f8", (3,), "obs"),
    "friction_force_n": ("<f8", (3,), "obs"),
    "depth_m": ("<f8", (), "obs"),
    "distance_m": ("<f8", (), "obs"),
    "visual": ("<f8", (VISUAL_RAYS, 4), "obs"),
    "delta_coll": ("|u1", (), "obs"),
    "delta_mov": ("|i1", (), "obs"),
    "reward": ("<f8", (), "step"),
    "success": ("|u1", (), "step"),
    "feedback_peak_n": ("<f8", (), "step"),
}
OPTIONAL_ARRAY_SCHEMA: dict[str, tuple[str, tuple[int, ...], str]] = {
    "lateral_offset_m": ("<f8", (2,), "obs"),
}
REQUIRED_META = ("seed", "condition", "start", "success", "length")
ENV_CONFIG_KEYS = ("env_config", "env", "config")
OPERATOR_STYLE_KEYS = ("operator_style", "operator", "style")
OBS_DIMS = {"force": 8, "visual": VISUAL_RAYS * 4 + 2, "position": 2}  # scalar distance; lateral: + 1
DISTANCE_LAYOUTS = ("scalar", "lateral")

# EnvConfig fields that change what an observation or an action means (plus any "visual*" field).
LAYOUT_FIELDS = ("decision_period_ticks", "dt_s", "max_action_force_n", "num_normal_rays",
                 "outer_bore_radius_m", "outer_wall_thickness_m", "outer_length_m", "inner_outer_radius_m",
                 "inner_wall_thickness_m", "inner_length_m", "pad_depth_m")


class DemoFormatError(ValueError):
    """A demonstration file (or the data given to write one) is malformed; the message names the file."""


# ---------------------------------------------------------------------------------------- helpers
def _jsonable(value: Any, where: str) -> Any:
    """`value` as plain JSON types (dict with str keys, list, str, int, float, bool, None)."""
    if isinstance(value, Mapping):
        out = {}
        for k, v in value.items():
            if not isinstance(k, str):
                raise DemoFormatError(f"{where}: keys must be strings, got {k!r}")
            out[k] = _jsonable(v, f"{where}[{k!r}]")
        return out
    if isinstance(value, (list, tuple)):
        return [_jsonable(v, f"{where}[{i}]") for i, v in enumerate(value)]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist(), where)
    if isinstance(value, np.generic):
        return _jsonable(value.item(), where)
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    raise DemoFormatError(f"{where}: cannot store a {type(value).__name__} in the JSON header")


def _env_config_of(meta: Mapping[str, Any]) -> dict[str, Any] | None:
    for key in ENV_CONFIG_KEYS:
        if isinstance(meta.get(key), Mapping):
            return dict(meta[key])
    return None


def _check_arrays(arrays: Mapping[str, np.ndarray], where: str) -> tuple[dict[str, np.ndarray], int]:
    """Validated little-endian C-contiguous copies of `arrays` (schema dtypes, exact casts) and N."""
    missing = [k for k in ARRAY_SCHEMA if k not in arrays]
    if missing:
        raise DemoFormatError(f"{where}: missing arrays {missing}")
    action = np.asarray(arrays["action"])
    if action.ndim < 1:
        raise DemoFormatError(f"{where}: 'action' must have a step dimension, got shape {action.shape}")
    n = int(action.shape[0])
    if n < 1:
        raise DemoFormatError(f"{where}: a demonstration needs at least one step, 'action' has 0 rows")
    out: dict[str, np.ndarray] = {}
    for name in sorted(arrays):
        raw = np.asarray(arrays[name])
        schema = ARRAY_SCHEMA.get(name) or OPTIONAL_ARRAY_SCHEMA.get(name)
        if schema is not None:
            dtype_str, tail, rows = schema
            dtype = np.dtype(dtype_str)
            expected = ((n + 1) if rows == "obs" else n, *tail)
            if raw.shape != expected:
                raise DemoFormatError(f"{where}: array {name!r} has shape {raw.shape}, expected {expected} "
                                      f"(N = {n} steps from 'action')")
            if raw.dtype != dtype:
                if raw.dtype.kind not in "biuf" or (raw.dtype.kind == "f" and dtype.kind in "iu"):
                    raise DemoFormatError(f"{where}: array {name!r} has dtype {raw.dtype}, expected {dtype}")
                cast = raw.astype(dtype)
                with np.errstate(invalid="ignore"):
                    exact = np.array_equal(cast.astype(np.float64), raw.astype(np.float64), equal_nan=True)
                if not exact:
                    raise DemoFormatError(f"{where}: array {name!r} ({raw.dtype}) does not fit {dtype} exactly")
                raw = cast
        else:
            if raw.dtype.kind not in "biuf" or raw.dtype.itemsize > 8:
                raise DemoFormatError(f"{where}: extra array {name!r} has unsupported dtype {raw.dtype}")
            if raw.dtype.kind == "b":
                raw = raw.astype(np.uint8)
        out[name] = np.ascontiguousarray(raw.astype(raw.dtype.newbyteorder("<"), copy=False))
    return out, n


def _check_meta(meta: Mapping[str, Any], n: int, where: str) -> None:
    missing = [k for k in REQUIRED_META if k not in meta]
    if missing:
        raise DemoFormatError(f"{where}: meta is missing keys {missing}")
    if _env_config_of(meta) is None:
        raise DemoFormatError(f"{where}: meta has no environment config (one of {list(ENV_CONFIG_KEYS)}, "
                              "a dict from EnvConfig.to_dict())")
    length = meta["length"]
    if isinstance(length, bool) or not isinstance(length, int) or length != n:
        raise DemoFormatError(f"{where}: meta['length'] is {length!r} but the arrays hold {n} steps")
    if not isinstance(meta["success"], bool):
        raise DemoFormatError(f"{where}: meta['success'] must be a bool, got {meta['success']!r}")
    start = meta["start"]
    if not isinstance(start, Mapping) or "T_world_outer" not in start or "inner_tip_position_m" not in start:
        raise DemoFormatError(f"{where}: meta['start'] must hold T_world_outer and inner_tip_position_m")
    try:
        T = np.asarray(start["T_world_outer"], dtype=np.float64)
        tip = np.asarray(start["inner_tip_position_m"], dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise DemoFormatError(f"{where}: meta['start'] is not numeric: {err}") from None
    if T.shape != (4, 4) or tip.shape != (3,) or not (np.all(np.isfinite(T)) and np.all(np.isfinite(tip))):
        raise DemoFormatError(f"{where}: meta['start'] must be a finite 4x4 T_world_outer and a finite 3-vector "
                              f"inner_tip_position_m, got shapes {T.shape} and {tip.shape}")


def _pad(size: int) -> int:
    return (-size) % ALIGN


def _encode(arrays: Mapping[str, np.ndarray], meta: Mapping[str, Any], where: str) -> list[bytes]:
    """The file's bytes as chunks (the last one is the digest)."""
    checked, n = _check_arrays(arrays, where)
    meta_json = _jsonable(meta, "meta")
    _check_meta(meta_json, n, where)
    entries, blobs, offset = [], [], 0
    for name, arr in checked.items():
        offset += _pad(offset)
        entries.append({"dtype": arr.dtype.str, "name": name, "nbytes": arr.nbytes, "offset": offset,
                        "shape": list(arr.shape)})
        blobs.append((offset, arr.tobytes(order="C")))
        offset += arr.nbytes
    header = {"arrays": entries, "format": FORMAT_NAME, "length": n, "meta": meta_json, "version": FORMAT_VERSION}
    header_bytes = json.dumps(header, sort_keys=True, separators=(",", ":"), ensure_ascii=False,
                              allow_nan=True).encode("utf-8")
    head = _PREAMBLE.pack(MAGIC, FORMAT_VERSION, len(header_bytes)) + header_bytes
    chunks = [head + b"\0" * _pad(len(head))]
    position = 0
    for off, blob in blobs:
        chunks.append(b"\0" * (off - position) + blob)
        position = off + len(blob)
    digest = hashlib.sha256()
    for c in chunks:
        digest.update(c)
    chunks.append(digest.digest())
    return chunks


def _write_chunk(fh: Any, data: bytes) -> None:
    """Write one chunk (a seam for the crash-safety test, which slows it down)."""
    fh.write(data)


def _fsync_dir(directory: Path) -> None:
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


# ------------------------------------------------------------------------------------------- API
def encode_demonstration(arrays: Mapping[str, np.ndarray], meta: Mapping[str, Any]) -> bytes:
    """The exact bytes :func:`write_demonstration` writes (validated)."""
    return b"".join(_encode(arrays, meta, "demonstration"))


def write_demonstration(path: str | os.PathLike[str], arrays: Mapping[str, np.ndarray],
                        meta: Mapping[str, Any]) -> Path:
    """Validate and write one demonstration crash-safely to `path` (``.hsdemo`` is appended if missing).

    Written to ``<path>.partial``, flushed, fsync'ed, renamed over `path`, then the directory fsync'ed.
    Raises DemoFormatError (before touching the disk) when the arrays or meta do not fit the format.
    """
    path = Path(path)
    if not path.name.endswith(SUFFIX):
        path = path.with_name(path.name + SUFFIX)
    chunks = _encode(arrays, meta, str(path))
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_name(path.name + PARTIAL_SUFFIX)
    try:
        with open(partial, "wb") as fh:
            for chunk in chunks:
                _write_chunk(fh, chunk)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(partial, path)
    except BaseException:
        partial.unlink(missing_ok=True)  # an interrupted write in this process: nothing half-written stays
        raise
    _fsync_dir(path.parent)
    return path


def _fail(path: Path, problem: str) -> DemoFormatError:
    return DemoFormatError(f"{path}: {problem}")


def decode_demonstration(data: bytes, path: str | os.PathLike[str] = "<bytes>") -> tuple[dict[str, np.ndarray],
                                                                                       dict[str, Any]]:
    """Validate `data` (a whole file) and return (arrays, meta); DemoFormatError naming `path` otherwise."""
    path = Path(path)
    size = len(data)
    if size < _PREAMBLE.size:
        if not MAGIC.startswith(data[: len(MAGIC)]):
            raise _fail(path, "bad magic: not a hapticsim demonstration file")
        raise _fail(path, f"truncated: {size} bytes, shorter than the {_PREAMBLE.size}-byte preamble")
    magic, version, header_len = _PREAMBLE.unpack_from(data, 0)
    if magic != MAGIC:
        raise _fail(path, f"bad magic {magic!r}: not a hapticsim demonstration file (expected {MAGIC!r})")
    if version != FORMAT_VERSION:
        newer = " (written by a newer hapticsim)" if version > FORMAT_VERSION else ""
        raise _fail(path, f"unsupported format version {version}{newer}; this hapticsim reads version "
                          f"{FORMAT_VERSION}")
    checksum_ok = size >= _PREAMBLE.size + DIGEST_BYTES and \
        hashlib.sha256(data[:-DIGEST_BYTES]).digest() == data[-DIGEST_BYTES:]
    header_end = _PREAMBLE.size + header_len
    if header_end > size:
        raise _fail(path, f"truncated: the header needs {header_end} bytes, the file has {size}")
    try:
        header = json.loads(data[_PREAMBLE.size:header_end].decode("utf-8"))
        if not isinstance(header, dict):
            raise ValueError("not a JSON object")
    except (UnicodeDecodeError, ValueError) as err:
        if not checksum_ok:
            raise _fail(path, f"corrupted: checksum mismatch and the header does not parse ({err})") from None
        raise _fail(path, f"header is not valid JSON: {err}") from None
    try:
        entries = header["arrays"]
        length = header["length"]
        meta = header["meta"]
        if header.get("format") != FORMAT_NAME:
            raise KeyError("format")
        if header.get("version") != version:
            raise KeyError("version")
        data_start = header_end + _pad(header_end)
        end = data_start
        for e in entries:
            end = max(end, data_start + int(e["offset"]) + int(e["nbytes"]))
    except (KeyError, TypeError, ValueError) as err:
        problem = "checksum mismatch" if not checksum_ok else "malformed header"
        raise _fail(path, f"corrupted: {problem} (header field {err})") from None
    expected_size = end + DIGEST_BYTES
    if size < expected_size:
        raise _fail(path, f"truncated: {size} bytes, the header describes {expected_size}")
    if size > expected_size:
        raise _fail(path, f"{size - expected_size} unexpected trailing bytes after the checksum "
                          f"(the header describes {expected_size})")
    if not checksum_ok:
        raise _fail(path, "corrupted: SHA-256 checksum mismatch (the file was altered or damaged)")
    arrays: dict[str, np.ndarray] = {}
    for e in entries:
        try:
            name, dtype, shape = str(e["name"]), np.dtype(e["dtype"]), tuple(int(s) for s in e["shape"])
            count = math.prod(shape)
            if count * dtype.itemsize != int(e["nbytes"]) or dtype.kind not in "biuf":
                raise ValueError(f"array {name!r}: {e['nbytes']} bytes do not fit {dtype} {shape}")
            start = data_start + int(e["offset"])
            arr = np.frombuffer(data, dtype=dtype, count=count, offset=start).reshape(shape)
        except (KeyError, TypeError, ValueError) as err:
            raise _fail(path, f"malformed array entry: {err}") from None
        arrays[name] = arr.astype(dtype.newbyteorder("="), copy=True)
    _, n = _check_arrays(arrays, str(path))
    if not isinstance(meta, dict):
        raise _fail(path, "meta must be a JSON object")
    _check_meta(meta, n, str(path))
    if length != n:
        raise _fail(path, f"header length {length!r} does not match the arrays' {n} steps")
    return arrays, meta


def _layout_of(config: Mapping[str, Any]) -> dict[str, Any]:
    return {k: config[k] for k in config if k in LAYOUT_FIELDS or k.startswith("visual")}


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        return a == b or math.isclose(float(a), float(b), rel_tol=1e-12, abs_tol=0.0)
    return a == b


def _config_dict(env_config: Any) -> dict[str, Any]:
    if hasattr(env_config, "unwrapped") and not isinstance(env_config, Mapping):
        env_config = env_config.unwrapped  # a (wrapped) Gymnasium environment
    if hasattr(env_config, "config") and not isinstance(env_config, Mapping):
        env_config = env_config.config
    if hasattr(env_config, "to_dict"):
        env_config = env_config.to_dict()
    if not isinstance(env_config, Mapping):
        raise TypeError(f"env_config: expected an EnvConfig, a dict or an environment, got {type(env_config)}")
    return dict(env_config)


@dataclass
class Demonstration:
    """One recorded demonstration: its arrays (see the module docstring), meta and file."""

    arrays: dict[str, np.ndarray]
    meta: dict[str, Any]
    path: Path | None = field(default=None)

    @property
    def length(self) -> int:
        return int(self.arrays["action"].shape[0])

    @property
    def success(self) -> bool:
        return bool(self.meta["success"])

    @property
    def env_config(self) -> dict[str, Any]:
        config = _env_config_of(self.meta)
        assert config is not None  # validated on read
        return config

    @property
    def operator_style(self) -> dict[str, Any] | None:
        for key in OPERATOR_STYLE_KEYS:
            if isinstance(self.meta.get(key), Mapping):
                return dict(self.meta[key])
        return None

    @property
    def name(self) -> str:
        return self.path.name if self.path is not None else "<demonstration>"

    def summary(self) -> dict[str, Any]:
        """name, seed, condition, success, length, duration_s and the peak |F_normal|, |F_friction| and
        rendered feedback (N) over the demonstration."""
        a = self.arrays
        return {
            "name": self.name, "seed": self.meta.get("seed"), "condition": self.meta.get("condition"),
            "success": self.success, "length": self.length,
            "duration_s": float(a["time_s"][-1] - a["time_s"][0]),
            "peak_normal_force_n": float(np.max(np.linalg.norm(a["normal_force_n"], axis=1))),
            "peak_friction_force_n": float(np.max(np.linalg.norm(a["friction_force_n"], axis=1))),
            "peak_feedback_n": float(np.max(a["feedback_peak_n"])),
        }

    def observations(self, obs_mode: str = "force", include_final: bool = False,
                     distance_obs: str = "scalar") -> np.ndarray:
        """(N, D) float64 observations each action was chosen on ((N + 1, D) with the final one), in the
        layout of `obs_mode` and `distance_obs` ("scalar" or "lateral"; "lateral" needs lateral_offset_m)."""
        a = self.arrays
        rows = self.length + 1 if include_final else self.length
        if distance_obs == "scalar":
            tail = np.stack([a["depth_m"], a["distance_m"]], axis=1)
        elif distance_obs == "lateral":
            if "lateral_offset_m" not in a:
                raise ValueError(f"{self.name}: no lateral_offset_m recorded (a file written before the lateral "
                                 "layout existed) so it has no distance_obs='lateral' observations; re-collect it")
            tail = np.concatenate([a["depth_m"][:, None], a["lateral_offset_m"]], axis=1)
        else:
            raise ValueError(f"distance_obs: expected one of {list(DISTANCE_LAYOUTS)}, got {distance_obs!r}")
        if obs_mode == "force":
            obs = np.concatenate([a["normal_force_n"], a["friction_force_n"], tail], axis=1)
        elif obs_mode == "visual":
            obs = np.concatenate([a["visual"].reshape(a["visual"].shape[0], -1), tail], axis=1)
        elif obs_mode == "position":
            obs = tail
        else:
            raise ValueError(f"obs_mode: expected one of {sorted(OBS_DIMS)}, got {obs_mode!r}")
        return np.ascontiguousarray(obs[:rows], dtype=np.float64)

    def actions(self) -> np.ndarray:
        """(N, 3) float64 actions in the environment's units (1.0 = max_action_force_n per axis)."""
        return np.array(self.arrays["action"], dtype=np.float64)

    def pairs(self, obs_mode: str = "force", distance_obs: str = "scalar") -> tuple[np.ndarray, np.ndarray]:
        """(observations (N, D), actions (N, 3)): the imitation-learning pairs of that layout."""
        return self.observations(obs_mode, distance_obs=distance_obs), self.actions()

    def start_state(self) -> Any:
        """The episode's start as an :class:`hapticsim.envs.Start`."""
        from hapticsim.envs.start_states import Start

        start = self.meta["start"]
        return Start(np.asarray(start["T_world_outer"], dtype=np.float64),
                     np.asarray(start["inner_tip_position_m"], dtype=np.float64))

    def replay(self, obs_mode: str = "force", distance_obs: str = "scalar") -> np.ndarray:
        """Replay the recorded actions in a fresh C++ task of the recorded EnvConfig from the recorded
        start; returns its (N + 1, D) float64 observations (to compare with
        ``observations(obs_mode, include_final=True, distance_obs=distance_obs)``). Stops early if the
        episode ends early."""
        from hapticsim import _core
        from hapticsim.envs.config import EnvConfig

        known = {f for f in EnvConfig.__dataclass_fields__}
        config = EnvConfig(**{k: v for k, v in self.env_config.items()
                              if k in known and k not in ("obs_mode", "distance_obs")},
                           obs_mode=obs_mode, distance_obs=distance_obs)
        scene = _core.PipeScene(config.scene_params())
        task = _core.PipeInsertionTask(scene, config.task_params())
        state = _core.TaskState()
        rows = [np.asarray(task.reset(state, self.start_state().to_core()), dtype=np.float64)]
        for action in self.actions():
            if state.done:
                break
            obs, *_ = task.step(state, action)
            rows.append(np.asarray(obs, dtype=np.float64))
        return np.stack(rows)

    def check_compatible(self, env_config: Any) -> list[str]:
        """Raise ValueError when this recording's observation/action layout differs from `env_config`'s
        (an EnvConfig, its dict or an environment). Returns the other (dynamics) fields that differ."""
        current = _config_dict(env_config)
        recorded = self.env_config
        problems = []
        obs_mode = current.get("obs_mode", "force")
        distance_obs = current.get("distance_obs", "scalar")
        if obs_mode not in OBS_DIMS:
            problems.append(f"obs_mode {obs_mode!r} is not one of {sorted(OBS_DIMS)}")
        elif distance_obs not in DISTANCE_LAYOUTS:
            problems.append(f"distance_obs {distance_obs!r} is not one of {list(DISTANCE_LAYOUTS)}")
        elif distance_obs == "lateral" and "lateral_offset_m" not in self.arrays:
            problems.append("distance_obs 'lateral' needs lateral_offset_m, not recorded in this file "
                            "(written before the lateral layout existed; re-collect it)")
        else:
            from hapticsim import _core
            from hapticsim.envs.config import DISTANCE_OBS, OBS_MODES

            env_dim = int(_core.observation_dim(OBS_MODES[obs_mode], DISTANCE_OBS[distance_obs]))
            rec_dim = int(self.observations(obs_mode, distance_obs=distance_obs).shape[1])
            if env_dim != rec_dim:
                problems.append(f"{obs_mode} observation has {rec_dim} values recorded, {env_dim} in the environment")
        rec_layout, cur_layout = _layout_of(recorded), _layout_of(current)
        for key in sorted(set(rec_layout) | set(cur_layout)):
            if key not in rec_layout:
                if key in LAYOUT_FIELDS:
                    problems.append(f"{key} not recorded (environment: {cur_layout[key]!r})")
                continue
            if key not in cur_layout:
                problems.append(f"{key} = {rec_layout[key]!r} recorded, unknown to the environment")
                continue
            if not _same(rec_layout[key], cur_layout[key]):
                problems.append(f"{key} = {rec_layout[key]!r} recorded, {cur_layout[key]!r} in the environment")
        if problems:
            raise ValueError(f"{self.name}: recorded for another observation layout than this environment's: "
                             + "; ".join(problems))
        return sorted(k for k in set(recorded) & set(current)
                      if k not in rec_layout
                      and k not in ("obs_mode", "distance_obs", "condition", "max_episode_steps")
                      and not _same(recorded[k], current[k]))


def read_demonstration(path: str | os.PathLike[str]) -> Demonstration:
    """Read and validate one ``.hsdemo`` file; DemoFormatError naming the file and the problem otherwise."""
    path = Path(path)
    if path.name.endswith(PARTIAL_SUFFIX):
        raise _fail(path, "incomplete: a .partial file is a write that did not finish (the writer was killed)")
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise _fail(path, "no such file") from None
    except IsADirectoryError:
        raise _fail(path, "is a directory, not a demonstration file") from None
    arrays, meta = decode_demonstration(data, path)
    return Demonstration(arrays=arrays, meta=meta, path=path)


def load_directory(directory: str | os.PathLike[str]) -> list[Demonstration]:
    """Every ``*.hsdemo`` in `directory`, sorted by file name; leftover ``.partial`` files are skipped
    with a warning, a damaged complete file raises DemoFormatError."""
    directory = Path(directory)
    if not directory.is_dir():
        raise ValueError(f"{directory}: not a directory")
    for partial in sorted(directory.glob(f"*{SUFFIX}{PARTIAL_SUFFIX}")):
        warnings.warn(f"{partial}: incomplete demonstration (a write that did not finish), skipped",
                      RuntimeWarning, stacklevel=2)
    return [read_demonstration(p) for p in sorted(directory.glob(f"*{SUFFIX}")) if p.is_file()]


def _as_demonstrations(paths_or_dir: Any) -> list[Demonstration]:
    if isinstance(paths_or_dir, Demonstration):
        return [paths_or_dir]
    if isinstance(paths_or_dir, (str, os.PathLike)):
        p = Path(paths_or_dir)
        return load_directory(p) if p.is_dir() else [read_demonstration(p)]
    if isinstance(paths_or_dir, Iterable):
        out: list[Demonstration] = []
        for item in paths_or_dir:
            out.extend(_as_demonstrations(item))
        return out
    raise TypeError(f"expected a directory, file paths or Demonstrations, got {type(paths_or_dir).__name__}")


def load_pairs(paths_or_dir: Any, obs_mode: str = "force", env_config: Any = None
               ) -> tuple[np.ndarray, np.ndarray]:
    """Concatenated (observations (M, D), actions (M, 3)) float64 of every demonstration given (a
    directory, files or Demonstrations), in the layout of `obs_mode` and `env_config`'s distance_obs
    (the paper's scalar without one). With `env_config` each demonstration must match its layout;
    without, they must match each other's. ValueError otherwise, or when there is nothing to load."""
    demos = _as_demonstrations(paths_or_dir)
    if not demos:
        raise ValueError(f"{paths_or_dir}: no demonstrations to load")
    reference = env_config if env_config is not None else {**demos[0].env_config, "obs_mode": obs_mode,
                                                           "distance_obs": "scalar"}
    distance_obs = _config_dict(reference).get("distance_obs", "scalar")
    observations, actions = [], []
    for demo in demos:
        differing = demo.check_compatible(reference)
        if differing and env_config is not None:
            warnings.warn(f"{demo.name}: recorded with other dynamics than the environment's ({differing})",
                          RuntimeWarning, stacklevel=2)
        obs, act = demo.pairs(obs_mode, distance_obs=distance_obs)
        observations.append(obs)
        actions.append(act)
    return np.concatenate(observations), np.concatenate(actions)
