"""Bindings of hapticsim/collision/ray_caster.hpp: keyword names, shapes, dtypes and error mapping."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hapticsim import _core as core


def pose(x: float = 0.0, y: float = 0.0, z: float = 0.0) -> np.ndarray:
    t = np.eye(4)
    t[:3, 3] = (x, y, z)
    return t


@pytest.fixture(scope="module")
def scene() -> core.PipeScene:
    return core.PipeScene()


@pytest.fixture(scope="module")
def caster(scene: core.PipeScene) -> core.RayCaster:
    return core.RayCaster(scene=scene)


def test_constants_and_enum() -> None:
    assert core.VISUAL_RAYS == 64
    assert core.VISUAL_RINGS * core.VISUAL_AZIMUTHS == 64
    assert int(core.RayHitType.OUTER_PIPE) == 0
    assert int(core.RayHitType.PAD) == 1
    assert int(core.RayHitType.NOTHING) == 2


def test_params_defaults_readwrite_and_validate() -> None:
    p = core.NormalEstimatorParams()
    assert p.num_rays == 8
    assert p.cone_half_angle_deg == pytest.approx(40.0)
    assert p.standoff_m == pytest.approx(0.004)
    p.validate()
    p.num_rays = 2
    with pytest.raises(ValueError, match="num_rays"):
        p.validate()
    p = core.NormalEstimatorParams()
    p.cone_half_angle_deg = 45.0
    with pytest.raises(ValueError, match="cone_half_angle_deg"):
        p.validate()

    v = core.VisualSensorParams()
    assert v.max_range_m == pytest.approx(1.5)
    assert v.mount_offset_m == 0.0
    v.validate()
    v.max_range_m = -1.0
    with pytest.raises(ValueError, match="max_range_m"):
        v.validate()


def test_estimate_normal_keywords_and_output(caster: core.RayCaster, scene: core.PipeScene) -> None:
    theta = 0.3
    radial = np.array([0.0, math.cos(theta), math.sin(theta)])
    contact = np.array([0.25, 0.0, 0.0]) + (scene.outer_bore_radius_m + 0.0005) * radial
    est = caster.estimate_normal(
        T_world_outer=np.eye(4),
        contact_point_m=contact,
        approach_direction=radial,
        params=core.NormalEstimatorParams(),
    )
    assert isinstance(est, core.NormalEstimate)
    assert est.normal.shape == (3,) and est.normal.dtype == np.float64
    assert est.centroid_m.shape == (3,) and est.centroid_m.dtype == np.float64
    assert est.num_hits == 8
    assert est.used_fallback is False
    angle = math.degrees(math.acos(float(np.clip(est.normal @ -radial, -1.0, 1.0))))
    assert angle < 2.0
    # Default params, int and float32 inputs.
    est2 = caster.estimate_normal(
        T_world_outer=np.eye(4, dtype=np.int64),
        contact_point_m=contact.astype(np.float32),
        approach_direction=[0, 1, 0],
    )
    assert est2.used_fallback is False
    # Free space: fallback to -approach.
    est3 = caster.estimate_normal(
        T_world_outer=np.eye(4), contact_point_m=[0.3, 0.0, 0.0], approach_direction=[0.0, 0.0, 2.0]
    )
    assert est3.used_fallback is True
    np.testing.assert_allclose(est3.normal, [0.0, 0.0, -1.0])


def test_sense_visual_shape_dtype_one_hot(caster: core.RayCaster, scene: core.PipeScene) -> None:
    obs = caster.sense_visual(
        T_world_outer=np.eye(4), T_world_inner=pose(-0.1), params=core.VisualSensorParams()
    )
    assert isinstance(obs, np.ndarray)
    assert obs.shape == (64, 4) and obs.dtype == np.float64
    assert obs.flags.c_contiguous
    np.testing.assert_array_equal(obs[:, :3].sum(axis=1), np.ones(64))
    assert set(np.unique(obs[:, :3])) <= {0.0, 1.0}
    # Ring 0 sees the pad at the analytic distance, the outer rings the outer pipe.
    dirs = core.RayCaster.visual_ray_directions()
    assert dirs.shape == (64, 3)
    assert np.all(obs[:16, 1] == 1.0)
    np.testing.assert_allclose(obs[:16, 3] * dirs[:16, 0], scene.params.pad_depth_m + 0.1, atol=1e-9)
    assert np.all(obs[16:, 0] == 1.0)
    # Facing away: nothing at max range; int pose arrays accepted.
    away = np.diag([-1, -1, 1, 1]).astype(np.int32)
    away[0, 3] = -1
    p = core.VisualSensorParams()
    p.max_range_m = 2.0
    none = caster.sense_visual(T_world_outer=np.eye(4), T_world_inner=away, params=p)
    np.testing.assert_array_equal(none[:, 2], np.ones(64))
    np.testing.assert_array_equal(none[:, 3], np.full(64, 2.0))


def test_cast_ray(caster: core.RayCaster, scene: core.PipeScene) -> None:
    hit = caster.cast_ray(
        T_world_outer=np.eye(4), origin_m=[-0.2, 0, 0], direction=[1, 0, 0], max_range_m=1.5
    )
    assert hit.type == core.RayHitType.PAD
    assert hit.distance_m == pytest.approx(scene.params.pad_depth_m + 0.2, abs=1e-9)
    assert hit.point_m.shape == (3,) and hit.normal.shape == (3,)
    np.testing.assert_allclose(hit.normal, [-1.0, 0.0, 0.0], atol=1e-12)
    miss = caster.cast_ray(T_world_outer=np.eye(4), origin_m=[-0.2, 0, 0], direction=[-1, 0, 0])
    assert miss.type == core.RayHitType.NOTHING
    assert miss.distance_m == pytest.approx(1.5)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"T_world_outer": np.eye(3)}, "T_world_outer"),
        ({"contact_point_m": np.zeros(4)}, "contact_point_m"),
        ({"approach_direction": np.zeros((3, 1))}, "approach_direction"),
        ({"contact_point_m": [np.nan, 0.0, 0.0]}, "contact_point"),
        ({"approach_direction": [0.0, 0.0, 0.0]}, "approach_direction"),
        ({"T_world_outer": np.full((4, 4), np.nan)}, "T_world_outer"),
    ],
)
def test_estimate_normal_rejects_bad_input(
    caster: core.RayCaster, kwargs: dict[str, object], match: str
) -> None:
    args: dict[str, object] = {
        "T_world_outer": np.eye(4),
        "contact_point_m": [0.3, 0.0, 0.06],
        "approach_direction": [0.0, 0.0, 1.0],
    }
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        caster.estimate_normal(**args)


def test_sense_visual_and_cast_ray_reject_bad_input(caster: core.RayCaster) -> None:
    with pytest.raises(ValueError, match="T_world_inner"):
        caster.sense_visual(T_world_outer=np.eye(4), T_world_inner=np.eye(4)[:3])
    sheared = np.eye(4)
    sheared[0, 1] = 0.5
    with pytest.raises(ValueError, match="T_world_inner"):
        caster.sense_visual(T_world_outer=np.eye(4), T_world_inner=sheared)
    bad = core.VisualSensorParams()
    bad.max_polar_angle_deg = float("nan")
    with pytest.raises(ValueError, match="max_polar_angle_deg"):
        caster.sense_visual(T_world_outer=np.eye(4), T_world_inner=np.eye(4), params=bad)
    with pytest.raises(ValueError, match="origin_m"):
        caster.cast_ray(T_world_outer=np.eye(4), origin_m=[0.0, 0.0], direction=[1.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="direction"):
        caster.cast_ray(T_world_outer=np.eye(4), origin_m=[0.0, 0.0, 0.0], direction=[np.inf, 0.0, 0.0])
    with pytest.raises(ValueError, match="max_range_m"):
        caster.cast_ray(
            T_world_outer=np.eye(4), origin_m=[0.0, 0.0, 0.0], direction=[1.0, 0.0, 0.0], max_range_m=0.0
        )
    with pytest.raises(TypeError):
        caster.cast_ray(T_world_outer=np.eye(4), origin_m=["a", "b", "c"], direction=[1.0, 0.0, 0.0])
