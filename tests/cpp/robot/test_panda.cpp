// Franka Panda model: FK against the DH table worked by hand, the Jacobian against finite
// differences, IK over the task workspace, gravity torques against the gradient of the potential
// energy, and tau = J^T F against hand checks and the virtual-work identity.
#include <gtest/gtest.h>

#include "test_util.hpp"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>

#include "hapticsim/common/math.hpp"
#include "hapticsim/robot/panda.hpp"

namespace hapticsim {
namespace {

using Vector7d = PandaModel::Vector7d;
const double kNaN = std::numeric_limits<double>::quiet_NaN();

using hapticsim::testing::ExpectInvalid;

Vector7d RandomQ(const PandaModel& model, std::mt19937_64* rng, double margin = 0.0) {
  Vector7d q;
  for (int i = 0; i < 7; ++i) {
    std::uniform_real_distribution<double> u(model.lower_limits_rad()[i] + margin,
                                             model.upper_limits_rad()[i] - margin);
    q[i] = u(*rng);
  }
  return q;
}

Eigen::Matrix3d RotX(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).toRotationMatrix(); }
Eigen::Matrix3d RotY(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).toRotationMatrix(); }
Eigen::Matrix3d RotZ(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix(); }

Eigen::Vector3d LogRotation(const Eigen::Matrix3d& r) {
  const Eigen::AngleAxisd aa(r);
  return aa.angle() * aa.axis();
}

double RotationDistance(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return LogRotation(a * b.transpose()).norm();
}

// ----- limits and parameters ----------------------------------------------------------------------

TEST(PandaLimits, FrankaPublishedValues) {
  const PandaModel model;
  Vector7d lo, hi, vel;
  lo << -2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973;
  hi << 2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973;
  vel << 2.1750, 2.1750, 2.1750, 2.1750, 2.6100, 2.6100, 2.6100;
  EXPECT_EQ(model.lower_limits_rad(), lo);
  EXPECT_EQ(model.upper_limits_rad(), hi);
  EXPECT_EQ(model.velocity_limits_rad_per_s(), vel);
  EXPECT_TRUE(model.WithinLimits(PandaModel::ReadyConfiguration()));
  EXPECT_FALSE(model.WithinLimits(Vector7d::Zero()));  // joint 4's range excludes 0
}

TEST(PandaParams, DefaultsAndValidation) {
  const PandaParams p;
  EXPECT_NO_THROW(p.Validate());
  EXPECT_TRUE(p.T_flange_handle.translation().isApprox(Eigen::Vector3d(0, 0, 0.10)));
  EXPECT_TRUE(p.T_flange_handle.linear().isIdentity());
  EXPECT_TRUE(p.T_world_base.matrix().isIdentity());

  PandaParams bad = p;
  bad.T_flange_handle.linear()(0, 0) = 2.0;
  ExpectInvalid([&] { PandaModel m(bad); }, "T_flange_handle");
  bad = p;
  bad.T_world_base.translation().x() = kNaN;
  ExpectInvalid([&] { PandaModel m(bad); }, "T_world_base");
  bad = p;
  bad.payload_mass_kg = -1.0;
  ExpectInvalid([&] { PandaModel m(bad); }, "payload_mass_kg");
  bad = p;
  bad.payload_com_flange_m.y() = kNaN;
  ExpectInvalid([&] { PandaModel m(bad); }, "payload_com_flange_m");
}

TEST(PandaParams, InertialsShipPybulletUrdfValues) {
  const auto& in = PandaModel::LinkInertials();
  const double masses[7] = {2.7, 2.73, 2.04, 2.08, 3.0, 1.3, 0.2};
  for (int i = 0; i < 7; ++i) EXPECT_EQ(in[i].mass_kg, masses[i]) << "link " << i + 1;
  EXPECT_TRUE(in[0].com_link_m.isApprox(Eigen::Vector3d(0.0, -0.04, -0.05)));
  EXPECT_TRUE(in[4].com_link_m.isApprox(Eigen::Vector3d(0.0, 0.04, -0.12)));
  EXPECT_TRUE(in[6].inertia_com_kg_m2.isApprox(0.1 * Eigen::Matrix3d::Identity()));
}

// ----- forward kinematics -----------------------------------------------------------------------

