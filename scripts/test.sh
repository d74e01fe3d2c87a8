#!/usr/bin/env bash
# Set up (idempotent) and run every test: the GoogleTest suite through CTest, then pytest, ruff and mypy.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
JOBS="$(nproc 2>/dev/null || echo 2)"
echo "[test] C++ core + GoogleTest (build/cpp)"
cmake -S . -B build/cpp -DCMAKE_BUILD_TYPE=Release -DHAPTICSIM_BUILD_TESTS=ON >/dev/null
cmake --build build/cpp -j "$JOBS"
ctest --test-dir build/cpp --output-on-failure -j "$JOBS"
echo "[test] pytest"
.venv/bin/python -m pytest -q tests/py
echo "[test] ruff"
.venv/bin/ruff check python tests/py benchmarks
echo "[test] mypy (python/hapticsim; modules not yet clean are listed in pyproject.toml)"
.venv/bin/mypy
# --- fuzzing (tests/fuzz/, DEVELOPERS.md "Demonstration files"): Hypothesis with more examples, then atheris
echo "[test] fuzzing: Hypothesis (ci profile), atheris (bounded, seeded from tests/fuzz/corpus)"
.venv/bin/python -m pytest -q tests/py/test_fuzz_*.py --hypothesis-profile ci
.venv/bin/python tests/fuzz/run_atheris.py --seconds 60
