#include "hapticsim/dynamics/haptic_step.hpp"

#include <chrono>
#include <stdexcept>

#include "hapticsim/common/checks.hpp"

namespace hapticsim {

void HapticStepParams::Validate() const {
  RequirePositive("dt_s", dt_s);
  contact.Validate();
  normal_estimator.Validate();
  contact_force.Validate();
  impedance.Validate();
}

HapticStep::HapticStep(const PipeScene& scene, const HapticStepParams& params)
    : params_(params), query_(scene), rays_(scene) {
  params_.Validate();
}

void HapticStep::Step(HapticStepState& state, const Eigen::Isometry3d& T_world_outer,
                      const Eigen::Isometry3d& T_world_inner, HapticStepOutput* out) const {
  if (out == nullptr) throw std::invalid_argument("out: must not be null");
  thread_local ContactResult contacts;
  query_.Query(T_world_outer, T_world_inner, params_.contact, &contacts);  // validates both poses

  HapticStepOutput o;
  const Eigen::Vector3d x = T_world_inner.translation();
  o.in_collision = contacts.in_collision;
  o.pad_contact = contacts.pad_contact;
  o.num_contacts = static_cast<int>(contacts.contacts.size());
  o.velocity_m_per_s =
      state.has_previous ? HandleVelocity(x, state.previous_position_m, params_.dt_s) : Eigen::Vector3d::Zero().eval();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitX();  // unused by the impedance without contact
  if (contacts.in_collision) {
    o.depth_m = contacts.max_depth_m;
    o.contact_point_world_m = contacts.closest_point_world_m;
    o.detection_normal_world = contacts.closest_normal_world;
    // Eq. 4-6: rays towards the surface, i.e. against FCL's outward normal.
    const NormalEstimate est = rays_.EstimateNormal(T_world_outer, contacts.closest_point_world_m,
                                                    -contacts.closest_normal_world, params_.normal_estimator);
    normal = est.normal;
    o.contact_normal_world = est.normal;
    o.normal_fallback = est.used_fallback;
  }

  const ImpedanceOutput imp = RenderImpedance(params_.impedance, state.impedance, x, contacts.in_collision, normal,
                                              params_.dt_s, contacts.max_depth_m);
  o.delta_mov = imp.delta_mov;
  o.rendered_force_n = imp.force_n;
  if (contacts.in_collision) {
    o.onset = !state.previous_in_collision;
    o.impulse_magnitude_n = PreCollisionImpulseMagnitude(params_.contact_force.mass_kg, o.velocity_m_per_s,
                                                         params_.dt_s);                                      // Eq. 3
    o.impulse_n = PreCollisionImpulse(o.impulse_magnitude_n, ImpulseDirection(o.velocity_m_per_s, normal));  // Eq. 7-8
    o.contact_force_n = o.onset ? o.impulse_n : (imp.force_n - params_.impedance.gravity_compensation_n).eval();
    const ContactForceSplit split = SplitContactForce(o.contact_force_n, normal);  // Eq. 9
    o.normal_force_n = split.normal_n;
    o.friction_force_n = split.friction_n;
  }
  state.has_previous = true;
  state.previous_position_m = x;
  state.previous_in_collision = contacts.in_collision;
  *out = o;
}

void HapticStep::Run(HapticStepState& state, const Eigen::Isometry3d& T_world_outer,
                     const std::vector<Eigen::Isometry3d>& T_world_inner, std::vector<HapticStepOutput>* out,
                     std::vector<std::int64_t>* step_ns) const {
  if (out == nullptr) throw std::invalid_argument("out: must not be null");
  out->resize(T_world_inner.size());
  if (step_ns != nullptr) step_ns->resize(T_world_inner.size());
  for (size_t i = 0; i < T_world_inner.size(); ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    Step(state, T_world_outer, T_world_inner[i], &(*out)[i]);
    const auto t1 = std::chrono::steady_clock::now();
    if (step_ns != nullptr) {
      (*step_ns)[i] = std::chrono::duration_cast<std::chrono::nanoseconds>(t1 - t0).count();
    }
  }
}

}  // namespace hapticsim
