"""Bindings of the handle dynamics, the pipe-insertion task and the batch stepper.

Names, keywords, shapes, dtypes and error types only: the physics and the batched-vs-single
equality are tested in C++ (tests/cpp/task/test_handle_dynamics.cpp, test_pipe_insertion.cpp,
test_batch.cpp). A short batched-vs-single check here shows the arrays reach the right rows.
"""

from __future__ import annotations

import numpy as np
import pytest

from hapticsim import _core as core


@pytest.fixture(scope="module")
def scene() -> core.PipeScene:
    return core.PipeScene()


def start(x: float, y: float = 0.0, z: float = 0.0) -> core.StartState:
    return core.StartState(T_world_outer=np.eye(4), inner_tip_position_m=np.array([x, y, z]))


# ----- constants, enum, params -----------------------------------------------------------------


def test_obs_mode_and_dims() -> None:
    assert core.FORCE_OBS_DIM == 8
    assert core.VISUAL_OBS_DIM == 258
    assert core.POSITION_OBS_DIM == 2
    assert core.observation_dim(core.ObsMode.FORCE) == 8
    assert core.observation_dim(mode=core.ObsMode.VISUAL) == 258
    assert core.observation_dim(core.ObsMode.POSITION) == 2
    for mode, dim in ((core.ObsMode.FORCE, 9), (core.ObsMode.VISUAL, 259), (core.ObsMode.POSITION, 3)):
        assert core.observation_dim(mode, distance_obs=core.DistanceObs.LATERAL) == dim
        assert core.observation_dim(mode, core.DistanceObs.SCALAR) == dim - 1
    p = core.PipeInsertionParams()
    assert p.distance_obs == core.DistanceObs.SCALAR


def test_params_fields_and_validate() -> None:
    p = core.PipeInsertionParams()
    assert p.obs_mode == core.ObsMode.FORCE
    assert p.decision_period_ticks == 20
    assert p.max_episode_steps == 1000
    assert p.max_action_force_n == 50.0
    assert p.reward_equal_tolerance_n == pytest.approx(1e-9)
    assert isinstance(p.dynamics, core.HandleDynamicsParams)
    assert isinstance(p.normal_estimator, core.NormalEstimatorParams)
    assert isinstance(p.visual, core.VisualSensorParams)
    p.validate()
    p.decision_period_ticks = 0
    with pytest.raises(ValueError, match="decision_period_ticks"):
        p.validate()

    d = core.HandleDynamicsParams()
    assert (d.mass_kg, d.damping_n_s_per_m, d.dt_s) == (2.0, 200.0, 0.001)
    assert isinstance(d.contact, core.ImpedanceParams)
    assert isinstance(d.request, core.ContactRequest)
    assert d.contact.stiffness_n_per_m == 200000.0
    assert d.request.max_contacts == 1
    d.validate()
    d.mass_kg = -1.0
    with pytest.raises(ValueError, match="mass_kg"):
        d.validate()
    p = core.PipeInsertionParams()
    p.dynamics = d
    with pytest.raises(ValueError, match="dynamics.mass_kg"):
        p.validate()


# ----- handle dynamics -------------------------------------------------------------------------


def test_handle_state_properties() -> None:
    s = core.HandleState()
    assert s.position_m.shape == (3,)
    assert s.position_m.dtype == np.float64
    s.position_m = [0.1, 0.2, 0.3]
    s.velocity_m_per_s = np.array([1, 2, 3])  # integers are converted
    np.testing.assert_array_equal(s.position_m, [0.1, 0.2, 0.3])
    np.testing.assert_array_equal(s.velocity_m_per_s, [1.0, 2.0, 3.0])
    T = s.T_world_inner()
    assert T.shape == (4, 4)
    np.testing.assert_array_equal(T[:3, 3], [0.1, 0.2, 0.3])
    np.testing.assert_array_equal(T[:3, :3], np.eye(3))
    with pytest.raises(ValueError, match=r"position_m: expected \(3,\), got \(2,\)"):
        s.position_m = [0.0, 1.0]
    c = s.copy()
    c.position_m = [0.0, 0.0, 0.0]
    np.testing.assert_array_equal(s.position_m, [0.1, 0.2, 0.3])


