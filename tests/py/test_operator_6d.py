"""The 6-DOF simulated operator (dci/operator_6d.py): success with tilt in conditions 1 and 2, seeded and
human-like variability (styles, misjudgement, noise, delay), poor operators slower."""

from __future__ import annotations

import numpy as np
import pytest

from hapticsim.dci.collect import STYLE_STREAM
from hapticsim.dci.operator import OperatorStyle
from hapticsim.dci.operator_6d import (
    SimulatedOperator6D,
    operator_action_6d,
    operator_view_6d,
    scripted_params_6d,
)
from hapticsim.envs.pipe_insertion_6d import PipeInsertion6DEnv

# Episodes per condition: with 50 of 50 successful the one-sided 95 % lower confidence bound on the success
# rate is 94 % (rule of three), and the test allows 2 failures (96 %); measured: 100/100 in each condition.
EPISODES = 50


def run_operator(env: PipeInsertion6DEnv, operator: SimulatedOperator6D, seed: int) -> dict[str, float]:
    obs, _ = env.reset(seed=seed)
    operator.reset(seed=seed)
    steps = 0
    actions = []
    while True:
        force, torque = operator.act(obs, operator_view_6d(env))
        action = operator_action_6d(force, torque, env.config.max_action_force_n, env.config.max_action_torque_n_m)
        actions.append(action)
        obs, _, terminated, truncated, info = env.step(action)
        steps += 1
        if terminated or truncated:
            return {"success": float(info["is_success"]), "steps": float(steps), "jams": float(operator.jams),
                    "impatient": float(operator.impatient),
                    "tilt0": float(env.start.T_world_inner[:3, 0] @ env.start.T_world_outer[:3, 0]),
                    "actions": np.asarray(actions)}  # type: ignore[dict-item]


def operator_for(seed: int, poor: bool = False) -> SimulatedOperator6D:
    rng = np.random.default_rng([seed, STYLE_STREAM])  # the collector's style draw
    return SimulatedOperator6D(OperatorStyle.poor(rng) if poor else OperatorStyle.sample(rng), seed=seed)


@pytest.mark.parametrize("condition", [1, 2])
def test_expert_operators_insert_tilted_pipes(condition: int) -> None:
    env = PipeInsertion6DEnv(condition=condition)
    results = [run_operator(env, operator_for(seed), seed) for seed in range(EPISODES)]
    successes = sum(r["success"] for r in results)
    assert successes >= EPISODES - 2, f"condition {condition}: {successes}/{EPISODES}"
    # the starts were tilted (up to 3 deg) and the operators are not all the same
    tilts = np.degrees(np.arccos(np.clip([r["tilt0"] for r in results], -1, 1)))
    assert tilts.max() > 2.0 and np.all(tilts <= 3.0 + 1e-6)
    steps = np.array([r["steps"] for r in results if r["success"]])
    assert 100 < steps.mean() < 400 and steps.std() > 10
    assert not any(r["impatient"] for r in results)  # experts align before their patience runs out


def test_seeded_and_varied() -> None:
    env = PipeInsertion6DEnv(condition=1)
    a = run_operator(env, operator_for(3), 3)
    b = run_operator(env, operator_for(3), 3)
    assert np.array_equal(a["actions"], b["actions"])  # type: ignore[arg-type]
    # same start, another demonstration seed for the same operator: other noise and misjudgement
    operator = operator_for(3)
    obs, _ = env.reset(seed=3)
    operator.reset(seed=4)
    f4, t4 = operator.act(obs, operator_view_6d(env))
    operator.reset(seed=3)
    f3, t3 = operator.act(obs, operator_view_6d(env))
    assert not np.allclose(f3, f4) and not np.allclose(t3, t4)
    styles = {operator_for(seed).style for seed in range(20)}
    assert len(styles) == 20 and len({s.reaction_delay_steps for s in styles}) == 3


def test_noise_free_operator_is_the_scripted_strategy() -> None:
    """With no noise, delay or misjudgement (skill 1) the operator commands exactly what the scripted 6-DOF
    controller does with the operator's parameters."""
    from hapticsim.controllers_6d import Scripted6DController

    style = OperatorStyle(reaction_delay_steps=0, force_noise_n=0.0, speed_preference=1.0, skill=1.0)
    operator = SimulatedOperator6D(style, seed=0)
    env = PipeInsertion6DEnv(condition=2)
    controller = Scripted6DController(env.scene.radial_clearance_m, 50.0, 5.0, scripted_params_6d(style))
    obs, _ = env.reset(seed=9)
    operator.reset(seed=9)
    for _ in range(80):
        force, torque = operator.act(obs, operator_view_6d(env))
        expected = controller.act(env.tip_in_outer_frame(), env.axis_in_outer_frame(), obs[0:3], obs[8:11],
                                  env.R_world_outer, bool(np.any(obs[0:6] != 0.0)))
        action = operator_action_6d(force, torque, 50.0, 5.0)
        assert np.allclose(action, expected, rtol=0, atol=1e-12)
        obs, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            break


def test_delay_acts_on_old_perception() -> None:
    style = OperatorStyle(reaction_delay_steps=2, force_noise_n=0.0, speed_preference=1.0, skill=1.0)
    delayed = SimulatedOperator6D(style, seed=0)
    env = PipeInsertion6DEnv(condition=1)
    obs, _ = env.reset(seed=2)
    first = delayed.act(obs, operator_view_6d(env))
    obs, *_ = env.step(operator_action_6d(*first, 50.0, 5.0))
    second = delayed.act(obs, operator_view_6d(env))
    # it still perceives the first view: the strategy's proportional terms are the same (its rate term is
    # zero on the first call and again zero on a repeated perception)
    assert np.allclose(first[0], second[0]) and np.allclose(first[1], second[1])


def test_poor_operators_are_slower() -> None:
    """Poor styles (slow, noisy, sloppy) take far longer; they run out of patience in front of the mouth and
    push in anyway, feeling their way in over the rim (and mostly get in: 9 of these 12 within 1000 steps)."""
    env = PipeInsertion6DEnv(condition=1)
    poor = [run_operator(env, operator_for(seed, poor=True), seed) for seed in range(12)]
    expert = [run_operator(env, operator_for(seed), seed) for seed in range(4)]
    assert np.mean([r["steps"] for r in poor]) > 2 * np.mean([r["steps"] for r in expert])
    assert sum(r["impatient"] for r in poor) >= 6 and sum(r["success"] for r in poor) >= 6


def test_bad_input_is_refused() -> None:
    operator = operator_for(0)
    env = PipeInsertion6DEnv(condition=1)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"obs: expected the 6-DOF force observation \(14,\)"):
        operator.act(np.zeros(8), operator_view_6d(env))
    with pytest.raises(ValueError, match="expected a finite force"):
        operator_action_6d(np.array([np.nan, 0, 0]), np.zeros(3), 50.0, 5.0)
    assert np.array_equal(operator_action_6d(np.array([100.0, -10, 0]), np.array([0, 10.0, -1]), 50.0, 5.0),
                          [1.0, -0.2, 0.0, 0.0, 1.0, -0.2])
