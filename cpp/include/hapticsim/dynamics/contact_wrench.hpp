// The contact wrench on the 6-DOF inner pipe (issue 13 §2): one contact point per touching feature
// (collision/contact_features.hpp: tip rim on one wall, mouth rim on the pipe's surface on the
// other), each rendered with the impedance of Eq. 1 and Coulomb friction at that point
// (RenderImpedance with the proxy anchor, impedance.hpp, one ImpedanceState per point), summed into
// the net force and the net torque about the pipe's centre of mass.
//
// Per point, Eq. 1's position x is the pipe's material point at the contact: a new point starts at
// the feature's contact position; on later ticks x advances by the rigid motion of the material point
// that was at the contact on the previous tick (x ← x + T_world_I^t·p_I − c^{t−1}, p_I the previous
// contact point in frame I), so x − x_0 measures how far the pipe's surface moved along the wall
// while the contact lasted (stick, then slip on the Coulomb cone μ·K_c·depth) whatever the
// tessellation does to the reported contact position. The proxy anchor makes the normal part the
// penalty K_c·depth of that feature's penetration. The force acts at the feature's current contact
// position.
//
// δ_mov (Eq. 2) per point is evaluated, as in HandleDynamics, on the motion the tick would give the
// material point without that point's own contact force: the caller's contact-free predicted pose
// plus the kick of the OTHER points' forces of the previous tick (dt²·(F_o/m + (I⁻¹·τ_o) × r)). Its
// own force must stay out (the wall's spring pushing the pipe back out would read as "moving away"
// and chatter, HandleDynamics' comment); the others must be in: in two-point contact the grip alone
// may push the pipe away from one wall while the other contact holds it there, and a point judged
// on the grip alone would be released while 4 mm deep.
//
// Feature identity across ticks: a feature continues a point of the previous tick when that point's
// material position, moved with the pipe, lies within match_radius_m of it across the pipe's axis
// (the distance along the axis does not count) and their normals are within
// features.merge_angle_rad (deepest features first, each point used once); points without a
// feature are released (Eq. 1's δ_coll = 0 at that point), features without a point start a new one
// (its onset frame). Why not along the axis: a pipe lying flush on the wall is one line-contact
// feature whose reported point (the centroid of its deepest pairs) jumps between the middle and the
// ends of the line as the pipe rocks by a microradian; counted, each jump would release the point's
// stick spring and the pipe would creep under a push inside the friction cone
// (PipeBody6DofTest.FlushOnTheWallHoldsAnAxialPushInsideTheFrictionCone). Two features at one
// azimuth but different stations share their plank pairs (full-length planks), so are one feature.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>

#include "hapticsim/collision/contact_features.hpp"
#include "hapticsim/collision/contact_query.hpp"
#include "hapticsim/dynamics/handle_dynamics.hpp"
#include "hapticsim/impedance/impedance.hpp"

namespace hapticsim {

// The most contact points one step renders (ContactFeatureParams::max_features is capped to it).
inline constexpr int kMaxContactPoints = 8;

struct ContactWrenchParams {
  // Eq. 1 per point: the 3-DOF handle's wall (HandleContactDefaults: K_c = 200 kN/m, proxy anchor,
  // μ = 0.3, the 0.05 tangential band of δ_mov) with B_c = 600 N·s/m instead of 1000: each point of
  // the 10 kg pipe has an effective mass of about 2 kg (1/m + r_⊥²/I_a + r²/I_t at the tip), like the
  // 3-DOF handle, and three points at 1000 N·s/m would use most of the integrator's stability margin
  // (PipeBody6DofParams::Validate); 600 is about half of critical per point.
  ImpedanceParams impedance = [] {
    ImpedanceParams p = HandleContactDefaults();
    p.damping_n_s_per_m = 600.0;
    return p;
  }();
  ContactFeatureParams features = [] {
    ContactFeatureParams f;
    f.max_features = 3;  // tip, mouth edge and one more (a rim face): the stability bound counts them
    return f;
  }();
  double match_radius_m = 0.01;  // > 0, across the pipe's axis: far below the distance between two features

