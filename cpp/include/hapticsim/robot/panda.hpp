// Franka Emika Panda arm with the pipe handle of the paper (Sec. 3.3, Fig. 3) mounted in place of the
// end effector: forward kinematics of every link, the handle's 6x7 geometric Jacobian, damped
// least-squares inverse kinematics within the joint limits, gravity torques and tau = J^T F.
//
// Drake / Pinocchio style: PandaModel is immutable after construction (every method is const and
// thread-safe); the caller owns the joint state. SI units throughout (m, rad, kg, N, N·m).
//
// Backend: the arm is a Bullet Featherstone articulated body (btMultiBody, BulletDynamics) built
// from the DH table and the link inertials below; Bullet evaluates the forward kinematics of every
// link and the Jacobians (btMultiBody::fillConstraintJacobianMultiDof), and the gravity torques are
// the static inverse dynamics g(q) = -sum_k m_k J_com,k(q)^T g from Bullet's Jacobians at the
// links' centres of mass. Only the IK iteration (robot/dls_ik.hpp) is ours. The body holds the
// joint state Bullet works on, so calls on one model take an internal lock (concurrent callers of
// one model serialise; use one model per thread for parallel work). Debian 12's
// libbullet-extras-dev ships the BulletInverseDynamics libraries without their headers, so
// btInverseDynamics::MultiBodyTree cannot be compiled against; btMultiBody is Bullet's other
// articulated-body implementation and the one pybullet simulates with.
//
// Frames (the names of Franka's panda.urdf):
//   world -> T_world_base -> panda_link0 (base) -> panda_link1 .. panda_link7 (one per joint, z = the
//   joint axis) -> panda_link8 (the flange, 0.107 m along link7's z) -> T_flange_handle -> handle.
// The chain is Franka's published DH table (Craig's modified convention), which is the same
// transform chain as panda.urdf. The shipped constants and their sources are in panda.cpp.
//
// The handle: the paper removes the gripper and mounts a short rigid metal pipe through a custom
// adapter; the human holds the pipe. The handle point (the point whose position the haptic loop
// controls and where the rendered force is applied) is T_flange_handle from the flange; default 0.10 m
// along the flange z axis (the adapter's length to the middle of the grip, our estimate: the paper
// gives no dimension). Its orientation is the flange's by default.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <memory>
#include <vector>

namespace hapticsim {

struct PandaParams {
  // Handle point relative to the flange (panda_link8); rigid. Default: 0.10 m along flange z.
  Eigen::Isometry3d T_flange_handle = Eigen::Isometry3d(Eigen::Translation3d(0.0, 0.0, 0.10));
  // The robot base (panda_link0) in the world; rigid. Default: identity.
  Eigen::Isometry3d T_world_base = Eigen::Isometry3d::Identity();
  // Optional payload rigidly attached to the flange (handle pipe + adapter), counted in
  // GravityTorques as a point mass at its centre of mass (expressed in the flange frame). Default:
  // none (the arm alone, as Franka's controller with the payload configured separately). >= 0 kg.
  double payload_mass_kg = 0.0;
  Eigen::Vector3d payload_com_flange_m = Eigen::Vector3d::Zero();

  // Throws std::invalid_argument naming the first bad field and its value.
  void Validate() const;
};

// Inertial parameters of one link in its own link frame (URDF <inertial>).
struct PandaLinkInertial {
  double mass_kg;
  Eigen::Vector3d com_link_m;         // centre of mass in the link frame
  Eigen::Matrix3d inertia_com_kg_m2;  // inertia tensor about the centre of mass, link-frame axes
};

class PandaModel {
 public:
  static constexpr int kDof = 7;
  // LinkPoses order: panda_link1..panda_link7 (indices 0..6), the flange panda_link8 (7), handle (8).
  static constexpr int kNumFrames = 9;
  static constexpr int kFlangeIndex = 7;
  static constexpr int kHandleIndex = 8;
  using Vector7d = Eigen::Matrix<double, 7, 1>;
  using Matrix67d = Eigen::Matrix<double, 6, 7>;

  explicit PandaModel(const PandaParams& params = PandaParams());
  // A copy builds its own Bullet body from the same parameters.
  PandaModel(const PandaModel& other);
  PandaModel& operator=(const PandaModel& other);
  ~PandaModel();

  const PandaParams& params() const { return params_; }
  // Franka's published joint position limits (rad) and velocity limits (rad/s).
  const Vector7d& lower_limits_rad() const { return lower_; }
  const Vector7d& upper_limits_rad() const { return upper_; }
  const Vector7d& velocity_limits_rad_per_s() const { return velocity_; }
  // Mid-range of the position limits (the IK nullspace attractor).
  Vector7d mid_range_rad() const { return 0.5 * (lower_ + upper_); }
  // The "ready" configuration of Franka's examples: (0, -pi/4, 0, -3pi/4, 0, pi/2, pi/4).
  static Vector7d ReadyConfiguration();
  // Inertial parameters of panda_link1..panda_link7 (see panda.cpp for their source).
  static const std::array<PandaLinkInertial, kDof>& LinkInertials();

