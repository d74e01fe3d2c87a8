"""The demonstration file format: exact round trip, determinism, crash safety, validation, loaders, replay."""

from __future__ import annotations

import hashlib
import json
import os
import signal
import struct
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
from demo_fixtures import record_rollout, synthetic_demonstration

from hapticsim.demos import (
    DemoFormatError,
    Demonstration,
    codec,
    load_directory,
    load_pairs,
    read_demonstration,
    write_demonstration,
)
from hapticsim.envs import EnvConfig

TESTS_DIR = Path(__file__).resolve().parent


@pytest.fixture(scope="module")
def contact_rollout() -> tuple[dict[str, np.ndarray], dict]:
    """A real environment episode that touches the rim and the walls (biased, noisy scripted operator)."""
    arrays, meta = record_rollout(condition=1, seed=0, noise=0.2, bias_m=0.006)
    assert meta["success"] and arrays["delta_coll"].sum() > 10
    assert np.abs(arrays["friction_force_n"]).max() > 1.0
    return arrays, meta


def test_a_failed_cleanup_does_not_hide_the_first_error(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """On a read-only filesystem the write fails and so does removing the .partial (EROFS even when it is not
    there): the caller sees the write's error, not the cleanup's."""
    import errno

    def refused(what: str) -> object:
        def fail(*args: object, **kwargs: object) -> None:
            raise OSError(errno.EROFS, f"Read-only file system ({what})")
        return fail

    arrays, meta = synthetic_demonstration(n=5, seed=1)
    monkeypatch.setattr(codec, "open", refused("the write"), raising=False)
    monkeypatch.setattr(Path, "unlink", refused("the cleanup"))
    with pytest.raises(OSError, match=r"Read-only file system \(the write\)") as info:
        write_demonstration(tmp_path / "demo_000", arrays, meta)
    assert info.value.__context__ is None


# ------------------------------------------------------------------------------ round trip, bytes
def test_round_trip_is_exact(tmp_path: Path) -> None:
    arrays, meta = synthetic_demonstration(n=17, seed=3)
    path = write_demonstration(tmp_path / "demo_000", arrays, meta)
    assert path.name == "demo_000.hsdemo" and path.exists()
    assert not list(tmp_path.glob("*.partial"))
    demo = read_demonstration(path)
    assert demo.path == path and demo.length == 17 and demo.success
    assert set(demo.arrays) == set(arrays)
    for name, value in arrays.items():
        got = demo.arrays[name]
        assert got.dtype == value.dtype, name
        assert got.shape == value.shape, name
        assert got.tobytes() == value.tobytes(), name  # bit-equal, NaN payloads and signed zeros included
    assert demo.meta == meta
    assert demo.env_config == EnvConfig().to_dict()
    assert demo.operator_style == meta["operator_style"]


def test_same_input_gives_byte_identical_files(tmp_path: Path) -> None:
    arrays, meta = synthetic_demonstration(n=9, seed=1)
    a = write_demonstration(tmp_path / "a.hsdemo", arrays, meta)
    time.sleep(0.01)
    b = write_demonstration(tmp_path / "b.hsdemo", {k: v.copy() for k, v in reversed(arrays.items())},
                            dict(reversed(meta.items())))
    assert a.read_bytes() == b.read_bytes()
    assert codec.encode_demonstration(arrays, meta) == a.read_bytes()


def test_same_seed_rollout_gives_byte_identical_files(tmp_path: Path) -> None:
    one = write_demonstration(tmp_path / "one", *record_rollout(condition=2, seed=5, noise=0.2, bias_m=0.006))
    two = write_demonstration(tmp_path / "two", *record_rollout(condition=2, seed=5, noise=0.2, bias_m=0.006))
    other = write_demonstration(tmp_path / "other", *record_rollout(condition=2, seed=6, noise=0.2, bias_m=0.006))
    assert one.read_bytes() == two.read_bytes()
    assert one.read_bytes() != other.read_bytes()


def test_layout_on_disk(tmp_path: Path) -> None:
    """The documented layout: magic, version, header length, sorted JSON header, 64-byte aligned arrays, SHA-256."""
    arrays, meta = synthetic_demonstration(n=5)
    data = write_demonstration(tmp_path / "d", arrays, meta).read_bytes()
    magic, version, header_len = struct.unpack_from("<10sIQ", data, 0)
    assert magic == b"HSDEMO\r\n\x1a\n" and version == 2 == codec.FORMAT_VERSION
    header_bytes = data[22:22 + header_len]
    header = json.loads(header_bytes)
    assert json.dumps(header, sort_keys=True, separators=(",", ":")).encode() == header_bytes
    assert header["format"] == "hapticsim.demonstration" and header["length"] == 5
    assert header["task"] == "3d" and header["version"] == 2
    names = [e["name"] for e in header["arrays"]]
    assert names == sorted(arrays)
    data_start = 22 + header_len + (-(22 + header_len)) % 64
    for e in header["arrays"]:
        assert e["offset"] % 64 == 0
        raw = data[data_start + e["offset"]:data_start + e["offset"] + e["nbytes"]]
        assert np.array_equal(np.frombuffer(raw, dtype=e["dtype"]).reshape(e["shape"]), arrays[e["name"]])
    assert hashlib.sha256(data[:-32]).digest() == data[-32:]


def test_writer_normalises_exact_dtypes_and_rejects_lossy_ones(tmp_path: Path) -> None:
    arrays, meta = synthetic_demonstration(n=4)
    arrays["delta_coll"] = arrays["delta_coll"].astype(bool)
    arrays["delta_mov"] = arrays["delta_mov"].astype(np.int64)
    arrays["action"] = arrays["action"].astype(np.float32)
    demo = read_demonstration(write_demonstration(tmp_path / "ok", arrays, meta))
    assert demo.arrays["delta_coll"].dtype == np.uint8 and demo.arrays["delta_mov"].dtype == np.int8
    assert np.array_equal(demo.arrays["action"], arrays["action"].astype(np.float64))
    bad = dict(arrays, delta_mov=np.full(5, 300))
    with pytest.raises(DemoFormatError, match="delta_mov"):
        write_demonstration(tmp_path / "bad", bad, meta)
    with pytest.raises(DemoFormatError, match="success"):
        write_demonstration(tmp_path / "bad", dict(arrays, success=np.full(4, 0.5)), meta)
    assert not list(tmp_path.glob("bad*"))


@pytest.mark.parametrize("change, words", [
    (lambda a, m: a.pop("visual"), "missing arrays \\['visual'\\]"),
    (lambda a, m: a.update(depth_m=np.zeros(3)), "'depth_m' has shape \\(3,\\), expected \\(7,\\)"),
    (lambda a, m: a.update(visual=np.zeros((7, 32, 4))), "'visual' has shape"),
    (lambda a, m: m.pop("start"), "missing keys \\['start'\\]"),
    (lambda a, m: m.pop("env_config"), "no environment config"),
    (lambda a, m: m.update(length=5), "meta\\['length'\\] is 5 but the arrays hold 6 steps"),
    (lambda a, m: m.update(when=object()), "cannot store a object"),
    (lambda a, m: m["start"].update(T_world_outer=[1, 2]), "4x4"),
])
def test_writer_validates(tmp_path: Path, change, words: str) -> None:  # type: ignore[no-untyped-def]
    arrays, meta = synthetic_demonstration(n=6)
    change(arrays, meta)
    with pytest.raises(DemoFormatError, match=words):
        write_demonstration(tmp_path / "x", arrays, meta)
    assert not list(tmp_path.iterdir())


# ------------------------------------------------------------------------------ damaged files
@pytest.fixture()
def good_file(tmp_path: Path) -> Path:
    return write_demonstration(tmp_path / "demo_007", *synthetic_demonstration(n=8))


def _expect_error(path: Path, *words: str) -> None:
    with pytest.raises(DemoFormatError) as err:
        read_demonstration(path)
    message = str(err.value)
    assert str(path) in message, message
    for w in words:
        assert w in message, message


def test_truncated_file_names_file_and_problem(good_file: Path) -> None:
    data = good_file.read_bytes()
    for size in (len(data) - 1, len(data) // 2, 200, 15, 5, 0):
        good_file.write_bytes(data[:size])
        _expect_error(good_file, "truncated")


def test_flipped_byte_fails_the_checksum(good_file: Path) -> None:
    data = bytearray(good_file.read_bytes())
    for where in (len(data) - 100, len(data) // 2, len(data) - 5):  # array bytes, array bytes, the digest
        flipped = bytearray(data)
        flipped[where] ^= 0x01
        good_file.write_bytes(bytes(flipped))
        _expect_error(good_file, "checksum mismatch")
    header_len = struct.unpack_from("<Q", data, 14)[0]
    flipped = bytearray(data)
    flipped[22 + header_len // 2] ^= 0x40  # inside the JSON header
    good_file.write_bytes(bytes(flipped))
    _expect_error(good_file, "corrupted")


def test_bad_magic(good_file: Path) -> None:
    data = bytearray(good_file.read_bytes())
    data[0:4] = b"PK\x03\x04"
    good_file.write_bytes(bytes(data))
    _expect_error(good_file, "bad magic", "not a hapticsim demonstration file")
    good_file.write_bytes(b"hello")
    _expect_error(good_file, "bad magic")


def test_future_version(good_file: Path) -> None:
    data = bytearray(good_file.read_bytes())
    struct.pack_into("<I", data, 10, 3)
    good_file.write_bytes(bytes(data))
    _expect_error(good_file, "unsupported format version 3", "newer hapticsim", "reads versions 1, 2")


def test_trailing_bytes(good_file: Path) -> None:
    good_file.write_bytes(good_file.read_bytes() + b"\0")
    _expect_error(good_file, "trailing bytes")


def test_reader_validates_keys_and_shapes(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A file that is intact but lacks a required array (written by a writer with another schema)."""
    arrays, meta = synthetic_demonstration(n=5)
    schema = dict(codec.ARRAY_SCHEMA)
    monkeypatch.delitem(codec.ARRAY_SCHEMA, "visual")
    arrays.pop("visual")
    path = write_demonstration(tmp_path / "old", arrays, meta)
    monkeypatch.setattr(codec, "ARRAY_SCHEMA", schema)
    _expect_error(path, "missing arrays ['visual']")
    arrays["visual"] = np.zeros((6, 64, 3))  # a stored extra array is not checked against the schema...
    monkeypatch.setattr(codec, "ARRAY_SCHEMA", {k: v for k, v in schema.items() if k != "visual"})
    path = write_demonstration(tmp_path / "wrong", arrays, meta)
    monkeypatch.setattr(codec, "ARRAY_SCHEMA", schema)
    _expect_error(path, "'visual' has shape (6, 64, 3), expected (6, 64, 4)")  # ...but read with it


def test_missing_file_and_directory(tmp_path: Path) -> None:
    _expect_error(tmp_path / "nothing.hsdemo", "no such file")
    with pytest.raises(ValueError, match="not a directory"):
        load_directory(tmp_path / "nope")


# ------------------------------------------------------------------------------ hostile files
CORPUS = TESTS_DIR.parent / "fuzz" / "corpus" / "hsdemo"


def _split(data: bytes) -> tuple[dict, bytes]:
    """(header, data section) of a file."""
    header_len = struct.unpack_from("<Q", data, 14)[0]
    end = 22 + header_len
    return json.loads(data[22:end]), data[end + (-end) % 64:-32]


def _forge(header: dict | bytes, body: bytes, version: int = codec.FORMAT_VERSION, header_len: int | None = None
          ) -> bytes:
    """A file of this header (a dict, or raw bytes) and data section, with a correct checksum."""
    raw = header if isinstance(header, bytes) else json.dumps(header, sort_keys=True, separators=(",", ":")).encode()
    head = struct.pack("<10sIQ", b"HSDEMO\r\n\x1a\n", version, len(raw) if header_len is None else header_len) + raw
    data = head + b"\0" * ((-len(head)) % 64) + body
    return data + hashlib.sha256(data).digest()


def _entry(header: dict, name: str) -> dict:
    return next(e for e in header["arrays"] if e["name"] == name)


def _set(array: str, **fields):  # type: ignore[no-untyped-def]
    def change(h: dict) -> None:
        _entry(h, array).update(fields)
    return change


def _next_offset(name: str, delta: int):  # type: ignore[no-untyped-def]
    def change(h: dict) -> None:
        _entry(h, name)["offset"] += delta
    return change


def _duplicate_offset(h: dict) -> None:
    h["arrays"][1]["offset"] = h["arrays"][0]["offset"]


def _f4_action(h: dict) -> None:
    _entry(h, "action").update(dtype="<f4", nbytes=_entry(h, "action")["nbytes"] // 2)


def _listed_twice(h: dict) -> None:
    h["arrays"].append(dict(h["arrays"][-1]))


@pytest.mark.parametrize("change, words", [
    (_set("action", offset=-64), "offset -64 is not a non-negative multiple of 64"),
    (_set("action", offset=-10**6), "offset -1000000 is not a non-negative"),
    (_next_offset("delta_coll", -64), "offset 128 overlaps array 'action', which ends at 192"),
    (_duplicate_offset, "overlaps array"),
    (_next_offset("action", 8), "not a non-negative multiple of 64"),
    (_next_offset("action", 64), "leaves a gap"),
    (_set("action", offset=64.0), "offset 64.0 is not an integer"),
    (_set("action", offset=float("inf")), "offset inf is not an integer"),
    (_set("action", offset=True), "offset True is not an integer"),
    (_set("action", shape=[float("inf"), 3]), "shape [inf, 3] is not a list"),
    (_set("action", shape=[9.0, 3]), "is not a list of at most 8 non-negative integers"),
    (_set("action", shape=[-9, 3]), "is not a list of at most 8 non-negative integers"),
    (_set("action", shape=[10**40, 3]), "non-negative integers"),
    (_set("action", shape=[9, 4]), "'action' has shape (9, 4), expected (8, 3)"),
    (_f4_action, "'action' has dtype '<f4', the format stores it as '<f8'"),
    (_set("action", dtype=">f8"), "dtype '>f8' is not one of"),
    (_set("action", dtype="|O"), "dtype '|O' is not one of"),
    (_set("action", dtype="(100000000000,)f8"), "is not one of"),
    (_set("action", dtype=["<f8"]), "is not one of"),
    (_set("action", nbytes=8), "nbytes 8 does not fit <f8 (8, 3)"),
    (_set("action", nbytes=float("nan")), "nbytes nan does not fit"),
    (_set("action", name=""), "is not a string of 1 to 128 characters"),
    (_set("time_s", name="action"), "'action' is listed twice"),
    (_listed_twice, "listed twice"),
    (lambda h: _entry(h, "action").pop("offset"), "exactly the keys"),
    (lambda h: _entry(h, "action").update(extra=1), "exactly the keys"),
    (lambda h: h["arrays"].remove(_entry(h, "visual")), "missing arrays ['visual']"),
    (lambda h: h.update(arrays={"a": 1}), "'arrays' must be a list"),
    (lambda h: h.update(arrays=h["arrays"] * 200), "at most 256 entries"),
    (lambda h: h.update(length=float("inf")), "header length inf is not a positive integer"),
    (lambda h: h.update(length=8.0), "header length 8.0 is not a positive integer"),
    (lambda h: h.update(length=7), "expected (7, 3)"),
    (lambda h: h.update(length=0), "header length 0"),
    (lambda h: h.update(length=10**30), "header length"),
    (lambda h: h.update(version=1.0), "header version 1.0 differs"),
    (lambda h: h.update(format="other"), "header format is 'other'"),
    (lambda h: h.update(extra=None), "unknown ['extra']"),
    (lambda h: h.pop("meta"), "missing ['meta']"),
    (lambda h: h.update(meta=[1]), "meta must be a JSON object"),
    (lambda h: h["meta"].update(length=7), "meta['length'] is 7 but the arrays hold 8 steps"),
    (lambda h: h["meta"].update(length="x" * 10**5), "meta['length'] is 'xxxxxx"),
    (lambda h: h["meta"].update(success=1), "meta['success'] must be a bool"),
    (lambda h: h["meta"]["start"].update(T_world_outer=[[10**400] * 4] * 4), "meta['start'] is not numeric"),
    (lambda h: h["meta"]["start"].update(T_world_outer=[[float("inf")] * 4] * 4), "finite 4x4"),
    (lambda h: h["meta"]["start"].update(T_world_outer=[[1], [2, 3]]), "meta['start'] is not numeric"),
    (lambda h: h["meta"].update(start="x"), "meta['start'] must hold"),
    (lambda h: h["meta"].pop("env_config"), "no environment config"),
])
def test_checksummed_but_malformed_header_is_refused(good_file: Path, change, words: str) -> None:  # type: ignore[no-untyped-def]
    """A correct checksum proves integrity, not origin: every header field is checked against the schema."""
    header, body = _split(good_file.read_bytes())
    change(header)
    good_file.write_bytes(_forge(header, body))
    _expect_error(good_file, words)
    assert len(str(pytest.raises(DemoFormatError, read_demonstration, good_file).value)) < 600


def test_forged_file_without_changes_reads(good_file: Path) -> None:
    """The forging helper of the tests above changes nothing by itself (so each refusal is the change's)."""
    data = good_file.read_bytes()
    assert _forge(*_split(data)) == data


@pytest.mark.parametrize("raw, words", [
    (b"[" * 100_000 + b"]" * 100_000, "nests 100000 levels deep"),
    (b'{"meta":' * 40 + b"1" + b"}" * 40, "nests 40 levels deep"),
    (b"[1,2", "not valid JSON"),  # unbalanced
    (b'{"a":1,"a":2}', "duplicate key 'a'"),
    (b'{"arrays":[]}\xff', "not UTF-8"),
    (b"\xef\xbb\xbf{}", "not valid JSON"),
    (b"nul", "not valid JSON"),
    (b'"x"', "a JSON str, not an object"),
    (b"1" * 5000, "not valid JSON"),  # more digits than Python converts
])
def test_header_json_is_bounded(good_file: Path, raw: bytes, words: str) -> None:
    _, body = _split(good_file.read_bytes())
    good_file.write_bytes(_forge(raw, body))
    _expect_error(good_file, words)


def test_deep_meta_is_refused_not_a_recursion_error(good_file: Path) -> None:
    header, body = _split(good_file.read_bytes())
    raw = json.dumps(header, sort_keys=True, separators=(",", ":")).encode()
    deep = raw.replace(b'"meta":{', b'"meta":{"deep":' + b"[" * 100_000 + b"]" * 100_000 + b",", 1)
    good_file.write_bytes(_forge(deep, body))
    _expect_error(good_file, "malformed header", "levels deep")
    arrays, meta = synthetic_demonstration(n=2)

    def nested(levels: int) -> list:
        value: list = []
        for _ in range(levels - 1):
            value = [value]
        return value

    # meta is level 2 of the header, its values level 3: 30 nested lists reach the bound of 32
    read_demonstration(write_demonstration(good_file.parent / "ok", arrays, {**meta, "nested": nested(30)}))
    with pytest.raises(DemoFormatError, match="nested deeper than the 32 levels"):
        write_demonstration(good_file.parent / "deep", arrays, {**meta, "nested": nested(31)})
    with pytest.raises(DemoFormatError, match="nested deeper"):
        write_demonstration(good_file.parent / "deep", arrays, {**meta, "nested": nested(100_000)})


def test_huge_header_length_is_refused_unread(good_file: Path) -> None:
    header, body = _split(good_file.read_bytes())
    raw = json.dumps(header, sort_keys=True, separators=(",", ":")).encode()
    for header_len, words in ((2**63, "exceeds the format's bound"), (codec.MAX_HEADER_BYTES + 1, "exceeds"),
                              (len(raw) + len(body) + 1000, "truncated"), (len(raw) - 1, "malformed header")):
        good_file.write_bytes(_forge(raw, body, header_len=header_len))
        _expect_error(good_file, words)
    with pytest.raises(DemoFormatError, match="header would be"):
        write_demonstration(good_file.parent / "big", synthetic_demonstration(n=2)[0],
                            {**synthetic_demonstration(n=2)[1], "blob": "x" * codec.MAX_HEADER_BYTES})


def test_checksum_mismatch_is_named_before_header_problems(good_file: Path) -> None:
    header, body = _split(good_file.read_bytes())
    _entry(header, "action")["offset"] = -64
    data = bytearray(_forge(header, body))
    data[-1] ^= 1
    good_file.write_bytes(bytes(data))
    _expect_error(good_file, "corrupted: checksum mismatch", "offset -64")


def test_magic_is_checked_before_the_file_is_read(tmp_path: Path) -> None:
    """A large file that is not a demonstration costs the 22 bytes of the preamble, not its size."""
    import tracemalloc

    big = tmp_path / "big.hsdemo"
    with open(big, "wb") as fh:
        fh.write(b"PK\x03\x04" + b"\0" * 18)
        fh.truncate(1 << 30)  # sparse: 1 GiB without using the disk
    huge = tmp_path / "huge.hsdemo"
    with open(huge, "wb") as fh:
        fh.write(struct.pack("<10sIQ", b"HSDEMO\r\n\x1a\n", 1, 100))
        fh.truncate(codec.MAX_FILE_BYTES + 1)
    tracemalloc.start()
    try:
        _expect_error(big, "bad magic")
        _expect_error(huge, f"more than the {codec.MAX_FILE_BYTES} a demonstration file may have")
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 1 << 20, peak


def test_reading_costs_about_the_file_size(tmp_path: Path) -> None:
    import tracemalloc

    path = write_demonstration(tmp_path / "d", *synthetic_demonstration(n=1000))
    size = path.stat().st_size
    assert size > 2_000_000
    tracemalloc.start()
    try:
        demo = read_demonstration(path)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert demo.length == 1000
    assert peak < 1.2 * size, (peak, size)  # the arrays themselves, read straight into their buffers


def test_only_regular_files_are_read(tmp_path: Path) -> None:
    _expect_error(Path("/dev/zero"), "not a regular file")
    fifo = tmp_path / "pipe.hsdemo"
    os.mkfifo(fifo)
    _expect_error(fifo, "not a regular file")  # refused without waiting for a writer
    (tmp_path / "dir.hsdemo").mkdir()
    _expect_error(tmp_path / "dir.hsdemo", "is a directory")
    link = tmp_path / "link.hsdemo"
    link.symlink_to(write_demonstration(tmp_path / "real", *synthetic_demonstration(n=2)))
    assert read_demonstration(link).length == 2
    if os.geteuid() != 0:
        locked = write_demonstration(tmp_path / "locked", *synthetic_demonstration(n=2))
        locked.chmod(0)
        _expect_error(locked, "cannot read")


def test_version_1_files_of_the_first_writer_still_load() -> None:
    """Files written by hapticsim 0.1.0 (before the reader was hardened) load unchanged."""
    minimal = read_demonstration(CORPUS / "v1_minimal.hsdemo")
    arrays, meta = synthetic_demonstration(n=1, seed=0)
    assert minimal.length == 1 and set(minimal.arrays) == set(arrays)
    for name, value in arrays.items():
        assert minimal.arrays[name].tobytes() == value.tobytes(), name
    assert {k: v for k, v in minimal.meta.items() if k != "env_config"} == \
        {k: v for k, v in meta.items() if k != "env_config"}
    extras = read_demonstration(CORPUS / "v1_lateral_extras.hsdemo")
    assert extras.arrays["extra_counts"].dtype == np.uint16 and extras.arrays["extra_empty"].shape == (0, 3)
    assert extras.observations("force", distance_obs="lateral").shape == (2, 9)
    assert minimal.version == extras.version == 1 and minimal.task == extras.task == "3d"
    # and the current writer's version-1 path still writes exactly those bytes
    assert codec.encode_demonstration(minimal.arrays, minimal.meta, version=1) == \
        (CORPUS / "v1_minimal.hsdemo").read_bytes()


def test_file_names_and_meta_are_printable(tmp_path: Path) -> None:
    assert codec.printable("demo_000.hsdemo") == "demo_000.hsdemo"
    assert codec.printable("\x1b[31mred\x1b[0m\n") == "\\x1b[31mred\\x1b[0m\\n"
    assert codec.printable("a\u202eb\ud800é") == "a\\u202eb\\ud800é"
    path = tmp_path / "\x1b[2Jdemo.hsdemo"
    path.write_bytes(b"junk")
    with pytest.raises(DemoFormatError) as err:
        read_demonstration(path)
    assert "\x1b" not in str(err.value) and "\\x1b[2Jdemo.hsdemo: bad magic" in str(err.value)


# ------------------------------------------------------------------------------ crash safety
_SLOW_WRITER = textwrap.dedent("""
    import sys, time
    from pathlib import Path
    sys.path.insert(0, sys.argv[2])
    from demo_fixtures import synthetic_demonstration
    from hapticsim.demos import codec

    def slow_chunk(fh, data):
        for k in range(0, len(data), 4096):
            fh.write(data[k:k + 4096])
            fh.flush()
            time.sleep(0.01)

    codec._write_chunk = slow_chunk
    for i in range(1000):
        arrays, meta = synthetic_demonstration(n=40, seed=i)
        codec.write_demonstration(Path(sys.argv[1]) / f"demo_{i:03d}", arrays, meta)
        print(i, flush=True)
""")


def test_sigkill_mid_write_leaves_finished_demos_readable(tmp_path: Path) -> None:
    out = tmp_path / "demos"
    out.mkdir()
    proc = subprocess.Popen([sys.executable, "-c", _SLOW_WRITER, str(out), str(TESTS_DIR)],
                            stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout is not None
        for expected in ("0", "1"):
            assert proc.stdout.readline().strip() == expected
        partial = out / "demo_002.hsdemo.partial"
        deadline = time.monotonic() + 30.0
        while not (partial.exists() and partial.stat().st_size > 0):
            assert time.monotonic() < deadline, "the writer never started demo 2"
            time.sleep(0.002)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        if proc.stdout is not None:
            proc.stdout.close()
    assert proc.returncode == -signal.SIGKILL
    assert partial.exists() and not (out / "demo_002.hsdemo").exists()
    with pytest.warns(RuntimeWarning, match=r"demo_002\.hsdemo\.partial.*skipped"):
        demos = load_directory(out)
    assert [d.path.name for d in demos] == ["demo_000.hsdemo", "demo_001.hsdemo"]
    for i, demo in enumerate(demos):
        arrays, meta = synthetic_demonstration(n=40, seed=i)
        assert demo.meta == meta
        assert all(np.array_equal(demo.arrays[k], v) for k, v in arrays.items())
    _expect_error(partial, "incomplete")
    with pytest.raises(DemoFormatError, match="truncated"):
        codec.decode_demonstration(partial.read_bytes(), partial)
    # The next write of the same demonstration replaces the leftover.
    write_demonstration(out / "demo_002", *synthetic_demonstration(n=40, seed=2))
    assert not partial.exists()
    assert len(load_directory(out)) == 3


# ------------------------------------------------------------------------------ loaders
def test_pairs_shapes_for_the_three_modes(tmp_path: Path) -> None:
    arrays, meta = synthetic_demonstration(n=11)
    demo = read_demonstration(write_demonstration(tmp_path / "d", arrays, meta))
    for mode, dim in (("force", 8), ("visual", 258), ("position", 2)):
        obs, act = demo.pairs(mode)
        assert obs.shape == (11, dim) and obs.dtype == np.float64
        assert act.shape == (11, 3) and act.dtype == np.float64
        assert demo.observations(mode, include_final=True).shape == (12, dim)
    obs = demo.observations("force")
    assert np.array_equal(obs[:, 0:3], arrays["normal_force_n"][:-1])
    assert np.array_equal(obs[:, 3:6], arrays["friction_force_n"][:-1])
    assert np.array_equal(obs[:, 6], arrays["depth_m"][:-1]) and np.array_equal(obs[:, 7], arrays["distance_m"][:-1])
    visual = demo.observations("visual")
    assert np.array_equal(visual[:, :256], arrays["visual"][:-1].reshape(11, 256))
    assert np.array_equal(visual[:, 256:], obs[:, 6:])
    assert np.array_equal(demo.actions(), arrays["action"])
    with pytest.raises(ValueError, match="obs_mode"):
        demo.observations("pixels")


def test_lateral_observations_need_the_recorded_offsets(tmp_path: Path) -> None:
    arrays, meta = synthetic_demonstration(n=9)
    old = read_demonstration(write_demonstration(tmp_path / "old", arrays, meta))
    with pytest.raises(ValueError, match="old.hsdemo: no lateral_offset_m recorded"):
        old.observations("force", distance_obs="lateral")
    with pytest.raises(ValueError, match="distance_obs 'lateral' needs lateral_offset_m"):
        old.check_compatible(EnvConfig(distance_obs="lateral"))
    with pytest.raises(ValueError, match="distance_obs: expected one of"):
        old.observations("force", distance_obs="vector")
    rng = np.random.default_rng(1)
    lateral = rng.normal(size=(10, 2)) * 0.01
    arrays = {**arrays, "lateral_offset_m": lateral, "distance_m": np.hypot(*lateral.T)}
    new = read_demonstration(write_demonstration(tmp_path / "new", arrays, meta))
    for mode, dim in (("force", 9), ("visual", 259), ("position", 3)):
        obs = new.observations(mode, distance_obs="lateral")
        assert obs.shape == (9, dim)
        np.testing.assert_array_equal(obs[:, :-2], new.observations(mode)[:, :-1])
        np.testing.assert_array_equal(obs[:, -2:], lateral[:-1])
    # A lateral environment takes the file (the layout is the caller's choice, not a recorded field).
    assert new.check_compatible(EnvConfig(distance_obs="lateral")) == []
    obs, _ = load_pairs(tmp_path / "new.hsdemo", "position", env_config=EnvConfig(obs_mode="position",
                                                                                 distance_obs="lateral"))
    assert obs.shape == (9, 3)
    with pytest.raises(ValueError, match="lateral_offset_m"):
        write_demonstration(tmp_path / "bad", {**arrays, "lateral_offset_m": lateral[:, :1]}, meta)


def test_load_directory_sorted_and_load_pairs(tmp_path: Path) -> None:
    lengths = {"demo_002": 5, "demo_000": 7, "demo_001": 3}
    for name, n in lengths.items():
        write_demonstration(tmp_path / name, *synthetic_demonstration(n=n, seed=n))
    (tmp_path / "notes.txt").write_text("not a demo")
    demos = load_directory(tmp_path)
    assert [d.path.name for d in demos] == ["demo_000.hsdemo", "demo_001.hsdemo", "demo_002.hsdemo"]
    obs, act = load_pairs(tmp_path, "visual", env_config=EnvConfig(obs_mode="visual"))
    assert obs.shape == (15, 258) and act.shape == (15, 3)
    obs2, act2 = load_pairs([d.path for d in demos], "visual")
    assert np.array_equal(obs, obs2) and np.array_equal(act, act2)
    assert np.array_equal(obs[:7], demos[0].observations("visual"))
    with pytest.raises(ValueError, match="no demonstrations"):
        load_pairs([], "force")


def test_load_pairs_takes_the_layout_of_the_environment(tmp_path: Path) -> None:
    write_demonstration(tmp_path / "d", *synthetic_demonstration(n=4))
    obs, _ = load_pairs(tmp_path, env_config=EnvConfig(obs_mode="visual"))
    assert obs.shape == (4, 258)  # the environment's obs_mode when none is given
    assert load_pairs(tmp_path)[0].shape == (4, 8)  # force without an environment
    with pytest.raises(ValueError, match="obs_mode 'force' differs from the environment's obs_mode 'visual'"):
        load_pairs(tmp_path, "force", env_config=EnvConfig(obs_mode="visual"))
    with pytest.raises(ValueError, match="obs_mode 'position' differs"):
        load_pairs(tmp_path, "position", env_config=EnvConfig(obs_mode="force", distance_obs="scalar"))


def test_format_module_keeps_its_names_and_the_core_constants() -> None:
    from hapticsim import _core
    from hapticsim.demos import dataset, format

    for name in format.__all__:
        assert getattr(format, name) is (getattr(codec, name, None) or getattr(dataset, name)), name
    assert format.read_demonstration is dataset.read_demonstration and format.DemoFormatError is DemoFormatError
    assert codec.ARRAY_SCHEMA["visual"][1] == (_core.VISUAL_RAYS, 4)
    assert dataset.OBS_DIMS == {"force": _core.FORCE_OBS_DIM, "visual": _core.VISUAL_OBS_DIM,
                                "position": _core.POSITION_OBS_DIM}
    for mode, dim in dataset.OBS_DIMS.items():
        assert dim == _core.observation_dim(getattr(_core.ObsMode, mode.upper()))


def test_incompatible_layout_is_refused(tmp_path: Path) -> None:
    arrays, meta = synthetic_demonstration(n=6)
    demo = read_demonstration(write_demonstration(tmp_path / "d", arrays, meta))
    assert demo.check_compatible(EnvConfig(obs_mode="position")) == []
    import gymnasium as gym

    wrapped = gym.make("hapticsim/PipeInsertion-v0", obs_mode="visual", decision_period_ticks=10)
    with pytest.raises(ValueError, match="decision_period_ticks"):
        demo.check_compatible(wrapped)  # an environment (wrapped by gym.make) is accepted too
    wrapped.close()
    # Dynamics differences are reported, not refused.
    assert demo.check_compatible(EnvConfig(handle_mass_kg=3.0)) == ["handle_mass_kg"]
    # Neither the start distribution nor the episode limit changes what a recorded step means.
    assert demo.check_compatible(EnvConfig(condition=2, max_episode_steps=50)) == []
    for change, words in (({"decision_period_ticks": 10}, "decision_period_ticks = 20 recorded, 10 in the environment"),
                          ({"outer_bore_radius_m": 0.07}, "outer_bore_radius_m"),
                          ({"num_normal_rays": 6}, "num_normal_rays"),
                          ({"max_action_force_n": 80.0}, "max_action_force_n")):
        with pytest.raises(ValueError, match="another observation layout") as err:
            demo.check_compatible(EnvConfig(**change))
        assert words in str(err.value) and "d.hsdemo" in str(err.value)
    with pytest.raises(ValueError, match="decision_period_ticks"):
        load_pairs(tmp_path, "force", env_config=EnvConfig(decision_period_ticks=10))
    # A recorded visual sensor parameter the environment does not have, or with another value.
    meta_visual = dict(meta, env_config={**meta["env_config"], "visual_max_range_m": 1.5})
    other = Demonstration(arrays=arrays, meta=meta_visual)
    with pytest.raises(ValueError, match="visual_max_range_m"):
        other.check_compatible(EnvConfig())
    with pytest.raises(ValueError, match="visual_max_range_m = 1.5 recorded, 2.0"):
        other.check_compatible({**EnvConfig().to_dict(), "visual_max_range_m": 2.0})
    # Demonstrations of different layouts are not mixed.
    meta_other = dict(meta, env_config={**meta["env_config"], "dt_s": 0.002})
    write_demonstration(tmp_path / "e", arrays, meta_other)
    with pytest.raises(ValueError, match="dt_s"):
        load_pairs(tmp_path, "force")


# ------------------------------------------------------------------------------ replay
@pytest.mark.parametrize("mode", ["force", "visual", "position"])
def test_replay_reproduces_recorded_observations(tmp_path: Path, contact_rollout, mode: str) -> None:  # type: ignore[no-untyped-def]
    arrays, meta = contact_rollout
    demo = read_demonstration(write_demonstration(tmp_path / "rollout", arrays, meta))
    replayed = demo.replay(mode)
    recorded = demo.observations(mode, include_final=True)
    assert replayed.shape == recorded.shape
    np.testing.assert_allclose(replayed, recorded, rtol=0.0, atol=1e-9)


def test_replay_through_the_gymnasium_env(tmp_path: Path, contact_rollout) -> None:  # type: ignore[no-untyped-def]
    """From the recorded start state via reset(options={"start": ...}) the env's float32 observations are
    the recorded float64 ones rounded, and it succeeds on the recorded last step."""
    from hapticsim.envs import PipeInsertionEnv

    demo = read_demonstration(write_demonstration(tmp_path / "rollout", *contact_rollout))
    env = PipeInsertionEnv(obs_mode="force", condition=1)
    obs, _ = env.reset(seed=123, options={"start": demo.meta["start"]})
    recorded = demo.observations("force", include_final=True)
    rows = [obs]
    for k, action in enumerate(demo.actions()):
        obs, reward, terminated, truncated, info = env.step(action)
        rows.append(obs)
        assert reward == demo.arrays["reward"][k]
        assert info["is_success"] == bool(demo.arrays["success"][k])
    assert terminated and info["is_success"]
    np.testing.assert_array_equal(np.stack(rows), recorded.astype(np.float32))


# ------------------------------------------------------------------------------ Minari
def test_minari_export_reads_back(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    minari = pytest.importorskip("minari", reason="minari[hdf5] is not installed")
    from hapticsim.demos import export_minari

    paths = [write_demonstration(tmp_path / "demos" / f"demo_{s:03d}", *record_rollout(1, s, noise=0.2, bias_m=0.006))
             for s in range(2)]
    paths.append(write_demonstration(tmp_path / "demos" / "demo_002", *record_rollout(1, 2, max_steps=20)))
    demos = load_directory(tmp_path / "demos")
    root = tmp_path / "minari"
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(root))
    export_minari(demos, "hapticsim/pipe-force-test-v0", obs_mode="force")
    dataset = minari.load_dataset("hapticsim/pipe-force-test-v0")
    assert dataset.total_episodes == 3
    assert dataset.total_steps == sum(d.length for d in demos)
    for demo, episode in zip(demos, dataset.iterate_episodes(), strict=True):
        assert episode.observations.shape == (demo.length + 1, 8)
        np.testing.assert_array_equal(episode.observations, demo.observations("force", True).astype(np.float32))
        np.testing.assert_array_equal(episode.actions, demo.actions().astype(np.float32))
        np.testing.assert_allclose(episode.rewards, demo.arrays["reward"])
        assert bool(episode.terminations[-1]) == demo.success
        assert bool(episode.truncations[-1]) == (not demo.success)
    assert not demos[2].success
    env = dataset.recover_environment()
    assert env.unwrapped.config.obs_mode == "force"
    env.close()
    # Visual observations into a dataset root given explicitly.
    other = tmp_path / "elsewhere"
    visual = export_minari(paths[:1], "pipe-visual-v0", obs_mode="visual", data_path=other)
    assert visual.total_episodes == 1 and (other / "pipe-visual-v0").is_dir()
    assert os.environ["MINARI_DATASETS_PATH"] == str(root)
