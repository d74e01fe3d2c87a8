"""The configuration converter: plain YAML values to the settings dataclasses, with errors naming key paths.

:func:`build` makes a dataclass instance from a mapping: unknown keys are refused (with the closest known
key), each value is checked and converted against the field's annotation (:func:`convert`: ``bool`` is not
an integer, an integral float is, numbers become ``float``, nested mappings nested dataclasses); a field's
``metadata["structure"]`` function replaces the annotation's conversion, and a class's ``check_raw``
classmethod sees the raw mapping first. The dataclasses' own ``__post_init__`` checks (``check_positive``
...) raise :class:`ConfigError` through :func:`config_error`, which prefixes the dotted path of the mapping
being built (a context variable, pushed by :func:`at_key`): every message names the key's full path.

Hand-written rather than cattrs (which ML-Agents uses) or pydantic: both name the path of type errors and
unknown keys, but neither passes the path to the checks and warnings raised in ``__post_init__`` (which then
name the parent mapping, or lose the message), cattrs' default ``int`` accepts ``True`` and truncates
``2.5``, and neither offers the closest-key hint; reproducing today's messages took as much code as this.
"""

from __future__ import annotations

import contextlib
import dataclasses
import difflib
import math
import reprlib
import types
import typing
import warnings
from collections.abc import Iterator, Mapping
from contextvars import ContextVar
from typing import Any, Union

from hapticsim.errors import HapticsimError

__all__ = [
    "ConfigError",
    "UnsupportedConfigWarning",
    "at_key",
    "build",
    "check_at_most",
    "check_choice",
    "check_finite",
    "check_non_negative",
    "check_positive",
    "check_unit_interval",
    "coerce_fields",
    "config_error",
    "convert",
    "did_you_mean",
    "key_name",
    "key_path",
    "short_repr",
    "warn_unsupported",
]


class ConfigError(HapticsimError, ValueError):
    """A configuration value is refused; ``path`` is the key's dotted path (``behaviors.X.max_steps``)."""

    def __init__(self, path: str, message: str) -> None:
        if len(message) > MAX_MESSAGE_CHARS:  # values are shortened where they are printed; this is the backstop
            message = message[:MAX_MESSAGE_CHARS] + "... (shortened)"
        # keys are escaped where they are printed (key_name); this backstop keeps the message one line
        path, message = (" ".join(text.splitlines()) for text in (path, message))
        self.path = path
        self.message = message
        super().__init__(f"{path}: {message}" if path else message)


class UnsupportedConfigWarning(UserWarning):
    """A key ML-Agents accepts but hapticsim does not implement (it is accepted and has no effect)."""


MAX_MESSAGE_CHARS = 1000
_REPR = reprlib.Repr()  # Python 3.10/3.11 Repr takes no arguments
_REPR.maxstring = _REPR.maxother = 80
_REPR.maxlist = _REPR.maxtuple = _REPR.maxdict = _REPR.maxset = _REPR.maxfrozenset = 6
_REPR.maxlevel = 3
_REPR.maxlong = 40


def short_repr(value: Any) -> str:
    """``repr(value)`` shortened for a message (long strings, big or deeply nested containers elided): a
    hostile configuration cannot make an error message large."""
    return _REPR.repr(value)


# ---------------------------------------------------------------------------------------------------------
# Path context: the dotted path of the mapping being built, so that errors and warnings raised in the
# dataclasses' __post_init__ name the full key path. Outside load_config it is empty (relative paths).

_PATH: ContextVar[tuple[str, ...]] = ContextVar("hapticsim_il_config_path", default=())


def key_path(key: str = "") -> str:
    parts = _PATH.get()
    return ".".join(key_name(k) for k in ((*parts, key) if key else parts))


def key_name(key: str) -> str:
    """A key as it is printed in a path: as written, quoted (escaped) when it holds a line break or another
    unprintable character (a message stays one line), shortened past 80 characters."""
    if not key.isprintable():
        return short_repr(key)
    return key if len(key) <= 80 else key[:77] + "..."


@contextlib.contextmanager
def at_key(key: str) -> Iterator[None]:
    token = _PATH.set((*_PATH.get(), key))
    try:
        yield
    finally:
        _PATH.reset(token)


def config_error(key: str, message: str) -> ConfigError:
    return ConfigError(key_path(key), message)


def warn_unsupported(key: str, why: str) -> None:
    warnings.warn(f"{key_path(key)}: {why}", UnsupportedConfigWarning, stacklevel=3)


def did_you_mean(key: str, allowed: typing.Iterable[str]) -> str:
    allowed = list(allowed)
    close = difflib.get_close_matches(key, allowed, n=1)
    if close:
        return f"unknown key (did you mean {close[0]}?)"
    return f"unknown key (expected one of: {', '.join(allowed)})"


# ---------------------------------------------------------------------------------------------------------
# Value checks used by the dataclasses (they raise with the field's path).


def check_positive(obj: object, name: str) -> None:
    value = getattr(obj, name)
    if value <= 0:
        raise config_error(name, f"must be positive, got {short_repr(value)}")


def check_at_most(obj: object, name: str, bound: int | float, why: str) -> None:
    """A sanity bound: ``why`` says what a larger value would cost."""
    value = getattr(obj, name)
    if value > bound:
        raise config_error(name, f"must be at most {bound} ({why}), got {short_repr(value)}")


