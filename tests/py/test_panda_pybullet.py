"""hapticsim.PandaModel against pybullet's franka_panda/panda.urdf, plus the Python bindings' API.

pybullet (test-only dependency, ``pybullet==3.2.7``) loads the URDF in DIRECT mode with a fixed base.
getLinkState(..., computeForwardKinematics=True) returns the link's centre-of-mass frame at indices
0/1 (linkWorldPosition/Orientation), the inertial offset in the link frame at 2/3, and the URDF link
frame at indices 4/5 (worldLinkFramePosition/Orientation). pybullet 3.2.7 reports indices 4/5 in
single precision (measured: up to 1.2e-7 m and 1.2e-6 rad over 2000 configurations, quaternion norms
off by 1e-7), while 0-3 are double precision. So the 1e-6 comparison uses the link frame rebuilt in
double from 0-3 (T_link = T_com * T_inertial^-1, agreeing to ~1e-11), and 4/5 are checked at their
single-precision resolution. pybullet's link index i is panda_link{i+1} for i = 0..6 and
panda_link8 (the flange) for i = 7; the hand and the two finger links follow.

The URDF carries the hand and fingers, which the paper replaces by the pipe handle: the gravity
comparison zeroes their masses in pybullet (changeDynamics before the first inverse-dynamics call,
which caches the model), and a second comparison keeps them and gives hapticsim the same mass as a
flange payload. Finger joints get q = 0 in both.
"""

from __future__ import annotations

import numpy as np
import pytest

import hapticsim
from hapticsim import _core

PandaModel = _core.PandaModel
PandaParams = _core.PandaParams
IkRequest = _core.IkRequest
IkResult = _core.IkResult

N_CONFIGS = 200
ARM_JOINTS = list(range(7))
HAND_LINKS = (8, 9, 10)  # panda_hand, panda_leftfinger, panda_rightfinger


def random_configurations(model: PandaModel, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.uniform(model.lower_limits_rad, model.upper_limits_rad, size=(n, 7))


def quat_to_matrix(q_xyzw) -> np.ndarray:
    x, y, z, w = q_xyzw
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def rotation_angle(r: np.ndarray) -> float:
    """Angle of the rotation matrix r (rad), accurate near 0."""
    skew = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    return float(np.arctan2(0.5 * np.linalg.norm(skew), 0.5 * (np.trace(r) - 1.0)))


class Bullet:
    def __init__(self, pybullet, pybullet_data, strip_hand: bool) -> None:
        self.p = pybullet
        self.client = pybullet.connect(pybullet.DIRECT)
        pybullet.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=self.client)
        pybullet.setGravity(0, 0, -9.81, physicsClientId=self.client)
        # URDF_USE_INERTIA_FROM_FILE: without it pybullet replaces the URDF's inertia tensors by ones
        # computed from the collision meshes (irrelevant to gravity torques; this keeps the file's).
        self.robot = pybullet.loadURDF(
            "franka_panda/panda.urdf",
            useFixedBase=True,
            flags=pybullet.URDF_USE_INERTIA_FROM_FILE,
            physicsClientId=self.client,
        )
        self.movable = [
            j
            for j in range(pybullet.getNumJoints(self.robot, physicsClientId=self.client))
            if pybullet.getJointInfo(self.robot, j, physicsClientId=self.client)[2] != pybullet.JOINT_FIXED
        ]
        if strip_hand:
            for link in HAND_LINKS:
                pybullet.changeDynamics(self.robot, link, mass=0.0, physicsClientId=self.client)

    def close(self) -> None:
        self.p.disconnect(physicsClientId=self.client)

    def set_q(self, q: np.ndarray) -> None:
        for j, v in zip(ARM_JOINTS, q, strict=True):
            self.p.resetJointState(self.robot, j, float(v), physicsClientId=self.client)

    def link_frames(self, link: int) -> tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]:
        """(URDF link frame rebuilt in double from the COM frame, pybullet's float32 link frame)."""
        s = self.p.getLinkState(self.robot, link, computeForwardKinematics=True, physicsClientId=self.client)
        r_com, r_inertial = quat_to_matrix(s[1]), quat_to_matrix(s[3])
        r_link = r_com @ r_inertial.T
        p_link = np.array(s[0]) - r_link @ np.array(s[2])
        return (p_link, r_link), (np.array(s[4]), quat_to_matrix(np.array(s[5]) / np.linalg.norm(s[5])))

    def jacobian(self, q: np.ndarray, link: int, local_position: np.ndarray) -> np.ndarray:
        """(6, 7) pybullet's Jacobian (rows linear; angular) of a point given in the link's COM frame."""
        full = list(map(float, q)) + [0.0] * (len(self.movable) - 7)
        zeros = [0.0] * len(self.movable)
        lin, ang = self.p.calculateJacobian(
            self.robot, link, list(map(float, local_position)), full, zeros, zeros, physicsClientId=self.client
        )
        return np.vstack([np.array(lin)[:, :7], np.array(ang)[:, :7]])

    def gravity_torques(self, q: np.ndarray) -> np.ndarray:
        full = list(map(float, q)) + [0.0] * (len(self.movable) - 7)
        zeros = [0.0] * len(self.movable)
        tau = self.p.calculateInverseDynamics(self.robot, full, zeros, zeros, physicsClientId=self.client)
        return np.array(tau[:7])


