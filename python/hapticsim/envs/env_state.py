"""Environment state out and in, JSON-serialisable (no pickle on disk): the pieces shared by
:meth:`PipeInsertionEnv.get_state` and :meth:`PipeInsertionVecEnv.get_state`.

A state is a dict of plain JSON values (numbers, strings, lists, dicts): the C++ task state as the
``TaskState.to_array()`` list (versioned layout, ``hapticsim._core.task_state_layout()``), the numpy generators'
``bit_generator.state`` dicts, the episode starts and the configuration it was taken with. Python's ``json``
writes floats with ``repr``, which reads back to the same float, so a state written with ``json.dumps`` and read
with ``json.loads`` continues bit for bit.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any, Protocol, TypeVar

import numpy as np

from hapticsim import _core
from hapticsim.envs.start_states import Start, Start6D, check_start, check_start_6d

ENV_STATE_FORMAT = 1
# numpy's bit generators a saved generator state may name.
_BIT_GENERATORS = ("PCG64", "PCG64DXSM", "MT19937", "Philox", "SFC64")


def require_mapping(value: Any, name: str, keys: tuple[str, ...]) -> Mapping[str, Any]:
    """``value`` if it is a mapping holding ``keys``; ValueError naming ``name`` otherwise."""
    if not isinstance(value, Mapping):
        raise ValueError(f"{name}: expected a dict, got {type(value).__name__}")
    missing = [k for k in keys if k not in value]
    if missing:
        raise ValueError(f"{name}: missing {', '.join(repr(k) for k in missing)}")
    return value


def check_format(state: Any, kind: str, keys: tuple[str, ...]) -> Mapping[str, Any]:
    """The state dict of a ``kind`` (``"PipeInsertionEnv"`` ...) with ``keys``, or ValueError."""
    s = require_mapping(state, f"{kind} state", ("format", "kind", *keys))
    if s["kind"] != kind:
        raise ValueError(f"{kind} state: this is a {s['kind']!r} state")
    if s["format"] != ENV_STATE_FORMAT:
        raise ValueError(f"{kind} state: format {s['format']!r} is not supported (this version reads "
                         f"format {ENV_STATE_FORMAT})")
    return s


class _Config(Protocol):
    def to_dict(self) -> dict[str, Any]: ...


def check_config(saved: Any, config: _Config, name: str) -> None:
    """ValueError naming the first field where the saved configuration differs from ``config`` (an
    :class:`EnvConfig` or an ``Env6DConfig``)."""
    current = config.to_dict()
    s = require_mapping(saved, f"{name}.config", ())
    for key in sorted(set(current) | set(s)):
        if s.get(key) != current.get(key):
            raise ValueError(f"{name}: taken with {key}={s.get(key)!r}, this environment has "
                             f"{key}={current.get(key)!r}; set it on an environment built with the same "
                             f"{type(config).__name__}")


def rng_state(rng: np.random.Generator) -> dict[str, Any]:
    """The generator's ``bit_generator.state`` (a JSON-serialisable dict)."""
    return dict(rng.bit_generator.state)


def rng_from_state(state: Any, name: str) -> np.random.Generator:
    """A new generator in ``state`` (a :func:`rng_state` dict); ValueError naming ``name`` if it is not one."""
    s = require_mapping(state, name, ("bit_generator", "state"))
    kind = s["bit_generator"]
    if kind not in _BIT_GENERATORS:
        raise ValueError(f"{name}: unknown bit generator {kind!r} (expected one of {list(_BIT_GENERATORS)})")
    gen = np.random.Generator(getattr(np.random, kind)())
    try:
        gen.bit_generator.state = dict(s)
    except (TypeError, ValueError, KeyError, OverflowError) as exc:
        raise ValueError(f"{name}: not a {kind} state ({exc})") from None
    return gen


_S = TypeVar("_S")


def _state_from_list(values: Any, name: str, from_array: Callable[[np.ndarray], _S], size: int) -> _S:
    try:
        a = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected {size} numbers") from None
    try:
        return from_array(a)
    except ValueError as exc:
        raise ValueError(f"{name}: {exc}") from None


def task_state_from_list(values: Any, name: str) -> _core.TaskState:
    """A TaskState from its ``to_array()`` list; ValueError naming ``name`` and the field."""
    return _state_from_list(values, name, _core.TaskState.from_array, _core.TASK_STATE_SIZE)


def task_state_6d_from_list(values: Any, name: str) -> _core.TaskState6D:
    """A TaskState6D from its ``to_array()`` list; ValueError naming ``name`` and the field."""
    return _state_from_list(values, name, _core.TaskState6D.from_array, _core.TASK_STATE_6D_SIZE)


def start_to_json(start: Start | None) -> dict[str, Any] | None:
    if start is None:
        return None
    return {"T_world_outer": np.asarray(start.T_world_outer, dtype=np.float64).tolist(),
            "inner_tip_position_m": np.asarray(start.inner_tip_position_m, dtype=np.float64).tolist()}


def start_from_json(value: Any, name: str) -> Start | None:
    return None if value is None else check_start(value, name)


def start_6d_to_json(start: Start6D | None) -> dict[str, Any] | None:
    if start is None:
        return None
    return {"T_world_outer": np.asarray(start.T_world_outer, dtype=np.float64).tolist(),
            "T_world_inner": np.asarray(start.T_world_inner, dtype=np.float64).tolist()}


def start_6d_from_json(value: Any, name: str) -> Start6D | None:
    return None if value is None else check_start_6d(value, name)


def finite_array(values: Any, shape: tuple[int, ...], name: str, dtype: type[np.floating[Any]] = np.float64
                 ) -> np.ndarray:
    """``values`` as a finite array of ``shape`` and ``dtype``, or ValueError naming ``name``."""
    try:
        a = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected numbers of shape {shape}") from None
    if a.shape != shape:
        raise ValueError(f"{name}: expected shape {shape}, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name}: non-finite value")
    return a.astype(dtype)
