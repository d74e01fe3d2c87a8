"""The 6-DOF task on the C++ core: PipeInsertion6DEnv over PipeInsertion6DTask against a Python loop over
PipeBody6Dof (the semantics the Python environment had), PipeInsertion6DVecEnv bit for bit equal to single
environments over episodes with resets, state out and in (deepcopy, pickle, get_state/set_state through JSON)
continuing bit for bit, the core objects' pickles, rendering."""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import pickle
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from test_env_state import _leaves, _params_equal, _perturb

from hapticsim import _core
from hapticsim.envs import Env6DConfig, PipeInsertion6DEnv
from hapticsim.envs.start_states import Start6D
from hapticsim.envs.vec_env_6d import PipeInsertion6DVecEnv

CONFIG = Env6DConfig(condition=1, max_episode_steps=15)


def near_pad_start(y: float = 0.0, tilt_rad: float = 0.002) -> Start6D:
    """Tip 3 cm before the pad, slightly tilted: a push along the axis succeeds within a few steps."""
    inner = np.eye(4)
    inner[:3, 3] = [0.47, y, 0.0]
    c, s = math.cos(tilt_rad), math.sin(tilt_rad)
    inner[:3, :3] = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
    return Start6D(np.eye(4), inner)


def pushes(rng: np.random.Generator, n: int, envs: int | None = None) -> np.ndarray:
    """Random wrenches biased along +x (some outside [-1, 1], clipped by the task)."""
    shape = (n, 6) if envs is None else (n, envs, 6)
    a = rng.uniform(-1.2, 1.2, shape)
    a[..., 0] = rng.uniform(-0.2, 1.3, shape[:-1])
    return a


# ---- the C++ task keeps the Python environment's semantics ---------------------------------------------------

def python_reference_step(body: Any, state: Any, T_outer: np.ndarray, action: np.ndarray, config: Env6DConfig,
                          previous: tuple[np.ndarray, np.ndarray]) -> tuple[np.ndarray, float, bool, Any, tuple]:
    """One step as pipe_insertion_6d.py computed it over PipeBody6Dof before the C++ task (means over the ticks run)."""
    cmd = _core.HandleCommand()
    cmd.mode = _core.HandleCommandMode.WRENCH
    a = np.clip(action, -1.0, 1.0)
    cmd.force_n, cmd.torque_n_m = a[:3] * config.max_action_force_n, a[3:] * config.max_action_torque_n_m
    normal, friction, torque = np.zeros(3), np.zeros(3), np.zeros(3)
    ticks, success = 0, False
    for _ in range(config.decision_period_ticks):
        out = body.step(state, T_outer, cmd)
        ticks += 1
        if out.in_collision:
            for c in out.contacts:
                normal += np.asarray(c.normal_force_n)
                friction += np.asarray(c.friction_force_n)
            torque += np.asarray(out.contact_torque_n_m)
        if out.pad_contact:
            success = True
            break
    normal, friction, torque = normal / ticks, friction / ticks, torque / ticks
    reward_params = _core.RewardParams()
    reward_params.max_steps = config.max_episode_steps
    reward = float(_core.step_reward(reward_params, normal, friction, previous[0], previous[1], success))
    T = np.asarray(body.T_world_inner(state))
    tip = T_outer[:3, :3].T @ (T[:3, 3] - T_outer[:3, 3])
    axis = T_outer[:3, :3].T @ T[:3, 0]
    obs = np.array([*normal, *friction, tip[0], math.hypot(tip[1], tip[2]), *torque,
                    math.acos(float(np.clip(axis[0], -1.0, 1.0))), axis[1], axis[2]])
    return obs, reward, success, out, (normal, friction)


