"""Bindings of the force and reward model (Eq. 1-3, 7-11): keyword names, shapes, dtypes, errors.

The physics is tested in C++ (tests/cpp/impedance, tests/cpp/task); the numbers here are a few
hand-worked cases that show the arguments reach the right parameters.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hapticsim import _core as core

N_UP = np.array([0.0, 0.0, 1.0])
ZERO = np.zeros(3)


def assert_vec3(value: object, expected: list[float], tol: float = 1e-9) -> None:
    assert isinstance(value, np.ndarray)
    assert value.dtype == np.float64
    assert value.shape == (3,)
    np.testing.assert_allclose(value, expected, rtol=0.0, atol=tol)


# ----- contact force: velocity, Eq. 3, 7, 8, 9 ------------------------------------------------------


def test_handle_velocity_keywords() -> None:
    v = core.handle_velocity(
        position_m=[0.003, -0.004, 0.001], previous_position_m=[0.001, 0.0, 0.001], dt_s=0.002
    )
    assert_vec3(v, [1.0, -2.0, 0.0])


def test_pre_collision_impulse_magnitude() -> None:
    # 2 kg * 5 m/s / 0.01 s = 1000 N
    f = core.pre_collision_impulse_magnitude(
        mass_kg=2.0, velocity_m_per_s=np.array([3.0, 4.0, 0.0]), dt_s=0.01
    )
    assert isinstance(f, float)
    assert f == pytest.approx(1000.0)
    # int inputs are accepted: 1 kg * 5 m/s / 1 s
    assert core.pre_collision_impulse_magnitude(
        mass_kg=1, velocity_m_per_s=[3, 4, 0], dt_s=1
    ) == pytest.approx(5.0)


def test_impulse_direction_float32_and_int_inputs() -> None:
    # v_hat = (0.6, 0, -0.8), v_hat.n = -0.8: d = (0.6, 0, 0.8)
    d = core.impulse_direction(
        velocity_m_per_s=np.array([3, 0, -4], dtype=np.int64), normal=np.array([0, 0, 1], dtype=np.float32)
    )
    assert_vec3(d, [0.6, 0.0, 0.8])
    # zero velocity: the normal itself
    assert_vec3(core.impulse_direction(velocity_m_per_s=ZERO, normal=[0.6, 0.8, 0.0]), [0.6, 0.8, 0.0])


def test_pre_collision_impulse_and_chain() -> None:
    assert_vec3(
        core.pre_collision_impulse(magnitude_n=1000.0, direction=[0.6, 0.0, 0.8]), [600.0, 0.0, 800.0]
    )
    params = core.ContactForceParams()
    assert params.mass_kg == 1.0
    params.mass_kg = 2.0
    f = core.pre_collision_impulse_from_motion(
        params, position_m=[0.003, 0.0, 0.006], previous_position_m=[0.0, 0.0, 0.01], normal=N_UP, dt_s=0.001
    )
    assert_vec3(f, [6000.0, 0.0, 8000.0], tol=1e-6)


def test_split_contact_force_returns_two_arrays() -> None:
    normal, friction = core.split_contact_force(force_n=[2.0, 1.0, 0.0], normal=[0.6, 0.8, 0.0])
    assert_vec3(normal, [1.2, 1.6, 0.0])
    assert_vec3(friction, [0.8, -0.6, 0.0])


# ----- shape, value and dtype errors ------------------------------------------------------------------


def test_shape_errors_name_the_argument() -> None:
    with pytest.raises(ValueError, match=r"normal: expected \(3,\), got \(2,\)"):
        core.impulse_direction(velocity_m_per_s=[1.0, 0.0, 0.0], normal=[0.0, 1.0])
    with pytest.raises(ValueError, match=r"force_n: expected \(3,\), got \(3, 1\)"):
        core.split_contact_force(force_n=np.zeros((3, 1)), normal=N_UP)
    with pytest.raises(ValueError, match=r"position_m: expected \(3,\)"):
        core.render_impedance(
            core.ImpedanceParams(),
            core.ImpedanceState(),
            position_m=[0.0] * 4,
            in_collision=False,
            contact_normal=N_UP,
            dt_s=0.001,
        )


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_inputs_raise_value_error(bad: float) -> None:
    with pytest.raises(ValueError, match="velocity_m_per_s"):
        core.impulse_direction(velocity_m_per_s=[0.0, bad, 0.0], normal=N_UP)
    with pytest.raises(ValueError, match="force_n"):
        core.split_contact_force(force_n=[bad, 0.0, 0.0], normal=N_UP)
    with pytest.raises(ValueError, match="dt_s"):
        core.handle_velocity(position_m=ZERO, previous_position_m=ZERO, dt_s=bad)
    with pytest.raises(ValueError, match="normal_n"):
        core.eq11_reward(
            core.RewardParams(),
            normal_n=[0, 0, bad],
            friction_n=ZERO,
            previous_normal_n=ZERO,
            previous_friction_n=ZERO,
        )


def test_non_unit_normal_raises_value_error() -> None:
    with pytest.raises(ValueError, match="normal"):
        core.split_contact_force(force_n=ZERO, normal=[0.0, 0.0, 2.0])
    with pytest.raises(ValueError, match="contact_normal"):
        core.motion_indicator(previous_position_m=ZERO, position_m=ZERO, anchor_m=ZERO, contact_normal=ZERO)


def test_non_numeric_dtype_raises_type_error() -> None:
    with pytest.raises(TypeError, match="normal"):
        core.impulse_direction(velocity_m_per_s=ZERO, normal=np.array(["a", "b", "c"]))


def test_non_positive_scalars_raise_value_error() -> None:
    with pytest.raises(ValueError, match="mass_kg"):
        core.pre_collision_impulse_magnitude(mass_kg=0.0, velocity_m_per_s=ZERO, dt_s=0.01)
    with pytest.raises(ValueError, match="dt_s"):
        core.pre_collision_impulse_magnitude(mass_kg=1.0, velocity_m_per_s=ZERO, dt_s=-1.0)


# ----- impedance: Eq. 1, Eq. 2, render_impedance -----------------------------------------------------


def test_motion_indicator_keywords_and_default() -> None:
    deeper = core.motion_indicator(
        previous_position_m=[0, 0, -0.001], position_m=[0, 0, -0.002], anchor_m=ZERO, contact_normal=N_UP
    )
    away = core.motion_indicator(
        previous_position_m=[0, 0, -0.002], position_m=[0, 0, -0.001], anchor_m=ZERO, contact_normal=N_UP
    )
    assert (deeper, away) == (1, 0)
    # first frame of contact: the collision direction is -n
    onset = core.motion_indicator(
        previous_position_m=[0, 0, 0.001],
        position_m=ZERO,
        anchor_m=ZERO,
        contact_normal=N_UP,
        first_contact_frame=True,
    )
    assert onset == 1


def test_impedance_params_fields_and_validate() -> None:
    p = core.ImpedanceParams()
    assert (p.stiffness_n_per_m, p.damping_n_s_per_m, p.inertia_kg) == (20000.0, 50.0, 0.0)
    assert_vec3(p.gravity_compensation_n, [0.0, 0.0, 0.0])
    p.gravity_compensation_n = np.array([0, 0, 2], dtype=np.int32)
    assert_vec3(p.gravity_compensation_n, [0.0, 0.0, 2.0])
    with pytest.raises(ValueError, match=r"gravity_compensation_n: expected \(3,\), got \(2,\)"):
        p.gravity_compensation_n = [1.0, 2.0]
    p.validate()
    p.stiffness_n_per_m = -1.0
    with pytest.raises(ValueError, match="stiffness_n_per_m"):
        p.validate()
    p = core.ImpedanceParams()
    p.damping_n_s_per_m = math.nan
    with pytest.raises(ValueError, match="damping_n_s_per_m"):
        p.validate()


def test_impedance_force_keywords() -> None:
    p = core.ImpedanceParams()
    p.inertia_kg = 0.5
    p.gravity_compensation_n = [0.0, 0.0, 1.5]
    # -(0.5 * -500 + 50 * -0.5 + 20000 * -0.001) + 1.5 = 296.5 N along +z
    f = core.impedance_force(
        p,
        delta_mov=1,
        delta_coll=1,
        displacement_m=[0, 0, -0.001],
        displacement_rate_m_per_s=[0, 0, -0.5],
        displacement_accel_m_per_s2=[0, 0, -500],
    )
    assert_vec3(f, [0.0, 0.0, 296.5])
    with pytest.raises(ValueError, match="delta_mov"):
        core.impedance_force(
            p,
            delta_mov=2,
            delta_coll=1,
            displacement_m=ZERO,
            displacement_rate_m_per_s=ZERO,
            displacement_accel_m_per_s2=ZERO,
        )


def test_render_impedance_latch_push_release() -> None:
    p = core.ImpedanceParams()
    p.gravity_compensation_n = [0.0, 0.0, 2.0]
    s = core.ImpedanceState()
    assert not s.in_contact and not s.has_previous

    out = core.render_impedance(
        p, s, position_m=[0, 0, 0.002], in_collision=False, contact_normal=N_UP, dt_s=0.001
    )
    assert_vec3(out.force_n, [0.0, 0.0, 2.0])
    assert (out.delta_mov, out.delta_coll) == (0, 0)

    out = core.render_impedance(p, s, position_m=ZERO, in_collision=True, contact_normal=N_UP, dt_s=0.001)
    assert s.in_contact
    assert_vec3(s.anchor_m, [0.0, 0.0, 0.0])
    assert_vec3(out.force_n, [0.0, 0.0, 2.0])

    # x_dis = -1 mm, rate -1 m/s: F_z = 20 + 50 + 2 = 72 N. A float32 position is accepted (its rounding,
    # ~5e-11 m, moves the force by ~3e-6 N).
    out = core.render_impedance(
        p,
        s,
        position_m=np.array([0, 0, -0.001], dtype=np.float32),
        in_collision=True,
        contact_normal=N_UP,
        dt_s=0.001,
    )
    assert out.delta_mov == 1
    assert_vec3(out.displacement_m, [0.0, 0.0, -0.001], tol=1e-9)
    assert_vec3(out.displacement_rate_m_per_s, [0.0, 0.0, -1.0], tol=1e-6)
    assert_vec3(out.force_n, [0.0, 0.0, 72.0], tol=1e-4)
    assert_vec3(s.previous_displacement_m, [0.0, 0.0, -0.001], tol=1e-9)
    assert_vec3(s.previous_displacement_rate_m_per_s, [0.0, 0.0, -1.0], tol=1e-6)

    # Moving away: g_c only.
    out = core.render_impedance(
        p, s, position_m=[0, 0, -0.0005], in_collision=True, contact_normal=N_UP, dt_s=0.001
    )
    assert out.delta_mov == 0
    assert_vec3(out.force_n, [0.0, 0.0, 2.0])

    # Separation releases the anchor; a zero normal is fine without collision.
    out = core.render_impedance(
        p, s, position_m=[0, 0, 0.001], in_collision=False, contact_normal=ZERO, dt_s=0.001
    )
    assert not s.in_contact
    assert_vec3(s.previous_position_m, [0.0, 0.0, 0.001])

    s.reset()
    assert not s.has_previous


def test_render_impedance_error_leaves_state_and_state_is_read_only() -> None:
    p = core.ImpedanceParams()
    s = core.ImpedanceState()
    core.render_impedance(p, s, position_m=[1, 2, 3], in_collision=True, contact_normal=N_UP, dt_s=0.01)
    with pytest.raises(ValueError, match="contact_normal"):
        core.render_impedance(
            p, s, position_m=[1, 2, 2], in_collision=True, contact_normal=[0, 0, 3], dt_s=0.01
        )
    with pytest.raises(ValueError, match="dt_s"):
        core.render_impedance(p, s, position_m=[1, 2, 2], in_collision=True, contact_normal=N_UP, dt_s=0)
    assert_vec3(s.previous_position_m, [1.0, 2.0, 3.0])
    assert_vec3(s.anchor_m, [1.0, 2.0, 3.0])
    with pytest.raises(AttributeError):
        s.in_contact = False  # type: ignore[misc]


# ----- reward ------------------------------------------------------------------------------------------


def test_reward_params_and_eq11() -> None:
    p = core.RewardParams()
    assert (p.max_steps, p.equal_tolerance_n) == (10000, 1e-9)
    p.max_steps = 100
    both_down = core.eq11_reward(
        p,
        normal_n=[0, 0, 3],
        friction_n=[1, 0, 0],
        previous_normal_n=[0, 0, 4],
        previous_friction_n=[0, 2, 0],
    )
    equal = core.eq11_reward(
        p, normal_n=ZERO, friction_n=ZERO, previous_normal_n=ZERO, previous_friction_n=ZERO
    )
    mixed = core.eq11_reward(
        p,
        normal_n=[0, 0, 3],
        friction_n=[1, 0, 0],
        previous_normal_n=[0, 0, 3],
        previous_friction_n=[2, 0, 0],
    )
    assert (both_down, equal, mixed) == pytest.approx((0.01, 0.0, -0.01))
    p.max_steps = 0
    with pytest.raises(ValueError, match="max_steps"):
        p.validate()
    p.max_steps = 100
    p.equal_tolerance_n = -1.0
    with pytest.raises(ValueError, match="equal_tolerance_n"):
        core.task_progress_reward(p, success=True)


def test_step_and_task_progress_reward() -> None:
    p = core.RewardParams()
    p.max_steps = 100
    assert core.task_progress_reward(p, success=True) == 1.0
    assert core.task_progress_reward(p, success=False) == pytest.approx(-0.01)
    r = core.step_reward(
        p,
        normal_n=[0, 0, 3],
        friction_n=[1, 0, 0],
        previous_normal_n=[0, 0, 4],
        previous_friction_n=[0, 2, 0],
        success=True,
    )
    assert r == pytest.approx(1.01)
    r = core.step_reward(
        p,
        normal_n=[0, 0, 5],
        friction_n=ZERO,
        previous_normal_n=ZERO,
        previous_friction_n=ZERO,
        success=False,
    )
    assert r == pytest.approx(-0.02)
