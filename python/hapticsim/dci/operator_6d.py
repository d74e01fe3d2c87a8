"""A simulated expert operator for the 6-DOF (tilting) task, ``hapticsim/PipeInsertion6D-v0`` (issue 13 §4).

The strategy is the scripted 6-DOF one (:class:`hapticsim.controllers_6d.Scripted6DController`: the 3-DOF
force-guided law on the tip, a torque aligning the pipe's axis with the bore axis plus a yield along the felt
contact torque, no push into the mouth while tilted, a back-off when jammed), run on what a person perceives,
with the same seeded styles as the 3-DOF operator (:class:`hapticsim.dci.operator.OperatorStyle`):

- sight (the VR scene, privileged): the tip's position and the pipe's axis in the outer pipe's frame, each
  misjudged by a per-demonstration bias that grows as skill falls: laterally by up to a few centimetres
  (the 3-DOF operator's ``MISJUDGEMENT_AT_ZERO_SKILL_M``), and in direction by ``TILT_MISJUDGEMENT_AT_ZERO_SKILL_RAD``
  (it aligns the pipe with a slightly wrong axis); feeling the rim face shrinks the lateral bias and feeling a
  contact torque shrinks the tilt bias (it trusts the touch);
- touch: F_normal and the contact torque of the observation (what the walls exert on the pipe);
- a reaction delay: it acts on the observation and view ``reaction_delay_steps`` decision steps old;
- hand noise: seeded Gaussian force noise (N per axis) and torque noise (``force_noise_n`` x
  ``TORQUE_NOISE_LEVER_M``, N m per axis) on every command;
- a speed preference: the fraction of the maximum force it pushes (and approaches) with; its tilt gain falls
  with the delay as its lateral gain does (a delayed proportional correction would oscillate otherwise);
- patience: after ``PATIENCE_STEPS_AT_ZERO_SKILL`` + ``PATIENCE_STEPS_PER_SKILL`` x skill decision steps in
  front of the mouth (the tip within 5 cm of it) it stops waiting for the pipe to look straight and centred and
  pushes in (it no longer aligns the axis, the grip and the walls straighten the pipe, and it takes its lateral
  offset for within its tolerance, correcting it only that hard; the rim corrects it if it misses), as a slow
  operator who cannot get it right eventually does. Experts (skill >= 0.7: at least 360 steps) do not get there.

Forces and torques are in newtons and newton metres, world frame; the collector converts them into actions
(force / max_action_force_n, torque / max_action_torque_n_m, clipped).
"""

from __future__ import annotations

from collections import deque
from typing import Any

import numpy as np

from hapticsim.controllers_6d import Scripted6DController, Scripted6DParams
from hapticsim.dci.operator import MISJUDGEMENT_AT_ZERO_SKILL_M, RIM_CORRECTION, OperatorStyle

# Standard deviation (rad, per lateral component of the axis) of the misjudged axis direction at skill 0;
# it scales with 1 - skill (experts: up to 0.3 deg).
TILT_MISJUDGEMENT_AT_ZERO_SKILL_RAD = float(np.radians(1.0))
# Factor by which the tilt misjudgement shrinks each time a contact torque is felt.
TORQUE_CORRECTION = 0.3
# A contact torque above this (N m) is felt.
FELT_TORQUE_N_M = 0.2
# Hand torque noise per newton of force noise (m): 1 N of force noise comes with 0.02 N m of torque noise.
TORQUE_NOISE_LEVER_M = 0.02
# Decision steps in front of the mouth before the operator pushes in whatever the tilt: this + per skill x skill.
PATIENCE_STEPS_AT_ZERO_SKILL = 150
PATIENCE_STEPS_PER_SKILL = 300
# "In front of the mouth": the perceived tip this far before the mouth plane or closer (m).
WAITING_ZONE_M = 0.05


def scripted_params_6d(style: OperatorStyle) -> Scripted6DParams:
    """The scripted 6-DOF strategy's parameters for `style`: the 3-DOF operator's translational law
    (:meth:`OperatorStyle.controller_params`) and a tilt gain scaled like its lateral gain."""
    base = Scripted6DParams()
    scale = (0.4 + 0.6 * style.skill) / (1.0 + 0.5 * style.reaction_delay_steps)
    return Scripted6DParams(translation=style.controller_params(),
                            tilt_gain_n_m_per_rad=base.tilt_gain_n_m_per_rad * scale,
                            tilt_rate_gain_n_m_s_per_rad=base.tilt_rate_gain_n_m_s_per_rad * scale)


