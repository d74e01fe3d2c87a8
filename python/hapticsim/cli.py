"""The ``hapticsim-train`` command line: subcommands only, the work lives in the library."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def _demo(args: argparse.Namespace) -> int:
    from hapticsim.demo import run_demo

    run_demo(press_mm=args.press_mm, out_csv=args.csv)
    return 0


def _watch(args: argparse.Namespace) -> int:
    from hapticsim.envs import PipeInsertionEnv
    from hapticsim.envs.recording import random_policy, record_episode, scripted_policy

    env = PipeInsertionEnv(obs_mode=args.obs_mode, condition=args.condition, render_mode="rgb_array")
    policy = scripted_policy if args.policy == "scripted" else random_policy(args.seed)
    path, steps, success = record_episode(env, policy, args.out, seed=args.seed, every=args.every)
    print(f"{args.policy} policy, condition {args.condition}: {steps} steps, "
          f"{'success' if success else 'no success'}; episode written to {path}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="hapticsim-train", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    demo = sub.add_parser("demo", help="scripted insertion through every contact phase: contact events and forces")
    demo.add_argument("--press-mm", type=float, default=0.2,
                      help="how far the scripted path presses into a surface, mm (default 0.2)")
    demo.add_argument("--csv", type=Path, default=None, help="also write the per-tick trace to this CSV file")
    demo.set_defaults(func=_demo)
    watch = sub.add_parser("watch", help="run one environment episode and write it as a GIF (or MP4)")
    watch.add_argument("--policy", choices=["scripted", "random"], default="scripted")
    watch.add_argument("--condition", default="1", help="fixed, 1 or 2 (default 1)")
    watch.add_argument("--obs-mode", choices=["force", "visual", "position"], default="force")
    watch.add_argument("--seed", type=int, default=0)
    watch.add_argument("--every", type=int, default=2, help="draw every N-th step (default 2)")
    watch.add_argument("--out", type=Path, default=Path("episode.gif"))
    watch.set_defaults(func=_watch)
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
