"""The study on Ray (issue 14): the same bits as the local pool, a killed worker retried and resumed from its
checkpoint, an interrupted study restarted that skips its finished runs, bad input reported and not retried.

One Ray instance for the module (``ray.init(address="local", num_cpus=2)``: two logical CPUs, whatever the
machine has; "local": a new instance, not one found running on the machine). The study is the smoke preset
with 512 steps per run (checkpoints at 128, 256, 320, 448 and 512), so that a run has time to be killed
between its first checkpoint and its end; demonstrations are collected once and copied.
"""

from __future__ import annotations

import dataclasses
import io
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
import zipfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

ray = pytest.importorskip("ray")

import torch  # noqa: E402
from study_fixtures import collect_study_demos  # noqa: E402

from hapticsim.errors import UsageError  # noqa: E402
from hapticsim.study import PRESETS, reproduce  # noqa: E402
from hapticsim.study.backends import LocalPool, RayBackend, train_all  # noqa: E402
from hapticsim.study.runs import RunInputError, RunSpec, read_attempts  # noqa: E402

PRESET = dataclasses.replace(PRESETS["smoke"], total_steps=512)
RUNS = ("force_1", "visual_1", "rl", "force_baseline", "visual_baseline")
ROOT = Path(__file__).resolve().parents[2]
PROVENANCE = ("node", "retries")  # where a run ran and how often: not part of its result


@pytest.fixture(scope="module", autouse=True)
def ray_instance() -> Iterator[None]:
    ray.init(address="local", num_cpus=2, include_dashboard=False, logging_level="WARNING")
    yield
    ray.shutdown()


