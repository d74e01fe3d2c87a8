"""Every user error of ``hapticsim-train`` is one line naming the file or key, with a non-zero exit code;
``--debug`` shows the traceback instead."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from hapticsim.cli import main

PREFIX = "hapticsim-train: error: "


def one_line_error(capsys: pytest.CaptureFixture[str], argv: list[str], *needles: str) -> str:
    """Run the CLI, check it failed with exactly one line on stderr naming every needle; return the line."""
    code = main(argv)
    err = capsys.readouterr().err
    assert code != 0, argv
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith(PREFIX), (argv, err)
    for needle in needles:
        assert needle in lines[0], (argv, needle, lines[0])
    return lines[0]


def _mount_tmpfs(path: Path, options: str) -> bool:
    result = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(path)], capture_output=True,
                            check=False)
    return result.returncode == 0


@pytest.fixture
def read_only_dir(tmp_path: Path) -> Iterator[tuple[Path, str]]:
    """A folder nobody here can write to, and the reason the OS gives: chmod 555 for a normal user, a
    read-only tmpfs for root (who ignores permission bits; skipped where root cannot mount)."""
    d = tmp_path / "ro"
    d.mkdir()
    if os.geteuid() != 0:
        d.chmod(0o555)
        yield d, "Permission denied"
        d.chmod(0o755)
        return
    if not _mount_tmpfs(d, "ro,size=64k"):
        pytest.skip("running as root without permission to mount a read-only folder")
    try:
        yield d, "Read-only file system"
    finally:
        subprocess.run(["umount", str(d)], check=False)


@pytest.fixture
def full_dir(tmp_path: Path) -> Iterator[Path]:
    """A folder on a file system with no space left (a 64 kB tmpfs, filled); root only."""
    d = tmp_path / "full"
    d.mkdir()
    if os.geteuid() != 0 or not _mount_tmpfs(d, "size=64k"):
        pytest.skip("needs root allowed to mount a small tmpfs")
    try:
        try:
            with open(d / "filler", "wb") as fh:
                while True:
                    fh.write(b"\0" * 4096)
                    fh.flush()
        except OSError:  # ENOSPC: full
            pass
        yield d
    finally:
        subprocess.run(["umount", str(d)], check=False)


def _output_commands(out: Path) -> dict[str, list[str]]:
    """Each command that writes, with its output below ``out`` (a folder or a file as the command expects)."""
    return {
        "collect": ["collect", "--demos", "1", "--no-progress", "--out", str(out / "demos")],
        "train": ["train", "--config", "paper", "--group", "rl", "--steps", "8", "--no-progress",
                  "--out", str(out / "run")],
        "evaluate": ["evaluate", str(out / "no-run"), "--trials", "1", "--out", str(out / "evaluation")],
        "export": ["export", str(out / "no-run"), "--out", str(out / "policy.onnx")],
        "demo": ["demo", "--csv", str(out / "trace.csv")],
        "watch": ["watch", "--out", str(out / "episode.gif")],
        "reproduce": ["reproduce", "--preset", "smoke", "--workers", "1", "--out", str(out / "results")],
    }


@pytest.mark.parametrize("command", sorted(_output_commands(Path("."))))
def test_read_only_output_folder(command: str, read_only_dir: tuple[Path, str],
                                 capsys: pytest.CaptureFixture[str]) -> None:
    folder, reason = read_only_dir
    one_line_error(capsys, _output_commands(folder)[command], str(folder), reason)
    assert list(folder.iterdir()) == []


@pytest.mark.parametrize("command", sorted(_output_commands(Path("."))))
def test_output_below_a_file(command: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    one_line_error(capsys, _output_commands(blocker)[command], str(blocker), "not a directory")
    assert blocker.read_text() == "not a folder"


def test_output_folder_that_is_a_file_and_output_file_that_is_a_folder(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    blocker = tmp_path / "demos"
    blocker.write_text("x")
    one_line_error(capsys, ["collect", "--demos", "1", "--out", str(blocker)], str(blocker), "not a directory")
    one_line_error(capsys, ["demo", "--csv", str(tmp_path)], str(tmp_path), "is a directory")


def test_full_disk_names_the_file(capsys: pytest.CaptureFixture[str]) -> None:
    if not Path("/dev/full").exists():
        pytest.skip("no /dev/full")
    one_line_error(capsys, ["demo", "--csv", "/dev/full"], "/dev/full", "No space left on device")


def test_full_file_system(full_dir: Path, capsys: pytest.CaptureFixture[str]) -> None:
    one_line_error(capsys, ["demo", "--csv", str(full_dir / "trace.csv")], str(full_dir / "trace.csv"),
                   "No space left on device")
    one_line_error(capsys, ["watch", "--out", str(full_dir / "episode.gif")], str(full_dir / "episode.gif"),
                   "No space left on device")
    line = one_line_error(capsys, ["collect", "--demos", "1", "--no-progress", "--out", str(full_dir / "demos")],
                          str(full_dir / "demos"), "No space left on device")
    assert ".partial" not in line or "demo_000" in line
    assert not list((full_dir / "demos").glob("*.partial"))  # nothing half-written stays


def test_config_missing_or_a_folder(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    run = ["--group", "rl", "--steps", "8", "--out", str(tmp_path / "run")]
    missing = tmp_path / "nope.yaml"
    one_line_error(capsys, ["train", "--config", str(missing), *run], str(missing), "no such configuration file",
                   "paper, guided")
    one_line_error(capsys, ["train", "--config", str(tmp_path), *run], str(tmp_path), "is a directory")
    one_line_error(capsys, ["reproduce", "--preset", "smoke", "--config", str(missing), "--out", str(tmp_path)],
                   str(missing))
    one_line_error(capsys, ["evaluate", str(tmp_path / "run"), "--config", str(missing), "--out",
                            str(tmp_path / "evaluation")], str(missing))
    bad = tmp_path / "bad.yaml"
    bad.write_text("behaviors:\n  PipeInsertion: [\n    trainer_type: ppo\n")
    one_line_error(capsys, ["train", "--config", str(bad), *run], "bad.yaml", "invalid YAML")
    assert not (tmp_path / "run").exists()


def test_bad_device(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import torch

    run = ["train", "--config", "paper", "--group", "rl", "--steps", "8", "--out", str(tmp_path / "run")]
    one_line_error(capsys, [*run, "--device", "bogus"], "--device", "'bogus' is not a torch device")
    if not torch.cuda.is_available():
        one_line_error(capsys, [*run, "--device", "cuda"], "--device", "'cuda' is not available")
    assert not (tmp_path / "run").exists()


def test_damaged_files(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    damaged = tmp_path / "demo_000.hsdemo"
    damaged.write_bytes(b"HSDEMO\0\0" + b"\xff" * 64)
    one_line_error(capsys, ["demos", "show", str(damaged)], str(damaged))
    one_line_error(capsys, ["train", "--config", "paper", "--group", "force", "--demos", str(damaged),
                            "--steps", "8", "--no-progress", "--out", str(tmp_path / "run")], str(damaged))
    empty = tmp_path / "empty.hsdemo"
    empty.write_bytes(b"")
    one_line_error(capsys, ["demos", "show", str(empty)], str(empty))


def test_debug_shows_the_traceback(tmp_path: Path) -> None:
    missing = tmp_path / "nope.yaml"
    for argv in (["--debug", "train", "--config", str(missing), "--group", "rl", "--out", str(tmp_path / "run")],
                 ["train", "--config", str(missing), "--group", "rl", "--out", str(tmp_path / "run"), "--debug"]):
        with pytest.raises(FileNotFoundError, match="no such configuration file"):
            main(argv)
    with pytest.raises(ValueError, match="workers"):
        main(["reproduce", "--debug", "--workers", "0", "--out", str(tmp_path)])


def _start_study(out: Path) -> subprocess.Popen[str]:
    """`reproduce --preset smoke` in its own session, returned once it prints that training started."""
    # No PYTHONUNBUFFERED: the study flushes each progress line itself, so a pipe sees it as it happens.
    env = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}
    # SIGINT at its default, as under a terminal: a test run started in the background (`.ci/run &`) has it
    # ignored, and a child inherits that (then no Ctrl-C reaches Python at all).
    proc = subprocess.Popen([sys.executable, "-m", "hapticsim.cli", "reproduce", "--preset", "smoke", "--out",
                             str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, env=env,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    assert proc.stdout is not None
    for line in proc.stdout:
        if line.startswith("[2/4] training"):
            return proc
    raise AssertionError(f"the study ended before training: {proc.wait()} {proc.stderr.read() if proc.stderr else ''}")


def test_ctrl_c_ends_in_one_line_saying_how_to_go_on(tmp_path: Path) -> None:
    proc = _start_study(tmp_path)
    os.killpg(proc.pid, signal.SIGINT)  # what a terminal's Ctrl-C does: the driver and its workers
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "Traceback" not in err, err
    assert err.splitlines()[-1] == ("hapticsim-train: interrupted: run the same command again: finished runs are "
                                    "skipped, the others resume from their last checkpoints")


def test_a_closed_stdout_is_not_an_error(tmp_path: Path) -> None:
    proc = _start_study(tmp_path)
    assert proc.stdout is not None
    proc.stdout.close()  # `| head`: the reader goes away while the study prints progress
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 1 and err == "", err
