#include "hapticsim/dynamics/contact_wrench.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "hapticsim/common/checks.hpp"
#include "hapticsim/impedance/contact_force.hpp"

namespace hapticsim {

void ContactWrenchParams::Validate() const {
  ValidateNested("impedance", impedance);
  ValidateNested("features", features);
  if (features.max_features > kMaxContactPoints) {
    throw std::invalid_argument("features.max_features: must be <= " + std::to_string(kMaxContactPoints) + ", got " +
                                std::to_string(features.max_features));
  }
  RequirePositive("match_radius_m", match_radius_m);
}

ContactWrench::ContactWrench(const PipeScene& scene, const ContactWrenchParams& params)
    : params_(params), query_(scene) {
  params_.Validate();
}

void ContactWrench::Compute(ContactWrenchState& state, const Eigen::Isometry3d& T_world_outer,
                            const PipeKinematics& pipe, double dt_s, ContactWrenchOutput* out) const {
  if (out == nullptr) throw std::invalid_argument("out: must not be null");
  RequirePositive("dt_s", dt_s);
  RequireRigid("pipe.T_world_inner_predicted", pipe.T_world_inner_predicted);
  RequirePositive("pipe.mass_kg", pipe.mass_kg);
  RequireFinite("pipe.inverse_inertia_world", pipe.inverse_inertia_world);
  RequireFinite("pipe.centre_of_mass_m", pipe.centre_of_mass_m);
  RequireFinite("pipe.velocity_m_per_s", pipe.velocity_m_per_s);
  RequireFinite("pipe.angular_velocity_rad_per_s", pipe.angular_velocity_rad_per_s);
  thread_local ContactFeatureResult features;
  QueryContactFeatures(query_, T_world_outer, pipe.T_world_inner, params_.features, &features);  // checks poses

  const Eigen::Isometry3d T_inner_world = pipe.T_world_inner.inverse(Eigen::Isometry);
  const double cos_match = std::cos(params_.features.merge_angle_rad);
  const Eigen::Vector3d axis = pipe.T_world_inner.linear().col(0);
  const int n = static_cast<int>(features.features.size());
  // Match features (deepest first) to the previous tick's points.
  std::array<bool, kMaxContactPoints> used{};
  std::array<int, kMaxContactPoints> from{};  // the previous point each feature continues, or -1
  ContactWrenchState next;
  next.count = n;
  // The previous tick's contact wrench about the current centre of mass (for the others' kick).
  Eigen::Vector3d prev_force = Eigen::Vector3d::Zero();
  Eigen::Vector3d prev_torque = Eigen::Vector3d::Zero();
  for (int k = 0; k < state.count; ++k) {
    const ContactPointState& p = state.points[static_cast<size_t>(k)];
    prev_force += p.force_n;
    prev_torque += (p.point_world_m - pipe.centre_of_mass_m).cross(p.force_n);
  }
  for (int i = 0; i < n; ++i) {
    const ContactFeature& f = features.features[static_cast<size_t>(i)];
    int best = -1;
    double best_d = params_.match_radius_m;
    for (int k = 0; k < state.count; ++k) {
      if (used[static_cast<size_t>(k)]) continue;
      const ContactPointState& p = state.points[static_cast<size_t>(k)];
      if (p.normal_world.dot(f.normal_world) < cos_match) continue;
      // Across the pipe's axis only (header: a line contact's point may jump along the line).
      Eigen::Vector3d gap = pipe.T_world_inner * p.point_inner_m - f.position_world_m;
      gap -= gap.dot(axis) * axis;
      const double d = gap.norm();
      if (d <= best_d) {
        best_d = d;
        best = k;
      }
    }
    ContactPointState& q = next.points[static_cast<size_t>(i)];
    from[static_cast<size_t>(i)] = best;
    if (best >= 0) {
      used[static_cast<size_t>(best)] = true;
      const ContactPointState& p = state.points[static_cast<size_t>(best)];
      q.impedance = p.impedance;
      q.tracked_m = p.tracked_m + (pipe.T_world_inner * p.point_inner_m - p.point_world_m);
    } else {
      q.impedance.Reset();
      q.tracked_m = f.position_world_m;
    }
    q.point_world_m = f.position_world_m;
    q.point_inner_m = T_inner_world * f.position_world_m;
    q.normal_world = f.normal_world;
  }

  ContactWrenchOutput o;
  o.in_collision = features.in_collision;
  o.pad_contact = features.pad_contact;
  o.num_points = n;
  for (int i = 0; i < n; ++i) {
    const ContactFeature& f = features.features[static_cast<size_t>(i)];
    ContactPointState& q = next.points[static_cast<size_t>(i)];
    ContactPointForce& c = o.points[static_cast<size_t>(i)];
    // δ_mov on the material point's motion under the step without its own contact force (header).
    Eigen::Vector3d other_force = prev_force;
    Eigen::Vector3d other_torque = prev_torque;
    const int k = from[static_cast<size_t>(i)];
    if (k >= 0) {
      const ContactPointState& p = state.points[static_cast<size_t>(k)];
      other_force -= p.force_n;
      other_torque -= (p.point_world_m - pipe.centre_of_mass_m).cross(p.force_n);
    }
    const Eigen::Vector3d r_com = f.position_world_m - pipe.centre_of_mass_m;
    const Eigen::Vector3d other_kick =
        (dt_s * dt_s) * (other_force / pipe.mass_kg + (pipe.inverse_inertia_world * other_torque).cross(r_com));
    const Eigen::Vector3d predicted =
        q.tracked_m + (pipe.T_world_inner_predicted * q.point_inner_m - f.position_world_m) + other_kick;
    c.onset = !q.impedance.in_contact;
    const ImpedanceOutput imp = RenderImpedance(params_.impedance, q.impedance, q.tracked_m, true, f.normal_world, dt_s,
                                                f.depth_m, &predicted);  // Eq. 1, 2
    c.position_world_m = f.position_world_m;
    c.normal_world = f.normal_world;
    c.depth_m = f.depth_m;
    c.delta_mov = imp.delta_mov;
    c.force_n = imp.force_n - params_.impedance.gravity_compensation_n;
    const ContactForceSplit split = SplitContactForce(c.force_n, f.normal_world);  // Eq. 9's projection
    c.normal_force_n = split.normal_n;
    c.friction_force_n = split.friction_n;
    q.force_n = c.force_n;
    const Eigen::Vector3d r = f.position_world_m - pipe.centre_of_mass_m;
    const Eigen::Vector3d v = pipe.velocity_m_per_s + pipe.angular_velocity_rad_per_s.cross(r);
    c.slip_velocity_m_per_s = v - v.dot(f.normal_world) * f.normal_world;
    o.force_n += c.force_n;
    o.torque_n_m += r.cross(c.force_n);
    o.max_depth_m = std::max(o.max_depth_m, f.depth_m);
  }
  state = next;
  *out = o;
}

}  // namespace hapticsim
