"""The main job's demo end to end (small and fast: one scripted insertion)."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from hapticsim.cli import main


def test_demo_prints_tables_and_writes_csv(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "trace.csv"
    assert main(["demo", "--csv", str(out)]) == 0
    text = capsys.readouterr().out
    for phase in ("free approach", "tip on rim face", "slide to bore edge", "inserted, pressed on one wall",
                  "tilted, pressed on two opposite walls", "inserted and free", "touch the pad"):
        assert phase in text
    assert "onset" in text and "release" in text
    assert "success: yes" in text
    rows = list(csv.DictReader(out.open()))
    assert len(rows) > 1000
    touching = {r["phase"] for r in rows if r["in_collision"] == "1"}
    assert touching >= {"tip on rim face", "inserted, pressed on one wall", "tilted, pressed on two opposite walls"}
    assert not any(r["in_collision"] == "1" for r in rows if r["phase"] == "inserted and free")


def test_demo_rejects_bad_press(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["demo", "--press-mm", "-1"]) == 2
    assert "press_mm" in capsys.readouterr().err
