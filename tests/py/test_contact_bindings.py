"""Binding surface of the geometry, contact query and haptic step: names, shapes, errors, dtypes."""

from __future__ import annotations

import numpy as np
import pytest

from hapticsim import _core


def pose(x: float, y: float = 0.0, z: float = 0.0) -> np.ndarray:
    t = np.eye(4)
    t[:3, 3] = (x, y, z)
    return t


@pytest.fixture(scope="module")
def scene() -> _core.PipeScene:
    return _core.PipeScene()


def test_scene_defaults_and_arrays(scene: _core.PipeScene) -> None:
    assert scene.radial_clearance_m == pytest.approx(0.005)
    assert scene.outer_plank_poses().shape == (64, 4, 4)
    assert scene.inner_plank_poses().shape == (64, 4, 4)
    assert scene.outer_plank_half_extents_m().shape == (3,)
    vertices, triangles = scene.outer_pipe_mesh()
    assert vertices.shape == (4 * 128, 3) and vertices.dtype == np.float64
    assert triangles.shape == (8 * 128, 3)


def test_invalid_scene_raises_value_error_naming_field() -> None:
    params = _core.PipeSceneParams()
    params.inner.outer_radius_m = 0.07
    with pytest.raises(ValueError, match="inner.outer_radius_m"):
        _core.PipeScene(params)
    params = _core.PipeSceneParams()
    params.pad_depth_m = 0.9
    with pytest.raises(ValueError, match="pad_depth_m"):
        params.validate()


def test_contact_query_keywords_and_results(scene: _core.PipeScene) -> None:
    query = _core.ContactQuery(scene=scene)
    result = query.query(T_world_outer=np.eye(4), T_world_inner=pose(0.2, 0.0052),
                         request=_core.ContactRequest(max_contacts=2))
    assert result.in_collision
    assert result.max_depth_m == pytest.approx(2e-4, abs=1e-9)
    assert len(result.contacts) <= 2
    np.testing.assert_allclose(result.contacts[0].normal_world, [0.0, -1.0, 0.0], atol=1e-9)
    assert result.closest_point_world_m.shape == (3,)
    free = query.query(np.eye(4), pose(0.3))
    assert not free.in_collision and free.contacts == []


def test_contact_query_dtypes(scene: _core.PipeScene) -> None:
    query = _core.ContactQuery(scene)
    as_f32 = query.query(np.eye(4, dtype=np.float32), pose(0.2, 0.0052).astype(np.float32))
    as_int = query.query(np.eye(4, dtype=np.int64), pose(0.2, 0.0052))
    as_list = query.query(np.eye(4).tolist(), pose(0.2, 0.0052).tolist())
    assert as_f32.in_collision and as_int.in_collision and as_list.in_collision
    with pytest.raises(TypeError, match="T_world_outer"):
        query.query(np.array([["a"] * 4] * 4), pose(0.2))


def test_contact_query_shape_and_value_errors(scene: _core.PipeScene) -> None:
    query = _core.ContactQuery(scene)
    with pytest.raises(ValueError, match=r"T_world_inner: expected \(4, 4\), got \(3,\)"):
        query.query(np.eye(4), np.zeros(3))
    bad = pose(0.2)
    bad[1, 3] = np.nan
    with pytest.raises(ValueError, match="T_world_inner"):
        query.query(np.eye(4), bad)
    sheared = np.eye(4)
    sheared[0, 1] = 0.3
    with pytest.raises(ValueError, match="T_world_outer"):
        query.query(sheared, pose(0.2))
    with pytest.raises(ValueError, match="max_contacts"):
        _core.ContactRequest(max_contacts=0)


def test_haptic_step_and_run_agree(scene: _core.PipeScene) -> None:
    step = _core.HapticStep(scene=scene, params=_core.HapticStepParams())
    path = np.stack([pose(0.2, 0.0049 + 1e-4 * i) for i in range(6)])
    run = step.run(state=_core.HapticStepState(), T_world_outer=np.eye(4), T_world_inner=path)
    state = _core.HapticStepState()
    for i, p in enumerate(path):
        out = step.step(state=state, T_world_outer=np.eye(4), T_world_inner=p)
        assert out.in_collision == run.in_collision[i]
        np.testing.assert_array_equal(out.rendered_force_n, run.rendered_force_n[i])
        np.testing.assert_array_equal(out.normal_force_n, run.normal_force_n[i])
        assert out._fields == run._fields
        for name in out._fields:  # every field of the single result is the trace's row
            np.testing.assert_array_equal(getattr(out, name), getattr(run, name)[i], err_msg=name)
    assert run.rendered_force_n.shape == (6, 3)
    assert len(run) == 6 and repr(run) == "HapticStepTrace(ticks=6)"
    assert run.step_ns.dtype == np.int64
    assert run.in_collision.tolist() == [False, False, True, True, True, True]
    # Pressing deeper every tick: the rendered force pushes back along -y.
    assert run.rendered_force_n[-1, 1] < 0.0
    with pytest.raises(ValueError, match=r"T_world_inner: expected \(N, 4, 4\), got \(4, 4\)"):
        step.run(_core.HapticStepState(), np.eye(4), np.eye(4))


def test_haptic_step_params_validation(scene: _core.PipeScene) -> None:
    params = _core.HapticStepParams()
    params.dt_s = -1.0
    with pytest.raises(ValueError, match="dt_s"):
        _core.HapticStep(scene, params)
    params = _core.HapticStepParams()
    params.contact.max_contacts = 0  # nested structs are edited in place
    with pytest.raises(ValueError, match="max_contacts"):
        params.validate()
