"""The ``hapticsim-train`` command line: subcommands only, the work lives in the library."""

from __future__ import annotations

import argparse
import errno
import os
import sys
from pathlib import Path
from typing import Any

_Subcommands = argparse._SubParsersAction  # argparse's only name for what add_subparsers returns
_MAX_MESSAGE = 400
_CONFIG_HELP = "study configuration: a shipped one (paper, guided; see 'config show') or a YAML file"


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


def _summary_table(rows: list[dict[str, Any]]) -> str:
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
                    realtime=args.realtime, poor=args.poor, progress=not args.no_progress, overwrite=args.overwrite,
                    task=args.task)
    print(_summary_table(summary_rows(paths)))
    print(f"{len(paths)} demonstrations in {args.out}")
    return 0


def _demos_show(args: argparse.Namespace) -> int:
    import json

    from hapticsim.demos import printable, read_demonstration

    demo = read_demonstration(args.file)
    s = demo.summary()
    meta = demo.meta
    print(f"{printable(demo.path)}: hapticsim demonstration, format version {demo.version}, task {demo.task}")
    print(f"  seed {printable(meta.get('seed'))}, condition {printable(meta.get('condition'))}, {s['length']} steps "
          f"({s['duration_s']:.2f} s), {'success' if s['success'] else 'no success'}")
    print(f"  peak |F_normal| {s['peak_normal_force_n']:.2f} N, peak |F_friction| {s['peak_friction_force_n']:.2f} N, "
          f"peak feedback {s['peak_feedback_n']:.2f} N")
    if demo.operator_style is not None:
        print(f"  operator style: {json.dumps(demo.operator_style, sort_keys=True)}")
    for key in sorted(meta):
        if key in ("env_config", "operator_style", "seed", "condition", "success", "length"):
            continue
        print(f"  {printable(key)}: {json.dumps(meta[key], sort_keys=True)}")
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
                            distance_obs=args.distance_obs,
                            data_path=args.data_path)
    print(f"Minari dataset {args.minari}: {dataset.total_episodes} episodes, {dataset.total_steps} steps "
          f"({args.obs_mode} observations)")
    return 0


def _check_device(text: str) -> str:
    """``text`` if it names a torch device usable here; ValueError naming --device otherwise."""
    import torch

    try:
        device = torch.device(text)
    except (RuntimeError, ValueError):
        raise ValueError(f"--device: {text!r} is not a torch device (cpu, cuda, cuda:0, mps, ...)") from None
    try:
        torch.zeros(1, device=device)
    except (RuntimeError, AssertionError) as err:  # a CPU-only build asserts on cuda
        raise ValueError(f"--device: {text!r} is not available on this machine ({err})") from None
    return text


def _train(args: argparse.Namespace) -> int:
    from hapticsim.configs import resolve
    from hapticsim.il.config import load_config
    from hapticsim.il.train import train_run

    config = load_config(resolve(args.config))
    _check_device(args.device)
    demos = args.demos[0] if args.demos and len(args.demos) == 1 else args.demos  # one directory or file
    result = train_run(config, args.group, demos, args.seed, args.out, total_steps=args.steps,
                       num_envs=args.envs, resume=args.resume, progress=not args.no_progress, device=args.device)
    print(f"{args.group} (seed {args.seed}): final model {result.final_model_path}, "
          f"{len(result.checkpoints)} checkpoints kept, episodes in {result.reward_curve_path}, "
          f"TensorBoard logs in {result.out_dir / 'tb'}")
    return 0