@pytest.fixture(scope="module")
def demos(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A storage folder holding the study's demonstrations only (collected once; collect keeps them)."""
    return collect_study_demos(tmp_path_factory.mktemp("demos"), PRESET.demos_per_group)


def _study(root: Path, demos: Path, backend: Any = "ray", log: Any = None, **kw: Any) -> tuple[Path, list[str]]:
    lines: list[str] = []
    if not (root / "demos").exists():
        shutil.copytree(demos / "demos", root / "demos")

    def record(line: str) -> None:
        lines.append(line)
        if log is not None:
            log(line)

    out = reproduce(PRESET, out_root=root, name="study", backend=backend, workers=2, log=record, progress_s=0.5,
                    storage=root, **kw)
    return out, lines


def _summary(out: Path) -> dict[str, Any]:
    return json.loads((out / "summary.json").read_text())


def _results(summary: dict[str, Any]) -> dict[str, Any]:
    """The summary less what says where and how long it ran."""
    runs = {run: {k: v for k, v in fields.items() if k not in PROVENANCE} for run, fields in summary["runs"].items()}
    rest = {k: v for k, v in summary.items() if k not in ("wall_time_s", "backend", "storage", "runs")}
    return {**rest, "runs": runs}


def _policy(run_dir: Path) -> dict[str, torch.Tensor]:
    with zipfile.ZipFile(run_dir / "final_model.zip") as z:
        return torch.load(io.BytesIO(z.read("policy.pth")), weights_only=True)


def _run_dirs(out: Path) -> dict[str, Path]:
    summary = _summary(out)
    return {run: Path(summary["storage"]) / "runs" / summary["runs"][run]["run_id"] for run in summary["runs"]}


def _assert_same_runs(a: Path, b: Path) -> None:
    """Per-run results bit for bit: final policy parameters, episodes.csv, evaluation figures."""
    assert _results(_summary(a)) == _results(_summary(b))
    dirs_a, dirs_b = _run_dirs(a), _run_dirs(b)
    assert sorted(dirs_a) == sorted(RUNS)
    for run in RUNS:
        assert dirs_a[run].name == dirs_b[run].name, run  # same content hash
        pa, pb = _policy(dirs_a[run]), _policy(dirs_b[run])
        assert pa.keys() == pb.keys()
        for key in pa:
            assert torch.equal(pa[key], pb[key]), (run, key)
        assert (dirs_a[run] / "episodes.csv").read_text() == (dirs_b[run] / "episodes.csv").read_text(), run
    assert (a / "results.csv").read_text() == (b / "results.csv").read_text()


@pytest.fixture(scope="module")
def local_study(tmp_path_factory: pytest.TempPathFactory, demos: Path) -> Path:
    out, _ = _study(tmp_path_factory.mktemp("local"), demos, backend="local")
    return out


@pytest.fixture(scope="module")
def ray_study(tmp_path_factory: pytest.TempPathFactory, demos: Path) -> tuple[Path, list[str]]:
    return _study(tmp_path_factory.mktemp("ray"), demos)


def test_ray_gives_the_local_pools_results_bit_for_bit(local_study: Path, ray_study: tuple[Path, list[str]]) -> None:
    out, lines = ray_study
    _assert_same_runs(local_study, out)
    summary = _summary(out)
    assert (summary["backend"], _summary(local_study)["backend"]) == ("ray", "local")
    node_ids = {n["NodeID"] for n in ray.nodes() if n["Alive"]}
    for run, fields in summary["runs"].items():
        assert fields["retries"] == 0, run
        host, node_id = fields["node"].split("/")
        assert any(n.startswith(node_id) for n in node_ids), (run, fields["node"])
        done = json.loads((_run_dirs(out)[run] / "done.json").read_text())
        assert done["node_id"] in node_ids and done["attempts"] == 1
        assert (done["torch_threads"], done["ray_cpus"]) == (1, 1), run  # study.num_cpus, 1 by default
    # progress: one "finished" line per run with its steps, success rate and node, and the overall bar; while
    # runs train, "running" lines with their steps so far and node (at most every progress_s = 0.5 s here, so
    # a run that starts and ends between two reports has none: at least one of the five has)
    running = [ln.split() for ln in lines if ln.split()[1:2] == ["running"]]
    assert running, "\n".join(lines)
    for fields in running:
        assert fields[0] in RUNS and fields[2].endswith("/512") and fields[-2] == "node", fields
        assert 0 <= int(fields[2].split("/")[0]) <= 512 and fields[-1] == summary["runs"][fields[0]]["node"], fields
    text = "\n".join(lines)
    assert "training 5 runs of 512 steps on Ray at a local Ray instance (2 CPUs, 1 node(s), 1 per run)" in text
    for run in RUNS:
        finished = [ln for ln in lines if ln.split()[:2] == [run, "finished"]]
        assert len(finished) == 1, (run, text)
        assert "512/512 steps" in finished[0] and "success 0.00" in finished[0], finished[0]
        assert f"node {summary['runs'][run]['node']}" in finished[0]
    bars = [ln for ln in lines if ln.startswith("[train] [")]
    assert bars and bars[-1].startswith("[train] [########################] 5/5 runs finished, 2560/2560 steps")


def test_a_killed_worker_is_retried_and_resumed_from_its_checkpoint(
        tmp_path: Path, demos: Path, local_study: Path) -> None:
    """SIGKILL of the process running force_1, once its first checkpoint is written: Ray runs the task
    again, which resumes from that checkpoint; the study ends with the uninterrupted results."""
    killed: dict[str, Any] = {}

    def killer() -> None:
        deadline = time.monotonic() + 300
        while time.monotonic() < deadline and not killed:
            for run_dir in (tmp_path / "runs").glob("force_1-*"):
                ckpts = [p for p in (run_dir / "checkpoints").glob("step-*") if not p.name.endswith(".tmp")]
                if ckpts and not (run_dir / "done.json").exists():
                    pid = int((run_dir / "worker.pid").read_text())
                    os.kill(pid, signal.SIGKILL)
                    killed.update(pid=pid, step=min(int(p.name[5:]) for p in ckpts), run_dir=run_dir)
                    return
            time.sleep(0.01)

    thread = threading.Thread(target=killer, daemon=True)
    thread.start()
    out, lines = _study(tmp_path, demos)
    thread.join(timeout=5)
    assert killed, "force_1 finished before it could be killed"
    assert 0 < killed["step"] < 512
    _assert_same_runs(local_study, out)
    summary = _summary(out)
    assert summary["runs"]["force_1"]["retries"] == 1
    assert all(summary["runs"][run]["retries"] == 0 for run in RUNS if run != "force_1")
    attempts = read_attempts(killed["run_dir"])
    assert [a["attempt"] for a in attempts] == [1, 2] and attempts[0]["pid"] == killed["pid"]
    assert attempts[0]["resume_step"] == 0 and attempts[1]["resume_step"] >= killed["step"]
    log = (killed["run_dir"] / "run.log").read_text()
    assert f"attempt 2 on {summary['runs']['force_1']['node']}" in log
    assert f"resuming from checkpoint step-{attempts[1]['resume_step']:09d}" in log


class _Interrupt(KeyboardInterrupt):
    pass


def test_a_study_stopped_and_restarted_skips_its_finished_runs(
        tmp_path: Path, demos: Path, ray_study: tuple[Path, list[str]]) -> None:
    """Ctrl-C of the driver (a KeyboardInterrupt from its log) once two runs have finished: the running
    tasks are cancelled; the restarted study does not run the finished ones again (their logs and done.json
    are untouched), resumes or starts the others, and ends with the uninterrupted results."""
    finished: list[str] = []

    def interrupt(line: str) -> None:
        if " finished " in line and line.startswith("  "):
            finished.append(line.split()[0])
            if len(finished) == 2:
                raise _Interrupt

    with pytest.raises(_Interrupt):
        _study(tmp_path, demos, log=interrupt)
    assert not (tmp_path / "study" / "summary.json").exists()
    dirs = {p.name.rsplit("-", 1)[0]: p for p in (tmp_path / "runs").iterdir()}
    # A run still running when the interrupt came may finish before its cancellation reaches it: the runs
    # the restart must skip are those with a done.json now (at least the two the log reported).
    done_now = sorted(run for run, d in dirs.items() if (d / "done.json").exists())
    assert set(finished) <= set(done_now)
    unfinished = [run for run in RUNS if run not in done_now]
    assert unfinished, "every run finished before the interrupt: the restart checks nothing"
    kept = {run: ((dirs[run] / "done.json").read_bytes(), (dirs[run] / "run.log").read_bytes(),
                  (dirs[run] / "final_model.zip").stat().st_mtime_ns) for run in done_now}

    out, lines = _study(tmp_path, demos)
    for run, (done, log, mtime) in kept.items():
        assert (dirs[run] / "done.json").read_bytes() == done, run
        assert (dirs[run] / "run.log").read_bytes() == log, run  # no new attempt
        assert (dirs[run] / "final_model.zip").stat().st_mtime_ns == mtime, run
        assert any(ln.split()[:2] == [run, "skipped"] for ln in lines), run
    for run in unfinished:
        assert any(ln.split()[:2] == [run, "finished"] for ln in lines), run
    _assert_same_runs(ray_study[0], out)


def test_a_run_trains_on_as_many_torch_threads_as_its_cpus(tmp_path: Path) -> None:
    """study.num_cpus 2 (what --cpus-per-run 2 writes into the configuration): the Ray task reserves 2 CPUs
    and trains on 2 torch threads, whatever the backend's own default (1); the local pool's run trains on 2
    threads too, with the same bits."""
    from hapticsim import configs
    from hapticsim.il.config import StudySettings, dump_config, load_config
    from hapticsim.study import _preset_config

    config = _preset_config(load_config(configs.resolve("paper")), PRESET)
    text = dump_config(dataclasses.replace(config, study=StudySettings(num_cpus=2)))
    specs = {where: RunSpec.make("rl", "rl", text, None, 0, 64, 2, tmp_path / where) for where in ("ray", "local")}
    assert specs["ray"].num_cpus == 2
    with RayBackend() as backend:
        on_ray = train_all(backend, [specs["ray"]], "session", log=lambda _: None)["rl"]
    with LocalPool(workers=1) as pool:
        on_pool = train_all(pool, [specs["local"]], "session", log=lambda _: None)["rl"]
    assert (on_ray["torch_threads"], on_pool["torch_threads"]) == (2, 2)
    assert (on_ray["ray_cpus"], on_pool["ray_cpus"]) == (2, None)
    pa, pb = _policy(specs["ray"].run_dir), _policy(specs["local"].run_dir)
    assert pa.keys() == pb.keys() and all(torch.equal(pa[k], pb[k]) for k in pa)


def test_without_an_address_ray_starts_and_stops_a_local_instance(tmp_path: Path) -> None:
    """What --backend ray does without --address, in a fresh interpreter: a new local Ray instance with
    workers x cpus_per_run CPUs (not this module's), its jobs run there, and it is shut down at the end."""
    (tmp_path / "f").write_bytes(b"x")
    code = (
        "import ray\n"
        "from hapticsim.study.backends import make_backend, map_jobs\n"
        "from hapticsim.study.runs import file_sha256\n"
        "with make_backend('ray', workers=3) as backend:\n"
        "    print(backend.describe())\n"
        f"    print(map_jobs(backend, file_sha256, [({str(tmp_path / 'f')!r},)], ['job'])[0])\n"
        "print(ray.is_initialized())\n")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=180, check=False)
    assert result.returncode == 0, result.stderr
    from hapticsim.study.runs import file_sha256

    assert result.stdout.strip().splitlines() == [
        "Ray at a local Ray instance (3 CPUs, 1 node(s), 1 per run)", file_sha256(tmp_path / "f"), "False"]


