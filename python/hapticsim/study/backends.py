"""Where the study's training and evaluation jobs run: a local process pool (the default) or a Ray cluster.

Both backends take the same jobs (:func:`hapticsim.study.runs.train_job`, :func:`~hapticsim.study.runs.eval_job`)
and write to the same storage, so a run gives the same bits on either at the same number of threads
(``cpus_per_run``, one by default). :func:`train_all` and :func:`map_jobs` are the driver's side, shared by
``hapticsim-train reproduce`` and ``benchmarks/learning.py``: finished runs are skipped, the others started
or resumed, one progress line per run (steps, success rate so far, node) and an overall bar are logged.
A training job runs on its configuration's ``study.num_cpus`` torch threads (:attr:`RunSpec.num_cpus
<hapticsim.study.runs.RunSpec.num_cpus>`), which is also what its Ray task asks for; the local pool runs
``workers`` jobs at a time whatever their threads.

:class:`RayBackend` imports ``ray`` only when it starts (``pip install "hapticsim[ray]"``); nothing else in
the package does. Every task is submitted with ``max_retries`` set (a worker process or node that dies makes
Ray run the task again, which resumes from the run's newest checkpoint) and ``retry_exceptions=False``:
a Python exception, e.g. bad input, is not retried and is reported with the run's name. The local pool does
not retry: a worker that dies fails its run, and running the study again resumes it.
"""

from __future__ import annotations

import concurrent.futures as cf
import logging
import multiprocessing
import os
import socket
import subprocess
import sys
import time
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from typing import Any

from hapticsim.errors import HapticsimError, UsageError
from hapticsim.study.runs import (
    Progress,
    RunFailedError,
    RunInputError,
    RunSpec,
    _node_label,
    read_done,
    read_progress,
    train_job,
)

BACKENDS = ("local", "ray")
Log = Callable[[str], None]
# Called by the driver with the name of the point it has reached (hapticsim.study.STUDY_POINTS): "training" at
# each progress report while runs train, "evaluation" after each evaluation result while others run. An
# exception it raises leaves the loop as a Ctrl-C there would (tests inject interruptions with it).
Hook = Callable[[str], None]
# The Ray instance a study starts on this machine runs its workers at the local pool's priority (nice 0):
# Ray's default, 15, makes a run yield to every other process here, the driver's included, so that the two
# backends' runs would not compare (benchmarks/bench_study.py). A cluster started with `ray start` keeps
# its own setting.
LOCAL_RAY_SYSTEM_CONFIG: dict[str, Any] = {"worker_niceness": 0}


def _positive_int(name: str, value: object, minimum: int = 1) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise UsageError(f"{name}: expected an integer >= {minimum}, got {value!r}")
    return value


class Backend(ABC):
    """Runs jobs (module-level functions with plain arguments) somewhere; ``with backend:`` starts and
    stops it. A handle is what :meth:`submit` returns; :meth:`result` raises RunInputError or
    RunFailedError with the job's label."""

    name: str
    cpus_per_run: int

    def __enter__(self) -> Backend:
        self.start()
        return self

    def __exit__(self, exc_type: object, *exc: object) -> None:
        self.close(abort=exc_type is not None)

    @abstractmethod
    def start(self) -> None: ...

    @abstractmethod
    def close(self, abort: bool = False) -> None:
        """Stop; with ``abort`` (the driver is leaving on an error or Ctrl-C) the jobs still running are
        stopped too (their checkpoints stay: the next study resumes them)."""

    @abstractmethod
    def describe(self) -> str:
        """Where the jobs run, for the log ("2 worker(s)", "Ray at 10.0.0.1:6379 (8 CPUs, 2 nodes)")."""

    @abstractmethod
    def submit(self, fn: Callable[..., Any], args: tuple[Any, ...], label: str, cpus: int | None = None) -> Any:
        """Start ``fn(*args)``; ``cpus``: the CPUs the job uses (default :attr:`cpus_per_run`), which Ray
        reserves for it; the local pool runs ``workers`` jobs at a time whatever their CPUs."""

    @abstractmethod
    def wait(self, handles: Sequence[Any], timeout: float) -> list[Any]:
        """The handles among ``handles`` that have finished, waiting up to ``timeout`` s for the first."""

    @abstractmethod
    def result(self, handle: Any, label: str) -> Any: ...