def _evaluate(args: argparse.Namespace) -> int:
    from hapticsim.envs import EnvConfig
    from hapticsim.eval import evaluate_policy, load_policy
    from hapticsim.eval.report import format_table, write_tables
    from hapticsim.il.env_factory_6d import evaluation_config

    base, task, settings_6d = EnvConfig(), None, None
    if args.config is not None:
        from hapticsim.configs import resolve
        from hapticsim.il.config import load_config

        study = load_config(resolve(args.config))
        base, task, settings_6d = study.hapticsim, study.task, study.task_6d
    if args.groups and len(args.groups) not in (1, len(args.run)):
        raise ValueError(f"--group: give one group or one per run ({len(args.run)}), got {len(args.groups)}")
    results, group_of, selection = {}, {}, {}
    for k, run in enumerate(args.run):
        policy = load_policy(run, deterministic=args.deterministic)
        name = run.stem if run.suffix == ".zip" else run.name
        # the run's task (its manifest, else --config's); the model's input size decides the layout
        config = evaluation_config(policy, base, task, settings_6d)
        mode = config.obs_mode
        results[name] = {c: evaluate_policy(policy, config, condition=c, trials=args.trials, seed=args.seed,
                                            num_envs=args.num_envs) for c in args.condition}
        selection[name] = policy.deterministic
        default_group = {"force": "force", "visual": "visual"}.get(mode, "rl")
        group_of[name] = args.groups[min(k, len(args.groups) - 1)] if args.groups else default_group
    print(format_table(results))
    print("actions: " + ", ".join(f"{name} {'mean' if p else 'sampled'}" for name, p in selection.items()))
    write_tables(results, group_of, args.out)
    print(f"tables written to {args.out}/ (results.csv, table2-5 .csv/.md)")
    return 0


def _export(args: argparse.Namespace) -> int:
    from hapticsim.eval.evaluate import find_model, load_model, load_obs_rms
    from hapticsim.il.export import check_onnx, export_onnx

    path = find_model(args.model)
    model = load_model(path)
    rms = load_obs_rms(args.obs_rms if args.obs_rms is not None else path.parent)
    if rms is None and args.obs_rms is None and args.model.is_dir():
        rms = load_obs_rms(args.model)
    out = export_onnx(model, args.out, obs_rms=rms)
    diff = check_onnx(model, out, n=args.n, obs_rms=rms)
    print(f"exported {path} to {out} (obs normalisation: {'folded in' if rms is not None else 'none'}); "
          f"max |onnxruntime - torch| over {args.n} observations: {diff:.3g}")
    return 0 if diff <= 1e-5 else 1


def _add_eval_export_parsers(sub: _Subcommands[_Parser]) -> None:
    evaluate = sub.add_parser("evaluate", help="evaluate trained runs: successes, mean/stderr of successful lengths")
    evaluate.add_argument("run", type=Path, nargs="+", help="run directories or model .zip files")
    evaluate.add_argument("--condition", nargs="+", type=int, choices=[1, 2], default=[1, 2])
    evaluate.add_argument("--trials", type=int, default=100, help="trials per condition (default 100)")
    evaluate.add_argument("--seed", type=int, default=0, help="trial k starts from seed + k (default 0)")
    evaluate.add_argument("--num-envs", type=int, default=10, help="batched environments (default 10)")
    evaluate.add_argument("--config", default=None, help=f"{_CONFIG_HELP} (its hapticsim: section)")
    evaluate.add_argument("--group", dest="groups", nargs="+", default=None,
                          help="table group per run: force, visual, rl, force-baseline, visual-baseline")
    pick = evaluate.add_mutually_exclusive_group()
    pick.add_argument("--deterministic", dest="deterministic", action="store_const", const=True, default=None,
                      help="take the policy's mean action (default: the run's network_settings.deterministic, "
                           "false unless set: sample, as ML-Agents' inference)")
    pick.add_argument("--sample", dest="deterministic", action="store_const", const=False,
                      help="sample actions from the policy (seeded per trial)")
    evaluate.add_argument("--out", type=Path, default=Path("results/evaluation"))
    evaluate.set_defaults(func=_evaluate, outputs=[("out", True)])
    export = sub.add_parser("export", help="export a policy's deterministic actor as ONNX and check it")
    export.add_argument("model", type=Path, help="run directory or model .zip")
    export.add_argument("--out", type=Path, default=Path("policy.onnx"))
    export.add_argument("--obs-rms", type=Path, default=None, help="normaliser .npz (default: next to the model)")
    export.add_argument("--n", type=int, default=1000, help="observations compared (default 1000)")
    export.set_defaults(func=_export, outputs=[("out", False)])


def _config_show(args: argparse.Namespace) -> int:
    from hapticsim.configs import shipped_text

    sys.stdout.write(shipped_text(args.name))
    return 0