def test_bad_input_is_reported_with_the_runs_name_and_not_retried(tmp_path: Path) -> None:
    from hapticsim import configs
    from hapticsim.il.config import dump_config, load_config
    from hapticsim.study import _preset_config

    text = dump_config(_preset_config(load_config(configs.resolve("paper")), PRESET))
    demo = tmp_path / "broken.hsdemo"
    demo.write_bytes(b"not a demonstration")
    good = RunSpec.make("rl", "rl", text, None, 0, 64, 2, tmp_path)
    bad = RunSpec.make("force_1", "force", text, demo, 1, 64, 2, tmp_path)
    with RayBackend(max_retries=3) as backend, pytest.raises(RunInputError, match=r"^run force_1 \(") as err:
        train_all(backend, [bad, good], "session", log=lambda _: None)
    assert "broken.hsdemo" in str(err.value)
    assert len(read_attempts(bad.run_dir)) == 1  # not retried
    assert (good.run_dir / "done.json").is_file()  # the other run was not given up
    # the local pool reports it the same way
    with LocalPool(workers=1) as pool, pytest.raises(RunInputError, match=r"^run force_1 \("):
        train_all(pool, [bad], "session", log=lambda _: None)


def test_a_driver_joins_a_running_cluster_by_its_address(tmp_path: Path) -> None:
    """What --address does: another process (a fresh interpreter) connects to this module's Ray instance and
    runs its jobs there."""
    address = ray.get_runtime_context().gcs_address
    (tmp_path / "f").write_bytes(b"x")
    code = (
        "import sys\n"
        "from hapticsim.study.backends import make_backend, map_jobs\n"
        "from hapticsim.study.runs import file_sha256\n"
        f"with make_backend('ray', address={address!r}) as backend:\n"
        "    print(backend.describe())\n"
        f"    print(map_jobs(backend, file_sha256, [({str(tmp_path / 'f')!r},)], ['job'])[0])\n")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=False)
    assert result.returncode == 0, result.stderr
    lines = result.stdout.strip().splitlines()
    assert lines[0] == f"Ray at {address} (2 CPUs, 1 node(s), 1 per run)"
    from hapticsim.study.runs import file_sha256

    assert lines[1] == file_sha256(tmp_path / "f")