def _die_with_parent(parent: int) -> None:
    """A local pool worker's initializer: on Linux the worker is killed when the driver process dies, even
    killed outright (SIGKILL, a crash: no cleanup of the driver's runs), so that no orphaned worker goes on
    writing a run folder that a restarted study resumes (PR_SET_PDEATHSIG; the signal comes when the thread
    that started the worker ends, the driver's thread that submitted the first jobs). Elsewhere nothing: a
    killed driver's workers finish their current job."""
    if not sys.platform.startswith("linux"):
        return
    import ctypes
    import signal

    pr_set_pdeathsig = 1  # <linux/prctl.h>
    ctypes.CDLL(None, use_errno=True).prctl(pr_set_pdeathsig, int(signal.SIGKILL))
    if os.getppid() != parent:  # the driver died before the prctl: no signal will come
        os._exit(1)


def pool_start_method(cpus_per_run: int) -> str | None:
    """The local pool's start method: the platform's (fork on Linux: scripts need no ``if __name__ ==
    "__main__"`` guard), but spawn in a process that has imported Ray or for runs on more than one torch
    thread. A fork copies the locks of the other threads but not the threads: a worker forked after a Ray
    study in the same process hung on a lock one of gRPC's threads held (they outlive ``ray.shutdown``), and a
    worker on 2 torch threads forked from a process whose OpenMP pool had run hung in its first parallel region
    (``torch.nn.init.orthogonal_``); on one thread OpenMP starts no team, and forks are safe."""
    if "ray" in sys.modules or cpus_per_run > 1:
        return "spawn"
    return None


class LocalPool(Backend):
    """``workers`` processes on this machine (concurrent.futures), ``cpus_per_run`` torch threads each; they
    end with the driver, however it ends (:func:`_die_with_parent`)."""

    name = "local"

    def __init__(self, workers: int = 2, cpus_per_run: int = 1) -> None:
        self.workers = _positive_int("workers", workers)
        self.cpus_per_run = _positive_int("cpus_per_run", cpus_per_run)
        self._pool: cf.ProcessPoolExecutor | None = None

    def start(self) -> None:
        method = pool_start_method(self.cpus_per_run)
        self._pool = cf.ProcessPoolExecutor(max_workers=self.workers, mp_context=multiprocessing.get_context(method),
                                            initializer=_die_with_parent, initargs=(os.getpid(),))

    def close(self, abort: bool = False) -> None:
        if self._pool is None:
            return
        if abort:  # without this, shutdown would wait for the running runs to end
            for process in list(getattr(self._pool, "_processes", {}).values()):
                process.terminate()
        self._pool.shutdown(wait=True, cancel_futures=True)
        self._pool = None

    def describe(self) -> str:
        return f"{self.workers} worker(s)"

    def submit(self, fn: Callable[..., Any], args: tuple[Any, ...], label: str, cpus: int | None = None) -> Any:
        if self._pool is None:
            raise RuntimeError("LocalPool.submit before start()")
        return self._pool.submit(fn, *args)

    def wait(self, handles: Sequence[Any], timeout: float) -> list[Any]:
        done, _ = cf.wait(handles, timeout=timeout, return_when=cf.FIRST_COMPLETED)
        return [h for h in handles if h in done]

    def result(self, handle: Any, label: str) -> Any:
        try:
            return handle.result()
        except HapticsimError:
            raise
        except cf.process.BrokenProcessPool:
            raise RunFailedError(f"{label}: a worker process of the local pool died (the local pool does not "
                                 "retry: run the study again to resume from the run's last checkpoint)") from None
        except Exception as exc:
            raise RunFailedError(f"{label}: {type(exc).__name__}: {exc}") from exc


def _import_ray() -> Any:
    try:
        import ray
    except ImportError:
        raise UsageError('backend ray: Ray is not installed (pip install "hapticsim[ray]")') from None
    return ray


_GCS_PROBE = """\
import sys
try:
    from ray._raylet import GcsClient
except ImportError:  # another Ray version without it: ray.init will tell
    sys.exit(0)
try:
    GcsClient(address=sys.argv[1])
except Exception as exc:
    print(f"{type(exc).__name__}: {exc}")
    sys.exit(1)
"""


