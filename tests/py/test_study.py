"""`hapticsim-train reproduce --preset smoke` runs end to end and writes every table and figure."""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import socket
import subprocess
import sys
from pathlib import Path

import pytest
from PIL import Image

from hapticsim.cli import main
from hapticsim.il.config import load_config
from hapticsim.study import PRESETS

ROOT = Path(__file__).resolve().parents[2]
CONFIGS = ROOT / "python" / "hapticsim" / "configs"


RUNS = {"force_1": "force", "visual_1": "visual", "rl": "rl", "force_baseline": "force-baseline",
        "visual_baseline": "visual-baseline"}
RUN_FIELDS = {"group", "deterministic", "success_c1", "success_c2", "mean_length_c1", "mean_length_c2", "run_id",
              "node", "retries"}
CLI = Path(sys.executable).parent / "hapticsim-train"


def _reproduce_from(cwd: Path) -> subprocess.CompletedProcess[str]:
    """The installed command from a folder outside the checkout, on its defaults (the shipped paper config)."""
    return subprocess.run([str(CLI), "reproduce", "--preset", "smoke", "--workers", "1", "--out", "results"],
                          cwd=cwd, capture_output=True, text=True, timeout=600, check=False)


def test_reproduce_smoke_writes_every_table_and_figure(tmp_path: Path) -> None:
    """What the smoke preset must produce, run as a new user would: the installed command, from another folder,
    without --config (the shipped paper configuration). Its numbers are fixed by the physics: 16-step
    episodes (0.32 s) cannot reach the pad from a start 0.4-1.0 m away at the handle's 0.43 m/s, so every
    episode is truncated with Eq. 11's 16 x (-1/16) = -1 when nothing is touched, and every success rate is 0."""
    result = _reproduce_from(tmp_path)
    assert result.returncode == 0, result.stderr
    out = tmp_path / "results" / "smoke"
    log = result.stdout
    for line in ("[1/4] collecting 1 demonstrations per group", "[2/4] training 5 runs of 128 steps on 1 worker(s)",
                 "[3/4] evaluating every run over 4 trials in conditions 1 and 2", "[4/4] writing tables and figures",
                 f"results written to {Path('results') / 'smoke'}"):
        assert line in log, line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results"]  # nothing written beside it

    # The configuration every run used: the shipped paper.yaml with the smoke preset's overrides.
    config = load_config(out / "config.yaml")
    smoke = PRESETS["smoke"]
    assert config.hapticsim.max_episode_steps == smoke.max_episode_steps == 16
    assert config.hapticsim.distance_obs == "scalar"
    assert {name: s.max_steps for name, s in config.behaviors.items()} == {"PipeInsertion": 128}

    for n, stem in ((2, "force_condition1"), (3, "visual_condition1"), (4, "force_condition2"),
                    (5, "visual_condition2")):
        with (out / f"table{n}_{stem}.csv").open() as fh:
            rows = list(csv.reader(fh))
        assert len(rows) >= 2 and all(len(row) == len(rows[0]) for row in rows), (n, rows)
        assert (out / f"table{n}_{stem}.md").read_text().startswith(f"**Table {n}.**")
    for fig in ("fig6_reward_curves", "fig7_group_distribution", "fig8_lengths_condition1",
                "fig9_lengths_condition2"):
        with Image.open(out / f"{fig}.png") as im:
            assert im.size[0] > 200 and im.size[1] > 200

    summary = json.loads((out / "summary.json").read_text(), parse_constant=_refuse)  # strict JSON: no NaN
    assert set(summary) == {"preset", "seed", "steps_per_run", "trials", "wall_time_s", "backend", "storage", "runs"}
    assert (summary["preset"], summary["seed"], summary["steps_per_run"], summary["trials"]) == ("smoke", 0, 128, 4)
    assert (summary["backend"], summary["storage"]) == ("local", str(Path("results") / "smoke"))
    assert summary["wall_time_s"] > 0
    assert set(summary["runs"]) == set(RUNS)
    for run, fields in summary["runs"].items():
        assert set(fields) == RUN_FIELDS, run
        assert fields["group"] == RUNS[run]
        assert fields["deterministic"] is False  # paper.yaml: ML-Agents' default, sampled actions
        assert (fields["success_c1"], fields["success_c2"]) == (0.0, 0.0), run
        assert (fields["mean_length_c1"], fields["mean_length_c2"]) == (None, None), run  # no successful trial
        assert fields["run_id"].startswith(f"{run}-") and len(fields["run_id"]) == len(run) + 13, run
        assert (fields["node"], fields["retries"]) == (socket.gethostname(), 0), run
    run_dirs = {run: out / "runs" / fields["run_id"] for run, fields in summary["runs"].items()}
    assert sorted(p.name for p in (out / "runs").iterdir()) == sorted(p.name for p in run_dirs.values())

    with (out / "results.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert sorted((r["run"], r["condition"]) for r in rows) == sorted((run, c) for run in RUNS for c in "12")
    for r in rows:
        assert (r["trials"], r["successes"], r["success_rate"]) == ("4", "0", "0.0000")
        assert float(r["success_rate"]) == summary["runs"][r["run"]][f"success_c{r['condition']}"]

    for group in ("force", "visual"):
        assert [p.name for p in (out / "demos" / group).iterdir()] == ["demo_000.hsdemo"]
    for run in RUNS:
        assert (run_dirs[run] / "final_model.zip").is_file()
        done = json.loads((run_dirs[run] / "done.json").read_text())
        assert (done["run_id"], done["total_steps"], done["attempts"], done["retries"]) == (
            run_dirs[run].name, 128, 1, 0)
        with (run_dirs[run] / "episodes.csv").open() as fh:
            episodes = list(csv.DictReader(fh))
        # 2 environments x 64 steps each, reset at each 64-step checkpoint: 4 episodes each, all truncated.
        assert [int(e["step"]) for e in episodes] == [32, 32, 64, 64, 96, 96, 128, 128], run
        assert {(e["length"], e["success"]) for e in episodes} == {("16", "0")}, run
        # Eq. 11 without success: each step gives -2/16, -1/16 or 0.
        assert all(-2.0 - 1e-9 <= float(e["reward"]) <= 1e-9 for e in episodes), run

    # progress: a line per run when it finishes (steps, success rate, node) and the overall bar
    for run in RUNS:
        assert f"  {run:<16} finished {128:>9}/128 steps  success 0.00 (8 episodes)  node {socket.gethostname()}" in log
    assert "[train] [########################] 5/5 runs finished, 640/640 steps" in log

    # Re-running continues: demonstrations and finished runs are kept and not run again (their logs show
    # no new attempt), evaluation is redone and, seeded, gives the same figures.
    kept = {p: p.read_bytes() for p in (*out.glob("demos/*/*.hsdemo"), *out.glob("runs/*/final_model.zip"),
                                        *out.glob("runs/*/run.log"), *out.glob("runs/*/done.json"))}
    assert len(kept) == 2 + 3 * len(RUNS)
    again = _reproduce_from(tmp_path)
    assert again.returncode == 0, again.stderr
    assert all(p.read_bytes() == data for p, data in kept.items())
    for run, fields in summary["runs"].items():
        assert f"  {run:<16} skipped  finished before ({fields['run_id']}, on {socket.gethostname()})" in again.stdout
    second = json.loads((out / "summary.json").read_text())
    assert {k: v for k, v in second.items() if k != "wall_time_s"} == {
        k: v for k, v in summary.items() if k != "wall_time_s"}


def _refuse(constant: str) -> None:
    raise AssertionError(f"summary.json holds {constant}, which is not JSON")


def test_reproduce_smoke_with_the_guided_config(tmp_path: Path) -> None:
    """The shipped guided configuration (named, not a path): every run observes the lateral layout, the force
    runs are initialised by behavioural cloning, the visual runs use their own behavior without pretraining;
    the preset reaches every behavior; --distance-obs overrides the configuration's layout."""
    from hapticsim.eval.evaluate import load_policy
    from hapticsim.study import _preset_config

    assert main(["reproduce", "--preset", "smoke", "--config", "guided",
                 "--out", str(tmp_path), "--workers", "1"]) == 0
    out = tmp_path / "smoke"
    config = load_config(out / "config.yaml")
    assert config.hapticsim.distance_obs == "lateral" and config.guidance.bc_pretrain_updates == 1000
    ids = json.loads((out / "summary.json").read_text())["runs"]
    dims = {run: load_policy(out / "runs" / ids[run]["run_id"]).obs_dim for run in ("force_1", "visual_1", "rl")}
    assert dims == {"force_1": 9, "visual_1": 259, "rl": 3}
    from hapticsim.il.train import find_checkpoints

    used = {}
    summary = json.loads((out / "summary.json").read_text())
    for run in ("force_1", "visual_1", "rl", "force_baseline", "visual_baseline"):
        run_dir = out / "runs" / summary["runs"][run]["run_id"]
        manifest = json.loads((find_checkpoints(run_dir)[-1][1] / "manifest.json").read_text())
        used[run] = (manifest["behavior"], manifest["bc_pretrain_updates"])
    assert used == {"force_1": ("PipeInsertion", 1000), "visual_1": ("PipeInsertionVisual", 0),
                    "rl": ("PipeInsertion", 0), "force_baseline": ("PipeInsertion", 0),
                    "visual_baseline": ("PipeInsertionVisual", 0)}
    smoke = PRESETS["smoke"]
    for settings in (*config.behaviors.values(), config.default_settings):
        assert settings is not None and settings.max_steps == smoke.total_steps
        assert settings.hyperparameters.buffer_size == smoke.buffer_size
    # --distance-obs reaches the configuration every run is trained and evaluated with.
    guided = load_config(CONFIGS / "guided.yaml")
    assert _preset_config(guided, PRESETS["smoke"], "scalar").hapticsim.distance_obs == "scalar"
    assert _preset_config(guided, PRESETS["smoke"]).hapticsim.distance_obs == "lateral"
    with pytest.raises(SystemExit):
        main(["reproduce", "--preset", "smoke", "--distance-obs", "vector"])


def test_reproduce_rejects_bad_arguments(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(["reproduce", "--preset", "huge"])
    assert main(["reproduce", "--preset", "smoke", "--workers", "0", "--out", str(tmp_path)]) == 2
    assert "workers" in capsys.readouterr().err
    assert main(["reproduce", "--preset", "smoke", "--address", "auto", "--out", str(tmp_path)]) == 2
    assert "address: only with backend ray" in capsys.readouterr().err
    assert main(["reproduce", "--preset", "smoke", "--cpus-per-run", "0", "--out", str(tmp_path)]) == 2
    assert "cpus_per_run" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["reproduce", "--preset", "smoke", "--backend", "dask"])


def test_the_package_and_the_local_pool_do_not_import_ray(tmp_path: Path) -> None:
    """In a fresh interpreter: the package, its command line and a job on the local pool leave Ray unloaded."""
    code = (
        "import sys, pathlib\n"
        "import hapticsim, hapticsim.cli, hapticsim.study, hapticsim.study.backends as b, hapticsim.study.runs as r\n"
        "hapticsim.cli.build_parser()\n"
        f"p = pathlib.Path({str(tmp_path)!r}) / 'f'; p.write_bytes(b'x')\n"
        "with b.LocalPool(workers=2) as pool:\n"
        "    assert b.map_jobs(pool, r.file_sha256, [(str(p),)], ['job']) == [r.file_sha256(p)]\n"
        "print(sorted(m for m in sys.modules if m == 'ray' or m.startswith('ray.')))\n")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=False)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "[]"


