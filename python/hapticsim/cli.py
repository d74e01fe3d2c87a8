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


def _int_list(text: str) -> list[int]:
    try:
        return [int(part) for part in text.split(",") if part.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated integers, got {text!r}") from None


def _summary_table(rows: list[dict]) -> str:
    header = f"{'demo':>4}  {'file':<16} {'success':>7} {'steps':>6} {'time s':>7} {'peak |Fn| N':>11} " \
             f"{'peak |Ff| N':>11} {'peak feedback N':>15}"
    lines = [header, "-" * len(header)]
    for k, r in enumerate(rows):
        lines.append(f"{k + 1:>4}  {r['name']:<16} {'yes' if r['success'] else 'NO':>7} {r['length']:>6} "
                     f"{r['duration_s']:>7.2f} {r['peak_normal_force_n']:>11.1f} {r['peak_friction_force_n']:>11.1f} "
                     f"{r['peak_feedback_n']:>15.1f}")
    successes = sum(bool(r["success"]) for r in rows)
    lines.append(f"{successes}/{len(rows)} successful")
    return "\n".join(lines)


def _collect(args: argparse.Namespace) -> int:
    from hapticsim.dci.collect import collect, summary_rows

    paths = collect(args.out, demos=args.demos, condition=args.condition, seed=args.seed, obs_mode=args.obs_mode,
                    realtime=args.realtime, poor=args.poor, progress=not args.no_progress, overwrite=args.overwrite)
    print(_summary_table(summary_rows(paths)))
    print(f"{len(paths)} demonstrations in {args.out}")
    return 0


def _demos_show(args: argparse.Namespace) -> int:
    import json

    from hapticsim.demos import FORMAT_VERSION, read_demonstration

    demo = read_demonstration(args.file)
    s = demo.summary()
    meta = demo.meta
    print(f"{demo.path}: hapticsim demonstration, format version {FORMAT_VERSION}")
    print(f"  seed {meta.get('seed')}, condition {meta.get('condition')}, {s['length']} steps "
          f"({s['duration_s']:.2f} s), {'success' if s['success'] else 'no success'}")
    print(f"  peak |F_normal| {s['peak_normal_force_n']:.2f} N, peak |F_friction| {s['peak_friction_force_n']:.2f} N, "
          f"peak feedback {s['peak_feedback_n']:.2f} N")
    if demo.operator_style is not None:
        print(f"  operator style: {json.dumps(demo.operator_style, sort_keys=True)}")
    for key in sorted(meta):
        if key in ("env_config", "operator_style", "seed", "condition", "success", "length"):
            continue
        print(f"  {key}: {json.dumps(meta[key], sort_keys=True)}")
    print(f"  env config: {json.dumps(demo.env_config, sort_keys=True)}")
    if args.plot is not None:
        from hapticsim.demos.plot import plot_forces

        print(f"force trace written to {plot_forces(demo, args.plot)}")
    return 0


def _demos_export(args: argparse.Namespace) -> int:
    from hapticsim.demos import export_minari

    if args.minari is None:
        raise ValueError("demos export: give a target, e.g. --minari hapticsim/pipe-force-v0")
    dataset = export_minari(args.dir, args.minari, env_id=args.env_id, obs_mode=args.obs_mode,
                            data_path=args.data_path)
    print(f"Minari dataset {args.minari}: {dataset.total_episodes} episodes, {dataset.total_steps} steps "
          f"({args.obs_mode} observations)")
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
    collect = sub.add_parser("collect", help="record demonstrations of the simulated operator on the simulated Panda")
    collect.add_argument("--demos", type=int, default=20, help="how many (default 20)")
    collect.add_argument("--condition", default="1", help="fixed, 1 or 2 (default 1)")
    collect.add_argument("--seed", type=int, default=0, help="demo i uses seed + i (default 0)")
    collect.add_argument("--out", type=Path, default=Path("demos"), help="output directory (default demos/)")
    collect.add_argument("--obs-mode", choices=["force", "visual", "position"], default="force")
    collect.add_argument("--poor", type=_int_list, default=[],
                         help="demo numbers (from 1) with a poor operator, e.g. 8,20 as in the paper")
    collect.add_argument("--realtime", action="store_true", help="pace the 1 kHz loop in wall-clock time")
    collect.add_argument("--overwrite", action="store_true", help="record again over complete files")
    collect.add_argument("--no-progress", action="store_true", help="no progress bar")
    collect.set_defaults(func=_collect)
    demos = sub.add_parser("demos", help="inspect and export recorded demonstrations (.hsdemo)")
    demos_sub = demos.add_subparsers(dest="demos_command", required=True)
    show = demos_sub.add_parser("show", help="summary of one demonstration file")
    show.add_argument("file", type=Path)
    show.add_argument("--plot", type=Path, default=None, help="also write its force trace as a PNG")
    show.set_defaults(func=_demos_show)
    export = demos_sub.add_parser("export", help="export a directory of demonstrations (Minari dataset)")
    export.add_argument("dir", type=Path)
    export.add_argument("--minari", metavar="DATASET_ID", default=None, help="Minari dataset id to create")
    export.add_argument("--obs-mode", choices=["force", "visual", "position"], default="force")
    export.add_argument("--env-id", default="hapticsim/PipeInsertion-v0")
    export.add_argument("--data-path", type=Path, default=None,
                        help="datasets root (default $MINARI_DATASETS_PATH or ~/.minari/datasets)")
    export.set_defaults(func=_demos_export)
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
