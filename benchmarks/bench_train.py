"""Training benchmark (issue 15): env steps/s of the guided learner, its fixed cost, the force baseline and
stable-baselines3's own PPO on the same environment and network.

Runs, each through the public API in a fresh Python process (so both budgets include the same start-up:
imports, first-call warm-up) on ``--threads`` torch threads (default 1: one core) and one environment
thread:

* the **guided force group** (``hapticsim.il.train.train_run``, group ``force``, ``--config``, default
  the shipped ``guided`` configuration: GAIL + BC + PPO with its 1000 BC pretraining updates) on one demonstration
  collected with the simulated expert (``hapticsim.dci.collect``), ``--envs`` environments (default 4), at
  two budgets (``--steps``, default 40,960 and 81,920). The marginal rate ``(n2 - n1) / (t2 - t1)`` is
  ``guided_force_steps_per_s``; the fixed cost ``t1 - n1 / rate`` (start-up, the BC pretraining, the final
  checkpoint) is ``guided_force_fixed_s``; ``guided_force_pretrain_s`` is the pretraining alone (timed
  around ``GuidedPPO.pretrain_bc``);
* the **force baseline** (group ``force-baseline``: PPO alone through the same trainer), same budgets;
* **SB3's plain PPO** (``stable_baselines3.PPO``, its own collection and update) on the same environment
  (the configuration's ``hapticsim`` section, force observations, the same number of environments,
  ``VecNormalize`` as the trainer's), the same network (separate actor and critic MLPs of the
  configuration's hidden_units x num_layers, SiLU) and the same PPO hyperparameters (n_steps = buffer_size
  / envs, batch_size, num_epoch, learning rate), same budgets.

``speedup_vs_before`` is ``guided_force_steps_per_s`` over the rate measured when issue 15 was filed
(2,400 steps/s marginal, 24 s fixed, the same run on this 2-core machine); ``speedup_fixed_vs_before``
the fixed cost's ratio, ``speedup_run_500k_vs_before`` a whole 500k-step run's, ``guided_vs_sb3_cost``
the guided learner's cost per step relative to SB3's PPO (issue goal: <= 1.5; ``guided_vs_sb3_cost_cpu``
the same from CPU time). The ``*_cpu`` speedups compare the CPU figures with the same state's CPU
figures (2,608 steps per CPU second, 30.4 CPU s fixed: the README's issue-15 table). ``load_average`` is the
machine's 1-minute load when the benchmark ends: figures taken on a loaded machine are slower. The
``*_cpu_s`` figures are the same from the run's CPU time (one torch and one environment thread, so about
one core's time), much less sensitive to other load than the wall-clock ones.

Last line: one JSON object. ``--quick``: a smoke run (short budgets, 20 pretraining updates).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

BEFORE_GUIDED_STEPS_PER_S = 2400.0  # issue 15, measured on this 2-core machine before the speed-up
BEFORE_GUIDED_FIXED_S = 24.0
BEFORE_GUIDED_STEPS_PER_CPU_S = 2608.0  # the same state from CPU time (README, issue 15's first part, "before")
BEFORE_GUIDED_FIXED_CPU_S = 30.4


Clock = tuple[float, float]  # (wall seconds, CPU seconds of this process)


def _now() -> Clock:
    return time.perf_counter(), time.process_time()


def _since(start: Clock) -> Clock:
    wall, cpu = _now()
    return wall - start[0], cpu - start[1]


def _marginal(times: dict[int, Clock], which: int = 0) -> tuple[float, float]:
    """(marginal steps/s, fixed seconds) from the wall (``which=0``) or CPU (1) times of two budgets; NaN for
    both when the larger budget did not take longer (the machine's load changed between the runs)."""
    (n1, c1), (n2, c2) = sorted(times.items())
    t1, t2 = c1[which], c2[which]
    if t2 <= t1:
        return float("nan"), float("nan")
    rate = (n2 - n1) / (t2 - t1)
    return rate, t1 - n1 / rate


def _round(x: float, digits: int | None = None) -> float | int | None:
    """``round(x, digits)``, None (JSON null) for NaN."""
    return None if x != x else round(x, digits)


def _child_cpu_s() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _run_fresh(job: dict[str, Any]) -> tuple[Clock, dict[str, Any]]:
    """One measured run in a fresh Python process (so each includes the same start-up: imports, first-call
    warm-up), timed from outside: (wall, CPU of the child), and what the child reports."""
    t0, c0 = time.perf_counter(), _child_cpu_s()
    done = subprocess.run([sys.executable, __file__, "--worker", json.dumps(job)], check=True,
                          stdout=subprocess.PIPE, text=True)
    clock = (time.perf_counter() - t0, _child_cpu_s() - c0)
    return clock, json.loads(done.stdout.strip().splitlines()[-1])


def _worker(job: dict[str, Any]) -> None:
    """The child of :func:`_run_fresh`: one train_run or one SB3 PPO run; prints one JSON line."""
    import torch

    from hapticsim.il.config import load_config

    threads = int(job["threads"])
    torch.set_num_threads(threads)
    config = load_config(Path(job["config"]))
    if job["quick"]:
        config = dataclasses.replace(config, guidance=dataclasses.replace(config.guidance, bc_pretrain_updates=20))
    report: dict[str, Any] = {}
    if job["kind"] == "sb3":
        _sb3_ppo(config, int(job["steps"]), int(job["envs"]))
    else:
        report = _train_run(config, job["group"], None if job["demo"] is None else Path(job["demo"]),
                            int(job["steps"]), int(job["envs"]), Path(job["out"]), threads)
    print(json.dumps(report))


def _train_run(config: Any, group: str, demo: Path | None, steps: int, envs: int, out: Path,
               threads: int) -> dict[str, Any]:
    from hapticsim.il.train import train_run
    from hapticsim.il.trainer import GuidedPPO

    original: Callable[..., dict[str, float]] = GuidedPPO.pretrain_bc
    pretrain: dict[str, Any] = {}

    def timed(self: GuidedPPO, updates: int) -> dict[str, float]:
        t0 = _now()
        try:
            return original(self, updates)
        finally:
            pretrain["pretrain_s"], pretrain["pretrain_cpu_s"] = _since(t0)

    GuidedPPO.pretrain_bc = timed  # type: ignore[method-assign]
    try:
        train_run(config, group, [demo] if demo is not None else None, seed=0, out_dir=out, total_steps=steps,
                  num_envs=envs, progress=False, torch_threads=threads)
    finally:
        GuidedPPO.pretrain_bc = original  # type: ignore[method-assign]
    return pretrain


def _sb3_ppo(config: Any, steps: int, envs: int) -> None:
    from stable_baselines3 import PPO
    from stable_baselines3.common.logger import Logger
    from stable_baselines3.common.vec_env import VecNormalize
    from torch import nn

    from hapticsim.envs.vec_env import PipeInsertionVecEnv

    settings = config.group_settings("force-baseline")
    hp, net = settings.hyperparameters, settings.network_settings
    env_config = dataclasses.replace(config.hapticsim, obs_mode="force")
    vec: Any = PipeInsertionVecEnv(envs, config=env_config)
    if net.normalize:
        vec = VecNormalize(vec, norm_obs=True, norm_reward=False, clip_obs=5.0)
    arch = [net.hidden_units] * net.num_layers
    model = PPO("MlpPolicy", vec, n_steps=max(1, hp.buffer_size // envs), batch_size=hp.batch_size,
                n_epochs=hp.num_epoch, learning_rate=hp.learning_rate, gae_lambda=hp.lambd, ent_coef=hp.beta,
                clip_range=hp.epsilon, policy_kwargs={"net_arch": {"pi": arch, "vf": arch}, "activation_fn": nn.SiLU},
                seed=0, device="cpu", verbose=0)
    model.set_logger(Logger(None, []))  # no output (SB3's default logger would create a $TMPDIR/SB3-* folder)
    model.learn(total_timesteps=steps)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default="guided",
                        help="a shipped configuration (paper, guided) or a YAML file (default guided)")
    parser.add_argument("--steps", type=int, nargs=2, default=None, metavar=("N1", "N2"),
                        help="the two budgets (env steps; default 40960 81920, --quick 4096 8192)")
    parser.add_argument("--envs", type=int, default=4, help="environments per run")
    parser.add_argument("--threads", type=int, default=1, help="torch threads (default 1: one core)")
    parser.add_argument("--quick", action="store_true", help="smoke run: short budgets, 20 pretraining updates")
    parser.add_argument("--skip", nargs="*", default=[], choices=["guided", "baseline", "sb3"],
                        help="runs to leave out (their figures are null)")
    parser.add_argument("--worker", help=argparse.SUPPRESS)  # internal: one run in a fresh process
    args = parser.parse_args()
    if args.worker is not None:
        _worker(json.loads(args.worker))
        return
    steps = args.steps or ([4096, 8192] if args.quick else [40960, 81920])
    if len(set(steps)) != 2 or min(steps) < 1 or args.envs < 1 or args.threads < 1:
        parser.error("--steps needs two different positive budgets; --envs and --threads must be >= 1")

    from hapticsim import configs
    from hapticsim.dci.collect import collect
    from hapticsim.il.config import load_config

    config = load_config(configs.resolve(args.config))
    if args.quick:
        config = dataclasses.replace(config, guidance=dataclasses.replace(config.guidance, bc_pretrain_updates=20))
    pretrain = config.guidance.pretrain_updates("force")
    print(f"{args.config}: {args.envs} envs, {args.threads} torch thread(s), budgets {steps[0]} and {steps[1]} "
          f"steps, {pretrain} BC pretraining updates (force group)")
    result: dict[str, Any] = {}
    with tempfile.TemporaryDirectory(prefix="bench_train_") as tmp:
        root = Path(tmp)
        t0 = time.perf_counter()
        demo = collect(root / "demos", demos=1, condition=1, seed=0, progress=False)[0]
        print(f"demonstration collected in {time.perf_counter() - t0:.1f} s")
        rows: list[tuple[str, dict[int, Clock]]] = []
        base = {"config": str(configs.resolve(args.config)), "threads": args.threads, "quick": bool(args.quick),
                "envs": args.envs}

        def fresh(kind: str, group: str | None, n: int) -> tuple[Clock, dict[str, Any]]:
            return _run_fresh({**base, "kind": kind, "group": group, "steps": n, "out": str(root / f"{group}_{n}"),
                               "demo": str(demo) if group == "force" else None})

        if "guided" not in args.skip:
            runs = {n: fresh("train", "force", n) for n in steps}
            times = {n: clock for n, (clock, _) in runs.items()}
            rows.append(("guided force group", times))
            rate, fixed = _marginal(times)
            cpu_rate, cpu_fixed = _marginal(times, 1)
            pre = [r for _, r in runs.values() if "pretrain_s" in r]
            result.update(guided_force_steps_per_s=_round(rate), guided_force_fixed_s=_round(fixed, 2),
                          guided_force_pretrain_s=round(min(r["pretrain_s"] for r in pre), 2) if pre else 0.0,
                          guided_force_steps_per_cpu_s=_round(cpu_rate), guided_force_fixed_cpu_s=_round(cpu_fixed, 2),
                          guided_force_pretrain_cpu_s=round(min(r["pretrain_cpu_s"] for r in pre), 2) if pre else 0.0)
        if "baseline" not in args.skip:
            times = {n: fresh("train", "force-baseline", n)[0] for n in steps}
            rows.append(("force baseline", times))
            result["force_baseline_steps_per_s"] = _round(_marginal(times)[0])
            result["force_baseline_steps_per_cpu_s"] = _round(_marginal(times, 1)[0])
        if "sb3" not in args.skip:
            times = {n: fresh("sb3", None, n)[0] for n in steps}
            rows.append(("SB3 plain PPO", times))
            result["sb3_plain_ppo_steps_per_s"] = _round(_marginal(times)[0])
            result["sb3_plain_ppo_steps_per_cpu_s"] = _round(_marginal(times, 1)[0])
    print(f"{'run (wall; CPU)':<20} {f'{steps[0]} steps':>16} {f'{steps[1]} steps':>16} {'marginal steps/s':>18} "
          f"{'fixed s':>12}")
    for name, times in rows:
        (rate, fixed), (cpu_rate, cpu_fixed) = _marginal(times), _marginal(times, 1)
        cells = [f"{times[n][0]:.1f}; {times[n][1]:.1f} s" for n in steps]
        print(f"{name:<20} {cells[0]:>16} {cells[1]:>16} {f'{rate:.0f}; {cpu_rate:.0f}':>18} "
              f"{f'{fixed:.1f}; {cpu_fixed:.1f}':>12}")
    if "guided_force_steps_per_s" in result:
        run = 500_000

        def ratio(num: float | None, den: float | None) -> float | None:
            return None if num is None or den is None or den <= 0 else round(num / den, 2)

        def run_cost(fixed: float | None, rate: float | None) -> float | None:
            return None if fixed is None or rate is None or rate <= 0 else max(fixed, 1e-3) + run / rate

        for suffix, key, before_rate, before_fixed in (
                ("", "", BEFORE_GUIDED_STEPS_PER_S, BEFORE_GUIDED_FIXED_S),
                ("_cpu", "_cpu", BEFORE_GUIDED_STEPS_PER_CPU_S, BEFORE_GUIDED_FIXED_CPU_S)):
            rate, fixed = result[f"guided_force_steps_per{key}_s"], result[f"guided_force_fixed{key}_s"]
            result[f"speedup_vs_before{suffix}"] = ratio(rate, before_rate)
            result[f"speedup_fixed_vs_before{suffix}"] = ratio(before_fixed,
                                                               None if fixed is None else max(fixed, 1e-3))
            result[f"speedup_run_500k_vs_before{suffix}"] = ratio(before_fixed + run / before_rate,
                                                                  run_cost(fixed, rate))
            if "sb3_plain_ppo_steps_per_s" in result:
                result[f"guided_vs_sb3_cost{suffix}"] = ratio(result[f"sb3_plain_ppo_steps_per{key}_s"], rate)
        if any(result.get(k) is None for k in ("guided_force_steps_per_s", "guided_force_steps_per_cpu_s")):
            print("note: a larger budget did not take longer than the smaller one (the load changed between the "
                  "runs): its marginal figures are null; run the benchmark again")
        print(f"pretraining ({pretrain} BC updates): {result['guided_force_pretrain_s']:.1f} s wall, "
              f"{result['guided_force_pretrain_cpu_s']:.1f} s CPU")
    for key in ("guided_force_steps_per_s", "guided_force_fixed_s", "force_baseline_steps_per_s",
                "sb3_plain_ppo_steps_per_s"):
        result.setdefault(key, None)
    result.update(envs=args.envs, torch_threads=args.threads, steps=steps, quick=bool(args.quick),
                  load_average=round(os.getloadavg()[0], 2))
    print(json.dumps(result))


if __name__ == "__main__":
    main()
