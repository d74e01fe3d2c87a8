"""Study benchmark (issue 14): a reduced study on the local pool and on Ray, with 1 and 2 workers.

The study is the smoke preset (1 demonstration per group: 5 runs, 16-step episodes, tiny PPO buffers) with
``--steps`` steps per run (default 8192), evaluation included; demonstrations are collected once and copied
into each study's storage, so every study trains and evaluates all its runs from scratch. Measured: the
local pool with 2 workers, a local Ray instance with 2 CPUs (the same study, Ray already started: its
start-up is ``ray_start_s``), and a local Ray instance with 1 CPU. Then, on that 1-CPU instance, one force run
with the paper preset's settings (the paper configuration: 10,000-step episodes, buffer 2048, GAIL + BC) for
``--paper-steps`` steps (default 40,960) as one Ray task: ``paper_run_steps_per_s`` (steps over the task's
training wall time, start-up and demonstration loading included), the figure the README's cluster wall
times are computed from.

Last line, one JSON object: ``wall_s_local_pool``, ``wall_s_ray`` (2 workers each), ``wall_s_ray_1_worker``,
``ray_overhead_fraction`` (wall_s_ray / wall_s_local_pool - 1; goal <= 0.10), ``scaling_2_vs_1_workers``
(wall_s_ray_1_worker / wall_s_ray; goal >= 1.8, which needs two free cores), ``per_run_steps_per_s`` (the
mean over the 2-worker Ray study's runs of steps / training wall time, two runs sharing the machine),
``per_run_steps_per_s_1_worker``, ``per_run_steps_per_s_local_pool``, ``paper_run_steps_per_s``, the same
per CPU second of the run's process (``per_run_steps_per_cpu_s``, ``paper_run_steps_per_cpu_s``: much
less sensitive to other load), ``ray_start_s``, ``steps_per_run``, ``runs``, ``cpus`` (os.cpu_count) and
``load_1min_start`` / ``load_1min_end`` (the machine's load average: figures are only comparable on an
otherwise idle machine).

What explains the per-run rates of the three studies (issue 14's scaling anomaly): ``scaling_ceiling`` (R runs
on 2 workers take ceil(R / 2) rounds: R / ceil(R / 2)), each run's CPU seconds (``per_run_cpu_s``,
``per_run_cpu_s_1_worker``, ``per_run_cpu_s_local_pool``: the same work on every backend, so a difference is
overhead inside the run's process) and steps per CPU second (``..._per_cpu_s_1_worker``, ``..._local_pool``),
the CPU seconds of the driver, the worker processes and Ray's own processes while each study ran
(``cpu_s_local_pool``, ``cpu_s_ray``, ``cpu_s_ray_1_worker``), the processes that ran the runs
(``worker_processes``), their torch threads (``torch_threads_per_run``) and niceness (``worker_niceness``:
the Ray instances here run their workers at 0 like the local pool, :data:`LOCAL_RAY_SYSTEM_CONFIG`).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import logging
import math
import os
import shutil
import tempfile
import time
import uuid
from pathlib import Path
from typing import Any

from hapticsim import configs
from hapticsim.il.config import dump_config, load_config
from hapticsim.study import PRESETS, _preset_config, reproduce
from hapticsim.study.backends import LOCAL_RAY_SYSTEM_CONFIG, RayBackend, train_all
from hapticsim.study.runs import RunSpec

_TICK = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100


def _tree_cpu() -> dict[str, float]:
    """CPU seconds so far of this process and its descendants (Linux /proc; {} elsewhere), by role: ``driver``
    (this process), ``workers`` (the local pool's processes, Ray's worker processes) and ``ray`` (Ray's own
    processes: raylet, GCS, agents, log monitor). A process's time includes its waited-for children's, so a
    pool worker that exited counts in the driver's (it is the pool's parent)."""
    stats: dict[int, tuple[int, float, str]] = {}
    for entry in Path("/proc").iterdir() if Path("/proc/self/stat").exists() else ():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
            cmdline = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2:].split()
        stats[int(entry.name)] = (int(fields[1]), sum(int(f) for f in fields[11:15]) / _TICK, cmdline)
    me = os.getpid()
    roles: dict[str, float] = {"driver": 0.0, "workers": 0.0, "ray": 0.0}
    for pid, (_, cpu, cmdline) in stats.items():
        ancestor = pid
        while ancestor in stats and ancestor != me:
            ancestor = stats[ancestor][0]
        if ancestor != me:
            continue
        if pid == me:
            roles["driver"] += cpu
        elif "default_worker.py" in cmdline or cmdline.startswith("ray::") or "/ray/" not in cmdline:
            roles["workers"] += cpu  # Ray's workers name themselves ray::<task>; the pool's are forks of this one
        else:
            roles["ray"] += cpu  # raylet, gcs_server, agents, log monitor: programs inside the ray package
    return roles


def _study(root: Path, demos: Path, preset: Any, backend: str, workers: int) -> dict[str, Any]:
    """One study in a fresh storage folder: wall time, its runs' steps per second of wall and of CPU time
    (each run's own process), and the CPU seconds of the driver, of the worker processes (training and
    evaluation) and of Ray's own processes while it ran."""
    shutil.copytree(demos, root / "demos")
    cpu0 = _tree_cpu()
    t0 = time.perf_counter()
    out = reproduce(preset, out_root=root, name="study", backend=backend, workers=workers, storage=root,
                    log=lambda line: None, progress_s=5.0)
    wall = time.perf_counter() - t0
    cpu1 = _tree_cpu()
    summary = json.loads((out / "summary.json").read_text())
    rates, cpu_rates, run_cpu, run_wall, threads = [], [], [], [], []
    pids: set[int] = set()
    nice: set[int | None] = set()
    for fields in summary["runs"].values():
        done = json.loads((root / "runs" / fields["run_id"] / "done.json").read_text())
        rates.append(float(done["steps_per_s"]))
        cpu_rates.append(float(done["steps_per_cpu_s"]))
        run_cpu.append(float(done["cpu_s"]))
        run_wall.append(float(done["wall_s"]))
        threads.append(int(done.get("torch_threads", 0)))
        pids.add(int(done["pid"]))
        nice.add(done.get("niceness"))
    return {"wall": wall, "rates": rates, "cpu_rates": cpu_rates, "run_cpu_s": run_cpu, "run_wall_s": run_wall,
            "torch_threads": sorted(set(threads)), "processes": len(pids), "niceness": sorted(nice, key=str),
            "cpu_s": {role: round(cpu1.get(role, 0.0) - cpu0.get(role, 0.0), 2) for role in cpu1}}


