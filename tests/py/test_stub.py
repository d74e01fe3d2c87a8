"""The shipped type stub (_core.pyi) and py.typed stay in sync with the compiled module."""

from __future__ import annotations

import ast
from pathlib import Path

import hapticsim
from hapticsim import _core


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
    assert not missing, f"_core.pyi lacks {sorted(missing)}: regenerate it (DEVELOPERS.md, 'Type stub')"
