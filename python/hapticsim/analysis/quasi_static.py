"""Quasi-static pushes of the 6-DOF inner pipe (`_core.PipeBody6Dof`), the simulated side of the Whitney checks
(issue 13 §3; the closed forms are in `hapticsim.analysis.whitney`).

Geometry of every push: outer pipe at the identity (bore axis +x, mouth at x = 0), the inner pipe tilted by θ
about +z (its tip towards +y), so that its tip rim touches the bore at +y and the mouth edge at -y touches its
surface. Both tubes have a plank face centred at ±y (plank k sits at angle 2πk/64 from +y), so at those two
contacts the tessellated walls lie on the true circles.

* `two_point_onset`: the handle (POSE mode, stiff grip, remote centre at the tip) holds the tilt and presses
  the tip lightly onto the wall while it moves in slowly; the onset is the tip depth of the first tick with a
  contact on each wall.
* `push`: Whitney's applied wrench at the tip centre, X = F_x/F_z, Y = M/(r F_z) in the diagram's signs
  (F_x from the tip's wall towards the mouth contact, i.e. along -y; M straightening, i.e. about -z), ramped
  from zero to `axial_force_n` with the ratios held. The grip's springs are off (1e-9) and its dampers act as
  dashpots to ground, so the pipe is a free rigid body under the applied wrench, the contacts and a light
  viscous drag. Outcome: slid in once the tip has advanced `slide_advance_m`, stopped once it has been at rest
  (tip speed below `rest_speed_m_per_s` for `rest_s`) after the ramp.
* `supported_push`: Whitney's compliantly supported peg for wedging: the handle (POSE mode, the grip's RCC at the
  tip) holds the tilt and moves in until its axial force reaches a maximum, then holds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from hapticsim import _core
from hapticsim.analysis.whitney import JammingDiagram, PegInHole, length_from_tip_depth_m, two_point_tip_depth_m

FloatArray = npt.NDArray[np.float64]
_IDENTITY = np.eye(4)


@dataclass(frozen=True)
class QuasiStaticConfig:
    """Scene and push settings (SI units). The defaults are the engine's default scene (120 mm bore, 110 mm
    pipe) with a stiffer contact than the haptic default, so that penetration stays far below the clearance."""

    bore_radius_m: float = 0.060
    inner_radius_m: float = 0.055
    friction_coefficient: float = 0.3
    contact_stiffness_n_per_m: float = 5.0e5
    contact_damping_n_s_per_m: float = 300.0
    axial_force_n: float = 20.0  # F_z at the end of the ramp
    ramp_s: float = 0.2
    max_duration_s: float = 2.0
    slide_advance_m: float = 0.03
    rest_speed_m_per_s: float = 5.0e-4
    rest_s: float = 0.1
    # The dashpots to ground at the tip (grip dampers, springs off): they make the pushes drag-dominated
    # (time constants m/B ~ 50 ms), so that a pipe turned over by a large moment settles into the opposite
    # two-point contact instead of bouncing off it.
    drag_n_s_per_m: float = 200.0
    angular_drag_n_m_s_per_rad: float = 2.0
    support_bending_stiffness_n_m_per_rad: float = 200.0  # `supported_push`'s RCC (the grip's default)
    support_speed_m_per_s: float = 0.05  # `supported_push`'s handle speed while its force is below the maximum
    match_radius_m: float = 1.0  # ContactWrenchParams.match_radius_m: wider than the bore (QuasiStaticRig._params)
    onset_speed_m_per_s: float = 0.02  # handle speed of `two_point_onset`
    onset_preload_n: float = 0.5  # lateral force pressing the tip onto its wall during `two_point_onset`

    def __post_init__(self) -> None:
        for name in (
            "bore_radius_m",
            "inner_radius_m",
            "contact_stiffness_n_per_m",
            "axial_force_n",
            "ramp_s",
            "max_duration_s",
            "slide_advance_m",
            "rest_speed_m_per_s",
            "rest_s",
            "onset_speed_m_per_s",
            "match_radius_m",
            "support_bending_stiffness_n_m_per_rad",
            "support_speed_m_per_s",
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"QuasiStaticConfig.{name} must be finite and > 0, got {value!r}")
        for name in ("friction_coefficient", "contact_damping_n_s_per_m", "drag_n_s_per_m",
                     "angular_drag_n_m_s_per_rad", "onset_preload_n"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"QuasiStaticConfig.{name} must be finite and >= 0, got {value!r}")
        if not self.inner_radius_m < self.bore_radius_m:
            raise ValueError(
                f"QuasiStaticConfig.inner_radius_m ({self.inner_radius_m!r}) must be < bore_radius_m "
                f"({self.bore_radius_m!r})"
            )

    @property
    def geometry(self) -> PegInHole:
        return PegInHole(2.0 * self.inner_radius_m, 2.0 * self.bore_radius_m, self.friction_coefficient)


@dataclass(frozen=True)
class PushOutcome:
    slid_in: bool
    advance_m: float  # tip travel along the bore during the push
    duration_s: float
    final_tilt_rad: float
    max_contacts: int


@dataclass(frozen=True)
class OnsetOutcome:
    tilt_rad: float  # commanded
    measured_tilt_rad: float  # the pipe's tilt at the onset tick
    simulated_depth_m: float  # tip centre's x at the first tick with a contact on both walls
    analytic_depth_m: float  # `whitney.two_point_tip_depth_m` at the commanded tilt


def pose(tilt_rad: float, tip_position_m: npt.ArrayLike) -> FloatArray:
    """Frame I's pose: rotation by tilt_rad about +z, the tip centre at tip_position_m (frame O = world)."""
    c, s = math.cos(tilt_rad), math.sin(tilt_rad)
    t = np.eye(4)
    t[:3, :3] = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
    t[:3, 3] = np.asarray(tip_position_m, dtype=np.float64)
    return t