TEST(PandaFk, ZeroConfigurationByHand) {
  const PandaModel model;
  const std::vector<Eigen::Isometry3d> poses = model.LinkPoses(Vector7d::Zero());  // FK accepts any finite q
  ASSERT_EQ(poses.size(), 9u);
  // Worked from the DH table with q = 0 (the arm straight up, offsets a = +-0.0825 and 0.088 along x).
  const Eigen::Vector3d expected_p[9] = {{0, 0, 0.333},      {0, 0, 0.333},     {0, 0, 0.649},
                                         {0.0825, 0, 0.649}, {0, 0, 1.033},     {0, 0, 1.033},
                                         {0.088, 0, 1.033},  {0.088, 0, 0.926}, {0.088, 0, 0.826}};
  const Eigen::Matrix3d expected_r[9] = {Eigen::Matrix3d::Identity(),
                                         RotX(-kPi / 2),
                                         Eigen::Matrix3d::Identity(),
                                         RotX(kPi / 2),
                                         Eigen::Matrix3d::Identity(),
                                         RotX(kPi / 2),
                                         RotX(kPi),
                                         RotX(kPi),
                                         RotX(kPi)};
  for (int i = 0; i < 9; ++i) {
    EXPECT_LT((poses[i].translation() - expected_p[i]).norm(), 1e-12) << "frame " << i;
    EXPECT_LT(RotationDistance(poses[i].linear(), expected_r[i]), 1e-12) << "frame " << i;
  }
}

// With q1 = q3 = q5 = 0 the arm is planar (x-z plane): joint 2 turns about +y, joints 4 and 6 about
// -y, so the links' pitch angles are q2, q2 - q4 and q2 - q4 - q6 (from the DH table by hand).
TEST(PandaFk, PlanarConfigurationsByHand) {
  const PandaModel model;
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    Vector7d q = RandomQ(model, &rng);
    q[0] = q[2] = q[4] = 0.0;
    if (trial == 0) q = PandaModel::ReadyConfiguration();
    const double t_upper = q[1], t_fore = q[1] - q[3], t_wrist = q[1] - q[3] - q[5];
    const Eigen::Vector3d elbow = Eigen::Vector3d(0, 0, 0.333) + RotY(t_upper) * Eigen::Vector3d(0.0825, 0, 0.316);
    const Eigen::Vector3d wrist = elbow + RotY(t_fore) * Eigen::Vector3d(-0.0825, 0, 0.384);
    const Eigen::Vector3d link7 = wrist + RotY(t_wrist) * Eigen::Vector3d(0.088, 0, 0);
    const Eigen::Matrix3d r_flange = RotY(t_wrist) * RotX(kPi) * RotZ(q[6]);
    const Eigen::Vector3d flange = link7 + r_flange.col(2) * 0.107;
    const Eigen::Vector3d handle = flange + r_flange.col(2) * 0.10;

    const std::vector<Eigen::Isometry3d> poses = model.LinkPoses(q);
    EXPECT_LT((poses[3].translation() - elbow).norm(), 1e-12);
    EXPECT_LT((poses[4].translation() - wrist).norm(), 1e-12);
    EXPECT_LT((poses[5].translation() - wrist).norm(), 1e-12);
    EXPECT_LT((poses[6].translation() - link7).norm(), 1e-12);
    EXPECT_LT((poses[7].translation() - flange).norm(), 1e-12);
    EXPECT_LT((poses[8].translation() - handle).norm(), 1e-12);
    EXPECT_LT(RotationDistance(poses[7].linear(), r_flange), 1e-12);
    EXPECT_LT(RotationDistance(poses[8].linear(), r_flange), 1e-12);
    EXPECT_TRUE(model.HandlePose(q).isApprox(poses[8], 1e-14));
    EXPECT_TRUE(model.FlangePose(q).isApprox(poses[7], 1e-14));
  }
  // Franka's ready pose: flange at (0.30689, 0, 0.59029), pointing straight down.
  const Eigen::Isometry3d flange = model.FlangePose(PandaModel::ReadyConfiguration());
  EXPECT_NEAR(flange.translation().x(), -0.2335 * std::sqrt(0.5) + 0.384 + 0.088, 1e-12);
  EXPECT_NEAR(flange.translation().x(), 0.30689, 1e-5);
  EXPECT_NEAR(flange.translation().y(), 0.0, 1e-12);
  EXPECT_NEAR(flange.translation().z(), 0.59029, 1e-5);
  EXPECT_NEAR(flange.linear().col(2).z(), -1.0, 1e-12);
}

