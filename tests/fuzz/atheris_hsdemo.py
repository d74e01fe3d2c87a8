"""Coverage-guided fuzzing (atheris, libFuzzer) of the .hsdemo reader, instrumented: the property of
properties.check_hsdemo on every input. Run through tests/fuzz/run_atheris.py (bounded, seeded from
corpus/hsdemo/); libFuzzer options (``-max_total_time=60``, ``-runs=N``) pass through."""

from __future__ import annotations

import sys
from pathlib import Path

import atheris

sys.path.insert(0, str(Path(__file__).resolve().parent))
with atheris.instrument_imports(include=["hapticsim.demos.codec", "hapticsim.demos.dataset"]):
    import hapticsim.demos.codec  # noqa: F401  (imported here to be instrumented)
    import hapticsim.demos.dataset  # noqa: F401
from properties import check_hsdemo  # noqa: E402


def main() -> None:
    atheris.Setup(sys.argv, check_hsdemo)
    atheris.Fuzz()


if __name__ == "__main__":
    main()
