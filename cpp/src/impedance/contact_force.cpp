#include "hapticsim/impedance/contact_force.hpp"

#include <cmath>
#include <stdexcept>

#include "hapticsim/common/checks.hpp"
#include "hapticsim/common/format.hpp"

namespace hapticsim {
void RequireUnitContactNormal(const std::string& name, const Eigen::Vector3d& normal) {
  RequireFinite(name, normal);
  const double norm = normal.norm();
  if (!(std::abs(norm - 1.0) <= kUnitNormalTolerance)) {
    throw std::invalid_argument(name + ": must be a unit vector (|norm - 1| <= 1e-6), got norm " + Format(norm));
  }
}

void ContactForceParams::Validate() const { RequirePositive("mass_kg", mass_kg); }

Eigen::Vector3d HandleVelocity(const Eigen::Vector3d& position_m, const Eigen::Vector3d& previous_position_m,
                               double dt_s) {
  RequireFinite("position_m", position_m);
  RequireFinite("previous_position_m", previous_position_m);
  RequirePositive("dt_s", dt_s);
  return (position_m - previous_position_m) / dt_s;
}

double PreCollisionImpulseMagnitude(double mass_kg, const Eigen::Vector3d& velocity_m_per_s, double dt_s) {
  RequirePositive("mass_kg", mass_kg);
  RequireFinite("velocity_m_per_s", velocity_m_per_s);
  RequirePositive("dt_s", dt_s);
  const double magnitude = mass_kg * velocity_m_per_s.norm() / dt_s;
  RequireFiniteScalar("pre-collision impulse magnitude (overflow)", magnitude);
  return magnitude;
}

Eigen::Vector3d ImpulseDirection(const Eigen::Vector3d& velocity_m_per_s, const Eigen::Vector3d& normal) {
  RequireFinite("velocity_m_per_s", velocity_m_per_s);
  RequireUnitContactNormal("normal", normal);
  const double speed = velocity_m_per_s.norm();
  if (!(speed > kZeroSpeedThresholdMPerS)) {
    return normal;  // v = 0: direction undefined, Eq. 3's magnitude is 0 (see header).
  }
  const Eigen::Vector3d v_hat = velocity_m_per_s / speed;
  return v_hat - 2.0 * v_hat.dot(normal) * normal;
}

Eigen::Vector3d PreCollisionImpulse(double magnitude_n, const Eigen::Vector3d& direction) {
  RequireNonNegative("magnitude_n", magnitude_n);
  RequireUnitContactNormal("direction", direction);
  return magnitude_n * direction;
}

Eigen::Vector3d PreCollisionImpulseFromMotion(const ContactForceParams& params, const Eigen::Vector3d& position_m,
                                              const Eigen::Vector3d& previous_position_m, const Eigen::Vector3d& normal,
                                              double dt_s) {
  params.Validate();
  const Eigen::Vector3d v = HandleVelocity(position_m, previous_position_m, dt_s);
  const double magnitude = PreCollisionImpulseMagnitude(params.mass_kg, v, dt_s);
  return PreCollisionImpulse(magnitude, ImpulseDirection(v, normal));
}

ContactForceSplit SplitContactForce(const Eigen::Vector3d& force_n, const Eigen::Vector3d& normal) {
  RequireFinite("force_n", force_n);
  RequireUnitContactNormal("normal", normal);
  ContactForceSplit split;
  split.normal_n = force_n.dot(normal) * normal;
  split.friction_n = force_n - split.normal_n;
  return split;
}

}  // namespace hapticsim