TEST(PandaFk, BaseAndHandleTransforms) {
  PandaParams params;
  params.T_world_base =
      Eigen::Translation3d(0.3, -0.2, 0.1) * Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized());
  params.T_flange_handle = Eigen::Translation3d(0.01, 0.02, 0.15) * Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitX());
  const PandaModel moved(params);
  const PandaModel plain;
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 10; ++trial) {
    const Vector7d q = RandomQ(plain, &rng);
    const auto a = moved.LinkPoses(q);
    const auto b = plain.LinkPoses(q);
    for (int i = 0; i < 8; ++i) EXPECT_TRUE(a[i].isApprox(params.T_world_base * b[i], 1e-12)) << i;
    EXPECT_TRUE(a[8].isApprox(params.T_world_base * b[7] * params.T_flange_handle, 1e-12));
  }
}

TEST(PandaFk, RejectsNonFiniteQ) {
  const PandaModel model;
  Vector7d q = PandaModel::ReadyConfiguration();
  q[3] = kNaN;
  ExpectInvalid([&] { model.LinkPoses(q); }, "q_rad");
  ExpectInvalid([&] { model.HandlePose(q); }, "q_rad");
  Vector7d far = Vector7d::Constant(10.0);  // outside the limits but finite: FK accepts it
  EXPECT_NO_THROW(model.LinkPoses(far));
}

// ----- Jacobian -------------------------------------------------------------------------------------

// Central differences of the FK (truncation ~h^2, round-off ~eps/h), also with an off-centre,
// rotated handle on a tilted base.
TEST(PandaJacobian, MatchesCentralFiniteDifferences) {
  PandaParams params;
  params.T_world_base = Eigen::Translation3d(0.1, 0.2, 0.0) * Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ());
  PandaParams tilted;
  tilted.T_world_base =
      Eigen::Translation3d(0.3, -0.2, 0.1) * Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized());
  tilted.T_flange_handle = Eigen::Translation3d(0.01, 0.02, 0.15) * Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitX());
  for (const PandaModel& model : {PandaModel(), PandaModel(params), PandaModel(tilted)}) {
    std::mt19937_64 rng(3);
    const double h = 1e-5;
    double worst = 0.0;
    for (int trial = 0; trial < 100; ++trial) {
      const Vector7d q = RandomQ(model, &rng, /*margin=*/h);
      const PandaModel::Matrix67d j = model.HandleJacobian(q);
      for (int i = 0; i < 7; ++i) {
        Vector7d qp = q, qm = q;
        qp[i] += h;
        qm[i] -= h;
        const Eigen::Isometry3d tp = model.HandlePose(qp), tm = model.HandlePose(qm);
        const Eigen::Vector3d v = (tp.translation() - tm.translation()) / (2 * h);
        const Eigen::Vector3d w = LogRotation(tp.linear() * tm.linear().transpose()) / (2 * h);
        worst = std::max(worst, (v - j.block<3, 1>(0, i)).cwiseAbs().maxCoeff());
        worst = std::max(worst, (w - j.block<3, 1>(3, i)).cwiseAbs().maxCoeff());
      }
    }
    EXPECT_LT(worst, 1e-8);
  }
}

TEST(PandaJacobian, RejectsQOutsideLimits) {
  const PandaModel model;
  Vector7d q = PandaModel::ReadyConfiguration();
  q[5] = 4.0;
  ExpectInvalid([&] { model.HandleJacobian(q); }, "q_rad: joint 6");
  ExpectInvalid([&] { model.GravityTorques(q); }, "q_rad: joint 6");
  ExpectInvalid([&] { model.JointTorquesFromHandleWrench(q, Eigen::Vector3d::UnitX()); }, "q_rad: joint 6");
  q[5] = kNaN;
  ExpectInvalid([&] { model.HandleJacobian(q); }, "q_rad");
  // Exactly at a limit is inside.
  EXPECT_NO_THROW(model.HandleJacobian(model.upper_limits_rad()));
  EXPECT_NO_THROW(model.HandleJacobian(model.lower_limits_rad()));
}

// ----- inverse kinematics -----------------------------------------------------------------------------

bool InTaskBox(const Eigen::Vector3d& p) {
  return p.x() >= 0.3 && p.x() <= 0.7 && std::abs(p.y()) <= 0.3 && p.z() >= 0.2 && p.z() <= 0.7;
}

