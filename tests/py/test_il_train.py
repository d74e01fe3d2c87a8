"""hapticsim.il.train and `hapticsim-train train`: checkpoints, logs, reward curve, and --resume after SIGKILL."""

from __future__ import annotations

import csv
import re
from pathlib import Path

import pytest
import torch
from il_train_fixtures import assert_same_run, episodes, kill_after_first_checkpoint, policy_params, run_setup

from hapticsim.il.config import load_config
from hapticsim.il.train import GROUPS, find_checkpoints, train_run

pytestmark = pytest.mark.filterwarnings("ignore:.*recorded with other dynamics:RuntimeWarning")

# 4 envs x 16 steps = 64 steps per rollout; a checkpoint at every rollout boundary (episodes run on across it);
# episodes of at most 10 steps so that some finish within a rollout, trajectories of at most 4 steps
# (time_horizon). The guided extensions are on (the lateral distance layout, DIL initialisation), so the
# resume test covers them.
TINY = """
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
    max_steps: 256
    time_horizon: 4
    summary_freq: 128
    keep_checkpoints: 2
    checkpoint_interval: 64
hapticsim: {obs_mode: force, condition: 1, max_episode_steps: 10, distance_obs: lateral}
guidance: {bc_pretrain_updates: 3}
"""


@pytest.fixture(scope="module")
def setup(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    return run_setup(tmp_path_factory, "train", TINY)


def _progress_columns(run: Path) -> set[str]:
    with open(run / "tb" / "progress.csv", newline="") as fh:
        return set(next(csv.reader(fh)))


def test_groups() -> None:
    assert GROUPS["force"].obs_mode == "force" and GROUPS["force"].demos
    assert GROUPS["visual"].obs_mode == "visual" and GROUPS["visual"].demos
    assert GROUPS["rl"].obs_mode == "position" and not GROUPS["rl"].demos
    assert GROUPS["force-baseline"].obs_mode == "force" and not GROUPS["force-baseline"].demos
    assert GROUPS["visual-baseline"].obs_mode == "visual" and not GROUPS["visual-baseline"].demos


def test_train_run_outputs(setup: tuple[Path, Path], tmp_path: Path) -> None:
    config_path, demos = setup
    config = load_config(config_path)
    run = tmp_path / "force"
    result = train_run(config, "force", demos, seed=0, out_dir=run, progress=False)
    steps = [s for s, _ in find_checkpoints(run)]
    assert steps == [192, 256]  # checkpoints at 64, 128, 192, 256; only the last keep_checkpoints=2 kept
    assert sorted(p.name for p in (run / "checkpoints").iterdir()) == ["step-000000192", "step-000000256"]
    assert result.checkpoints == [run / "checkpoints" / "step-000000192", run / "checkpoints" / "step-000000256"]
    for name in ("model.zip", "vecnormalize.npz", "gail.pt", "bc.pt", "rng.pt", "state.json", "manifest.json"):
        assert (result.checkpoints[-1] / name).is_file(), name
    assert result.final_model_path.is_file()
    assert list((run / "tb").glob("events.out.tfevents.*"))
    rows = episodes(result.reward_curve_path)
    assert rows[0] == ["step", "reward", "length", "success"]
    assert len(rows) > 1 and all(1 <= int(r[2]) <= 10 for r in rows[1:])
    cols = _progress_columns(run)
    assert {"bc/loss", "gail/discriminator_loss", "rewards/gail_mean"} <= cols
    # a second fresh run into the same folder is refused (use --resume)
    with pytest.raises(ValueError, match="--resume"):
        train_run(config, "force", demos, seed=0, out_dir=run, progress=False)

    base = tmp_path / "baseline"
    train_run(config, "force-baseline", None, seed=0, out_dir=base, total_steps=128, progress=False)
    cols = _progress_columns(base)
    assert "train/value_loss" in cols
    assert not any(c.startswith(("gail/", "bc/", "rewards/gail")) for c in cols)
    assert not (find_checkpoints(base)[-1][1] / "gail.pt").exists()

    with pytest.raises(ValueError, match="learns from demonstrations"):
        train_run(config, "visual", None, seed=0, out_dir=tmp_path / "nodemos", progress=False)
    with pytest.raises(ValueError, match="does not exist"):
        train_run(config, "force", tmp_path / "missing", seed=0, out_dir=tmp_path / "nodemos", progress=False)
    with pytest.raises(ValueError, match="group"):
        train_run(config, "nope", demos, seed=0, out_dir=tmp_path / "nodemos", progress=False)


def test_resume_after_sigkill_matches_uninterrupted(setup: tuple[Path, Path], tmp_path: Path) -> None:
    config_path, demos = setup
    total = 320
    reference = train_run(load_config(config_path), "force", demos, seed=3, out_dir=tmp_path / "ref",
                          total_steps=total, progress=False)

    run = tmp_path / "killed"
    first_step = kill_after_first_checkpoint(config_path, demos, run, seed=3, total=total)
    assert first_step < total

    resumed = train_run(load_config(config_path), "force", demos, seed=3, out_dir=run, total_steps=total,
                        resume=True, progress=False)
    assert find_checkpoints(run)[-1][0] >= total
    assert_same_run(reference, resumed)  # the parameters and the reward curve continue exactly
    res_params = policy_params(resumed.final_model_path)
    # resuming a finished run is a no-op
    again = train_run(load_config(config_path), "force", demos, seed=3, out_dir=run, total_steps=total,
                      resume=True, progress=False)
    assert policy_params(again.final_model_path)["action_net.weight"].equal(res_params["action_net.weight"])
    # resume with another seed is refused
    with pytest.raises(ValueError, match="seed"):
        train_run(load_config(config_path), "force", demos, seed=4, out_dir=run, total_steps=total, resume=True,
                  progress=False)


def test_cli_train(setup: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from hapticsim.cli import main

    config_path, demos = setup
    out = tmp_path / "cli"
    rc = main(["train", "--config", str(config_path), "--group", "rl", "--seed", "1", "--out", str(out),
               "--steps", "128", "--envs", "2"])
    assert rc == 0
    assert "final model" in capsys.readouterr().out
    assert (out / "final_model.zip").is_file() and (out / "episodes.csv").is_file()
    assert [s for s, _ in find_checkpoints(out)] == [64, 128]
    rc = main(["train", "--config", str(config_path), "--group", "force", "--seed", "1",
               "--out", str(tmp_path / "cli2"), "--steps", "64"])
    assert rc == 2
    assert "learns from demonstrations" in capsys.readouterr().err


def test_resume_falls_back_over_damaged_checkpoints(setup: tuple[Path, Path], tmp_path: Path) -> None:
    """A damaged newest checkpoint (not a zip, no state.json, an empty manifest) is set aside with a warning
    and the run resumes from the previous one, ending where the uninterrupted run ends."""
    from hapticsim.errors import ArtifactError
    from hapticsim.il.train import DamagedCheckpointWarning

    config_path, demos = setup
    config = load_config(config_path)
    kwargs = {"seed": 5, "total_steps": 192, "progress": False}
    reference = policy_params(train_run(config, "force", demos, out_dir=tmp_path / "ref", **kwargs).final_model_path)
    run = tmp_path / "run"
    train_run(config, "force", demos, out_dir=run, **kwargs)
    damages = {
        "model.zip": lambda ckpt: (ckpt / "model.zip").write_bytes(b"PK\x03\x04 truncated"),
        "state.json": lambda ckpt: (ckpt / "state.json").unlink(),
        "manifest.json": lambda ckpt: (ckpt / "manifest.json").write_text(""),
    }
    for n, (name, damage) in enumerate(damages.items(), start=1):
        assert [s for s, _ in find_checkpoints(run)] == [128, 192]
        newest = find_checkpoints(run)[-1][1]
        damage(newest)
        with pytest.warns(DamagedCheckpointWarning, match=rf"step-000000192 is damaged \(.*{re.escape(name)}.*\); "
                          r"resuming from the earlier step-000000128"):
            result = train_run(config, "force", demos, out_dir=run, resume=True, **kwargs)
        aside = "step-000000192.damaged" + ("" if n == 1 else f"-{n}")
        assert (run / "checkpoints" / aside).is_dir()  # kept for inspection, out of find_checkpoints' sight
        for key, value in policy_params(result.final_model_path).items():
            torch.testing.assert_close(value, reference[key], rtol=0, atol=1e-6)
    for _, ckpt in find_checkpoints(run):
        (ckpt / "state.json").unlink()
    with pytest.raises(ArtifactError, match=r"--resume: no checkpoint in .* can be read"):
        train_run(config, "force", demos, out_dir=run, resume=True, **kwargs)


def test_device_is_checked_before_anything_is_written(setup: tuple[Path, Path], tmp_path: Path) -> None:
    from hapticsim.errors import DeviceError
    from hapticsim.il.devices import resolve_device

    config_path, demos = setup
    with pytest.raises(DeviceError, match=r"device: 'bogus' is not a torch device"):
        train_run(load_config(config_path), "rl", None, seed=0, out_dir=tmp_path / "run", progress=False,
                  device="bogus")
    assert not (tmp_path / "run").exists()
    assert resolve_device("cpu") == "cpu" and resolve_device("auto") in ("cpu", "cuda")
    if not torch.cuda.is_available():
        with pytest.raises(DeviceError, match="CUDA is not available on this machine"):
            resolve_device("cuda")
        with pytest.raises(DeviceError, match="CUDA is not available"):
            train_run(load_config(config_path), "rl", None, seed=0, out_dir=tmp_path / "run", progress=False,
                      device="cuda")


def test_a_run_sets_the_torch_threads_it_says(setup: tuple[Path, Path], tmp_path: Path,
                                                monkeypatch: pytest.MonkeyPatch) -> None:
    """Issue 15: a run trains on DEFAULT_TORCH_THREADS (one) torch threads unless told otherwise, records the
    count in its manifest, and gives the caller's setting back; bad counts are refused naming the field."""
    import json

    from hapticsim.errors import UsageError
    from hapticsim.il.devices import DEFAULT_TORCH_THREADS, torch_threads
    from hapticsim.il.guided_ppo import GuidedPPO

    assert DEFAULT_TORCH_THREADS == 1
    seen: list[int] = []
    original = GuidedPPO.train

    def train(self: GuidedPPO) -> None:
        seen.append(torch.get_num_threads())
        original(self)

    monkeypatch.setattr(GuidedPPO, "train", train)
    config_path, demos = setup
    config = load_config(config_path)
    with torch_threads(2):  # a caller with another setting
        for threads, expected in ((DEFAULT_TORCH_THREADS, 1), (2, 2), (None, 2)):
            seen.clear()
            out = tmp_path / f"threads-{threads}"
            kwargs = {} if threads == DEFAULT_TORCH_THREADS else {"torch_threads": threads}
            train_run(config, "rl", None, seed=0, out_dir=out, total_steps=128, progress=False, **kwargs)
            assert seen and set(seen) == {expected}, (threads, seen)
            manifest = json.loads((find_checkpoints(out)[-1][1] / "manifest.json").read_text())
            assert manifest["torch_threads"] == expected
            assert torch.get_num_threads() == 2  # given back
    assert torch.get_num_threads() == 1  # the module's own setting, restored by the context manager
    for bad in (0, -1, True, 1.5):
        with pytest.raises(UsageError, match=r"torch_threads: expected an integer >= 1"):
            train_run(config, "rl", None, seed=0, out_dir=tmp_path / "bad", progress=False, torch_threads=bad)
    assert not (tmp_path / "bad").exists()
