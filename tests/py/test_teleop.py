"""Teleoperation session without a browser: coupling, input lease, recording, saving, exact replay."""

from __future__ import annotations

import numpy as np
import pytest

from hapticsim.controllers import scripted_action
from hapticsim.dci.teleop import PRACTICE_SEED_OFFSET, CouplingParams, TeleopSession, coupling_force, next_slot
from hapticsim.demos import read_demonstration


class FakeClock:
    """A clock the test advances (the session's lease is measured on it)."""

    def __init__(self) -> None:
        self.t = 1000.0

    def __call__(self) -> float:
        return self.t


def scripted_hand_target(session: TeleopSession, stiffness: float) -> np.ndarray:
    """Where a hand imitating the scripted controller puts the target: the coupling then pulls with the
    controller's force (F = K (target - handle))."""
    env = session.env
    state = env._state
    action = scripted_action(env.tip_in_outer_frame(), np.asarray(state.previous_normal_force_n),
                             np.asarray(state.T_world_outer)[:3, :3], env.scene.radial_clearance_m,
                             env.config.max_action_force_n)
    return np.asarray(state.position_m) + action * env.config.max_action_force_n / stiffness


def test_coupling_force_is_a_saturated_spring_damper() -> None:
    p = CouplingParams(stiffness_n_per_m=1000.0, damping_n_s_per_m=10.0)
    f = coupling_force([0.01, 0.0, 0.0], [0.0, 0.0, 0.0], [0.1, 0.0, 0.0], p, max_force_n=50.0)
    np.testing.assert_allclose(f, [1000.0 * 0.01 - 10.0 * 0.1, 0.0, 0.0])
    big = coupling_force([1.0, 0.004, -1.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], p, max_force_n=50.0)
    np.testing.assert_allclose(big, [50.0, 4.0, -50.0])  # saturated per axis, as the action box
    assert np.all(coupling_force([1.0, 0, 0], [0, 0, 0], [0, 0, 0], p, 50.0, gain=0.0) == 0.0)


def test_lease_gain_falls_to_zero_within_100_ms_including_one_step() -> None:
    p = CouplingParams()
    assert p.lease_gain(0.0) == 1.0 and p.lease_gain(p.hold_s) == 1.0
    assert 0.0 < p.lease_gain(p.hold_s + p.fade_s / 2) < 1.0
    assert p.lease_gain(p.hold_s + p.fade_s) == 0.0 and p.lease_gain(float("inf")) == 0.0
    assert p.hold_s + p.fade_s + 0.020 <= 0.100  # last non-zero step ends within 100 ms of the last input
    with pytest.raises(ValueError, match="stiffness_n_per_m"):
        CouplingParams(stiffness_n_per_m=0.0)
    with pytest.raises(ValueError, match="hold_s"):
        CouplingParams(hold_s=float("nan"))


def test_handle_follows_the_target_and_stops_when_input_stops(tmp_path) -> None:
    clock = FakeClock()
    with TeleopSession(condition="fixed", out_dir=tmp_path, clock=clock) as s:
        start = s.frame().tip_position_m.copy()
        target = start + np.array([0.0, 0.01, -0.01])
        s.set_target(target)
        for _ in range(10):
            s.step()
            clock.t += s.step_period_s
            s.keepalive()
        moved = s.frame().tip_position_m - start
        assert moved[1] > 0.003 and moved[2] < -0.003 and abs(moved[0]) < 1e-6  # the way the target went
        # The input stops: the coupling force is zero from the first step after hold + fade (<= 100 ms).
        s.set_target(start + np.array([0.0, 0.05, 0.0]))
        forces = []
        for _ in range(8):
            s.step()
            forces.append(np.linalg.norm(s.status().coupling_force_n))
            clock.t += s.step_period_s
        assert forces[0] > 0.0
        zero_after = next(i for i, f in enumerate(forces) if f == 0.0)
        assert zero_after * s.step_period_s <= 0.100  # zero force from this step on: within 100 ms
        assert all(f == 0.0 for f in forces[zero_after:])
        s.set_target(start)
        s.release()
        s.step()
        assert np.linalg.norm(s.status().coupling_force_n) == 0.0


