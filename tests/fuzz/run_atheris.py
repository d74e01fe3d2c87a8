"""Run the coverage-guided fuzzers (atheris) for a bounded time each, seeded from tests/fuzz/corpus/<target>/.

    .venv/bin/python tests/fuzz/run_atheris.py [--seconds 60] [--runs N] [TARGET ...]

Targets: ``hsdemo`` (the .hsdemo reader) and ``config`` (the YAML configuration loader). Each runs in its own
process under libFuzzer's bounds: ``-max_total_time`` seconds, ``-rss_limit_mb`` (memory), ``-timeout`` (seconds
per input, a hang), ``-max_len``. New inputs go to a temporary corpus, never into the checkout. Exit status 0 when
no target found a failing input; otherwise 1, with each crashing input's path: copy it into corpus/<target>/ and
the tests replaying the corpus (tests/py/test_fuzz_*.py) keep it as a regression test once it is fixed.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from properties import CORPUS  # noqa: E402

TARGETS = {"hsdemo": HERE / "atheris_hsdemo.py", "config": HERE / "atheris_config.py"}


def run(target: str, seconds: int, runs: int | None, rss_mb: int, timeout_s: int, max_len: int) -> list[Path]:
    """Fuzz one target; returns the crashing inputs libFuzzer wrote (none when the property held)."""
    with tempfile.TemporaryDirectory(prefix=f"hapticsim-fuzz-{target}-") as tmp:
        work, artifacts = Path(tmp) / "corpus", Path(tempfile.mkdtemp(prefix=f"hapticsim-fuzz-{target}-crashes-"))
        work.mkdir()
        command = [sys.executable, str(TARGETS[target]), f"-max_total_time={seconds}", f"-rss_limit_mb={rss_mb}",
                   f"-timeout={timeout_s}", f"-max_len={max_len}", f"-artifact_prefix={artifacts}/",
                   "-print_final_stats=1", str(work), str(CORPUS / target)]
        if runs is not None:
            command.insert(2, f"-runs={runs}")
        print(f"[fuzz] {target}: {' '.join(command[2:-2])}", flush=True)
        result = subprocess.run(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, check=False)
        lines = result.stdout.splitlines()
        summary = [line for line in lines if line.startswith(("Done ", "stat::number_of_executed_units"))]
        print("\n".join(f"[fuzz] {target}: {line}" for line in summary), flush=True)
        crashes = sorted(artifacts.iterdir())
        if result.returncode != 0 or crashes:
            print("\n".join(lines[-60:]), flush=True)
            for crash in crashes:
                print(f"[fuzz] {target}: failing input {crash} ({crash.stat().st_size} bytes): copy it into "
                      f"{CORPUS / target}/ to keep it as a regression test", flush=True)
            return crashes or [artifacts]
        artifacts.rmdir()
        return []


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("targets", nargs="*", default=[], help=f"some of {sorted(TARGETS)} (default: all)")
    parser.add_argument("--seconds", type=int, default=60, help="per target (default 60)")
    parser.add_argument("--runs", type=int, default=None, help="stop each target after this many inputs")
    parser.add_argument("--rss-mb", type=int, default=2048, help="memory bound of a fuzzing process (MiB)")
    parser.add_argument("--timeout", type=int, default=10, help="seconds one input may take (a hang)")
    parser.add_argument("--max-len", type=int, default=65536, help="longest input in bytes")
    args = parser.parse_args(argv)
    unknown = [t for t in args.targets if t not in TARGETS]
    if unknown:
        parser.error(f"unknown targets {unknown}; expected some of {sorted(TARGETS)}")
    targets = args.targets or ["hsdemo", "config"]
    failed = [t for t in targets if run(t, args.seconds, args.runs, args.rss_mb, args.timeout, args.max_len)]
    print(f"fuzz: {len(targets) - len(failed)} passed, {len(failed)} failed", flush=True)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
