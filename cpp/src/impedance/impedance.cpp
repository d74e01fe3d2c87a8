#include "hapticsim/impedance/impedance.hpp"

#include <stdexcept>
#include <string>

#include "hapticsim/common/checks.hpp"
#include "hapticsim/impedance/contact_force.hpp"

namespace hapticsim {
namespace {

void RequireIndicator(const std::string& field, int value) {
  if (value != 0 && value != 1) {
    throw std::invalid_argument(field + ": must be 0 or 1, got " + std::to_string(value));
  }
}

}  // namespace

void ImpedanceParams::Validate() const {
  RequirePositive("stiffness_n_per_m", stiffness_n_per_m);
  RequireNonNegative("damping_n_s_per_m", damping_n_s_per_m);
  RequireNonNegative("inertia_kg", inertia_kg);
  RequireFinite("gravity_compensation_n", gravity_compensation_n);
  RequireNonNegative("friction_coefficient", friction_coefficient);
  RequireNonNegative("tangential_motion_tolerance", tangential_motion_tolerance);
  if (tangential_motion_tolerance >= 1.0) {
    throw std::invalid_argument("tangential_motion_tolerance: must be < 1, got " +
                                std::to_string(tangential_motion_tolerance));
  }
  if (anchor_mode != AnchorMode::kLatched && anchor_mode != AnchorMode::kProxy) {
    throw std::invalid_argument("anchor_mode: must be kLatched (0) or kProxy (1), got " +
                                std::to_string(static_cast<int>(anchor_mode)));
  }
}

Eigen::Vector3d ProjectProxyAnchor(const Eigen::Vector3d& anchor_m, const Eigen::Vector3d& position_m,
                                   const Eigen::Vector3d& contact_normal, double penetration_depth_m,
                                   double friction_coefficient) {
  RequireFinite("anchor_m", anchor_m);
  RequireFinite("position_m", position_m);
  RequireUnitContactNormal("contact_normal", contact_normal);
  RequireNonNegative("penetration_depth_m", penetration_depth_m);
  RequireNonNegative("friction_coefficient", friction_coefficient);
  const Eigen::Vector3d d = position_m - anchor_m;
  Eigen::Vector3d tangential = d - d.dot(contact_normal) * contact_normal;
  const double limit = friction_coefficient * penetration_depth_m;
  const double length = tangential.norm();
  if (length > limit) tangential *= limit / length;  // slip: the anchor follows along the surface
  // x − x_0 = −depth·n + tangential, i.e. x_0 = x + depth·n − tangential.
  return position_m + penetration_depth_m * contact_normal - tangential;
}

int MotionIndicator(const Eigen::Vector3d& previous_position_m, const Eigen::Vector3d& position_m,
                    const Eigen::Vector3d& anchor_m, const Eigen::Vector3d& contact_normal, bool first_contact_frame,
                    double tangential_tolerance) {
  RequireNonNegative("tangential_tolerance", tangential_tolerance);
  RequireFinite("previous_position_m", previous_position_m);
  RequireFinite("position_m", position_m);
  RequireFinite("anchor_m", anchor_m);
  RequireUnitContactNormal("contact_normal", contact_normal);

  const Eigen::Vector3d motion = position_m - previous_position_m;
  const double motion_norm = motion.norm();
  if (motion_norm < kZeroDisplacementThresholdM) {
    return 1;  // no motion: argument 0, u(0) = 1
  }
  const Eigen::Vector3d offset = previous_position_m - anchor_m;
  const double offset_norm = offset.norm();
  const Eigen::Vector3d towards_collision = (first_contact_frame || offset_norm < kZeroDisplacementThresholdM)
                                                ? Eigen::Vector3d(-contact_normal)
                                                : Eigen::Vector3d(offset / offset_norm);
  const double s = (motion / motion_norm).dot(towards_collision);
  return s >= -tangential_tolerance ? 1 : 0;
}

Eigen::Vector3d ImpedanceForce(const ImpedanceParams& params, int delta_mov, int delta_coll,
                               const Eigen::Vector3d& displacement_m, const Eigen::Vector3d& displacement_rate_m_per_s,
                               const Eigen::Vector3d& displacement_accel_m_per_s2) {
  params.Validate();
  RequireIndicator("delta_mov", delta_mov);
  RequireIndicator("delta_coll", delta_coll);
  RequireFinite("displacement_m", displacement_m);
  RequireFinite("displacement_rate_m_per_s", displacement_rate_m_per_s);
  RequireFinite("displacement_accel_m_per_s2", displacement_accel_m_per_s2);

  const Eigen::Vector3d impedance = params.inertia_kg * displacement_accel_m_per_s2 +
                                    params.damping_n_s_per_m * displacement_rate_m_per_s +
                                    params.stiffness_n_per_m * displacement_m;
  const Eigen::Vector3d force =
      -static_cast<double>(delta_mov * delta_coll) * impedance + params.gravity_compensation_n;
  RequireFinite("impedance force (overflow)", force);
  return force;
}

ImpedanceOutput RenderImpedance(const ImpedanceParams& params, ImpedanceState& state, const Eigen::Vector3d& position_m,
                                bool in_collision, const Eigen::Vector3d& contact_normal, double dt_s,
                                double penetration_depth_m, const Eigen::Vector3d* predicted_next_position_m) {
  // Validate the inputs first; the state is committed at the end, so a throw leaves it untouched.
  params.Validate();
  RequireNonNegative("penetration_depth_m", penetration_depth_m);
  if (predicted_next_position_m != nullptr) RequireFinite("predicted_next_position_m", *predicted_next_position_m);
  RequireFinite("position_m", position_m);
  RequireFinite("contact_normal", contact_normal);
  if (in_collision) RequireUnitContactNormal("contact_normal", contact_normal);
  RequirePositive("dt_s", dt_s);

  // Without a previous frame, x^{t−1} = x^t (no motion).
  const Eigen::Vector3d previous_position = state.has_previous ? state.previous_position_m : position_m;

  ImpedanceOutput out;
  out.delta_coll = in_collision ? 1 : 0;
  // The next state is built in a copy and committed only after every computation succeeded.
  ImpedanceState next = state;

  if (!in_collision) {
    // Separation (or free motion): release the anchor, render g_c only.
    out.delta_mov = 0;
    out.force_n =
        ImpedanceForce(params, 0, 0, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
    next.in_contact = false;
    next.anchor_m.setZero();
    next.previous_displacement_m.setZero();
    next.previous_displacement_rate_m_per_s.setZero();
  } else {
    const bool onset = !state.in_contact;
    if (onset) {
      // Collision onset: latch x_0 = x^t; the previous displacement and its rate start at zero.
      next.in_contact = true;
      next.anchor_m = position_m;
      next.previous_displacement_m.setZero();
      next.previous_displacement_rate_m_per_s.setZero();
    }
    if (predicted_next_position_m == nullptr) {
      // δ_mov on the past motion against the previous frame's anchor (Eq. 2: x^{t-1}, x^t, x_0).
      out.delta_mov = MotionIndicator(previous_position, position_m, next.anchor_m, contact_normal, onset,
                                      params.tangential_motion_tolerance);
    }
    if (params.anchor_mode == AnchorMode::kProxy) {
      next.anchor_m = ProjectProxyAnchor(next.anchor_m, position_m, contact_normal, penetration_depth_m,
                                         params.friction_coefficient);
    }
    if (predicted_next_position_m != nullptr) {
      // δ_mov on the predicted motion x^t -> x^{t+1} against the current anchor (Eq. 10's form).
      out.delta_mov =
          MotionIndicator(position_m, *predicted_next_position_m, next.anchor_m, contact_normal,
                          onset && params.anchor_mode == AnchorMode::kLatched, params.tangential_motion_tolerance);
    }
    out.anchor_m = next.anchor_m;
    out.displacement_m = position_m - next.anchor_m;
    out.displacement_rate_m_per_s = (out.displacement_m - next.previous_displacement_m) / dt_s;
    out.displacement_accel_m_per_s2 = (out.displacement_rate_m_per_s - next.previous_displacement_rate_m_per_s) / dt_s;
    out.force_n = ImpedanceForce(params, out.delta_mov, out.delta_coll, out.displacement_m,
                                 out.displacement_rate_m_per_s, out.displacement_accel_m_per_s2);
    next.previous_displacement_m = out.displacement_m;
    next.previous_displacement_rate_m_per_s = out.displacement_rate_m_per_s;
  }

  // The previous position always advances.
  next.previous_position_m = position_m;
  next.has_previous = true;
  state = next;
  return out;
}

}  // namespace hapticsim