class SimulatedOperator6D:
    """A simulated operator of the 6-DOF task with a style (module docstring).

    ``act(obs, view)``: obs is the 6-DOF force observation (14,) (F_normal (3, N, world), F_friction (3), depth,
    distance, contact torque (3, N m, world), tilt, axis y, z) - what the operator feels; view is what it
    sees: ``tip_in_outer_m`` (3,), ``axis_in_outer`` (3,), ``R_world_outer`` (3, 3), ``clearance_m``,
    ``max_force_n`` and ``max_torque_n_m``. Returns (force (3,) N, torque (3,) N m), world frame, not clipped.
    """

    def __init__(self, style: OperatorStyle, seed: int = 0) -> None:
        self.style = style
        self.seed = int(seed)
        self.params = scripted_params_6d(style)
        self._controller: Scripted6DController | None = None
        self._clearance_m: float | None = None
        self.reset()

    def reset(self, seed: int | None = None) -> None:
        """New demonstration: clears the perception history and the strategy's state, reseeds the noise (from
        (self.seed, seed)) and draws this demonstration's lateral and tilt misjudgements."""
        entropy = [self.seed] if seed is None else [self.seed, int(seed)]
        self._rng = np.random.default_rng(entropy)
        sigma = MISJUDGEMENT_AT_ZERO_SKILL_M * (1.0 - self.style.skill)
        self._bias = np.concatenate([[0.0], self._rng.normal(0.0, sigma, 2)])
        tilt_sigma = TILT_MISJUDGEMENT_AT_ZERO_SKILL_RAD * (1.0 - self.style.skill)
        self._tilt_bias = np.concatenate([[0.0], self._rng.normal(0.0, tilt_sigma, 2)])
        self._history: deque[tuple[np.ndarray, dict[str, Any]]] = deque(maxlen=self.style.reaction_delay_steps + 1)
        self._touching_rim = False
        self._feeling_torque = False
        self._waiting_steps = 0
        self.impatient = False
        self.rim_touches = 0
        self.torque_touches = 0
        if self._controller is not None:
            self._controller.reset()

    @property
    def jams(self) -> int:
        """Jam back-offs of the current demonstration."""
        return 0 if self._controller is None else self._controller.jams

    def _strategy(self, view: dict[str, Any]) -> Scripted6DController:
        clearance = float(view["clearance_m"])
        if self._controller is None or clearance != self._clearance_m:
            self._controller = Scripted6DController(clearance, float(view["max_force_n"]),
                                                    float(view["max_torque_n_m"]), self.params)
            self._clearance_m = clearance
        return self._controller

    def act(self, obs: np.ndarray, view: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
        obs = np.asarray(obs, dtype=np.float64)
        if obs.shape != (14,):
            raise ValueError(f"obs: expected the 6-DOF force observation (14,), got shape {obs.shape}")
        self._history.append((obs.copy(), dict(view)))
        perceived_obs, perceived_view = self._history[0]  # reaction_delay_steps old (or the oldest seen)
        controller = self._strategy(perceived_view)
        R = np.asarray(perceived_view["R_world_outer"], dtype=np.float64)
        fn_outer = R.T @ perceived_obs[0:3]
        torque_outer = R.T @ perceived_obs[8:11]
        tip = np.asarray(perceived_view["tip_in_outer_m"], dtype=np.float64)
        on_rim = fn_outer[0] < -1.0 and tip[0] < 0.01
        if on_rim and not self._touching_rim:
            self._bias = self._bias * RIM_CORRECTION  # felt the rim: it now knows better where the bore is
            self.rim_touches += 1
        self._touching_rim = on_rim
        feeling = float(np.linalg.norm(torque_outer)) > FELT_TORQUE_N_M
        if feeling and not self._feeling_torque:
            self._tilt_bias = self._tilt_bias * TORQUE_CORRECTION  # the walls turn the pipe: it feels the axis
            self.torque_touches += 1
        self._feeling_torque = feeling
        axis = np.asarray(perceived_view["axis_in_outer"], dtype=np.float64) + self._tilt_bias
        axis = axis / np.linalg.norm(axis)
        perceived_depth = float(tip[0] + self._bias[0])
        self._waiting_steps = self._waiting_steps + 1 if -WAITING_ZONE_M <= perceived_depth < 0.0 else 0
        patience = PATIENCE_STEPS_AT_ZERO_SKILL + PATIENCE_STEPS_PER_SKILL * self.style.skill
        if self._waiting_steps > patience:
            self.impatient = True
        seen_tip = tip + self._bias
        if self.impatient:  # it no longer waits for the pipe to look straight and centred: it pushes in
            axis = np.array([1.0, 0.0, 0.0])
            offset = float(np.hypot(seen_tip[1], seen_tip[2]))
            tolerance = 0.9 * controller.params.translation.align_tolerance_m
            if offset > tolerance:
                seen_tip = np.concatenate([seen_tip[:1], seen_tip[1:] * (tolerance / offset)])
        in_contact = bool(np.any(perceived_obs[0:6] != 0.0))
        f_outer, t_outer = controller.wrench(seen_tip, axis, fn_outer, torque_outer, in_contact)
        noise_n = self.style.force_noise_n
        if noise_n > 0.0:
            f_noise = self._rng.normal(0.0, noise_n, 3)
            t_noise = self._rng.normal(0.0, noise_n * TORQUE_NOISE_LEVER_M, 3)
        else:
            f_noise, t_noise = np.zeros(3), np.zeros(3)
        force: np.ndarray = R @ f_outer + f_noise
        torque: np.ndarray = R @ t_outer + t_noise
        return force, torque


def operator_view_6d(env: Any) -> dict[str, Any]:
    """What the operator sees of a PipeInsertion6DEnv (unwrapped or not) in VR (privileged geometry)."""
    base = env.unwrapped
    return {"tip_in_outer_m": base.tip_in_outer_frame(), "axis_in_outer": base.axis_in_outer_frame(),
            "R_world_outer": base.R_world_outer, "clearance_m": float(base.scene.radial_clearance_m),
            "max_force_n": float(base.config.max_action_force_n),
            "max_torque_n_m": float(base.config.max_action_torque_n_m)}


def operator_action_6d(force_n: np.ndarray, torque_n_m: np.ndarray, max_force_n: float,
                       max_torque_n_m: float) -> np.ndarray:
    """The environment action (6,) float64 in [-1, 1] for an operator's (force, torque); ValueError when
    they are not finite 3-vectors."""
    f = np.asarray(force_n, dtype=np.float64)
    t = np.asarray(torque_n_m, dtype=np.float64)
    if f.shape != (3,) or t.shape != (3,) or not (np.all(np.isfinite(f)) and np.all(np.isfinite(t))):
        raise ValueError(f"operator.act: expected a finite force (3,) N and torque (3,) N m, got {f!r}, {t!r}")
    action: np.ndarray = np.clip(np.concatenate([f / max_force_n, t / max_torque_n_m]), -1.0, 1.0)
    return action
