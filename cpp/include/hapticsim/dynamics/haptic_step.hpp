// One full contact-force step of the haptic loop (paper Sec. 3.3-3.4): contact detection (FCL,
// Sec. 3.4.1), the closest contact's surface normal by ray casting (Bullet, Eq. 4-6), the handle
// velocity and pre-collision impulse (Eq. 3, 7, 8), the impedance resistance gated by δ_coll and
// δ_mov (Eq. 1, 2) and the normal/friction split of the contact force (Eq. 9).
//
// The handle carries the inner pipe rigidly, so x^t is taken as the origin of the inner pipe's
// frame I (its tip centre) in the world; under the task's pure translations every point of the
// pipe, the handle included, moves by the same vector.
//
// Contact force F_on of Eq. 9. The paper splits a collision into a pre-collision frame (t-1 to t),
// where the contact force is the one-frame impulse of Eq. 8, and on-collision frames (t to t+1),
// where "the contact force equals the external force on the inner pipe". We use exactly that
// split: on the frame δ_coll turns on, F_on = Eq. 8's impulse; on every later frame of the same
// contact, F_on = the impedance resistance of Eq. 1 (without g_c), the external force the rendered
// wall applies to the pipe. A steady press therefore reads as a steady normal force and a drag
// along the wall as friction, where Eq. 8 alone would read zero whenever the pipe stands still.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <vector>

#include "hapticsim/collision/contact_query.hpp"
#include "hapticsim/collision/ray_caster.hpp"
#include "hapticsim/geometry/pipe.hpp"
#include "hapticsim/impedance/contact_force.hpp"
#include "hapticsim/impedance/impedance.hpp"

namespace hapticsim {

// The haptic loop renders Eq. 1 with the proxy anchor (AnchorMode::kProxy, μ = 0.3) and a 0.05
// tangential-motion band in δ_mov by default so
// that sliding along a wall feels Coulomb friction instead of a spring stretched from the first
// touch; set impedance.anchor_mode = AnchorMode::kLatched for the paper's literal latch.
inline ImpedanceParams HapticImpedanceDefaults() {
  ImpedanceParams p;
  p.anchor_mode = AnchorMode::kProxy;
  p.tangential_motion_tolerance = 0.05;  // ~2.9 deg, ten times the ray-cast normal's error
  return p;
}

struct HapticStepParams {
  double dt_s = 0.001;  // haptic tick T^{t-1,t}: 1 kHz
  ContactRequest contact;
  NormalEstimatorParams normal_estimator;
  ContactForceParams contact_force;
  ImpedanceParams impedance = HapticImpedanceDefaults();

  void Validate() const;
};

struct HapticStepState {
  ImpedanceState impedance;
  bool has_previous = false;
  Eigen::Vector3d previous_position_m = Eigen::Vector3d::Zero();
  bool previous_in_collision = false;

  void Reset() { *this = HapticStepState(); }
};

struct HapticStepOutput {
  bool in_collision = false;  // δ_coll
  int delta_mov = 0;          // δ_mov (0 without contact)
  bool onset = false;         // δ_coll turned on at this frame (pre-collision frame)
  bool pad_contact = false;
  int num_contacts = 0;
  double depth_m = 0.0;                                              // deepest penetration
  Eigen::Vector3d contact_point_world_m = Eigen::Vector3d::Zero();   // pt_closest
  Eigen::Vector3d contact_normal_world = Eigen::Vector3d::Zero();    // Eq. 6 estimate (0 without contact)
  Eigen::Vector3d detection_normal_world = Eigen::Vector3d::Zero();  // FCL's (0 without contact)
  bool normal_fallback = false;  // fewer than 3 usable ray hits: FCL's normal was used
  Eigen::Vector3d velocity_m_per_s = Eigen::Vector3d::Zero();
  double impulse_magnitude_n = 0.0;                            // Eq. 3
  Eigen::Vector3d impulse_n = Eigen::Vector3d::Zero();         // Eq. 7-8
  Eigen::Vector3d contact_force_n = Eigen::Vector3d::Zero();   // F_on
  Eigen::Vector3d normal_force_n = Eigen::Vector3d::Zero();    // Eq. 9
  Eigen::Vector3d friction_force_n = Eigen::Vector3d::Zero();  // Eq. 9
  Eigen::Vector3d rendered_force_n = Eigen::Vector3d::Zero();  // Eq. 1, on the handle
};

// Immutable: owns the contact query and the ray caster built from the scene. Step() is const and
// thread-safe for distinct states/outputs.
class HapticStep {
 public:
  HapticStep(const PipeScene& scene, const HapticStepParams& params = HapticStepParams());

  const PipeScene& scene() const { return query_.scene(); }
  const HapticStepParams& params() const { return params_; }
  const ContactQuery& contact_query() const { return query_; }
  const RayCaster& ray_caster() const { return rays_; }

  void Step(HapticStepState& state, const Eigen::Isometry3d& T_world_outer, const Eigen::Isometry3d& T_world_inner,
            HapticStepOutput* out) const;

  // Runs Step over a trajectory of inner-pipe poses (one per tick) from `state`, filling one output
  // per pose and, if `step_ns` is given, the wall-clock nanoseconds each Step took.
  void Run(HapticStepState& state, const Eigen::Isometry3d& T_world_outer,
           const std::vector<Eigen::Isometry3d>& T_world_inner, std::vector<HapticStepOutput>* out,
           std::vector<std::int64_t>* step_ns = nullptr) const;

 private:
  HapticStepParams params_;
  ContactQuery query_;
  RayCaster rays_;
};

}  // namespace hapticsim
