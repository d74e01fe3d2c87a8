"""The whole study as one function (``hapticsim-train reproduce``): the paper's Sec. 5 end to end.

For a preset, ``reproduce`` (1) collects demonstrations for the force and the visual group with the
simulated expert operators (separate operators per group, as the paper's 20 + 20 human demonstrations; the
6-DOF operator's 6-DOF demonstrations for a ``task: 6d`` configuration), (2)
trains one agent per demonstration of each group (GAIL + BC + PPO, "trained the agent with each data sample
respectively") plus the RL baseline (position observations, no demonstrations) and the force and visual
baselines (same observations, PPO only), on a local process pool or a Ray cluster
(:mod:`hapticsim.study.backends`), (3) evaluates every run over randomised
trials in condition 1 and condition 2 (actions sampled from the policy, as ML-Agents' inference does, unless
the configuration's ``network_settings.deterministic`` is set), and (4) writes ``results/<name>/``: Tables
2-5 (CSV and Markdown), Figs. 6-9 (PNG), ``results.csv`` and ``summary.json`` (per run: group, success
rates, mean lengths, its run id, the node it finished on and how often it was retried). Every step is
seeded. Demonstrations and runs go to the storage folder (default the results folder): ``demos/<group>/``
and ``runs/<run id>/``, a run id being the run's name and a content hash (:mod:`hapticsim.study.runs`).

Presets: ``smoke`` (tiny, for CI: every table and figure, no learning to speak of), ``quick`` (2
demonstrations per group and 250k steps per run: under half an hour on a 2-core machine, enough to show
the comparison), ``paper`` (20 demonstrations per group with demos 8 and 20 from poor operators, the
configuration's 5M steps per run, the configuration's 10,000-step episodes).
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import time
import uuid
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from hapticsim import configs
from hapticsim.errors import UsageError
from hapticsim.il.config import StudyConfig, TrainerSettings, dump_config, load_config
from hapticsim.study.backends import Backend, Hook, make_backend, map_jobs, train_all
from hapticsim.study.runs import RunSpec, _node_label, eval_job

DEMO_GROUPS = ("force", "visual")
# The points at which reproduce calls its hook, in order: after each group's demonstrations ("demonstrations"),
# at each progress report while runs train ("training"), after training ("trained"), after each evaluation
# result while others run ("evaluation"), after evaluation ("evaluated"), after the tables ("tables"), after the
# figures, before summary.json ("figures"). A study interrupted at any of them and started again ends with the
# same summary.json values (tests/py/test_study_restart.py).
STUDY_POINTS = ("demonstrations", "training", "trained", "evaluation", "evaluated", "tables", "figures")
BASELINES = {"rl": "rl", "force_baseline": "force-baseline", "visual_baseline": "visual-baseline"}


@dataclass(frozen=True)
class Preset:
    demos_per_group: int
    total_steps: int | None          # per run; None = the configuration's max_steps
    trials: int                      # evaluation trials per condition
    max_episode_steps: int | None    # None = the configuration's
    poor: tuple[int, ...] = ()       # 1-based demo numbers from poor operators
    buffer_size: int | None = None   # overrides for tiny runs
    batch_size: int | None = None
    num_epoch: int | None = None
    num_envs: int = 4


PRESETS: dict[str, Preset] = {
    # smoke: 16-step episodes, so that each environment finishes two within a rollout of 32 steps (runs reset
    # their environments at every checkpoint, here every rollout) and Fig. 6 has episodes to draw.
    "smoke": Preset(demos_per_group=1, total_steps=128, trials=4, max_episode_steps=16, buffer_size=64,
                    batch_size=32, num_epoch=1, num_envs=2),
    "quick": Preset(demos_per_group=2, total_steps=250_000, trials=100, max_episode_steps=1000),
    "paper": Preset(demos_per_group=20, total_steps=None, trials=100, max_episode_steps=None, poor=(8, 20)),
    # budget: the paper's budget (its max_steps, 5M in the paper configuration) with one demonstration per
    # group: the five runs of the paper-budget table beside Tables 2-5 (README) in about a tenth of the
    # paper preset's 43 runs. Its first demonstration is the paper preset's first, so the runs coincide.
    "budget": Preset(demos_per_group=1, total_steps=None, trials=100, max_episode_steps=None),
}


def _preset_config(config: StudyConfig, preset: Preset, distance_obs: str | None = None) -> StudyConfig:
    """The study's configuration with the preset's overrides applied to every behavior (and to
    ``default_settings``) and ``distance_obs`` unless None; with only ``default_settings``, those become
    behavior ``PipeInsertion``."""

    def apply(settings: TrainerSettings) -> TrainerSettings:
        hyper = settings.hyperparameters
        hyper = dataclasses.replace(
            hyper,
            buffer_size=preset.buffer_size or hyper.buffer_size,
            batch_size=preset.batch_size or hyper.batch_size,
            num_epoch=preset.num_epoch or hyper.num_epoch,
        )
        total = preset.total_steps or settings.max_steps
        return dataclasses.replace(settings, hyperparameters=hyper, max_steps=total,
                                   checkpoint_interval=max(1, total // max(1, settings.keep_checkpoints)))

    behaviors = {name: apply(s) for name, s in config.behaviors.items()} or {
        "PipeInsertion": apply(config.behavior())}
    defaults = None if config.default_settings is None else apply(config.default_settings)
    env = config.hapticsim
    if preset.max_episode_steps is not None:
        env = dataclasses.replace(env, max_episode_steps=preset.max_episode_steps)
    if distance_obs is not None:
        env = dataclasses.replace(env, distance_obs=distance_obs)  # validated by EnvConfig.__post_init__
    return dataclasses.replace(config, behaviors=behaviors, default_settings=defaults, hapticsim=env)


def _print_flushed(line: str) -> None:
    print(line, flush=True)


def reproduce(preset: str | Preset = "quick", out_root: str | os.PathLike[str] = "results", name: str | None = None,
              config_path: str | os.PathLike[str] = "paper", workers: int = 2, seed: int = 0,
              log: Callable[[str], None] | None = None, distance_obs: str | None = None,
              backend: str | Backend = "local", address: str | None = None,
              storage: str | os.PathLike[str] | None = None,
              cpus_per_run: int | None = None, max_retries: int = 3, progress_s: float = 10.0,
              hook: Hook | None = None) -> Path:
    """Run the study for ``preset`` (a name of :data:`PRESETS`, or a Preset with ``name`` given); returns
    ``results/<name>`` (``name`` defaults to the preset's name). ``config_path`` is a shipped
    configuration's name (``paper``, ``guided``) or a file; ``distance_obs`` ("scalar" | "lateral")
    overrides the configuration's distance layout for every run.

    ``backend``: "local" (``workers`` processes on this machine) or "ray" (tasks on the Ray cluster at
    ``address``, "auto" or "HOST:PORT"; without it a local Ray instance with ``workers * cpus_per_run``
    CPUs), or a :class:`~hapticsim.study.backends.Backend` (started and closed here). Each run uses
    ``cpus_per_run`` torch threads (and asks Ray for that many CPUs); None takes the configuration's
    ``study.num_cpus`` (1 unless set), a number overrides it and is written to ``config.yaml``; the count is
    part of each run's content hash, as it changes the run's bits (:class:`~hapticsim.il.config.StudySettings`).
    Ray runs a task again up to ``max_retries`` times when its worker or node dies. Demonstrations and runs
    are written under ``storage`` (default the results folder), which every node must see at the same path;
    progress is logged every ``progress_s`` s, through ``log`` (default: printed and flushed at once, so that
    a pipe or a log file sees each line as it happens). ``hook`` is called with each of :data:`STUDY_POINTS` as the
    study reaches it (an exception it raises stops the study there, as a Ctrl-C would).

    Re-running continues: demonstrations and finished runs (same content hash: configuration, group,
    demonstration, seed, steps) are kept and skipped, unfinished runs resume from their last checkpoint,
    evaluation is redone (seeded: same figures)."""
    if log is None:
        log = _print_flushed
    if isinstance(preset, Preset):
        if name is None:
            raise UsageError("name: required when the preset is not one of " + ", ".join(PRESETS))
        p, preset_name = preset, name
    elif preset in PRESETS:
        p, preset_name = PRESETS[preset], preset
    else:
        raise UsageError(f"preset: expected one of {', '.join(PRESETS)}, got {preset!r}")
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise UsageError(f"workers: expected an integer >= 1, got {workers!r}")
    if not progress_s > 0:
        raise UsageError(f"progress_s: expected a positive number of seconds, got {progress_s!r}")
    if cpus_per_run is not None and (isinstance(cpus_per_run, bool) or not isinstance(cpus_per_run, int)
                                     or cpus_per_run < 1):
        raise UsageError(f"cpus_per_run: expected an integer >= 1, got {cpus_per_run!r}")
    config = _preset_config(load_config(configs.resolve(config_path)), p, distance_obs)
    if cpus_per_run is not None:
        config = dataclasses.replace(config, study=dataclasses.replace(config.study, num_cpus=cpus_per_run))
    cpus = config.study.num_cpus
    runner = backend if isinstance(backend, Backend) else make_backend(backend, workers, cpus, address,
                                                                       max_retries)
    point = hook if hook is not None else (lambda name: None)
    from hapticsim.dci.collect import collect
    from hapticsim.eval.evaluate import EvalResult
    from hapticsim.eval.report import write_figures, write_tables
    from hapticsim.il.train import GROUPS

    steps = {group: config.group_settings(group).max_steps for group in (*DEMO_GROUPS, *BASELINES.values())}
    out = Path(out_root) / (name or preset_name)
    out.mkdir(parents=True, exist_ok=True)
    store = out if storage is None else Path(storage)
    store.mkdir(parents=True, exist_ok=True)
    (out / "config.yaml").write_text(dump_config(config))
    t0 = time.perf_counter()

    session = uuid.uuid4().hex
    # The backend starts (and a cluster's address is checked) before any work: a wrong --address fails in
    # seconds, not after the demonstrations.
    with runner:
        log(f"[1/4] collecting {p.demos_per_group} demonstrations per group")
        demos: dict[str, list[Path]] = {}
        for k, group in enumerate(DEMO_GROUPS):
            # the configuration's task: the 6-DOF operator records 6-DOF demonstrations for task: 6d
            demos[group] = collect(store / "demos" / group, demos=p.demos_per_group, condition=1,
                                   seed=seed + 1000 * k, poor=p.poor, progress=False, task=config.task)
            point("demonstrations")

        specs: list[RunSpec] = []
        group_of: dict[str, str] = {}
        text = dump_config(config)
        for group in DEMO_GROUPS:
            for i, demo in enumerate(demos[group], start=1):
                run = f"{group}_{i}"
                group_of[run] = group
                specs.append(RunSpec.make(run, group, text, demo, seed + i, steps[group], p.num_envs, store))
        for run, group in BASELINES.items():
            group_of[run] = group
            specs.append(RunSpec.make(run, group, text, None, seed, steps[group], p.num_envs, store))
        run_dir = {spec.name: spec.run_dir for spec in specs}
        steps_per_run = steps["force"] if len(set(steps.values())) == 1 else steps
        log(f"[2/4] training {len(specs)} runs of {steps_per_run} steps on {runner.describe()}")
        outcomes = train_all(runner, specs, session, log, progress_s, hook)
        point("trained")
        log(f"[3/4] evaluating every run over {p.trials} trials in conditions 1 and 2")
        eval_jobs, labels = [], []
        for run, group in group_of.items():
            env = dataclasses.replace(config.hapticsim, obs_mode=GROUPS[group].obs_mode).to_dict()
            for condition in (1, 2):
                eval_jobs.append((str(run_dir[run]), env, condition, p.trials, seed + 10_000, None, cpus))
                labels.append(f"evaluation of run {run} in condition {condition}")
        raw = map_jobs(runner, eval_job, eval_jobs, labels, cpus, hook)
        point("evaluated")
    results: dict[str, dict[int, EvalResult]] = {}
    deterministic: dict[str, bool] = {}
    run_of = {str(d): run for run, d in run_dir.items()}
    for job, r in zip(eval_jobs, raw, strict=True):
        run, condition = run_of[job[0]], job[2]
        deterministic[run] = r.pop("deterministic")
        results.setdefault(run, {})[condition] = EvalResult(**r)

    log("[4/4] writing tables and figures")
    write_tables(results, group_of, out)
    point("tables")
    curves = {run: run_dir[run] / "episodes.csv" for run in group_of}
    write_figures(curves, results, group_of, out)
    point("figures")
    def finite(value: float) -> float | None:  # JSON has no NaN: a mean over no successful trial is null
        return value if math.isfinite(value) else None

    summary = {
        "preset": preset_name, "seed": seed, "steps_per_run": steps_per_run, "trials": p.trials,
        "wall_time_s": round(time.perf_counter() - t0, 1), "backend": runner.name, "storage": str(store),
        "runs": {run: {"group": group_of[run], "deterministic": deterministic[run], "run_id": run_dir[run].name,
                       "node": _node_label(outcomes[run]), "retries": int(outcomes[run]["retries"]),
                       **{f"success_c{c}": results[run][c].success_rate for c in (1, 2)},
                       **{f"mean_length_c{c}": finite(results[run][c].mean_length) for c in (1, 2)}}
                 for run in group_of},
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2, sort_keys=True, allow_nan=False))
    log(f"{'run':<18} {'group':<16} {'success c1':>10} {'success c2':>10}  node")
    for run in group_of:
        r1, r2 = results[run][1].success_rate, results[run][2].success_rate
        log(f"{run:<18} {group_of[run]:<16} {r1:>10.2f} {r2:>10.2f}  {_node_label(outcomes[run])}")
    log(f"results written to {out} in {summary['wall_time_s']} s")
    return out