def test_handle_dynamics_tick(scene: core.PipeScene) -> None:
    dyn = core.HandleDynamics(scene=scene, params=core.HandleDynamicsParams())
    assert dyn.params.mass_kg == 2.0
    s = core.HandleState()
    s.position_m = [0.2, 0.0, 0.0]
    for _ in range(300):
        out = dyn.tick(state=s, T_world_outer=np.eye(4), applied_force_n=np.array([0.0, 50.0, 0.0]))
    assert isinstance(out, core.HandleTickOutput)
    assert set(out._fields) == {
        "in_collision",
        "delta_mov",
        "pad_contact",
        "depth_m",
        "contact_point_world_m",
        "detection_normal_world",
        "contact_force_n",
    }
    assert out.in_collision is True
    assert 0.0 < out.depth_m < 0.002
    for key in ("contact_point_world_m", "detection_normal_world", "contact_force_n"):
        assert getattr(out, key).shape == (3,)
        assert getattr(out, key).dtype == np.float64
    np.testing.assert_allclose(out.detection_normal_world, [0.0, -1.0, 0.0], atol=1e-6)
    with pytest.raises(ValueError, match="applied_force_n"):
        dyn.tick(s, np.eye(4), [np.nan, 0.0, 0.0])
    with pytest.raises(ValueError, match=r"applied_force_n: expected \(3,\)"):
        dyn.tick(s, np.eye(4), [0.0, 0.0])
    with pytest.raises(ValueError, match=r"T_world_outer: expected \(4, 4\)"):
        dyn.tick(s, np.eye(3), [0.0, 0.0, 0.0])


# ----- one environment -------------------------------------------------------------------------


def test_start_state_keywords() -> None:
    T = np.eye(4)
    T[:3, 3] = [1.0, 2.0, 3.0]
    st = core.StartState(T_world_outer=T, inner_tip_position_m=[0.5, 2.0, 3.0])
    np.testing.assert_array_equal(st.T_world_outer, T)
    np.testing.assert_array_equal(st.inner_tip_position_m, [0.5, 2.0, 3.0])
    st.inner_tip_position_m = [0.0, 0.0, 0.0]
    np.testing.assert_array_equal(st.inner_tip_position_m, [0.0, 0.0, 0.0])
    default = core.StartState()
    np.testing.assert_array_equal(default.T_world_outer, np.eye(4))
    with pytest.raises(TypeError):
        core.StartState(T, [0.0, 0.0, 0.0])  # keyword-only
    with pytest.raises(ValueError, match=r"T_world_outer: expected \(4, 4\), got \(3, 3\)"):
        core.StartState(T_world_outer=np.eye(3))


@pytest.mark.parametrize(
    ("mode", "dim"),
    [(core.ObsMode.FORCE, 8), (core.ObsMode.VISUAL, 258), (core.ObsMode.POSITION, 2)],
)
def test_task_reset_step_shapes(scene: core.PipeScene, mode: core.ObsMode, dim: int) -> None:
    params = core.PipeInsertionParams()
    params.obs_mode = mode
    task = core.PipeInsertionTask(scene=scene, params=params)
    assert task.obs_dim == dim
    assert task.params.obs_mode == mode
    state = core.TaskState()
    assert state.done is True
    obs = task.reset(state=state, start=start(-0.1, 0.003, 0.004))
    assert obs.shape == (dim,)
    assert obs.dtype == np.float64
    np.testing.assert_allclose(obs[-2:], [-0.1, 0.005], atol=1e-12)
    result = task.step(state=state, action=np.array([1.0, 0.0, 0.0], dtype=np.float32))
    assert isinstance(result, tuple)
    assert len(result) == 5
    obs, reward, terminated, truncated, info = result
    assert obs.shape == (dim,)
    assert obs.dtype == np.float64
    assert isinstance(reward, float)
    assert terminated is False
    assert truncated is False
    assert isinstance(info, core.StepResult)
    assert (info.reward, info.terminated, info.truncated) == (reward, terminated, truncated)
    assert set(info._fields) == {
        "reward",
        "terminated",
        "truncated",
        "success",
        "contact_ticks",
        "max_depth_m",
        "normal_force_n",
        "friction_force_n",
        "applied_force_n",
    }
    assert info.success is False
    assert isinstance(info.contact_ticks, int)
    np.testing.assert_array_equal(info.applied_force_n, [50.0, 0.0, 0.0])
    np.testing.assert_array_equal(task.observe(state=state), obs)


