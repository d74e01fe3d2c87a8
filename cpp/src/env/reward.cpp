#include "hapticsim/env/reward.hpp"

#include <stdexcept>
#include <string>

#include "hapticsim/common/checks.hpp"

namespace hapticsim {
namespace {

enum class Trend { kDecrease, kEqual, kIncrease };

Trend Compare(double current, double previous, double tolerance) {
  if (current < previous - tolerance) return Trend::kDecrease;
  if (current > previous + tolerance) return Trend::kIncrease;
  return Trend::kEqual;
}

}  // namespace

void RewardParams::Validate() const {
  if (max_steps < 1) {
    throw std::invalid_argument("max_steps: must be >= 1, got " + std::to_string(max_steps));
  }
  RequireNonNegative("equal_tolerance_n", equal_tolerance_n);
}

double ForceTrendReward(const RewardParams& params, const Eigen::Vector3d& normal_n, const Eigen::Vector3d& friction_n,
                        const Eigen::Vector3d& previous_normal_n, const Eigen::Vector3d& previous_friction_n) {
  params.Validate();
  RequireFinite("normal_n", normal_n);
  RequireFinite("friction_n", friction_n);
  RequireFinite("previous_normal_n", previous_normal_n);
  RequireFinite("previous_friction_n", previous_friction_n);
  const double unit = 1.0 / static_cast<double>(params.max_steps);
  const Trend normal = Compare(normal_n.norm(), previous_normal_n.norm(), params.equal_tolerance_n);
  const Trend friction = Compare(friction_n.norm(), previous_friction_n.norm(), params.equal_tolerance_n);
  if (normal == Trend::kDecrease && friction == Trend::kDecrease) return unit;
  if (normal == Trend::kEqual && friction == Trend::kEqual) return 0.0;
  return -unit;
}

double TaskProgressReward(const RewardParams& params, bool success) {
  params.Validate();
  return success ? 1.0 : -1.0 / static_cast<double>(params.max_steps);
}

double StepReward(const RewardParams& params, const Eigen::Vector3d& normal_n, const Eigen::Vector3d& friction_n,
                  const Eigen::Vector3d& previous_normal_n, const Eigen::Vector3d& previous_friction_n, bool success) {
  return ForceTrendReward(params, normal_n, friction_n, previous_normal_n, previous_friction_n) +
         TaskProgressReward(params, success);
}

}  // namespace hapticsim