TEST(PandaIk, ReachesRandomTargetsAcrossTheTaskWorkspace) {
  const PandaModel model;
  std::mt19937_64 rng(2024);
  int targets = 0, successes = 0, max_iterations = 0, total_iterations = 0, restarts = 0;
  double worst_error = 0.0;
  while (targets < 200) {
    const Vector7d q_true = RandomQ(model, &rng);
    const Eigen::Vector3d target = model.HandlePose(q_true).translation();
    if (!InTaskBox(target)) continue;
    ++targets;
    PandaModel::IkRequest req;
    req.target_position_world_m = target;
    req.q_seed_rad = PandaModel::ReadyConfiguration();
    const PandaModel::IkResult res = model.SolveIk(req);
    EXPECT_TRUE(model.WithinLimits(res.q_rad));
    const double err = (model.HandlePose(res.q_rad).translation() - target).norm();
    EXPECT_NEAR(err, res.position_error_m, 1e-12);
    EXPECT_TRUE(res.success) << "target " << target.transpose() << " error " << err;
    EXPECT_LE(err, 1e-5);
    if (res.success) ++successes;
    restarts += res.restarts;
    worst_error = std::max(worst_error, err);
    max_iterations = std::max(max_iterations, res.iterations);
    total_iterations += res.iterations;
  }
  std::cout << "[ PandaIk  ] position IK: " << successes << "/" << targets << " succeeded, worst error " << worst_error
            << " m, iterations mean " << total_iterations / double(targets) << " max " << max_iterations
            << ", restarts " << restarts << "\n";
}

TEST(PandaIk, FullPoseTargets) {
  const PandaModel model;
  std::mt19937_64 rng(99);
  int targets = 0, successes = 0, max_iterations = 0;
  double worst_pos = 0.0, worst_rot = 0.0;
  while (targets < 100) {
    const Vector7d q_true = RandomQ(model, &rng);
    const Eigen::Isometry3d target = model.HandlePose(q_true);
    if (!InTaskBox(target.translation())) continue;
    ++targets;
    PandaModel::IkRequest req;
    req.target_position_world_m = target.translation();
    req.target_rotation_world = target.linear();
    req.constrain_orientation = true;
    // Seeded near the solution (as in tracking, where the previous tick's q seeds the next).
    Vector7d seed = q_true;
    for (int i = 0; i < 7; ++i) seed[i] += std::uniform_real_distribution<double>(-0.2, 0.2)(rng);
    req.q_seed_rad = seed;
    const PandaModel::IkResult res = model.SolveIk(req);
    EXPECT_TRUE(model.WithinLimits(res.q_rad));
    EXPECT_TRUE(res.success) << "target " << target.translation().transpose();
    const Eigen::Isometry3d reached = model.HandlePose(res.q_rad);
    const double pos = (reached.translation() - target.translation()).norm();
    const double rot = RotationDistance(reached.linear(), target.linear());
    EXPECT_LE(pos, 1e-5);
    EXPECT_LE(rot, 1e-5);
    if (res.success) ++successes;
    worst_pos = std::max(worst_pos, pos);
    worst_rot = std::max(worst_rot, rot);
    max_iterations = std::max(max_iterations, res.iterations);
  }
  std::cout << "[ PandaIk  ] pose IK: " << successes << "/" << targets << " succeeded, worst " << worst_pos << " m / "
            << worst_rot << " rad, max iterations " << max_iterations << "\n";
}

TEST(PandaIk, UnreachableTargetReportsFailureWithinLimits) {
  const PandaModel model;
  for (const Eigen::Vector3d& target :
       {Eigen::Vector3d(2.0, 0.0, 0.5), Eigen::Vector3d(0.0, -1.5, 1.2), Eigen::Vector3d(0.0, 0.0, -2.0)}) {
    PandaModel::IkRequest req;
    req.target_position_world_m = target;
    const PandaModel::IkResult res = model.SolveIk(req);
    EXPECT_FALSE(res.success);
    EXPECT_EQ(res.iterations, req.max_iterations);
    EXPECT_TRUE(model.WithinLimits(res.q_rad));
    EXPECT_GT(res.position_error_m, 0.5);
    EXPECT_NEAR((model.HandlePose(res.q_rad).translation() - target).norm(), res.position_error_m, 1e-12);
  }
}