def _config_list(args: argparse.Namespace) -> int:
    from hapticsim.configs import SHIPPED, shipped_path

    for name in SHIPPED:
        print(f"{name:<8} {shipped_path(name)}")
    return 0


def _add_config_parser(sub: _Subcommands[_Parser]) -> None:
    from hapticsim.configs import SHIPPED

    config = sub.add_parser("config", help="the shipped study configurations: list them, print one to copy and edit")
    config_sub = config.add_subparsers(dest="config_command", required=True)
    show = config_sub.add_parser("show", help="print a shipped configuration (redirect it to a file to edit it)")
    show.add_argument("name", choices=SHIPPED)
    show.set_defaults(func=_config_show)
    listing = config_sub.add_parser("list", help="the shipped configurations and their files")
    listing.set_defaults(func=_config_list)


def _reproduce(args: argparse.Namespace) -> int:
    from hapticsim.study import reproduce

    if args.backend == "ray" and args.address is not None:  # before any work, in seconds, naming the flag
        from hapticsim.study.backends import check_ray_address

        check_ray_address(args.address, name="--address")
    reproduce(preset=args.preset, out_root=args.out, name=args.name, config_path=args.config, workers=args.workers,
              seed=args.seed, distance_obs=args.distance_obs, backend=args.backend, address=args.address,
              storage=args.storage, cpus_per_run=args.cpus_per_run, max_retries=args.max_retries)
    return 0


