"""Recorded demonstrations: the ``.hsdemo`` file format, loaders for imitation learning, Minari export.

See :mod:`hapticsim.demos.codec` for the on-disk format, :mod:`hapticsim.demos.dataset` for the
loaders, and DEVELOPERS.md, "Demonstration files".
"""

from typing import Any

from hapticsim.demos.codec import FORMAT_VERSION, SUFFIX, DemoFormatError, printable, write_demonstration
from hapticsim.demos.dataset import Demonstration, load_directory, load_pairs, read_demonstration

__all__ = ["FORMAT_VERSION", "SUFFIX", "DemoFormatError", "Demonstration", "export_minari", "load_directory",
           "load_pairs", "printable", "read_demonstration", "write_demonstration"]


def export_minari(*args: Any, **kwargs: Any) -> Any:
    """See :func:`hapticsim.demos.minari_export.export_minari` (imports minari lazily)."""
    from hapticsim.demos.minari_export import export_minari as _export

    return _export(*args, **kwargs)