def test_task_matches_the_python_reference_loop() -> None:
    env = PipeInsertion6DEnv(config=Env6DConfig(condition=1, max_episode_steps=60))
    body = _core.PipeBody6Dof(env.scene, env.config.body_params(env.scene))
    rng = np.random.default_rng(3)
    contact_steps = 0
    for episode, start in enumerate([None, near_pad_start(0.002, 0.004)]):
        obs, info = env.reset(seed=11 + episode, options=None if start is None else {"start": start})
        start = info["start"]
        state = body.make_state(start.T_world_inner)
        previous = (np.zeros(3), np.zeros(3))
        for a in pushes(rng, 60):
            obs, reward, terminated, truncated, info = env.step(a.astype(np.float32))
            ref_obs, ref_reward, ref_success, out, previous = python_reference_step(
                body, state, np.asarray(start.T_world_outer), a.astype(np.float32).astype(np.float64), env.config,
                previous)
            np.testing.assert_allclose(obs, ref_obs.astype(np.float32), rtol=1e-6, atol=1e-5)
            assert reward == pytest.approx(ref_reward, abs=1e-12)
            assert terminated == ref_success and info["num_contacts"] == out.num_contacts
            assert info["tilt_rad"] == pytest.approx(out.tilt_rad, abs=1e-12)
            contact_steps += info["contact_ticks"] > 0
            if terminated or truncated:
                break
        if episode == 1:
            assert terminated
    assert contact_steps > 0


# ---- the batched VecEnv equals single environments ------------------------------------------------------------

def _single_run(seed: int, actions: np.ndarray, first_start: Start6D | None, config: Env6DConfig) -> list[Any]:
    env = PipeInsertion6DEnv(config=config)
    obs, _ = env.reset(seed=seed, options=None if first_start is None else {"start": first_start})
    rows: list[Any] = [obs.tobytes()]
    for a in actions:
        obs, reward, terminated, truncated, info = env.step(a)
        done = terminated or truncated
        if done:
            info["terminal_observation"] = obs
            obs, _ = env.reset()
        rows.append((obs.tobytes(), np.float32(reward).tobytes(), done, _info_bytes(info)))
    return rows


def _info_bytes(info: dict[str, Any]) -> dict[str, Any]:
    return {k: np.asarray(v).tobytes() + str(np.asarray(v).dtype).encode() for k, v in info.items()}


@pytest.mark.parametrize(("threads", "obs_mode", "distance_obs"),
                         [(1, "force", "scalar"), (2, "force", "scalar"), (2, "visual", "lateral"),
                          (1, "position", "lateral")])
def test_vec_env_equals_single_envs_bit_for_bit(threads: int, obs_mode: str, distance_obs: str) -> None:
    n, steps = 4, 40
    config = dataclasses.replace(CONFIG, obs_mode=obs_mode, distance_obs=distance_obs)
    venv = PipeInsertion6DVecEnv(n, config=config, num_threads=threads)
    starts = [near_pad_start(), None, near_pad_start(-0.001, -0.003), None]
    venv.seed(21)
    venv.set_options([{} if s is None else {"start": s} for s in starts])
    actions = pushes(np.random.default_rng(5), steps, n).astype(np.float32)
    rows: list[list[Any]] = [[o.tobytes()] for o in venv.reset()]
    successes = truncations = 0
    for a in actions:
        obs, rewards, dones, infos = venv.step(a)
        for i in range(n):
            rows[i].append((obs[i].tobytes(), rewards[i].tobytes(), bool(dones[i]), _info_bytes(infos[i])))
            successes += infos[i]["is_success"]
            truncations += "TimeLimit.truncated" in infos[i]
    assert successes >= 1 and truncations >= 4  # both kinds of auto-reset
    for i in range(n):
        expected = _single_run(21 + i, actions[:, i], starts[i], config)
        assert rows[i] == expected, f"env {i}"