class _Parser(argparse.ArgumentParser):
    """Every (sub)command takes ``--debug``: a traceback instead of the one-line error."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                          help="show the traceback of an error instead of one line")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="hapticsim-train", description=__doc__)
    parser.set_defaults(debug=False)
    sub = parser.add_subparsers(dest="command", required=True)
    demo = sub.add_parser("demo", help="scripted insertion through every contact phase: contact events and forces")
    demo.add_argument("--press-mm", type=float, default=0.2,
                      help="how far the scripted path presses into a surface, mm (default 0.2)")
    demo.add_argument("--csv", type=Path, default=None, help="also write the per-tick trace to this CSV file")
    demo.set_defaults(func=_demo, outputs=[("csv", False)])
    watch = sub.add_parser("watch", help="run one environment episode and write it as a GIF (or MP4)")
    watch.add_argument("--policy", choices=["scripted", "random"], default="scripted")
    watch.add_argument("--condition", default="1", help="fixed, 1 or 2 (default 1)")
    watch.add_argument("--obs-mode", choices=["force", "visual", "position"], default="force")
    watch.add_argument("--seed", type=int, default=0)
    watch.add_argument("--every", type=int, default=2, help="draw every N-th step (default 2)")
    watch.add_argument("--out", type=Path, default=Path("episode.gif"))
    watch.set_defaults(func=_watch, outputs=[("out", False)])
    collect = sub.add_parser("collect", help="record demonstrations of the simulated operator on the simulated Panda")
    collect.add_argument("--demos", type=int, default=20, help="how many (default 20)")
    collect.add_argument("--condition", default="1", help="fixed, 1 or 2 (default 1)")
    collect.add_argument("--seed", type=int, default=0, help="demo i uses seed + i (default 0)")
    collect.add_argument("--out", type=Path, default=Path("demos"), help="output directory (default demos/)")
    collect.add_argument("--obs-mode", choices=["force", "visual", "position"], default="force")
    collect.add_argument("--poor", type=_int_list, default=[],
                         help="demo numbers (from 1) with a poor operator, e.g. 8,20 as in the paper")
    collect.add_argument("--realtime", action="store_true", help="pace the 1 kHz loop in wall-clock time")
    collect.add_argument("--task", choices=["3d", "6d"], default="3d",
                         help="3d: the paper's task (default); 6d: the 6-DOF task (hapticsim/PipeInsertion6D-v0)")
    collect.add_argument("--overwrite", action="store_true",
                         help="record again over existing files, also ones that cannot be read")
    collect.add_argument("--no-progress", action="store_true", help="no progress bar")
    collect.set_defaults(func=_collect, outputs=[("out", True)])
    demos = sub.add_parser("demos", help="inspect and export recorded demonstrations (.hsdemo)")
    demos_sub = demos.add_subparsers(dest="demos_command", required=True)
    show = demos_sub.add_parser("show", help="summary of one demonstration file")
    show.add_argument("file", type=Path)
    show.add_argument("--plot", type=Path, default=None, help="also write its force trace as a PNG")
    show.set_defaults(func=_demos_show, outputs=[("plot", False)])
    export = demos_sub.add_parser("export", help="export a directory of demonstrations (Minari dataset)")
    export.add_argument("dir", type=Path)
    export.add_argument("--minari", metavar="DATASET_ID", default=None, help="Minari dataset id to create")
    export.add_argument("--obs-mode", choices=["force", "visual", "position"], default="force")
    export.add_argument("--distance-obs", choices=["scalar", "lateral"], default="scalar",
                        help="distance layout: the paper's scalar or its lateral components (default scalar)")
    export.add_argument("--env-id", default="hapticsim/PipeInsertion-v0")
    export.add_argument("--data-path", type=Path, default=None,
                        help="datasets root (default $MINARI_DATASETS_PATH or ~/.minari/datasets)")
    export.set_defaults(func=_demos_export, outputs=[("data_path", True)])
    train = sub.add_parser("train", help="train one agent (GAIL + BC + PPO or a baseline) with checkpoints")
    train.add_argument("--config", required=True, help=_CONFIG_HELP)
    train.add_argument("--group", choices=["force", "visual", "rl", "force-baseline", "visual-baseline"],
                       required=True)
    train.add_argument("--demos", type=Path, nargs="+", default=None,
                       help="demonstration files or a directory (force and visual groups)")
    train.add_argument("--seed", type=int, default=0)
    train.add_argument("--out", type=Path, required=True, help="run folder (checkpoints, tb/, episodes.csv)")
    train.add_argument("--steps", type=int, default=None, help="environment steps (default: max_steps)")
    train.add_argument("--envs", type=int, default=4, help="parallel environments (default 4)")
    train.add_argument("--resume", action="store_true", help="continue from the newest checkpoint in --out")
    train.add_argument("--device", default="cpu")
    train.add_argument("--no-progress", action="store_true", help="no progress bar")
    train.set_defaults(func=_train, outputs=[("out", True)])
    _add_eval_export_parsers(sub)
    _add_config_parser(sub)
    rep = sub.add_parser("reproduce", help="the whole study: demonstrations, all runs, evaluation, tables, figures")
    rep.add_argument("--preset", choices=["smoke", "quick", "budget", "paper"], default="quick")  # study.PRESETS
    rep.add_argument("--config", default="paper", help=f"{_CONFIG_HELP} (default paper)")
    rep.add_argument("--out", type=Path, default=Path("results"), help="parent folder of results/<name>/")
    rep.add_argument("--name", default=None, help="results folder name (default: the preset's)")
    rep.add_argument("--workers", type=int, default=2,
                     help="runs at a time on this machine: local processes, or the CPUs of a local Ray instance "
                          "(default 2)")
    rep.add_argument("--backend", choices=["local", "ray"], default="local",
                     help="local: a process pool on this machine (default); ray: Ray tasks (pip install "
                          '"hapticsim[ray]")')
    rep.add_argument("--address", default=None,
                     help="with --backend ray: the cluster, auto or HOST:PORT (default: start a local Ray instance)")
    rep.add_argument("--storage", type=Path, default=None,
                     help="folder for demonstrations and runs, visible at the same path from every node "
                          "(default: the results folder)")
    rep.add_argument("--cpus-per-run", type=int, default=None,
                     help="CPUs (torch threads) of each run; a run's bits depend on it (default: the "
                          "configuration's study.num_cpus, 1 unless set)")
    rep.add_argument("--max-retries", type=int, default=3,
                     help="with --backend ray: how often a run whose worker or node died is run again, resuming "
                          "from its last checkpoint (default 3)")
    rep.add_argument("--seed", type=int, default=0)
    rep.add_argument("--distance-obs", choices=["scalar", "lateral"], default=None,
                     help="distance layout of every run: the paper's scalar or its lateral (y, z) components, "
                          "an extension (default: the config's, scalar in paper)")
    rep.set_defaults(func=_reproduce, outputs=[("out", True), ("storage", True)])
    from hapticsim.viewer.commands import add_teleop_parser, add_view_parser  # lazy, like every handler

    add_view_parser(sub)
    add_teleop_parser(sub)
    return parser


def _refuse_unwritable(path: Path, expect_dir: bool) -> None:
    """Fail before any work when the output ``path`` cannot be written: an OSError naming the path when a
    file stands where a folder must be (or the reverse), or the nearest existing folder is read-only."""
    if path.exists() and path.is_dir() != expect_dir:
        if expect_dir:
            raise NotADirectoryError(errno.ENOTDIR, "not a directory (the output folder is a file)", str(path))
        raise IsADirectoryError(errno.EISDIR, "is a directory (the output is a file)", str(path))
    existing = path if expect_dir and path.exists() else path.parent
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        raise NotADirectoryError(errno.ENOTDIR, f"not a directory, so {path} cannot be created", str(existing))
    if not os.access(existing, os.W_OK | os.X_OK):
        if os.statvfs(existing).f_flag & os.ST_RDONLY:
            raise OSError(errno.EROFS, os.strerror(errno.EROFS), str(existing))
        raise PermissionError(errno.EACCES, os.strerror(errno.EACCES), str(existing))


def _outputs(args: argparse.Namespace) -> list[tuple[Path, bool]]:
    """The command's output paths, each with whether it is a folder (from ``set_defaults(outputs=...)``)."""
    found = []
    for name, is_dir in getattr(args, "outputs", ()):
        value = getattr(args, name, None)
        if value is not None:
            found.append((Path(value), is_dir))
    return found