def touching_tip_y_m(config: QuasiStaticConfig, tilt_rad: float) -> float:
    """The tip centre's y at which the tilted tip rim just touches the bore at +y (R - r cos θ)."""
    return config.bore_radius_m - config.inner_radius_m * math.cos(tilt_rad)


class QuasiStaticRig:
    """The scene and the three pipe models of one config: held by a stiff grip (`two_point_onset`), free under
    the applied wrench (`push`), held by the RCC (`supported_push`)."""

    def __init__(self, config: QuasiStaticConfig) -> None:
        self.config = config
        scene_params = _core.PipeSceneParams()
        scene_params.outer.bore_radius_m = config.bore_radius_m
        scene_params.inner.outer_radius_m = config.inner_radius_m
        self.scene = _core.PipeScene(scene_params)
        self._free = _core.PipeBody6Dof(self.scene, self._params(free=True))
        self._held = _core.PipeBody6Dof(self.scene, self._params(free=False))
        self._supported = _core.PipeBody6Dof(self.scene, self._params(free=False, support=True))
        self._length_m = float(scene_params.inner.length_m)

    def _params(self, free: bool, support: bool = False) -> _core.PipeBody6DofParams:
        cfg = self.config
        p = _core.PipeBody6DofParams()
        p.contact.impedance.stiffness_n_per_m = cfg.contact_stiffness_n_per_m
        p.contact.impedance.damping_n_s_per_m = cfg.contact_damping_n_s_per_m
        p.contact.impedance.friction_coefficient = cfg.friction_coefficient
        # ContactWrenchParams matches a point to the previous tick's across the pipe's axis only (contact_wrench.hpp),
        # so a line contact's point jumping along the pipe continues its point with the default 10 mm radius too.
        # The rig widens the radius to 1 m, more than the bore's diameter: across the axis as well a point
        # continues however far it moves, and features are told apart by their normals alone (opposite walls);
        # the Whitney checks (tests/py/test_whitney_analysis.py) are made with it.
        p.contact.match_radius_m = cfg.match_radius_m
        # POSE mode: the handle body's mass, inertia and damping are unused but enter Validate's stability bound.
        p.handle_mass_kg = 1.0e3
        p.handle_inertia_kg_m2 = 1.0e3
        p.handle_damping_n_s_per_m = 1e-3
        p.handle_angular_damping_n_m_s_per_rad = 1e-3
        g = p.grip
        g.compliance_centre_x_m = 0.0
        if free:
            for name in ("axial_stiffness_n_per_m", "lateral_stiffness_n_per_m", "torsional_stiffness_n_m_per_rad",
                         "bending_stiffness_n_m_per_rad"):
                setattr(g, name, 1e-9)
            g.axial_damping_n_s_per_m = cfg.drag_n_s_per_m
            g.lateral_damping_n_s_per_m = cfg.drag_n_s_per_m
            g.torsional_damping_n_m_s_per_rad = cfg.angular_drag_n_m_s_per_rad
            g.bending_damping_n_m_s_per_rad = cfg.angular_drag_n_m_s_per_rad
        else:
            # Holds the tilt against the tip's friction moment (μ·preload·r over 1e4 N·m/rad: ~1e-6 rad), damped
            # (about a third of critical for the pipe's bending about the tip) so the start transient dies out.
            g.bending_stiffness_n_m_per_rad = 1.0e4
            g.bending_damping_n_m_s_per_rad = 50.0
        if support:
            # An RCC at the tip with the grip's default compliance, bending as configured.
            g.bending_stiffness_n_m_per_rad = cfg.support_bending_stiffness_n_m_per_rad
            g.bending_damping_n_m_s_per_rad = 20.0
        p.validate(self.scene)
        return p

    def two_point_onset(self, tilt_rad: float, start_before_m: float = 0.01, overrun_m: float = 0.01) -> OnsetOutcome:
        """Move the held pipe in at `onset_speed_m_per_s` from `start_before_m` short of the analytic onset until
        a contact on each wall appears (or `overrun_m` past it: simulated depth nan)."""
        cfg = self.config
        analytic = two_point_tip_depth_m(cfg.geometry, tilt_rad)
        y_tip = touching_tip_y_m(cfg, tilt_rad)
        press = cfg.onset_preload_n / self._held.params.grip.lateral_stiffness_n_per_m
        x = analytic - start_before_m
        state = self._held.make_state(pose(tilt_rad, (x, y_tip, 0.0)))
        cmd = _core.HandleCommand()
        cmd.mode = _core.HandleCommandMode.POSE
        cmd.velocity_m_per_s = np.array([cfg.onset_speed_m_per_s, 0.0, 0.0])
        dt = self._held.params.dt_s
        steps = int(math.ceil((start_before_m + overrun_m) / (cfg.onset_speed_m_per_s * dt)))
        for _ in range(steps):
            x += cfg.onset_speed_m_per_s * dt
            cmd.T_world_handle = pose(tilt_rad, (x, y_tip + press, 0.0))
            out = self._held.step(state, _IDENTITY, cmd)
            normals_y = [float(c.normal_world[1]) for c in out.contacts]
            if any(n < -0.5 for n in normals_y) and any(n > 0.5 for n in normals_y):
                return OnsetOutcome(tilt_rad, float(out.tilt_rad), float(out.tip_position_world_m[0]), analytic)
        return OnsetOutcome(tilt_rad, float("nan"), float("nan"), analytic)

    def supported_push(self, tilt_rad: float, tip_depth_m: float, max_axial_force_n: float,
                       hold_s: float = 0.3) -> PushOutcome:
        """Whitney's compliantly supported peg: the handle holds the tilt through the RCC (centre at the tip) and
        moves in at `support_speed_m_per_s` while the grip's axial force on the pipe is below max_axial_force_n,
        from the pipe touching both walls at tip_depth_m; then it holds for hold_s. Slid in once the tip has
        advanced `slide_advance_m`; otherwise stopped (wedged or jammed), `max_contacts` and the advance say how."""
        cfg = self.config
        start = pose(tilt_rad, (tip_depth_m, touching_tip_y_m(cfg, tilt_rad), 0.0))
        state = self._supported.make_state(start)
        cmd = _core.HandleCommand()
        cmd.mode = _core.HandleCommandMode.POSE
        dt = self._supported.params.dt_s
        handle = start.copy()
        held_steps = 0
        hold_steps = int(math.ceil(hold_s / dt))
        steps = int(math.ceil(cfg.max_duration_s / dt)) + hold_steps
        max_contacts, advance, tilt = 0, 0.0, tilt_rad
        for k in range(steps):
            cmd.T_world_handle = handle
            cmd.velocity_m_per_s = np.zeros(3) if held_steps else np.array([cfg.support_speed_m_per_s, 0.0, 0.0])
            out = self._supported.step(state, _IDENTITY, cmd)
            advance = float(out.tip_position_world_m[0]) - tip_depth_m
            tilt = float(out.tilt_rad)
            max_contacts = max(max_contacts, int(out.num_contacts))
            if advance >= cfg.slide_advance_m:
                return PushOutcome(True, advance, (k + 1) * dt, tilt, max_contacts)
            if held_steps or float(out.grip_force_n[0]) >= max_axial_force_n:
                held_steps += 1
                if held_steps >= hold_steps:
                    return PushOutcome(False, advance, (k + 1) * dt, tilt, max_contacts)
            else:
                handle = handle.copy()
                handle[0, 3] += cfg.support_speed_m_per_s * dt
        return PushOutcome(False, advance, steps * dt, tilt, max_contacts)

    def whitney_length_m(self, tilt_rad: float, tip_depth_m: float) -> float:
        """Whitney's l (along the pipe from its tip face to the mouth contact) for a tip centre at tip_depth_m."""
        return length_from_tip_depth_m(self.config.geometry, tip_depth_m, tilt_rad)

    def push(self, tilt_rad: float, tip_depth_m: float, x_ratio: float, y_ratio: float,
             axial_force_n: float | None = None) -> PushOutcome:
        """Push the free pipe, started touching both walls (tip at +y, tilt θ, tip centre at tip_depth_m), with
        the ramped wrench (X, Y) = (x_ratio, y_ratio); see the module docstring for the outcome."""
        cfg = self.config
        force = cfg.axial_force_n if axial_force_n is None else axial_force_n
        start = pose(tilt_rad, (tip_depth_m, touching_tip_y_m(cfg, tilt_rad), 0.0))
        state = self._free.make_state(start)
        cmd = _core.HandleCommand()
        cmd.mode = _core.HandleCommandMode.POSE
        cmd.T_world_handle = start
        cmd.external_point_inner_m = np.zeros(3)
        direction = np.array([1.0, -x_ratio, 0.0])  # F_z along +x, F_x = X F_z along -y
        torque_dir = np.array([0.0, 0.0, -y_ratio * cfg.inner_radius_m])  # M = Y r F_z, straightening (-z)
        dt = self._free.params.dt_s
        steps = int(math.ceil(cfg.max_duration_s / dt))
        ramp_steps = cfg.ramp_s / dt
        rest_steps = int(math.ceil(cfg.rest_s / dt))
        x0 = float(tip_depth_m)
        previous = np.asarray(start[:3, 3], dtype=np.float64)
        at_rest = 0
        max_contacts = 0
        tilt = tilt_rad
        advance = 0.0
        window = np.zeros(rest_steps + 1)  # tip x over the last rest_s, for the timeout's verdict
        for k in range(steps):
            scale = force * min(1.0, (k + 1) / ramp_steps)
            cmd.external_force_n = scale * direction
            cmd.external_torque_n_m = scale * torque_dir
            try:
                out = self._free.step(state, _IDENTITY, cmd)
            except ValueError:
                # The speed guard: only a pipe that is sliding freely gets this fast.
                return PushOutcome(True, advance, (k + 1) * dt, tilt, max_contacts)
            tip = np.asarray(out.tip_position_world_m, dtype=np.float64)
            tip_x = float(tip[0])
            tilt = float(out.tilt_rad)
            max_contacts = max(max_contacts, int(out.num_contacts))
            advance = tip_x - x0
            if advance >= cfg.slide_advance_m:
                return PushOutcome(True, advance, (k + 1) * dt, tilt, max_contacts)
            # Tip speed plus the rotation's speed at the pipe's far end: both must have died out.
            speed = float(np.linalg.norm(tip - previous)) / dt + float(
                np.linalg.norm(np.asarray(out.angular_velocity_rad_per_s))
            ) * self._length_m
            previous = tip
            window[k % window.size] = tip_x
            if k > 0 and k + 1 >= ramp_steps and speed < cfg.rest_speed_m_per_s:
                at_rest += 1
                if at_rest >= rest_steps:
                    return PushOutcome(False, advance, (k + 1) * dt, tilt, max_contacts)
            else:
                at_rest = 0
        # Neither verdict within max_duration_s: still advancing over the last rest_s is sliding in.
        moved = tip_x - window[(steps - rest_steps - 1) % window.size]
        slid = moved > cfg.rest_speed_m_per_s * cfg.rest_s and advance > 0.0
        return PushOutcome(bool(slid), advance, steps * dt, tilt, max_contacts)