def _gcs_probe(target: str, timeout_s: float) -> str | None:
    """None when a Ray GCS answers at ``target`` within ``timeout_s``; else why not. The probe is one try of
    Ray's own GCS client (what ``ray health-check`` uses) in a child process, so that the wait is bounded and
    Ray's retry messages stay out of the user's terminal: ``ray.init`` retries an unreachable GCS for many
    minutes before it gives up."""
    try:
        result = subprocess.run([sys.executable, "-c", _GCS_PROBE, target], capture_output=True, text=True,
                                timeout=timeout_s, check=False, stdin=subprocess.DEVNULL)
    except subprocess.TimeoutExpired:
        return f"no Ray GCS answered within {timeout_s:g} s"
    if result.returncode == 0:
        return None
    lines = result.stdout.strip().splitlines() or result.stderr.strip().splitlines()
    return lines[-1] if lines else f"the probe exited with status {result.returncode}"


def check_ray_address(address: str, name: str = "address", timeout_s: float = 5.0,
                      probe_timeout_s: float = 30.0) -> str:
    """The cluster address ``address`` ("auto": the cluster that ``ray start`` or RAY_ADDRESS names, or
    "HOST:PORT": a head's GCS) as HOST:PORT, once a Ray GCS has answered there; else a one-line UsageError
    naming ``name`` and the value: at once for a name that does not resolve or a closed port, within
    ``timeout_s`` for a host that does not answer and ``probe_timeout_s`` for a port that is not a Ray GCS's.
    Called before any work, so that a wrong address costs seconds, not a study's demonstrations followed by
    ray.init's many minutes of retries."""
    ray = _import_ray()

    def refuse(reason: str) -> UsageError:
        return UsageError(" ".join(f"{name}: cannot connect to a Ray cluster at {address!r} ({reason})".split()))

    def malformed() -> UsageError:
        return UsageError(f"{name}: expected auto or HOST:PORT (the head's address that `ray start --head` "
                          f"prints), got {address!r}")

    host, sep, port = address.rpartition(":")
    if address != "auto" and (not sep or not host or not port.isdigit() or not 0 < int(port) < 65536):
        raise malformed()
    # The address as ray.init resolves it: "auto" from RAY_ADDRESS or the last `ray start`, localhost as this
    # node's address (where a head started here listens).
    canonicalize = getattr(getattr(getattr(ray, "_private", None), "services", None),
                           "canonicalize_bootstrap_address", None)
    if canonicalize is None:  # another Ray version: ray.init will tell
        return address
    try:
        target = str(canonicalize(address))
    except ConnectionError as exc:
        raise refuse(str(exc)) from None
    except ValueError:
        raise malformed() from None
    host, sep, port = target.rpartition(":")
    host = host.strip("[]")
    if not sep or not host or not port.isdigit():
        raise refuse(f"resolved to {target!r}, not HOST:PORT")
    try:
        with socket.create_connection((host, int(port)), timeout=timeout_s):
            pass
    except OSError as exc:
        raise refuse(exc.strerror or str(exc) or type(exc).__name__) from None
    reason = _gcs_probe(f"{host}:{port}" if ":" not in host else f"[{host}]:{port}", probe_timeout_s)
    if reason is not None:
        raise refuse(f"no Ray GCS there: {reason}")
    return target


