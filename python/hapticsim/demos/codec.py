"""The ``.hsdemo`` byte codec: one recorded demonstration per file, pickle-free (the dataset API on top
of it: :mod:`hapticsim.demos.dataset`).

Layout of a file (all integers little-endian)::

    offset  size  content
    0       10    magic  b"HSDEMO\\r\\n\\x1a\\n"
    10      4     format version, uint32 (this module writes version 2 and reads versions 1 and 2)
    14      8     H = header length in bytes, uint64
    22      H     header: UTF-8 JSON object, keys sorted, no whitespace (see below)
    22+H    ...   zero padding up to a multiple of 64 bytes: the data section starts there (D)
    D+off   ...   each array's raw bytes, C order, little-endian, at its header `offset` (multiple of 64,
                  zero padding between arrays)
    end-32  32    SHA-256 of every byte before it

Header: ``{"arrays": [{"dtype", "name", "nbytes", "offset", "shape"}, ...], "format": "hapticsim.demonstration",
"length": N, "meta": {...}, "task": "3d" | "6d", "version": 2}``; a version-1 header has no ``task`` (it is a
3-DOF demonstration). ``task`` names the environment and so the array schema: ``"3d"`` the paper's task
(``hapticsim/PipeInsertion-v0``, :data:`ARRAY_SCHEMA`), ``"6d"`` the 6-DOF task (``hapticsim/PipeInsertion6D-v0``,
:data:`ARRAY_SCHEMA_6D`). Version 2 is what a version-1 reader would misread: the task and its arrays.
Arrays are listed by name (sorted), ``dtype`` is numpy's
type string (``"<f8"``, ``"|u1"``, ``"|i1"``), ``offset`` counts from D. ``meta`` is the demonstration's
metadata as JSON (tuples become lists, numpy scalars and arrays plain numbers and lists; non-finite
floats are written as Python's json does, ``NaN``/``Infinity``). No timestamps or host data: the same
arrays and meta always give a byte-identical file.

Arrays of a 3-DOF demonstration of N decision steps (float64 unless noted; "observation-like" fields have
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
not know).

Arrays of a 6-DOF demonstration (task ``"6d"``; no haptic device or visual sensor in that task)::

    time_s (N+1,)                 action (N, 6)  [env action units: force, torque]
    operator_force_n (N, 3)       operator_torque_n_m (N, 3)       [action x the action scales, world]
    normal_force_n (N+1, 3)       friction_force_n (N+1, 3)        depth_m (N+1,)   distance_m (N+1,)
    contact_torque_n_m (N+1, 3)   tilt_rad (N+1,)                  axis_yz (N+1, 2)
    lateral_offset_m (N+1, 2)     tip_position_m (N+1, 3)          orientation_wxyz (N+1, 4)
    delta_coll (N+1,) uint8       reward (N,)                      success (N,) uint8

normal_force_n ... axis_yz are the environment's observation values (float32, stored exactly as float64);
lateral_offset_m is the tip centre's y, z in the outer pipe's frame, tip_position_m and orientation_wxyz the
pose of the inner pipe's frame I in the world (tip centre; unit quaternion w, x, y, z with w >= 0), float64;
delta_coll is 1 when the step before the row had a contact tick. Meta ``start`` also holds
``T_world_inner`` (4x4, the tilted start pose). Required meta keys: ``seed``,
``condition``, ``start`` ({``T_world_outer`` 4x4, ``inner_tip_position_m`` 3}), ``success``, ``length``
(= N) and the environment's ``EnvConfig.to_dict()`` under ``env_config`` (``env`` or ``config`` are
accepted too); ``operator_style`` and ``tick_stats`` are recorded by the collector.

Crash safety: a file is written as ``<name>.hsdemo.partial``, flushed and fsync'ed, renamed atomically to
``<name>.hsdemo`` and the directory fsync'ed; a ``.partial`` left by a killed writer is skipped with a
warning by :func:`hapticsim.demos.dataset.load_directory`.

Reading trusts no field because the checksum matches (it proves integrity, not origin): regular files
only, the magic and version before anything else, bounded sizes (``MAX_FILE_BYTES``,
``MAX_HEADER_BYTES``, ``MAX_JSON_DEPTH``), every header field checked against the schema (JSON integers,
dtypes from ``STORABLE_DTYPES``, shapes against N, ``nbytes``, offsets 64-byte aligned back to back)
before anything is allocated, then exactly the described bytes read into the arrays. Every problem is a
:class:`DemoFormatError` (a ValueError) naming the file. The arrays are not carried in safetensors: the
version-1 reader must stay (old files load, files stay byte-identical for a seed), so it would add a
second parser and a version bump rather than replace this one, and checks only a subset of the above
(no schema, checksum or 64-byte alignment); this codec is fuzzed in CI instead (tests/fuzz/).
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import math
import os
import re
import reprlib
import stat
import struct
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from hapticsim import _core

MAGIC = b"HSDEMO\r\n\x1a\n"
FORMAT_VERSION = 2
READ_VERSIONS = (1, 2)
TASK_3D, TASK_6D = "3d", "6d"
TASKS = (TASK_3D, TASK_6D)
FORMAT_NAME = "hapticsim.demonstration"
SUFFIX = ".hsdemo"
PARTIAL_SUFFIX = ".partial"
ALIGN = 64
DIGEST_BYTES = 32
_PREAMBLE = struct.Struct("<10sIQ")  # magic, version, header length
VISUAL_RAYS = int(_core.VISUAL_RAYS)  # rows of the visual array: the C++ sensor's ray count

# Bounds a reader enforces before it allocates anything a file asks for (and the writer, so that every
# file it writes can be read back). A paper episode is ~2.5 MB (1000 decision steps, 2.5 kB each) and its
# header ~3 kB: the bounds leave two orders of magnitude of headroom.
MAX_FILE_BYTES = 256 * 2**20
MAX_HEADER_BYTES = 2**20
MAX_JSON_DEPTH = 32  # nesting of the header (the header object is level 1, meta level 2)
MAX_ARRAYS = 256
MAX_NDIM = 8
MAX_NAME_CHARS = 128
# Every dtype the writer can store: the schema's and those it keeps for extra arrays.
STORABLE_DTYPES = ("|u1", "|i1", "<u2", "<i2", "<u4", "<i4", "<u8", "<i8", "<f2", "<f4", "<f8")
_HEADER_KEYS = {1: frozenset({"arrays", "format", "length", "meta", "version"}),
                2: frozenset({"arrays", "format", "length", "meta", "task", "version"})}
_ENTRY_KEYS = frozenset({"dtype", "name", "nbytes", "offset", "shape"})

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
# The 6-DOF task's arrays (task "6d", format version 2).
ARRAY_SCHEMA_6D: dict[str, tuple[str, tuple[int, ...], str]] = {
    "time_s": ("<f8", (), "obs"),
    "action": ("<f8", (6,), "step"),
    "operator_force_n": ("<f8", (3,), "step"),
    "operator_torque_n_m": ("<f8", (3,), "step"),
    "normal_force_n": ("<f8", (3,), "obs"),
    "friction_force_n": ("<f8", (3,), "obs"),
    "depth_m": ("<f8", (), "obs"),
    "distance_m": ("<f8", (), "obs"),
    "contact_torque_n_m": ("<f8", (3,), "obs"),
    "tilt_rad": ("<f8", (), "obs"),
    "axis_yz": ("<f8", (2,), "obs"),
    "lateral_offset_m": ("<f8", (2,), "obs"),
    "tip_position_m": ("<f8", (3,), "obs"),
    "orientation_wxyz": ("<f8", (4,), "obs"),
    "delta_coll": ("|u1", (), "obs"),
    "reward": ("<f8", (), "step"),
    "success": ("|u1", (), "step"),
}
REQUIRED_META = ("seed", "condition", "start", "success", "length")
ENV_CONFIG_KEYS = ("env_config", "env", "config")

class DemoFormatError(ValueError):
    """A demonstration file (or the data given to write one) is malformed; the message names the file."""


_Schema = dict[str, tuple[str, tuple[int, ...], str]]


def task_schema(task: str) -> tuple[_Schema, _Schema]:
    """(required arrays, optional arrays validated when present) of `task` (looked up at each call)."""
    if task == TASK_6D:
        return ARRAY_SCHEMA_6D, {}
    return ARRAY_SCHEMA, OPTIONAL_ARRAY_SCHEMA


# ---------------------------------------------------------------------------------------- helpers
_SHORT = reprlib.Repr()
_SHORT.maxstring = _SHORT.maxother = _SHORT.maxlong = 60
_SHORT.maxlist = _SHORT.maxdict = _SHORT.maxtuple = 6
_SHORT.maxlevel = 3


def _short(value: Any) -> str:
    """repr(value) cut to a few dozen characters: a hostile file's values never make a huge message."""
    return _SHORT.repr(value)


