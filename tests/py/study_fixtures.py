"""Helpers shared by the study's tests (test_study_ray.py, test_study_restart.py)."""

from __future__ import annotations

from pathlib import Path


def collect_study_demos(root: Path, demos_per_group: int) -> Path:
    """``root`` holding ``demos/<group>/`` as the study collects them (same seeds: the study keeps these files
    when they are copied into its storage); returns ``root``."""
    from hapticsim.dci.collect import collect

    for k, group in enumerate(("force", "visual")):
        collect(root / "demos" / group, demos=demos_per_group, condition=1, seed=1000 * k, progress=False)
    return root


def checkpointed_unfinished(storage: Path) -> list[Path]:
    """Run folders under ``storage`` with a complete checkpoint and no done.json: runs between two checkpoints."""
    return [d for d in (storage / "runs").glob("*-*") if not (d / "done.json").exists()
            and any(not p.name.endswith(".tmp") for p in (d / "checkpoints").glob("step-*"))]
