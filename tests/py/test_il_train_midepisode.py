"""Resume restores episodes part-way: a run killed with SIGKILL and resumed from a checkpoint taken while every
environment was inside an episode ends with the same policy parameters and the same ``episodes.csv`` as an
uninterrupted run, and episodes run across checkpoint boundaries (no fresh episodes there any more). Format-1
checkpoints (without the rollout state) still resume, with the old fresh-episode convention and a warning."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from il_train_fixtures import assert_same_run, episodes, kill_after_first_checkpoint, run_setup

from hapticsim import _core
from hapticsim.il.config import load_config
from hapticsim.il.train import OldCheckpointWarning, find_checkpoints, train_run

pytestmark = pytest.mark.filterwarnings("ignore:.*recorded with other dynamics:RuntimeWarning")

# 4 envs x 16 steps = 64 steps per rollout, a checkpoint at every rollout boundary, episodes of up to 30 steps:
# most episodes run across a boundary. GAIL + BC, VecNormalize and time_horizon trajectories are on, so every
# piece of the rollout state matters.
CONFIG = """
behaviors:
  PipeInsertion:
    trainer_type: ppo
    hyperparameters: {batch_size: 32, buffer_size: 64, learning_rate: 3.0e-4, num_epoch: 1}
    network_settings: {hidden_units: 16, num_layers: 2, normalize: true}
    reward_signals:
      extrinsic: {strength: 1.0, gamma: 0.99}
      gail: {strength: 0.01, gamma: 0.99, demo_path: demos/, use_actions: true,
             network_settings: {hidden_units: 16, num_layers: 2}}
    behavioral_cloning: {demo_path: demos/, strength: 1.0, steps: 200, batch_size: 32, samples_per_update: 64}
    max_steps: 320
    time_horizon: 5
    summary_freq: 128
    keep_checkpoints: 3
    checkpoint_interval: 64
hapticsim: {obs_mode: force, condition: 1, max_episode_steps: 30}
guidance: {bc_pretrain_updates: 2}
"""
TOTAL = 320
STEPS_PER_ROLLOUT = 16


@pytest.fixture(scope="module")
def setup(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    return run_setup(tmp_path_factory, "midepisode", CONFIG)


def _task_states(checkpoint: Path) -> np.ndarray:
    state = json.loads((checkpoint / "state.json").read_text())
    return np.asarray(state["rollout"]["venv"]["task_states"])


def test_resume_mid_episode_matches_uninterrupted(setup: tuple[Path, Path], tmp_path: Path) -> None:
    config_path, demos = setup
    reference = train_run(load_config(config_path), "force", demos, seed=5, out_dir=tmp_path / "ref",
                          total_steps=TOTAL, progress=False)
    ref_rows = episodes(reference.reward_curve_path)
    # episodes now run across rollout (= checkpoint) boundaries: longer than one rollout's steps per env
    assert any(int(r[2]) > STEPS_PER_ROLLOUT for r in ref_rows[1:]), ref_rows

    run = tmp_path / "killed"
    first = kill_after_first_checkpoint(config_path, demos, run, seed=5, total=TOTAL)
    assert first < TOTAL
    states = _task_states(find_checkpoints(run)[0][1])
    offsets = {name: offset for name, offset, _ in _core.task_state_layout()}
    running = (states[:, offsets["done"]] == 0) & (states[:, offsets["steps"]] > 0)
    assert running.any(), "the checkpoint should hold episodes part-way"

    resumed = train_run(load_config(config_path), "force", demos, seed=5, out_dir=run, total_steps=TOTAL,
                        resume=True, progress=False)
    assert find_checkpoints(run)[-1][0] >= TOTAL
    res_rows = assert_same_run(reference, resumed)
    # an episode that was running at the checkpoint finished after it with its full length
    assert any(int(r[0]) > first and int(r[2]) > (int(r[0]) - first) // 4 for r in res_rows[1:])
    # the checkpoints of both runs hold the same rollout state
    for (_, a_path), (_, b_path) in zip(find_checkpoints(tmp_path / "ref"), find_checkpoints(run), strict=True):
        a_state = json.loads((a_path / "state.json").read_text())["rollout"]
        b_state = json.loads((b_path / "state.json").read_text())["rollout"]
        assert a_state["venv"] == b_state["venv"]
        assert a_state["episode_length"] == b_state["episode_length"]


def test_format_1_checkpoint_resumes_with_freshepisodes(setup: tuple[Path, Path], tmp_path: Path) -> None:
    config_path, demos = setup
    run = tmp_path / "old"
    train_run(load_config(config_path), "force", demos, seed=5, out_dir=run, total_steps=192, progress=False)
    assert [s for s, _ in find_checkpoints(run)] == [64, 128, 192]
    for step, path in find_checkpoints(run):
        if step > 64:
            shutil.rmtree(path)
    ckpt = find_checkpoints(run)[0][1]
    state = json.loads((ckpt / "state.json").read_text())
    del state["rollout"]  # what format 1 wrote
    (ckpt / "state.json").write_text(json.dumps(state))
    manifest = json.loads((ckpt / "manifest.json").read_text())
    (ckpt / "manifest.json").write_text(json.dumps({**manifest, "format": 1}))
    with pytest.warns(OldCheckpointWarning, match="start fresh episodes there"):
        result = train_run(load_config(config_path), "force", demos, seed=5, out_dir=run, total_steps=192,
                           resume=True, progress=False)
    assert find_checkpoints(run)[-1][0] == 192
    assert "rollout" in json.loads((result.checkpoints[-1] / "state.json").read_text())

    # a format this version does not know is refused before anything is built
    newest = find_checkpoints(run)[-1][1]
    manifest = json.loads((newest / "manifest.json").read_text())
    (newest / "manifest.json").write_text(json.dumps({**manifest, "format": 99}))
    with pytest.raises(ValueError, match="has format 99; this version of hapticsim reads formats 1 and 2"):
        train_run(load_config(config_path), "force", demos, seed=5, out_dir=run, total_steps=192, resume=True,
                  progress=False)