  // Throws std::invalid_argument naming the field and its value (features.max_features <= 8).
  void Validate() const;
};

struct ContactPointState {
  Eigen::Vector3d tracked_m = Eigen::Vector3d::Zero();      // Eq. 1's x: the tracked material point
  Eigen::Vector3d point_world_m = Eigen::Vector3d::Zero();  // contact position c^{t−1}
  Eigen::Vector3d point_inner_m = Eigen::Vector3d::Zero();  // the same in frame I
  Eigen::Vector3d normal_world = Eigen::Vector3d::UnitX();
  Eigen::Vector3d force_n = Eigen::Vector3d::Zero();  // the force it applied on the previous tick
  ImpedanceState impedance;
};

// Mutable per-pipe contact state: the active points of the previous tick.
struct ContactWrenchState {
  int count = 0;
  std::array<ContactPointState, kMaxContactPoints> points;

  void Reset() { count = 0; }
};

struct ContactPointForce {
  Eigen::Vector3d position_world_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal_world = Eigen::Vector3d::Zero();
  double depth_m = 0.0;
  bool onset = false;  // the point's first tick
  int delta_mov = 0;
  Eigen::Vector3d force_n = Eigen::Vector3d::Zero();         // on the pipe at position_world_m (Eq. 1 − g_c)
  Eigen::Vector3d normal_force_n = Eigen::Vector3d::Zero();  // its split (Eq. 9's projection)
  Eigen::Vector3d friction_force_n = Eigen::Vector3d::Zero();
  Eigen::Vector3d slip_velocity_m_per_s = Eigen::Vector3d::Zero();  // pipe surface along the wall
};

struct ContactWrenchOutput {
  bool in_collision = false;
  bool pad_contact = false;
  double max_depth_m = 0.0;
  int num_points = 0;
  std::array<ContactPointForce, kMaxContactPoints> points;  // deepest first, num_points used
  Eigen::Vector3d force_n = Eigen::Vector3d::Zero();        // Σ force_n
  Eigen::Vector3d torque_n_m = Eigen::Vector3d::Zero();     // Σ (c − com) × force_n, about the centre of mass
};

// The pipe's kinematics the wrench needs: its pose now and the pose the step would reach without
// contact forces (for δ_mov), its mass and world inverse inertia (for the other points' kick), its
// centre of mass, velocity and angular velocity (world).
struct PipeKinematics {
  Eigen::Isometry3d T_world_inner = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_world_inner_predicted = Eigen::Isometry3d::Identity();
  double mass_kg = 1.0;
  Eigen::Matrix3d inverse_inertia_world = Eigen::Matrix3d::Identity();  // about the centre of mass
  Eigen::Vector3d centre_of_mass_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity_m_per_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d angular_velocity_rad_per_s = Eigen::Vector3d::Zero();
};

// Immutable model (owns the contact query); Compute() is const and thread-safe for distinct states.
class ContactWrench {
 public:
  ContactWrench(const PipeScene& scene, const ContactWrenchParams& params = ContactWrenchParams());

  const ContactWrenchParams& params() const { return params_; }
  const ContactQuery& contact_query() const { return query_; }

  // One tick at the pipe's current pose: features, one Eq. 1 point each, the net wrench. Advances
  // `state` (the points' impedance states). dt_s > 0 is the tick. Throws std::invalid_argument on
  // a non-rigid pose or non-finite kinematics (state untouched).
  void Compute(ContactWrenchState& state, const Eigen::Isometry3d& T_world_outer, const PipeKinematics& pipe,
               double dt_s, ContactWrenchOutput* out) const;

 private:
  ContactWrenchParams params_;
  ContactQuery query_;
};

}  // namespace hapticsim