def _one_line(err: BaseException) -> str:
    """``err`` as one line naming the file (OSError) or key (the project's errors and ValueError) and the
    reason; a long message is shortened."""
    if isinstance(err, OSError) and err.filename is not None:
        reason = err.strerror or str(err)
        target = f"{err.filename} -> {err.filename2}" if err.filename2 is not None else f"{err.filename}"
        text = f"{target}: {reason}"
    else:
        text = str(err) or type(err).__name__
        if isinstance(err, OSError) and err.errno is not None and err.strerror:
            text = err.strerror
    text = " ".join(text.split())  # one line, whatever the message held
    return text if len(text) <= _MAX_MESSAGE else text[: _MAX_MESSAGE - 5] + " ..."


# What a Ctrl-C leaves, by subcommand: said in the one line that ends an interrupted command.
_INTERRUPTED = {
    "reproduce": "run the same command again: finished runs are skipped, the others resume from their last "
                 "checkpoints",
    "train": "add --resume to the same command to continue from the newest checkpoint in --out",
}


def main(argv: list[str] | None = None) -> int:
    """Run one subcommand. A user's error (the project's own error types, a ValueError from the input, an
    OSError from the file system) prints one line, ``hapticsim-train: error: <file or key>: <reason>``, and
    returns 2 (1 for a file-system error); a Ctrl-C prints ``hapticsim-train: interrupted`` (with how to go
    on, for the subcommands that resume) and returns 130, the shell's code for SIGINT; ``--debug`` shows the
    traceback instead."""
    from hapticsim.errors import HapticsimError

    parser = build_parser()
    args = parser.parse_args(argv)
    outputs = _outputs(args)
    try:
        for path, is_dir in outputs:
            _refuse_unwritable(path, is_dir)
        return int(args.func(args))
    except BrokenPipeError:
        # The reader of stdout went away (`... | head`): nothing to report; the interpreter must not
        # print the error again when it flushes stdout at exit (the Python documentation's recipe).
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except (HapticsimError, ValueError, OSError) as err:
        if getattr(args, "debug", False):
            raise
        if isinstance(err, OSError) and err.filename is None and outputs:  # e.g. ENOSPC from a write()
            err = OSError(err.errno, err.strerror or str(err), str(outputs[0][0]))
        print(f"hapticsim-train: error: {_one_line(err)}", file=sys.stderr)
        return 1 if isinstance(err, OSError) and not isinstance(err, HapticsimError) else 2
    except KeyboardInterrupt:
        if getattr(args, "debug", False):
            raise
        hint = _INTERRUPTED.get(args.command)
        print("hapticsim-train: interrupted" + (f": {hint}" if hint else ""), file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
