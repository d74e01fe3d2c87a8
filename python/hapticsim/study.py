"""The whole study as one function (``hapticsim-train reproduce``): the paper's Sec. 5 end to end.

For a preset, ``reproduce`` (1) collects demonstrations for the force and the visual group with the
simulated expert operators (separate operators per group, as the paper's 20 + 20 human demonstrations), (2)
trains one agent per demonstration of each group (GAIL + BC + PPO, "trained the agent with each data sample
respectively") plus the RL baseline (position observations, no demonstrations) and the force and visual
baselines (same observations, PPO only), on a local process pool, (3) evaluates every run over randomised
trials in condition 1 and condition 2 (actions sampled from the policy, as ML-Agents' inference does, unless
the configuration's ``network_settings.deterministic`` is set), and (4) writes ``results/<name>/``: Tables
2-5 (CSV and Markdown), Figs. 6-9 (PNG), ``results.csv`` and ``summary.json``. Every step is seeded.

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
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hapticsim import configs
from hapticsim.il.config import StudyConfig, TrainerSettings, dump_config, load_config, load_config_text

DEMO_GROUPS = ("force", "visual")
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


def _train_job(config_text: str, group: str, demo: str | None, seed: int, out_dir: str, total_steps: int,
               num_envs: int) -> str:
    import torch

    from hapticsim.il.train import train_run

    torch.set_num_threads(1)
    config = load_config_text(config_text)
    train_run(config, group, [Path(demo)] if demo else None, seed, Path(out_dir), total_steps=total_steps,
              num_envs=num_envs, resume=True, progress=False)
    return out_dir


def _eval_job(run_dir: str, env_config: dict[str, Any], condition: int, trials: int, seed: int,
              deterministic: bool | None = None) -> dict[str, Any]:
    """One evaluation: the EvalResult's fields plus ``deterministic`` (how actions were selected: None
    follows the run's configuration, see :func:`hapticsim.eval.evaluate.load_policy`)."""
    import torch

    from hapticsim.envs.config import EnvConfig
    from hapticsim.eval.evaluate import evaluate_policy, load_policy

    torch.set_num_threads(1)
    policy = load_policy(run_dir, deterministic=deterministic)
    result = evaluate_policy(policy, EnvConfig(**env_config), condition=condition, trials=trials, seed=seed)
    return {**result.to_dict(), "deterministic": policy.deterministic}


def _run(executor: ProcessPoolExecutor | None, fn: Callable[..., Any], jobs: list[tuple[Any, ...]]) -> list[Any]:
    if executor is None:
        return [fn(*job) for job in jobs]
    return list(executor.map(fn, *zip(*jobs, strict=True)))


def reproduce(preset: str = "quick", out_root: str | os.PathLike[str] = "results", name: str | None = None,
              config_path: str | os.PathLike[str] = "paper", workers: int = 2, seed: int = 0,
              log: Callable[[str], None] = print, distance_obs: str | None = None) -> Path:
    """Run the study for ``preset``; returns ``results/<name>`` (``name`` defaults to the preset's name).
    ``config_path`` is a shipped configuration's name (``paper``, ``guided``) or a file; ``distance_obs``
    ("scalar" | "lateral") overrides the configuration's distance layout for every run.

    Re-running continues: finished demonstrations and training runs are kept (runs resume from their
    last checkpoint), evaluation is redone."""
    if preset not in PRESETS:
        raise ValueError(f"preset: expected one of {', '.join(PRESETS)}, got {preset!r}")
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers: expected an integer >= 1, got {workers!r}")
    from hapticsim.dci.collect import collect
    from hapticsim.eval.evaluate import EvalResult
    from hapticsim.eval.report import write_figures, write_tables

    p = PRESETS[preset]
    config = _preset_config(load_config(configs.resolve(config_path)), p, distance_obs)
    steps = {group: config.group_settings(group).max_steps for group in (*DEMO_GROUPS, *BASELINES.values())}
    out = Path(out_root) / (name or preset)
    out.mkdir(parents=True, exist_ok=True)
    (out / "config.yaml").write_text(dump_config(config))
    t0 = time.perf_counter()

    log(f"[1/4] collecting {p.demos_per_group} demonstrations per group")
    demos: dict[str, list[Path]] = {}
    for k, group in enumerate(DEMO_GROUPS):
        demos[group] = collect(out / "demos" / group, demos=p.demos_per_group, condition=1,
                               seed=seed + 1000 * k, poor=p.poor, progress=False)

    jobs: list[tuple[Any, ...]] = []
    group_of: dict[str, str] = {}
    text = dump_config(config)
    for group in DEMO_GROUPS:
        for i, demo in enumerate(demos[group], start=1):
            run = f"{group}_{i}"
            group_of[run] = group
            jobs.append((text, group, str(demo), seed + i, str(out / "runs" / run), steps[group], p.num_envs))
    for run, group in BASELINES.items():
        group_of[run] = group
        jobs.append((text, group, None, seed, str(out / "runs" / run), steps[group], p.num_envs))
    steps_per_run = steps["force"] if len(set(steps.values())) == 1 else steps
    log(f"[2/4] training {len(jobs)} runs of {steps_per_run} steps on {workers} worker(s)")
    executor = ProcessPoolExecutor(max_workers=workers) if workers > 1 else None
    try:
        _run(executor, _train_job, jobs)
        log(f"[3/4] evaluating every run over {p.trials} trials in conditions 1 and 2")
        from hapticsim.il.train import GROUPS

        eval_jobs = []
        for run, group in group_of.items():
            env = dataclasses.replace(config.hapticsim, obs_mode=GROUPS[group].obs_mode).to_dict()
            for condition in (1, 2):
                eval_jobs.append((str(out / "runs" / run), env, condition, p.trials, seed + 10_000))
        raw = _run(executor, _eval_job, eval_jobs)
    finally:
        if executor is not None:
            executor.shutdown()
    results: dict[str, dict[int, EvalResult]] = {}
    deterministic: dict[str, bool] = {}
    for (run_dir, _, condition, _, _), r in zip(eval_jobs, raw, strict=True):
        deterministic[Path(run_dir).name] = r.pop("deterministic")
        results.setdefault(Path(run_dir).name, {})[condition] = EvalResult(**r)

    log("[4/4] writing tables and figures")
    write_tables(results, group_of, out)
    curves = {run: out / "runs" / run / "episodes.csv" for run in group_of}
    write_figures(curves, results, group_of, out)
    def finite(value: float) -> float | None:  # JSON has no NaN: a mean over no successful trial is null
        return value if math.isfinite(value) else None

    summary = {
        "preset": preset, "seed": seed, "steps_per_run": steps_per_run, "trials": p.trials,
        "wall_time_s": round(time.perf_counter() - t0, 1),
        "runs": {run: {"group": group_of[run], "deterministic": deterministic[run],
                       **{f"success_c{c}": results[run][c].success_rate for c in (1, 2)},
                       **{f"mean_length_c{c}": finite(results[run][c].mean_length) for c in (1, 2)}}
                 for run in group_of},
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2, sort_keys=True, allow_nan=False))
    log(f"{'run':<18} {'group':<16} {'success c1':>10} {'success c2':>10}")
    for run in group_of:
        r1, r2 = results[run][1].success_rate, results[run][2].success_rate
        log(f"{run:<18} {group_of[run]:<16} {r1:>10.2f} {r2:>10.2f}")
    log(f"results written to {out} in {summary['wall_time_s']} s")
    return out