def test_vec_env_interface_and_errors() -> None:
    from stable_baselines3.common.vec_env import VecEnv

    venv = PipeInsertion6DVecEnv(2, condition=2, obs_mode="position")
    assert isinstance(venv, VecEnv)
    assert venv.observation_space.shape == (5,) and venv.action_space.shape == (6,)
    venv.seed(0)
    assert venv.reset().shape == (2, 5)
    with pytest.raises(ValueError, match=r"expected shape \(2, 6\)"):
        venv.step(np.zeros((2, 3)))
    with pytest.raises(ValueError, match=r"actions\[1\]: non-finite"):
        venv.step(np.array([[0.0] * 6, [0.0, np.nan, 0.0, 0.0, 0.0, 0.0]]))
    with pytest.raises(ValueError, match="num_envs"):
        PipeInsertion6DVecEnv(0)
    with pytest.raises(ValueError, match="either config or keyword overrides"):
        PipeInsertion6DVecEnv(1, config=CONFIG, condition=2)
    with pytest.raises(AttributeError, match="immutable"):
        venv.set_attr("config", None)
    assert venv.get_attr("config") == [venv.config, venv.config]
    T = venv.T_world_inner(1)
    assert T.shape == (4, 4) and venv.starts[1] is not None
    np.testing.assert_allclose(T, venv.starts[1].T_world_inner, atol=1e-12)


def test_vec_env_trains_with_sb3_ppo() -> None:
    from stable_baselines3 import PPO

    venv = PipeInsertion6DVecEnv(2, condition=1, max_episode_steps=20)
    model = PPO("MlpPolicy", venv, n_steps=32, batch_size=32, n_epochs=1, seed=0, device="cpu", verbose=0)
    model.learn(total_timesteps=64)
    action, _ = model.predict(venv.reset(), deterministic=True)
    assert action.shape == (2, 6)


def test_explicit_start_in_contact_is_refused() -> None:
    env = PipeInsertion6DEnv(config=CONFIG)
    inner = np.eye(4)
    inner[:3, 3] = [0.2, 0.009, 0.0]  # 4 mm into the wall
    with pytest.raises(ValueError, match="starts in contact"):
        env.reset(seed=0, options={"start": {"T_world_outer": np.eye(4), "T_world_inner": inner}})
    with pytest.raises(ValueError, match="T_world_inner"):
        env.reset(seed=0, options={"start": {"T_world_outer": np.eye(4)}})


# ---- state out and in --------------------------------------------------------------------------------------------

def _run(env: PipeInsertion6DEnv, actions: np.ndarray) -> list[bytes]:
    out = []
    for a in actions:
        obs, reward, terminated, truncated, info = env.step(a)
        out.append(obs.tobytes() + np.float64(reward).tobytes() + json.dumps(
            {k: np.asarray(v).tolist() for k, v in info.items()}).encode())
        if terminated or truncated:
            obs, _ = env.reset()
            out.append(obs.tobytes())
    return out


def _via_state(env: PipeInsertion6DEnv) -> PipeInsertion6DEnv:
    twin = PipeInsertion6DEnv(config=env.config)
    twin.set_state(json.loads(json.dumps(env.get_state())))
    return twin


@pytest.mark.parametrize("copier", [copy.deepcopy, lambda e: pickle.loads(pickle.dumps(e)), _via_state],
                         ids=["deepcopy", "pickle", "get_set_state_json"])
def test_env_copy_continues_bit_for_bit(copier: Callable[[PipeInsertion6DEnv], PipeInsertion6DEnv]) -> None:
    env = PipeInsertion6DEnv(config=CONFIG)
    env.reset(seed=5)
    rng = np.random.default_rng(1)
    _run(env, pushes(rng, 9))  # part-way through an episode
    twin = copier(env)
    assert twin.task is not env.task
    np.testing.assert_array_equal(twin.observe(), env.observe())
    assert twin.state.steps == env.state.steps > 0
    np.testing.assert_array_equal(twin.state.to_array(), env.state.to_array())
    actions = pushes(rng, 25)  # episode ends: resets drawn from the copied generator
    assert _run(twin, actions) == _run(env, actions)
    assert env.get_state() == twin.get_state()
    twin.step(np.ones(6))
    assert env.get_state() != twin.get_state()


