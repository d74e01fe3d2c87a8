"""Coverage-guided fuzzing (atheris, libFuzzer) of the YAML configuration loader (hapticsim.il.config),
instrumented: the property of properties.check_config on every input. Run through tests/fuzz/run_atheris.py."""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import atheris

sys.path.insert(0, str(Path(__file__).resolve().parent))
with atheris.instrument_imports(include=["hapticsim.il.config", "hapticsim.il.settings", "hapticsim.il.structure",
                                         "yaml"]):
    import yaml  # noqa: F401  (imported here to be instrumented)

    import hapticsim.il.config  # noqa: F401
from properties import check_config  # noqa: E402

DIRECTORY = Path(tempfile.mkdtemp(prefix="hapticsim-fuzz-config-"))


def one_input(data: bytes) -> None:
    check_config(data, DIRECTORY)


def main() -> None:
    atheris.Setup(sys.argv, one_input)
    atheris.Fuzz()


if __name__ == "__main__":
    main()