TEST(PandaIk, SeedIsClampedAndRequestValidated) {
  const PandaModel model;
  PandaModel::IkRequest req;
  req.target_position_world_m = model.HandlePose(PandaModel::ReadyConfiguration()).translation();
  // Far outside: clamped (not rejected) to every joint's upper limit, where the elbow is stretched
  // against joint 4's limit: a local minimum, left by a restart from mid-range.
  req.q_seed_rad = Vector7d::Constant(5.0);
  const PandaModel::IkResult res = model.SolveIk(req);
  EXPECT_TRUE(res.success);
  EXPECT_GE(res.restarts, 1);
  EXPECT_TRUE(model.WithinLimits(res.q_rad));
  auto no_restart = req;
  no_restart.max_restarts = 0;
  const PandaModel::IkResult stuck = model.SolveIk(no_restart);
  EXPECT_FALSE(stuck.success);
  EXPECT_EQ(stuck.restarts, 0);
  EXPECT_TRUE(model.WithinLimits(stuck.q_rad));

  // Already at the target: zero iterations.
  req.q_seed_rad = PandaModel::ReadyConfiguration();
  EXPECT_EQ(model.SolveIk(req).iterations, 0);

  auto bad = req;
  bad.q_seed_rad[2] = kNaN;
  ExpectInvalid([&] { model.SolveIk(bad); }, "q_seed_rad");
  bad = req;
  bad.target_position_world_m.z() = kNaN;
  ExpectInvalid([&] { model.SolveIk(bad); }, "target_position_world_m");
  bad = req;
  bad.constrain_orientation = true;
  bad.target_rotation_world = 2.0 * Eigen::Matrix3d::Identity();
  ExpectInvalid([&] { model.SolveIk(bad); }, "target_rotation_world");
  bad = req;
  bad.tolerance_m = 0.0;
  ExpectInvalid([&] { model.SolveIk(bad); }, "tolerance_m");
  bad = req;
  bad.max_iterations = 0;
  ExpectInvalid([&] { model.SolveIk(bad); }, "max_iterations");
  bad = req;
  bad.damping = -1.0;
  ExpectInvalid([&] { model.SolveIk(bad); }, "damping");
  bad = req;
  bad.max_restarts = -1;
  ExpectInvalid([&] { model.SolveIk(bad); }, "max_restarts");
  bad = req;
  bad.nullspace_gain = 1.5;
  ExpectInvalid([&] { model.SolveIk(bad); }, "nullspace_gain");
}

// ----- gravity ----------------------------------------------------------------------------------------

double PotentialEnergy(const PandaModel& model, const Vector7d& q, const Eigen::Vector3d& g) {
  const auto poses = model.LinkPoses(q);
  const auto& in = PandaModel::LinkInertials();
  double v = 0.0;
  for (int i = 0; i < 7; ++i) v -= in[i].mass_kg * g.dot(poses[i] * in[i].com_link_m);
  v -= model.params().payload_mass_kg * g.dot(poses[7] * model.params().payload_com_flange_m);
  return v;
}

TEST(PandaGravity, MatchesGradientOfPotentialEnergy) {
  PandaParams tilted;
  tilted.T_world_base =
      Eigen::Translation3d(0.2, 0.0, 0.4) * Eigen::AngleAxisd(0.5, Eigen::Vector3d(1, -1, 0).normalized());
  tilted.payload_mass_kg = 0.8;
  tilted.payload_com_flange_m = Eigen::Vector3d(0.01, -0.02, 0.07);
  const Eigen::Vector3d gravities[2] = {Eigen::Vector3d(0, 0, -9.81), Eigen::Vector3d(1.0, -2.0, -9.0)};
  for (const PandaModel& model : {PandaModel(), PandaModel(tilted)}) {
    for (const Eigen::Vector3d& g : gravities) {
      std::mt19937_64 rng(5);
      const double h = 1e-6;
      double worst = 0.0;
      for (int trial = 0; trial < 50; ++trial) {
        const Vector7d q = RandomQ(model, &rng);
        const Vector7d tau = model.GravityTorques(q, g);
        for (int i = 0; i < 7; ++i) {
          Vector7d qp = q, qm = q;
          qp[i] += h;
          qm[i] -= h;
          const double dv = (PotentialEnergy(model, qp, g) - PotentialEnergy(model, qm, g)) / (2 * h);
          worst = std::max(worst, std::abs(dv - tau[i]));
        }
      }
      EXPECT_LT(worst, 1e-6);
    }
  }
}

