"""Property-based fuzzing of the run-folder loaders a stranger's run reaches (hapticsim.il.artifacts, the il
helper's module; only its public functions are called): a checkpoint's manifest.json (read_manifest, and
run_deterministic, which also reads the configuration embedded in it), a normaliser .npz (load_obs_rms)
and a model zip (load_model) give a value or the project's ArtifactError/ConfigError naming the file, within
time and memory bounds. Every file of tests/fuzz/corpus/manifest/ is replayed as a regression test."""

from __future__ import annotations

import importlib
import io
import json
import sys
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "fuzz"))
from properties import bounded, check_run_file, corpus_files  # noqa: E402

SECONDS = 20.0
MAX_BYTES = 256 << 20
# Examples that load the manifest's embedded configuration take ~50 ms: a sixth of the profile's number.
SLOW = settings(max_examples=max(10, settings.default.max_examples // 6))
MANIFEST = json.loads(next(p for p in corpus_files("manifest") if p.name == "seed_manifest.json").read_bytes())
json_values = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=30),
    lambda children: st.lists(children, max_size=4) | st.dictionaries(st.text(max_size=10), children, max_size=4),
    max_leaves=10,
)


# imported here, not in the first example (it imports torch: seconds)
_ARTIFACTS = importlib.import_module("hapticsim.il.artifacts")


def _artifacts() -> Any:
    return _ARTIFACTS


def _check(load: Any, path: Path) -> None:
    with bounded(SECONDS, MAX_BYTES, f"loading {path.name}"):
        check_run_file(load, path)


def _manifest_run(directory: Path, manifest: bytes) -> Path:
    """A checkpoint folder with this manifest.json beside a model.zip; returns the model path."""
    (directory / "manifest.json").write_bytes(manifest)
    model = directory / "model.zip"
    model.write_bytes(b"")
    return model


@given(st.binary(max_size=2048))
def test_manifest_any_bytes(tmp_path: Path, data: bytes) -> None:
    model = _manifest_run(tmp_path, data)
    _check(_artifacts().read_manifest, tmp_path / "manifest.json")
    _check(_artifacts().run_deterministic, model)


@SLOW
@given(st.data())
def test_manifest_fields_replaced(tmp_path: Path, data: st.DataObject) -> None:
    manifest = dict(MANIFEST)
    for _ in range(data.draw(st.integers(1, 3), label="edits")):
        key = data.draw(st.sampled_from(sorted(manifest)) | st.text(max_size=8), label="key")
        manifest[key] = data.draw(json_values, label="value")
    model = _manifest_run(tmp_path, json.dumps(manifest).encode())
    _check(_artifacts().run_deterministic, model)


@SLOW
@given(st.data())
def test_manifest_embedded_config_mutated(tmp_path: Path, data: st.DataObject) -> None:
    text = bytearray(MANIFEST["config"].encode())
    for _ in range(data.draw(st.integers(1, 4), label="mutations")):
        at = data.draw(st.integers(0, len(text)))
        text[at:at + data.draw(st.integers(0, 6))] = data.draw(st.sampled_from(
            [b"\n", b": ", b"- ", b"&a ", b"*a", b"[", b"{", b"'", b"hidden_units: 100000000", b"1e309", b"~"])
            | st.binary(max_size=3))
    manifest = {**MANIFEST, "config": text.decode("utf-8", "replace")}
    _check(_artifacts().run_deterministic, _manifest_run(tmp_path, json.dumps(manifest).encode()))


def _npz(arrays: dict[str, np.ndarray]) -> bytes:
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)  # type: ignore[arg-type]
    return buffer.getvalue()


numpy_arrays = st.sampled_from([np.zeros(8), np.ones(3), np.array(1.0), np.array(5), np.array(-1.0),
                                np.array([np.nan] * 8), np.array([np.inf]), np.zeros((2, 2)), np.array("x"),
                                np.zeros(0), np.array([-1.0] * 8), np.arange(8, dtype=np.int8)])


@given(st.dictionaries(st.sampled_from(["format", "obs_mean", "obs_var", "obs_count", "clip_obs", "epsilon",
                                        "mean", "var", "count", "ret_mean", "other"]), numpy_arrays, max_size=7),
       st.data())
def test_normaliser_files(tmp_path: Path, arrays: dict[str, np.ndarray], data: st.DataObject) -> None:
    raw = bytearray(_npz(arrays))
    if data.draw(st.booleans(), label="damage"):
        at = data.draw(st.integers(0, len(raw) - 1))
        raw[at:at + 4] = data.draw(st.binary(min_size=1, max_size=4))
    path = tmp_path / "obs_rms.npz"
    path.write_bytes(bytes(raw))
    _check(_artifacts().load_obs_rms, path)


@given(st.binary(max_size=1024), st.data())
def test_model_zips(tmp_path: Path, member: bytes, data: st.DataObject) -> None:
    """Zips with a fuzzed 'data' JSON and 'policy.pth' (random bytes, or a torch file of random tensors)."""
    import torch

    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as z:
        if data.draw(st.booleans(), label="data member"):
            z.writestr("data", json.dumps(data.draw(json_values, label="data")))
        kind = data.draw(st.sampled_from(["bytes", "tensors", "none"]), label="policy.pth")
        if kind == "bytes":
            z.writestr("policy.pth", member)
        elif kind == "tensors":
            shapes = data.draw(st.lists(st.lists(st.integers(0, 9), max_size=3), max_size=4))
            names = ["mlp_extractor.policy_net.0.weight", "mlp_extractor.policy_net.0.bias", "action_net.weight",
                     "action_net.bias", "value_net.weight", "log_std"]
            state = {names[i % len(names)] + ("" if i < len(names) else str(i)): torch.zeros(s)
                     for i, s in enumerate(shapes)}
            pth = io.BytesIO()
            torch.save(state, pth)
            z.writestr("policy.pth", pth.getvalue())
    raw = buffer.getvalue()
    if data.draw(st.booleans(), label="damage") and raw:
        at = data.draw(st.integers(0, len(raw) - 1))
        raw = raw[:at] + member[:8] + raw[at + 8:]
    path = tmp_path / "model.zip"
    path.write_bytes(raw)
    _check(_artifacts().load_model, path)


@pytest.mark.parametrize("path", corpus_files("manifest"), ids=lambda p: p.name)
def test_corpus_file_replays(tmp_path: Path, path: Path) -> None:
    model = _manifest_run(tmp_path, path.read_bytes())
    _check(_artifacts().read_manifest, tmp_path / "manifest.json")
    _check(_artifacts().run_deterministic, model)