def test_env_state_in_a_made_env_and_refusals() -> None:
    import gymnasium as gym

    env = gym.make("hapticsim/PipeInsertion6D-v0", max_episode_steps=25)
    env.reset(seed=3)
    env.step(np.array([1.0, 0.0, 0.0, 0.0, 0.0, 0.0]))
    twin = copy.deepcopy(env)
    for a in pushes(np.random.default_rng(2), 8):
        assert env.step(a)[0].tobytes() == twin.step(a)[0].tobytes()
    fresh = PipeInsertion6DEnv(config=CONFIG)
    state = fresh.get_state()
    assert state["rng"] is None and state["last_info"] is None and state["kind"] == "PipeInsertion6DEnv"
    _via_state(fresh)

    base = PipeInsertion6DEnv(config=CONFIG)
    base.reset(seed=1)
    base.step(np.zeros(6))
    good = base.get_state()
    before = json.dumps(base.get_state())
    bad_array = list(good["task_state"])
    bad_array[0] = 7.0
    for bad, message in [
        ({**good, "kind": "PipeInsertionEnv"}, "this is a 'PipeInsertionEnv' state"),
        ({**good, "config": {**good["config"], "max_episode_steps": 16}}, "taken with max_episode_steps=16"),
        ({**good, "task_state": bad_array}, "task_state: 6-DOF task state: version"),
        ({**good, "task_state": good["task_state"][:-1]}, "expected 311 values"),
        ({**good, "start": {"T_world_outer": np.eye(4).tolist()}}, "start: missing 'T_world_inner'"),
        ({**good, "last_info": {"is_success": False}}, "last_info: missing 'contact_ticks'"),
    ]:
        with pytest.raises(ValueError, match=message):
            base.set_state(bad)
        assert json.dumps(base.get_state()) == before
    with pytest.raises(ValueError, match="this is a 'PipeInsertion6DEnv' state"):
        from hapticsim.envs import PipeInsertionEnv

        PipeInsertionEnv().set_state(good)


def _vec_run(venv: PipeInsertion6DVecEnv, actions: np.ndarray) -> list[bytes]:
    out = []
    for a in actions:
        obs, rewards, dones, infos = venv.step(a)
        out.append(obs.tobytes() + rewards.tobytes() + dones.tobytes()
                   + json.dumps([{k: np.asarray(v).tolist() for k, v in i.items()} for i in infos]).encode())
    return out


def _vec_via_state(venv: PipeInsertion6DVecEnv) -> PipeInsertion6DVecEnv:
    twin = PipeInsertion6DVecEnv(venv.num_envs, config=venv.config)
    twin.set_state(json.loads(json.dumps(venv.get_state())))
    return twin


@pytest.mark.parametrize("copier", [copy.deepcopy, lambda v: pickle.loads(pickle.dumps(v)), _vec_via_state],
                         ids=["deepcopy", "pickle", "get_set_state_json"])
def test_vec_env_copy_continues_bit_for_bit(copier: Callable[[PipeInsertion6DVecEnv], PipeInsertion6DVecEnv]
                                            ) -> None:
    venv = PipeInsertion6DVecEnv(3, config=CONFIG, num_threads=2)
    venv.seed(4)
    venv.set_options([{"start": near_pad_start()}, {}, {}])
    venv.reset()
    rng = np.random.default_rng(8)
    _vec_run(venv, pushes(rng, 7, 3))
    twin = copier(venv)
    assert twin.batch is not venv.batch
    np.testing.assert_array_equal(twin.batch.get_states(), venv.batch.get_states())
    actions = pushes(rng, 20, 3)  # every env ends an episode and auto-resets from its generator
    assert _vec_run(twin, actions) == _vec_run(venv, actions)
    assert twin.get_state() == venv.get_state()
    venv.seed(100)
    venv.set_options([{}, {}, {"start": near_pad_start(0.001)}])
    twin = copier(venv)  # pending seeds and options survive too
    np.testing.assert_array_equal(venv.reset(), twin.reset())
    bad = venv.get_state()
    bad["task_states"][1][2] = float("nan")
    with pytest.raises(ValueError, match=r"task_states\[1\]: 6-DOF task state: body.pipe.position_m: non-finite"):
        twin.set_state(bad)
    with pytest.raises(ValueError, match="taken with num_envs=3, this VecEnv has 2"):
        PipeInsertion6DVecEnv(2, config=CONFIG).set_state(venv.get_state())


