#!/usr/bin/env bash
# Set up (idempotent) and run every test: the GoogleTest suite through CTest (wall-clock tests on their
# own), an ASan + UBSan build of the C++ tests (Debug, -O1), a TSan run of the thread-pool, batch-stepper
# and device-bridge tests, pytest (wall-clock tests on their own, browser tests in headless Chromium), ruff,
# mypy, the fuzzers (Hypothesis and atheris, bounded) and the clang-format check.
#
# Each step prints its wall-clock and CPU seconds when it ends, and the table of all steps is printed at
# the end (also when a step fails): CPU seconds are this shell's waited-for children's user + system time,
# the figure to compare on a loaded machine.
set -euo pipefail
cd "$(dirname "$0")/.."
JOBS="$(nproc 2>/dev/null || echo 2)"

TICKS_PER_S="$(getconf CLK_TCK 2>/dev/null || echo 100)"
STEP_ROWS=()
step_name=""
step_t0=""
step_c0=0
cpu_ticks() {  # user + system time of this shell and its waited-for children (/proc/PID/stat fields 14-17)
  local stat
  stat="$(< "/proc/$$/stat")"
  stat="${stat##*) }"
  # shellcheck disable=SC2086
  set -- $stat
  echo $(( ${12} + ${13} + ${14} + ${15} ))
}
end_step() {
  [ -n "$step_name" ] || return 0
  local row
  row="$(awk -v t0="$step_t0" -v t1="$EPOCHREALTIME" -v c="$(( $(cpu_ticks) - step_c0 ))" -v hz="$TICKS_PER_S" \
             -v name="$step_name" -v note="${1:-}" 'BEGIN { printf "%7.0f %7.0f  %s%s", t1 - t0, c / hz, name, note }')"
  STEP_ROWS+=("$row")
  echo "[time] ${row}"
  step_name=""
}
step() {  # step NAME: ends the step before, starts timing NAME
  end_step
  step_name="$1"
  step_t0="$EPOCHREALTIME"
  step_c0="$(cpu_ticks)"
  echo "[test] $1"
}
summary() {
  local rc=$?
  end_step "$([ "$rc" -ne 0 ] && echo "  (failed: exit status $rc)")"
  echo "[time] wall s   CPU s  step (CPU s: user + system of the step's processes)"
  printf '[time] %s\n' "${STEP_ROWS[@]}"
  awk -v t0="$test_t0" -v t1="$EPOCHREALTIME" -v c="$(cpu_ticks)" -v hz="$TICKS_PER_S" \
      'BEGIN { printf "[time] %7.0f %7.0f  total\n", t1 - t0, c / hz }'
  exit "$rc"
}
test_t0="$EPOCHREALTIME"
trap summary EXIT

step "setup (scripts/setup.sh)"
bash scripts/setup.sh

step "C++ core + GoogleTest (build/cpp, Release)"
cmake -S . -B build/cpp -DCMAKE_BUILD_TYPE=Release -DHAPTICSIM_BUILD_TESTS=ON >/dev/null
cmake --build build/cpp -j "$JOBS"
ctest --test-dir build/cpp --output-on-failure -j "$JOBS" -LE wallclock
step "C++ wall-clock tests, alone"
ctest --test-dir build/cpp --output-on-failure -L wallclock

step "C++ tests under ASan + UBSan (build/asan: Debug, -O1)"
# Debug keeps assert(); -O1 -fno-omit-frame-pointer is the sanitizers' recommended setting (at -O0 the
# Eigen-heavy tests run several times slower for no extra finding). A sanitizer build also defines
# HAPTICSIM_SANITIZER_BUILD, with which the longest loops run fewer iterations (tests/cpp/test_util.hpp,
# SoakCount); the Release run above keeps every count. The wall-clock tests are meaningless at sanitizer
# speed (-LE wallclock); everything else runs, one test per process, JOBS at a time.
cmake -S . -B build/asan -DCMAKE_BUILD_TYPE=Debug "-DCMAKE_CXX_FLAGS_DEBUG=-g -O1" -DHAPTICSIM_BUILD_TESTS=ON \
      -DHAPTICSIM_SANITIZE=address,undefined -DHAPTICSIM_TEST_SOURCES_REGEX= >/dev/null
