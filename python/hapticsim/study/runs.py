"""One training run of the study as a unit of work that any backend can run, retry and skip.

A run is named by what determines its result: :class:`RunSpec`'s :attr:`~RunSpec.run_id` is the run's name
followed by a content hash of the configuration text, the group, the demonstration file's SHA-256, the seed,
the number of steps and environments. Its folder is ``<storage>/runs/<run_id>/`` (storage must be the same
path on every node: an NFS mount or similar), holding what :func:`hapticsim.il.train.train_run` writes plus:

    attempts.jsonl   one JSON line per start of the run: session, node, node id, pid, the checkpoint step
                     it resumed from (0: fresh), time
    run.log          the same as human-readable lines ("attempt 2 on host (node 3f2a...) pid 123: resuming
                     from checkpoint step-000000256"), and "finished" lines
    worker.pid       the pid of the process running the newest attempt
    done.json        written (atomically) once the run has finished: the run id, steps, where it ran, its
                     attempts and retries, the last attempt's wall and CPU time, its process's torch and
                     OS threads and niceness, the CPUs its Ray task reserved, the final model's SHA-256

A study that finds ``done.json`` with the run's own id and ``final_model.zip`` skips the run; any other run
is (re)started with ``resume=True``, which continues exactly from its newest checkpoint.

``session`` is a token of one study invocation: a run's retries are its attempts within the session that
finished it, less one (a backend retrying a task after its worker or node died).
"""

from __future__ import annotations

import csv
import hashlib
import json
import os
import socket
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hapticsim.errors import HapticsimError

RUN_ID_FORMAT = 1
DONE_FILE = "done.json"
ATTEMPTS_FILE = "attempts.jsonl"
LOG_FILE = "run.log"
PID_FILE = "worker.pid"


class RunInputError(HapticsimError, ValueError):
    """A run refused its input (configuration, demonstrations, an existing folder made with other settings):
    the message starts with the run's name. Backends do not retry it: running it again would fail again."""


class RunFailedError(HapticsimError, RuntimeError):
    """A run that could not finish (its worker or node died more often than the retries allow, or a bug):
    the message starts with the run's name."""


def file_sha256(path: str | os.PathLike[str]) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


@dataclass(frozen=True)
class RunSpec:
    """Everything one training run needs, as plain values (sent to workers as it is)."""

    name: str                 # the run's name in the study: force_1, rl, ...
    group: str                # hapticsim.il.train.GROUPS key
    config_text: str          # the study configuration as YAML text (dump_config)
    demo: str | None          # demonstration file, a path visible from every node; None for the baselines
    demo_sha256: str | None
    seed: int
    total_steps: int
    num_envs: int
    storage: str              # the storage root, the same path on every node

    @classmethod
    def make(cls, name: str, group: str, config_text: str, demo: str | os.PathLike[str] | None, seed: int,
             total_steps: int, num_envs: int, storage: str | os.PathLike[str]) -> RunSpec:
        """A spec with the demonstration's hash read from the file (a missing file: RunInputError)."""
        digest = None
        if demo is not None:
            try:
                digest = file_sha256(demo)
            except OSError as exc:
                raise RunInputError(f"run {name}: demonstration {demo}: {exc.strerror or exc}") from None
        return cls(name, group, config_text, None if demo is None else str(demo), digest, int(seed),
                   int(total_steps), int(num_envs), str(storage))

    @property
    def content_hash(self) -> str:
        """SHA-256 of what determines the run's result (not of paths, so storage may move)."""
        key = {"format": RUN_ID_FORMAT, "config": self.config_text, "group": self.group,
               "demo_sha256": self.demo_sha256, "seed": self.seed, "total_steps": self.total_steps,
               "num_envs": self.num_envs}
        return hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()

    @property
    def num_cpus(self) -> int:
        """The run's CPUs, its torch threads: the configuration's ``study.num_cpus`` (part of its result, so
        of its content hash: :class:`hapticsim.il.config.StudySettings`)."""
        from hapticsim.il.config import load_config_text

        return load_config_text(self.config_text).study.num_cpus

    @property
    def run_id(self) -> str:
        return f"{self.name}-{self.content_hash[:12]}"

    @property
    def run_dir(self) -> Path:
        return Path(self.storage) / "runs" / self.run_id