@pytest.fixture(scope="module")
def bullet_modules():
    pybullet = pytest.importorskip("pybullet")
    pybullet_data = pytest.importorskip("pybullet_data")
    return pybullet, pybullet_data


@pytest.fixture()
def bullet_arm(bullet_modules):
    b = Bullet(*bullet_modules, strip_hand=True)
    yield b
    b.close()


@pytest.fixture()
def bullet_full(bullet_modules):
    b = Bullet(*bullet_modules, strip_hand=False)
    yield b
    b.close()


# ----- pybullet comparisons ---------------------------------------------------------------------


def test_urdf_layout_matches_model(bullet_arm) -> None:
    p, robot, cid = bullet_arm.p, bullet_arm.robot, bullet_arm.client
    names = [p.getJointInfo(robot, j, physicsClientId=cid)[12].decode() for j in range(8)]
    assert names == [f"panda_link{i}" for i in range(1, 9)]
    assert len(bullet_arm.movable) == 9  # 7 arm joints + 2 finger joints
    model = PandaModel()
    # The model's (Franka-published) limits lie within the URDF's hard limits.
    for j in ARM_JOINTS:
        info = p.getJointInfo(robot, j, physicsClientId=cid)
        assert info[8] <= model.lower_limits_rad[j] and model.upper_limits_rad[j] <= info[9]
        assert model.velocity_limits_rad_per_s[j] == pytest.approx(info[11], abs=1e-12)
    # Masses and centres of mass as the URDF's (the COM frame is the link frame shifted, rpy = 0).
    for j, inertial in enumerate(PandaModel.link_inertials()):
        dyn = p.getDynamicsInfo(robot, j, physicsClientId=cid)
        assert inertial["mass_kg"] == pytest.approx(dyn[0], abs=1e-12)
        np.testing.assert_allclose(inertial["com_link_m"], dyn[3], atol=1e-12)
        np.testing.assert_allclose(np.diag(inertial["inertia_com_kg_m2"]), dyn[2], atol=1e-12)