def test_backend_ray_without_ray_installed_is_a_one_line_error(tmp_path: Path) -> None:
    """Refused before any work (nothing written), naming the extra to install."""
    code = ("import sys\n"
            "sys.modules['ray'] = None  # as if the ray extra were not installed\n"
            "from hapticsim.cli import main\n"
            f"sys.exit(main(['reproduce', '--preset', 'smoke', '--backend', 'ray', '--out', {str(tmp_path)!r}]))\n")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=False)
    assert result.returncode == 2, result.stderr
    assert result.stderr == ('hapticsim-train: error: backend ray: Ray is not installed '
                             '(pip install "hapticsim[ray]")\n')
    assert list(tmp_path.iterdir()) == []


def test_a_study_interrupted_on_the_local_pool_resumes(tmp_path: Path) -> None:
    """Ctrl-C of the driver (KeyboardInterrupt from its log) after the first run has finished: re-running
    skips that run, runs the others and ends with the same summary as a study that was not interrupted
    (test_reproduce_smoke_writes_every_table_and_figure checks that one's figures)."""
    from hapticsim.study import reproduce

    def stop(line: str) -> None:
        if line.split()[1:2] == ["finished"]:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        reproduce("smoke", out_root=tmp_path, workers=1, log=stop)
    first = [p.parent.name for p in (tmp_path / "smoke" / "runs").glob("*/done.json")]
    assert len(first) == 1 and not (tmp_path / "smoke" / "summary.json").exists()
    lines: list[str] = []
    reproduce("smoke", out_root=tmp_path, workers=1, log=lines.append)
    assert [ln.split()[0] for ln in lines if ln.split()[1:2] == ["skipped"]] == [first[0].rsplit("-", 1)[0]]
    assert len([ln for ln in lines if ln.split()[1:2] == ["finished"]]) == len(RUNS) - 1
    summary = json.loads((tmp_path / "smoke" / "summary.json").read_text())
    assert set(summary["runs"]) == set(RUNS)
    assert all((f["success_c1"], f["retries"]) == (0.0, 0) for f in summary["runs"].values())