def check_non_negative(obj: object, name: str) -> None:
    value = getattr(obj, name)
    if value < 0:
        raise config_error(name, f"must be non-negative, got {short_repr(value)}")


def check_unit_interval(obj: object, name: str) -> None:
    """(0, 1]: discount factors, GAE lambda, PPO clip epsilon."""
    value = getattr(obj, name)
    if not 0.0 < value <= 1.0:
        raise config_error(name, f"must be in (0, 1], got {short_repr(value)}")


def check_finite(obj: object, name: str) -> None:
    value = getattr(obj, name)
    if isinstance(value, float) and not math.isfinite(value):
        raise config_error(name, f"must be finite, got {short_repr(value)}")


def check_choice(obj: object, name: str, choices: tuple[str, ...], note: str = "") -> None:
    value = getattr(obj, name)
    if value not in choices:
        raise config_error(name, f"expected one of {', '.join(choices)}{note}, got {short_repr(value)}")


# ---------------------------------------------------------------------------------------------------------
# Conversion from plain YAML values (type checks by the dataclasses' annotations).

_HINTS: dict[type, dict[str, Any]] = {}


def _hints(cls: type) -> dict[str, Any]:
    if cls not in _HINTS:
        _HINTS[cls] = typing.get_type_hints(cls)
    return _HINTS[cls]


def _type_name(tp: Any) -> str:
    names = {bool: "true or false", int: "an integer", float: "a number", str: "a string"}
    if tp in names:
        return names[tp]
    if dataclasses.is_dataclass(tp):
        return "a mapping"
    return getattr(tp, "__name__", str(tp))


def convert(tp: Any, value: Any, key: str) -> Any:
    """``value`` checked (and converted, for numbers and nested mappings) against annotation ``tp``."""
    origin = typing.get_origin(tp)
    if origin is Union or origin is types.UnionType:
        args = typing.get_args(tp)
        if value is None and type(None) in args:
            return None
        options = [a for a in args if a is not type(None)]
        if len(options) == 1:
            return convert(options[0], value, key)
        for option in options:  # several scalar options (EnvConfig.condition: str | int): first exact match
            if isinstance(value, option) and not (option is int and isinstance(value, bool)):
                return value
        raise config_error(key, f"expected {' or '.join(_type_name(o) for o in options)}, got {short_repr(value)}")
    if origin is dict:
        _, value_type = typing.get_args(tp)
        if dataclasses.is_dataclass(value_type):  # guidance.groups: {name: GroupGuidance}
            if not isinstance(value, Mapping):
                raise config_error(key, f"expected a mapping, got {short_repr(value)}")
            with at_key(key):
                return {str(k): convert(value_type, v, str(k)) for k, v in value.items()}
        if value_type is Any:
            if not isinstance(value, Mapping):
                raise config_error(key, f"expected a mapping, got {short_repr(value)}")
            return dict(value)
        raise TypeError(f"unsupported annotation {tp!r}")  # pragma: no cover (schema error)
    if tp is Any:
        return value
    if isinstance(tp, type) and dataclasses.is_dataclass(tp):
        if isinstance(value, tp):
            return value
        with at_key(key):
            return build(tp, value)
    if tp is bool:
        if isinstance(value, bool):
            return value
    elif tp is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
        if isinstance(value, float) and value.is_integer():
            return int(value)
    elif tp is float:
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return float(value)
    elif tp is str:
        if isinstance(value, str):
            return value
    else:  # pragma: no cover (schema error)
        raise TypeError(f"unsupported annotation {tp!r}")
    raise config_error(key, f"expected {_type_name(tp)}, got {short_repr(value)}")


def _convert_field(f: dataclasses.Field[Any], tp: Any, value: Any) -> Any:
    """A field's value converted by its ``metadata["structure"]`` function (value, key) if it has one, else by
    its annotation."""
    structure = f.metadata.get("structure")
    return structure(value, f.name) if structure is not None else convert(tp, value, f.name)


def coerce_fields(obj: Any) -> None:
    """Check and convert every field of a dataclass instance in place (idempotent)."""
    hints = _hints(type(obj))
    for f in dataclasses.fields(obj):
        setattr(obj, f.name, _convert_field(f, hints[f.name], getattr(obj, f.name)))


def build(cls: type, data: Any) -> Any:
    """Instance of dataclass ``cls`` from mapping ``data`` (the path context names ``data``'s key)."""
    if not isinstance(data, Mapping):
        raise config_error("", f"expected a mapping, got {short_repr(data)}")
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    for key in data:
        if not isinstance(key, str):
            raise config_error(str(key), "keys must be strings")
        if key not in fields:
            raise config_error(key, did_you_mean(key, fields))
    for name, f in fields.items():
        if name not in data and f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
            raise config_error(name, "required key is missing")
    check_raw = getattr(cls, "check_raw", None)
    if check_raw is not None:  # checks on the raw mapping before its values are converted
        check_raw(data)
    hints = _hints(cls)
    kwargs = {name: _convert_field(f, hints[name], data[name]) for name, f in fields.items() if name in data}
    try:
        return cls(**kwargs)
    except ConfigError:
        raise
    except ValueError as exc:  # EnvConfig.validate: "field: message"
        name, sep, rest = str(exc).partition(": ")
        if sep and name in fields:
            raise config_error(name, rest) from None
        raise config_error("", str(exc)) from None
