"""Property-based fuzzing of the YAML configuration loader (hapticsim.il.config.load_config, the il helper's
module; only its public function is called): any bytes, YAML-ish token soup and mutations of valid configs
give a StudyConfig or a ConfigError naming the file, within time and memory bounds. Every file of
tests/fuzz/corpus/config/ is replayed as a regression test."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "fuzz"))
from properties import bounded, check_config, corpus_files  # noqa: E402

SECONDS = 10.0
MAX_BYTES = 64 << 20
SEEDS = [p.read_bytes() for p in corpus_files("config") if p.name.startswith("seed_")]
TOKENS = [b"\n", b"  ", b"- ", b": ", b"behaviors:", b"PipeInsertion:", b"hyperparameters:", b"hidden_units: ",
          b"network_settings:", b"reward_signals:", b"gail:", b"hapticsim:", b"&a ", b"*a", b"<<: ", b"[", b"]",
          b"{", b"}", b"!!python/object:os.system", b"!!binary", b"? ", b"---", b"...", b"'", b'"', b"1e309",
          b".nan", b"-.inf", b"0x1F", b"~", b"null", b"true", b"1" * 40, b"\t", b"\xff", b"%YAML 1.1"]


def _check(data: bytes, directory: Path) -> None:
    with bounded(SECONDS, MAX_BYTES, f"loading a configuration of {len(data)} bytes"):
        check_config(data, directory)


@given(st.binary(max_size=2048))
def test_any_bytes(tmp_path: Path, data: bytes) -> None:
    _check(data, tmp_path)


@given(st.lists(st.sampled_from(TOKENS) | st.binary(max_size=6), max_size=60))
def test_yaml_token_soup(tmp_path: Path, tokens: list[bytes]) -> None:
    _check(b"".join(tokens), tmp_path)


@given(st.sampled_from(SEEDS), st.data())
def test_mutated_valid_configs(tmp_path: Path, seed: bytes, data: st.DataObject) -> None:
    out = bytearray(seed)
    for _ in range(data.draw(st.integers(1, 4), label="mutations")):
        at = data.draw(st.integers(0, len(out)))
        width = data.draw(st.integers(0, 8))
        out[at:at + width] = data.draw(st.sampled_from(TOKENS) | st.binary(max_size=4))
    _check(bytes(out), tmp_path)


@pytest.mark.parametrize("path", corpus_files("config"), ids=lambda p: p.name)
def test_corpus_file_replays(tmp_path: Path, path: Path) -> None:
    _check(path.read_bytes(), tmp_path)
