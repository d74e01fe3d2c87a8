#include "hapticsim/dynamics/handle_dynamics.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "hapticsim/common/checks.hpp"
#include "hapticsim/common/format.hpp"

namespace hapticsim {
void HandleDynamicsParams::Validate() const {
  RequirePositive("mass_kg", mass_kg);
  // Zero damping would leave the top speed under a constant force unbounded (tunnelling).
  RequirePositive("damping_n_s_per_m", damping_n_s_per_m);
  RequirePositive("dt_s", dt_s);
  ValidateNested("contact", contact);
  ValidateNested("request", request);
  // Semi-implicit Euler on m·x'' = −K·x − B·x' is stable iff K·dt²/m + 2·B·dt/m < 4 (ω·dt < 2
  // without damping); in contact K = K_c and B = b_h + B_c.
  const double spring = contact.stiffness_n_per_m * dt_s * dt_s / mass_kg;
  const double damper = (damping_n_s_per_m + contact.damping_n_s_per_m) * dt_s / mass_kg;
  if (!(spring + 2.0 * damper < 4.0)) {
    throw std::invalid_argument(
        "contact.stiffness_n_per_m, contact.damping_n_s_per_m, damping_n_s_per_m, mass_kg, dt_s: the integrator "
        "is unstable in contact: K_c·dt²/m + 2·(b_h + B_c)·dt/m = " +
        Format(spring + 2.0 * damper) + ", must be < 4 (omega·dt = " + Format(std::sqrt(spring)) + ")");
  }
}

Eigen::Isometry3d HandleState::T_world_inner() const {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = position_m;
  return T;
}

HandleDynamics::HandleDynamics(const PipeScene& scene, const HandleDynamicsParams& params)
    : params_(params), query_(scene) {
  params_.Validate();
}

void HandleDynamics::Tick(HandleState& state, const Eigen::Isometry3d& T_world_outer,
                          const Eigen::Vector3d& applied_force_n, HandleTickOutput* out) const {
  // Validate everything before touching the state.
  RequireFinite("applied_force_n", applied_force_n);
  RequireFinite("state.position_m", state.position_m);
  RequireFinite("state.velocity_m_per_s", state.velocity_m_per_s);
  RequireRigid("T_world_outer", T_world_outer);

  // Contacts at the current position (start of the tick). Per-thread scratch: no allocation per tick.
  thread_local ContactResult contacts;
  const Eigen::Isometry3d T_world_inner = state.T_world_inner();
  query_.Query(T_world_outer, T_world_inner, params_.request, &contacts);

  // Eq. 1 in proxy mode about the detection normal of the deepest contact, with its depth.
  const Eigen::Vector3d normal =
      contacts.in_collision ? contacts.closest_normal_world : Eigen::Vector3d::UnitX().eval();
  // δ_mov on the motion the command and the momentum would produce this tick without the contact
  // force (see RenderImpedance): a pressed handle stays pressed, a command away releases at once.
  const Eigen::Vector3d free_accel =
      (applied_force_n - params_.damping_n_s_per_m * state.velocity_m_per_s) / params_.mass_kg;
  const Eigen::Vector3d predicted_next =
      state.position_m + (state.velocity_m_per_s + free_accel * params_.dt_s) * params_.dt_s;
  const ImpedanceOutput imp = RenderImpedance(params_.contact, state.impedance, state.position_m, contacts.in_collision,
                                              normal, params_.dt_s, contacts.max_depth_m, &predicted_next);
  const Eigen::Vector3d contact_force = imp.force_n - params_.contact.gravity_compensation_n;

  // Semi-implicit Euler: m·a = F_cmd + F_contact − b·v; v ← v + a·dt; x ← x + v·dt.
  const Eigen::Vector3d accel =
      (applied_force_n + contact_force - params_.damping_n_s_per_m * state.velocity_m_per_s) / params_.mass_kg;
  state.velocity_m_per_s += accel * params_.dt_s;
  state.position_m += state.velocity_m_per_s * params_.dt_s;

  if (out != nullptr) {
    out->in_collision = contacts.in_collision;
    out->delta_mov = imp.delta_mov;
    out->pad_contact = contacts.pad_contact;
    out->depth_m = contacts.max_depth_m;
    if (contacts.in_collision) {
      out->contact_point_world_m = contacts.closest_point_world_m;
      out->detection_normal_world = contacts.closest_normal_world;
    } else {
      out->contact_point_world_m.setZero();
      out->detection_normal_world.setZero();
    }
    out->contact_force_n = contact_force;
  }
}

}  // namespace hapticsim