def test_a_wrong_address_fails_before_any_work_naming_the_flag(tmp_path: Path) -> None:
    """issue 14: --address bogus:1 used to collect the demonstrations and then hang in ray.init for many
    minutes. Now it is a one-line usage error (exit status 2) naming --address and the value, and nothing is
    written; the subprocess timeout bounds it (a hang fails the test)."""
    closed = socket.socket()
    closed.bind(("0.0.0.0", 0))
    port = closed.getsockname()[1]
    closed.close()
    for address, reason in {"bogus:1": "Name or service not known", f"127.0.0.1:{port}": "Connection refused",
                            "bogus": "expected auto or HOST:PORT"}.items():
        out = tmp_path / address.replace(":", "_")
        result = subprocess.run(
            [sys.executable, "-m", "hapticsim.cli", "reproduce", "--preset", "smoke", "--backend", "ray",
             "--address", address, "--out", str(out)], capture_output=True, text=True, timeout=60, check=False)
        assert result.returncode == 2, (address, result.stderr)
        assert result.stderr.startswith("hapticsim-train: error: --address: "), (address, result.stderr)
        assert result.stderr.count("\n") == 1, result.stderr  # one line, no Ray retry messages
        assert repr(address) in result.stderr and reason in result.stderr, (address, result.stderr)
        assert not out.exists(), address  # no demonstrations, no results folder


