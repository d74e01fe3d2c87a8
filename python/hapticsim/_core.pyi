"""
hapticsim C++ core: pipe geometry, FCL contacts, Bullet ray casting, Eq. 1-11 force model.
"""
from __future__ import annotations
import collections.abc
import numpy
import numpy.typing
import typing
__all__: list[str] = ['ACTION_DIM_6D', 'AnchorMode', 'BatchStepResult', 'BatchStepResult6D', 'BatchStepper', 'BatchStepper6D', 'BridgeCounters', 'ContactFeatureParams', 'ContactForceParams', 'ContactPoint', 'ContactPointForce', 'ContactQuery', 'ContactRequest', 'ContactResult', 'ContactWrenchParams', 'DeviceBridge', 'DeviceBridgeParams', 'DeviceInput', 'DistanceObs', 'FORCE_OBS_DIM', 'FORCE_OBS_DIM_6D', 'FeedbackFlags', 'GripComplianceParams', 'HandleCommand', 'HandleCommandMode', 'HandleDynamics', 'HandleDynamicsParams', 'HandleState', 'HandleTickOutput', 'HapticLoop', 'HapticLoopParams', 'HapticStep', 'HapticStepOutput', 'HapticStepParams', 'HapticStepState', 'HapticStepTrace', 'IkRequest', 'IkResult', 'ImpedanceOutput', 'ImpedanceParams', 'ImpedanceState', 'InnerPipeParams', 'MAX_NORMAL_RAYS', 'MassProperties', 'NormalEstimate', 'NormalEstimatorParams', 'ObsMode', 'OuterPipeParams', 'POSITION_OBS_DIM', 'POSITION_OBS_DIM_6D', 'PandaModel', 'PandaParams', 'PipeBody6Dof', 'PipeBody6DofParams', 'PipeBody6DofState', 'PipeBody6DofTrace', 'PipeInsertion6DParams', 'PipeInsertion6DTask', 'PipeInsertionParams', 'PipeInsertionTask', 'PipeScene', 'PipeSceneParams', 'PipeStep6DofOutput', 'RayCaster', 'RayHit', 'RayHitType', 'RealtimeScheduling', 'RewardParams', 'RigidBodyState', 'StartState', 'StartState6D', 'StepResult', 'StepResult6D', 'TASK_STATE_6D_SIZE', 'TASK_STATE_6D_VERSION', 'TASK_STATE_SIZE', 'TASK_STATE_VERSION', 'TaskState', 'TaskState6D', 'TickEvent', 'TickStats', 'UNIT_NORMAL_TOLERANCE', 'VISUAL_AZIMUTHS', 'VISUAL_OBS_DIM', 'VISUAL_OBS_DIM_6D', 'VISUAL_RAYS', 'VISUAL_RINGS', 'VisualSensorParams', 'eq11_reward', 'handle_velocity', 'impedance_force', 'impulse_direction', 'motion_indicator', 'observation_dim', 'observation_dim_6d', 'pre_collision_impulse', 'pre_collision_impulse_from_motion', 'pre_collision_impulse_magnitude', 'project_proxy_anchor', 'render_impedance', 'run_visual', 'safe_feedback', 'split_contact_force', 'step_reward', 'task_progress_reward', 'task_state_6d_layout', 'task_state_layout', 'tube_mass_properties']
class OuterPipeParams:
    """
    Outer (fixed) pipe: bore radius, wall thickness, length, in metres.
    """
    def __getstate__(self) -> tuple[typing.Any, typing.Any, typing.Any]:
        ...
    def __init__(self) -> None:
        ...
    def __setstate__(self, arg0: tuple[typing.Any, ...]) -> None:
        ...
    @property
    def bore_radius_m(self) -> float:
        ...
    @bore_radius_m.setter
    def bore_radius_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def length_m(self) -> float:
        ...
    @length_m.setter
    def length_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def wall_thickness_m(self) -> float:
        ...
    @wall_thickness_m.setter
    def wall_thickness_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class InnerPipeParams:
    """
    Inner (moving) pipe: outer radius, wall thickness, length, in metres.
    """
    def __getstate__(self) -> tuple[typing.Any, typing.Any, typing.Any]:
        ...
    def __init__(self) -> None:
        ...
    def __setstate__(self, arg0: tuple[typing.Any, ...]) -> None:
        ...
    @property
    def length_m(self) -> float:
        ...
    @length_m.setter
    def length_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def outer_radius_m(self) -> float:
        ...
    @outer_radius_m.setter
    def outer_radius_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def wall_thickness_m(self) -> float:
        ...
    @wall_thickness_m.setter
    def wall_thickness_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class PipeSceneParams:
    """
    Both pipes, the success pad and the mesh resolutions.
    """
    inner: InnerPipeParams
    outer: OuterPipeParams
    def __getstate__(self) -> tuple[typing.Any, typing.Any, typing.Any, typing.Any, typing.Any, typing.Any]:
        ...
    def __init__(self) -> None:
        ...
    def __setstate__(self, arg0: tuple[typing.Any, ...]) -> None:
        ...
    def validate(self) -> None:
        """
        Raise ValueError naming the first invalid field.
        """
    @property
    def collision_segments(self) -> int:
        ...
    @collision_segments.setter
    def collision_segments(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def pad_depth_m(self) -> float:
        ...
    @pad_depth_m.setter
    def pad_depth_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def pad_thickness_m(self) -> float:
        ...
    @pad_thickness_m.setter
    def pad_thickness_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def ray_mesh_segments(self) -> int:
        ...
    @ray_mesh_segments.setter
    def ray_mesh_segments(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
class PipeScene:
    """
    Immutable pipe geometry. Frame O: outer pipe axis +x, mouth at x = 0. Frame I: inner pipe axis +x, tip at x = 0, body towards -x.
    """
    def __getstate__(self) -> tuple[PipeSceneParams]:
        ...
    def __init__(self, params: PipeSceneParams = ...) -> None:
        ...
    def __setstate__(self, arg0: tuple[typing.Any, ...]) -> None:
        ...
    def inner_plank_half_extents_m(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (axial, radial, tangential) half extents of an inner plank, metres.
        """
    def inner_plank_poses(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (N, 4, 4) poses of the inner pipe's box planks in frame I.
        """
    def outer_pipe_mesh(self) -> tuple[numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.int32]]:
        """
        (vertices (V, 3) metres, triangles (T, 3)) of the outer pipe's ray-casting mesh in frame O.
        """
    def outer_plank_half_extents_m(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (axial, radial, tangential) half extents of an outer plank, metres.
        """
    def outer_plank_poses(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (N, 4, 4) poses of the outer pipe's box planks in frame O.
        """
    @property
    def inner_hollow_radius_m(self) -> float:
        ...
    @property
    def inner_outer_radius_m(self) -> float:
        ...
    @property
    def outer_bore_radius_m(self) -> float:
        ...
    @property
    def outer_surface_radius_m(self) -> float:
        ...
    @property
    def params(self) -> PipeSceneParams:
        ...
    @property
    def radial_clearance_m(self) -> float:
        ...
class ContactRequest:
    """
    Options of a contact query.
    """
    check_pad: bool
    def __getstate__(self) -> tuple[typing.Any, typing.Any, typing.Any]:
        ...
    @typing.overload
    def __init__(self) -> None:
        ...
    @typing.overload
    def __init__(self, *, max_contacts: typing.SupportsInt | typing.SupportsIndex = 4, check_pad: bool = True, broad_phase_margin_m: typing.SupportsFloat | typing.SupportsIndex = 0.0001) -> None:
        ...
    def __setstate__(self, arg0: tuple[typing.Any, ...]) -> None:
        ...
    def validate(self) -> None:
        ...
    @property
    def broad_phase_margin_m(self) -> float:
        ...
    @broad_phase_margin_m.setter
    def broad_phase_margin_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_contacts(self) -> int:
        ...
    @max_contacts.setter
    def max_contacts(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
class ContactPoint:
    """
    One plank-pair contact: position (world, m), unit normal out of the outer pipe towards the inner pipe, penetration depth (m).
    """
    def __repr__(self) -> str:
        ...
    @property
    def depth_m(self) -> float:
        ...
    @property
    def inner_plank(self) -> int:
        ...
    @property
    def normal_world(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
    @property
    def outer_plank(self) -> int:
        ...
    @property
    def position_world_m(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
class ContactResult:
    """
    delta_coll, the contact set PT (deepest first) and the pad flag.
    """
    def __init__(self) -> None:
        ...
    @property
    def closest_normal_world(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
    @property
    def closest_point_world_m(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
    @property
    def contacts(self) -> list[ContactPoint]:
        ...
    @property
    def in_collision(self) -> bool:
        ...
    @property
    def max_depth_m(self) -> float:
        ...
    @property
    def narrow_phase_pairs(self) -> int:
        ...
    @property
    def pad_contact(self) -> bool:
        ...
class ContactQuery:
    """
    Broad phase + FCL box-box narrow phase between the inner and the outer pipe.
    """
    def __getstate__(self) -> tuple[PipeScene]:
        ...
    def __init__(self, scene: PipeScene) -> None:
        ...
    def __setstate__(self, arg0: tuple[typing.Any, ...]) -> None:
        ...
    def query(self, T_world_outer: numpy.typing.ArrayLike, T_world_inner: numpy.typing.ArrayLike, request: ContactRequest = ...) -> ContactResult:
        """
        Contacts between the pipes posed by 4x4 rigid transforms (frames O and I in the world).
        """
class RayHitType:
    """
    What a ray hit; the value is the one-hot column of the visual observation.
    
    Members:
    
      OUTER_PIPE
    
      PAD
    
      NOTHING
    """
    NOTHING: typing.ClassVar[RayHitType]
    OUTER_PIPE: typing.ClassVar[RayHitType]
    PAD: typing.ClassVar[RayHitType]
    __members__: typing.ClassVar[dict[str, RayHitType]]
    @typing.overload
    def __eq__(self, other: RayHitType) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: RayHitType) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class RayHit:
    """
    Closest hit of one ray (world frame).
    """
    def __repr__(self) -> str:
        ...
    @property
    def distance_m(self) -> float:
        """
        Distance from the origin (m); max_range_m when nothing was hit.
        """
    @property
    def normal(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (3,) outward unit normal of the solid hit; zeros when nothing was hit.
        """
    @property
    def point_m(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (3,) origin + distance * unit direction (m).
        """
    @property
    def type(self) -> RayHitType:
        ...
class NormalEstimatorParams:
    """
    Ray-cast surface-normal estimator (paper Sec. 3.4.2, Eq. 4-6).
    """
    def __getstate__(self) -> tuple[typing.Any, typing.Any, typing.Any, typing.Any, typing.Any]:
        ...
    def __init__(self) -> None:
        ...
    def __setstate__(self, arg0: tuple[typing.Any, ...]) -> None:
        ...
    def validate(self) -> None:
        """
        Raise ValueError naming the first invalid field.
        """
    @property
    def cone_half_angle_deg(self) -> float:
        """
        Largest angle between a ray and the approach direction (deg), in (0, 45); default 40.
        """
    @cone_half_angle_deg.setter
    def cone_half_angle_deg(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_hit_normal_angle_deg(self) -> float:
        """
        Reject hits whose normal is further than this from the reversed ray (deg), in (0, 90]; default 60.
        """
    @max_hit_normal_angle_deg.setter
    def max_hit_normal_angle_deg(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def num_rays(self) -> int:
        """
        n_ray, in [3, MAX_NORMAL_RAYS]; default 8.
        """
    @num_rays.setter
    def num_rays(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def ray_length_m(self) -> float:
        """
        Ray length from the origin (m), > standoff_m; default 0.012.
        """
    @ray_length_m.setter
    def ray_length_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def standoff_m(self) -> float:
        """
        Ray origin = contact point - standoff_m * approach (m), > 0; default 0.004.
        """
    @standoff_m.setter
    def standoff_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class NormalEstimate:
    """
    Result of RayCaster.estimate_normal (world frame).
    """
    def __repr__(self) -> str:
        ...
    @property
    def centroid_m(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (3,) Eq. 4 centroid of the valid hits (m); the contact point on fallback.
        """
    @property
    def normal(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (3,) unit normal out of the outer pipe's surface (normal . approach < 0).
        """
    @property
    def num_hits(self) -> int:
        ...
    @property
    def used_fallback(self) -> bool:
        """
        True when fewer than 3 usable hits: normal = -approach.
        """
class VisualSensorParams:
    """
    64-ray visual sensor on the inner pipe's axis (paper Sec. 3.4.2, Fig. 5b).
    """
    def __getstate__(self) -> tuple[typing.Any, typing.Any, typing.Any]:
        ...
    def __init__(self) -> None:
        ...
    def __setstate__(self, arg0: tuple[typing.Any, ...]) -> None:
        ...
    def validate(self) -> None:
        """
        Raise ValueError naming the first invalid field.
        """
    @property
    def max_polar_angle_deg(self) -> float:
        """
        Outer edge of the 4 ring bands (deg), in (0, 90); rings at (2j+1)/8 of it; default 30.
        """
    @max_polar_angle_deg.setter
    def max_polar_angle_deg(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_range_m(self) -> float:
        """
        Ray length (m), > 0; default 1.5.
        """
    @max_range_m.setter
    def max_range_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def mount_offset_m(self) -> float:
        """
        Sensor behind the tip along -x of frame I (m), >= 0; default 0.
        """
    @mount_offset_m.setter
    def mount_offset_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class RayCaster:
    """
    Immutable Bullet ray scene of the outer pipe and the success pad, in frame O. Built once from a PipeScene (no reference to it is kept); every query takes the poses, so one RayCaster serves many environments. Queries release the GIL and are thread-safe.
    """
    @staticmethod
    def visual_ray_directions(params: VisualSensorParams = ...) -> numpy.typing.NDArray[numpy.float64]:
        """
        (64, 3) unit ray directions of sense_visual in frame I, in row order.
        """
    def __init__(self, scene: PipeScene) -> None:
        ...
    def cast_ray(self, T_world_outer: numpy.typing.ArrayLike, origin_m: numpy.typing.ArrayLike, direction: numpy.typing.ArrayLike, max_range_m: typing.SupportsFloat | typing.SupportsIndex = 1.5) -> RayHit:
        """
        Closest hit on the outer pipe or the pad along origin_m + t * direction, t in [0, max_range_m]. T_world_outer: (4, 4) pose of frame O; origin_m, direction: (3,) world frame (direction non-zero, normalised here).
        """
    def estimate_normal(self, T_world_outer: numpy.typing.ArrayLike, contact_point_m: numpy.typing.ArrayLike, approach_direction: numpy.typing.ArrayLike, params: NormalEstimatorParams = ...) -> NormalEstimate:
        """
        Eq. 4-6 surface normal of the outer pipe at a contact point. approach_direction: (3,) from the inner pipe into the outer pipe's surface (minus the FCL contact normal). Returns a NormalEstimate whose normal points out of the outer pipe, towards the inner pipe.
        """
    def sense_visual(self, T_world_outer: numpy.typing.ArrayLike, T_world_inner: numpy.typing.ArrayLike, params: VisualSensorParams = ...) -> numpy.typing.NDArray[numpy.float64]:
        """
        (64, 4) float64 visual observation. Row 16*j + k: ring j = 0..3 (innermost first) at polar angle max_polar_angle_deg*(2j+1)/8 about +x of frame I, azimuth 2*pi*k/16 from +y towards +z, from the sensor at (-mount_offset_m, 0, 0) in frame I. Columns: one-hot [outer pipe, pad, nothing], then the hit distance in metres (max_range_m when nothing is hit).
        """
    @property
    def num_triangles(self) -> int:
        ...
class ContactForceParams:
    """
    Contact-force model parameters (Eq. 3): inner pipe mass.
    """
    def __getstate__(self) -> tuple[typing.Any]:
        ...
    def __init__(self) -> None:
        ...
    def __setstate__(self, arg0: tuple[typing.Any, ...]) -> None:
        ...
    def validate(self) -> None:
        """
        Raise ValueError naming the first invalid field.
        """
    @property
    def mass_kg(self) -> float:
        """
        Pre-defined mass m of the inner pipe (kg), > 0.
        """
    @mass_kg.setter
    def mass_kg(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class AnchorMode:
    """
    How x_0 of Eq. 1 behaves during a contact.
    
    Members:
    
      LATCHED : The paper's rule: latched at onset, held until separation.
    
      PROXY : Proxy on the surface with a Coulomb friction cone (anchor slips).
    """
    LATCHED: typing.ClassVar[AnchorMode]
    PROXY: typing.ClassVar[AnchorMode]
    __members__: typing.ClassVar[dict[str, AnchorMode]]
    @typing.overload
    def __eq__(self, other: AnchorMode) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: AnchorMode) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class ImpedanceParams:
    """
    Isotropic impedance of Eq. 1: K_c, B_c, M_c and the gravity compensation g_c.
    """
    def __getstate__(self) -> tuple[typing.Any, typing.Any, typing.Any, typing.Any, typing.Any, typing.Any, typing.Any]:
        ...
    def __init__(self) -> None:
        ...
    def __setstate__(self, arg0: tuple[typing.Any, ...]) -> None:
        ...
    def validate(self) -> None:
        """
        Raise ValueError naming the first invalid field.
        """
    @property
    def anchor_mode(self) -> AnchorMode:
        """
        AnchorMode.LATCHED (default) or PROXY.
        """
    @anchor_mode.setter
    def anchor_mode(self, arg0: AnchorMode) -> None:
        ...
    @property
    def damping_n_s_per_m(self) -> float:
        """
        B_c (N·s/m), >= 0.
        """
    @damping_n_s_per_m.setter
    def damping_n_s_per_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def friction_coefficient(self) -> float:
        """
        mu of the PROXY friction cone, >= 0.
        """
    @friction_coefficient.setter
    def friction_coefficient(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def gravity_compensation_n(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        g_c, constant (3,) force (N) added to every rendered force.
        """
    @gravity_compensation_n.setter
    def gravity_compensation_n(self, arg1: numpy.typing.ArrayLike) -> None:
        ...
    @property
    def inertia_kg(self) -> float:
        """
        M_c (kg), >= 0.
        """
    @inertia_kg.setter
    def inertia_kg(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def stiffness_n_per_m(self) -> float:
        """
        K_c (N/m), > 0.
        """
    @stiffness_n_per_m.setter
    def stiffness_n_per_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def tangential_motion_tolerance(self) -> float:
        """
        Eq. 2 counts m.c >= -tolerance as not moving away; in [0, 1), 0 = the paper's u(s >= 0).
        """
    @tangential_motion_tolerance.setter
    def tangential_motion_tolerance(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class ImpedanceState:
    """
    Per-handle state of render_impedance: contact flag, anchor x_0, previous frame.
    """
    def __init__(self) -> None:
        ...
    def reset(self) -> None:
        """
        Back to the initial state (start of an episode).
        """
    @property
    def anchor_m(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        x_0 (m); zeros while not in contact.
        """
    @property
    def has_previous(self) -> bool:
        ...
    @property
    def in_contact(self) -> bool:
        ...
    @property
    def previous_displacement_m(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
    @property
    def previous_displacement_rate_m_per_s(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
    @property
    def previous_position_m(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
class ImpedanceOutput:
    """
    One frame of render_impedance.
    """
    @property
    def anchor_m(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
    @property
    def delta_coll(self) -> int:
        ...
    @property
    def delta_mov(self) -> int:
        """
        Eq. 2 indicator (0 or 1); 0 without contact.
        """
    @property
    def displacement_accel_m_per_s2(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
    @property
    def displacement_m(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        x_dis = x^t - x_0 (m).
        """
    @property
    def displacement_rate_m_per_s(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
    @property
    def force_n(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        F of Eq. 1 rendered on the handle (N).
        """
class HandleTickOutput:
    """
    One tick of HandleDynamics (read-only).
    """
    _fields: typing.ClassVar[tuple[str, ...]] = ('in_collision', 'delta_mov', 'pad_contact', 'depth_m', 'contact_point_world_m', 'detection_normal_world', 'contact_force_n')
    def __repr__(self) -> str:
        ...
    @property
    def contact_force_n(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        F_contact on the handle (Eq. 1 minus g_c), world (3,), N
        """
    @property
    def contact_point_world_m(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        deepest contact point, world (3,), m
        """
    @property
    def delta_mov(self) -> int:
        """
        δ_mov (0 or 1; 0 without contact)
        """
    @property
    def depth_m(self) -> float:
        """
        deepest penetration (m)
        """
    @property
    def detection_normal_world(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        its detection normal, world (3,); 0 without contact
        """
    @property
    def in_collision(self) -> bool:
        """
        δ_coll at the start of the tick
        """
    @property
    def pad_contact(self) -> bool:
        """
        the inner pipe touches the pad
        """
class HapticStepOutput:
    """
    One frame of HapticStep (read-only).
    """
    _fields: typing.ClassVar[tuple[str, ...]] = ('in_collision', 'delta_mov', 'onset', 'pad_contact', 'num_contacts', 'depth_m', 'contact_point_world_m', 'contact_normal_world', 'detection_normal_world', 'normal_fallback', 'velocity_m_per_s', 'impulse_magnitude_n', 'impulse_n', 'contact_force_n', 'normal_force_n', 'friction_force_n', 'rendered_force_n')
    def __repr__(self) -> str:
        ...
    @property
    def contact_force_n(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        F_on (3,), N
        """
    @property
    def contact_normal_world(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        Eq. 6 normal estimate (3,); 0 without contact
        """
    @property
    def contact_point_world_m(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        pt_closest, world (3,), m
        """
    @property
    def delta_mov(self) -> int:
        """
        δ_mov (0 without contact)
        """
    @property
    def depth_m(self) -> float:
        """
        deepest penetration (m)
        """
    @property
    def detection_normal_world(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        FCL's normal (3,); 0 without contact
        """
    @property
    def friction_force_n(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        Eq. 9 friction part (3,), N
        """
    @property
    def impulse_magnitude_n(self) -> float:
        """
        Eq. 3 (N)
        """
    @property
    def impulse_n(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        Eq. 7-8 impulse (3,), N
        """
    @property
    def in_collision(self) -> bool:
        """
        δ_coll
        """
    @property
    def normal_fallback(self) -> bool:
        """
        fewer than 3 usable ray hits: FCL's normal was used
        """
    @property
    def normal_force_n(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        Eq. 9 normal part (3,), N
        """
    @property
    def num_contacts(self) -> int:
        """
        contacts found
        """
    @property
    def onset(self) -> bool:
        """
        δ_coll turned on at this frame (the pre-collision frame)
        """
    @property
    def pad_contact(self) -> bool:
        """
        the inner pipe touches the pad
        """
    @property
    def rendered_force_n(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        Eq. 1 force on the handle (3,), N
        """
    @property
    def velocity_m_per_s(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        handle velocity (3,), m/s
        """
class HapticStepTrace:
    """
    HapticStep.run's outputs stacked: one row per tick, one read-only numpy array per HapticStepOutput field, and step_ns.
    """
    _fields: typing.ClassVar[tuple[str, ...]] = ('in_collision', 'delta_mov', 'onset', 'pad_contact', 'num_contacts', 'depth_m', 'contact_point_world_m', 'contact_normal_world', 'detection_normal_world', 'normal_fallback', 'velocity_m_per_s', 'impulse_magnitude_n', 'impulse_n', 'contact_force_n', 'normal_force_n', 'friction_force_n', 'rendered_force_n')
    def __len__(self) -> int:
        ...
    def __repr__(self) -> str:
        ...
    @property
    def contact_force_n(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        F_on (3,), N (one row per tick)
        """
    @property
    def contact_normal_world(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        Eq. 6 normal estimate (3,); 0 without contact (one row per tick)
        """
    @property
    def contact_point_world_m(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        pt_closest, world (3,), m (one row per tick)
        """
    @property
    def delta_mov(self) -> numpy.typing.NDArray[numpy.int32]:
        """
        δ_mov (0 without contact) (one row per tick)
        """
    @property
    def depth_m(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        deepest penetration (m) (one row per tick)
        """
    @property
    def detection_normal_world(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        FCL's normal (3,); 0 without contact (one row per tick)
        """
    @property
    def friction_force_n(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        Eq. 9 friction part (3,), N (one row per tick)
        """
    @property
    def impulse_magnitude_n(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        Eq. 3 (N) (one row per tick)
        """
    @property
    def impulse_n(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        Eq. 7-8 impulse (3,), N (one row per tick)
        """
    @property
    def in_collision(self) -> numpy.typing.NDArray[numpy.bool]:
        """
        δ_coll (one row per tick)
        """
    @property
    def normal_fallback(self) -> numpy.typing.NDArray[numpy.bool]:
        """
        fewer than 3 usable ray hits: FCL's normal was used (one row per tick)
        """
    @property
    def normal_force_n(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        Eq. 9 normal part (3,), N (one row per tick)
        """
    @property
    def num_contacts(self) -> numpy.typing.NDArray[numpy.int32]:
        """
        contacts found (one row per tick)
        """
    @property
    def onset(self) -> numpy.typing.NDArray[numpy.bool]:
        """
        δ_coll turned on at this frame (the pre-collision frame) (one row per tick)
        """
    @property
    def pad_contact(self) -> numpy.typing.NDArray[numpy.bool]:
        """
        the inner pipe touches the pad (one row per tick)
        """
    @property
    def rendered_force_n(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        Eq. 1 force on the handle (3,), N (one row per tick)
        """
    @property
    def step_ns(self) -> numpy.typing.NDArray[numpy.int64]:
        """
        C++ wall-clock nanoseconds of every tick (N,) int64
        """
    @property
    def velocity_m_per_s(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        handle velocity (3,), m/s (one row per tick)
        """
class HandleDynamicsParams:
    """
    Handle (inner pipe carrier) dynamics: apparent mass, damping, haptic tick, Eq. 1 contact impedance (proxy anchor) and contact request.
    """
    def __getstate__(self) -> tuple[typing.Any, typing.Any, typing.Any, typing.Any, typing.Any]:
        ...
    def __init__(self) -> None:
        ...
    def __setstate__(self, arg0: tuple[typing.Any, ...]) -> None:
        ...
    def validate(self) -> None:
        """
        Raise ValueError naming the first bad field.
        """
    @property
    def contact(self) -> ImpedanceParams:
        """
        Eq. 1 impedance of the contact (ImpedanceParams)
        """
    @contact.setter
    def contact(self, arg0: ImpedanceParams) -> None:
        ...
    @property
    def damping_n_s_per_m(self) -> float:
        """
        viscous damping b_h, >= 0
        """
    @damping_n_s_per_m.setter
    def damping_n_s_per_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def dt_s(self) -> float:
        """
        haptic tick (s), > 0
        """
    @dt_s.setter
    def dt_s(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def mass_kg(self) -> float:
        """
        apparent mass m_h (kg), > 0
        """
    @mass_kg.setter
    def mass_kg(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def request(self) -> ContactRequest:
        """
        contact query options (ContactRequest)
        """
    @request.setter
    def request(self, arg0: ContactRequest) -> None:
        ...
class HandleState:
    """
    Mutable handle state: tip position, velocity, impedance state. One caller at a time: tick() releases the GIL while it updates the state.
    """
    def T_world_inner(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        The inner pipe's pose (4, 4): a pure translation to position_m.
        """
    def __init__(self) -> None:
        ...
    def copy(self) -> HandleState:
        """
        An independent copy.
        """
    @property
    def impedance(self) -> ImpedanceState:
        """
        Eq. 1/2 impedance state (read-only)
        """
    @property
    def position_m(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        inner pipe tip centre, world (3,), m
        """
    @position_m.setter
    def position_m(self, arg1: numpy.typing.ArrayLike) -> None:
        ...
    @property
    def velocity_m_per_s(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        handle velocity, world (3,), m/s
        """
    @velocity_m_per_s.setter
    def velocity_m_per_s(self, arg1: numpy.typing.ArrayLike) -> None:
        ...
class HandleDynamics:
    """
    Translating handle driven by a commanded force plus the Eq. 1 contact force (semi-implicit Euler at dt_s).
    """
    def __init__(self, scene: PipeScene, params: HandleDynamicsParams = ...) -> None:
        ...
    def tick(self, state: HandleState, T_world_outer: numpy.typing.ArrayLike, applied_force_n: numpy.typing.ArrayLike) -> HandleTickOutput:
        """
        Advance `state` one tick under applied_force_n (3,) N; returns a HandleTickOutput.
        """
    @property
    def params(self) -> HandleDynamicsParams:
        ...
class HapticStepParams:
    """
    Haptic tick, contact request, estimator, Eq. 1-9 parameters.
    """
    contact: ContactRequest
    contact_force: ContactForceParams
    impedance: ImpedanceParams
    normal_estimator: NormalEstimatorParams
    def __getstate__(self) -> tuple[typing.Any, typing.Any, typing.Any, typing.Any, typing.Any]:
        ...
    def __init__(self) -> None:
        ...
    def __setstate__(self, arg0: tuple[typing.Any, ...]) -> None:
        ...
    def validate(self) -> None:
        ...
    @property
    def dt_s(self) -> float:
        ...
    @dt_s.setter
    def dt_s(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class HapticStepState:
    """
    Per-episode state of the haptic step (anchor latch, x^{t-1}).
    """
    def __init__(self) -> None:
        ...
    def reset(self) -> None:
        ...
    @property
    def has_previous(self) -> bool:
        ...
    @property
    def impedance(self) -> ImpedanceState:
        ...
    @property
    def previous_in_collision(self) -> bool:
        ...
    @property
    def previous_position_m(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
class HapticStep:
    """
    One full contact-force step: FCL contacts, ray-cast normal (Eq. 4-6), Eq. 1-3, 7-9.
    """
    def __init__(self, scene: PipeScene, params: HapticStepParams = ...) -> None:
        ...
    def run(self, state: HapticStepState, T_world_outer: numpy.typing.ArrayLike, T_world_inner: numpy.typing.ArrayLike) -> HapticStepTrace:
        """
        Run one tick per pose of T_world_inner (N, 4, 4); returns a HapticStepTrace (one row per tick, including step_ns, the C++ wall-clock nanoseconds of every tick).
        """
    def step(self, state: HapticStepState, T_world_outer: numpy.typing.ArrayLike, T_world_inner: numpy.typing.ArrayLike) -> HapticStepOutput:
        """
        Advance one haptic tick with the inner pipe at T_world_inner; returns a HapticStepOutput.
        """
    @property
    def contact_query(self) -> ContactQuery:
        ...
    @property
    def params(self) -> HapticStepParams:
        ...
    @property
    def ray_caster(self) -> RayCaster:
        ...
class MassProperties:
    """
    Mass and principal moments of inertia about the centre of mass.
    """
    def __init__(self) -> None:
        ...
    def validate(self) -> None:
        """
        Raise ValueError naming the first bad field.
        """
    @property
    def mass_kg(self) -> float:
        """
        mass (kg), > 0
        """
    @mass_kg.setter
    def mass_kg(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def principal_inertia_kg_m2(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (I_xx, I_yy, I_zz) in the body frame (3,), kg·m²
        """
    @principal_inertia_kg_m2.setter
    def principal_inertia_kg_m2(self, arg1: numpy.typing.ArrayLike) -> None:
        ...
class RigidBodyState:
    """
    A rigid body's state, world frame: centre of mass, orientation, velocities.
    """
    def T_world_body(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        The body's pose (4, 4).
        """
    def __init__(self) -> None:
        ...
    @property
    def angular_velocity_rad_per_s(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        angular velocity, world (3,), rad/s
        """
    @angular_velocity_rad_per_s.setter
    def angular_velocity_rad_per_s(self, arg1: numpy.typing.ArrayLike) -> None:
        ...
    @property
    def orientation_wxyz(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        unit quaternion (w, x, y, z) of R_world_body (4,)
        """
    @orientation_wxyz.setter
    def orientation_wxyz(self, arg1: numpy.typing.ArrayLike) -> None:
        ...
    @property
    def position_m(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        centre of mass (3,), m
        """
    @position_m.setter
    def position_m(self, arg1: numpy.typing.ArrayLike) -> None:
        ...
    @property
    def velocity_m_per_s(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        centre-of-mass velocity (3,), m/s
        """
    @velocity_m_per_s.setter
    def velocity_m_per_s(self, arg1: numpy.typing.ArrayLike) -> None:
        ...
class GripComplianceParams:
    """
    Remote-centre compliance between handle and pipe (grip_compliance.hpp): stiffness and damping diagonal in the handle's frame, centre on the pipe axis.
    """
    def __getstate__(self) -> tuple[typing.Any, typing.Any, typing.Any, typing.Any, typing.Any, typing.Any, typing.Any, typing.Any, typing.Any]:
        ...
    def __init__(self) -> None:
        ...
    def __setstate__(self, arg0: tuple[typing.Any, ...]) -> None:
        ...
    def validate(self) -> None:
        """
        Raise ValueError naming the first bad field.
        """
    @property
    def axial_damping_n_s_per_m(self) -> float:
        ...
    @axial_damping_n_s_per_m.setter
    def axial_damping_n_s_per_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def axial_stiffness_n_per_m(self) -> float:
        ...
    @axial_stiffness_n_per_m.setter
    def axial_stiffness_n_per_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def bending_damping_n_m_s_per_rad(self) -> float:
        ...
    @bending_damping_n_m_s_per_rad.setter
    def bending_damping_n_m_s_per_rad(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def bending_stiffness_n_m_per_rad(self) -> float:
        ...
    @bending_stiffness_n_m_per_rad.setter
    def bending_stiffness_n_m_per_rad(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def compliance_centre_x_m(self) -> float:
        """
        station of the compliance centre on frame I's axis (tip 0, back -length), m
        """
    @compliance_centre_x_m.setter
    def compliance_centre_x_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def lateral_damping_n_s_per_m(self) -> float:
        ...
    @lateral_damping_n_s_per_m.setter
    def lateral_damping_n_s_per_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def lateral_stiffness_n_per_m(self) -> float:
        ...
    @lateral_stiffness_n_per_m.setter
    def lateral_stiffness_n_per_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def torsional_damping_n_m_s_per_rad(self) -> float:
        ...
    @torsional_damping_n_m_s_per_rad.setter
    def torsional_damping_n_m_s_per_rad(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def torsional_stiffness_n_m_per_rad(self) -> float:
        ...
    @torsional_stiffness_n_m_per_rad.setter
    def torsional_stiffness_n_m_per_rad(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class ContactFeatureParams:
    """
    Grouping of plank-pair contacts into one contact per touching feature (collision/contact_features.hpp).
    """
    check_pad: bool
    def __getstate__(self) -> tuple[typing.Any, typing.Any, typing.Any, typing.Any, typing.Any]:
        ...
    def __init__(self) -> None:
        ...
    def __setstate__(self, arg0: tuple[typing.Any, ...]) -> None:
        ...
    def validate(self) -> None:
        """
        Raise ValueError naming the first bad field.
        """
    @property
    def broad_phase_margin_m(self) -> float:
        ...
    @broad_phase_margin_m.setter
    def broad_phase_margin_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_features(self) -> int:
        """
        deepest features kept, in [1, 64]
        """
    @max_features.setter
    def max_features(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def merge_angle_rad(self) -> float:
        """
        normals further apart: two features
        """
    @merge_angle_rad.setter
    def merge_angle_rad(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def plank_window(self) -> int:
        """
        plank index distance joining two pairs
        """
    @plank_window.setter
    def plank_window(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
class ContactWrenchParams:
    """
    Eq. 1 per contact feature with Coulomb friction (contact_wrench.hpp).
    """
    def __getstate__(self) -> tuple[typing.Any, typing.Any, typing.Any]:
        ...
    def __init__(self) -> None:
        ...
    def __setstate__(self, arg0: tuple[typing.Any, ...]) -> None:
        ...
    def validate(self) -> None:
        """
        Raise ValueError naming the first bad field.
        """
    @property
    def features(self) -> ContactFeatureParams:
        """
        ContactFeatureParams (max_features <= 8)
        """
    @features.setter
    def features(self, arg0: ContactFeatureParams) -> None:
        ...
    @property
    def impedance(self) -> ImpedanceParams:
        """
        Eq. 1 per point (ImpedanceParams)
        """
    @impedance.setter
    def impedance(self, arg0: ImpedanceParams) -> None:
        ...
    @property
    def match_radius_m(self) -> float:
        """
        a feature continues a point of the previous tick within this distance across the pipe's axis (m)
        """
    @match_radius_m.setter
    def match_radius_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class PipeBody6DofParams:
    """
    The 6-DOF inner pipe: tick, pipe mass, grip, contact, handle body, speed bounds.
    """
    def __getstate__(self) -> tuple[typing.Any, typing.Any, typing.Any, typing.Any, typing.Any, typing.Any, typing.Any, typing.Any, typing.Any, typing.Any, typing.Any, typing.Any]:
        ...
    def __init__(self) -> None:
        ...
    def __setstate__(self, arg0: tuple[typing.Any, ...]) -> None:
        ...
    def pipe_mass(self, scene: PipeScene) -> MassProperties:
        """
        The pipe's MassProperties.
        """
    def validate(self, scene: PipeScene) -> None:
        """
        Raise ValueError naming the bad field(s): ranges, stability and tunnelling bounds for the scene's pipe.
        """
    @property
    def contact(self) -> ContactWrenchParams:
        """
        ContactWrenchParams
        """
    @contact.setter
    def contact(self, arg0: ContactWrenchParams) -> None:
        ...
    @property
    def dt_s(self) -> float:
        """
        tick (s), > 0
        """
    @dt_s.setter
    def dt_s(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def gravity_m_per_s2(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        uniform field on the pipe, world (3,), m/s² (zero: the handle compensates gravity)
        """
    @gravity_m_per_s2.setter
    def gravity_m_per_s2(self, arg1: numpy.typing.ArrayLike) -> None:
        ...
    @property
    def grip(self) -> GripComplianceParams:
        """
        GripComplianceParams
        """
    @grip.setter
    def grip(self, arg0: GripComplianceParams) -> None:
        ...
    @property
    def handle_angular_damping_n_m_s_per_rad(self) -> float:
        ...
    @handle_angular_damping_n_m_s_per_rad.setter
    def handle_angular_damping_n_m_s_per_rad(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def handle_damping_n_s_per_m(self) -> float:
        ...
    @handle_damping_n_s_per_m.setter
    def handle_damping_n_s_per_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def handle_inertia_kg_m2(self) -> float:
        ...
    @handle_inertia_kg_m2.setter
    def handle_inertia_kg_m2(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def handle_mass_kg(self) -> float:
        ...
    @handle_mass_kg.setter
    def handle_mass_kg(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_point_speed_m_per_s(self) -> float:
        ...
    @max_point_speed_m_per_s.setter
    def max_point_speed_m_per_s(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_rotation_per_step_rad(self) -> float:
        ...
    @max_rotation_per_step_rad.setter
    def max_rotation_per_step_rad(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def pipe_density_kg_per_m3(self) -> float:
        ...
    @pipe_density_kg_per_m3.setter
    def pipe_density_kg_per_m3(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def pipe_mass_kg(self) -> float:
        """
        > 0 overrides the density; 0: from it
        """
    @pipe_mass_kg.setter
    def pipe_mass_kg(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class HandleCommandMode:
    """
    How the handle of the 6-DOF pipe is commanded.
    
    Members:
    
      POSE : The handle follows T_world_handle with the given twist.
    
      WRENCH : Force and torque on the handle body.
    """
    POSE: typing.ClassVar[HandleCommandMode]
    WRENCH: typing.ClassVar[HandleCommandMode]
    __members__: typing.ClassVar[dict[str, HandleCommandMode]]
    @typing.overload
    def __eq__(self, other: HandleCommandMode) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: HandleCommandMode) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class HandleCommand:
    """
    One tick's command of the 6-DOF pipe's handle (world frame).
    """
    def __init__(self) -> None:
        ...
    @property
    def T_world_handle(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        POSE: the handle pose (frame I's pose with a rigid grip) (4, 4)
        """
    @T_world_handle.setter
    def T_world_handle(self, arg1: numpy.typing.ArrayLike) -> None:
        ...
    @property
    def angular_velocity_rad_per_s(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        POSE: the handle's angular velocity (3,), rad/s
        """
    @angular_velocity_rad_per_s.setter
    def angular_velocity_rad_per_s(self, arg1: numpy.typing.ArrayLike) -> None:
        ...
    @property
    def external_force_n(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        either mode: force straight on the pipe at external_point_inner_m (3,), N
        """
    @external_force_n.setter
    def external_force_n(self, arg1: numpy.typing.ArrayLike) -> None:
        ...
    @property
    def external_point_inner_m(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        its point of application in frame I (3,), m
        """
    @external_point_inner_m.setter
    def external_point_inner_m(self, arg1: numpy.typing.ArrayLike) -> None:
        ...
    @property
    def external_torque_n_m(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        either mode: torque straight on the pipe (3,), N·m
        """
    @external_torque_n_m.setter
    def external_torque_n_m(self, arg1: numpy.typing.ArrayLike) -> None:
        ...
    @property
    def force_n(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        WRENCH: force on the handle at its compliance centre (3,), N
        """
    @force_n.setter
    def force_n(self, arg1: numpy.typing.ArrayLike) -> None:
        ...
    @property
    def mode(self) -> HandleCommandMode:
        """
        HandleCommandMode.POSE (default) or WRENCH
        """
    @mode.setter
    def mode(self, arg0: HandleCommandMode) -> None:
        ...
    @property
    def torque_n_m(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        WRENCH: torque on the handle (3,), N·m
        """
    @torque_n_m.setter
    def torque_n_m(self, arg1: numpy.typing.ArrayLike) -> None:
        ...
    @property
    def velocity_m_per_s(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        POSE: velocity of the handle's compliance centre (3,), m/s
        """
    @velocity_m_per_s.setter
    def velocity_m_per_s(self, arg1: numpy.typing.ArrayLike) -> None:
        ...
class PipeBody6DofState:
    """
    Mutable state of the 6-DOF pipe: the pipe and handle bodies and the contact points. Make one with PipeBody6Dof.make_state; one caller at a time.
    """
    def copy(self) -> PipeBody6DofState:
        """
        An independent copy.
        """
    @property
    def handle(self) -> RigidBodyState:
        """
        the handle body's RigidBodyState (WRENCH mode)
        """
    @handle.setter
    def handle(self, arg0: RigidBodyState) -> None:
        ...
    @property
    def num_contact_points(self) -> int:
        """
        contact points carried to the next tick
        """
    @property
    def pipe(self) -> RigidBodyState:
        """
        the pipe's RigidBodyState (centre of mass)
        """
    @pipe.setter
    def pipe(self, arg0: RigidBodyState) -> None:
        ...
class ContactPointForce:
    """
    One contact point of the 6-DOF pipe (read-only).
    """
    _fields: typing.ClassVar[tuple[str, ...]] = ('position_world_m', 'normal_world', 'depth_m', 'onset', 'delta_mov', 'force_n', 'normal_force_n', 'friction_force_n', 'slip_velocity_m_per_s')
    def __repr__(self) -> str:
        ...
    @property
    def delta_mov(self) -> int:
        """
        δ_mov at the point (0 or 1)
        """
    @property
    def depth_m(self) -> float:
        """
        the feature's penetration (m)
        """
    @property
    def force_n(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        Eq. 1 force on the pipe at the point (3,), N
        """
    @property
    def friction_force_n(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        its friction part (3,), N
        """
    @property
    def normal_force_n(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        its normal part (3,), N
        """
    @property
    def normal_world(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        normal out of the outer pipe, towards the inner (3,)
        """
    @property
    def onset(self) -> bool:
        """
        the point's first tick
        """
    @property
    def position_world_m(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        contact point, world (3,), m
        """
    @property
    def slip_velocity_m_per_s(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        the pipe surface's velocity along the wall (3,), m/s
        """
class PipeStep6DofOutput:
    """
    One tick of PipeBody6Dof (read-only).
    """
    _fields: typing.ClassVar[tuple[str, ...]] = ('tip_position_world_m', 'axis_world', 'centre_of_mass_world_m', 'velocity_m_per_s', 'angular_velocity_rad_per_s', 'tilt_rad', 'in_collision', 'pad_contact', 'num_contacts', 'max_depth_m', 'contact_force_n', 'contact_torque_n_m', 'grip_force_n', 'grip_torque_n_m', 'grip_deflection_m', 'grip_rotation_rad')
    def __repr__(self) -> str:
        ...
    @property
    def T_world_handle(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        the handle's pose after the tick (4, 4)
        """
    @property
    def T_world_inner(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        the pipe's frame I after the tick (4, 4)
        """
    @property
    def angular_velocity_rad_per_s(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        angular velocity after the tick (3,), rad/s
        """
    @property
    def axis_world(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        pipe axis (frame I's +x) after the tick (3,)
        """
    @property
    def centre_of_mass_world_m(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        centre of mass after the tick (3,), m
        """
    @property
    def contact_force_n(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        net contact force on the pipe (3,), N
        """
    @property
    def contact_torque_n_m(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        net contact torque about the centre of mass (3,), N·m
        """
    @property
    def contacts(self) -> list[ContactPointForce]:
        """
        the contact points of the tick, deepest first (list of ContactPointForce)
        """
    @property
    def grip_deflection_m(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        grip translation δ = C_I − C_H (3,), m
        """
    @property
    def grip_force_n(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        grip force on the pipe at C_I (3,), N
        """
    @property
    def grip_rotation_rad(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        grip rotation vector φ (3,), rad
        """
    @property
    def grip_torque_n_m(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        grip torque on the pipe about C_I (3,), N·m
        """
    @property
    def in_collision(self) -> bool:
        """
        δ_coll at the start of the tick
        """
    @property
    def max_depth_m(self) -> float:
        """
        deepest penetration (m)
        """
    @property
    def num_contacts(self) -> int:
        """
        contact points (features) rendered
        """
    @property
    def pad_contact(self) -> bool:
        """
        the pipe touches the pad
        """
    @property
    def tilt_rad(self) -> float:
        """
        angle between the pipe axis and the bore axis after the tick (rad)
        """
    @property
    def tip_position_world_m(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        tip centre after the tick, world (3,), m
        """
    @property
    def velocity_m_per_s(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        centre-of-mass velocity after the tick (3,), m/s
        """
class PipeBody6DofTrace:
    """
    PipeBody6Dof.run's outputs stacked: one row per tick, one read-only numpy array per PipeStep6DofOutput field, and step_ns.
    """
    _fields: typing.ClassVar[tuple[str, ...]] = ('tip_position_world_m', 'axis_world', 'centre_of_mass_world_m', 'velocity_m_per_s', 'angular_velocity_rad_per_s', 'tilt_rad', 'in_collision', 'pad_contact', 'num_contacts', 'max_depth_m', 'contact_force_n', 'contact_torque_n_m', 'grip_force_n', 'grip_torque_n_m', 'grip_deflection_m', 'grip_rotation_rad')
    def __len__(self) -> int:
        ...
    def __repr__(self) -> str:
        ...
    @property
    def T_world_inner(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        the pipe's frame I after every tick (N, 4, 4)
        """
    @property
    def angular_velocity_rad_per_s(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        angular velocity after the tick (3,), rad/s (one row per tick)
        """
    @property
    def axis_world(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        pipe axis (frame I's +x) after the tick (3,) (one row per tick)
        """
    @property
    def centre_of_mass_world_m(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        centre of mass after the tick (3,), m (one row per tick)
        """
    @property
    def contact_force_n(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        net contact force on the pipe (3,), N (one row per tick)
        """
    @property
    def contact_torque_n_m(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        net contact torque about the centre of mass (3,), N·m (one row per tick)
        """
    @property
    def grip_deflection_m(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        grip translation δ = C_I − C_H (3,), m (one row per tick)
        """
    @property
    def grip_force_n(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        grip force on the pipe at C_I (3,), N (one row per tick)
        """
    @property
    def grip_rotation_rad(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        grip rotation vector φ (3,), rad (one row per tick)
        """
    @property
    def grip_torque_n_m(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        grip torque on the pipe about C_I (3,), N·m (one row per tick)
        """
    @property
    def in_collision(self) -> numpy.typing.NDArray[numpy.bool]:
        """
        δ_coll at the start of the tick (one row per tick)
        """
    @property
    def max_depth_m(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        deepest penetration (m) (one row per tick)
        """
    @property
    def num_contacts(self) -> numpy.typing.NDArray[numpy.int32]:
        """
        contact points (features) rendered (one row per tick)
        """
    @property
    def pad_contact(self) -> numpy.typing.NDArray[numpy.bool]:
        """
        the pipe touches the pad (one row per tick)
        """
    @property
    def step_ns(self) -> numpy.typing.NDArray[numpy.int64]:
        """
        C++ wall-clock nanoseconds of every tick (N,) int64
        """
    @property
    def tilt_rad(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        angle between the pipe axis and the bore axis after the tick (rad) (one row per tick)
        """
    @property
    def tip_position_world_m(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        tip centre after the tick, world (3,), m (one row per tick)
        """
    @property
    def velocity_m_per_s(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        centre-of-mass velocity after the tick (3,), m/s (one row per tick)
        """
class PipeBody6Dof:
    """
    The 6-DOF inner pipe: rigid tube, RCC grip to the handle, one Eq. 1 contact point with Coulomb friction per feature (pipe_body_6dof.hpp). Immutable; thread-safe per state.
    """
    def T_world_handle(self, state: PipeBody6DofState) -> numpy.typing.NDArray[numpy.float64]:
        """
        The handle's pose (4, 4).
        """
    def T_world_inner(self, state: PipeBody6DofState) -> numpy.typing.NDArray[numpy.float64]:
        """
        The pipe's frame I (4, 4).
        """
    def __init__(self, scene: PipeScene, params: PipeBody6DofParams = ...) -> None:
        ...
    def make_state(self, T_world_inner: numpy.typing.ArrayLike) -> PipeBody6DofState:
        """
        A state at rest with the pipe at T_world_inner (4, 4) and the grip undeflected.
        """
    def run(self, state: PipeBody6DofState, T_world_outer: numpy.typing.ArrayLike, commands: collections.abc.Sequence[HandleCommand]) -> PipeBody6DofTrace:
        """
        One tick per HandleCommand of `commands`; returns a PipeBody6DofTrace (one row per tick, with step_ns, the C++ wall-clock nanoseconds of every tick).
        """
    def step(self, state: PipeBody6DofState, T_world_outer: numpy.typing.ArrayLike, command: HandleCommand) -> PipeStep6DofOutput:
        """
        Advance `state` one tick under `command` (HandleCommand); returns a PipeStep6DofOutput.
        """
    @property
    def params(self) -> PipeBody6DofParams:
        ...
    @property
    def pipe_mass(self) -> MassProperties:
        """
        the pipe's MassProperties
        """
class StepResult:
    """
    One policy step of PipeInsertionTask (read-only).
    """
    _fields: typing.ClassVar[tuple[str, ...]] = ('reward', 'terminated', 'truncated', 'success', 'contact_ticks', 'max_depth_m', 'normal_force_n', 'friction_force_n', 'applied_force_n')
    def __repr__(self) -> str:
        ...
    @property
    def applied_force_n(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        the clipped, scaled action (3,), N
        """
    @property
    def contact_ticks(self) -> int:
        """
        ticks of the step with δ_coll = 1
        """
    @property
    def friction_force_n(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        Eq. 9 friction force of the step (3,), N
        """
    @property
    def max_depth_m(self) -> float:
        """
        deepest penetration during the step (m)
        """
    @property
    def normal_force_n(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        Eq. 9 normal force of the step (3,), N
        """
    @property
    def reward(self) -> float:
        """
        Eq. 11 plus the task term
        """
    @property
    def success(self) -> bool:
        """
        the inner pipe touched the pad during the step
        """
    @property
    def terminated(self) -> bool:
        """
        success
        """
    @property
    def truncated(self) -> bool:
        """
        max_episode_steps reached without success
        """
class ObsMode:
    """
    Observation mode of the pipe-insertion task (Sec. 4).
    
    Members:
    
      FORCE : 8: F_normal (3), F_friction (3), depth, distance
    
      VISUAL : 258: 64 rays x [outer pipe, pad, nothing, distance], depth, distance
    
      POSITION : 2: depth, distance
    """
    FORCE: typing.ClassVar[ObsMode]
    POSITION: typing.ClassVar[ObsMode]
    VISUAL: typing.ClassVar[ObsMode]
    __members__: typing.ClassVar[dict[str, ObsMode]]
    @typing.overload
    def __eq__(self, other: ObsMode) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: ObsMode) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class DistanceObs:
    """
    How the tip's offset from the outer pipe's axis is observed.
    
    Members:
    
      SCALAR : the paper's distance from the axis (1 number, m)
    
      LATERAL : its lateral components, the tip centre's y and z in frame O (2 numbers, m; an extension)
    """
    LATERAL: typing.ClassVar[DistanceObs]
    SCALAR: typing.ClassVar[DistanceObs]
    __members__: typing.ClassVar[dict[str, DistanceObs]]
    @typing.overload
    def __eq__(self, other: DistanceObs) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: DistanceObs) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class RewardParams:
    """
    Eq. 11 / task reward parameters.
    """
    def __getstate__(self) -> tuple[typing.Any, typing.Any]:
        ...
    def __init__(self) -> None:
        ...
    def __setstate__(self, arg0: tuple[typing.Any, ...]) -> None:
        ...
    def validate(self) -> None:
        """
        Raise ValueError naming the first invalid field.
        """
    @property
    def equal_tolerance_n(self) -> float:
        """
        Force norms within this (N) count as equal in Eq. 11, >= 0.
        """
    @equal_tolerance_n.setter
    def equal_tolerance_n(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_steps(self) -> int:
        """
        MaxStep, >= 1.
        """
    @max_steps.setter
    def max_steps(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
class PipeInsertionParams:
    """
    Parameters of the pipe-insertion task.
    """
    def __getstate__(self) -> tuple[typing.Any, typing.Any, typing.Any, typing.Any, typing.Any, typing.Any, typing.Any, typing.Any, typing.Any]:
        ...
    def __init__(self) -> None:
        ...
    def __setstate__(self, arg0: tuple[typing.Any, ...]) -> None:
        ...
    def validate(self) -> None:
        """
        Raise ValueError naming the first bad field.
        """
    @property
    def decision_period_ticks(self) -> int:
        """
        haptic ticks per policy step, >= 1
        """
    @decision_period_ticks.setter
    def decision_period_ticks(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def distance_obs(self) -> DistanceObs:
        """
        DistanceObs: SCALAR (the paper's) or LATERAL (y, z in frame O)
        """
    @distance_obs.setter
    def distance_obs(self, arg0: DistanceObs) -> None:
        ...
    @property
    def dynamics(self) -> HandleDynamicsParams:
        """
        HandleDynamicsParams
        """
    @dynamics.setter
    def dynamics(self, arg0: HandleDynamicsParams) -> None:
        ...
    @property
    def max_action_force_n(self) -> float:
        """
        force per axis for an action of 1 (N), > 0
        """
    @max_action_force_n.setter
    def max_action_force_n(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_episode_steps(self) -> int:
        """
        episode limit (truncation) and the reward's MaxStep, >= 1
        """
    @max_episode_steps.setter
    def max_episode_steps(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def normal_estimator(self) -> NormalEstimatorParams:
        """
        Eq. 4-6 estimator of the observed normal (NormalEstimatorParams)
        """
    @normal_estimator.setter
    def normal_estimator(self, arg0: NormalEstimatorParams) -> None:
        ...
    @property
    def obs_mode(self) -> ObsMode:
        """
        ObsMode
        """
    @obs_mode.setter
    def obs_mode(self, arg0: ObsMode) -> None:
        ...
    @property
    def reward_equal_tolerance_n(self) -> float:
        """
        Eq. 11 'equal' tolerance (N), >= 0
        """
    @reward_equal_tolerance_n.setter
    def reward_equal_tolerance_n(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def visual(self) -> VisualSensorParams:
        """
        64-ray visual sensor (VisualSensorParams)
        """
    @visual.setter
    def visual(self, arg0: VisualSensorParams) -> None:
        ...
class StartState:
    """
    Episode start: outer pipe pose and inner pipe tip position (world).
    """
    def __getstate__(self) -> tuple[numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.float64]]:
        ...
    def __init__(self, *, T_world_outer: numpy.typing.ArrayLike | None = None, inner_tip_position_m: numpy.typing.ArrayLike | None = None) -> None:
        """
        Defaults: identity outer pose, tip at (-0.2, 0.05, 0).
        """
    def __setstate__(self, arg0: tuple[typing.Any, ...]) -> None:
        ...
    @property
    def T_world_outer(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (4, 4)
        """
    @T_world_outer.setter
    def T_world_outer(self, arg1: numpy.typing.ArrayLike) -> None:
        ...
    @property
    def inner_tip_position_m(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (3,), m
        """
    @inner_tip_position_m.setter
    def inner_tip_position_m(self, arg1: numpy.typing.ArrayLike) -> None:
        ...
class TaskState:
    """
    Per-episode state of one environment (read-only from Python). One caller at a time: step() releases the GIL while it updates the state.
    """
    @staticmethod
    def from_array(state: numpy.typing.ArrayLike) -> TaskState:
        """
        A state from to_array()'s array; ValueError naming the field (size, version, non-finite values, flags not 0/1, a non-rigid T_world_outer, ...).
        """
    def __getstate__(self) -> tuple[numpy.typing.NDArray[numpy.float64]]:
        ...
    def __init__(self) -> None:
        ...
    def __setstate__(self, arg0: tuple[typing.Any, ...]) -> None:
        ...
    def copy(self) -> TaskState:
        """
        An independent copy.
        """
    def set_from_array(self, state: numpy.typing.ArrayLike) -> None:
        """
        Overwrite this state with to_array()'s array (unchanged on ValueError).
        """
    def to_array(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        The state as a (TASK_STATE_SIZE,) float64 array: version, length, then the layout's fields.
        """
    @property
    def T_world_inner(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
    @property
    def T_world_outer(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
    @property
    def contact_force_n(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        contact force on the handle at the last tick (N)
        """
    @property
    def contact_point_world_m(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
    @property
    def depth_m(self) -> float:
        """
        penetration depth at the last tick (m)
        """
    @property
    def done(self) -> bool:
        ...
    @property
    def estimated_normal(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        Eq. 4-6 normal of the last step (0 without contact)
        """
    @property
    def in_collision(self) -> bool:
        """
        δ_coll at the last tick
        """
    @property
    def last_tick(self) -> HandleTickOutput:
        """
        HandleTickOutput of the last tick
        """
    @property
    def pad_contact(self) -> bool:
        ...
    @property
    def position_m(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
    @property
    def previous_friction_force_n(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
    @property
    def previous_normal_force_n(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
    @property
    def steps(self) -> int:
        ...
    @property
    def velocity_m_per_s(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
class PipeInsertionTask:
    """
    One pipe-insertion environment model (immutable; the episode lives in a TaskState).
    """
    def __getstate__(self) -> tuple[PipeScene, PipeInsertionParams]:
        ...
    def __init__(self, scene: PipeScene, params: PipeInsertionParams = ...) -> None:
        ...
    def __setstate__(self, arg0: tuple[typing.Any, ...]) -> None:
        ...
    def observe(self, state: TaskState) -> numpy.typing.NDArray[numpy.float64]:
        """
        The observation of `state` as it stands (no physics).
        """
    def reset(self, state: TaskState, start: StartState) -> numpy.typing.NDArray[numpy.float64]:
        """
        Start an episode in `state`; returns the first observation (obs_dim,) float64. ValueError if the start is in contact or non-finite.
        """
    def step(self, state: TaskState, action: numpy.typing.ArrayLike) -> tuple[numpy.typing.NDArray[numpy.float64], float, bool, bool, StepResult]:
        """
        One policy step with action (3,) (clipped to [-1, 1]); returns (obs, reward, terminated, truncated, result), result a StepResult. ValueError on NaN/Inf or a wrong shape, RuntimeError if the episode is done.
        """
    @property
    def obs_dim(self) -> int:
        ...
    @property
    def params(self) -> PipeInsertionParams:
        ...
    @property
    def scene(self) -> PipeScene:
        """
        the PipeScene it was built from (a copy)
        """
class BatchStepResult:
    """
    BatchStepper.step's results: obs (N, obs_dim) and one read-only numpy array per result field, one row per environment.
    """
    _fields: typing.ClassVar[tuple[str, ...]] = ('reward', 'terminated', 'truncated', 'success', 'contact_ticks', 'max_depth_m', 'normal_force_n', 'friction_force_n', 'applied_force_n')
    def __len__(self) -> int:
        ...
    def __repr__(self) -> str:
        ...
    @property
    def applied_force_n(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        the clipped, scaled action (3,), N (one row per environment)
        """
    @property
    def contact_ticks(self) -> numpy.typing.NDArray[numpy.int32]:
        """
        ticks of the step with δ_coll = 1 (one row per environment)
        """
    @property
    def friction_force_n(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        Eq. 9 friction force of the step (3,), N (one row per environment)
        """
    @property
    def max_depth_m(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        deepest penetration during the step (m) (one row per environment)
        """
    @property
    def normal_force_n(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        Eq. 9 normal force of the step (3,), N (one row per environment)
        """
    @property
    def obs(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        next observations (N, obs_dim) float64 (read-only)
        """
    @property
    def refusals(self) -> list[str]:
        """
        per environment, the message of a tick refused at this step (its episode truncated), '' for none (list of str)
        """
    @property
    def reward(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        Eq. 11 plus the task term (one row per environment)
        """
    @property
    def success(self) -> numpy.typing.NDArray[numpy.bool]:
        """
        the inner pipe touched the pad during the step (one row per environment)
        """
    @property
    def terminated(self) -> numpy.typing.NDArray[numpy.bool]:
        """
        success (one row per environment)
        """
    @property
    def truncated(self) -> numpy.typing.NDArray[numpy.bool]:
        """
        max_episode_steps reached without success (one row per environment)
        """
class BatchStepper:
    """
    N environments stepped in one call (GIL released, optional worker threads; results independent of the thread count). No auto-reset. One caller at a time: step() releases the GIL while the workers update the states.
    """
    @staticmethod
    def max_threads() -> int:
        """
        The largest num_threads accepted: max(64, 4 x hardware concurrency).
        """
    def __getstate__(self) -> tuple[PipeScene, PipeInsertionParams, int, int, numpy.typing.NDArray[numpy.float64]]:
        ...
    def __init__(self, scene: PipeScene, params: PipeInsertionParams, num_envs: typing.SupportsInt | typing.SupportsIndex, num_threads: typing.SupportsInt | typing.SupportsIndex = 1) -> None:
        ...
    def __setstate__(self, arg0: tuple[typing.Any, ...]) -> None:
        ...
    def get_state(self, env: typing.SupportsInt | typing.SupportsIndex) -> numpy.typing.NDArray[numpy.float64]:
        """
        Environment `env`'s state as TaskState.to_array()'s (TASK_STATE_SIZE,) array. IndexError out of range.
        """
    def get_states(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        Every environment's state, (num_envs, state size) float64.
        """
    def reset(self, env: typing.SupportsInt | typing.SupportsIndex, start: StartState) -> numpy.typing.NDArray[numpy.float64]:
        """
        Start environment `env`'s episode; returns its observation row (obs_dim,). IndexError out of range.
        """
    def set_state(self, env: typing.SupportsInt | typing.SupportsIndex, state: numpy.typing.ArrayLike) -> None:
        """
        Set environment `env`'s state from a get_state() array; ValueError naming the field (nothing changed).
        """
    def set_states(self, states: numpy.typing.ArrayLike) -> None:
        """
        Set every environment's state from a get_states() array; every row is checked first (ValueError naming the env and the field; nothing changed).
        """
    def state(self, env: typing.SupportsInt | typing.SupportsIndex) -> TaskState:
        """
        A copy of environment `env`'s state. IndexError out of range.
        """
    def step(self, actions: numpy.typing.ArrayLike) -> BatchStepResult:
        """
        Step every environment with actions (num_envs, 3); returns a BatchStepResult: obs (N, D) and every StepResult field stacked (reward (N,), terminated, truncated, success (N,) bool, contact_ticks (N,) int32, max_depth_m (N,), normal_force_n, friction_force_n, applied_force_n (N, 3)). ValueError on a wrong shape or NaN/Inf, RuntimeError naming the env if one is done (reset it first); no state changes on error.
        """
    @property
    def num_envs(self) -> int:
        ...
    @property
    def num_threads(self) -> int:
        ...
    @property
    def obs_dim(self) -> int:
        ...
class StepResult6D:
    """
    One policy step of PipeInsertion6DTask (read-only).
    """
    _fields: typing.ClassVar[tuple[str, ...]] = ('reward', 'terminated', 'truncated', 'success', 'contact_ticks', 'max_depth_m', 'num_contacts', 'tilt_rad', 'normal_force_n', 'friction_force_n', 'contact_torque_n_m', 'applied_force_n', 'applied_torque_n_m', 'tick_refused')
    def __repr__(self) -> str:
        ...
    @property
    def applied_force_n(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        the clipped, scaled force of the action (3,), N
        """
    @property
    def applied_torque_n_m(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        the clipped, scaled torque of the action (3,), N·m
        """
    @property
    def contact_ticks(self) -> int:
        """
        ticks of the step with a contact
        """
    @property
    def contact_torque_n_m(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        the step's mean contact torque about the centre of mass (3,), N·m
        """
    @property
    def friction_force_n(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        the step's mean Eq. 9 friction force (3,), N
        """
    @property
    def max_depth_m(self) -> float:
        """
        deepest penetration during the step (m)
        """
    @property
    def normal_force_n(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        the step's mean Eq. 9 normal force (3,), N
        """
    @property
    def num_contacts(self) -> int:
        """
        contact points at the step's last tick
        """
    @property
    def reward(self) -> float:
        """
        Eq. 11 plus the task term
        """
    @property
    def success(self) -> bool:
        """
        the pipe touched the pad during the step
        """
    @property
    def terminated(self) -> bool:
        """
        success
        """
    @property
    def tick_refused(self) -> bool:
        """
        a tick the body refused ended the episode (batched steps only)
        """
    @property
    def tilt_rad(self) -> float:
        """
        the pipe's tilt from the bore axis after the step (rad)
        """
    @property
    def truncated(self) -> bool:
        """
        max_episode_steps reached without success
        """
class PipeInsertion6DParams:
    """
    Parameters of the 6-DOF pipe-insertion task.
    """
    def __getstate__(self) -> tuple[typing.Any, typing.Any, typing.Any, typing.Any, typing.Any, typing.Any, typing.Any, typing.Any, typing.Any]:
        ...
    def __init__(self) -> None:
        ...
    def __setstate__(self, arg0: tuple[typing.Any, ...]) -> None:
        ...
    def validate(self, scene: PipeScene) -> None:
        """
        Raise ValueError naming the first bad field (body.* for the body's, against the scene's pipe).
        """
    @property
    def body(self) -> PipeBody6DofParams:
        """
        PipeBody6DofParams: the pipe, its grip and its contact
        """
    @body.setter
    def body(self, arg0: PipeBody6DofParams) -> None:
        ...
    @property
    def decision_period_ticks(self) -> int:
        """
        haptic ticks per policy step, >= 1
        """
    @decision_period_ticks.setter
    def decision_period_ticks(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def distance_obs(self) -> DistanceObs:
        """
        DistanceObs.SCALAR or LATERAL (+1 value: the tip's y, z)
        """
    @distance_obs.setter
    def distance_obs(self, arg0: DistanceObs) -> None:
        ...
    @property
    def max_action_force_n(self) -> float:
        """
        force per axis for an action of 1 (N), > 0
        """
    @max_action_force_n.setter
    def max_action_force_n(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_action_torque_n_m(self) -> float:
        """
        torque per axis for an action of 1 (N·m), > 0
        """
    @max_action_torque_n_m.setter
    def max_action_torque_n_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_episode_steps(self) -> int:
        """
        episode limit (truncation) and the reward's MaxStep, >= 1
        """
    @max_episode_steps.setter
    def max_episode_steps(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def obs_mode(self) -> ObsMode:
        """
        ObsMode.FORCE (14), VISUAL (261) or POSITION (5)
        """
    @obs_mode.setter
    def obs_mode(self, arg0: ObsMode) -> None:
        ...
    @property
    def reward_equal_tolerance_n(self) -> float:
        """
        Eq. 11 'equal' tolerance (N), >= 0
        """
    @reward_equal_tolerance_n.setter
    def reward_equal_tolerance_n(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def visual(self) -> VisualSensorParams:
        """
        VisualSensorParams of the VISUAL rays (cast from the pipe's frame I)
        """
    @visual.setter
    def visual(self, arg0: VisualSensorParams) -> None:
        ...
class StartState6D:
    """
    6-DOF episode start: the outer pipe's pose and the inner pipe's frame I (world).
    """
    def __getstate__(self) -> tuple[numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.float64]]:
        ...
    def __init__(self, *, T_world_outer: numpy.typing.ArrayLike | None = None, T_world_inner: numpy.typing.ArrayLike | None = None) -> None:
        """
        Defaults: identity outer pose, the pipe coaxial with its tip at (-0.2, 0.05, 0).
        """
    def __setstate__(self, arg0: tuple[typing.Any, ...]) -> None:
        ...
    @property
    def T_world_inner(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (4, 4): frame I (tip centre, axis +x)
        """
    @T_world_inner.setter
    def T_world_inner(self, arg1: numpy.typing.ArrayLike) -> None:
        ...
    @property
    def T_world_outer(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (4, 4)
        """
    @T_world_outer.setter
    def T_world_outer(self, arg1: numpy.typing.ArrayLike) -> None:
        ...
class TaskState6D:
    """
    Per-episode state of one 6-DOF environment (read-only from Python). One caller at a time: step() releases the GIL while it updates the state.
    """
    @staticmethod
    def from_array(state: numpy.typing.ArrayLike) -> TaskState6D:
        """
        A state from to_array()'s array; ValueError naming the field (size, version, non-finite values, flags not 0/1, a non-rigid T_world_outer, ...).
        """
    def __getstate__(self) -> tuple[numpy.typing.NDArray[numpy.float64]]:
        ...
    def __init__(self) -> None:
        ...
    def __setstate__(self, arg0: tuple[typing.Any, ...]) -> None:
        ...
    def copy(self) -> TaskState6D:
        """
        An independent copy.
        """
    def set_from_array(self, state: numpy.typing.ArrayLike) -> None:
        """
        Overwrite this state with to_array()'s array (unchanged on ValueError).
        """
    def to_array(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        The state as a (TASK_STATE_6D_SIZE,) float64 array: version, length, then the layout's fields.
        """
    @property
    def T_world_outer(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
    @property
    def body(self) -> PipeBody6DofState:
        """
        a copy of the PipeBody6DofState
        """
    @property
    def contact_points_world_m(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        the last tick's contact points (num_contacts, 3), world, m
        """
    @property
    def done(self) -> bool:
        ...
    @property
    def in_collision(self) -> bool:
        """
        a contact at the last tick
        """
    @property
    def pad_contact(self) -> bool:
        ...
    @property
    def previous_contact_torque_n_m(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
    @property
    def previous_friction_force_n(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
    @property
    def previous_normal_force_n(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
    @property
    def steps(self) -> int:
        ...
class PipeInsertion6DTask:
    """
    One 6-DOF pipe-insertion environment model (immutable; the episode lives in a TaskState6D).
    """
    def T_world_inner(self, state: TaskState6D) -> numpy.typing.NDArray[numpy.float64]:
        """
        (4, 4) frame I (tip centre, axis +x) of the pipe in `state`, world.
        """
    def __getstate__(self) -> tuple[PipeScene, PipeInsertion6DParams]:
        ...
    def __init__(self, scene: PipeScene, params: PipeInsertion6DParams = ...) -> None:
        ...
    def __setstate__(self, arg0: tuple[typing.Any, ...]) -> None:
        ...
    def observe(self, state: TaskState6D) -> numpy.typing.NDArray[numpy.float64]:
        """
        The observation of `state` as it stands (no physics).
        """
    def reset(self, state: TaskState6D, start: StartState6D) -> numpy.typing.NDArray[numpy.float64]:
        """
        Start an episode in `state`; returns the first observation (obs_dim,) float64. ValueError if the start is in contact or not rigid.
        """
    def step(self, state: TaskState6D, action: numpy.typing.ArrayLike) -> tuple[numpy.typing.NDArray[numpy.float64], float, bool, bool, StepResult6D]:
        """
        One policy step with action (6,) (force then torque, clipped to [-1, 1]); returns (obs, reward, terminated, truncated, result), result a StepResult6D. ValueError on NaN/Inf or a wrong shape (and on the body's speed guard; the state is then unchanged), RuntimeError if the episode is done.
        """
    @property
    def obs_dim(self) -> int:
        ...
    @property
    def params(self) -> PipeInsertion6DParams:
        ...
    @property
    def scene(self) -> PipeScene:
        """
        the PipeScene it was built from (a copy)
        """
class BatchStepResult6D:
    """
    BatchStepper6D.step's results: obs (N, obs_dim) and one read-only numpy array per result field, one row per environment.
    """
    _fields: typing.ClassVar[tuple[str, ...]] = ('reward', 'terminated', 'truncated', 'success', 'contact_ticks', 'max_depth_m', 'num_contacts', 'tilt_rad', 'normal_force_n', 'friction_force_n', 'contact_torque_n_m', 'applied_force_n', 'applied_torque_n_m', 'tick_refused')
    def __len__(self) -> int:
        ...
    def __repr__(self) -> str:
        ...
    @property
    def applied_force_n(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        the clipped, scaled force of the action (3,), N (one row per environment)
        """
    @property
    def applied_torque_n_m(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        the clipped, scaled torque of the action (3,), N·m (one row per environment)
        """
    @property
    def contact_ticks(self) -> numpy.typing.NDArray[numpy.int32]:
        """
        ticks of the step with a contact (one row per environment)
        """
    @property
    def contact_torque_n_m(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        the step's mean contact torque about the centre of mass (3,), N·m (one row per environment)
        """
    @property
    def friction_force_n(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        the step's mean Eq. 9 friction force (3,), N (one row per environment)
        """
    @property
    def max_depth_m(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        deepest penetration during the step (m) (one row per environment)
        """
    @property
    def normal_force_n(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        the step's mean Eq. 9 normal force (3,), N (one row per environment)
        """
    @property
    def num_contacts(self) -> numpy.typing.NDArray[numpy.int32]:
        """
        contact points at the step's last tick (one row per environment)
        """
    @property
    def obs(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        next observations (N, obs_dim) float64 (read-only)
        """
    @property
    def refusals(self) -> list[str]:
        """
        per environment, the message of a tick refused at this step (its episode truncated), '' for none (list of str)
        """
    @property
    def reward(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        Eq. 11 plus the task term (one row per environment)
        """
    @property
    def success(self) -> numpy.typing.NDArray[numpy.bool]:
        """
        the pipe touched the pad during the step (one row per environment)
        """
    @property
    def terminated(self) -> numpy.typing.NDArray[numpy.bool]:
        """
        success (one row per environment)
        """
    @property
    def tick_refused(self) -> numpy.typing.NDArray[numpy.bool]:
        """
        a tick the body refused ended the episode (batched steps only) (one row per environment)
        """
    @property
    def tilt_rad(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        the pipe's tilt from the bore axis after the step (rad) (one row per environment)
        """
    @property
    def truncated(self) -> numpy.typing.NDArray[numpy.bool]:
        """
        max_episode_steps reached without success (one row per environment)
        """
class BatchStepper6D:
    """
    N environments stepped in one call (GIL released, optional worker threads; results independent of the thread count). No auto-reset. One caller at a time: step() releases the GIL while the workers update the states.
    """
    @staticmethod
    def max_threads() -> int:
        """
        The largest num_threads accepted: max(64, 4 x hardware concurrency).
        """
    def __getstate__(self) -> tuple[PipeScene, PipeInsertion6DParams, int, int, numpy.typing.NDArray[numpy.float64]]:
        ...
    def __init__(self, scene: PipeScene, params: PipeInsertion6DParams, num_envs: typing.SupportsInt | typing.SupportsIndex, num_threads: typing.SupportsInt | typing.SupportsIndex = 1) -> None:
        ...
    def __setstate__(self, arg0: tuple[typing.Any, ...]) -> None:
        ...
    def get_state(self, env: typing.SupportsInt | typing.SupportsIndex) -> numpy.typing.NDArray[numpy.float64]:
        """
        Environment `env`'s state as TaskState6D.to_array()'s (TASK_STATE_6D_SIZE,) array. IndexError out of range.
        """
    def get_states(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        Every environment's state, (num_envs, state size) float64.
        """
    def reset(self, env: typing.SupportsInt | typing.SupportsIndex, start: StartState6D) -> numpy.typing.NDArray[numpy.float64]:
        """
        Start environment `env`'s episode; returns its observation row (obs_dim,). IndexError out of range.
        """
    def set_state(self, env: typing.SupportsInt | typing.SupportsIndex, state: numpy.typing.ArrayLike) -> None:
        """
        Set environment `env`'s state from a get_state() array; ValueError naming the field (nothing changed).
        """
    def set_states(self, states: numpy.typing.ArrayLike) -> None:
        """
        Set every environment's state from a get_states() array; every row is checked first (ValueError naming the env and the field; nothing changed).
        """
    def state(self, env: typing.SupportsInt | typing.SupportsIndex) -> TaskState6D:
        """
        A copy of environment `env`'s state. IndexError out of range.
        """
    def step(self, actions: numpy.typing.ArrayLike) -> BatchStepResult6D:
        """
        Step every environment with actions (num_envs, 6); returns a BatchStepResult6D: obs (N, D) and every StepResult6D field stacked, one row per environment, and refusals. A tick the body refuses truncates that environment's episode (tick_refused, its message in refusals; the others step on). ValueError on a wrong shape or NaN/Inf, RuntimeError naming the env if one is done (reset it first); no state changes on error.
        """
    @property
    def num_envs(self) -> int:
        ...
    @property
    def num_threads(self) -> int:
        ...
    @property
    def obs_dim(self) -> int:
        ...
class PandaParams:
    """
    Franka Panda model parameters: the pipe handle's offset from the flange, the base pose and an optional flange payload (handle + adapter) for the gravity torques.
    """
    def __init__(self, *, T_flange_handle: numpy.typing.ArrayLike | None = None, T_world_base: numpy.typing.ArrayLike | None = None, payload_mass_kg: typing.SupportsFloat | typing.SupportsIndex = 0.0, payload_com_flange_m: numpy.typing.ArrayLike | None = None) -> None:
        """
        None keeps a field's default: T_flange_handle 0.10 m along the flange z axis, T_world_base identity, no payload.
        """
    def validate(self) -> None:
        """
        Raise ValueError naming the first invalid field.
        """
    @property
    def T_flange_handle(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (4, 4) handle point in the flange (panda_link8) frame; default 0.10 m along flange z.
        """
    @T_flange_handle.setter
    def T_flange_handle(self, arg1: numpy.typing.ArrayLike) -> None:
        ...
    @property
    def T_world_base(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (4, 4) robot base (panda_link0) in the world; default identity.
        """
    @T_world_base.setter
    def T_world_base(self, arg1: numpy.typing.ArrayLike) -> None:
        ...
    @property
    def payload_com_flange_m(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (3,) payload centre of mass in the flange frame (m).
        """
    @payload_com_flange_m.setter
    def payload_com_flange_m(self, arg1: numpy.typing.ArrayLike) -> None:
        ...
    @property
    def payload_mass_kg(self) -> float:
        """
        Flange payload mass (kg), >= 0; default 0.
        """
    @payload_mass_kg.setter
    def payload_mass_kg(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class IkRequest:
    """
    Damped-least-squares IK request for the handle: a position target (orientation free) or, with constrain_orientation, a full pose.
    """
    def __init__(self, *, target_position_world_m: numpy.typing.ArrayLike, q_seed_rad: numpy.typing.ArrayLike | None = None, constrain_orientation: bool = False, target_rotation_world: numpy.typing.ArrayLike | None = None, tolerance_m: typing.SupportsFloat | typing.SupportsIndex = 1e-06, tolerance_rad: typing.SupportsFloat | typing.SupportsIndex = 1e-06, max_iterations: typing.SupportsInt | typing.SupportsIndex = 200, damping: typing.SupportsFloat | typing.SupportsIndex = 0.001, nullspace_gain: typing.SupportsFloat | typing.SupportsIndex = 0.1, max_restarts: typing.SupportsInt | typing.SupportsIndex = 2) -> None:
        """
        q_seed_rad None = the ready configuration; target_rotation_world None = identity.
        """
    @property
    def constrain_orientation(self) -> bool:
        """
        False: 3-D position task; True: 6-D pose task.
        """
    @constrain_orientation.setter
    def constrain_orientation(self, arg0: bool) -> None:
        ...
    @property
    def damping(self) -> float:
        """
        DLS damping lambda, >= 0.
        """
    @damping.setter
    def damping(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_iterations(self) -> int:
        """
        Iteration budget over all restarts, > 0.
        """
    @max_iterations.setter
    def max_iterations(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def max_restarts(self) -> int:
        """
        Restarts (mid-range, then ready) after a stall, >= 0 (at most 2 are used).
        """
    @max_restarts.setter
    def max_restarts(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def nullspace_gain(self) -> float:
        """
        Mid-range pull per iteration, in [0, 1].
        """
    @nullspace_gain.setter
    def nullspace_gain(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def q_seed_rad(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (7,) seed (rad), clamped into the joint limits; must be finite.
        """
    @q_seed_rad.setter
    def q_seed_rad(self, arg1: numpy.typing.ArrayLike) -> None:
        ...
    @property
    def target_position_world_m(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (3,) handle position target (m, world).
        """
    @target_position_world_m.setter
    def target_position_world_m(self, arg1: numpy.typing.ArrayLike) -> None:
        ...
    @property
    def target_rotation_world(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (3, 3) handle orientation target (world), used when constrain_orientation.
        """
    @target_rotation_world.setter
    def target_rotation_world(self, arg1: numpy.typing.ArrayLike) -> None:
        ...
    @property
    def tolerance_m(self) -> float:
        """
        Position tolerance (m), > 0.
        """
    @tolerance_m.setter
    def tolerance_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def tolerance_rad(self) -> float:
        """
        Orientation tolerance (rad), > 0.
        """
    @tolerance_rad.setter
    def tolerance_rad(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class IkResult:
    """
    IK result: joint angles (always within the limits), success flag, errors.
    """
    def __init__(self) -> None:
        ...
    def __repr__(self) -> str:
        ...
    @property
    def iterations(self) -> int:
        ...
    @property
    def orientation_error_rad(self) -> float:
        ...
    @property
    def position_error_m(self) -> float:
        ...
    @property
    def q_rad(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (7,) joint angles (rad).
        """
    @property
    def restarts(self) -> int:
        ...
    @property
    def success(self) -> bool:
        ...
class PandaModel:
    """
    Franka Emika Panda with the pipe handle in place of the end effector: FK, the handle Jacobian, DLS IK within the joint limits, gravity torques, tau = J^T F. Immutable.
    """
    DOF: typing.ClassVar[int] = 7
    @staticmethod
    def link_inertials() -> list[dict[str, typing.Any]]:
        """
        Inertial parameters of panda_link1..7 (pybullet_data's panda.urdf values).
        """
    @staticmethod
    def ready_configuration() -> numpy.typing.NDArray[numpy.float64]:
        """
        (7,) Franka's ready pose (0, -pi/4, 0, -3pi/4, 0, pi/2, pi/4).
        """
    def __init__(self, params: PandaParams = ...) -> None:
        ...
    def clamp(self, q_rad: numpy.typing.ArrayLike) -> numpy.typing.NDArray[numpy.float64]:
        ...
    def flange_pose(self, q_rad: numpy.typing.ArrayLike) -> numpy.typing.NDArray[numpy.float64]:
        """
        (4, 4) world pose of panda_link8.
        """
    def gravity_torques(self, q_rad: numpy.typing.ArrayLike, gravity_world_m_per_s2: numpy.typing.ArrayLike | None = None) -> numpy.typing.NDArray[numpy.float64]:
        """
        (7,) joint torques (N m) holding the arm static; gravity None = (0, 0, -9.81) m/s^2.
        """
    def handle_jacobian(self, q_rad: numpy.typing.ArrayLike) -> numpy.typing.NDArray[numpy.float64]:
        """
        (6, 7) geometric Jacobian of the handle point, rows (v; w) in the world; q within limits.
        """
    def handle_pose(self, q_rad: numpy.typing.ArrayLike) -> numpy.typing.NDArray[numpy.float64]:
        """
        (4, 4) world pose of the handle point.
        """
    def joint_torques_from_handle_wrench(self, q_rad: numpy.typing.ArrayLike, force_world_n: numpy.typing.ArrayLike, torque_world_n_m: numpy.typing.ArrayLike | None = None) -> numpy.typing.NDArray[numpy.float64]:
        """
        (7,) tau = J^T [F; M] rendering the force F (N, world) at the handle point and torque M (N m).
        """
    def link_poses(self, q_rad: numpy.typing.ArrayLike) -> numpy.typing.NDArray[numpy.float64]:
        """
        (9, 4, 4) world poses of panda_link1..7, panda_link8 (flange), the handle. Any finite q.
        """
    def solve_ik(self, request: IkRequest) -> IkResult:
        """
        Damped-least-squares IK of the handle; q_rad never leaves the joint limits.
        """
    def within_limits(self, q_rad: numpy.typing.ArrayLike) -> bool:
        ...
    @property
    def lower_limits_rad(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (7,) Franka's published lower joint limits (rad).
        """
    @property
    def mid_range_rad(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
    @property
    def params(self) -> PandaParams:
        ...
    @property
    def upper_limits_rad(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (7,) Franka's published upper joint limits (rad).
        """
    @property
    def velocity_limits_rad_per_s(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (7,) Franka's published joint velocity limits (rad/s).
        """
class TickStats:
    """
    Haptic loop statistics since the last reset_stats (read-only).
    """
    _fields: typing.ClassVar[tuple[str, ...]] = ('ticks', 'periods', 'median_period_us', 'p99_period_us', 'max_period_us', 'overruns', 'non_finite_events', 'clamped_ticks', 'rate_limited_ticks', 'max_compute_us', 'compute_samples', 'median_compute_us', 'p99_compute_us', 'realtime_priority_applied', 'realtime_priority_refusal')
    def __repr__(self) -> str:
        ...
    @property
    def clamped_ticks(self) -> int:
        """
        ticks whose feedback was clamped to feedback_limit_n
        """
    @property
    def compute_samples(self) -> int:
        """
        tick computes measured (real time only)
        """
    @property
    def max_compute_us(self) -> float:
        """
        longest tick compute (us; real time only)
        """
    @property
    def max_period_us(self) -> float:
        """
        longest tick period (us)
        """
    @property
    def median_compute_us(self) -> float:
        """
        median tick compute (us, 1 us resolution; 0 when none)
        """
    @property
    def median_period_us(self) -> float:
        """
        median tick period (us; 0 when none measured)
        """
    @property
    def non_finite_events(self) -> int:
        """
        ticks whose feedback was non-finite (rendered zero)
        """
    @property
    def overruns(self) -> int:
        """
        real-time ticks whose compute exceeded tick_budget_s
        """
    @property
    def p99_compute_us(self) -> float:
        """
        99th percentile tick compute (us, 1 us resolution)
        """
    @property
    def p99_period_us(self) -> float:
        """
        99th percentile tick period (us)
        """
    @property
    def periods(self) -> int:
        """
        tick periods measured (real time only)
        """
    @property
    def rate_limited_ticks(self) -> int:
        """
        ticks whose feedback change was rate-limited
        """
    @property
    def realtime_priority_applied(self) -> bool:
        """
        a real-time step ran at SCHED_FIFO realtime_priority and none was refused
        """
    @property
    def realtime_priority_refusal(self) -> str:
        """
        the OS's first refusal ('' when none)
        """
    @property
    def ticks(self) -> int:
        """
        ticks run since the last reset_stats
        """
class TickEvent:
    """
    One logged safety event of the haptic loop (read-only).
    """
    _fields: typing.ClassVar[tuple[str, ...]] = ('tick', 'kind', 'value')
    def __repr__(self) -> str:
        ...
    @property
    def kind(self) -> str:
        """
        'overrun' or 'non_finite'
        """
    @property
    def tick(self) -> int:
        """
        tick index since the last reset_stats
        """
    @property
    def value(self) -> float:
        """
        overrun: compute time (us); non_finite: 0
        """
class FeedbackFlags:
    """
    What the safety rules did to one tick's feedback (read-only).
    """
    _fields: typing.ClassVar[tuple[str, ...]] = ('non_finite', 'clamped', 'rate_limited')
    def __repr__(self) -> str:
        ...
    @property
    def clamped(self) -> bool:
        """
        clamped to feedback_limit_n
        """
    @property
    def non_finite(self) -> bool:
        """
        the raw force was non-finite: zero rendered
        """
    @property
    def rate_limited(self) -> bool:
        """
        its change was rate-limited
        """
class BridgeCounters:
    """
    What the device bridge did with the datagrams (read-only).
    """
    _fields: typing.ClassVar[tuple[str, ...]] = ('received', 'accepted', 'malformed', 'out_of_range', 'stale', 'replies', 'watchdog_trips', 'answer_samples', 'median_answer_us', 'p99_answer_us', 'max_answer_us')
    def __repr__(self) -> str:
        ...
    @property
    def accepted(self) -> int:
        """
        valid, fresh state datagrams (each answered)
        """
    @property
    def answer_samples(self) -> int:
        """
        replies timed from their datagram's arrival at the socket
        """
    @property
    def malformed(self) -> int:
        """
        wrong size, magic, version or kind, or non-finite: dropped
        """
    @property
    def max_answer_us(self) -> float:
        """
        longest arrival-to-reply time (us)
        """
    @property
    def median_answer_us(self) -> float:
        """
        median arrival-to-reply time (us, 1 us resolution)
        """
    @property
    def out_of_range(self) -> int:
        """
        position or speed beyond the bounds: dropped
        """
    @property
    def p99_answer_us(self) -> float:
        """
        99th percentile arrival-to-reply time (us, 1 us resolution)
        """
    @property
    def received(self) -> int:
        """
        datagrams read
        """
    @property
    def replies(self) -> int:
        """
        force datagrams sent
        """
    @property
    def stale(self) -> int:
        """
        duplicate, reordered or older than max_age_s: ignored
        """
    @property
    def watchdog_trips(self) -> int:
        """
        silences longer than watchdog_s
        """
class DeviceInput:
    """
    The device bridge's newest accepted device state (read-only).
    """
    _fields: typing.ClassVar[tuple[str, ...]] = ('accepted', 'seq', 'position_m', 'velocity_m_per_s', 'buttons', 'age_s', 'watchdog_tripped', 'last_trip_silence_s')
    def __repr__(self) -> str:
        ...
    @property
    def accepted(self) -> int:
        """
        accepted datagrams so far (changes when a new state arrives)
        """
    @property
    def age_s(self) -> float:
        """
        time since it was received (s; inf before the first)
        """
    @property
    def buttons(self) -> int:
        """
        its button bits
        """
    @property
    def last_trip_silence_s(self) -> float:
        """
        silence when the watchdog last tripped (s; 0 before)
        """
    @property
    def position_m(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        its handle position (3,), world, m
        """
    @property
    def seq(self) -> int:
        """
        seq of the newest accepted state
        """
    @property
    def velocity_m_per_s(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        its handle velocity (3,), m/s
        """
    @property
    def watchdog_tripped(self) -> bool:
        """
        no accepted datagram for watchdog_s (True before the first)
        """
class RealtimeScheduling:
    """
    What became of a thread's request for SCHED_FIFO scheduling (read-only).
    """
    _fields: typing.ClassVar[tuple[str, ...]] = ('requested_priority', 'applied', 'refusal')
    def __repr__(self) -> str:
        ...
    @property
    def applied(self) -> bool:
        """
        the thread runs at it
        """
    @property
    def refusal(self) -> str:
        """
        the OS's message when it refused ('' otherwise)
        """
    @property
    def requested_priority(self) -> int:
        """
        SCHED_FIFO priority asked for (0 = normal scheduling)
        """
class DeviceBridgeParams:
    """
    Device bridge options: address and the safety bounds.
    """
    def __init__(self, *, host: str = '127.0.0.1', port: typing.SupportsInt | typing.SupportsIndex = 47810, max_age_s: typing.SupportsFloat | typing.SupportsIndex = 0.005, watchdog_s: typing.SupportsFloat | typing.SupportsIndex = 0.01, max_position_m: typing.SupportsFloat | typing.SupportsIndex = 10.0, max_speed_m_per_s: typing.SupportsFloat | typing.SupportsIndex = 10.0, realtime_priority: typing.SupportsInt | typing.SupportsIndex = 0) -> None:
        ...
    @property
    def host(self) -> str:
        """
        IPv4 address bound
        """
    @property
    def max_age_s(self) -> float:
        """
        older datagrams are ignored (s)
        """
    @property
    def max_position_m(self) -> float:
        """
        |position| bound (m)
        """
    @property
    def max_speed_m_per_s(self) -> float:
        """
        |velocity| bound (m/s)
        """
    @property
    def port(self) -> int:
        """
        UDP port asked for (0 = any free port)
        """
    @property
    def realtime_priority(self) -> int:
        """
        the receive thread's SCHED_FIFO priority (1..99; 0 = normal scheduling)
        """
    @property
    def watchdog_s(self) -> float:
        """
        silence that releases the input (s)
        """
class DeviceBridge:
    """
    The simulation side of the UDP device bridge: its receive thread (start_receiver) answers each datagram at once with the reply the attached HapticLoop sets every tick; without one, the loop's thread answers (HapticLoop.attach_bridge).
    """
    FLAG_NOT_STEPPING: typing.ClassVar[int] = 2
    FLAG_WATCHDOG: typing.ClassVar[int] = 1
    def __init__(self, params: DeviceBridgeParams) -> None:
        ...
    def close(self) -> None:
        """
        Close the socket (idempotent).
        """
    def input(self) -> DeviceInput:
        """
        The newest accepted device state (a DeviceInput; any thread).
        """
    def reset_answer_times(self) -> None:
        """
        Clear the arrival-to-reply times (counters.answer_*); any thread.
        """
    def service_for(self, seconds: typing.SupportsFloat | typing.SupportsIndex) -> None:
        """
        Answer datagrams for `seconds` (>= 0) with the current reply, releasing the GIL (only waits while the receive thread runs). For a bridge with no receive thread and no running loop.
        """
    def set_reply(self, force_n: numpy.typing.ArrayLike, flags: typing.SupportsInt | typing.SupportsIndex = 0) -> None:
        """
        What the following replies carry: force (3,) N and flags.
        """
    def start_receiver(self) -> None:
        """
        Start the receive thread (idempotent): it answers every datagram at once, at SCHED_FIFO params.realtime_priority when > 0 and the OS allows it (see receiver_scheduling).
        """
    @property
    def counters(self) -> BridgeCounters:
        """
        BridgeCounters (a copy; any thread)
        """
    @property
    def params(self) -> DeviceBridgeParams:
        ...
    @property
    def port(self) -> int:
        """
        the bound UDP port
        """
    @property
    def receiver_running(self) -> bool:
        ...
    @property
    def receiver_scheduling(self) -> RealtimeScheduling:
        """
        RealtimeScheduling of the receive thread (final once start_receiver returned)
        """
class HapticLoopParams:
    """
    Haptic loop options: real-time pacing and the feedback safety limits.
    """
    def __init__(self, *, realtime: bool = False, feedback_limit_n: typing.SupportsFloat | typing.SupportsIndex = 100.0, feedback_rate_limit_n_per_tick: typing.SupportsFloat | typing.SupportsIndex = 20.0, tick_budget_s: typing.SupportsFloat | typing.SupportsIndex = 0.001, realtime_priority: typing.SupportsInt | typing.SupportsIndex = 0) -> None:
        ...
    def validate(self) -> None:
        """
        Raise ValueError naming the first bad field.
        """
    @property
    def feedback_limit_n(self) -> float:
        """
        max |rendered force| (N), > 0
        """
    @feedback_limit_n.setter
    def feedback_limit_n(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def feedback_rate_limit_n_per_tick(self) -> float:
        """
        max |change| of the rendered force per tick (N), > 0
        """
    @feedback_rate_limit_n_per_tick.setter
    def feedback_rate_limit_n_per_tick(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def realtime(self) -> bool:
        """
        pace ticks at the task's dt_s (1 kHz)
        """
    @realtime.setter
    def realtime(self, arg0: bool) -> None:
        ...
    @property
    def realtime_priority(self) -> int:
        """
        SCHED_FIFO priority of the stepping thread inside step/idle in real time (1..99; 0 = normal scheduling); a refusal is reported in stats, never raised
        """
    @realtime_priority.setter
    def realtime_priority(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def tick_budget_s(self) -> float:
        """
        compute budget of one tick (s), > 0; a real-time tick over it renders zero
        """
    @tick_budget_s.setter
    def tick_budget_s(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class HapticLoop:
    """
    One decision step of a PipeInsertionTask with the operator's force held over its 1 kHz ticks and the safe feedback force of every tick (simulated or real time). One caller at a time: step() releases the GIL.
    """
    def __init__(self, task: PipeInsertionTask, params: HapticLoopParams = ...) -> None:
        ...
    def attach_bridge(self, bridge: DeviceBridge) -> None:
        """
        Set `bridge`'s reply (a DeviceBridge) to every tick's rendered force; unless its receive thread runs, also answer it from the thread that steps this loop (while waiting for each tick and in idle()). Call between steps only.
        """
    def detach_bridge(self) -> None:
        """
        Stop answering the attached bridge (if any). Call between steps only.
        """
    def idle(self, seconds: typing.SupportsFloat | typing.SupportsIndex) -> None:
        """
        Wait `seconds` of wall-clock time without stepping (GIL released); the attached bridge answers zero force and DeviceBridge.FLAG_NOT_STEPPING meanwhile.
        """
    def observe(self, state: TaskState, obs_mode: ObsMode, distance_obs: DistanceObs | None = None) -> numpy.typing.NDArray[numpy.float64]:
        """
        The observation of `state` in layout `obs_mode` with `distance_obs` (None = the task's own; float64), exactly what a task of that layout returns.
        """
    def reset_stats(self) -> None:
        """
        Clear statistics, events, the real-time schedule and the feedback history.
        """
    def step(self, state: TaskState, action: numpy.typing.ArrayLike) -> tuple[numpy.typing.NDArray[numpy.float64], float, bool, bool, StepResult, numpy.typing.NDArray[numpy.float64]]:
        """
        One decision step with action (3,) held over its ticks; returns (obs, reward, terminated, truncated, result, feedback): result a StepResult, feedback (ticks, 3) the safe force (N, world) rendered at each tick (decision_period_ticks rows, fewer on the success step). The last tick's contact state is state.last_tick. Same errors as PipeInsertionTask.step.
        """
    @property
    def events(self) -> list[TickEvent]:
        """
        Logged safety events (at most 1000): a list of TickEvent (copies).
        """
    @property
    def last_feedback_n(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (3,) force rendered on the last tick (N, world)
        """
    @property
    def params(self) -> HapticLoopParams:
        ...
    @property
    def stats(self) -> TickStats:
        """
        TickStats (a copy)
        """
def eq11_reward(params: RewardParams, normal_n: numpy.typing.ArrayLike, friction_n: numpy.typing.ArrayLike, previous_normal_n: numpy.typing.ArrayLike, previous_friction_n: numpy.typing.ArrayLike) -> float:
    """
    Eq. 11: +1/MaxStep if both force norms decrease, 0 if both are equal (within equal_tolerance_n), -1/MaxStep otherwise.
    """
def handle_velocity(position_m: numpy.typing.ArrayLike, previous_position_m: numpy.typing.ArrayLike, dt_s: typing.SupportsFloat | typing.SupportsIndex) -> numpy.typing.NDArray[numpy.float64]:
    """
    v^t = (x^t - x^{t-1}) / T, a (3,) array in m/s.
    """
def impedance_force(params: ImpedanceParams, delta_mov: typing.SupportsInt | typing.SupportsIndex, delta_coll: typing.SupportsInt | typing.SupportsIndex, displacement_m: numpy.typing.ArrayLike, displacement_rate_m_per_s: numpy.typing.ArrayLike, displacement_accel_m_per_s2: numpy.typing.ArrayLike) -> numpy.typing.NDArray[numpy.float64]:
    """
    Eq. 1 (sign corrected to oppose x_dis): F = -delta_mov delta_coll (M a + B v + K x) + g_c, (3,) in N.
    """
def impulse_direction(velocity_m_per_s: numpy.typing.ArrayLike, normal: numpy.typing.ArrayLike) -> numpy.typing.NDArray[numpy.float64]:
    """
    Eq. 7 (read as a reflection of the unit velocity): d = v_hat - 2 (v_hat . n) n; n for v = 0. normal: unit (3,) pointing out of the outer pipe towards the inner pipe.
    """
def motion_indicator(previous_position_m: numpy.typing.ArrayLike, position_m: numpy.typing.ArrayLike, anchor_m: numpy.typing.ArrayLike, contact_normal: numpy.typing.ArrayLike, first_contact_frame: bool = False, tangential_tolerance: typing.SupportsFloat | typing.SupportsIndex = 0.0) -> int:
    """
    Eq. 2 (and Eq. 10): delta_mov = 1 while moving towards/into the contact or holding still, 0 when moving away. On the first contact frame, or when x^{t-1} = x_0, the collision direction is -n.
    """
def observation_dim(mode: ObsMode, distance_obs: DistanceObs = ...) -> int:
    """
    Observation length of an ObsMode with the distance layout `distance_obs` (one more with LATERAL).
    """
def observation_dim_6d(mode: ObsMode, distance_obs: DistanceObs = ...) -> int:
    """
    Observation length of an ObsMode and DistanceObs in the 6-DOF task (FORCE 14, VISUAL 261, POSITION 5; one more each with LATERAL).
    """
def pre_collision_impulse(magnitude_n: typing.SupportsFloat | typing.SupportsIndex, direction: numpy.typing.ArrayLike) -> numpy.typing.NDArray[numpy.float64]:
    """
    Eq. 8: F_pre = F_pre * d, a (3,) array in N.
    """
def pre_collision_impulse_from_motion(params: ContactForceParams, position_m: numpy.typing.ArrayLike, previous_position_m: numpy.typing.ArrayLike, normal: numpy.typing.ArrayLike, dt_s: typing.SupportsFloat | typing.SupportsIndex) -> numpy.typing.NDArray[numpy.float64]:
    """
    Eq. 3 + 7 + 8 for one frame: the impulse force vector (3,) in N.
    """
def pre_collision_impulse_magnitude(mass_kg: typing.SupportsFloat | typing.SupportsIndex, velocity_m_per_s: numpy.typing.ArrayLike, dt_s: typing.SupportsFloat | typing.SupportsIndex) -> float:
    """
    Eq. 3: F_pre = m |v| / T (N).
    """
def project_proxy_anchor(anchor_m: numpy.typing.ArrayLike, position_m: numpy.typing.ArrayLike, contact_normal: numpy.typing.ArrayLike, penetration_depth_m: typing.SupportsFloat | typing.SupportsIndex, friction_coefficient: typing.SupportsFloat | typing.SupportsIndex) -> numpy.typing.NDArray[numpy.float64]:
    """
    PROXY anchor: x - x_0 gets normal part -depth*n and a tangential part no longer than mu*depth.
    """
def render_impedance(params: ImpedanceParams, state: ImpedanceState, position_m: numpy.typing.ArrayLike, in_collision: bool, contact_normal: numpy.typing.ArrayLike, dt_s: typing.SupportsFloat | typing.SupportsIndex, penetration_depth_m: typing.SupportsFloat | typing.SupportsIndex = 0.0) -> ImpedanceOutput:
    """
    One control frame: latch x_0 at collision onset, release it on separation, Eq. 2 and Eq. 1. Updates `state` in place (untouched on error) and returns an ImpedanceOutput. contact_normal must be unit while in_collision (finite otherwise). penetration_depth_m (>= 0) is used by AnchorMode.PROXY.
    """
def run_visual(ray_caster: RayCaster, T_world_outer: numpy.typing.ArrayLike, T_world_inner: numpy.typing.ArrayLike, params: VisualSensorParams = ...) -> tuple[numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.int64]]:
    """
    Visual observations (N, 64, 4) along T_world_inner (N, 4, 4), and the C++ nanoseconds of each.
    """
def safe_feedback(raw_force_n: numpy.typing.ArrayLike, previous_rendered_n: numpy.typing.ArrayLike, params: HapticLoopParams) -> tuple[numpy.typing.NDArray[numpy.float64], FeedbackFlags]:
    """
    The force (3,) to render given the raw contact force and the previous rendered one: non-finite -> 0, clamped in norm, rate-limited; returns (force, FeedbackFlags).
    """
def split_contact_force(force_n: numpy.typing.ArrayLike, normal: numpy.typing.ArrayLike) -> tuple[numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.float64]]:
    """
    Eq. 9: (normal_n, friction_n) = ((F . n) n, F - (F . n) n), two (3,) arrays in N.
    """
def step_reward(params: RewardParams, normal_n: numpy.typing.ArrayLike, friction_n: numpy.typing.ArrayLike, previous_normal_n: numpy.typing.ArrayLike, previous_friction_n: numpy.typing.ArrayLike, success: bool) -> float:
    """
    eq11_reward + task_progress_reward.
    """
def task_progress_reward(params: RewardParams, success: bool) -> float:
    """
    +1 on the success step, -1/MaxStep on every step before it.
    """
def task_state_6d_layout() -> list[tuple[str, int, int]]:
    """
    The TaskState6D array layout: (name, offset, size) per field, the header (version, length) first.
    """
def task_state_layout() -> list[tuple[str, int, int]]:
    """
    The TaskState array layout: (name, offset, size) per field, the header (version, length) first.
    """
def tube_mass_properties(outer_radius_m: typing.SupportsFloat | typing.SupportsIndex, inner_radius_m: typing.SupportsFloat | typing.SupportsIndex, length_m: typing.SupportsFloat | typing.SupportsIndex, density_kg_per_m3: typing.SupportsFloat | typing.SupportsIndex) -> MassProperties:
    """
    Mass properties of a thick-walled tube (axis x) of uniform density (closed form).
    """
ACTION_DIM_6D: int = 6
FORCE_OBS_DIM: int = 8
FORCE_OBS_DIM_6D: int = 14
MAX_NORMAL_RAYS: int = 64
POSITION_OBS_DIM: int = 2
POSITION_OBS_DIM_6D: int = 5
TASK_STATE_6D_SIZE: int = 311
TASK_STATE_6D_VERSION: int = 1
TASK_STATE_SIZE: int = 58
TASK_STATE_VERSION: int = 1
UNIT_NORMAL_TOLERANCE: float = 1e-06
VISUAL_AZIMUTHS: int = 16
VISUAL_OBS_DIM: int = 258
VISUAL_OBS_DIM_6D: int = 261
VISUAL_RAYS: int = 64
VISUAL_RINGS: int = 4
__version__: str = '0.1.0'