def printable(text: Any) -> str:
    """``str(text)`` safe to print on a terminal: each non-printable character (control characters such as
    ESC and newline, bidirectional overrides, unpaired surrogates) as its Python escape (``\\x1b``,
    ``\\u202e``); printable text unchanged. Strings from a file (its name, its meta) go through this."""
    s = str(text)
    if s.isprintable():
        return s
    return "".join(c if c.isprintable() else ascii(c)[1:-1] for c in s)


_JSON_STRING = re.compile(r'"[^"\\]*(?:\\.[^"\\]*)*"', re.DOTALL)


def _json_depth(text: str) -> int:
    """How deeply the arrays and objects of JSON `text` nest (0 for a scalar), counted without parsing
    (strings removed, then brackets counted), so that a deep document is refused before the recursive
    parser sees it. Unbalanced or invalid text can only count too deep, which refuses it."""
    skeleton = np.frombuffer(_JSON_STRING.sub("", text).encode("utf-8"), dtype=np.uint8)
    opens = (skeleton == ord("[")) | (skeleton == ord("{"))
    closes = (skeleton == ord("]")) | (skeleton == ord("}"))
    return int(np.cumsum(opens.astype(np.int64) - closes).max(initial=0))


def _jsonable(value: Any, where: str, depth: int = 1) -> Any:
    """`value` as plain JSON types (dict with str keys, list, str, int, float, bool, None); `depth` is the
    nesting level of `value` in the header (meta is level 2)."""
    if isinstance(value, (Mapping, list, tuple, np.ndarray)) and depth > MAX_JSON_DEPTH:
        raise DemoFormatError(f"{where}: nested deeper than the {MAX_JSON_DEPTH} levels the header may have")
    if isinstance(value, Mapping):
        out = {}
        for k, v in value.items():
            if not isinstance(k, str):
                raise DemoFormatError(f"{where}: keys must be strings, got {_short(k)}")
            out[k] = _jsonable(v, f"{where}[{k!r}]", depth + 1)
        return out
    if isinstance(value, (list, tuple)):
        return [_jsonable(v, f"{where}[{i}]", depth + 1) for i, v in enumerate(value)]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist(), where, depth)
    if isinstance(value, np.generic):
        return _jsonable(value.item(), where, depth)
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    raise DemoFormatError(f"{where}: cannot store a {type(value).__name__} in the JSON header")


