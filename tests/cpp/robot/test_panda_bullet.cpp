// PandaModel (Bullet btMultiBody) against the hand-written reference chain (panda_reference.hpp)
// over random joint configurations: FK of every frame, the handle Jacobian, gravity torques, IK; one
// model shared by threads; copies. (The finite-difference check of the Jacobian is in test_panda.cpp.)
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <random>
#include <thread>
#include <vector>

#include "hapticsim/robot/dls_ik.hpp"
#include "hapticsim/robot/panda.hpp"
#include "robot/panda_reference.hpp"

namespace hapticsim {
namespace {

using Vector7d = PandaModel::Vector7d;
using testing::ReferencePanda;

Vector7d RandomQ(const PandaModel& model, std::mt19937_64* rng) {
  Vector7d q;
  for (int i = 0; i < 7; ++i) {
    q[i] = std::uniform_real_distribution<double>(model.lower_limits_rad()[i], model.upper_limits_rad()[i])(*rng);
  }
  return q;
}

double RotationDistance(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a * b.transpose()).angle();
}

// The default parameters and a tilted, offset base with a rotated handle and an off-axis payload.
std::vector<PandaParams> ParameterSets() {
  PandaParams moved;
  moved.T_world_base =
      Eigen::Translation3d(0.3, -0.2, 0.1) * Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized());
  moved.T_flange_handle = Eigen::Translation3d(0.01, 0.02, 0.15) * Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitX());
  moved.payload_mass_kg = 0.8;
  moved.payload_com_flange_m = Eigen::Vector3d(0.01, -0.02, 0.07);
  return {PandaParams(), moved};
}

TEST(PandaBullet, MatchesTheHandWrittenChain) {
  const Eigen::Vector3d gravities[2] = {Eigen::Vector3d(0, 0, -9.81), Eigen::Vector3d(1.0, -2.0, -9.0)};
  for (const PandaParams& params : ParameterSets()) {
    const PandaModel model(params);
    const ReferencePanda reference(params);
    std::mt19937_64 rng(41);
    double worst_pos = 0.0, worst_rot = 0.0, worst_jac = 0.0, worst_tau = 0.0;
    for (int trial = 0; trial < 500; ++trial) {
      const Vector7d q = RandomQ(model, &rng);
      const auto a = model.LinkPoses(q);
      const auto b = reference.LinkPoses(q);
      ASSERT_EQ(a.size(), b.size());
      for (size_t k = 0; k < a.size(); ++k) {
        worst_pos = std::max(worst_pos, (a[k].translation() - b[k].translation()).norm());
        worst_rot = std::max(worst_rot, RotationDistance(a[k].linear(), b[k].linear()));
      }
      worst_jac = std::max(worst_jac, (model.HandleJacobian(q) - reference.HandleJacobian(q)).cwiseAbs().maxCoeff());
      for (const Eigen::Vector3d& g : gravities) {
        worst_tau =
            std::max(worst_tau, (model.GravityTorques(q, g) - reference.GravityTorques(q, g)).cwiseAbs().maxCoeff());
      }
    }
    std::cout << "[ PandaBullet ] vs hand-written over 500 q: FK " << worst_pos << " m, " << worst_rot
              << " rad; Jacobian " << worst_jac << "; gravity " << worst_tau << " N m\n";
    EXPECT_LT(worst_pos, 1e-13);
    EXPECT_LT(worst_rot, 1e-13);
    EXPECT_LT(worst_jac, 1e-13);
    EXPECT_LT(worst_tau, 1e-12);
  }
}

TEST(PandaBullet, IkAgreesWithIkOnTheHandWrittenChain) {
  const PandaModel model;
  const ReferencePanda reference;
  std::mt19937_64 rng(47);
  int same_path = 0;
  for (int trial = 0; trial < 30; ++trial) {
    const Vector7d q_true = RandomQ(model, &rng);
    PandaModel::IkRequest req;
    req.target_position_world_m = model.HandlePose(q_true).translation();
    const PandaModel::IkResult a = model.SolveIk(req);
    const PandaModel::IkResult b = SolveDlsIk(
        req, model.lower_limits_rad(), model.upper_limits_rad(),
        [&](const Vector7d& q) { return reference.HandlePose(q); },
        [&](const Vector7d& q) { return reference.HandleJacobian(q); });
    EXPECT_EQ(a.success, b.success);
    if (a.iterations == b.iterations && a.restarts == b.restarts) {
      // Same path (kinematics equal to round-off): the same answer.
      ++same_path;
      EXPECT_LT((a.q_rad - b.q_rad).cwiseAbs().maxCoeff(), 1e-9);
    }
    if (a.success) {
      EXPECT_LE(a.position_error_m, req.tolerance_m);
    }
  }
  EXPECT_GE(same_path, 27);  // round-off may change the iteration count of a rare borderline run
}

TEST(PandaBullet, OneModelSharedByThreadsGivesTheSerialResults) {
  const PandaModel model;
  std::mt19937_64 rng(53);
  std::vector<Vector7d> qs;
  for (int i = 0; i < 64; ++i) qs.push_back(RandomQ(model, &rng));
  std::vector<Eigen::Isometry3d> poses;
  std::vector<PandaModel::Matrix67d> jacobians;
  std::vector<Vector7d> torques;
  for (const Vector7d& q : qs) {
    poses.push_back(model.HandlePose(q));
    jacobians.push_back(model.HandleJacobian(q));
    torques.push_back(model.GravityTorques(q));
  }
  std::vector<int> mismatches(4, 0);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      for (int rep = 0; rep < 50; ++rep) {
        for (size_t i = 0; i < qs.size(); ++i) {
          const size_t k = (i + 17 * t) % qs.size();
          if (!model.HandlePose(qs[k]).isApprox(poses[k], 0.0) || model.HandleJacobian(qs[k]) != jacobians[k] ||
              model.GravityTorques(qs[k]) != torques[k]) {
            ++mismatches[t];
          }
        }
      }
    });
  }
  for (std::thread& th : threads) th.join();
  for (int t = 0; t < 4; ++t) EXPECT_EQ(mismatches[t], 0) << "thread " << t;
}

TEST(PandaBullet, CopiesAreIndependentModels) {
  PandaParams params;
  params.T_flange_handle = Eigen::Isometry3d(Eigen::Translation3d(0.0, 0.0, 0.25));
  const PandaModel original(params);
  PandaModel copy(original);
  const Vector7d q = PandaModel::ReadyConfiguration();
  EXPECT_TRUE(copy.HandlePose(q).isApprox(original.HandlePose(q), 1e-15));
  copy = PandaModel();  // assignment rebuilds the body from the new parameters
  EXPECT_NEAR((original.HandlePose(q).translation() - copy.HandlePose(q).translation()).norm(), 0.15, 1e-12);
  EXPECT_TRUE(copy.HandlePose(q).isApprox(PandaModel().HandlePose(q), 1e-15));
}

}  // namespace
}  // namespace hapticsim
