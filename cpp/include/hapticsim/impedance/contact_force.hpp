// Contact-force model of the collision resolution (paper Sec. 3.4.2): the handle velocity, the
// pre-collision impulse (Eq. 3, 7, 8) and its split into normal and friction parts (Eq. 9).
//
// Sign convention (shared with the rest of the engine): the contact normal n is a unit vector
// pointing OUT of the outer pipe's surface towards the inner pipe, i.e. the direction the inner
// pipe must move to separate. Positions are the handle / inner-pipe position in metres, world
// frame. Every entry point rejects non-finite inputs, non-unit normals (|‖n‖ − 1| > 1e-6) and
// non-positive time steps with std::invalid_argument naming the argument and its value.
#pragma once

#include <Eigen/Core>

#include <string>

namespace hapticsim {

// Tolerance on ‖n‖ − 1 accepted for a contact normal.
inline constexpr double kUnitNormalTolerance = 1e-6;
// Speeds at or below this are treated as "no motion" by ImpulseDirection (m/s).
inline constexpr double kZeroSpeedThresholdMPerS = 1e-12;

// Throws std::invalid_argument unless `normal` is finite and unit length within
// kUnitNormalTolerance: "<name>: must be a unit vector (|‖n‖ − 1| <= 1e-6), got norm <value>".
void RequireUnitContactNormal(const std::string& name, const Eigen::Vector3d& normal);

struct ContactForceParams {
  // Pre-defined mass m of the inner pipe in the simulation (paper Eq. 3 gives no value). Default
  // 1 kg, the Unity Rigidbody default mass the paper's simulator starts from.
  double mass_kg = 1.0;

  // Throws std::invalid_argument naming the field: mass_kg must be finite and > 0.
  void Validate() const;
};

// Unnumbered equation of Sec. 3.4.2: handle velocity v^t = (x^t − x^{t−1}) / T^{t−1,t},
// a backward difference over the frame time T = dt_s > 0. Returns m/s.
Eigen::Vector3d HandleVelocity(const Eigen::Vector3d& position_m, const Eigen::Vector3d& previous_position_m,
                               double dt_s);

// Eq. 3: pre-collision impulse magnitude F_pre^t = m · |v^t| / T^{t−1,t} (N): the momentum m|v|
// removed within one frame. mass_kg > 0, dt_s > 0. Zero velocity gives 0 N.
double PreCollisionImpulseMagnitude(double mass_kg, const Eigen::Vector3d& velocity_m_per_s, double dt_s);

// Eq. 7: direction of the impulse. The printed n − 2(v·n)n is read as a typo for the reflection of
// the UNIT velocity about the contact normal, d = v̂ − 2(v̂·n)n (a unit vector: a pipe moving into
// the wall, v̂·n < 0, gets its normal component flipped, i.e. it is pushed back along +n, and keeps
// its tangential component). For ‖v‖ <= kZeroSpeedThresholdMPerS the direction is undefined and n is
// returned; Eq. 3's magnitude is 0 then, so the Eq. 8 force is 0 anyway. `normal` must be unit.
Eigen::Vector3d ImpulseDirection(const Eigen::Vector3d& velocity_m_per_s, const Eigen::Vector3d& normal);

// Eq. 8: impulse force vector F_pre^t = F_pre^t · d (N), with F_pre^t from Eq. 3 (must be >= 0) and
// d from Eq. 7 (must be unit length within kUnitNormalTolerance).
Eigen::Vector3d PreCollisionImpulse(double magnitude_n, const Eigen::Vector3d& direction);

// Eq. 3 + 7 + 8 chained for one frame: v from the two positions, |F| = m|v|/T, d = reflection of v̂
// about n, F = |F| d. Convenience for the environment; each step is the named function above.
Eigen::Vector3d PreCollisionImpulseFromMotion(const ContactForceParams& params, const Eigen::Vector3d& position_m,
                                              const Eigen::Vector3d& previous_position_m, const Eigen::Vector3d& normal,
                                              double dt_s);

// Eq. 9 result: the normal supporting force and the friction force, both in N, world frame.
struct ContactForceSplit {
  Eigen::Vector3d normal_n = Eigen::Vector3d::Zero();
  Eigen::Vector3d friction_n = Eigen::Vector3d::Zero();
};

// Eq. 9: split the on-collision contact force F_on (= Eq. 8's vector, paper Sec. 3.4.2) into the
// normal force F_normal = (F_on · n) n (the projection onto the normal: the printed
// "F_on * n" is a vector, so the product is read as the projection) and the friction
// F_friction = F_on − F_normal (the tangential remainder, orthogonal to n). `normal` must be unit.
ContactForceSplit SplitContactForce(const Eigen::Vector3d& force_n, const Eigen::Vector3d& normal);

}  // namespace hapticsim
