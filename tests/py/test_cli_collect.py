"""``hapticsim-train collect`` and ``hapticsim-train demos show/export`` end to end (small and fast)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from demo_fixtures import synthetic_demonstration

from hapticsim.cli import main
from hapticsim.demos import load_directory, read_demonstration, write_demonstration


def test_demos_show_prints_summary_and_writes_png(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    arrays, meta = synthetic_demonstration(n=25, seed=4)
    path = write_demonstration(tmp_path / "demo_004", arrays, meta)
    png = tmp_path / "plots" / "force.png"
    assert main(["demos", "show", str(path), "--plot", str(png)]) == 0
    text = capsys.readouterr().out
    peak_fn = np.linalg.norm(arrays["normal_force_n"], axis=1).max()
    for words in (str(path), "format version 2, task 3d", "seed 4", "condition 1", "25 steps", "success",
                  f"peak |F_normal| {peak_fn:.2f} N", "peak feedback", "operator style", "reaction_delay_s",
                  "env config", "decision_period_ticks", f"force trace written to {png}"):
        assert words in text, words
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    from PIL import Image

    with Image.open(png) as image:
        assert image.size[0] >= 400 and image.size[1] >= 300


def test_demos_show_pillow_fallback(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import builtins

    real_import = builtins.__import__

    def no_matplotlib(name, *args, **kwargs):  # type: ignore[no-untyped-def]
        if name == "matplotlib" or name.startswith("matplotlib."):
            raise ImportError("no matplotlib in this test")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_matplotlib)
    from hapticsim.demos.plot import plot_forces

    demo = read_demonstration(write_demonstration(tmp_path / "d", *synthetic_demonstration(n=10)))
    png = plot_forces(demo, tmp_path / "f.png")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_demos_show_reports_a_damaged_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = write_demonstration(tmp_path / "demo_000", *synthetic_demonstration(n=5))
    path.write_bytes(path.read_bytes()[:-10])
    assert main(["demos", "show", str(path)]) == 2
    err = capsys.readouterr().err
    assert str(path) in err and "truncated" in err


def test_demos_show_escapes_what_the_file_says(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Strings from a received file (its name, meta keys and values) cannot drive the terminal."""
    arrays, meta = synthetic_demonstration(n=3)
    meta = {**meta, "condition": "\x1b[2J\x1b]0;owned\x07", "seed": "\x1b[31m", "\x1b[1mkey": "\x1b[5mvalue\u202e"}
    path = write_demonstration(tmp_path / "\x1b[8mdemo", arrays, meta)
    assert main(["demos", "show", str(path)]) == 0
    text = capsys.readouterr().out
    assert "\x1b" not in text and "\x07" not in text and "\u202e" not in text
    for words in ("\\x1b[8mdemo.hsdemo: hapticsim demonstration",
                  "seed \\x1b[31m, condition \\x1b[2J\\x1b]0;owned\\x07", "\\x1b[1mkey: \"\\u001b[5mvalue\\u202e\""):
        assert words in text, words


def test_demos_export_minari(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                             capsys: pytest.CaptureFixture[str]) -> None:
    minari = pytest.importorskip("minari", reason="minari[hdf5] is not installed")
    for i in range(2):
        write_demonstration(tmp_path / "demos" / f"demo_{i:03d}", *synthetic_demonstration(n=6 + i, seed=i))
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path / "minari"))
    assert main(["demos", "export", "--minari", "pipe-position-v0", "--obs-mode", "position",
                 str(tmp_path / "demos")]) == 0
    assert "2 episodes, 13 steps" in capsys.readouterr().out
    dataset = minari.load_dataset("pipe-position-v0")
    assert dataset.total_episodes == 2 and dataset.observation_space.shape == (2,)


def test_collect_rejects_bad_arguments(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["collect", "--demos", "3", "--poor", "4", "--out", str(tmp_path)]) == 2
    assert "poor" in capsys.readouterr().err
    assert main(["collect", "--demos", "0", "--out", str(tmp_path)]) == 2
    assert "demos" in capsys.readouterr().err