TEST(PandaGravity, HandChecks) {
  const PandaModel model;
  const Vector7d q = PandaModel::ReadyConfiguration();
  // Joint 1's axis is vertical: gravity never loads it.
  EXPECT_NEAR(model.GravityTorques(q)[0], 0.0, 1e-12);
  // No gravity, no torque; linear in g.
  EXPECT_LT(model.GravityTorques(q, Eigen::Vector3d::Zero()).norm(), 1e-15);
  EXPECT_TRUE(model.GravityTorques(q, Eigen::Vector3d(0, 0, -19.62)).isApprox(2.0 * model.GravityTorques(q), 1e-12));
  // Joint 7 carries only link 7 (COM on its axis) at this pose: zero; a payload off its axis loads it.
  PandaParams p;
  p.payload_mass_kg = 1.0;
  p.payload_com_flange_m = Eigen::Vector3d(0.1, 0.0, 0.0);
  const PandaModel loaded(p);
  EXPECT_NEAR(model.GravityTorques(q)[6], 0.0, 1e-12);
  // Flange x axis at the ready pose, projected on the horizontal, sets the lever arm about the vertical joint-7 axis:
  // joint 7 is vertical (flange z down), so a horizontal lever under vertical gravity gives no torque about it.
  EXPECT_NEAR(loaded.GravityTorques(q)[6], 0.0, 1e-12);
  // Joint 6 (horizontal) sees m g times the payload's horizontal lever about it.
  const auto poses = loaded.LinkPoses(q);
  const Eigen::Vector3d r = poses[7] * p.payload_com_flange_m - poses[5].translation();
  const double expected6 = -poses[5].linear().col(2).dot(r.cross(Eigen::Vector3d(0, 0, -9.81)));
  EXPECT_NEAR(loaded.GravityTorques(q)[5] - model.GravityTorques(q)[5], expected6, 1e-12);
  ExpectInvalid([&] { model.GravityTorques(q, Eigen::Vector3d(0, kNaN, 0)); }, "gravity_world_m_per_s2");
}

// ----- tau = J^T F ------------------------------------------------------------------------------------

TEST(PandaWrench, HandChecks) {
  const PandaModel model;
  std::mt19937_64 rng(17);
  for (int trial = 0; trial < 20; ++trial) {
    const Vector7d q = RandomQ(model, &rng);
    const auto poses = model.LinkPoses(q);
    for (int i = 0; i < 7; ++i) {
      // A force along joint i's axis (through any point) has no moment about that axis.
      const Eigen::Vector3d axis = poses[i].linear().col(2);
      EXPECT_NEAR(model.JointTorquesFromHandleWrench(q, 25.0 * axis)[i], 0.0, 1e-12);
      // Nor has a force through the axis (along the lever from joint i's origin to the handle).
      const Eigen::Vector3d lever = poses[8].translation() - poses[i].translation();
      EXPECT_NEAR(model.JointTorquesFromHandleWrench(q, 10.0 * lever)[i], 0.0, 1e-12);
      // A pure torque about joint i's axis loads it one to one.
      EXPECT_NEAR(model.JointTorquesFromHandleWrench(q, Eigen::Vector3d::Zero(), 3.0 * axis)[i], 3.0, 1e-12);
    }
  }
  // q = 0 is outside joint 4's range, so use the ready pose: the handle hangs 0.30689 m in front of
  // the vertical joint-1 axis; a lateral force F_y there gives tau_1 = x_handle * F_y.
  const Vector7d q = PandaModel::ReadyConfiguration();
  const double x_handle = model.HandlePose(q).translation().x();
  EXPECT_NEAR(x_handle, 0.30689, 1e-5);
  EXPECT_NEAR(model.JointTorquesFromHandleWrench(q, Eigen::Vector3d(0, 10.0, 0))[0], 10.0 * x_handle, 1e-12);
  Vector7d qn = q;
  ExpectInvalid([&] { model.JointTorquesFromHandleWrench(qn, Eigen::Vector3d(kNaN, 0, 0)); }, "force_world_n");
  ExpectInvalid([&] { model.JointTorquesFromHandleWrench(qn, Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, kNaN)); },
                "torque_world_n_m");
}

TEST(PandaWrench, VirtualWorkIdentity) {
  const PandaModel model;
  std::mt19937_64 rng(23);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int trial = 0; trial < 100; ++trial) {
    const Vector7d q = RandomQ(model, &rng);
    Vector7d dq;
    for (int i = 0; i < 7; ++i) dq[i] = n(rng);
    const Eigen::Vector3d f(n(rng) * 20, n(rng) * 20, n(rng) * 20), m(n(rng), n(rng), n(rng));
    const Vector7d tau = model.JointTorquesFromHandleWrench(q, f, m);
    const Eigen::Matrix<double, 6, 1> twist = model.HandleJacobian(q) * dq;
    EXPECT_NEAR(tau.dot(dq), f.dot(twist.head<3>()) + m.dot(twist.tail<3>()), 1e-10);
  }
}

}  // namespace
}  // namespace hapticsim