def _mean(values: list[float]) -> float:
    return round(sum(values) / len(values), 1) if values else float("nan")


def _paper_run(root: Path, demos: Path, steps: int) -> tuple[float, float]:
    """Steps per second of one force run with the paper preset's settings, as a task on the Ray backend."""
    config = _preset_config(load_config(configs.resolve("paper")), PRESETS["paper"])
    demo = sorted((demos / "force").glob("*.hsdemo"))[0]
    spec = RunSpec.make("force_1", "force", dump_config(config), demo, 1, steps, PRESETS["paper"].num_envs, root)
    with RayBackend() as backend:
        done = train_all(backend, [spec], uuid.uuid4().hex, log=lambda line: None)["force_1"]
    print(f"paper settings, one run of {steps} steps: {done['steps_per_s']} steps/s, "
          f"{done['steps_per_cpu_s']} steps per CPU second", flush=True)
    return float(done["steps_per_s"]), float(done["steps_per_cpu_s"])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=8192, help="environment steps per run (default 8192)")
    parser.add_argument("--demos-per-group", type=int, default=1,
                        help="demonstrations (so runs) per group (default 1: 5 runs). With R runs on 2 workers the "
                             "scaling cannot exceed R / ceil(R / 2): 1.67 for 5 runs, 1.86 for 13 (5 per group)")
    parser.add_argument("--paper-steps", type=int, default=40_960,
                        help="steps of the run with the paper's settings (default 40,960; 0: skip it)")
    parser.add_argument("--out", type=Path, default=None, help="working folder (default: a temporary one)")
    args = parser.parse_args()
    if args.steps < 64:
        parser.error("--steps must be >= 64 (one rollout)")
    if args.demos_per_group < 1:
        parser.error("--demos-per-group must be >= 1")
    import ray

    from hapticsim.dci.collect import collect

    load = os.getloadavg()[0]
    preset = dataclasses.replace(PRESETS["smoke"], total_steps=args.steps, demos_per_group=args.demos_per_group)
    work = Path(tempfile.mkdtemp(prefix="bench_study-")) if args.out is None else args.out
    work.mkdir(parents=True, exist_ok=True)
    demos = work / "demos"
    for k, group in enumerate(("force", "visual")):
        collect(demos / group, demos=preset.demos_per_group, condition=1, seed=1000 * k, progress=False)

    # The driver's first-call costs (matplotlib, the evaluation and report modules) out of the first study's time.
    import matplotlib.pyplot  # noqa: F401

    import hapticsim.eval.evaluate  # noqa: F401
    import hapticsim.eval.report  # noqa: F401

    local = _study(work / "local-2", demos, preset, "local", 2)
    print(f"local pool, 2 workers: {local['wall']:.1f} s", flush=True)

    t0 = time.perf_counter()
    ray.init(address="local", num_cpus=2, include_dashboard=False, logging_level=logging.WARNING,
             _system_config=LOCAL_RAY_SYSTEM_CONFIG)
    ray_start = time.perf_counter() - t0
    try:
        ray2 = _study(work / "ray-2", demos, preset, "ray", 2)
    finally:
        ray.shutdown()
    print(f"Ray, 2 CPUs: {ray2['wall']:.1f} s (start-up {ray_start:.1f} s)", flush=True)
    ray.init(address="local", num_cpus=1, include_dashboard=False, logging_level=logging.WARNING,
             _system_config=LOCAL_RAY_SYSTEM_CONFIG)
    try:
        ray1 = _study(work / "ray-1", demos, preset, "ray", 1)
        print(f"Ray, 1 CPU: {ray1['wall']:.1f} s", flush=True)
        paper = _paper_run(work / "paper", demos, args.paper_steps) if args.paper_steps > 0 else (None, None)
    finally:
        ray.shutdown()
    if args.out is None:
        shutil.rmtree(work, ignore_errors=True)
    for label, study in (("local pool, 2 workers", local), ("Ray, 2 CPUs", ray2), ("Ray, 1 CPU", ray1)):
        busy = sum(study["run_cpu_s"]) / max(1e-9, sum(study["run_wall_s"]))
        print(f"{label}: per run {_mean(study['run_wall_s'])} s wall, {_mean(study['run_cpu_s'])} CPU s "
              f"(CPU / wall {busy:.2f}); CPU s while it ran: {study['cpu_s']}; torch threads per run "
              f"{study['torch_threads']}, niceness {study['niceness']}; {study['processes']} worker process(es) "
              "ran the runs", flush=True)
    print(json.dumps({
        "wall_s_local_pool": round(local["wall"], 2), "wall_s_ray": round(ray2["wall"], 2),
        "wall_s_ray_1_worker": round(ray1["wall"], 2),
        "ray_overhead_fraction": round(ray2["wall"] / local["wall"] - 1.0, 3),
        "scaling_2_vs_1_workers": round(ray1["wall"] / ray2["wall"], 3),
        "scaling_ceiling": round(len(ray2["rates"]) / math.ceil(len(ray2["rates"]) / 2), 3),
        "per_run_steps_per_s": _mean(ray2["rates"]),
        "per_run_steps_per_s_1_worker": _mean(ray1["rates"]),
        "per_run_steps_per_s_local_pool": _mean(local["rates"]),
        "per_run_steps_per_cpu_s": _mean(ray2["cpu_rates"]),
        "per_run_steps_per_cpu_s_1_worker": _mean(ray1["cpu_rates"]),
        "per_run_steps_per_cpu_s_local_pool": _mean(local["cpu_rates"]),
        "per_run_cpu_s": _mean(ray2["run_cpu_s"]), "per_run_cpu_s_1_worker": _mean(ray1["run_cpu_s"]),
        "per_run_cpu_s_local_pool": _mean(local["run_cpu_s"]),
        "cpu_s_ray": ray2["cpu_s"], "cpu_s_ray_1_worker": ray1["cpu_s"], "cpu_s_local_pool": local["cpu_s"],
        "worker_processes": {"local_pool": local["processes"], "ray": ray2["processes"],
                             "ray_1_worker": ray1["processes"]},
        "worker_niceness": {"local_pool": local["niceness"], "ray": ray2["niceness"], "ray_1_worker": ray1["niceness"]},
        "torch_threads_per_run": sorted(set(local["torch_threads"] + ray2["torch_threads"] + ray1["torch_threads"])),
        "paper_run_steps_per_s": paper[0], "paper_run_steps_per_cpu_s": paper[1], "paper_run_steps": args.paper_steps,
        "ray_start_s": round(ray_start, 2), "steps_per_run": args.steps, "runs": len(ray2["rates"]),
        "cpus": os.cpu_count(), "load_1min_start": round(load, 2),
        "load_1min_end": round(os.getloadavg()[0], 2),
    }))


if __name__ == "__main__":
    main()
