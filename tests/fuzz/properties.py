"""The fuzzing properties shared by the Hypothesis tests (tests/py/test_fuzz_*.py) and the atheris harnesses
(tests/fuzz/atheris_*.py): a file a stranger sends gives either a valid object or the project's own error
type, never another exception, a hang, or memory beyond a bound.

Each ``check_*`` function takes the bytes of one file, runs the public loader on them and raises
:class:`PropertyViolation` (or lets the loader's unexpected exception through) when the property fails;
:func:`bounded` adds the time and memory bounds. Files of ``corpus/<target>/`` are seeds for both fuzzers
and, replayed by the tests, regression tests: a crashing input found by either becomes a corpus file.
"""

from __future__ import annotations

import hashlib
import signal
import struct
import tracemalloc
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

CORPUS = Path(__file__).resolve().parent / "corpus"
T = TypeVar("T")


class PropertyViolation(AssertionError):
    """The loader broke the fuzzing property (wrong error type, bad message, invalid object, hang, memory)."""


class Hang(BaseException):
    """Raised by the alarm of :func:`bounded` (a BaseException, so that no ``except Exception`` swallows it)."""


@contextmanager
def bounded(seconds: float, max_bytes: int, what: str) -> Iterator[None]:
    """Fail with PropertyViolation when the block runs longer than `seconds` (wall clock, SIGALRM) or its
    Python and numpy allocations peak above `max_bytes` (tracemalloc)."""

    def alarm(signum: int, frame: Any) -> None:
        raise Hang(f"{what}: still running after {seconds} s")

    previous = signal.signal(signal.SIGALRM, alarm)
    tracing = tracemalloc.is_tracing()
    if not tracing:
        tracemalloc.start()
    tracemalloc.reset_peak()
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    except Hang as err:
        raise PropertyViolation(str(err)) from None
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
        _, peak = tracemalloc.get_traced_memory()
        if not tracing:
            tracemalloc.stop()
    if peak > max_bytes:
        raise PropertyViolation(f"{what}: allocated {peak} bytes, more than the bound of {max_bytes}")


def corpus_files(target: str) -> list[Path]:
    return sorted(p for p in (CORPUS / target).iterdir() if p.is_file())


def _check_message(err: BaseException, where: str | None) -> None:
    """One line (a CLI prints it as it is), of bounded length, naming the file when `where` is given."""
    message = str(err)
    if where is not None and where not in message:
        raise PropertyViolation(f"the error does not name the file {where!r}: {message[:300]!r}")
    if len(message) > 2000 or "\n" in message:
        raise PropertyViolation(f"an error message of {len(message)} characters, not one short line: "
                                f"{message[:300]!r}...")


# ------------------------------------------------------------------------------------------- .hsdemo
def with_checksum(data: bytes) -> bytes:
    """`data` with its last 32 bytes replaced by the SHA-256 of the rest, as a forger would (so the fuzzers
    reach the checks behind the checksum)."""
    body = data[:-32] if len(data) >= 32 else data
    return body + hashlib.sha256(body).digest()


def forge_hsdemo(header_json: bytes, data_section: bytes, version: int = 1) -> bytes:
    """A ``.hsdemo`` file of this raw header and data section, correctly padded and checksummed."""
    head = struct.pack("<10sIQ", b"HSDEMO\r\n\x1a\n", version, len(header_json)) + header_json
    return with_checksum(head + b"\0" * ((-len(head)) % 64) + data_section + b"\0" * 32)


def split_hsdemo(data: bytes) -> tuple[bytes, bytes]:
    """(raw header, data section) of a well-formed file."""
    header_len = struct.unpack_from("<Q", data, 14)[0]
    end = 22 + header_len
    return data[22:end], data[end + (-end) % 64:-32]


def check_hsdemo(data: bytes) -> None:
    """The .hsdemo reader on `data` as it is and with a forged checksum: a Demonstration whose arrays follow
    the schema, or a DemoFormatError naming the file."""
    from hapticsim.demos import codec
    from hapticsim.demos.dataset import Demonstration

    for candidate in (data, with_checksum(data)):
        try:
            decoded = codec.decode_file(candidate, "<fuzzed.hsdemo>")
        except codec.DemoFormatError as err:
            _check_message(err, "<fuzzed.hsdemo>")
            continue
        _check_demonstration(Demonstration(arrays=decoded.arrays, meta=decoded.meta, task=decoded.task,
                                           version=decoded.version))


def _check_demonstration(demo: Any) -> None:
    """What a caller may rely on for a file the reader accepted."""
    from hapticsim.demos import codec

    n = demo.length
    required, optional = codec.task_schema(demo.task)
    for name, (dtype, tail, rows) in {**required, **optional}.items():
        if name not in demo.arrays:
            if name in required:
                raise PropertyViolation(f"accepted without the required array {name!r}")
            continue
        arr = demo.arrays[name]
        expected = ((n + 1) if rows == "obs" else n, *tail)
        if arr.shape != expected or arr.dtype != np.dtype(dtype):
            raise PropertyViolation(f"accepted {name!r} as {arr.dtype} {arr.shape}, the schema says {dtype} {expected}")
    if demo.meta.get("length") != n or not isinstance(demo.meta.get("success"), bool):
        raise PropertyViolation(f"accepted meta that does not match the arrays: {str(demo.meta)[:200]}")
    demo.summary()
    for mode in ("force", "position") if demo.task == codec.TASK_6D else ("force", "visual", "position"):
        if demo.observations(mode).shape[0] != n:
            raise PropertyViolation(f"{mode} observations do not have N = {n} rows")
    demo.actions()
    demo.start_state()


# ------------------------------------------------------------------------------------------- configs
def check_config(data: bytes, directory: Path) -> None:
    """The YAML configuration loader (hapticsim.il.config.load_config) on a file of these bytes: a
    StudyConfig, or a ConfigError (naming the file or the key path)."""
    import warnings

    from hapticsim.il import config

    path = directory / "fuzzed_config.yaml"
    path.write_bytes(data)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", config.UnsupportedConfigWarning)
        try:
            result = config.load_config(path)
        except config.ConfigError as err:
            _check_message(err, None)
            return
    if not isinstance(result, config.StudyConfig):
        raise PropertyViolation(f"load_config returned a {type(result).__name__}")
    config.dump_config(result)


# ------------------------------------------------------------------------------------------- run files
def run_file_error() -> type[BaseException]:
    """The error type the run-folder loaders raise for a file they refuse."""
    from hapticsim.errors import ArtifactError

    return ArtifactError


def check_run_file(load: Callable[[Path], Any], path: Path) -> None:
    """One run-folder loader (`load`, given the path) on a fuzzed file: it returns, or raises the project's
    ArtifactError (or ConfigError, for a manifest's embedded configuration) naming a file of the folder
    (a model's loader may name the manifest beside it)."""
    from hapticsim.il.config import ConfigError

    try:
        load(path)
    except (run_file_error(), ConfigError) as err:
        _check_message(err, str(path.parent))
