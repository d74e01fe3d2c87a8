"""Training on the 6-DOF task (``hapticsim: {task: 6d}``): the configuration, the training environment (the batched
VecEnv, bit for bit the single environments), a tiny guided run (BC pretraining + GAIL + BC + PPO) through
``hapticsim-train train`` and ``evaluate``, the same run through the single environments, a resume mid-episode,
and refused ticks."""

from __future__ import annotations

import csv
import json
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch
from il_train_fixtures import assert_same_run, episodes, policy_params, tiny_training_config

from hapticsim import _core
from hapticsim.cli import main
from hapticsim.envs.vec_env_6d import PipeInsertion6DVecEnv
from hapticsim.il.config import ConfigError, dump_config, load_config, load_config_text
from hapticsim.il.env_factory_6d import (
    EpisodesRestartWarning,
    SingleEnvs6DVecEnv,
    Task6DConfig,
    Task6DSettings,
    TickGuard6D,
    make_env_6d,
    make_vec_env,
    training_env_config,
)
from hapticsim.il.train import find_checkpoints, train_run

pytestmark = pytest.mark.filterwarnings("ignore:.*recorded with other dynamics:RuntimeWarning")

TINY_6D = tiny_training_config("{task: 6d, obs_mode: force, condition: 1, max_episode_steps: 20, "
                               "distance_obs: lateral}")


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
    # the 6-DOF-only settings: dumped where they differ from the defaults (so a default one dumps as before)
    assert "max_action_torque_n_m" not in dump_config(config) and config.task_6d == Task6DSettings()
    tuned = load_config_text(TINY_6D.replace("distance_obs: lateral", "distance_obs: lateral, "
                                             "max_action_torque_n_m: 2.0, max_initial_tilt_rad: 0.02"))
    assert tuned.task_6d == Task6DSettings(max_action_torque_n_m=2.0, max_initial_tilt_rad=0.02)
    assert "max_action_torque_n_m: 2.0" in dump_config(tuned) and load_config_text(dump_config(tuned)) == tuned
    env = training_env_config(tuned.task, tuned.hapticsim, tuned.task_6d)
    assert isinstance(env, Task6DConfig) and (env.max_action_torque_n_m, env.max_initial_tilt_rad) == (2.0, 0.02)
    # A 6-DOF model without its run's manifest (a bare .zip) is evaluated with --config's 6-DOF settings.
    from types import SimpleNamespace

    from hapticsim.il.env_factory_6d import evaluation_config

    bare = SimpleNamespace(obs_dim=15, path=None)
    judged = evaluation_config(bare, tuned.hapticsim, tuned.task, tuned.task_6d)
    assert isinstance(judged, Task6DConfig) and judged.obs_dim == 15
    assert (judged.max_action_torque_n_m, judged.max_initial_tilt_rad) == (2.0, 0.02)
    visual = load_config_text(TINY_6D.replace("obs_mode: force", "obs_mode: visual"))
    assert training_env_config(visual.task, visual.hapticsim).obs_dim == 262  # the rays, lateral layout
    bad = {
        "task: 2d": "hapticsim.task: expected one of ['3d', '6d'], got '2d'",
        "task: 6d, handle_mass_kg: 3.0": "hapticsim.handle_mass_kg: not a parameter of the 6-DOF task",
        "task: 6d, outer_bore_radius_m: 0.05": "hapticsim.inner_outer_radius_m: the inner pipe must fit the bore",
        "task: 6d, max_initial_tilt_rad: 0.5": "hapticsim.max_initial_tilt_rad: must be in [0, 10 deg)",
        "task: 6d, max_action_torque_n_m: -1.0": "hapticsim.max_action_torque_n_m: must be > 0",
        "task: 6d, max_action_torque_n_m: yes": "hapticsim.max_action_torque_n_m: expected a finite number",
        "task: 3d, max_action_torque_n_m: 2.0": "hapticsim.max_action_torque_n_m: a parameter of the 6-DOF task only",
        "obs_mode: force, max_initial_tilt_rad: 0.01": "hapticsim.max_initial_tilt_rad: a parameter of the 6-DOF",
    }
    for section, words in bad.items():
        with pytest.raises(ConfigError) as err:
            load_config_text(TINY_6D.replace("task: 6d, obs_mode: force, condition: 1, max_episode_steps: 20, "
                                             "distance_obs: lateral", section))
        assert words in str(err.value) and "\n" not in str(err.value), (section, str(err.value))