def read_done(spec: RunSpec) -> dict[str, Any] | None:
    """The run's ``done.json`` when it belongs to this run and the final model is there; else None."""
    path = spec.run_dir / DONE_FILE
    try:
        done = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(done, dict) or done.get("run_id") != spec.run_id:
        return None
    if not (spec.run_dir / "final_model.zip").is_file():
        return None
    return done


def read_attempts(run_dir: Path) -> list[dict[str, Any]]:
    """The run's attempts, oldest first (a line cut by a crash is skipped)."""
    try:
        lines = (run_dir / ATTEMPTS_FILE).read_text().splitlines()
    except OSError:
        return []
    attempts = []
    for line in lines:
        try:
            entry = json.loads(line)
        except ValueError:
            continue
        if isinstance(entry, dict):
            attempts.append(entry)
    return attempts


def _append(path: Path, text: str) -> None:
    with open(path, "a") as fh:
        fh.write(text)
        fh.flush()
        os.fsync(fh.fileno())


def _node() -> tuple[str, str | None, float | None]:
    """This process's host name and, inside a Ray worker, the Ray node id and the CPUs Ray reserved for the
    task (imported only when Ray is)."""
    import sys

    node_id = cpus = None
    if "ray" in sys.modules:
        import ray

        if ray.is_initialized():
            context = ray.get_runtime_context()
            node_id = context.get_node_id()
            cpus = context.get_assigned_resources().get("CPU")
    return socket.gethostname(), node_id, cpus


@dataclass(frozen=True)
class Progress:
    """How far a run has come, read from its folder (any backend, while it runs)."""

    steps: int
    episodes: int
    successes: int
    node: str | None

    @property
    def success_rate(self) -> float | None:
        return self.successes / self.episodes if self.episodes else None


def read_progress(run_dir: Path) -> Progress:
    """Steps (the newest of the last finished episode and the newest checkpoint), finished episodes and
    successes so far from ``episodes.csv``, and the node of the newest attempt."""
    from hapticsim.il.artifacts import find_checkpoints

    steps = episodes = successes = 0
    try:
        with open(run_dir / "episodes.csv", newline="") as fh:
            for row in csv.DictReader(fh):
                try:
                    steps = max(steps, int(row["step"]))
                    successes += int(row["success"])
                    episodes += 1
                except (KeyError, TypeError, ValueError):
                    continue  # a row cut by a crash
    except OSError:
        pass
    checkpoints = find_checkpoints(run_dir) if run_dir.is_dir() else []
    if checkpoints:
        steps = max(steps, checkpoints[-1][0])
    attempts = read_attempts(run_dir)
    node = _node_label(attempts[-1]) if attempts else None
    return Progress(steps, episodes, successes, node)


def _node_label(entry: dict[str, Any]) -> str:
    host = str(entry.get("node", "?"))
    node_id = entry.get("node_id")
    return f"{host}/{str(node_id)[:8]}" if node_id else host


def _thread_count() -> int | None:
    """This process's threads (all of them, not only Python's: torch's, Ray's, gRPC's); None without /proc."""
    try:
        return len(os.listdir("/proc/self/task"))
    except OSError:
        return None


