"""Environment configuration: one dataclass, SI units in every name, mirrored by the YAML `hapticsim:` section.

Defaults equal the C++ core's (tests/py/test_env.py checks it), documented in
cpp/include/hapticsim/task/handle_dynamics.hpp and pipe_insertion.hpp.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from typing import Any

from hapticsim import _core
from hapticsim.envs.start_states import normalize_condition

OBS_MODES: dict[str, Any] = {
    "force": _core.ObsMode.FORCE,
    "visual": _core.ObsMode.VISUAL,
    "position": _core.ObsMode.POSITION,
}
DISTANCE_OBS: dict[str, Any] = {
    "scalar": _core.DistanceObs.SCALAR,    # the paper's distance from the outer pipe's axis (1 number)
    "lateral": _core.DistanceObs.LATERAL,  # its components y, z in the outer pipe's frame (2 numbers)
}
# The C++ parameter each field sets, as the core's validation names it: its messages are reworded with
# the field's name here.
_CORE_FIELD: dict[str, str] = {
    "dynamics.dt_s": "dt_s",
    "dynamics.mass_kg": "handle_mass_kg",
    "dynamics.damping_n_s_per_m": "handle_damping_n_s_per_m",
    "dynamics.contact.stiffness_n_per_m": "contact_stiffness_n_per_m",
    "dynamics.contact.damping_n_s_per_m": "contact_damping_n_s_per_m",
    "dynamics.contact.friction_coefficient": "friction_coefficient",
    "normal_estimator.num_rays": "num_normal_rays",
    "outer.bore_radius_m": "outer_bore_radius_m",
    "outer.wall_thickness_m": "outer_wall_thickness_m",
    "outer.length_m": "outer_length_m",
    "inner.outer_radius_m": "inner_outer_radius_m",
    "inner.wall_thickness_m": "inner_wall_thickness_m",
    "inner.length_m": "inner_length_m",
}
# Fields the Python side divides or counts by: checked here, before anything uses them.
_INT32 = 2**31
_AT_LEAST_ONE = ("decision_period_ticks", "max_episode_steps")
_POSITIVE = ("dt_s",)


def _core_message(message: str) -> str:
    """The core's validation message with its parameter paths replaced by this dataclass's field names."""
    for core, name in sorted(_CORE_FIELD.items(), key=lambda item: -len(item[0])):
        message = message.replace(core, name)
    return message


@dataclass
class EnvConfig:
    obs_mode: str = "force"              # force (8) | visual (258) | position (2)
    distance_obs: str = "scalar"         # scalar (the paper's) | lateral (+1 value: y, z of the tip, m)
    condition: str | int = 1             # "fixed" | 1 | 2 (start-state distribution, Sec. 5.2/5.3)
    decision_period_ticks: int = 20      # haptic ticks per policy step (20 x 1 ms = 20 ms)
    max_episode_steps: int = 1000        # policy steps before truncation; also the reward's MaxStep
    max_action_force_n: float = 50.0     # action 1.0 = this force per axis (N)
    dt_s: float = 0.001                  # haptic tick (s)
    handle_mass_kg: float = 2.0          # apparent mass of handle + inner pipe
    handle_damping_n_s_per_m: float = 200.0
    contact_stiffness_n_per_m: float = 200000.0   # K_c of Eq. 1
    contact_damping_n_s_per_m: float = 1000.0     # B_c of Eq. 1
    friction_coefficient: float = 0.3             # mu of the proxy friction cone
    num_normal_rays: int = 8                      # n_ray of Eq. 4-6
    outer_bore_radius_m: float = 0.060
    outer_wall_thickness_m: float = 0.010
    outer_length_m: float = 0.70
    inner_outer_radius_m: float = 0.055
    inner_wall_thickness_m: float = 0.005
    inner_length_m: float = 0.80
    pad_depth_m: float = 0.5

    def __post_init__(self) -> None:
        self.validate()

    def validate(self) -> None:
        """Raise ValueError naming the first bad field: types and finiteness here, ranges and geometry by
        the C++ parameter structs' own validation (their messages reworded with these field names)."""
        if self.obs_mode not in OBS_MODES:
            raise ValueError(f"obs_mode: expected one of {sorted(OBS_MODES)}, got {self.obs_mode!r}")
        if self.distance_obs not in DISTANCE_OBS:
            raise ValueError(f"distance_obs: expected one of {sorted(DISTANCE_OBS)}, got {self.distance_obs!r}")
        self.condition = normalize_condition(self.condition)
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name in ("obs_mode", "distance_obs", "condition"):
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError(f"{f.name}: expected a number, got {value!r}")
            if f.type == "int" and not isinstance(value, int):
                raise ValueError(f"{f.name}: expected an integer, got {value!r}")
            if f.type == "int" and not -_INT32 <= value < _INT32:
                raise ValueError(f"{f.name}: out of range, got {value!r}")
            if not math.isfinite(value):
                raise ValueError(f"{f.name}: must be finite, got {value!r}")
        for name in _AT_LEAST_ONE:
            if getattr(self, name) < 1:
                raise ValueError(f"{name}: must be >= 1, got {getattr(self, name)!r}")
        for name in _POSITIVE:
            if not getattr(self, name) > 0:
                raise ValueError(f"{name}: must be > 0, got {getattr(self, name)!r}")
        try:
            self.task_params()
            self.scene_params()
        except ValueError as err:
            raise ValueError(_core_message(str(err))) from None

    @property
    def obs_dim(self) -> int:
        """Length of this configuration's observation."""
        return int(_core.observation_dim(OBS_MODES[self.obs_mode], DISTANCE_OBS[self.distance_obs]))

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    def scene_params(self) -> _core.PipeSceneParams:
        p = _core.PipeSceneParams()
        p.outer.bore_radius_m = self.outer_bore_radius_m
        p.outer.wall_thickness_m = self.outer_wall_thickness_m
        p.outer.length_m = self.outer_length_m
        p.inner.outer_radius_m = self.inner_outer_radius_m
        p.inner.wall_thickness_m = self.inner_wall_thickness_m
        p.inner.length_m = self.inner_length_m
        p.pad_depth_m = self.pad_depth_m
        p.validate()
        return p

    def task_params(self) -> _core.PipeInsertionParams:
        p = _core.PipeInsertionParams()
        p.obs_mode = OBS_MODES[self.obs_mode]
        p.distance_obs = DISTANCE_OBS[self.distance_obs]
        p.decision_period_ticks = self.decision_period_ticks
        p.max_episode_steps = self.max_episode_steps
        p.max_action_force_n = self.max_action_force_n
        p.dynamics.dt_s = self.dt_s
        p.dynamics.mass_kg = self.handle_mass_kg
        p.dynamics.damping_n_s_per_m = self.handle_damping_n_s_per_m
        p.dynamics.contact.stiffness_n_per_m = self.contact_stiffness_n_per_m
        p.dynamics.contact.damping_n_s_per_m = self.contact_damping_n_s_per_m
        p.dynamics.contact.friction_coefficient = self.friction_coefficient
        p.normal_estimator.num_rays = self.num_normal_rays
        p.validate()
        return p