def _run_both(batched: PipeInsertion6DVecEnv, single: SingleEnvs6DVecEnv, actions: np.ndarray) -> int:
    """Step both VecEnvs with the same actions, asserting the same observations, rewards, dones and infos (SB3's
    DummyVecEnv writes ``TimeLimit.truncated: False`` where the batched VecEnv leaves the key out); returns the
    number of refused ticks."""
    refused = 0
    for a in actions:
        obs_b, rew_b, done_b, infos_b = batched.step(a)
        obs_s, rew_s, done_s, infos_s = single.step(a)
        infos_s = [{k: v for k, v in info.items() if not (k == "TimeLimit.truncated" and v is False)}
                   for info in infos_s]
        assert np.array_equal(obs_b, obs_s) and np.array_equal(rew_b, rew_s) and np.array_equal(done_b, done_s)
        for i, (info_b, info_s) in enumerate(zip(infos_b, infos_s, strict=True)):
            assert info_b.keys() == info_s.keys()
            for key in info_b:
                assert np.array_equal(info_b[key], info_s[key]), key
            if "tick_refused" in info_b:
                assert "tunnelling bound" in info_b["tick_refused"] and info_b["TimeLimit.truncated"]
                assert info_b["is_success"] is False and rew_b[i] == 0.0 and done_b[i]
                refused += 1
    return refused


def test_training_environment_of_the_6d_task() -> None:
    config = load_config_text(TINY_6D)
    env_config = training_env_config(config.task, config.hapticsim)
    assert isinstance(env_config, Task6DConfig) and env_config.obs_dim == 15
    assert env_config.to_dict()["task"] == "6d" and env_config.env_config().obs_dim == 15
    env = make_env_6d(env_config)
    assert isinstance(env, TickGuard6D) and env.observation_space.shape == (15,)
    from gymnasium.utils.env_checker import check_env

    check_env(env.unwrapped, skip_render_check=True)
    obs, _ = env.reset(seed=3)
    tip = env.unwrapped.tip_in_outer_frame()  # type: ignore[attr-defined]
    plain = gym.make("hapticsim/PipeInsertion6D-v0", condition=1, max_episode_steps=20).unwrapped
    plain_obs, _ = plain.reset(seed=3)
    np.testing.assert_allclose(obs[7:9], tip[1:3], rtol=0, atol=1e-7)  # the tip's y, z in frame O
    assert np.array_equal(np.delete(obs, [7, 8]), np.delete(plain_obs, 7))

    venv = make_vec_env(2, env_config)  # the batched VecEnv
    assert isinstance(venv, PipeInsertion6DVecEnv) and venv.action_space.shape == (6,)
    assert venv.observation_space == env.observation_space
    single = SingleEnvs6DVecEnv(2, env_config)
    venv.seed(5)
    single.seed(5)
    first = venv.reset()
    assert np.array_equal(first, single.reset())
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1.2, 1.2, (50, 2, 6))  # episodes of 20 steps: resets within
    _run_both(venv, single, actions[:25])
    # the states hold the episodes part-way: a fresh pair set to them continues as the originals
    states = json.loads(json.dumps(venv.get_state())), json.loads(json.dumps(single.get_state()))
    again, again_single = make_vec_env(2, env_config), SingleEnvs6DVecEnv(2, env_config)
    again.set_state(states[0])
    again_single.set_state(states[1])
    _run_both(again, again_single, actions[25:])
    _run_both(venv, single, actions[25:])
    assert np.array_equal(again.get_state()["task_states"], venv.get_state()["task_states"])
    with pytest.raises(ValueError, match="num_envs"):
        make_vec_env(3, env_config).set_state(states[0])
    with pytest.raises(ValueError, match="state.num_envs"):
        SingleEnvs6DVecEnv(3, env_config).set_state(states[1])
    fresh = make_vec_env(2, env_config)
    fresh.seed(5)
    assert np.array_equal(fresh.reset(), first)  # env i starts from seed + i, as PipeInsertionVecEnv
    # a checkpoint of before the batched VecEnv (the start generators only) resumes with fresh episodes
    generators = [np.random.default_rng(7 + i) for i in range(2)]
    legacy = {"format": "hapticsim.single_envs_6d", "version": 1, "num_envs": 2, "config": env_config.to_dict(),
              "rngs": [g.bit_generator.state for g in generators]}
    with pytest.warns(EpisodesRestartWarning, match="fresh episodes"):
        fresh.set_state(json.loads(json.dumps(legacy)))
    expected = SingleEnvs6DVecEnv(2, env_config)  # the same generators, fresh episodes
    for env, saved in zip(expected.envs, legacy["rngs"], strict=True):
        rng = np.random.default_rng()
        rng.bit_generator.state = saved
        env.unwrapped.np_random = rng
    assert np.array_equal(np.asarray(fresh.get_state()["obs"], dtype=np.float32), expected.reset())
    with pytest.raises(ValueError, match="state.config"):
        fresh.set_state({**legacy, "config": {**legacy["config"], "pad_depth_m": 0.4}})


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
    # The viewer plays the 6-DOF policy, its lateral layout rebuilt from the tip's pose as in training.
    from live_fixtures import free_port

    from hapticsim.envs.pipe_insertion_6d import Env6DConfig
    from hapticsim.viewer.sources import PolicySource

    assert main(["view", "--run", str(out), "--port", str(free_port()), "--duration", "0.3"]) == 0
    source = PolicySource(policy, Env6DConfig(condition=1), distance_obs_6d="lateral")
    source.reset()
    trained_obs, _ = make_env_6d(training_env_config("6d", load_config(config).hapticsim)).reset(seed=0)
    np.testing.assert_allclose(source._stepper.obs, trained_obs, rtol=0, atol=1e-6)
    assert source.next().R_world_inner is not None
    # the visual group trains on the 6-DOF task too (its rays cast from the tilted pipe, the demonstrations'
    # visual observations from their recorded poses)
    assert main(["train", "--config", str(config), "--group", "visual", "--demos", str(demos), "--out",
                 str(tmp_path / "visual"), "--steps", "64", "--envs", "2", "--no-progress"]) == 0
    capsys.readouterr()
    assert load_policy(tmp_path / "visual").obs_dim == 262
    # 3-DOF demonstrations for the 6-DOF task are refused in one line
    from hapticsim.dci.collect import collect

    three_d = collect(tmp_path / "demos3d", demos=1, progress=False)
    assert main(["train", "--config", str(config), "--group", "force", "--demos", str(three_d[0]), "--out",
                 str(tmp_path / "mixed"), "--steps", "64"]) == 2
    assert "recorded on the 3-DOF task, the environment is the 6-DOF task" in capsys.readouterr().err


