// Reward of the pipe-insertion task (paper Sec. 4): the force-trend term of Eq. 11 plus the task
// term (+1 on success, −1/MaxStep for every step before it).
#pragma once

#include <Eigen/Core>

namespace hapticsim {

struct RewardParams {
  int max_steps = 10000;            // MaxStep: the episode length of the paper's training, >= 1
  double equal_tolerance_n = 1e-9;  // |‖F^t‖ − ‖F^{t−1}‖| <= this counts as "equal" (N), >= 0

  // Throws std::invalid_argument naming the first bad field and its value.
  void Validate() const;
};

// Eq. 11: force-trend reward from the normal and friction forces of Eq. 9 at t and t−1 (N):
//   +1/MaxStep  if ‖F_n^t‖ < ‖F_n^{t−1}‖ and ‖F_f^t‖ < ‖F_f^{t−1}‖  (both decrease),
//    0          if ‖F_n^t‖ = ‖F_n^{t−1}‖ and ‖F_f^t‖ = ‖F_f^{t−1}‖  (both equal),
//   −1/MaxStep  otherwise, as printed: this includes one norm equal and the other decreasing, and
//               any increase.
// Each norm is compared three-way with the tolerance ε = equal_tolerance_n: equal if |a − b| <= ε,
// decreasing if a < b − ε, increasing if a > b + ε. The paper's equality is exact (ε = 0 gives it);
// the default 1e-9 N only absorbs floating-point noise, e.g. free motion where every force is 0
// gives 0, and a decrease smaller than ε counts as equal, not as a decrease.
double ForceTrendReward(const RewardParams& params, const Eigen::Vector3d& normal_n, const Eigen::Vector3d& friction_n,
                        const Eigen::Vector3d& previous_normal_n, const Eigen::Vector3d& previous_friction_n);

// Task term of Sec. 4: +1 on the step the pipe reaches the target depth (success; no step penalty
// on that step), −1/MaxStep on every step before it.
double TaskProgressReward(const RewardParams& params, bool success);

// Per-step reward: ForceTrendReward (Eq. 11) + TaskProgressReward.
double StepReward(const RewardParams& params, const Eigen::Vector3d& normal_n, const Eigen::Vector3d& friction_n,
                  const Eigen::Vector3d& previous_normal_n, const Eigen::Vector3d& previous_friction_n, bool success);

}  // namespace hapticsim
