// Hand-written reference model of the Panda: the DH chain in Eigen that PandaModel used before it
// was built on Bullet, kept (test and benchmark code only) as the independent cross-check of the
// Bullet model (test_panda_bullet.cpp) and the speed baseline (benchmarks/bench_robot.cpp).
// Same frames, data and contracts as PandaModel; no argument checks.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <vector>

#include "hapticsim/robot/panda.hpp"

namespace hapticsim::testing {

class ReferencePanda {
 public:
  using Vector7d = PandaModel::Vector7d;
  using Matrix67d = PandaModel::Matrix67d;

  explicit ReferencePanda(const PandaParams& params = PandaParams()) : params_(params) {}

  // World poses of panda_link1..7, the flange, the handle (PandaModel::LinkPoses's order).
  std::vector<Eigen::Isometry3d> LinkPoses(const Vector7d& q_rad) const;
  Eigen::Isometry3d HandlePose(const Vector7d& q_rad) const { return LinkPoses(q_rad)[PandaModel::kHandleIndex]; }
  // Geometric Jacobian of the handle point: column i = (z_i x (p - o_i); z_i).
  Matrix67d HandleJacobian(const Vector7d& q_rad) const;
  // g(q) = dV/dq by a backward pass over the subtree masses and first mass moments.
  Vector7d GravityTorques(const Vector7d& q_rad,
                          const Eigen::Vector3d& gravity_world_m_per_s2 = Eigen::Vector3d(0.0, 0.0, -9.81)) const;

 private:
  PandaParams params_;
};

}  // namespace hapticsim::testing