def env_config_of(meta: Mapping[str, Any]) -> dict[str, Any] | None:
    for key in ENV_CONFIG_KEYS:
        if isinstance(meta.get(key), Mapping):
            return dict(meta[key])
    return None


def _check_arrays(arrays: Mapping[str, np.ndarray], where: str, task: str = TASK_3D
                  ) -> tuple[dict[str, np.ndarray], int]:
    """Validated little-endian C-contiguous copies of `arrays` (`task`'s schema dtypes, exact casts) and N."""
    required, optional = task_schema(task)
    bad_names = [k for k in arrays if not isinstance(k, str) or not 1 <= len(k) <= MAX_NAME_CHARS]
    if bad_names:
        raise DemoFormatError(f"{where}: array names must be strings of 1 to {MAX_NAME_CHARS} characters, "
                              f"got {_short(bad_names[0])}")
    if len(arrays) > MAX_ARRAYS:
        raise DemoFormatError(f"{where}: {len(arrays)} arrays, more than the {MAX_ARRAYS} a file may hold")
    missing = [k for k in required if k not in arrays]
    if missing:
        raise DemoFormatError(f"{where}: missing arrays {missing} (task {task!r})")
    action = np.asarray(arrays["action"])
    if action.ndim < 1:
        raise DemoFormatError(f"{where}: 'action' must have a step dimension, got shape {action.shape}")
    n = int(action.shape[0])
    if n < 1:
        raise DemoFormatError(f"{where}: a demonstration needs at least one step, 'action' has 0 rows")
    out: dict[str, np.ndarray] = {}
    for name in sorted(arrays):
        raw = np.asarray(arrays[name])
        schema = required.get(name) or optional.get(name)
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
            if raw.ndim > MAX_NDIM:
                raise DemoFormatError(f"{where}: extra array {name!r} has {raw.ndim} dimensions, more than "
                                      f"the {MAX_NDIM} the format stores")
            if raw.dtype.kind == "b":
                raw = raw.astype(np.uint8)
        out[name] = np.ascontiguousarray(raw.astype(raw.dtype.newbyteorder("<"), copy=False))
    return out, n