def test_vec_env_state_row_is_the_single_env_state() -> None:
    venv = PipeInsertion6DVecEnv(2, config=CONFIG)
    venv.seed(9)
    venv.reset()
    env = PipeInsertion6DEnv(config=CONFIG)
    env.reset(seed=10)
    np.testing.assert_array_equal(venv.batch.get_state(1), env.state.to_array())
    assert venv.get_state()["starts"][1] == env.get_state()["start"]


def test_core_6d_objects_pickle() -> None:
    for name in ("PipeInsertion6DParams", "PipeBody6DofParams", "GripComplianceParams", "ContactWrenchParams",
                 "ContactFeatureParams"):
        cls = getattr(_core, name)
        changed = _leaves(_perturb(cls()))
        default = _leaves(cls())
        for key in changed:
            assert not np.array_equal(changed[key], default[key]), f"{name}.{key}"
        for copier in (copy.deepcopy, lambda o: pickle.loads(pickle.dumps(o))):
            again = _leaves(copier(_perturb(cls())))
            assert again.keys() == changed.keys()
            for key in changed:
                np.testing.assert_array_equal(again[key], changed[key], err_msg=f"{name}.{key}")
    scene = _core.PipeScene()
    params = CONFIG.task_params(scene)
    task = pickle.loads(pickle.dumps(_core.PipeInsertion6DTask(scene, params)))
    _params_equal(task.params, params)
    start = _core.StartState6D(T_world_outer=np.eye(4), T_world_inner=near_pad_start().T_world_inner)
    again = pickle.loads(pickle.dumps(start))
    np.testing.assert_array_equal(again.T_world_inner, start.T_world_inner)
    layout = _core.task_state_6d_layout()
    assert layout[0] == ("version", 0, 1) and sum(size for _, _, size in layout) == _core.TASK_STATE_6D_SIZE
    state = _core.TaskState6D()
    obs = task.reset(state, start)
    assert obs.shape == (14,)
    assert pickle.loads(pickle.dumps(state)).to_array().tobytes() == state.to_array().tobytes()
    with pytest.raises(ValueError, match="TaskState6D.__setstate__: expected 1 fields, got 2"):
        _core.TaskState6D.__new__(_core.TaskState6D).__setstate__((state.to_array(), 1))


# ---- rendering -----------------------------------------------------------------------------------------------------

def test_env_and_vec_env_render() -> None:
    env = PipeInsertion6DEnv(config=CONFIG, render_mode="rgb_array")
    inner = np.eye(4)
    inner[:3, 3] = [0.2, 0.0, 0.0]
    env.reset(seed=0, options={"start": Start6D(np.eye(4), inner)})
    for _ in range(4):
        env.step(np.array([0.1, 1.0, 0.0, 0.0, 0.0, 0.0]))  # pressed on the wall: contact points drawn
    assert env.state.in_collision and len(env.state.contact_points_world_m) >= 1
    frame = env.render()
    assert frame is not None and frame.ndim == 3 and frame.dtype == np.uint8 and frame.std() > 0
    venv = PipeInsertion6DVecEnv(2, config=CONFIG, render_mode="rgb_array")
    venv.seed(0)
    venv.reset()
    images = venv.get_images()
    assert len(images) == 2 and all(i is not None and i.shape == frame.shape for i in images)
