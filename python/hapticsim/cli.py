"""The ``hapticsim-train`` command line: subcommands only, the work lives in the library."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def _demo(args: argparse.Namespace) -> int:
    from hapticsim.demo import run_demo

    run_demo(press_mm=args.press_mm, out_csv=args.csv)
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="hapticsim-train", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    demo = sub.add_parser("demo", help="scripted insertion through every contact phase: contact events and forces")
    demo.add_argument("--press-mm", type=float, default=0.2,
                      help="how far the scripted path presses into a surface, mm (default 0.2)")
    demo.add_argument("--csv", type=Path, default=None, help="also write the per-tick trace to this CSV file")
    demo.set_defaults(func=_demo)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except ValueError as err:
        print(f"hapticsim-train: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