def test_collect_two_demos_end_to_end(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "demos"
    assert main(["collect", "--demos", "2", "--condition", "1", "--seed", "3", "--out", str(out),
                 "--poor", "2", "--no-progress"]) == 0
    text = capsys.readouterr().out
    assert "peak |Fn| N" in text and "peak feedback N" in text and "demo_000.hsdemo" in text
    assert f"2 demonstrations in {out}" in text
    demos = load_directory(out)
    assert [d.path.name for d in demos] == ["demo_000.hsdemo", "demo_001.hsdemo"]
    assert [d.meta["seed"] for d in demos] == [3, 4]
    assert [d.meta["poor"] for d in demos] == [False, True]
    assert demos[0].success
    assert demos[0].operator_style != demos[1].operator_style
    for demo in demos:
        demo.check_compatible(demo.env_config)
        np.testing.assert_allclose(demo.replay("force"), demo.observations("force", include_final=True),
                                   rtol=0.0, atol=1e-9)
        np.testing.assert_allclose(demo.replay("visual"), demo.observations("visual", include_final=True),
                                   rtol=0.0, atol=1e-9)
    first = [d.path.read_bytes() for d in demos]
    # Resume: complete files are kept as they are; a deleted one is recorded again, byte-identical.
    (out / "demo_001.hsdemo").unlink()
    mtime = (out / "demo_000.hsdemo").stat().st_mtime_ns
    assert main(["collect", "--demos", "2", "--seed", "3", "--out", str(out), "--poor", "2", "--no-progress"]) == 0
    assert (out / "demo_000.hsdemo").stat().st_mtime_ns == mtime
    assert [p.read_bytes() for p in sorted(out.glob("*.hsdemo"))] == first
    # Another seed into the same directory is refused rather than mixed in.
    assert main(["collect", "--demos", "2", "--seed", "9", "--out", str(out), "--no-progress"]) == 2
    assert "overwrite" in capsys.readouterr().err


def test_collect_progress_without_tqdm(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                       capsys: pytest.CaptureFixture[str]) -> None:
    import sys

    from hapticsim.dci.collect import collect

    monkeypatch.setitem(sys.modules, "tqdm", None)
    paths = collect(tmp_path, demos=1, seed=0, progress=True)
    assert [p.name for p in paths] == ["demo_000.hsdemo"]
    assert "[1/1] demo 1:" in capsys.readouterr().err


def _newer_version(path: Path) -> None:
    """Make `path` a correctly checksummed file of format version 3 (what a newer hapticsim might write)."""
    import hashlib
    import struct

    data = bytearray(path.read_bytes()[:-32])
    struct.pack_into("<I", data, 10, 3)
    path.write_bytes(bytes(data) + hashlib.sha256(data).digest())


@pytest.mark.parametrize("damage, words", [
    (lambda p: p.write_bytes(p.read_bytes()[:-10]), "truncated"),
    (_newer_version, "unsupported format version 3 (written by a newer hapticsim)"),
    (lambda p: (p.unlink(), p.mkdir()), "is a directory"),
    (lambda p: (p.unlink(), p.symlink_to(p.with_name("elsewhere.hsdemo"))), "no such file"),
])
def test_collect_never_replaces_a_file_it_cannot_read(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                      damage, words: str) -> None:  # type: ignore[no-untyped-def]
    out = tmp_path / "demos"
    target = write_demonstration(out / "demo_000", *synthetic_demonstration(n=5))
    damage(target)
    before = target.read_bytes() if target.is_file() else None
    assert main(["collect", "--demos", "2", "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert str(target) in err and words in err and "--overwrite" in err and "recording it again" not in err
    assert (target.read_bytes() if target.is_file() else None) == before
    assert sorted(p.name for p in out.iterdir()) == ["demo_000.hsdemo"]  # nothing recorded, nothing moved


def test_collect_overwrite_records_over_an_unreadable_file(tmp_path: Path) -> None:
    from hapticsim.dci.collect import collect

    out = tmp_path / "demos"
    out.mkdir()
    leftover = out / "demo_000.hsdemo.partial"
    leftover.write_bytes(b"a write that did not finish")
    damaged = out / "demo_001.hsdemo"
    damaged.write_bytes(b"not a demonstration")
    with pytest.raises(ValueError, match="demo_001.hsdemo: bad magic"):
        collect(out, demos=2, seed=3, progress=False)
    assert not leftover.exists() and read_demonstration(out / "demo_000.hsdemo").meta["seed"] == 3
    assert damaged.read_bytes() == b"not a demonstration"  # a leftover .partial is rewritten, this is not
    paths = collect(out, demos=2, seed=3, progress=False, overwrite=True)
    assert [read_demonstration(p).meta["seed"] for p in paths] == [3, 4]