def test_forward_kinematics_matches_pybullet(bullet_arm) -> None:
    model = PandaModel()
    worst_pos, worst_rot, worst_pos32, worst_rot32 = 0.0, 0.0, 0.0, 0.0
    for q in random_configurations(model, N_CONFIGS, seed=1):
        bullet_arm.set_q(q)
        poses = model.link_poses(q)
        assert poses.shape == (9, 4, 4)
        for link in range(8):  # panda_link1..7, panda_link8 (flange)
            (pos, rot), (pos32, rot32) = bullet_arm.link_frames(link)
            worst_pos = max(worst_pos, float(np.linalg.norm(poses[link, :3, 3] - pos)))
            worst_rot = max(worst_rot, rotation_angle(poses[link, :3, :3].T @ rot))
            worst_pos32 = max(worst_pos32, float(np.linalg.norm(poses[link, :3, 3] - pos32)))
            worst_rot32 = max(worst_rot32, rotation_angle(poses[link, :3, :3].T @ rot32))
        np.testing.assert_allclose(model.flange_pose(q), poses[7], atol=1e-15)
    print(
        f"FK vs pybullet over {N_CONFIGS} configurations: worst {worst_pos:.3g} m, {worst_rot:.3g} rad "
        f"(float32 link-frame fields: {worst_pos32:.3g} m, {worst_rot32:.3g} rad)"
    )
    assert worst_pos < 1e-6
    assert worst_rot < 1e-6
    assert worst_pos32 < 1e-6
    assert worst_rot32 < 1e-5