def _check_meta(meta: Mapping[str, Any], n: int, where: str, task: str = TASK_3D) -> None:
    missing = [k for k in REQUIRED_META if k not in meta]
    if missing:
        raise DemoFormatError(f"{where}: meta is missing keys {missing}")
    if env_config_of(meta) is None:
        raise DemoFormatError(f"{where}: meta has no environment config (one of {list(ENV_CONFIG_KEYS)}, "
                              "a dict from EnvConfig.to_dict())")
    length = meta["length"]
    if isinstance(length, bool) or not isinstance(length, int) or length != n:
        raise DemoFormatError(f"{where}: meta['length'] is {_short(length)} but the arrays hold {n} steps")
    if not isinstance(meta["success"], bool):
        raise DemoFormatError(f"{where}: meta['success'] must be a bool, got {_short(meta['success'])}")
    start = meta["start"]
    if not isinstance(start, Mapping) or "T_world_outer" not in start or "inner_tip_position_m" not in start:
        raise DemoFormatError(f"{where}: meta['start'] must hold T_world_outer and inner_tip_position_m")
    try:
        T = np.asarray(start["T_world_outer"], dtype=np.float64)
        tip = np.asarray(start["inner_tip_position_m"], dtype=np.float64)
    except (TypeError, ValueError, OverflowError) as err:
        raise DemoFormatError(f"{where}: meta['start'] is not numeric: {_short(str(err))}") from None
    if T.shape != (4, 4) or tip.shape != (3,) or not (np.all(np.isfinite(T)) and np.all(np.isfinite(tip))):
        raise DemoFormatError(f"{where}: meta['start'] must be a finite 4x4 T_world_outer and a finite 3-vector "
                              f"inner_tip_position_m, got shapes {T.shape} and {tip.shape}")
    if task == TASK_6D:
        try:
            inner = np.asarray(start.get("T_world_inner"), dtype=np.float64)
        except (TypeError, ValueError, OverflowError) as err:
            raise DemoFormatError(f"{where}: meta['start']['T_world_inner'] is not numeric: {_short(str(err))}") \
                from None
        if inner.shape != (4, 4) or not np.all(np.isfinite(inner)):
            raise DemoFormatError(f"{where}: meta['start'] of a 6-DOF demonstration must hold a finite 4x4 "
                                  f"T_world_inner, got shape {inner.shape}")


def _pad(size: int) -> int:
    return (-size) % ALIGN