def test_a_run_through_the_batched_vecenv_equals_one_through_single_envs(
        setup: tuple[Path, Path], tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    config_path, demos = setup
    config = load_config(config_path)
    batched = train_run(config, "force", demos, seed=3, out_dir=tmp_path / "batched", total_steps=128, num_envs=2,
                        progress=False)
    import hapticsim.il.train as train_module

    monkeypatch.setattr(train_module, "make_vec_env", lambda n, c: SingleEnvs6DVecEnv(n, c))
    single = train_run(config, "force", demos, seed=3, out_dir=tmp_path / "single", total_steps=128, num_envs=2,
                       progress=False)
    ref_params, params = policy_params(batched.final_model_path), policy_params(single.final_model_path)
    assert ref_params.keys() == params.keys()
    for key in ref_params:
        assert torch.equal(ref_params[key], params[key]), key  # bit for bit
    assert episodes(batched.reward_curve_path) == episodes(single.reward_curve_path)


def test_resume_mid_episode_of_a_6d_run_equals_the_uninterrupted_run(setup: tuple[Path, Path],
                                                                      tmp_path: Path) -> None:
    config_path, demos = setup
    config = load_config(config_path)
    reference = train_run(config, "force", demos, seed=1, out_dir=tmp_path / "ref", total_steps=128, num_envs=2,
                          progress=False)
    out = tmp_path / "run"
    train_run(config, "force", demos, seed=1, out_dir=out, total_steps=128, num_envs=2, progress=False)
    import shutil

    shutil.rmtree(find_checkpoints(out)[-1][1])  # as if killed before the last checkpoint
    first = find_checkpoints(out)[-1][1]
    states = np.asarray(json.loads((first / "state.json").read_text())["rollout"]["venv"]["task_states"])
    offsets = {name: offset for name, offset, _ in _core.task_state_6d_layout()}
    assert ((states[:, offsets["done"]] == 0) & (states[:, offsets["steps"]] > 0)).all()  # episodes part-way
    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)  # no episodes restart any more
        resumed = train_run(config, "force", demos, seed=1, out_dir=out, total_steps=128, num_envs=2, resume=True,
                            progress=False)
    assert [s for s, _ in find_checkpoints(out)] == [64, 128]
    assert_same_run(reference, resumed)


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
    # the batched VecEnv truncates the same way as the single environments, the other environment stepping on
    venv, single = make_vec_env(2, Task6DConfig(condition=1)), SingleEnvs6DVecEnv(2, Task6DConfig(condition=1))
    venv.seed(0)
    single.seed(0)
    assert np.array_equal(venv.reset(), single.reset())
    actions = np.stack([action, np.array([0.3, 0.0, 0.0, 0.0, 0.0, 0.0])])
    assert _run_both(venv, single, np.repeat(actions[None], 300, axis=0)) >= 1
    assert single.envs[0].refused_ticks >= 1 and single.envs[1].refused_ticks == 0  # type: ignore[attr-defined]