def onset_tilt_for_tip_depth(config: QuasiStaticConfig, tip_depth_m: float) -> float:
    """The tilt at which the pipe with its tip centre at tip_depth_m is in two-point contact (bisection of
    `two_point_tip_depth_m`, which decreases with the tilt on its branch)."""
    geom = config.geometry
    lo, hi = 1e-6, geom.max_in_plane_tilt_rad
    if not two_point_tip_depth_m(geom, hi) <= tip_depth_m:
        raise ValueError(
            f"onset_tilt_for_tip_depth: tip_depth_m must be >= {two_point_tip_depth_m(geom, hi)!r}, got {tip_depth_m!r}"
        )
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if two_point_tip_depth_m(geom, mid) > tip_depth_m else (lo, mid)
    return 0.5 * (lo + hi)


@dataclass(frozen=True)
class JammingGrid:
    """Simulated outcomes over a regular (X, Y) grid at one start depth, with Whitney's prediction."""

    tilt_rad: float
    tip_depth_m: float
    mu: float
    lam: float  # λ = l/(μ d) with Whitney's l of the start pose
    x: FloatArray  # (n,) X = F_x/F_z of each push
    y: FloatArray  # (n,) Y = M/(r F_z)
    gauge: FloatArray  # (n,) the parallelogram's gauge (< 1: slides in)
    slid_in: npt.NDArray[np.bool_]  # (n,) simulated
    advance_m: FloatArray  # (n,)

    def outside_band(self, band: float = 0.1) -> npt.NDArray[np.bool_]:
        """Points farther than `band` (relative, in the gauge) from the boundary."""
        return np.asarray(np.abs(self.gauge - 1.0) > band)

    def agreement(self, band: float = 0.1) -> float:
        """Fraction of the points outside the band whose simulated outcome is Whitney's."""
        keep = self.outside_band(band)
        if not keep.any():
            raise ValueError("JammingGrid.agreement: no grid point lies outside the band")
        return float(np.mean(self.slid_in[keep] == (self.gauge[keep] < 1.0)))


