"""Property-based fuzzing of the .hsdemo reader: any bytes, mutations of a valid file, and headers forged with a
correct checksum give a valid Demonstration or a DemoFormatError naming the file, within time and memory
bounds (tests/fuzz/properties.py). Examples per test: the Hypothesis profile (``--hypothesis-profile ci`` in
scripts/test.sh). Every file of tests/fuzz/corpus/hsdemo/ is replayed as a regression test."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "fuzz"))
from properties import (  # noqa: E402
    bounded,
    check_hsdemo,
    corpus_files,
    forge_hsdemo,
    split_hsdemo,
    with_checksum,
)

from hapticsim.demos import DemoFormatError, codec  # noqa: E402

SECONDS = 10.0
MAX_BYTES = 16 << 20  # inputs are at most ~20 kB: a reader that allocates what a header claims would exceed it
SEEDS = [p.read_bytes() for p in corpus_files("hsdemo") if p.name.startswith("v1_")]

json_values = st.recursive(
    st.none() | st.booleans() | st.integers() | st.integers(min_value=-2**70, max_value=2**70)
    | st.floats(allow_nan=True, allow_infinity=True) | st.text(max_size=20)
    | st.sampled_from(["<f8", "<f4", ">f8", "|u1", "|O", "(3,)f8", "V8", "action", "visual", "time_s"]),
    lambda children: st.lists(children, max_size=4) | st.dictionaries(st.text(max_size=8), children, max_size=4),
    max_leaves=12,
)


def _check(data: bytes) -> None:
    with bounded(SECONDS, MAX_BYTES, f"reading {len(data)} bytes"):
        check_hsdemo(data)


def _paths(value: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Every path to a node of a JSON value."""
    out = [prefix]
    if isinstance(value, dict):
        for k, v in value.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            out += _paths(v, (*prefix, i))
    return out


def _replace(value: Any, path: tuple[Any, ...], new: Any) -> Any:
    if not path:
        return new
    head, *rest = path
    copy = dict(value) if isinstance(value, dict) else list(value)
    copy[head] = _replace(value[head], tuple(rest), new)
    return copy


@given(st.binary(max_size=4096))
def test_any_bytes(data: bytes) -> None:
    _check(data)


@given(st.integers(0, 3), st.integers(0, 2**64 - 1), st.binary(max_size=2048))
def test_any_bytes_behind_a_valid_magic(version: int, header_len: int, rest: bytes) -> None:
    _check(codec.MAGIC + version.to_bytes(4, "little") + header_len.to_bytes(8, "little") + rest)


@given(st.sampled_from(SEEDS), st.data())
def test_mutated_valid_files(seed: bytes, data: st.DataObject) -> None:
    """Byte-level mutations (what damage or a careless edit does); each is also checked with a forged checksum."""
    out = bytearray(seed)
    for _ in range(data.draw(st.integers(1, 4), label="mutations")):
        kind = data.draw(st.sampled_from(["flip", "set", "insert", "delete", "truncate", "splice"]))
        at = data.draw(st.integers(0, max(len(out) - 1, 0)))
        if kind == "flip" and out:
            out[at] ^= 1 << data.draw(st.integers(0, 7))
        elif kind == "set":
            out[at:at + 8] = data.draw(st.binary(min_size=1, max_size=8))
        elif kind == "insert":
            out[at:at] = data.draw(st.binary(min_size=1, max_size=256))
        elif kind == "delete":
            del out[at:at + data.draw(st.integers(1, 256))]
        elif kind == "truncate":
            del out[at:]
        elif kind == "splice":
            other = data.draw(st.sampled_from(SEEDS))
            out[at:] = other[at:]
    _check(bytes(out))


@given(st.sampled_from(SEEDS), st.data())
def test_forged_headers(seed: bytes, data: st.DataObject) -> None:
    """A node of a valid file's header replaced by any JSON value, the checksum recomputed: what a forger sends."""
    raw, body = split_hsdemo(seed)
    header = json.loads(raw)
    for _ in range(data.draw(st.integers(1, 3), label="edits")):
        path = data.draw(st.sampled_from(_paths(header)), label="path")
        header = _replace(header, path, data.draw(json_values, label="value"))
    text = json.dumps(header, sort_keys=data.draw(st.booleans()), separators=(",", ":")).encode()
    _check(forge_hsdemo(text, body))


@given(st.sampled_from(SEEDS), st.data())
def test_forged_header_text(seed: bytes, data: st.DataObject) -> None:
    """Characters of the header's JSON text inserted, deleted or replaced (brackets, quotes, digits, escapes)."""
    raw, body = split_hsdemo(seed)
    text = bytearray(raw)
    alphabet = st.sampled_from([b"[", b"]", b"{", b"}", b'"', b"\\", b",", b":", b"-", b"1e309", b"Infinity",
                                b"NaN", b"9" * 30, b"\xff", b"\\ud800", b"[" * 200])
    for _ in range(data.draw(st.integers(1, 4), label="edits")):
        at = data.draw(st.integers(0, len(text)))
        width = data.draw(st.integers(0, 4))
        text[at:at + width] = data.draw(alphabet)
    _check(forge_hsdemo(bytes(text), body))


@given(st.sampled_from(SEEDS), st.data())
def test_file_and_bytes_readers_agree(tmp_path_factory: pytest.TempPathFactory, seed: bytes,
                                      data: st.DataObject) -> None:
    """read_file (stat, open, bounded reads) and decode_demonstration give the same result for the same bytes."""
    out = bytearray(with_checksum(seed) if data.draw(st.booleans()) else seed)
    at = data.draw(st.integers(0, len(out) - 1))
    out[at] ^= 1 << data.draw(st.integers(0, 7))
    fixed = with_checksum(bytes(out))
    path = tmp_path_factory.mktemp("fuzz") / "demo.hsdemo"
    path.write_bytes(fixed)
    with bounded(SECONDS, MAX_BYTES, "reading a file"):
        try:
            from_bytes: Any = codec.decode_demonstration(fixed, path)
        except DemoFormatError as err:
            from_bytes = str(err)
        try:
            from_file: Any = codec.read_file(path)
        except DemoFormatError as err:
            from_file = str(err)
    if isinstance(from_bytes, str) or isinstance(from_file, str):
        assert from_bytes == from_file
    else:
        assert from_bytes[1] == from_file[1]
        assert {k: v.tobytes() for k, v in from_bytes[0].items()} == {k: v.tobytes() for k, v in from_file[0].items()}


@pytest.mark.parametrize("path", corpus_files("hsdemo"), ids=lambda p: p.name)
def test_corpus_file_replays(path: Path) -> None:
    """Seeds and every input a fuzzer found: each keeps giving a valid object or a DemoFormatError; the
    ``v1_*`` seeds (written by the first version-1 writer) and ``v2_*`` seeds (version 2: ``v2_6d_*`` a 6-DOF
    demonstration) still load, and ``refused_*`` files (issue 11's forged files, checksummed) are still refused."""
    _check(path.read_bytes())
    if path.name.startswith(("v1_", "v2_")):
        decoded = codec.read_decoded(path)
        assert decoded.version == int(path.name[1]) and decoded.task == ("6d" if path.name.startswith("v2_6d_")
                                                                        else "3d")
    if path.name.startswith("refused_"):
        with pytest.raises(DemoFormatError, match="malformed header"):
            codec.read_file(path)