def _encode(arrays: Mapping[str, np.ndarray], meta: Mapping[str, Any], where: str, task: str = TASK_3D,
            version: int = FORMAT_VERSION) -> list[bytes]:
    """The file's bytes as chunks (the last one is the digest)."""
    if task not in TASKS:
        raise DemoFormatError(f"{where}: task {_short(task)} is not one of {list(TASKS)}")
    if isinstance(version, bool) or version not in READ_VERSIONS:
        raise DemoFormatError(f"{where}: format version {_short(version)} is not one of {list(READ_VERSIONS)}")
    if version == 1 and task != TASK_3D:
        raise DemoFormatError(f"{where}: format version 1 holds only 3-DOF demonstrations, not task {task!r}")
    checked, n = _check_arrays(arrays, where, task)
    meta_json = _jsonable(meta, "meta", depth=2)
    _check_meta(meta_json, n, where, task)
    entries, blobs, offset = [], [], 0
    for name, arr in checked.items():
        offset += _pad(offset)
        entries.append({"dtype": arr.dtype.str, "name": name, "nbytes": arr.nbytes, "offset": offset,
                        "shape": list(arr.shape)})
        blobs.append((offset, arr.tobytes(order="C")))
        offset += arr.nbytes
    header = {"arrays": entries, "format": FORMAT_NAME, "length": n, "meta": meta_json, "version": version}
    if version >= 2:
        header["task"] = task
    header_bytes = json.dumps(header, sort_keys=True, separators=(",", ":"), ensure_ascii=False,
                              allow_nan=True).encode("utf-8")
    if len(header_bytes) > MAX_HEADER_BYTES:
        raise DemoFormatError(f"{where}: the header would be {len(header_bytes)} bytes, more than the "
                              f"{MAX_HEADER_BYTES} a reader accepts (meta too large)")
    size = _PREAMBLE.size + len(header_bytes) + _pad(_PREAMBLE.size + len(header_bytes)) + offset + DIGEST_BYTES
    if size > MAX_FILE_BYTES:
        raise DemoFormatError(f"{where}: the file would be {size} bytes, more than the {MAX_FILE_BYTES} a "
                              "reader accepts (split the recording)")
    head = _PREAMBLE.pack(MAGIC, version, len(header_bytes)) + header_bytes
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
def encode_demonstration(arrays: Mapping[str, np.ndarray], meta: Mapping[str, Any], task: str = TASK_3D,
                         version: int = FORMAT_VERSION) -> bytes:
    """The exact bytes :func:`write_demonstration` writes (validated)."""
    return b"".join(_encode(arrays, meta, "demonstration", task, version))


def write_demonstration(path: str | os.PathLike[str], arrays: Mapping[str, np.ndarray],
                        meta: Mapping[str, Any], task: str = TASK_3D, version: int = FORMAT_VERSION) -> Path:
    """Validate and write one demonstration of `task` ("3d" or "6d") crash-safely to `path` (``.hsdemo`` is
    appended if missing), in format `version` (the current one; ``version=1``, 3-DOF only, writes the bytes
    the version-1 writer wrote, for compatibility tests and older readers).

    Written to ``<path>.partial``, flushed, fsync'ed, renamed over `path`, then the directory fsync'ed.
    Raises DemoFormatError (before touching the disk) when the arrays or meta do not fit the format.
    """
    path = Path(path)
    if not path.name.endswith(SUFFIX):
        path = path.with_name(path.name + SUFFIX)
    chunks = _encode(arrays, meta, str(path), task, version)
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
        # An interrupted write in this process: nothing half-written stays. The cleanup never hides the first
        # error (on a read-only filesystem unlink raises EROFS even for a file that is not there).
        with contextlib.suppress(OSError):
            partial.unlink(missing_ok=True)
        raise
    _fsync_dir(path.parent)
    return path


def _fail(path: Path, problem: str) -> DemoFormatError:
    return DemoFormatError(f"{printable(path)}: {problem}")


class _Source(Protocol):
    """What the reader reads from: an open binary file or an io.BytesIO."""

    def read(self, size: int = -1, /) -> bytes: ...

    def readinto(self, buffer: memoryview, /) -> int | None: ...

    def seek(self, offset: int, whence: int = 0, /) -> int: ...


class _Malformed(Exception):
    """A header problem found while reading (turned into a DemoFormatError naming the file)."""


@dataclass(frozen=True)
class _Entry:
    name: str
    dtype: np.dtype[Any]
    shape: tuple[int, ...]
    offset: int
    nbytes: int


def _is_count(value: Any) -> bool:
    """A JSON integer (not a bool, not a float such as 1e3 or Infinity) in [0, MAX_FILE_BYTES]."""
    return type(value) is int and 0 <= value <= MAX_FILE_BYTES