def jamming_grid(rig: QuasiStaticRig, tip_depth_m: float, n_x: int, n_y: int, span: float = 1.6) -> JammingGrid:
    """Pushes over an n_x × n_y grid of X in [-span/μ, span/μ] and Y in [-span (1 + 2λ), span (1 + 2λ)] (the
    parallelogram's extent times `span`), started in two-point contact at tip_depth_m (tilt from the closed
    form, `onset_tilt_for_tip_depth`)."""
    if n_x < 2 or n_y < 2:
        raise ValueError(f"jamming_grid: n_x and n_y must be >= 2, got {n_x!r}, {n_y!r}")
    cfg = rig.config
    if cfg.friction_coefficient <= 0.0:
        raise ValueError("jamming_grid: the config's friction_coefficient must be > 0")
    tilt = onset_tilt_for_tip_depth(cfg, tip_depth_m)
    diagram = JammingDiagram.at_depth(cfg.geometry, rig.whitney_length_m(tilt, tip_depth_m))
    xs = np.linspace(-span / diagram.mu, span / diagram.mu, n_x)
    ys = np.linspace(-span * (1.0 + 2.0 * diagram.lam), span * (1.0 + 2.0 * diagram.lam), n_y)
    gx, gy = (a.ravel() for a in np.meshgrid(xs, ys, indexing="ij"))
    outcomes = [rig.push(tilt, tip_depth_m, float(a), float(b)) for a, b in zip(gx, gy, strict=True)]
    return JammingGrid(
        tilt_rad=tilt,
        tip_depth_m=tip_depth_m,
        mu=diagram.mu,
        lam=diagram.lam,
        x=gx,
        y=gy,
        gauge=diagram.gauge(gx, gy),
        slid_in=np.array([o.slid_in for o in outcomes], dtype=bool),
        advance_m=np.array([o.advance_m for o in outcomes], dtype=np.float64),
    )