def test_handle_jacobian_matches_pybullet(bullet_arm) -> None:
    # panda_link8 (pybullet link 7) is massless with its inertial frame at the link frame, so the
    # handle point (0.10 m along flange z) is the same local position in pybullet's COM frame.
    s = bullet_arm.p.getLinkState(bullet_arm.robot, 7, physicsClientId=bullet_arm.client)
    np.testing.assert_allclose(s[2], [0.0, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(s[3], [0.0, 0.0, 0.0, 1.0], atol=1e-15)
    model = PandaModel()
    handle_local = model.params.T_flange_handle[:3, 3]
    worst = 0.0
    for q in random_configurations(model, N_CONFIGS, seed=4):
        bullet_arm.set_q(q)
        worst = max(worst, float(np.max(np.abs(model.handle_jacobian(q) - bullet_arm.jacobian(q, 7, handle_local)))))
    print(f"handle Jacobian vs pybullet over {N_CONFIGS} configurations: worst {worst:.3g}")
    assert worst < 1e-9


def test_gravity_torques_match_pybullet_inverse_dynamics(bullet_arm) -> None:
    model = PandaModel()
    worst = 0.0
    for q in random_configurations(model, N_CONFIGS, seed=2):
        bullet_arm.set_q(q)
        worst = max(worst, float(np.max(np.abs(model.gravity_torques(q) - bullet_arm.gravity_torques(q)))))
    print(f"gravity torques vs pybullet over {N_CONFIGS} configurations: worst {worst:.3g} N m")
    assert worst < 1e-6


def test_gravity_torques_with_the_hand_as_a_payload(bullet_full) -> None:
    # The URDF's hand (0.81 kg, COM 0.04 m along flange z) and fingers (0.1 kg each, COMs at
    # (0, +-0.01, 0.0584 + 0.02) m in the hand frame at zero opening) lumped into one point mass.
    masses = np.array([0.81, 0.1, 0.1])
    coms = np.array([[0.0, 0.0, 0.04], [0.0, 0.01, 0.0784], [0.0, -0.01, 0.0784]])
    # The hand frame is turned -45 deg about flange z.
    c, s = np.cos(-np.pi / 4), np.sin(-np.pi / 4)
    rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    com = rz @ (masses @ coms / masses.sum())
    model = PandaModel(PandaParams(payload_mass_kg=float(masses.sum()), payload_com_flange_m=com))
    worst = 0.0
    for q in random_configurations(model, 50, seed=3):
        bullet_full.set_q(q)
        worst = max(worst, float(np.max(np.abs(model.gravity_torques(q) - bullet_full.gravity_torques(q)))))
    assert worst < 1e-6


# ----- bindings ------------------------------------------------------------------------------------


def test_exported_from_package() -> None:
    assert hapticsim._core.PandaModel is PandaModel
    assert PandaModel.DOF == 7


def test_shapes_and_keywords() -> None:
    model = PandaModel(params=PandaParams())
    q = PandaModel.ready_configuration()
    assert q.shape == (7,)
    assert model.handle_pose(q_rad=q).shape == (4, 4)
    assert model.handle_jacobian(q_rad=q).shape == (6, 7)
    assert model.gravity_torques(q_rad=q, gravity_world_m_per_s2=[0.0, 0.0, -9.81]).shape == (7,)
    tau = model.joint_torques_from_handle_wrench(q_rad=q, force_world_n=[1.0, 2.0, 3.0], torque_world_n_m=[0, 0, 1])
    np.testing.assert_allclose(tau, model.handle_jacobian(q).T @ np.array([1.0, 2.0, 3.0, 0.0, 0.0, 1.0]), atol=1e-12)
    np.testing.assert_allclose(model.gravity_torques(q), model.gravity_torques(q, [0, 0, -9.81]), atol=0)
    params = PandaParams()
    np.testing.assert_allclose(params.T_flange_handle[:3, 3], [0.0, 0.0, 0.10])
    assert model.within_limits(q)
    assert not model.within_limits(np.zeros(7))
    np.testing.assert_allclose(model.clamp(np.full(7, 10.0)), model.upper_limits_rad)


def test_handle_offset_parameter() -> None:
    offset = np.eye(4)
    offset[:3, 3] = [0.0, 0.0, 0.25]
    model = PandaModel(PandaParams(T_flange_handle=offset))
    q = PandaModel.ready_configuration()
    np.testing.assert_allclose(model.handle_pose(q), model.flange_pose(q) @ offset, atol=1e-14)


def test_ik_through_the_bindings() -> None:
    model = PandaModel()
    q_true = np.array([0.3, 0.2, -0.4, -2.0, 0.3, 2.2, 0.5])
    target = model.handle_pose(q_true)[:3, 3]
    result = model.solve_ik(IkRequest(target_position_world_m=target))
    assert isinstance(result, IkResult)
    assert result.success
    assert result.q_rad.shape == (7,)
    assert np.linalg.norm(model.handle_pose(result.q_rad)[:3, 3] - target) < 1e-5
    pose = model.handle_pose(q_true)
    request = IkRequest(
        target_position_world_m=pose[:3, 3],
        target_rotation_world=pose[:3, :3],
        constrain_orientation=True,
        q_seed_rad=q_true + 0.1,
        max_iterations=300,
    )
    result = model.solve_ik(request)
    assert result.success and result.orientation_error_rad <= 1e-6
    far = model.solve_ik(IkRequest(target_position_world_m=[2.0, 0.0, 0.5]))
    assert not far.success
    assert model.within_limits(far.q_rad)
    assert "success=False" in repr(far)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda m: m.handle_pose(np.zeros(6)), r"q_rad: expected \(7,\), got \(6,\)"),
        (lambda m: m.link_poses(np.zeros((7, 1))), r"q_rad: expected \(7,\), got \(7, 1\)"),
        (lambda m: m.handle_jacobian(np.zeros(7)), "q_rad: joint 4"),  # outside joint 4's limits
        (lambda m: m.gravity_torques(np.full(7, np.nan)), "q_rad"),
        (lambda m: m.gravity_torques(PandaModel.ready_configuration(), [0, 0]), "gravity_world_m_per_s2"),
        (
            lambda m: m.joint_torques_from_handle_wrench(PandaModel.ready_configuration(), [1.0, 0.0]),
            r"force_world_n: expected \(3,\), got \(2,\)",
        ),
        (lambda m: m.solve_ik(IkRequest(target_position_world_m=[np.nan, 0, 0])), "target_position_world_m"),
        (lambda m: m.solve_ik(IkRequest(target_position_world_m=[0.5, 0, 0.5], tolerance_m=0)), "tolerance_m"),
        (lambda m: IkRequest(target_position_world_m=[0.5, 0, 0.5], q_seed_rad=np.zeros(6)), "q_seed_rad"),
        (lambda m: PandaParams(payload_mass_kg=-1.0), "payload_mass_kg"),
        (lambda m: PandaParams(T_world_base=2 * np.eye(4)), "T_world_base"),
        (lambda m: PandaParams(T_flange_handle=np.eye(3)), r"T_flange_handle: expected \(4, 4\), got \(3, 3\)"),
    ],
)
def test_argument_errors_raise_value_error(call, message) -> None:
    with pytest.raises(ValueError, match=message):
        call(PandaModel())
