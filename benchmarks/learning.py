"""Learning benchmark (not in CI): force group, visual group and RL baseline on condition 1.

For each group, trains ``--seeds`` agents (each on its own demonstration for the demonstration groups)
for ``--steps`` environment steps with the configuration's hyperparameters, evaluates every agent over
``--trials`` randomised trials in condition 1 and in condition 2, and prints the success rates with their
spread (mean ± standard deviation over seeds). Last line: one JSON object with success_force_c1,
success_visual_c1, success_rl_c1, the same for c2, and env_steps (per run).

Goal (issue 5): the paper's ordering (force > visual > RL baseline; demonstrations + PPO > PPO alone)
and the force group above the paper's best means (81.2 % condition 1, 74.1 % condition 2) with at most
1M environment steps per run.

``--config configs/paper.yaml`` (the default) is the paper's ML-Agents setup; ``--config
configs/guided.yaml`` is hapticsim's guided setup (lateral distance layout, DIL initialisation, constant
BC); ``--distance-obs`` overrides the layout of either. Runtime on 2 cores: about 4 min per 500k-step
force or RL run and twice that for a visual run, two runs at a time, plus the evaluation.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from hapticsim.il.config import dump_config, load_config
from hapticsim.study import PRESETS, Preset, _eval_job, _preset_config, _run, _train_job

GROUPS = ("force", "visual", "rl")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=1_000_000, help="environment steps per run")
    parser.add_argument("--seeds", type=int, default=3, help="runs per group")
    parser.add_argument("--trials", type=int, default=100, help="evaluation trials per condition")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--config", type=Path, default=Path("configs/paper.yaml"))
    parser.add_argument("--out", type=Path, default=Path("results/learning"))
    parser.add_argument("--distance-obs", choices=["scalar", "lateral"], default=None,
                        help="distance layout (default: the config's; lateral is hapticsim's extension)")
    args = parser.parse_args()
    for name in ("steps", "seeds", "trials", "workers"):
        if getattr(args, name) < 1:
            parser.error(f"--{name} must be >= 1")

    from hapticsim.dci.collect import collect
    from hapticsim.il.train import GROUPS as TRAIN_GROUPS

    preset: Preset = dataclasses.replace(PRESETS["quick"], total_steps=args.steps, trials=args.trials)
    config = _preset_config(load_config(args.config), preset, args.distance_obs)
    text = dump_config(config)
    args.out.mkdir(parents=True, exist_ok=True)
    demos = {g: collect(args.out / "demos" / g, demos=args.seeds, condition=1, seed=1000 * k, progress=False)
             for k, g in enumerate(("force", "visual"))}
    jobs, runs = [], []
    for group in GROUPS:
        for s in range(args.seeds):
            run = args.out / "runs" / f"{group}_{s}"
            demo = str(demos[group][s]) if group in demos else None
            jobs.append((text, group, demo, s, str(run), args.steps, preset.num_envs))
            runs.append((group, run))
    executor = ProcessPoolExecutor(max_workers=args.workers) if args.workers > 1 else None
    try:
        _run(executor, _train_job, jobs)
        eval_jobs = []
        for group, run in runs:
            env = dataclasses.replace(config.hapticsim, obs_mode=TRAIN_GROUPS[group].obs_mode).to_dict()
            eval_jobs += [(str(run), env, c, args.trials, 10_000) for c in (1, 2)]
        raw = _run(executor, _eval_job, eval_jobs)
    finally:
        if executor is not None:
            executor.shutdown()
    rates: dict[tuple[str, int], list[float]] = {}
    per_run: dict[str, dict[str, float]] = {}
    for (run_dir, _, condition, _, _), r in zip(eval_jobs, raw, strict=True):
        group = Path(run_dir).name.rsplit("_", 1)[0]
        rates.setdefault((group, condition), []).append(r["successes"] / r["trials"])
        per_run.setdefault(Path(run_dir).name, {})[f"success_c{condition}"] = r["successes"] / r["trials"]
    print("per run: " + ", ".join(f"{name} {v['success_c1'] * 100:.0f}/{v['success_c2'] * 100:.0f} %"
                                  for name, v in per_run.items()))
    (args.out / "per_run.json").write_text(json.dumps(per_run, indent=1) + "\n")
    print(f"{'group':<8} {'condition 1':>18} {'condition 2':>18}   ({args.seeds} seeds, {args.steps} steps each)")
    for group in GROUPS:
        cells = [f"{np.mean(rates[(group, c)]) * 100:6.1f} ± {np.std(rates[(group, c)]) * 100:4.1f} %" for c in (1, 2)]
        print(f"{group:<8} {cells[0]:>18} {cells[1]:>18}")
    result = {f"success_{g}_c{c}": round(float(np.mean(rates[(g, c)])), 4) for g in GROUPS for c in (1, 2)}
    result["env_steps"] = args.steps
    result["distance_obs"] = config.hapticsim.distance_obs
    print(json.dumps(result))


if __name__ == "__main__":
    main()