  // True when every q_i is within [lower_i, upper_i] (no slack).
  bool WithinLimits(const Vector7d& q_rad) const;
  // q clamped into the limits (non-finite entries are not repaired: check first).
  Vector7d Clamp(const Vector7d& q_rad) const;

  // Forward kinematics: world poses of panda_link1..7, panda_link8 (flange), the handle (size 9).
  // Any finite q is accepted (limits are not checked here).
  std::vector<Eigen::Isometry3d> LinkPoses(const Vector7d& q_rad) const;
  Eigen::Isometry3d FlangePose(const Vector7d& q_rad) const;
  Eigen::Isometry3d HandlePose(const Vector7d& q_rad) const;

  // 6x7 geometric Jacobian of the handle point, rows (linear v; angular w), world frame:
  // [v; w] = J(q) dq/dt. q must be within the limits (HandleJacobian, GravityTorques and
  // JointTorquesFromHandleWrench accept 1e-9 rad of round-off outside them; else invalid_argument
  // "q_rad: joint i = ... rad is outside its limits [lo, hi]").
  Matrix67d HandleJacobian(const Vector7d& q_rad) const;

  // Damped-least-squares inverse kinematics of the handle. By default a 3-D position task (the
  // handle's orientation free, the four redundant DoF pulled towards mid-range in the task's exact
  // nullspace); with constrain_orientation a 6-D pose task (one redundant DoF).
  //   dq = J^T (J J^T + damping^2 I)^-1 e + N k (q_mid - q),   step norm capped at 0.5 rad,
  // joints at a limit that the step pushes further are frozen (their Jacobian column removed) and
  // the step recomputed; the result is clamped into the limits every iteration, so the returned q
  // is never outside them. The seed is clamped into the limits (it must be finite).
  // The pull is off once the task error (m + rad) is below 1e-4, so the last iterations are plain
  // damped Gauss-Newton (quadratic convergence to the tolerance). A run that stalls (20 iterations
  // without a 1e-6 relative improvement) first drops the pull (it can cycle against a limit), then,
  // stalling again (a local minimum against the limits, e.g. the elbow stretched on joint 4's upper
  // limit), restarts from the mid-range configuration and then from the ready configuration (at
  // most max_restarts <= 2 restarts; 0 keeps the solution near the seed). Iterations are counted
  // over all runs. Measured: position targets in the task box from the ready seed converge in 4-8
  // iterations (test_panda.cpp); full poses seeded within 0.2 rad in <= ~60; full poses from the
  // ready seed in only ~94% of 500 random targets (development measurement; no global search).
  // success: position error <= tolerance_m (and orientation error <= tolerance_rad when
  // constrained) reached within max_iterations; otherwise the best iterate is returned with
  // success = false (e.g. an unreachable target).
  struct IkRequest {
    Eigen::Vector3d target_position_world_m = Eigen::Vector3d::Zero();
    Vector7d q_seed_rad = ReadyConfiguration();
    bool constrain_orientation = false;
    Eigen::Matrix3d target_rotation_world = Eigen::Matrix3d::Identity();  // used if constrained
    double tolerance_m = 1e-6;                                            // > 0
    double tolerance_rad = 1e-6;                                          // > 0, used if constrained
    int max_iterations = 200;                                             // > 0
    double damping = 1e-3;                                                // lambda of DLS (m), >= 0
    double nullspace_gain = 0.1;  // k of the mid-range pull per iteration, in [0, 1]
    int max_restarts = 2;         // restarts after a stall, in [0, 2] (larger values act as 2), >= 0

    // Throws std::invalid_argument naming the first bad field and its value (SolveIk calls it).
    void Validate() const;
  };
  struct IkResult {
    Vector7d q_rad = Vector7d::Zero();
    bool success = false;
    int iterations = 0;
    double position_error_m = 0.0;
    double orientation_error_rad = 0.0;  // 0 when the orientation is not constrained
    int restarts = 0;                    // restarts used (0: converged from the seed)
  };
  IkResult SolveIk(const IkRequest& request) const;

  // Joint torques (N·m) that hold the arm (and the payload) static against gravity:
  // g(q) = dV/dq with V = -sum_k m_k g . p_com_k, the torque the motors must apply (pybullet's
  // calculateInverseDynamics(q, 0, 0)). q must be within the limits; gravity finite.
  Vector7d GravityTorques(const Vector7d& q_rad,
                          const Eigen::Vector3d& gravity_world_m_per_s2 = Eigen::Vector3d(0.0, 0.0, -9.81)) const;

  // tau = J^T [F; M]: the joint torques that render the Cartesian force F (N, world) at the handle
  // point and the torque M (N·m, world) on the handle. q within the limits; F and M finite.
  Vector7d JointTorquesFromHandleWrench(const Vector7d& q_rad, const Eigen::Vector3d& force_world_n,
                                        const Eigen::Vector3d& torque_world_n_m = Eigen::Vector3d::Zero()) const;

 private:
  struct BulletArm;  // the btMultiBody, its scratch buffers and the lock (panda.cpp)

  void CheckQ(const char* name, const Vector7d& q_rad, bool check_limits) const;

  PandaParams params_;
  Vector7d lower_;
  Vector7d upper_;
  Vector7d velocity_;
  std::unique_ptr<BulletArm> arm_;
};

}  // namespace hapticsim
