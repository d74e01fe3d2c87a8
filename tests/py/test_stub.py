"""The shipped type stub (_core.pyi) and py.typed stay in sync with the compiled module."""

from __future__ import annotations

import ast
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import hapticsim
from hapticsim import _core

ROOT = Path(__file__).resolve().parents[2]
COMMITTED = ROOT / "python" / "hapticsim" / "_core.pyi"


def test_stub_declares_every_public_binding() -> None:
    package = Path(hapticsim.__file__).parent
    assert (package / "py.typed").exists()
    tree = ast.parse((package / "_core.pyi").read_text())
    declared: set[str] = set()
    for node in tree.body:
        if isinstance(node, (ast.ClassDef, ast.FunctionDef)):
            declared.add(node.name)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            declared.add(node.target.id)
        elif isinstance(node, ast.Assign):
            declared.update(t.id for t in node.targets if isinstance(t, ast.Name))
    public = {name for name in dir(_core) if not name.startswith("_")}
    missing = public - declared
    assert not missing, f"_core.pyi lacks {sorted(missing)}: regenerate it with scripts/gen_stub.sh"


def test_committed_stub_equals_a_fresh_one(tmp_path: Path) -> None:
    if shutil.which("bash") is None:
        pytest.fail("bash is needed to run scripts/gen_stub.sh")
    fresh = tmp_path / "_core.pyi"
    subprocess.run(["bash", str(ROOT / "scripts" / "gen_stub.sh"), str(fresh)], check=True,
                   env={**os.environ, "PYTHON": sys.executable}, cwd=tmp_path)
    committed, generated = COMMITTED.read_text(), fresh.read_text()
    if committed != generated:
        old, new = committed.splitlines(), generated.splitlines()
        first = next((i for i, (a, b) in enumerate(zip(old, new, strict=False)) if a != b), min(len(old), len(new)))
        pytest.fail(f"{COMMITTED} differs from the built module's stub from line {first + 1}: "
                    f"{old[first:first + 1]} vs {new[first:first + 1]}; regenerate it with scripts/gen_stub.sh")
    # The installed package ships the same stub.
    assert (Path(hapticsim.__file__).parent / "_core.pyi").read_text() == committed
