"""Shared set-up of the training-run tests (test_il_train.py, test_il_train_midepisode.py, test_train_6d.py): a tiny
configuration, the demonstrations, a run folder's configuration, reading a run's results, and a run killed with
SIGKILL after its first checkpoint."""

from __future__ import annotations

import csv
import io
import os
import shutil
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import pytest
import torch

import hapticsim
from hapticsim.il.train import RunResult, find_checkpoints

# The folder holding the hapticsim the tests imported (site-packages in CI, the source tree in development),
# so the subprocess runs the same build.
PYTHON_DIR = Path(hapticsim.__file__).resolve().parents[1]

_demos: dict[str, Path] = {}


def tiny_training_config(hapticsim: str, *, behavioral_cloning: str = "steps: 0, batch_size: 32",
                         max_steps: int = 128, time_horizon: int = 8, keep_checkpoints: int = 3,
                         summary_freq: int | None = None, bc_pretrain_updates: int = 3) -> str:
    """A tiny guided configuration's YAML: PPO + GAIL + BC on 16-unit networks, a 64-step rollout and a checkpoint
    every 64 steps, ``hapticsim:`` the given flow mapping (e.g. ``"{obs_mode: force, condition: 1}"``)."""
    summary = "" if summary_freq is None else f"\n    summary_freq: {summary_freq}"
    return f"""
behaviors:
  PipeInsertion:
    trainer_type: ppo
    hyperparameters: {{batch_size: 32, buffer_size: 64, learning_rate: 3.0e-4, num_epoch: 1}}
    network_settings: {{hidden_units: 16, num_layers: 2, normalize: true}}
    reward_signals:
      extrinsic: {{strength: 1.0, gamma: 0.99}}
      gail: {{strength: 0.01, gamma: 0.99, demo_path: demos/, use_actions: true,
             network_settings: {{hidden_units: 16, num_layers: 2}}}}
    behavioral_cloning: {{demo_path: demos/, strength: 1.0, {behavioral_cloning}}}
    max_steps: {max_steps}
    time_horizon: {time_horizon}{summary}
    keep_checkpoints: {keep_checkpoints}
    checkpoint_interval: 64
hapticsim: {hapticsim}
guidance: {{bc_pretrain_updates: {bc_pretrain_updates}}}
"""


def run_setup(tmp_path_factory: pytest.TempPathFactory, name: str, config_text: str) -> tuple[Path, Path]:
    """(configuration file holding ``config_text``, demonstration folder) for a module's runs, on one torch
    thread. The two demonstrations of the simulated expert are collected once per session."""
    from hapticsim.dci.collect import collect

    torch.set_num_threads(1)
    demos = _demos.get("demos")
    if demos is None or not demos.is_dir():
        demos = tmp_path_factory.mktemp("train-demos") / "demos"
        collect(demos, demos=2, progress=False)
        _demos["demos"] = demos
    config = tmp_path_factory.mktemp(name) / "config.yaml"
    config.write_text(config_text)
    return config, demos


def policy_params(model_zip: Path) -> dict[str, torch.Tensor]:
    """The policy's state dict in an SB3 model zip."""
    with zipfile.ZipFile(model_zip) as z:
        return torch.load(io.BytesIO(z.read("policy.pth")), weights_only=True)


def episodes(path: Path) -> list[list[str]]:
    """The rows of an ``episodes.csv``, header included."""
    with open(path, newline="") as fh:
        return list(csv.reader(fh))


def kill_after_first_checkpoint(config: Path, demos: Path, run: Path, seed: int, total: int) -> int:
    """Start ``hapticsim-train train`` (force group) in a subprocess, SIGKILL it once its first checkpoint
    exists, and remove any later checkpoint it managed to write, so that a resume always continues from the
    first (the killed process's ``episodes.csv`` rows past it stay: the resume must cut them). Returns the
    first checkpoint's step."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(PYTHON_DIR), os.environ.get("PYTHONPATH", "")]),
           "OMP_NUM_THREADS": "1"}
    cmd = [sys.executable, "-c", "import sys, torch; torch.set_num_threads(1); from hapticsim.cli import main; "
           "sys.exit(main())", "train", "--config", str(config), "--group", "force", "--demos", str(demos),
           "--seed", str(seed), "--out", str(run), "--steps", str(total), "--no-progress"]
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 60
        while not find_checkpoints(run):
            assert proc.poll() is None, proc.stderr.read().decode() if proc.stderr else ""
            assert time.monotonic() < deadline, "no checkpoint appeared"
            time.sleep(0.01)
        proc.send_signal(signal.SIGKILL)
    finally:
        proc.wait()
    assert proc.returncode == -signal.SIGKILL
    first, _ = find_checkpoints(run)[0]
    for step, path in find_checkpoints(run):
        if step > first:
            shutil.rmtree(path)
    return first


def assert_same_run(reference: RunResult, resumed: RunResult) -> list[list[str]]:
    """The resumed run ended where the reference did, with its policy parameters (within 1e-6) and its
    ``episodes.csv`` (steps, lengths and successes equal, rewards within 1e-6). Returns the resumed rows."""
    assert find_checkpoints(resumed.out_dir)[-1][0] == find_checkpoints(reference.out_dir)[-1][0]
    ref_params, res_params = policy_params(reference.final_model_path), policy_params(resumed.final_model_path)
    assert ref_params.keys() == res_params.keys()
    for key in ref_params:
        torch.testing.assert_close(res_params[key], ref_params[key], rtol=0, atol=1e-6, msg=key)
    ref_rows, res_rows = episodes(reference.reward_curve_path), episodes(resumed.reward_curve_path)
    assert len(ref_rows) == len(res_rows) > 1
    for a, b in zip(ref_rows[1:], res_rows[1:], strict=True):
        assert a[0] == b[0] and a[2:] == b[2:] and abs(float(a[1]) - float(b[1])) <= 1e-6
    return res_rows