class RayBackend(Backend):
    """Tasks on a Ray cluster (``address``: "auto", "HOST:PORT", checked when constructed with
    :func:`check_ray_address`; None starts a local Ray instance with ``local_cpus`` CPUs, or uses the one this
    process already started). Each task asks for ``cpus_per_run``
    CPUs and runs that many torch threads; ``max_retries`` is how often Ray runs a task again after its
    worker or node died."""

    name = "ray"

    def __init__(self, address: str | None = None, cpus_per_run: int = 1, max_retries: int = 3,
                 local_cpus: int | None = None) -> None:
        self.address = address
        self.cpus_per_run = _positive_int("cpus_per_run", cpus_per_run)
        self.max_retries = _positive_int("max_retries", max_retries, minimum=0)
        self.local_cpus = None if local_cpus is None else _positive_int("local_cpus", local_cpus)
        _import_ray()  # before any work: a missing extra is the user's to fix, and so is a wrong address
        self._target = None if address is None else check_ray_address(address)
        self._owned = False
        self._remote: dict[Callable[..., Any], Any] = {}
        self._submitted: list[Any] = []

    def start(self) -> None:
        ray = _import_ray()
        if ray.is_initialized():
            self._owned = False
            return
        # "local": a new instance even where a `ray start` cluster or RAY_ADDRESS would be found
        kwargs: dict[str, Any] = ({"address": self._target} if self._target is not None
                                  else {"address": "local", "num_cpus": self.local_cpus,
                                        "_system_config": LOCAL_RAY_SYSTEM_CONFIG})
        try:
            ray.init(**kwargs, include_dashboard=False, logging_level=logging.WARNING)
        except ConnectionError as exc:
            raise UsageError(f"address: cannot connect to a Ray cluster at {self.address!r} ({exc})") from None
        self._owned = True

    def close(self, abort: bool = False) -> None:
        import ray

        if not ray.is_initialized():
            return
        if self._submitted:  # the driver is leaving early (an error, Ctrl-C): stop its tasks, checkpoints stay
            _, unfinished = ray.wait(self._submitted, num_returns=len(self._submitted), timeout=0)
            for ref in unfinished:
                ray.cancel(ref, force=True)
            if unfinished:  # until their workers are gone: a study started next must not share a run folder
                ray.wait(unfinished, num_returns=len(unfinished), timeout=60)
            self._submitted = []
        if self._owned:
            ray.shutdown()
            self._owned = False

    def describe(self) -> str:
        import ray

        nodes = [n for n in ray.nodes() if n.get("Alive")]
        cpus = int(ray.cluster_resources().get("CPU", 0))
        where = self.address or "a local Ray instance"
        return f"Ray at {where} ({cpus} CPUs, {len(nodes)} node(s), {self.cpus_per_run} per run)"

    def submit(self, fn: Callable[..., Any], args: tuple[Any, ...], label: str, cpus: int | None = None) -> Any:
        import ray

        remote = self._remote.get(fn)
        if remote is None:
            remote = self._remote[fn] = ray.remote(fn)
        num_cpus = self.cpus_per_run if cpus is None else _positive_int("cpus", cpus)
        ref = remote.options(num_cpus=num_cpus, max_retries=self.max_retries, retry_exceptions=False,
                             name=label.replace(" ", ":")).remote(*args)
        self._submitted.append(ref)
        return ref

    def wait(self, handles: Sequence[Any], timeout: float) -> list[Any]:
        import ray

        ready, _ = ray.wait(list(handles), num_returns=1, timeout=timeout, fetch_local=False)
        if ready:
            ready, _ = ray.wait(list(handles), num_returns=len(handles), timeout=0, fetch_local=False)
        return ready

    def result(self, handle: Any, label: str) -> Any:
        import ray
        from ray.exceptions import RayError, RayTaskError

        try:
            value = ray.get(handle)
        except RayTaskError as exc:
            cause = exc.cause
            if isinstance(cause, HapticsimError):
                raise cause from None
            raise RunFailedError(f"{label}: {type(cause).__name__}: {cause}") from None
        except RayError as exc:
            first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            raise RunFailedError(f"{label}: {type(exc).__name__} after {self.max_retries} retries: {first}") from None
        finally:
            if handle in self._submitted:
                self._submitted.remove(handle)
        return value


def make_backend(name: str, workers: int = 2, cpus_per_run: int = 1, address: str | None = None,
                 max_retries: int = 3) -> Backend:
    """The backend called ``name`` ("local" or "ray"); for Ray without ``address``, a local instance with
    ``workers * cpus_per_run`` CPUs."""
    if name == "local":
        if address is not None:
            raise UsageError("address: only with backend ray")
        return LocalPool(workers, cpus_per_run)
    if name == "ray":
        workers = _positive_int("workers", workers)
        cpus_per_run = _positive_int("cpus_per_run", cpus_per_run)
        return RayBackend(address, cpus_per_run, max_retries, None if address else workers * cpus_per_run)
    raise UsageError(f"backend: expected one of {', '.join(BACKENDS)}, got {name!r}")


def _raise_collected(errors: list[HapticsimError]) -> None:
    if not errors:
        return
    if len(errors) == 1:
        raise errors[0]
    text = "; ".join(str(e) for e in errors)
    if all(isinstance(e, RunInputError) for e in errors):
        raise RunInputError(f"{len(errors)} runs failed: {text}")
    raise RunFailedError(f"{len(errors)} runs failed: {text}")