cmake --build build/asan -j "$JOBS" --target hapticsim_tests
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build/asan --output-on-failure -j "$JOBS" -LE wallclock

step "thread pool, batch stepper and device bridge under TSan (build/tsan)"
# The TSan binary is built from those tests' sources only (HAPTICSIM_TEST_SOURCES_REGEX); the filter below
# runs their threaded suites (BatchStepper* includes the 6-DOF BatchStepper6DTest).
TSAN_SOURCES='tests/cpp/(common/test_thread_pool|env/test_batch|env/test_pipe_insertion_6d|dci/test_device_bridge)\.cpp$'
cmake -S . -B build/tsan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DHAPTICSIM_BUILD_TESTS=ON \
      -DHAPTICSIM_SANITIZE=thread "-DHAPTICSIM_TEST_SOURCES_REGEX=${TSAN_SOURCES}" >/dev/null
cmake --build build/tsan -j "$JOBS" --target hapticsim_tests
TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:suppressions=$PWD/tests/cpp/tsan.supp" \
  build/tsan/hapticsim_tests --gtest_filter='ThreadPool*:BatchStepper*:DeviceBridge*:HapticLoopBridgeTest*' --gtest_brief=1

step "pytest"
# The fuzz tests run below with the ci profile (more examples), not twice.
.venv/bin/python -m pytest -q tests/py -m "not wallclock" --ignore-glob="tests/py/test_fuzz_*" --durations=15
step "pytest wall-clock tests, alone"
.venv/bin/python -m pytest -q tests/py -m wallclock
step "ruff"
.venv/bin/ruff check python tests/py benchmarks
step "mypy (python/hapticsim, strict)"
.venv/bin/mypy
# --- fuzzing (tests/fuzz/, DEVELOPERS.md "Demonstration files"): Hypothesis with more examples, then atheris
step "fuzzing: Hypothesis (ci profile)"
.venv/bin/python -m pytest -q tests/py/test_fuzz_*.py --hypothesis-profile ci
step "fuzzing: atheris (bounded, seeded from tests/fuzz/corpus; the targets side by side, 60 s each)"
# One libFuzzer process per target, JOBS at a time: each gets the same 60 s of one core as one after the
# other, in half the wall time on two cores. Their lines carry the target's name.
mapfile -t FUZZ_TARGETS < <(.venv/bin/python -c 'import sys; sys.path.insert(0, "tests/fuzz"); import run_atheris; print("\n".join(sorted(run_atheris.TARGETS)))')
[ "${#FUZZ_TARGETS[@]}" -gt 0 ] || { echo "[test] fuzzing: no atheris target found in tests/fuzz/run_atheris.py"; exit 1; }
fuzz_pids=()
fuzz_failed=0
for target in "${FUZZ_TARGETS[@]}"; do
  .venv/bin/python tests/fuzz/run_atheris.py --seconds 60 "$target" &
  fuzz_pids+=("$!")
  if [ "${#fuzz_pids[@]}" -ge "$JOBS" ]; then
    wait "${fuzz_pids[0]}" || fuzz_failed=1
    fuzz_pids=("${fuzz_pids[@]:1}")
  fi
done
for pid in "${fuzz_pids[@]}"; do
  wait "$pid" || fuzz_failed=1
done
[ "$fuzz_failed" -eq 0 ] || { echo "[test] fuzzing: atheris found a failing input (above)"; exit 1; }

step "clang-format (.clang-format)"
git ls-files -z -- '*.cpp' '*.hpp' | xargs -0 clang-format --dry-run --Werror
