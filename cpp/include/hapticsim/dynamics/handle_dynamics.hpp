// Handle dynamics shared by the learning environment and the simulated haptic device (paper
// Sec. 3.3): the robot handle carrying the inner pipe is a translating rigid body of apparent mass
// m_h with viscous damping b_h, driven by the commanded (operator or policy) Cartesian force plus
// the contact force of Eq. 1, integrated at the haptic rate (1 kHz by default):
//
//   m_h·a = F_cmd + F_contact(x) − b_h·v,   v ← v + a·dt,   x ← x + v·dt   (semi-implicit Euler)
//
// F_contact is Eq. 1 rendered with the proxy anchor (AnchorMode::kProxy, impedance.hpp): the
// normal part is the penalty K_c·depth of the measured penetration, the tangential part a stick
// spring bounded by a Coulomb cone (μ·|F_n|) whose anchor slips along the surface, both gated by
// δ_coll and δ_mov (moving away releases at once). The contact normal for the dynamics is the
// detection normal of the deepest contact (the collision geometry's face normal); the ray-cast
// estimate of Eq. 4-6 is only needed for observations (PipeInsertionTask), at the decision rate.
//
// δ_mov is evaluated on the motion the command and the momentum would produce this tick without the
// contact force (x^t -> x^{t+1}, Eq. 10's form; RenderImpedance's predicted_next_position_m). On the
// past motion (Eq. 2's x^{t-1} -> x^t) the wall's own spring pushing the pipe back out counts as
// "moving away", and a pressed pipe chatters between 0 and 2F every tick at the impact's peak depth;
// on the predicted motion a pressed pipe settles at F/K_c and a command away releases at once.
//
// Defaults and why: with b_h = 200 N·s/m the highest reachable speed under the maximum action
// force (50 N per axis, |F| <= 86.6 N) is 0.43 m/s, 0.43 mm per tick, far below the 5 mm thinnest
// wall, so nothing tunnels; K_c = 200 kN/m keeps a 50 N press at 0.25 mm and the maximum force at
// 0.43 mm penetration; B_c = 1000 N·s/m (about 0.8 of critical damping for m_h = 2 kg) keeps the
// impact overshoot small. ω·dt = sqrt(K_c/m_h)·dt = 0.32 is well inside semi-implicit Euler's
// stability limit of 2.
//
// Both limits are checked: HandleDynamicsParams::Validate refuses zero damping and an unstable
// integrator (K_c·dt²/m_h + 2·(b_h + B_c)·dt/m_h < 4, the damped form of ω·dt < 2), and
// PipeInsertionTask's constructor refuses an action scale whose top speed √3·max_action_force_n/b_h
// moves the handle a pipe wall's thickness or more in one tick (tunnelling).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "hapticsim/collision/contact_query.hpp"
#include "hapticsim/geometry/pipe.hpp"
#include "hapticsim/impedance/impedance.hpp"

namespace hapticsim {

inline ImpedanceParams HandleContactDefaults() {
  ImpedanceParams p;
  p.stiffness_n_per_m = 200000.0;
  p.damping_n_s_per_m = 1000.0;
  p.inertia_kg = 0.0;
  p.anchor_mode = AnchorMode::kProxy;
  p.friction_coefficient = 0.3;
  p.tangential_motion_tolerance = 0.05;
  return p;
}

inline ContactRequest HandleContactRequest() {
  ContactRequest r;
  r.max_contacts = 1;  // a translating pipe has one least push-out: the deepest contact
  return r;
}

struct HandleDynamicsParams {
  double mass_kg = 2.0;              // apparent mass m_h of handle + inner pipe, > 0
  double damping_n_s_per_m = 200.0;  // b_h, viscous damping to ground, > 0
  double dt_s = 0.001;               // haptic tick, > 0
  ImpedanceParams contact = HandleContactDefaults();
  ContactRequest request = HandleContactRequest();

  // Throws std::invalid_argument naming the field(s): the ranges above and the stability limit.
  void Validate() const;
};

// Mutable per-handle state. The inner pipe's frame I is a pure translation of the world frame to
// position_m (the tip centre); the handle holds it at its back end.
struct HandleState {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity_m_per_s = Eigen::Vector3d::Zero();
  ImpedanceState impedance;

  Eigen::Isometry3d T_world_inner() const;
};

struct HandleTickOutput {
  bool in_collision = false;  // δ_coll at the start of the tick
  int delta_mov = 0;
  bool pad_contact = false;
  double depth_m = 0.0;
  Eigen::Vector3d contact_point_world_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d detection_normal_world = Eigen::Vector3d::Zero();  // 0 without contact
  Eigen::Vector3d contact_force_n = Eigen::Vector3d::Zero();         // F_contact on the handle (Eq. 1 minus g_c)
};

// Immutable model; Tick() is const and thread-safe for distinct states.
class HandleDynamics {
 public:
  HandleDynamics(const PipeScene& scene, const HandleDynamicsParams& params = HandleDynamicsParams());

  const HandleDynamicsParams& params() const { return params_; }
  const ContactQuery& contact_query() const { return query_; }

  // One tick: contacts at the current position, F_contact, then the integration step. Throws
  // std::invalid_argument on a non-finite applied force or state (state untouched).
  void Tick(HandleState& state, const Eigen::Isometry3d& T_world_outer, const Eigen::Vector3d& applied_force_n,
            HandleTickOutput* out) const;

 private:
  HandleDynamicsParams params_;
  ContactQuery query_;
};

}  // namespace hapticsim
