"""Learning benchmark (not in CI): force group, visual group and RL baseline on condition 1.

For each group (``--groups``: by default force, visual and rl; force-baseline and visual-baseline are PPO
alone on the same observations, for "demonstrations + PPO > PPO alone"), trains ``--seeds`` agents (each
on its own demonstration for the demonstration groups) for ``--steps`` environment steps with the
configuration's hyperparameters, evaluates every agent over ``--trials`` randomised trials in condition 1
and in condition 2, and prints the success rates with their spread (mean ± standard deviation over
seeds). Every run is evaluated twice: with the configuration's action selection (ML-Agents' inference
samples the policy's Gaussian unless ``network_settings.deterministic``) and with the mean action. Last
line: one JSON object with success_force_c1, success_visual_c1, success_rl_c1 (and
success_force_baseline_c1 ... for the baselines), the same for c2, the same with ``_mean_action``,
sampled_actions (the groups evaluated with sampled actions), env_steps (per run) and distance_obs.

Goal (issue 5): the paper's ordering (force > visual > RL baseline; demonstrations + PPO > PPO alone)
and the force group above the paper's best means (81.2 % condition 1, 74.1 % condition 2) with at most
1M environment steps per run.

``--config paper`` (the default) is the paper's ML-Agents setup; ``--config
guided`` is hapticsim's guided setup (lateral distance layout; DIL initialisation and
constant BC for the force group); ``--distance-obs`` overrides the layout of either. Runtime on 2 cores,
500k steps, 3 seeds, two runs at a time: ``guided.yaml`` with all five groups about 19 min of training
and 7 min of evaluation (a visual run takes about twice as long as a force run).

``--backend ray [--address auto|HOST:PORT]`` runs the training and evaluation jobs as Ray tasks (the
study's backends, :mod:`hapticsim.study.backends`); runs live in ``--out``/runs/<name>-<content hash>/, so
running the benchmark again skips the finished runs and resumes the others.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import uuid
from pathlib import Path

import numpy as np

from hapticsim import configs
from hapticsim.il.config import dump_config, load_config
from hapticsim.study import PRESETS, Preset, _preset_config
from hapticsim.study.backends import BACKENDS, make_backend, map_jobs, train_all
from hapticsim.study.runs import RunSpec, eval_job

GROUPS = ("force", "visual", "rl", "force-baseline", "visual-baseline")
DEFAULT_GROUPS = ("force", "visual", "rl")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=1_000_000, help="environment steps per run")
    parser.add_argument("--seeds", type=int, default=3, help="runs per group")
    parser.add_argument("--trials", type=int, default=100, help="evaluation trials per condition")
    parser.add_argument("--workers", type=int, default=2,
                        help="runs at a time here: local processes or a local Ray instance's CPUs (default 2)")
    parser.add_argument("--backend", choices=BACKENDS, default="local",
                        help="local process pool (default) or Ray tasks (hapticsim.study.backends)")
    parser.add_argument("--address", default=None,
                        help="with --backend ray: the cluster, auto or HOST:PORT (default: a local Ray instance)")
    parser.add_argument("--cpus-per-run", type=int, default=None,
                        help="CPUs (torch threads) of each run (default: the configuration's study.num_cpus, 1)")
    parser.add_argument("--config", default="paper",
                        help="a shipped configuration (paper, guided) or a YAML file (default paper)")
    parser.add_argument("--out", type=Path, default=Path("results/learning"))
    parser.add_argument("--groups", nargs="+", choices=GROUPS, default=list(DEFAULT_GROUPS),
                        help="groups to train (the baselines are PPO alone on the force / visual observations)")
    parser.add_argument("--distance-obs", choices=["scalar", "lateral"], default=None,
                        help="distance layout (default: the config's; lateral is hapticsim's extension)")
    args = parser.parse_args()
    for name in ("steps", "seeds", "trials", "workers", "cpus_per_run"):
        if getattr(args, name) is not None and getattr(args, name) < 1:
            parser.error(f"--{name.replace('_', '-')} must be >= 1")
    if args.address is not None and args.backend != "ray":
        parser.error("--address needs --backend ray")
    if args.address is not None:  # before any work: a wrong address fails in seconds
        from hapticsim.errors import UsageError
        from hapticsim.study.backends import check_ray_address

        try:
            check_ray_address(args.address, name="--address")
        except UsageError as exc:
            parser.error(str(exc))

    from hapticsim.dci.collect import collect
    from hapticsim.il.train import GROUPS as TRAIN_GROUPS

    preset: Preset = dataclasses.replace(PRESETS["quick"], total_steps=args.steps, trials=args.trials)
    config = _preset_config(load_config(configs.resolve(args.config)), preset, args.distance_obs)
    if args.cpus_per_run is not None:  # part of each run's content hash, as of its bits (StudySettings)
        config = dataclasses.replace(config, study=dataclasses.replace(config.study, num_cpus=args.cpus_per_run))
    cpus = config.study.num_cpus
    text = dump_config(config)
    args.out.mkdir(parents=True, exist_ok=True)
    demos = {g: collect(args.out / "demos" / g, demos=args.seeds, condition=1, seed=1000 * k, progress=False)
             for k, g in enumerate(("force", "visual"))}
    specs = []
    groups = list(dict.fromkeys(args.groups))
    for group in groups:
        for s in range(args.seeds):
            demo = demos[group][s] if group in demos else None
            specs.append(RunSpec.make(f"{group}_{s}", group, text, demo, s, args.steps, preset.num_envs, args.out))
    with make_backend(args.backend, args.workers, cpus, args.address) as backend:
        print(f"training {len(specs)} runs of {args.steps} steps on {backend.describe()}")
        train_all(backend, specs, uuid.uuid4().hex)
        eval_jobs, labels = [], []
        for spec in specs:
            env = dataclasses.replace(config.hapticsim, obs_mode=TRAIN_GROUPS[spec.group].obs_mode).to_dict()
            # the configuration's action selection (ML-Agents: sampled) and, for comparison, the mean action
            for det in (None, True):
                for c in (1, 2):
                    eval_jobs.append((str(spec.run_dir), env, c, args.trials, 10_000, det, cpus))
                    labels.append(f"evaluation of run {spec.name} in condition {c}")
        raw = map_jobs(backend, eval_job, eval_jobs, labels, cpus)
    name_of = {str(spec.run_dir): spec.name for spec in specs}
    rates: dict[tuple[str, int, bool], list[float]] = {}
    per_run: dict[str, dict[str, float]] = {}
    sampled = set()
    for (run_dir, _, condition, _, _, det, _), r in zip(eval_jobs, raw, strict=True):
        name = name_of[run_dir]
        group = name.rsplit("_", 1)[0]
        mean_action = det is True
        if not mean_action and not r["deterministic"]:
            sampled.add(group)
        rates.setdefault((group, condition, mean_action), []).append(r["successes"] / r["trials"])
        key = f"success_c{condition}" + ("_mean_action" if mean_action else "")
        per_run.setdefault(name, {})[key] = r["successes"] / r["trials"]
    print("per run (configured actions; mean action): " + ", ".join(
        f"{name} {v['success_c1'] * 100:.0f}/{v['success_c2'] * 100:.0f} %; "
        f"{v['success_c1_mean_action'] * 100:.0f}/{v['success_c2_mean_action'] * 100:.0f} %"
        for name, v in per_run.items()))
    (args.out / "per_run.json").write_text(json.dumps(per_run, indent=1) + "\n")
    for mean_action in (False, True):
        how = "mean action" if mean_action else "actions as configured (sampled: " + (
            ", ".join(g for g in groups if g in sampled) or "none") + ")"
        print(f"{'group':<16} {'condition 1':>18} {'condition 2':>18}   ({args.seeds} seeds, {args.steps} steps "
              f"each; {how})")
        for group in groups:
            cells = [f"{np.mean(rates[(group, c, mean_action)]) * 100:6.1f} ± "
                     f"{np.std(rates[(group, c, mean_action)]) * 100:4.1f} %" for c in (1, 2)]
            print(f"{group:<16} {cells[0]:>18} {cells[1]:>18}")
    result: dict[str, object] = {}
    for mean_action in (False, True):
        result.update({f"success_{g.replace('-', '_')}_c{c}" + ("_mean_action" if mean_action else ""):
                       round(float(np.mean(rates[(g, c, mean_action)])), 4) for g in groups for c in (1, 2)})
    result["sampled_actions"] = sorted(sampled)
    result["env_steps"] = args.steps
    result["distance_obs"] = config.hapticsim.distance_obs
    print(json.dumps(result))


if __name__ == "__main__":
    main()