def map_jobs(backend: Backend, fn: Callable[..., Any], jobs: Sequence[tuple[Any, ...]],
             labels: Sequence[str], cpus: int | None = None, hook: Hook | None = None,
             point: str = "evaluation") -> list[Any]:
    """``fn(*job)`` for every job on ``backend`` (each on ``cpus`` CPUs, default the backend's), results in
    order; every job runs to its end before the failures (if any) are raised together. ``hook(point)`` is
    called after each result that leaves jobs running."""
    handles = [backend.submit(fn, job, label, cpus) for job, label in zip(jobs, labels, strict=True)]
    label_of = dict(zip(map(id, handles), labels, strict=True))
    pending = list(handles)
    results: dict[int, Any] = {}
    errors: list[HapticsimError] = []
    while pending:
        for h in backend.wait(pending, timeout=60.0):
            pending.remove(h)
            try:
                results[id(h)] = backend.result(h, label_of[id(h)])
            except HapticsimError as exc:
                errors.append(exc)
            if hook is not None and pending:
                hook(point)
    _raise_collected(errors)
    return [results[id(h)] for h in handles]


def _bar(fraction: float, width: int = 24) -> str:
    filled = round(max(0.0, min(1.0, fraction)) * width)
    return "[" + "#" * filled + "-" * (width - filled) + "]"


def _progress_line(spec: RunSpec, p: Progress, state: str) -> str:
    rate = "-" if p.success_rate is None else f"{p.success_rate:.2f}"
    return (f"  {spec.name:<16} {state:<8} {p.steps:>9}/{spec.total_steps} steps  success {rate} "
            f"({p.episodes} episodes)  node {p.node or '-'}")


def train_all(backend: Backend, specs: Sequence[RunSpec], session: str, log: Log = print,
              progress_s: float = 10.0, hook: Hook | None = None) -> dict[str, dict[str, Any]]:
    """Train every run of ``specs`` on ``backend`` (started), each on its own ``num_cpus``: runs whose
    ``done.json`` is there are skipped, the others run with ``resume=True``. Logs a line per run when it
    starts, advances (at most every ``progress_s`` s) and finishes, and an overall bar; ``hook("training")``
    after each report while runs are left. Returns each run's ``done.json`` record (with ``skipped``) by
    name; failures are raised together once every other run has ended."""
    outcomes: dict[str, dict[str, Any]] = {}
    todo: list[RunSpec] = []
    for spec in specs:
        done = read_done(spec)
        if done is not None:
            outcomes[spec.name] = {**done, "skipped": True}
            log(f"  {spec.name:<16} skipped  finished before ({spec.run_id}, on {_node_label(done)})")
        else:
            todo.append(spec)
    total_steps = sum(s.total_steps for s in specs)
    handles = [backend.submit(train_job, (spec, session), f"run {spec.name}", spec.num_cpus) for spec in todo]
    spec_of = dict(zip(map(id, handles), todo, strict=True))
    pending = list(handles)
    shown: dict[str, tuple[int, int, str | None]] = {}
    last_bar: tuple[int, int] | None = None
    errors: list[HapticsimError] = []
    t0 = time.perf_counter()
    next_report = t0
    while pending:
        finished = backend.wait(pending, timeout=max(0.05, min(progress_s, next_report - time.perf_counter())))
        for h in finished:
            pending.remove(h)
            spec = spec_of[id(h)]
            try:
                done = backend.result(h, f"run {spec.name}")
            except HapticsimError as exc:
                errors.append(exc)
                log(f"  {spec.name:<16} FAILED   {exc}")
                continue
            outcomes[spec.name] = {**done, "skipped": False}
            p = read_progress(spec.run_dir)
            log(_progress_line(spec, p, "finished") + f"  retries {done['retries']}  {done['wall_s']:.1f} s")
        now = time.perf_counter()
        if finished or now >= next_report:
            next_report = now + progress_s
            steps = sum(outcomes[s.name]["total_steps"] for s in specs if s.name in outcomes)
            for h in pending:
                spec = spec_of[id(h)]
                p = read_progress(spec.run_dir)
                key = (p.steps, p.episodes, p.node)
                if p.node is not None and shown.get(spec.name) != key:
                    shown[spec.name] = key
                    log(_progress_line(spec, p, "running"))
                steps += min(p.steps, spec.total_steps)
            if last_bar != (len(outcomes), steps):  # the overall bar, when it moved
                last_bar = (len(outcomes), steps)
                log(f"[train] {_bar(steps / max(1, total_steps))} {len(outcomes)}/{len(specs)} runs finished, "
                    f"{steps}/{total_steps} steps, {now - t0:.0f} s")
            if hook is not None and pending:
                hook("training")
    _raise_collected(errors)
    return outcomes