def test_new_episode_changes_the_start(tmp_path) -> None:
    with TeleopSession(condition=1, out_dir=tmp_path, seed=3) as s:
        first = s.status().episode_seed
        tip1 = s.frame().tip_position_m.copy()
        s.new_episode()
        assert s.status().episode_seed == first + 1 >= 3 + PRACTICE_SEED_OFFSET
        assert not np.array_equal(tip1, s.frame().tip_position_m)


def _drive_insertion(s: TeleopSession, clock: FakeClock, max_steps: int = 1000) -> None:
    k = s.coupling.stiffness_n_per_m
    for _ in range(max_steps):
        s.set_target(scripted_hand_target(s, k))
        if s.step() is None:
            return
        clock.t += s.step_period_s


def test_recorded_insertion_saves_loads_and_replays_exactly(tmp_path) -> None:
    clock = FakeClock()
    with TeleopSession(condition=1, out_dir=tmp_path, seed=7, clock=clock) as s:
        with pytest.raises(ValueError, match="nothing recorded"):
            s.save()
        slot = s.record()
        assert slot == 0 and s.status().episode_seed == 7
        _drive_insertion(s, clock)
        assert s.frame().success and not s.status().recording
        path = s.save()
        assert path.name == "demo_000.hsdemo" and s.status().saved == 1
    demo = read_demonstration(path)
    assert demo.success and demo.meta["operator_style"] == "human" and demo.meta["input"] == "browser-gizmo"
    assert demo.meta["seed"] == 7 and demo.meta["condition"] == 1
    assert 20 * (demo.length - 1) < demo.meta["tick_stats"]["ticks"] <= 20 * demo.length  # kept, this episode's
    np.testing.assert_array_equal(demo.replay("force"), demo.observations("force", include_final=True))
    # the actions are the coupling forces over F_max: inside the action box, saturated while pushing in
    assert np.all(np.abs(demo.actions()) <= 1.0) and np.max(demo.actions()[:, 0]) == 1.0


def test_stop_keeps_a_prefix_discard_drops_it_and_numbering_continues_after_collect(tmp_path) -> None:
    from hapticsim.dci.collect import collect

    collect(tmp_path, demos=2, condition=1, seed=0, progress=False)
    assert next_slot(tmp_path) == 2
    clock = FakeClock()
    with TeleopSession(condition=1, out_dir=tmp_path, seed=0, clock=clock) as s:
        assert s.record() == 2
        _drive_insertion(s, clock, max_steps=5)
        assert s.stop() == 5
        s.discard()
        with pytest.raises(ValueError, match="nothing recorded"):
            s.save()
        s.record()
        _drive_insertion(s, clock, max_steps=12)
        assert s.stop() == 12
        path = s.save()
    assert path.name == "demo_002.hsdemo"
    demo = read_demonstration(path)
    assert not demo.success and demo.length == 12 and demo.meta["seed"] == 2
    np.testing.assert_array_equal(demo.replay("force"), demo.observations("force", include_final=True))
    # collect in the same folder keeps the hand-made slot (same seed and condition) and numbers on after it
    paths = collect(tmp_path, demos=4, condition=1, seed=0, progress=False)
    assert [p.name for p in paths] == [f"demo_{i:03d}.hsdemo" for i in range(4)]
    assert read_demonstration(paths[2]).meta["operator_style"] == "human"
    assert isinstance(read_demonstration(paths[3]).meta["operator_style"], dict)
    # the mixed folder trains like any other: one set of (observation, action) pairs for the environment
    from hapticsim.demos import load_pairs
    from hapticsim.envs import EnvConfig

    obs, act = load_pairs(tmp_path, obs_mode="force", env_config=EnvConfig(condition=1))
    assert obs.shape == (sum(read_demonstration(p).length for p in paths), 8) and act.shape == (len(obs), 3)


def test_set_target_rejects_bad_input(tmp_path) -> None:
    with TeleopSession(out_dir=tmp_path) as s:
        with pytest.raises(ValueError, match="position_m"):
            s.set_target([0.0, float("nan"), 0.0])
        with pytest.raises(ValueError, match="position_m"):
            s.set_target([0.0, 0.0])
