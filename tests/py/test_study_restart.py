"""A study interrupted at any point and started again ends with the same summary.json values as one that ran
straight through (issue 14 §2), on the local pool.

The study calls its hook at each of :data:`hapticsim.study.STUDY_POINTS`; here the hook raises a
KeyboardInterrupt (what a Ctrl-C of the driver raises) at one of them: between the two groups'
demonstrations, while runs train once a run has written a checkpoint and not finished, after training,
after the first evaluation result, after evaluation, after the tables and after the figures. The same
command is then run again, without the hook. The smoke preset (128 steps per run), except for the
interruption during training: 512 steps per run there (checkpoints at 128, 256, 320, 448 and 512), so that the
driver sees a run between two checkpoints. Demonstrations are collected once and copied, except where the
interruption comes during their collection.
"""

from __future__ import annotations

import dataclasses
import json
import shutil
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from study_fixtures import checkpointed_unfinished, collect_study_demos

from hapticsim.study import PRESETS, STUDY_POINTS, Preset, reproduce
from hapticsim.study.runs import read_attempts

SMOKE = PRESETS["smoke"]
LONG = dataclasses.replace(SMOKE, total_steps=512)
RUNS = ("force_1", "visual_1", "rl", "force_baseline", "visual_baseline")


class _Interrupt(KeyboardInterrupt):
    """The Ctrl-C the hook raises (a subclass, so that a real Ctrl-C of the test is not mistaken for it)."""


@pytest.fixture(scope="module")
def demos(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A storage folder holding the study's demonstrations only, collected as the study collects them."""
    return collect_study_demos(tmp_path_factory.mktemp("demos"), SMOKE.demos_per_group)


def _study(root: Path, preset: Preset, hook: Callable[[str], None] | None = None,
           lines: list[str] | None = None) -> Path:
    # One worker: after the suite's Ray tests this process has imported Ray, so the pool spawns its workers
    # (LocalPool.start) and each pays its imports, a few CPU seconds per study.
    return reproduce(preset, out_root=root, name="study", workers=1, progress_s=0.05, hook=hook,
                     log=(lambda line: None) if lines is None else lines.append)


def _values(out: Path) -> dict[str, Any]:
    """summary.json less where it was written and how long it took."""
    summary = json.loads((out / "summary.json").read_text())
    return {k: v for k, v in summary.items() if k not in ("wall_time_s", "storage")}


@pytest.fixture(scope="module")
def straight(tmp_path_factory: pytest.TempPathFactory, demos: Path) -> Callable[[Preset], dict[str, Any]]:
    """The summary.json values of the study that ran straight through, by preset (each run once). Its hook
    checks that the study reaches the points in STUDY_POINTS' order, each of them at least once."""
    done: dict[Preset, dict[str, Any]] = {}

    def values(preset: Preset) -> dict[str, Any]:
        if preset not in done:
            root = tmp_path_factory.mktemp("straight")
            shutil.copytree(demos / "demos", root / "study" / "demos")
            seen: list[str] = []
            done[preset] = _values(_study(root, preset, seen.append))
            assert list(dict.fromkeys(seen)) == list(STUDY_POINTS), seen
            assert seen.count("demonstrations") == 2 and seen.count("evaluation") >= 1, seen
        return done[preset]

    return values


@pytest.mark.parametrize("point", STUDY_POINTS)
def test_a_study_interrupted_and_restarted_ends_with_the_straight_runs_summary(
        point: str, tmp_path: Path, demos: Path, straight: Callable[[Preset], dict[str, Any]]) -> None:
    preset = LONG if point == "training" else SMOKE
    out = tmp_path / "study"
    if point != "demonstrations":
        shutil.copytree(demos / "demos", out / "demos")
    between: list[Path] = []

    def interrupt(name: str) -> None:
        if name != point:
            return
        if point == "training":
            between.extend(checkpointed_unfinished(out))
            if not between:
                return  # no run between two checkpoints yet
        raise _Interrupt

    with pytest.raises(_Interrupt):
        _study(tmp_path, preset, interrupt)
    assert not (out / "summary.json").exists()
    done_before = {d.name: (d / "done.json").read_bytes() for d in out.glob("runs/*") if (d / "done.json").exists()}
    if point == "demonstrations":  # the force group's demonstrations were collected, the visual group's not
        assert [p.name for p in (out / "demos" / "force").iterdir()] == ["demo_000.hsdemo"]
        assert not list(out.glob("demos/visual/*.hsdemo")) and not (out / "runs").exists()
    elif point == "training":
        assert between
    else:  # every run finished before the interruption
        assert len(done_before) == len(RUNS)
    resumed = [d for d in between if not (d / "done.json").exists()]  # stopped before the end: must resume

    lines: list[str] = []
    restarted = _study(tmp_path, preset, lines=lines)
    assert _values(restarted) == straight(preset)
    skipped = sorted(ln.split()[0] for ln in lines if ln.split()[1:2] == ["skipped"])
    assert skipped == sorted(name.rsplit("-", 1)[0] for name in done_before)
    for name, done in done_before.items():  # finished runs are not run again
        assert (out / "runs" / name / "done.json").read_bytes() == done, name
    for run_dir in resumed:
        attempts = read_attempts(run_dir)
        assert len(attempts) == 2 and 0 < attempts[1]["resume_step"] < LONG.total_steps, attempts
        assert f"resuming from checkpoint step-{attempts[1]['resume_step']:09d}" in (run_dir / "run.log").read_text()


def _alive(pid: int) -> bool:
    """Whether process ``pid`` runs (a zombie, dead but not yet reaped by whoever adopted it, does not)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat[stat.rindex(")") + 2] != "Z"


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the pool's workers die with the driver on Linux")
def test_a_driver_killed_outright_mid_training_leaves_no_worker_and_the_restart_ends_the_same(
        tmp_path: Path, demos: Path, straight: Callable[[Preset], dict[str, Any]]) -> None:
    """The driver ends with os._exit (no cleanup, as a SIGKILL or a crash) while a run is between two
    checkpoints: its local pool workers die with it (none goes on writing a run folder), and the restarted
    study ends with the straight run's summary.json values."""
    out = tmp_path / "study"
    shutil.copytree(demos / "demos", out / "demos")
    code = (
        "import dataclasses, os, sys\n"
        "from pathlib import Path\n"
        f"sys.path.insert(0, {str(Path(__file__).parent)!r})\n"
        "from study_fixtures import checkpointed_unfinished\n"
        "from hapticsim.study import PRESETS, reproduce\n"
        f"out = Path({str(out)!r})\n"
        "def hook(point):\n"
        "    if point == 'training' and checkpointed_unfinished(out):\n"
        "        os._exit(3)\n"
        f"reproduce(dataclasses.replace(PRESETS['smoke'], total_steps={LONG.total_steps}), out_root=out.parent,\n"
        "          name='study', workers=2, progress_s=0.05, hook=hook, log=lambda line: None)\n")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600, check=False)
    assert result.returncode == 3, result.stderr
    pids = {int((d / "worker.pid").read_text()) for d in (out / "runs").iterdir() if (d / "worker.pid").exists()}
    assert pids
    deadline = time.monotonic() + 30
    while any(_alive(pid) for pid in pids) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not any(_alive(pid) for pid in pids), pids
    assert len(list(out.glob("runs/*/done.json"))) < len(RUNS)
    assert _values(_study(tmp_path, LONG)) == straight(LONG)