def train_job(spec: RunSpec, session: str) -> dict[str, Any]:
    """Run (or resume, or confirm finished) one training run in this process on its configuration's
    ``study.num_cpus`` torch threads; returns its ``done.json`` record. Input errors are re-raised as
    RunInputError naming the run."""
    import torch

    from hapticsim.il.artifacts import find_checkpoints
    from hapticsim.il.config import load_config_text
    from hapticsim.il.train import train_run

    run_dir = spec.run_dir
    done = read_done(spec)
    if done is not None:  # e.g. the worker died after finishing, before the backend heard of it
        return done
    try:
        run_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise RunInputError(f"run {spec.name}: cannot create {run_dir}: {exc.strerror or exc}") from None
    host, node_id, ray_cpus = _node()
    checkpoints = find_checkpoints(run_dir)
    resume_step = checkpoints[-1][0] if checkpoints else 0
    attempt = len([a for a in read_attempts(run_dir) if a.get("session") == session]) + 1
    entry = {"session": session, "attempt": attempt, "node": host, "node_id": node_id, "pid": os.getpid(),
             "resume_step": resume_step, "time": time.time()}
    (run_dir / PID_FILE).write_text(f"{os.getpid()}\n")
    _append(run_dir / ATTEMPTS_FILE, json.dumps(entry) + "\n")
    where = f"attempt {attempt} on {_node_label(entry)} pid {os.getpid()}"
    how = (f"resuming from checkpoint {checkpoints[-1][1].name}" if checkpoints else "starting fresh")
    _append(run_dir / LOG_FILE, f"{time.strftime('%Y-%m-%dT%H:%M:%S')} {spec.run_id}: {where}: {how}\n")

    t0, c0 = time.perf_counter(), time.process_time()
    try:
        config = load_config_text(spec.config_text)
        cpus = config.study.num_cpus
        torch.set_num_threads(cpus)
        train_run(config, spec.group, [Path(spec.demo)] if spec.demo else None, spec.seed, run_dir,
                  total_steps=spec.total_steps, num_envs=spec.num_envs, resume=True, progress=False,
                  torch_threads=cpus)
    except (HapticsimError, ValueError) as exc:
        _append(run_dir / LOG_FILE, f"{time.strftime('%Y-%m-%dT%H:%M:%S')} {spec.run_id}: refused: {exc}\n")
        raise RunInputError(f"run {spec.name} ({run_dir}): {exc}") from None
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    session_attempts = [a for a in read_attempts(run_dir) if a.get("session") == session]
    done = {"run_id": spec.run_id, "name": spec.name, "group": spec.group, "total_steps": spec.total_steps,
            "node": host, "node_id": node_id, "pid": os.getpid(), "session": session,
            "attempts": len(session_attempts), "retries": max(0, len(session_attempts) - 1),
            "resume_step": resume_step, "wall_s": round(wall, 3),
            "steps_per_s": round((spec.total_steps - resume_step) / wall, 1) if wall > 0 else None,
            "cpu_s": round(cpu, 3),  # this process's CPU time (all its threads): less sensitive to other load
            "torch_threads": torch.get_num_threads(), "threads": _thread_count(),
            "ray_cpus": ray_cpus,  # the CPUs the Ray task reserved (None on the local pool)
            "niceness": os.nice(0) if hasattr(os, "nice") else None,  # Ray's workers: 15 unless set
            "steps_per_cpu_s": round((spec.total_steps - resume_step) / cpu, 1) if cpu > 0 else None,
            "final_model_sha256": file_sha256(run_dir / "final_model.zip"), "finished_at": time.time()}
    tmp = run_dir / (DONE_FILE + ".tmp")
    tmp.write_text(json.dumps(done, indent=2, sort_keys=True))
    os.replace(tmp, run_dir / DONE_FILE)
    _append(run_dir / LOG_FILE, f"{time.strftime('%Y-%m-%dT%H:%M:%S')} {spec.run_id}: finished "
                                f"{spec.total_steps} steps on {_node_label(entry)} in {wall:.1f} s\n")
    return done


def eval_job(run_dir: str, env_config: dict[str, Any], condition: int, trials: int, seed: int,
             deterministic: bool | None = None, cpus: int = 1) -> dict[str, Any]:
    """One evaluation: the EvalResult's fields plus ``deterministic`` (how actions were selected: None
    follows the run's configuration, see :func:`hapticsim.eval.evaluate.load_policy`)."""
    import torch

    from hapticsim.envs.config import EnvConfig
    from hapticsim.eval.evaluate import evaluate_policy, load_policy
    from hapticsim.il.env_factory_6d import Task6DConfig, evaluation_config

    torch.set_num_threads(cpus)
    policy = load_policy(run_dir, deterministic=deterministic)
    env: EnvConfig | Task6DConfig = EnvConfig(**env_config)
    recorded = evaluation_config(policy, env)
    if isinstance(recorded, Task6DConfig):  # a run of the 6-DOF task: its environment, the policy's layout
        env = recorded
    result = evaluate_policy(policy, env, condition=condition, trials=trials, seed=seed)
    return {**result.to_dict(), "deterministic": policy.deterministic}
