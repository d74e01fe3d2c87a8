"""Training on the 6-DOF task (``hapticsim: {task: 6d}``): the configuration, the training environment, a tiny
guided run (BC pretraining + GAIL + BC + PPO) through ``hapticsim-train train`` and ``evaluate``, and resume."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch

from hapticsim.cli import main
from hapticsim.errors import UsageError
from hapticsim.il.config import ConfigError, dump_config, load_config, load_config_text
from hapticsim.il.env_factory_6d import (
    EpisodesRestartWarning,
    LateralDistance6D,
    SingleEnvs6DVecEnv,
    Task6DConfig,
    make_env_6d,
    make_vec_env,
    training_env_config,
)
from hapticsim.il.train import find_checkpoints, train_run

pytestmark = pytest.mark.filterwarnings("ignore:.*recorded with other dynamics:RuntimeWarning")

TINY_6D = """
behaviors:
  PipeInsertion:
    trainer_type: ppo
    hyperparameters: {batch_size: 32, buffer_size: 64, learning_rate: 3.0e-4, num_epoch: 1}
    network_settings: {hidden_units: 16, num_layers: 2, normalize: true}
    reward_signals:
      extrinsic: {strength: 1.0, gamma: 0.99}
      gail: {strength: 0.01, gamma: 0.99, demo_path: demos/, use_actions: true,
             network_settings: {hidden_units: 16, num_layers: 2}}
    behavioral_cloning: {demo_path: demos/, strength: 1.0, steps: 0, batch_size: 32}
    max_steps: 128
    time_horizon: 8
    keep_checkpoints: 3
    checkpoint_interval: 64
