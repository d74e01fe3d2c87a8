"""Study benchmark (issue 14): a reduced study on the local pool and on Ray, and how training scales from 1
to 2 workers on each.

Overhead: the smoke preset (1 demonstration per group: 5 runs, 16-step episodes, tiny PPO buffers) with
``--steps`` steps per run, evaluation included, on the local pool with 2 workers and on a local Ray instance
with 2 CPUs (the same study, Ray already started: its start-up is ``ray_start_s``); demonstrations are
collected once and copied into each study's storage, so every study trains and evaluates all its runs from
scratch. ``wall_s_local_pool``, ``wall_s_ray``, ``ray_overhead_fraction`` (wall_s_ray / wall_s_local_pool - 1;
goal <= 0.10), ``per_run_steps_per_s`` (the mean over the Ray study's runs of steps / training wall time, two
runs sharing the machine), ``per_run_steps_per_s_local_pool`` and the same per CPU second of the run's
process (``per_run_steps_per_cpu_s``, ``..._local_pool``: much less sensitive to other load). Ray costs a
fixed ~2-2.5 s per study here (its two worker processes import torch and hapticsim once; the local pool's
forked workers inherit the driver's), so the default of 32,768 steps per run (about 15 s each) measures what
a study of real runs pays: at 8,192 steps (4-s runs) that fixed cost alone was 0.22 of the study.

Scaling: ``--scaling-runs`` (even, default 4) equal runs, training only: the force group with the smoke
preset's settings, ``--scaling-steps`` steps each, one demonstration and one seed, so that every run does
the same work (only the names, so the folders, differ). They train with 1 and with 2 workers on a fresh Ray
instance of 1 and of 2 CPUs, and on a local pool of 1 and of 2 processes, each worker warmed up first by a
128-step run (a process's first run pays its imports and first calls, a fixed cost that would favour one
worker: it pays it once, two workers twice at once). ``scaling_2_vs_1_workers`` is the Ray training wall time with 1
worker over that with 2 (goal >= 1.8), ``scaling_2_vs_1_workers_local_pool`` the same on the local pool;
both have the ceiling ``scaling_ceiling`` = 2 (R equal runs take R rounds on one worker and R / 2 on two).
``parallel_efficiency`` is the Ray scaling over 2; ``scaling_per_run_steps_per_s`` and
``scaling_per_run_cpu_s`` (by backend and worker count) say whether a run is slower with two at a time (a
shared core, memory bandwidth, the machine's load) or whether a study's fixed costs are.

Why the scaling is measured so (issue 14's anomaly, 2.21 measured where ``R / ceil(R / 2)`` said 1.86): the
scaling used to be the smoke study's wall time with 1 CPU over that with 2, whose runs are not equal. At the
smoke settings a run of the visual group costs about 1.8x the CPU time of an rl run (4,096 steps, under load:
rl and force-baseline 1.5 CPU s, visual-baseline 1.8, force 2.2, visual 2.7), so ``R / ceil(R / 2)`` (R equal
runs) was no ceiling: 13 unequal runs pack onto two workers to about 2.0. The rest, 2.21 against 2.0, was the
1-worker study's runs training 13 % slower than the 2-worker study's (2,075 against 2,397 steps/s each), a
per-run rate the scaling figure folded in with the packing; a study's evaluation jobs and driver add to both.
Equal runs, an even count and training alone leave the figure one thing to measure, the backend's parallel
efficiency, and the per-run rates by worker count show any per-run difference on their own.

Then, on a 1-CPU Ray instance, one force run with the paper preset's settings (the paper configuration:
10,000-step episodes, buffer 2048, GAIL + BC) for ``--paper-steps`` steps (default 40,960) as one Ray task:
``paper_run_steps_per_s`` (steps over the task's training wall time, start-up and demonstration loading
included), the figure the README's cluster wall times are computed from, and ``paper_run_steps_per_cpu_s``.

``--quick`` halves every workload (``--steps`` 16,384, ``--scaling-steps`` 8192, ``--paper-steps`` 20,480), sized
for under 5 min of wall time on the idle 2-core machine (about 2 min by the earlier idle per-run rates, the
full benchmark about twice that; ``wall_s_benchmark`` says).

Last line, one JSON object: the figures above, the CPU seconds of the driver, the worker processes and Ray's
own processes while each study ran (``cpu_s_local_pool``, ``cpu_s_ray``), the processes that ran the runs
(``worker_processes``), their torch threads (``torch_threads_per_run``) and niceness (``worker_niceness``: the
Ray instances here run their workers at 0 like the local pool, :data:`LOCAL_RAY_SYSTEM_CONFIG`), the
workloads (``steps_per_run``, ``runs``, ``scaling_runs``, ``scaling_steps``, ``quick``), ``cpus``
(os.cpu_count) and ``load_1min_start`` / ``load_1min_end`` (the machine's load average: figures are only
comparable on an otherwise idle machine).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import logging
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
from hapticsim.study.backends import LOCAL_RAY_SYSTEM_CONFIG, LocalPool, RayBackend, map_jobs, train_all
from hapticsim.study.runs import RunSpec, train_job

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


def _ray_init(cpus: int) -> float:
    """A fresh local Ray instance with ``cpus`` CPUs (its workers at nice 0); returns its start-up time."""
    import ray

    t0 = time.perf_counter()
    ray.init(address="local", num_cpus=cpus, include_dashboard=False, logging_level=logging.WARNING,
             _system_config=LOCAL_RAY_SYSTEM_CONFIG)
    return time.perf_counter() - t0


def _scaling(root: Path, demos: Path, runs: int, steps: int, backend: str, workers: int) -> dict[str, Any]:
    """``runs`` equal force runs (same demonstration, seed and settings: the smoke preset's) trained from
    scratch with ``workers`` workers, started and warmed up first by a 128-step run each (a process's first
    run pays its imports and first calls: a fixed cost, not parallel efficiency): the training's wall time,
    each run's steps per second and CPU seconds, and the CPU seconds of the driver, the workers and Ray's
    processes meanwhile."""
    preset = dataclasses.replace(PRESETS["smoke"], total_steps=steps)
    text = dump_config(_preset_config(load_config(configs.resolve("paper")), preset))
    demo = sorted((demos / "force").glob("*.hsdemo"))[0]
    specs = [RunSpec.make(f"force_{i}", "force", text, demo, 1, steps, preset.num_envs, root) for i in range(runs)]
    warm_text = dump_config(_preset_config(load_config(configs.resolve("paper")),
                                           dataclasses.replace(preset, total_steps=128)))
    warm_specs = [RunSpec.make(f"warm_{i}", "force", warm_text, demo, 1, 128, preset.num_envs, root / "warm")
                  for i in range(workers)]
    if backend == "ray":
        _ray_init(workers)
    try:
        runner = RayBackend() if backend == "ray" else LocalPool(workers=workers)
        with runner:
            session = uuid.uuid4().hex
            warm = [d["pid"] for d in map_jobs(runner, train_job, [(spec, session) for spec in warm_specs],
                                               [f"warm-up {i}" for i in range(workers)])]
            cpu0 = _tree_cpu()
            t0 = time.perf_counter()
            done = train_all(runner, specs, session, log=lambda line: None)
            wall = time.perf_counter() - t0
            cpu1 = _tree_cpu()
    finally:
        if backend == "ray":
            import ray

            ray.shutdown()
    print(f"scaling, {backend} with {workers} worker(s): {runs} runs of {steps} steps in {wall:.1f} s", flush=True)
    return {"wall": wall, "rates": [float(d["steps_per_s"]) for d in done.values()],
            "run_cpu_s": [float(d["cpu_s"]) for d in done.values()],
            "processes": len({int(d["pid"]) for d in done.values()}), "warmed_processes": len(set(warm)),
            "cpu_s": {role: round(cpu1.get(role, 0.0) - cpu0.get(role, 0.0), 2) for role in cpu1}}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true",
                        help="half of every workload (--steps 16384, --scaling-steps 8192, --paper-steps 20480): "
                             "under 5 min on the idle 2-core machine")
    parser.add_argument("--steps", type=int, default=None,
                        help="environment steps per run of the smoke study (default 32768; --quick 16384)")
    parser.add_argument("--demos-per-group", type=int, default=1,
                        help="demonstrations (so runs) per group of the smoke study (default 1: 5 runs)")
    parser.add_argument("--scaling-runs", type=int, default=4,
                        help="equal runs of the scaling measurement, an even number (default 4)")
    parser.add_argument("--scaling-steps", type=int, default=None,
                        help="steps of each scaling run (default 16384; --quick 8192)")
    parser.add_argument("--paper-steps", type=int, default=None,
                        help="steps of the run with the paper's settings (default 40,960; --quick 20,480; 0: skip it)")
    parser.add_argument("--out", type=Path, default=None, help="working folder (default: a temporary one)")
    args = parser.parse_args()
    half = 2 if args.quick else 1
    steps = args.steps if args.steps is not None else 32768 // half
    scaling_steps = args.scaling_steps if args.scaling_steps is not None else 16_384 // half
    paper_steps = args.paper_steps if args.paper_steps is not None else 40_960 // half
    if steps < 64 or scaling_steps < 64:
        parser.error("--steps and --scaling-steps must be >= 64 (one rollout)")
    if args.demos_per_group < 1:
        parser.error("--demos-per-group must be >= 1")
    if args.scaling_runs < 2 or args.scaling_runs % 2:
        parser.error("--scaling-runs must be an even number >= 2 (equal rounds on 2 workers)")
    if paper_steps < 0:
        parser.error("--paper-steps must be >= 0")
    from hapticsim.dci.collect import collect

    t_start = time.perf_counter()
    load = os.getloadavg()[0]
    preset = dataclasses.replace(PRESETS["smoke"], total_steps=steps, demos_per_group=args.demos_per_group)
    work = Path(tempfile.mkdtemp(prefix="bench_study-")) if args.out is None else args.out
    work.mkdir(parents=True, exist_ok=True)
    demos = work / "demos"
    for k, group in enumerate(("force", "visual")):
        collect(demos / group, demos=preset.demos_per_group, condition=1, seed=1000 * k, progress=False)

    # The driver's first-call costs (matplotlib, the evaluation and report modules) out of the first study's time.
    import matplotlib.pyplot  # noqa: F401

    import hapticsim.eval.evaluate  # noqa: F401
    import hapticsim.eval.report  # noqa: F401

    # The local pool first: its workers are forks of this process, before it imports Ray.
    local = _study(work / "local-2", demos, preset, "local", 2)
    print(f"local pool, 2 workers: {local['wall']:.1f} s", flush=True)
    scaling = {f"local_{n}": _scaling(work / f"scaling-local-{n}", demos, args.scaling_runs, scaling_steps, "local", n)
               for n in (1, 2)}
    import ray  # only now: the local pool forks its workers in a process that has not imported Ray (LocalPool.start)

    ray_start = _ray_init(2)
    try:
        ray2 = _study(work / "ray-2", demos, preset, "ray", 2)
    finally:
        ray.shutdown()
    print(f"Ray, 2 CPUs: {ray2['wall']:.1f} s (start-up {ray_start:.1f} s)", flush=True)
    for n in (1, 2):
        scaling[f"ray_{n}"] = _scaling(work / f"scaling-ray-{n}", demos, args.scaling_runs, scaling_steps, "ray", n)
    paper: tuple[float | None, float | None] = (None, None)
    if paper_steps > 0:
        _ray_init(1)
        try:
            paper = _paper_run(work / "paper", demos, paper_steps)
        finally:
            ray.shutdown()
    if args.out is None:
        shutil.rmtree(work, ignore_errors=True)
    for label, study in (("local pool, 2 workers", local), ("Ray, 2 CPUs", ray2)):
        busy = sum(study["run_cpu_s"]) / max(1e-9, sum(study["run_wall_s"]))
        print(f"{label}: per run {_mean(study['run_wall_s'])} s wall, {_mean(study['run_cpu_s'])} CPU s "
              f"(CPU / wall {busy:.2f}); CPU s while it ran: {study['cpu_s']}; torch threads per run "
              f"{study['torch_threads']}, niceness {study['niceness']}; {study['processes']} worker process(es) "
              "ran the runs", flush=True)
    for key, m in scaling.items():
        print(f"scaling {key}: {m['wall']:.1f} s, per run {_mean(m['rates'])} steps/s, {_mean(m['run_cpu_s'])} CPU s; "
              f"CPU s while it ran: {m['cpu_s']}; {m['processes']} worker process(es) ran the runs, "
              f"{m['warmed_processes']} warmed up", flush=True)
    scale_ray = scaling["ray_1"]["wall"] / scaling["ray_2"]["wall"]
    print(json.dumps({
        "wall_s_local_pool": round(local["wall"], 2), "wall_s_ray": round(ray2["wall"], 2),
        "ray_overhead_fraction": round(ray2["wall"] / local["wall"] - 1.0, 3),
        "scaling_2_vs_1_workers": round(scale_ray, 3),
        "scaling_2_vs_1_workers_local_pool": round(scaling["local_1"]["wall"] / scaling["local_2"]["wall"], 3),
        "scaling_ceiling": 2.0, "parallel_efficiency": round(scale_ray / 2, 3),
        "scaling_wall_s": {key: round(m["wall"], 2) for key, m in scaling.items()},
        "scaling_per_run_steps_per_s": {key: _mean(m["rates"]) for key, m in scaling.items()},
        "scaling_per_run_cpu_s": {key: _mean(m["run_cpu_s"]) for key, m in scaling.items()},
        "scaling_cpu_s": {key: m["cpu_s"] for key, m in scaling.items()},
        "per_run_steps_per_s": _mean(ray2["rates"]), "per_run_steps_per_s_local_pool": _mean(local["rates"]),
        "per_run_steps_per_cpu_s": _mean(ray2["cpu_rates"]),
        "per_run_steps_per_cpu_s_local_pool": _mean(local["cpu_rates"]),
        "per_run_cpu_s": _mean(ray2["run_cpu_s"]), "per_run_cpu_s_local_pool": _mean(local["run_cpu_s"]),
        "cpu_s_ray": ray2["cpu_s"], "cpu_s_local_pool": local["cpu_s"],
        "worker_processes": {"local_pool": local["processes"], "ray": ray2["processes"]},
        "worker_niceness": {"local_pool": local["niceness"], "ray": ray2["niceness"]},
        "torch_threads_per_run": sorted(set(local["torch_threads"] + ray2["torch_threads"])),
        "paper_run_steps_per_s": paper[0], "paper_run_steps_per_cpu_s": paper[1], "paper_run_steps": paper_steps,
        "ray_start_s": round(ray_start, 2), "steps_per_run": steps, "runs": len(ray2["rates"]),
        "scaling_runs": args.scaling_runs, "scaling_steps": scaling_steps, "quick": args.quick,
        "wall_s_benchmark": round(time.perf_counter() - t_start, 1), "cpus": os.cpu_count(),
        "load_1min_start": round(load, 2), "load_1min_end": round(os.getloadavg()[0], 2),
    }))


if __name__ == "__main__":
    main()
