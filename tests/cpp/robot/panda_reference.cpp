// Hand-written reference Panda (see panda_reference.hpp). Its DH table is a second, independent
// transcription of Franka's published one (the library's lives in cpp/src/robot/panda.cpp).
#include "robot/panda_reference.hpp"

#include <cmath>

namespace hapticsim::testing {
namespace {

constexpr double kHalfPi = 1.57079632679489661923;

// Modified DH rows (a_{i-1} m, d_i m, alpha_{i-1} rad); the last is the fixed flange.
constexpr double kDhRows[8][3] = {
    {0.0, 0.333, 0.0},          {0.0, 0.0, -kHalfPi}, {0.0, 0.316, kHalfPi}, {0.0825, 0.0, kHalfPi},
    {-0.0825, 0.384, -kHalfPi}, {0.0, 0.0, kHalfPi},  {0.088, 0.0, kHalfPi}, {0.0, 0.107, 0.0},
};

// T_{i-1,i} = RotX(alpha) TransX(a) RotZ(q) TransZ(d).
Eigen::Isometry3d DhTransform(const double (&row)[3], double q) {
  const double a = row[0], d = row[1];
  const double ca = std::cos(row[2]), sa = std::sin(row[2]);
  const double ct = std::cos(q), st = std::sin(q);
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  Eigen::Matrix3d r;
  r << ct, -st, 0.0, st * ca, ct * ca, -sa, st * sa, ct * sa, ca;
  t.linear() = r;
  t.translation() = Eigen::Vector3d(a, -sa * d, ca * d);
  return t;
}

}  // namespace

std::vector<Eigen::Isometry3d> ReferencePanda::LinkPoses(const Vector7d& q_rad) const {
  std::vector<Eigen::Isometry3d> out(PandaModel::kNumFrames);
  Eigen::Isometry3d t = params_.T_world_base;
  for (int i = 0; i < 8; ++i) {
    t = t * DhTransform(kDhRows[i], i < PandaModel::kDof ? q_rad[i] : 0.0);
    out[i] = t;
  }
  out[PandaModel::kHandleIndex] = out[PandaModel::kFlangeIndex] * params_.T_flange_handle;
  return out;
}

ReferencePanda::Matrix67d ReferencePanda::HandleJacobian(const Vector7d& q_rad) const {
  const std::vector<Eigen::Isometry3d> poses = LinkPoses(q_rad);
  const Eigen::Vector3d p = poses[PandaModel::kHandleIndex].translation();
  Matrix67d j;
  for (int i = 0; i < PandaModel::kDof; ++i) {
    const Eigen::Vector3d z = poses[i].linear().col(2);
    j.block<3, 1>(0, i) = z.cross(p - poses[i].translation());
    j.block<3, 1>(3, i) = z;
  }
  return j;
}

ReferencePanda::Vector7d ReferencePanda::GravityTorques(const Vector7d& q_rad,
                                                        const Eigen::Vector3d& gravity_world_m_per_s2) const {
  const std::vector<Eigen::Isometry3d> poses = LinkPoses(q_rad);
  const auto& inertials = PandaModel::LinkInertials();
  double subtree_mass = params_.payload_mass_kg;
  Eigen::Vector3d subtree_moment =
      params_.payload_mass_kg * (poses[PandaModel::kFlangeIndex] * params_.payload_com_flange_m);
  Vector7d tau;
  for (int i = PandaModel::kDof - 1; i >= 0; --i) {
    subtree_mass += inertials[i].mass_kg;
    subtree_moment += inertials[i].mass_kg * (poses[i] * inertials[i].com_link_m);
    // tau_i = dV/dq_i = -z_i . sum_k (p_k - o_i) x m_k g
    const Eigen::Vector3d r_moment = subtree_moment - subtree_mass * poses[i].translation();
    tau[i] = -poses[i].linear().col(2).dot(r_moment.cross(gravity_world_m_per_s2));
  }
  return tau;
}

}  // namespace hapticsim::testing
