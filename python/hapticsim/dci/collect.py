"""Collect demonstrations (the paper's DCI phase, Sec. 3.1): the simulated operator on the simulated
Panda, one ``.hsdemo`` file per demonstration (format: :mod:`hapticsim.demos.codec`).

Demonstration i (0-based, file ``demo_{i:03d}.hsdemo``, "demo number" i + 1 as the paper counts them):
the environment of `condition`, an operator whose style is drawn from seed + i (``OperatorStyle.poor``
for the demo numbers in `poor`, like the paper's demos 8 and 20, else ``OperatorStyle.sample``), the
simulated Panda device, and ``run_demonstration(env, operator, device, seed + i)``.

``task="6d"`` (``--task 6d``) records on the 6-DOF task (``hapticsim/PipeInsertion6D-v0``, tilted starts) with
the 6-DOF simulated operator (:class:`hapticsim.dci.operator_6d.SimulatedOperator6D`, the same seeded styles)
and :func:`hapticsim.dci.record_6d.run_demonstration_6d`: files of task "6d" (format version 2), no device.

Files already there (resuming a collection that was killed): a complete demonstration of the same slot
(seed, condition, poor, task) is kept. Nothing else is replaced unless ``overwrite=True`` (``--overwrite``):
a file that cannot be read (damaged, truncated, of a newer format version, not a regular file) or that
holds another collection's demonstration stops the collection with a ValueError naming it, before
anything is recorded over it. Only a ``.partial`` left by a killed writer is rewritten without asking.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from hapticsim.demos.codec import TASK_3D, TASK_6D, TASKS, DemoFormatError, printable, write_demonstration
from hapticsim.demos.dataset import read_demonstration

# The style generator is seeded with (seed + i, STYLE_STREAM) so that it is independent of the
# environment's start-state generator (seeded with seed + i alone).
STYLE_STREAM = 0x5354594C


def demo_path(out_dir: str | os.PathLike[str], index: int) -> Path:
    return Path(out_dir) / f"demo_{index:03d}.hsdemo"


def _check_poor(poor: Iterable[int], demos: int) -> set[int]:
    numbers = set()
    for p in poor:
        if isinstance(p, bool) or not isinstance(p, (int, np.integer)) or not 1 <= int(p) <= demos:
            raise ValueError(f"poor: demo numbers count from 1 to {demos} (--demos), got {p!r}")
        numbers.add(int(p))
    return numbers


class _Progress:
    """tqdm when installed, else one stderr line per demonstration."""

    def __init__(self, total: int, enabled: bool) -> None:
        self.enabled = enabled
        self.bar = None
        self.total = total
        self.done = 0
        if enabled:
            try:
                from tqdm import tqdm
            except ImportError:
                tqdm = None
            if tqdm is not None:
                self.bar = tqdm(total=total, desc="demonstrations", unit="demo", file=sys.stderr)

    def update(self, text: str) -> None:
        self.done += 1
        if not self.enabled:
            return
        if self.bar is not None:
            self.bar.set_postfix_str(text, refresh=False)
            self.bar.update(1)
        else:
            print(f"[{self.done}/{self.total}] {text}", file=sys.stderr, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def collect(out_dir: str | os.PathLike[str], demos: int = 20, condition: str | int = 1, seed: int = 0,
            obs_mode: str = "force", realtime: bool = False, poor: Iterable[int] = (), progress: bool = True,
            overwrite: bool = False, task: str = TASK_3D) -> list[Path]:
    """Record `demos` demonstrations into `out_dir`; returns the files (kept ones included), in order.

    `poor`: demo numbers (1-based, as the paper's "demos 8 and 20") whose operator gets a poor style.
    `realtime`: pace the 1 kHz loop in wall-clock time (else as fast as possible, deterministic; 3-DOF only).
    `task`: "3d" (the paper's task) or "6d" (the 6-DOF task: every 6-DOF layout is recorded whatever
    `obs_mode`, which must be "force" or "position").
    """
    from hapticsim.dci.device import SimulatedPandaDevice
    from hapticsim.dci.loop import run_demonstration
    from hapticsim.dci.operator import OperatorStyle, SimulatedExpertOperator
    from hapticsim.dci.operator_6d import SimulatedOperator6D
    from hapticsim.dci.record_6d import run_demonstration_6d
    from hapticsim.envs import PipeInsertionEnv
    from hapticsim.envs.pipe_insertion_6d import PipeInsertion6DEnv
    from hapticsim.envs.start_states import normalize_condition

    if isinstance(demos, bool) or not isinstance(demos, (int, np.integer)) or demos < 1:
        raise ValueError(f"demos: expected a positive integer, got {demos!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed: expected a non-negative integer, got {seed!r}")
    condition = normalize_condition(condition)
    if task not in TASKS:
        raise ValueError(f"task: expected one of {list(TASKS)}, got {task!r}")
    if task == TASK_6D and obs_mode not in ("force", "position"):
        raise ValueError(f"obs_mode: the 6-DOF task has force and position observations, not {obs_mode!r}")
    if task == TASK_6D and realtime:
        raise ValueError("realtime: the 6-DOF task has no paced haptic loop yet; collect it without --realtime")
    poor_numbers = _check_poor(poor, int(demos))
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths: list[Path] = []
    bar = _Progress(int(demos), progress)
    try:
        for i in range(int(demos)):
            path = demo_path(out, i)
            demo_seed = int(seed) + i
            is_poor = (i + 1) in poor_numbers
            if (path.exists() or path.is_symlink()) and not overwrite:
                _check_existing(path, demo_seed, condition, is_poor, task)
                paths.append(path)
                bar.update(f"demo {i + 1}: kept {path.name}")
                continue
            started = time.perf_counter()
            style_rng = np.random.default_rng([demo_seed, STYLE_STREAM])
            style = OperatorStyle.poor(style_rng) if is_poor else OperatorStyle.sample(style_rng)
            if task == TASK_6D:
                env6 = PipeInsertion6DEnv(obs_mode="force", condition=condition)
                arrays, meta = run_demonstration_6d(env6, SimulatedOperator6D(style, seed=demo_seed), demo_seed)
                env6.close()
            else:
                env = PipeInsertionEnv(obs_mode=obs_mode, condition=condition)
                operator = SimulatedExpertOperator(style, seed=demo_seed)
                device = SimulatedPandaDevice(env)
                arrays, meta = run_demonstration(env, operator, device, demo_seed, realtime=realtime)
                env.close()
            meta = {**meta, "demo_index": i, "poor": is_poor}
            paths.append(write_demonstration(path, arrays, meta, task=task))
            bar.update(f"demo {i + 1}: {'success' if meta.get('success') else 'FAILED'}, "
                       f"{meta.get('length')} steps, {time.perf_counter() - started:.1f} s")
    finally:
        bar.close()
    return paths


def _check_existing(path: Path, demo_seed: int, condition: str | int, is_poor: bool, task: str = TASK_3D) -> None:
    """Return when `path` is a complete demonstration of this slot (it is kept). ValueError naming the file
    when it cannot be read (damaged, of a newer format version, ...) or is a valid demonstration of
    another collection (seed/condition/poor/task differ): it is not ours to replace without overwrite=True."""
    try:
        demo = read_demonstration(path)
    except DemoFormatError as err:
        raise ValueError(f"{err}; the collection stops rather than replace a file it cannot read: move it "
                         "away, or record this demonstration again with overwrite=True (--overwrite)") from None
    meta = demo.meta
    if demo.task != task:
        raise ValueError(f"{printable(path)}: holds a demonstration of task {demo.task!r} but this collection "
                         f"records task {task!r}; use another directory or overwrite=True (--overwrite)")
    recorded = (meta.get("seed"), meta.get("condition"), bool(meta.get("poor", is_poor)))
    if recorded != (demo_seed, condition, is_poor):
        raise ValueError(f"{printable(path)}: holds seed {recorded[0]!r}, condition {recorded[1]!r}, "
                         f"poor {recorded[2]} but this collection wants seed {demo_seed}, condition {condition!r}, "
                         f"poor {is_poor}; use another directory or overwrite=True (--overwrite)")


def summary_rows(paths: Iterable[str | os.PathLike[str]]) -> list[dict[str, Any]]:
    """Per demonstration: file, success, length, peak normal/friction/feedback force (N)."""
    return [read_demonstration(p).summary() for p in paths]
