"""The study configurations shipped with the package (ML-Agents trainer YAML plus a ``hapticsim:`` section).

- ``paper``: the paper's setup as ML-Agents would run it (Table 1, Sec. 4; every value cited in it);
- ``guided``: hapticsim's guided setup, the paper's with four marked changes.

``hapticsim-train config show NAME`` prints one so it can be copied and edited; every ``--config`` takes a
shipped name or a file. They are package data, read with :mod:`importlib.resources`, so they are found from
any working directory once the package is installed.
"""

from __future__ import annotations

import errno
import os
from importlib import resources
from pathlib import Path

SHIPPED: tuple[str, ...] = ("paper", "guided")


def shipped_text(name: str) -> str:
    """The YAML text of the shipped configuration ``name`` (one of :data:`SHIPPED`)."""
    if name not in SHIPPED:
        raise ValueError(f"config: no shipped configuration {name!r} (shipped: {', '.join(SHIPPED)})")
    return resources.files(__name__).joinpath(f"{name}.yaml").read_text(encoding="utf-8")


def shipped_path(name: str) -> Path:
    """The file of the shipped configuration ``name``: the installed package's own copy (read-only to users;
    copy it to edit it)."""
    if name not in SHIPPED:
        raise ValueError(f"config: no shipped configuration {name!r} (shipped: {', '.join(SHIPPED)})")
    resource = resources.files(__name__).joinpath(f"{name}.yaml")
    if not isinstance(resource, Path):  # a zipped install: no file of its own on disk
        raise ValueError(f"config: shipped configuration {name!r} is not a file on disk ({resource})")
    return resource


def resolve(name_or_path: str | os.PathLike[str]) -> Path:
    """The configuration file that ``--config`` names: a shipped name (``paper``, ``guided``) or a path.

    A shipped name wins over a file of the same bare name in the working directory (pass ``./paper`` for
    that). Raises ``FileNotFoundError`` / ``IsADirectoryError`` naming the path otherwise."""
    text = os.fspath(name_or_path)
    if text in SHIPPED:
        return shipped_path(text)
    path = Path(text)
    if path.is_dir():
        raise IsADirectoryError(errno.EISDIR, f"is a directory, expected a configuration file or one of "
                                f"{', '.join(SHIPPED)}", str(path))
    if not path.exists():
        raise FileNotFoundError(errno.ENOENT, f"no such configuration file (shipped configurations: "
                                f"{', '.join(SHIPPED)})", str(path))
    return path