def test_cli_offers_every_preset_and_budget_is_the_paper_with_one_demo() -> None:
    # The CLI lists the presets literally (its imports are lazy); it must offer exactly study.PRESETS.
    from hapticsim.cli import build_parser

    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    preset = next(a for a in sub.choices["reproduce"]._actions if a.dest == "preset")
    assert sorted(preset.choices) == sorted(PRESETS)
    budget, paper = PRESETS["budget"], PRESETS["paper"]
    assert budget == dataclasses.replace(paper, demos_per_group=1, poor=())


def test_num_cpus_comes_from_the_config_and_the_flag_overrides_it(tmp_path: Path) -> None:
    """study.num_cpus of the configuration sets each run's torch threads; --cpus-per-run overrides it. The count
    is part of a run's result (torch's reductions split by thread), so of its id: a configuration without the
    study section, or with its default, keeps the text and so the run ids it had before the section existed."""
    from hapticsim import configs
    from hapticsim.il.config import ConfigError, dump_config, load_config_text
    from hapticsim.study import _preset_config

    paper = (CONFIGS / "paper.yaml").read_text()
    assert "study:" not in dump_config(load_config(configs.resolve("paper")))
    two = tmp_path / "two.yaml"
    two.write_text(paper + "study:\n  num_cpus: 2\n")
    assert load_config(two).study.num_cpus == 2
    for bad, message in (("0", "must be positive, got 0"), ("true", "expected an integer"),
                         ("2000", "must be at most 1024")):
        with pytest.raises(ConfigError, match=f"^study.num_cpus: {message}"):
            load_config_text(paper + f"study:\n  num_cpus: {bad}\n")
    with pytest.raises(ConfigError, match=r"^study.cpus: unknown key \(did you mean num_cpus\?\)"):
        load_config_text(paper + "study:\n  cpus: 2\n")

    assert main(["reproduce", "--preset", "smoke", "--config", str(two), "--workers", "1", "--out",
                 str(tmp_path / "config")]) == 0
    assert main(["reproduce", "--preset", "smoke", "--config", str(two), "--cpus-per-run", "1", "--workers", "1",
                 "--out", str(tmp_path / "flag")]) == 0
    default_text = dump_config(_preset_config(load_config(configs.resolve("paper")), PRESETS["smoke"]))
    ids = {}
    for where, threads in (("config", 2), ("flag", 1)):
        out = tmp_path / where / "smoke"
        assert load_config(out / "config.yaml").study.num_cpus == threads
        summary = json.loads((out / "summary.json").read_text())
        ids[where] = {run: fields["run_id"] for run, fields in summary["runs"].items()}
        for run_id in ids[where].values():
            done = json.loads((out / "runs" / run_id / "done.json").read_text())
            assert (done["torch_threads"], done["ray_cpus"]) == (threads, None), (where, run_id)
    # the flag's 1 is the default: the configuration text, so the run ids, of the shipped paper configuration
    assert (tmp_path / "flag" / "smoke" / "config.yaml").read_text() == default_text
    assert all(ids["config"][run] != ids["flag"][run] for run in RUNS)


def test_runs_on_two_threads_are_not_forked_from_a_process_whose_openmp_pool_ran(tmp_path: Path) -> None:
    """A fork copies OpenMP's pool state but not its threads: a run on 2 torch threads forked after the
    driver ran torch on 2 threads hung in its first parallel region. The pool spawns those workers."""
    config = tmp_path / "two.yaml"
    config.write_text((CONFIGS / "paper.yaml").read_text() + "study:\n  num_cpus: 2\n")
    code = f"""
import sys, torch
from hapticsim.study.backends import pool_start_method
assert "ray" not in sys.modules and pool_start_method(1) is None and pool_start_method(2) == "spawn"
torch.set_num_threads(2)
torch.linalg.qr(torch.randn(256, 256))  # the driver's OpenMP pool runs
from hapticsim.cli import main
sys.exit(main(["reproduce", "--preset", "smoke", "--config", {str(config)!r}, "--workers", "1",
               "--out", {str(tmp_path / "out")!r}]))
"""
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600, check=False)
    assert result.returncode == 0, result.stderr[-2000:]
    assert json.loads((tmp_path / "out" / "smoke" / "summary.json").read_text())["runs"]