def _unique_object(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise ValueError(f"duplicate key {_short(key)}")
        out[key] = value
    return out


def _parse_header(raw: bytes) -> dict[str, Any]:
    """The header's JSON object: UTF-8, nested at most MAX_JSON_DEPTH deep, no duplicate keys."""
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as err:
        raise _Malformed(f"the header is not UTF-8 ({err.reason} at byte {err.start})") from None
    depth = _json_depth(text)
    if depth > MAX_JSON_DEPTH:
        raise _Malformed(f"the header nests {depth} levels deep, more than the {MAX_JSON_DEPTH} the format allows")
    try:
        header = json.loads(text, object_pairs_hook=_unique_object)
    except (ValueError, RecursionError) as err:
        raise _Malformed(f"the header is not valid JSON ({_short(str(err))})") from None
    if not isinstance(header, dict):
        raise _Malformed(f"the header is a JSON {type(header).__name__}, not an object")
    return header


def _check_header(header: dict[str, Any], version: int) -> tuple[list[_Entry], int, dict[str, Any], str]:
    """The array entries (in file order), N, meta and task of a parsed header, every field checked against the
    task's schema before anything is allocated: types, signs and bounds, dtypes and shapes of the known arrays
    against N, nbytes against shape and dtype, and the layout (each array 64-byte aligned right after the
    previous one: no negative offset, overlap, duplicate or gap). _Malformed otherwise."""
    keys = _HEADER_KEYS[version]
    if set(header) != keys:
        missing, extra = sorted(keys - set(header)), sorted(set(header) - keys)
        raise _Malformed(f"header keys: missing {missing}, unknown {_short(extra)}")
    task = header.get("task", TASK_3D)
    if not isinstance(task, str) or task not in TASKS:
        raise _Malformed(f"header task {_short(task)} is not one of {list(TASKS)}")
    required, optional = task_schema(task)
    if header["format"] != FORMAT_NAME:
        raise _Malformed(f"header format is {_short(header['format'])}, expected {FORMAT_NAME!r}")
    if type(header["version"]) is not int or header["version"] != version:
        raise _Malformed(f"header version {_short(header['version'])} differs from the preamble's {version}")
    n = header["length"]
    if not _is_count(n) or n < 1:
        raise _Malformed(f"header length {_short(n)} is not a positive integer number of steps")
    if not isinstance(header["meta"], dict):
        raise _Malformed("meta must be a JSON object")
    entries = header["arrays"]
    if not isinstance(entries, list) or len(entries) > MAX_ARRAYS:
        raise _Malformed(f"'arrays' must be a list of at most {MAX_ARRAYS} entries")
    out: list[_Entry] = []
    seen: set[str] = set()
    position, previous = 0, None
    for i, e in enumerate(entries):
        if not isinstance(e, dict) or set(e) != _ENTRY_KEYS:
            raise _Malformed(f"arrays[{i}] must be an object with exactly the keys {sorted(_ENTRY_KEYS)}")
        name = e["name"]
        if not isinstance(name, str) or not 1 <= len(name) <= MAX_NAME_CHARS:
            raise _Malformed(f"arrays[{i}]: name {_short(name)} is not a string of 1 to {MAX_NAME_CHARS} characters")
        if name in seen:
            raise _Malformed(f"array {name!r} is listed twice")
        seen.add(name)
        dtype_str = e["dtype"]
        if not isinstance(dtype_str, str) or dtype_str not in STORABLE_DTYPES:
            raise _Malformed(f"array {name!r}: dtype {_short(dtype_str)} is not one of {list(STORABLE_DTYPES)}")
        shape = e["shape"]
        if not isinstance(shape, list) or len(shape) > MAX_NDIM or not all(_is_count(d) for d in shape):
            raise _Malformed(f"array {name!r}: shape {_short(shape)} is not a list of at most {MAX_NDIM} "
                             "non-negative integers")
        schema = required.get(name) or optional.get(name)
        if schema is not None:
            expected = ((n + 1) if schema[2] == "obs" else n, *schema[1])
            if dtype_str != schema[0]:
                raise _Malformed(f"array {name!r} has dtype {dtype_str!r}, the format stores it as {schema[0]!r}")
            if tuple(shape) != expected:
                raise _Malformed(f"array {name!r} has shape {tuple(shape)}, expected {expected} "
                                 f"(N = {n} steps from the header's length)")
        dtype = np.dtype(dtype_str)
        nbytes, offset = e["nbytes"], e["offset"]
        if not _is_count(nbytes) or nbytes != math.prod(shape) * dtype.itemsize:
            raise _Malformed(f"array {name!r}: nbytes {_short(nbytes)} does not fit {dtype_str} {tuple(shape)}")
        if type(offset) is not int:
            raise _Malformed(f"array {name!r}: offset {_short(offset)} is not an integer")
        if offset < 0 or offset % ALIGN:
            raise _Malformed(f"array {name!r}: offset {offset} is not a non-negative multiple of {ALIGN}")
        expected_offset = position + _pad(position)
        if offset < expected_offset:
            raise _Malformed(f"array {name!r}: offset {offset} overlaps array {previous!r}, which ends at {position}")
        if offset > expected_offset:
            raise _Malformed(f"array {name!r}: offset {offset} leaves a gap after "
                             f"{'the header' if previous is None else repr(previous)} (expected {expected_offset}: "
                             "arrays are stored back to back, 64-byte aligned)")
        position, previous = offset + nbytes, name
        if position > MAX_FILE_BYTES:
            raise _Malformed(f"the arrays up to {name!r} need {position} bytes, more than a file may have")
        out.append(_Entry(name, dtype, tuple(shape), offset, nbytes))
    missing = [k for k in required if k not in seen]
    if missing:
        raise _Malformed(f"missing arrays {missing} (task {task!r})")
    return out, n, header["meta"], task


def _read_exact(fh: _Source, size: int) -> bytes:
    return fh.read(size)


def _read_into(fh: _Source, view: memoryview) -> int:
    filled = 0
    while filled < len(view):
        got = fh.readinto(view[filled:])
        if not got:
            break
        filled += got
    return filled


def _checksum_ok(fh: _Source, size: int) -> bool:
    """Whether the file's last 32 bytes are the SHA-256 of the rest (streamed in 1 MiB chunks)."""
    if size < DIGEST_BYTES:
        return False
    fh.seek(0)
    digest, left = hashlib.sha256(), size - DIGEST_BYTES
    while left > 0:
        chunk = fh.read(min(left, 2**20))
        if not chunk:
            return False
        digest.update(chunk)
        left -= len(chunk)
    return digest.digest() == fh.read(DIGEST_BYTES)


@dataclass(frozen=True)
class DecodedFile:
    """What a file holds: its arrays, meta, format version and task ("3d" or "6d")."""

    arrays: dict[str, np.ndarray]
    meta: dict[str, Any]
    version: int
    task: str


def _decode(fh: _Source, size: int, path: Path) -> DecodedFile:
    """Validate and decode a file of `size` bytes read from `fh` (at its start). Reads the preamble, then
    the header (bounded), checks every header field, then reads exactly the arrays the header describes
    into their own buffers while hashing: memory stays within the file's size plus the header."""
    preamble = _read_exact(fh, min(size, _PREAMBLE.size))
    if len(preamble) < _PREAMBLE.size:
        if not MAGIC.startswith(preamble[: len(MAGIC)]):
            raise _fail(path, "bad magic: not a hapticsim demonstration file")
        raise _fail(path, f"truncated: {size} bytes, shorter than the {_PREAMBLE.size}-byte preamble")
    magic, version, header_len = _PREAMBLE.unpack(preamble)
    if magic != MAGIC:
        raise _fail(path, f"bad magic {magic!r}: not a hapticsim demonstration file (expected {MAGIC!r})")
    if version not in READ_VERSIONS:
        newer = " (written by a newer hapticsim)" if version > FORMAT_VERSION else ""
        raise _fail(path, f"unsupported format version {version}{newer}; this hapticsim reads versions "
                          f"{', '.join(map(str, READ_VERSIONS))}")
    if size > MAX_FILE_BYTES:
        raise _fail(path, f"{size} bytes, more than the {MAX_FILE_BYTES} a demonstration file may have (not read)")
    header_end = _PREAMBLE.size + header_len
    if header_len > MAX_HEADER_BYTES:
        problem = f"header length {header_len} exceeds the format's bound of {MAX_HEADER_BYTES} bytes"
        raise _fail(path, problem if _checksum_ok(fh, size) else f"corrupted: checksum mismatch ({problem})")
    if header_end + DIGEST_BYTES > size:
        raise _fail(path, f"truncated: the header needs {header_end} bytes and the checksum {DIGEST_BYTES} more, "
                          f"the file has {size}")
    header_bytes = _read_exact(fh, header_len)
    if len(header_bytes) != header_len:
        raise _fail(path, "truncated while reading the header (the file shrank)")
    try:
        entries, n, meta, task = _check_header(_parse_header(header_bytes), version)
    except _Malformed as err:
        if not _checksum_ok(fh, size):
            raise _fail(path, f"corrupted: checksum mismatch ({err})") from None
        raise _fail(path, f"malformed header: {err}") from None
    data_start = header_end + _pad(header_end)
    data_end = entries[-1].offset + entries[-1].nbytes if entries else 0
    expected_size = data_start + data_end + DIGEST_BYTES
    if size < expected_size:
        raise _fail(path, f"truncated: {size} bytes, the header describes {expected_size}")
    if size > expected_size:
        raise _fail(path, f"{size - expected_size} unexpected trailing bytes after the checksum "
                          f"(the header describes {expected_size})")
    digest = hashlib.sha256(preamble)
    digest.update(header_bytes)
    padding = _read_exact(fh, data_start - header_end)
    digest.update(padding)
    arrays: dict[str, np.ndarray] = {}
    position = 0
    for e in entries:
        gap = _read_exact(fh, e.offset - position)
        digest.update(gap)
        flat = np.empty(e.nbytes // e.dtype.itemsize, dtype=e.dtype)
        view = flat.data.cast("B")
        if len(gap) != e.offset - position or _read_into(fh, view) != e.nbytes:
            raise _fail(path, "truncated while reading the arrays (the file shrank)")
        digest.update(view)
        arrays[e.name] = flat.reshape(e.shape).astype(e.dtype.newbyteorder("="), copy=False)
        position = e.offset + e.nbytes
    if digest.digest() != _read_exact(fh, DIGEST_BYTES):
        raise _fail(path, "corrupted: SHA-256 checksum mismatch (the file was altered or damaged)")
    _check_meta(meta, n, str(printable(path)), task)
    return DecodedFile(arrays, meta, version, task)


def decode_demonstration(data: bytes, path: str | os.PathLike[str] = "<bytes>") -> tuple[dict[str, np.ndarray],
                                                                                       dict[str, Any]]:
    """Validate `data` (a whole file) and return (arrays, meta); DemoFormatError naming `path` otherwise."""
    decoded = _decode(io.BytesIO(data), len(data), Path(path))
    return decoded.arrays, decoded.meta


def decode_file(data: bytes, path: str | os.PathLike[str] = "<bytes>") -> DecodedFile:
    """Validate `data` (a whole file) and return what it holds, version and task included."""
    return _decode(io.BytesIO(data), len(data), Path(path))


def read_file(path: str | os.PathLike[str]) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """(arrays, meta) of one ``.hsdemo`` file, validated (:func:`read_decoded` also gives its version and task)."""
    decoded = read_decoded(path)
    return decoded.arrays, decoded.meta


def read_decoded(path: str | os.PathLike[str]) -> DecodedFile:
    """One ``.hsdemo`` file, validated; DemoFormatError naming the file and the problem otherwise.

    Only regular files are read (a device such as /dev/zero, a pipe or a socket is refused before it is
    opened), the magic and the bounded header first, then exactly the bytes the header describes."""
    path = Path(path)
    if path.name.endswith(PARTIAL_SUFFIX):
        raise _fail(path, "incomplete: a .partial file is a write that did not finish (the writer was killed)")
    try:
        info = os.stat(path)
        if stat.S_ISDIR(info.st_mode):
            raise _fail(path, "is a directory, not a demonstration file")
        if not stat.S_ISREG(info.st_mode):
            raise _fail(path, "not a regular file (a device, pipe or socket): refused")
        # O_NONBLOCK: if a pipe replaced the file since the stat, opening it does not wait for a writer.
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
        with open(fd, "rb") as fh:
            info = os.fstat(fh.fileno())
            if not stat.S_ISREG(info.st_mode):
                raise _fail(path, "not a regular file (a device, pipe or socket): refused")
            decoded = _decode(fh, info.st_size, path)
    except FileNotFoundError:
        raise _fail(path, "no such file") from None
    except OSError as err:
        raise _fail(path, f"cannot read: {err.strerror or err}") from None
    return decoded