hapticsim: {task: 6d, obs_mode: force, condition: 1, max_episode_steps: 20, distance_obs: lateral}
guidance: {bc_pretrain_updates: 3}
"""


@pytest.fixture(scope="module")
def setup(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    from hapticsim.dci.collect import collect

    torch.set_num_threads(1)
    root = tmp_path_factory.mktemp("train6d")
    config = root / "tiny6d.yaml"
    config.write_text(TINY_6D)
    demos = root / "demos"
    collect(demos, demos=1, task="6d", progress=False)
    return config, demos


def test_config_task_field() -> None:
    config = load_config_text(TINY_6D)
    assert config.task == "6d" and config.hapticsim.distance_obs == "lateral"
    assert load_config_text(dump_config(config)) == config
    assert "task: 6d" in dump_config(config) and "handle_mass_kg" not in dump_config(config)
    from hapticsim.configs import resolve

    paper = load_config(resolve("paper"))
    assert paper.task == "3d" and "task" not in dump_config(paper)  # a 3-DOF configuration dumps as before
    bad = {
        "task: 2d": "hapticsim.task: expected one of ['3d', '6d'], got '2d'",
        "task: 6d, obs_mode: visual": "hapticsim.obs_mode: the 6-DOF task (task: 6d) observes force or position",
        "task: 6d, handle_mass_kg: 3.0": "hapticsim.handle_mass_kg: not a parameter of the 6-DOF task",
        "task: 6d, max_initial_tilt_rad: 0.1": "hapticsim.max_initial_tilt_rad: unknown key",
        "task: 6d, outer_bore_radius_m: 0.05": "hapticsim.inner_outer_radius_m: the inner pipe must fit the bore",
    }
    for section, words in bad.items():
        with pytest.raises(ConfigError) as err:
            load_config_text(TINY_6D.replace("task: 6d, obs_mode: force, condition: 1, max_episode_steps: 20, "
                                             "distance_obs: lateral", section))
        assert words in str(err.value) and "\n" not in str(err.value), (section, str(err.value))


@pytest.mark.filterwarnings("ignore:.*is different from the unwrapped version")
def test_training_environment_of_the_6d_task() -> None:
    config = load_config_text(TINY_6D)
    env_config = training_env_config(config.task, config.hapticsim)
    assert isinstance(env_config, Task6DConfig) and env_config.obs_dim == 15
    assert env_config.to_dict()["task"] == "6d" and env_config.env_config().obs_dim == 14
    env = make_env_6d(env_config)
    assert isinstance(env, LateralDistance6D) and env.observation_space.shape == (15,)
    from gymnasium.utils.env_checker import check_env

    check_env(env, skip_render_check=True)
    obs, _ = env.reset(seed=3)
    tip = env.unwrapped.tip_in_outer_frame()  # type: ignore[attr-defined]
    plain = gym.make("hapticsim/PipeInsertion6D-v0", condition=1, max_episode_steps=20).unwrapped
    plain_obs, _ = plain.reset(seed=3)
    assert np.array_equal(obs[7:9], tip[1:3].astype(np.float32))
    assert np.array_equal(np.delete(obs, [7, 8]), np.delete(plain_obs, 7))
    with pytest.raises(UsageError, match="no .visual. observations"):
        training_env_config("6d", config.hapticsim.__class__(obs_mode="visual"))
    venv = make_vec_env(2, env_config)
    assert isinstance(venv, SingleEnvs6DVecEnv) and venv.action_space.shape == (6,)
    venv.seed(5)
    first = venv.reset()
    venv.step(np.zeros((2, 6)))
    state = json.loads(json.dumps(venv.get_state()))
    with pytest.warns(EpisodesRestartWarning):
        venv.set_state(state)
    with pytest.raises(ValueError, match="state.num_envs"):
        make_vec_env(3, env_config).set_state(state)
    again = make_vec_env(2, env_config)
    again.seed(5)
    assert np.array_equal(again.reset(), first)  # env i starts from seed + i, as PipeInsertionVecEnv


def test_cli_train_and_evaluate_6d(setup: tuple[Path, Path], tmp_path: Path,
                                   capsys: pytest.CaptureFixture[str]) -> None:
    config, demos = setup
    out = tmp_path / "run"
    assert main(["train", "--config", str(config), "--group", "force", "--demos", str(demos), "--seed", "2",
                 "--out", str(out), "--steps", "128", "--envs", "2", "--no-progress"]) == 0
    assert "final model" in capsys.readouterr().out
    assert [s for s, _ in find_checkpoints(out)] == [64, 128]
    manifest = json.loads((out / "checkpoints" / "step-000000128" / "manifest.json").read_text())
    assert manifest["env_config"]["task"] == "6d" and manifest["env_config"]["distance_obs"] == "lateral"
    with open(out / "episodes.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["step", "reward", "length", "success"] and len(rows) > 1  # 20-step episodes finished
    assert main(["evaluate", str(out), "--trials", "3", "--num-envs", "2", "--condition", "1", "2",
                 "--out", str(tmp_path / "eval")]) == 0
    text = capsys.readouterr().out
    assert "0/3" in text or "1/3" in text or "2/3" in text or "3/3" in text
    with open(tmp_path / "eval" / "results.csv", newline="") as fh:
        results = list(csv.DictReader(fh))
    assert {r["condition"] for r in results} == {"1", "2"} and all(r["trials"] == "3" for r in results)
    from hapticsim.eval import load_policy

    policy = load_policy(out)
    assert policy.obs_dim == 15 and policy.model.action_space.shape == (6,)
    # a 6-DOF group without a mode there, and 3-DOF demonstrations for the 6-DOF task, are refused in one line
    assert main(["train", "--config", str(config), "--group", "visual", "--demos", str(demos), "--out",
                 str(tmp_path / "visual"), "--steps", "64"]) == 2
    assert "no 'visual' observations" in capsys.readouterr().err
    from hapticsim.dci.collect import collect

    three_d = collect(tmp_path / "demos3d", demos=1, progress=False)
    assert main(["train", "--config", str(config), "--group", "force", "--demos", str(three_d[0]), "--out",
                 str(tmp_path / "mixed"), "--steps", "64"]) == 2
    assert "recorded on the 3-DOF task, the environment is the 6-DOF task" in capsys.readouterr().err


def test_resume_of_a_6d_run_restarts_its_episodes(setup: tuple[Path, Path], tmp_path: Path) -> None:
    config_path, demos = setup
    config = load_config(config_path)
    out = tmp_path / "run"
    train_run(config, "force", demos, seed=1, out_dir=out, total_steps=128, num_envs=2, progress=False)
    import shutil

    shutil.rmtree(find_checkpoints(out)[-1][1])  # as if killed before the last checkpoint
    with pytest.warns(EpisodesRestartWarning):
        result = train_run(config, "force", demos, seed=1, out_dir=out, total_steps=128, num_envs=2,
                           resume=True, progress=False)
    assert [s for s, _ in find_checkpoints(out)] == [64, 128] and result.final_model_path.is_file()


def test_a_refused_tick_ends_the_training_episode() -> None:
    """Pushing in with a constant torque spins the pipe until PipeBody6Dof refuses a tick (tunnelling bound):
    the bare environment raises, the training environment truncates the episode and says why."""
    from hapticsim.envs.pipe_insertion_6d import PipeInsertion6DEnv

    # The torque about all three axes: on the C++ 6-DOF task (seed 0) the tick is refused at step 117.
    action = np.array([1.0, 0.0, 0.0, 1.0, 1.0, 1.0])
    bare = PipeInsertion6DEnv(condition=1)
    bare.reset(seed=0)
    with pytest.raises(ValueError, match="tunnelling bound"):
        for _ in range(1000):
            bare.step(action)
    env = make_env_6d(Task6DConfig(condition=1))
    obs, _ = env.reset(seed=0)
    steps = 0
    while steps < 1000:
        previous = obs
        obs, reward, terminated, truncated, info = env.step(action)
        steps += 1
        if terminated or truncated:
            break
    assert truncated and not terminated and steps < 1000
    assert "tunnelling bound" in info["tick_refused"] and info["is_success"] is False and reward == 0.0
    assert np.array_equal(obs, previous)
    with pytest.raises(RuntimeError, match="call reset"):
        env.step(action)
    with pytest.raises(ValueError, match="action"):
        env.step(np.array([np.nan] * 6))
    env.reset(seed=1)
    env.step(np.zeros(6))  # usable again after a reset
    venv = make_vec_env(1, Task6DConfig(condition=1))
    venv.seed(0)
    venv.reset()
    for _ in range(1000):
        _, _, dones, infos = venv.step(action[None])
        if dones[0]:
            break
    assert "tick_refused" in infos[0] and infos[0]["TimeLimit.truncated"] and "terminal_observation" in infos[0]