def test_the_address_check_refuses_what_is_not_a_ray_cluster() -> None:
    """In this process (Ray imported): a port that accepts connections but never answers is refused within
    the probe's timeout, a port out of range and a closed port at once; this module's instance passes, as
    its address and as "auto" (RAY_ADDRESS); the library names its own argument."""
    from hapticsim.study.backends import check_ray_address

    address = ray.get_runtime_context().gcs_address
    assert check_ray_address(address) == address
    with pytest.MonkeyPatch.context() as env:
        env.setenv("RAY_ADDRESS", address)
        assert check_ray_address("auto") == address
    with socket.socket() as mute:
        mute.bind(("0.0.0.0", 0))  # every address of this machine: Ray reads 127.0.0.1 as the node's
        mute.listen(8)
        with pytest.raises(UsageError, match=r"^--address: cannot connect to a Ray cluster at '127\.0\.0\.1:\d+' "
                                             r"\(no Ray GCS there: no Ray GCS answered within 3 s\)$"):
            check_ray_address(f"127.0.0.1:{mute.getsockname()[1]}", name="--address", probe_timeout_s=3)
    with pytest.raises(UsageError, match=r"^address: expected auto or HOST:PORT .*got 'bogus:99999'$"):
        check_ray_address("bogus:99999")
    with pytest.raises(UsageError, match=r"^address: cannot connect to a Ray cluster at 'bogus:1' "):
        RayBackend(address="bogus:1")


def test_a_wrong_address_of_the_learning_benchmark_fails_before_any_work(tmp_path: Path) -> None:
    out = tmp_path / "learning"
    result = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "learning.py"), "--backend", "ray",
                             "--address", "bogus:1", "--out", str(out)],
                            capture_output=True, text=True, timeout=60, check=False)
    assert result.returncode == 2, result.stderr
    assert result.stderr.strip().splitlines()[-1].startswith(
        "learning.py: error: --address: cannot connect to a Ray cluster at 'bogus:1' ("), result.stderr
    assert not out.exists()


def test_the_learning_benchmark_through_ray_gives_the_local_pools_runs(tmp_path: Path, demos: Path) -> None:
    """benchmarks/learning.py --backend ray --address (this module's instance) end to end, tiny settings (the
    smoke preset's PPO buffers, 128 steps per run, 2 trials): every run's final model and evaluation are those of
    the same command on the local pool."""
    from hapticsim import configs
    from hapticsim.il.config import dump_config, load_config
    from hapticsim.study import _preset_config

    config = tmp_path / "tiny.yaml"
    config.write_text(dump_config(_preset_config(load_config(configs.resolve("paper")), PRESET)))
    address = ray.get_runtime_context().gcs_address
    runs: dict[str, dict[str, Path]] = {}
    per_run: dict[str, Any] = {}
    for backend, extra in (("local", []), ("ray", ["--address", address])):
        out = tmp_path / backend
        shutil.copytree(demos / "demos", out / "demos")  # learning.py collects the same (seeds 0 and 1000)
        result = subprocess.run(
            [sys.executable, str(ROOT / "benchmarks" / "learning.py"), "--steps", "128", "--seeds", "1", "--trials",
             "2", "--groups", "force", "rl", "--config", str(config), "--out", str(out), "--backend", backend, *extra],
            capture_output=True, text=True, timeout=600, check=False)
        assert result.returncode == 0, result.stderr
        lines = result.stdout.strip().splitlines()
        where = f"Ray at {address} (2 CPUs, 1 node(s), 1 per run)" if backend == "ray" else "2 worker(s)"
        assert lines[0] == f"training 2 runs of 128 steps on {where}", lines[0]
        assert json.loads(lines[-1])["env_steps"] == 128
        per_run[backend] = json.loads((out / "per_run.json").read_text())
        runs[backend] = {d.name: d for d in sorted((out / "runs").iterdir())}
        for run_dir in runs[backend].values():
            done = json.loads((run_dir / "done.json").read_text())
            assert done["ray_cpus"] == (1 if backend == "ray" else None), run_dir
    assert sorted(n.rsplit("-", 1)[0] for n in runs["ray"]) == ["force_0", "rl_0"]
    assert sorted(runs["ray"]) == sorted(runs["local"])  # the same run ids (content hashes)
    for name, run_dir in runs["ray"].items():  # the same final parameters, bit for bit
        pa, pb = _policy(run_dir), _policy(runs["local"][name])
        assert pa.keys() == pb.keys() and all(torch.equal(pa[k], pb[k]) for k in pa), name
    assert per_run["ray"] == per_run["local"] and sorted(per_run["ray"]) == ["force_0", "rl_0"]