def test_task_state_fields(scene: core.PipeScene) -> None:
    task = core.PipeInsertionTask(scene)
    state = core.TaskState()
    task.reset(state, start(0.2))
    for _ in range(10):
        task.step(state, [0.0, 1.0, 0.0])
    assert state.steps == 10
    assert state.done is False
    assert state.in_collision is True
    assert 0.0 < state.depth_m < 0.002
    for name in (
        "position_m",
        "velocity_m_per_s",
        "contact_point_world_m",
        "contact_force_n",
        "estimated_normal",
        "previous_normal_force_n",
        "previous_friction_force_n",
    ):
        value = getattr(state, name)
        assert value.shape == (3,), name
        assert value.dtype == np.float64, name
    assert state.T_world_outer.shape == (4, 4)
    assert state.T_world_inner.shape == (4, 4)
    np.testing.assert_array_equal(state.T_world_inner[:3, 3], state.position_m)
    assert state.estimated_normal[1] < -0.99
    with pytest.raises(AttributeError):
        state.steps = 3  # read-only
    snapshot = state.copy()
    task.step(state, [0.0, 1.0, 0.0])
    assert snapshot.steps == 10
    assert state.steps == 11


def test_task_bad_input(scene: core.PipeScene) -> None:
    params = core.PipeInsertionParams()
    params.max_episode_steps = 2
    task = core.PipeInsertionTask(scene, params)
    state = core.TaskState()
    with pytest.raises(RuntimeError, match="Reset"):
        task.step(state, [0.0, 0.0, 0.0])  # never reset
    with pytest.raises(ValueError, match="start: the inner pipe starts in contact"):
        task.reset(state, start(0.2, 0.006))
    task.reset(state, start(0.2))
    with pytest.raises(ValueError, match="action: non-finite value"):
        task.step(state, [0.0, np.nan, 0.0])
    with pytest.raises(ValueError, match="action: non-finite value"):
        task.step(state, [np.inf, 0.0, 0.0])
    with pytest.raises(ValueError, match=r"action: expected \(3,\), got \(4,\)"):
        task.step(state, [0.0, 0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match=r"action: expected \(3,\), got \(1, 3\)"):
        task.step(state, [[0.0, 0.0, 0.0]])
    with pytest.raises(TypeError):
        task.step(state, ["a", "b", "c"])
    assert state.steps == 0
    # Out-of-range finite actions are clipped.
    _, _, _, _, info = task.step(state, [5.0, -3.0, 0.25])
    np.testing.assert_array_equal(info.applied_force_n, [50.0, -50.0, 12.5])
    _, _, terminated, truncated, _ = task.step(state, [0.0, 0.0, 0.0])
    assert (terminated, truncated) == (False, True)
    assert state.done is True
    with pytest.raises(RuntimeError, match="done"):
        task.step(state, [0.0, 0.0, 0.0])


# ----- batch stepper ---------------------------------------------------------------------------


def test_batch_shapes_and_dtypes(scene: core.PipeScene) -> None:
    batch = core.BatchStepper(scene=scene, params=core.PipeInsertionParams(), num_envs=3, num_threads=2)
    assert batch.num_envs == 3
    assert batch.num_threads == 2
    assert batch.obs_dim == 8
    for i in range(3):
        row = batch.reset(env=i, start=start(-0.1 + 0.05 * i))
        assert row.shape == (8,)
        assert row.dtype == np.float64
    out = batch.step(actions=np.zeros((3, 3)))
    assert isinstance(out, core.BatchStepResult)
    assert len(out) == 3
    assert {"obs", *out._fields} == {
        "obs",
        "applied_force_n",
        "reward",
        "terminated",
        "truncated",
        "success",
        "contact_ticks",
        "max_depth_m",
        "normal_force_n",
        "friction_force_n",
    }
    expected = {
        "obs": ((3, 8), np.float64),
        "reward": ((3,), np.float64),
        "terminated": ((3,), np.bool_),
        "truncated": ((3,), np.bool_),
        "success": ((3,), np.bool_),
        "contact_ticks": ((3,), np.int32),
        "max_depth_m": ((3,), np.float64),
        "normal_force_n": ((3, 3), np.float64),
        "friction_force_n": ((3, 3), np.float64),
        "applied_force_n": ((3, 3), np.float64),
    }
    for key, (shape, dtype) in expected.items():
        assert getattr(out, key).shape == shape, key
        assert getattr(out, key).dtype == dtype, key
    state = batch.state(env=1)
    assert isinstance(state, core.TaskState)
    assert state.steps == 1


def test_batch_errors(scene: core.PipeScene) -> None:
    batch = core.BatchStepper(scene, core.PipeInsertionParams(), 2)
    assert batch.num_threads == 1
    with pytest.raises(IndexError):
        batch.state(2)
    with pytest.raises(IndexError):
        batch.reset(-1, start(0.2))
    batch.reset(0, start(0.2))
    with pytest.raises(RuntimeError, match="env 1"):
        batch.step(np.zeros((2, 3)))  # env 1 was never reset
    batch.reset(1, start(0.2))
    with pytest.raises(ValueError, match=r"actions: expected \(2, 3\), got \(2, 4\)"):
        batch.step(np.zeros((2, 4)))
    with pytest.raises(ValueError, match=r"actions: expected \(2, 3\), got \(6,\)"):
        batch.step(np.zeros(6))
    bad = np.zeros((2, 3))
    bad[1, 2] = np.nan
    with pytest.raises(ValueError, match="actions: non-finite value"):
        batch.step(bad)
    assert batch.state(0).steps == 0
    with pytest.raises(ValueError, match="num_threads"):
        core.BatchStepper(scene, core.PipeInsertionParams(), 2, num_threads=0)
    with pytest.raises(ValueError, match="num_envs"):
        core.BatchStepper(scene, core.PipeInsertionParams(), 0)


def test_batch_rows_match_single_tasks(scene: core.PipeScene) -> None:
    params = core.PipeInsertionParams()
    params.max_episode_steps = 30
    n = 4
    starts = [start(-0.05, 0.01 * i) for i in range(n)]
    batch = core.BatchStepper(scene, params, n, num_threads=3)
    task = core.PipeInsertionTask(scene, params)
    states = [core.TaskState() for _ in range(n)]
    for i in range(n):
        np.testing.assert_array_equal(batch.reset(i, starts[i]), task.reset(states[i], starts[i]))
    rng = np.random.default_rng(7)
    for _ in range(30):
        actions = rng.uniform(-1.2, 1.2, size=(n, 3))
        out = batch.step(actions)
        for i in range(n):
            obs, reward, terminated, truncated, info = task.step(states[i], actions[i])
            np.testing.assert_array_equal(out.obs[i], obs)
            assert out.reward[i] == reward
            assert out.terminated[i] == terminated
            assert out.truncated[i] == truncated
            np.testing.assert_array_equal(out.normal_force_n[i], info.normal_force_n)
            if terminated or truncated:
                np.testing.assert_array_equal(batch.reset(i, starts[i]), task.reset(states[i], starts[i]))


def test_results_are_read_only_typed_classes(scene: core.PipeScene) -> None:
    task = core.PipeInsertionTask(scene)
    state = core.TaskState()
    task.reset(state, start(-0.1))
    *_, result = task.step(state, [1.0, 0.0, 0.0])
    with pytest.raises(AttributeError):
        result.reward = 1.0  # type: ignore[misc]
    text = repr(result)
    assert text.startswith("StepResult(reward=") and "applied_force_n=[50, 0, 0]" in text
    assert isinstance(state.last_tick, core.HandleTickOutput)
    assert repr(state.last_tick).startswith("HandleTickOutput(in_collision=False, delta_mov=0")
    batch = core.BatchStepper(scene, core.PipeInsertionParams(), 2)
    for i in range(2):
        batch.reset(i, start(-0.1))
    out = batch.step(np.zeros((2, 3)))
    assert repr(out) == "BatchStepResult(num_envs=2)"
    # Columns are built once and cached read-only: the same array on every access, not writable.
    assert out.contact_ticks is out.contact_ticks
    for name in ("obs", *out._fields):
        column = getattr(out, name)
        assert not column.flags.writeable, name
        with pytest.raises(ValueError):
            column[0] = 1
    with pytest.raises(AttributeError):
        out.obs = np.zeros((2, 8))  # type: ignore[misc]


def test_batch_thread_count_is_capped(scene: core.PipeScene) -> None:
    cap = core.BatchStepper.max_threads()
    assert cap >= 64
    with pytest.raises(ValueError, match=rf"num_threads: must be in \[1, {cap}\].*got {cap + 1}"):
        core.BatchStepper(scene, core.PipeInsertionParams(), 2, cap + 1)
    with pytest.raises(ValueError, match="num_threads"):
        core.BatchStepper(scene, core.PipeInsertionParams(), 2, 0)
