// Eq. 11 and the task reward against hand-worked numbers. max_steps = 100 → 1/MaxStep = 0.01.
#include <gtest/gtest.h>

#include "test_util.hpp"

#include <limits>
#include <stdexcept>
#include <string>

#include "hapticsim/env/reward.hpp"

namespace hapticsim {
namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();
const Eigen::Vector3d kZero = Eigen::Vector3d::Zero();

using hapticsim::testing::ExpectInvalid;

RewardParams Hundred() {
  RewardParams p;
  p.max_steps = 100;
  return p;
}

TEST(Reward, DefaultParams) {
  const RewardParams p;
  EXPECT_EQ(p.max_steps, 10000);
  EXPECT_DOUBLE_EQ(p.equal_tolerance_n, 1e-9);
  EXPECT_NO_THROW(p.Validate());
}

TEST(Reward, Eq11BothDecreasePositive) {
  // ‖F_n‖: 4 → 3, ‖F_f‖: 2 → 1: +1/100.
  EXPECT_DOUBLE_EQ(ForceTrendReward(Hundred(), {0, 0, 3}, {1, 0, 0}, {0, 0, 4}, {0, 2, 0}), 0.01);
  // ‖F_n‖: 5 → 0, ‖F_f‖: 13 → 12 (default max_steps 10000): +1e-4.
  EXPECT_DOUBLE_EQ(ForceTrendReward(RewardParams(), kZero, {0, 12, 0}, {3, 4, 0}, {5, 12, 0}), 1e-4);
}

TEST(Reward, Eq11BothEqualZero) {
  // Norms 5 = ‖(3, 4, 0)‖ = ‖(0, 0, 5)‖ and 0 = 0: equal norms, different vectors → 0.
  EXPECT_DOUBLE_EQ(ForceTrendReward(Hundred(), {3, 4, 0}, kZero, {0, 0, 5}, kZero), 0.0);
  // Free motion, every force 0 → 0.
  EXPECT_DOUBLE_EQ(ForceTrendReward(Hundred(), kZero, kZero, kZero, kZero), 0.0);
}

TEST(Reward, Eq11OneEqualOneDecreasingIsNegative) {
  // Normal equal (3 = 3), friction decreasing (2 → 1): neither "both decrease" nor "both equal".
  EXPECT_DOUBLE_EQ(ForceTrendReward(Hundred(), {0, 0, 3}, {1, 0, 0}, {0, 0, 3}, {2, 0, 0}), -0.01);
  // Normal decreasing (3 → 2), friction equal (0 = 0).
  EXPECT_DOUBLE_EQ(ForceTrendReward(Hundred(), {0, 0, 2}, kZero, {0, 0, 3}, kZero), -0.01);
}

TEST(Reward, Eq11IncreaseIsNegative) {
  // Normal decreasing, friction increasing (1 → 2).
  EXPECT_DOUBLE_EQ(ForceTrendReward(Hundred(), {0, 0, 2}, {2, 0, 0}, {0, 0, 3}, {1, 0, 0}), -0.01);
  // Both increasing (contact from free motion).
  EXPECT_DOUBLE_EQ(ForceTrendReward(Hundred(), {0, 0, 5}, {1, 0, 0}, kZero, kZero), -0.01);
}

TEST(Reward, Eq11ToleranceOnlyAbsorbsNoise) {
  RewardParams p = Hundred();  // tolerance 1e-9 N
  // Differences of 1e-12 N count as equal.
  EXPECT_DOUBLE_EQ(ForceTrendReward(p, {0, 0, 5}, {0, 1, 0}, {0, 0, 5 + 1e-12}, {0, 1 + 1e-12, 0}), 0.0);
  // Decreases of 1e-6 N are decreases.
  EXPECT_DOUBLE_EQ(ForceTrendReward(p, {0, 0, 5}, {0, 1, 0}, {0, 0, 5 + 1e-6}, {0, 1 + 1e-6, 0}), 0.01);
  // Exact comparison (tolerance 0, the paper's literal equality): 1e-12 decreases are decreases.
  p.equal_tolerance_n = 0.0;
  EXPECT_DOUBLE_EQ(ForceTrendReward(p, {0, 0, 5}, {0, 1, 0}, {0, 0, 5 + 1e-12}, {0, 1 + 1e-12, 0}), 0.01);
  // ... and one 1e-12 increase makes it −1/MaxStep.
  EXPECT_DOUBLE_EQ(ForceTrendReward(p, {0, 0, 5 + 1e-12}, {0, 1, 0}, {0, 0, 5}, {0, 1, 0}), -0.01);
}

TEST(Reward, TaskProgress) {
  EXPECT_DOUBLE_EQ(TaskProgressReward(Hundred(), true), 1.0);
  EXPECT_DOUBLE_EQ(TaskProgressReward(Hundred(), false), -0.01);
  EXPECT_DOUBLE_EQ(TaskProgressReward(RewardParams(), false), -1e-4);
}

TEST(Reward, StepRewardSumsBothTerms) {
  const RewardParams p = Hundred();
  // Both decrease, no success: +0.01 − 0.01 = 0.
  EXPECT_NEAR(StepReward(p, {0, 0, 3}, {1, 0, 0}, {0, 0, 4}, {0, 2, 0}, false), 0.0, 1e-15);
  // Both decrease on the success step: 0.01 + 1 = 1.01 (no step penalty on that step).
  EXPECT_DOUBLE_EQ(StepReward(p, {0, 0, 3}, {1, 0, 0}, {0, 0, 4}, {0, 2, 0}, true), 1.01);
  // Increase, no success: −0.01 − 0.01 = −0.02.
  EXPECT_DOUBLE_EQ(StepReward(p, {0, 0, 5}, kZero, kZero, kZero, false), -0.02);
  // Equal forces (free motion), success: 0 + 1 = 1.
  EXPECT_DOUBLE_EQ(StepReward(p, kZero, kZero, kZero, kZero, true), 1.0);
}

TEST(Reward, EpisodeOfFreeMotionThenSuccess) {
  // 30 free-motion steps (−0.01 each) then success (+1): 1 − 0.30 = 0.70.
  const RewardParams p = Hundred();
  double total = 0.0;
  for (int i = 0; i < 30; ++i) total += StepReward(p, kZero, kZero, kZero, kZero, false);
  total += StepReward(p, kZero, kZero, kZero, kZero, true);
  EXPECT_NEAR(total, 0.70, 1e-12);
}

TEST(Reward, ParamsValidateNamesField) {
  RewardParams p;
  p.max_steps = 0;
  ExpectInvalid([&] { p.Validate(); }, "max_steps");
  p.max_steps = -5;
  ExpectInvalid([&] { p.Validate(); }, "max_steps");
  ExpectInvalid([&] { TaskProgressReward(p, true); }, "max_steps");
  p = RewardParams();
  p.equal_tolerance_n = -1e-9;
  ExpectInvalid([&] { p.Validate(); }, "equal_tolerance_n");
  p.equal_tolerance_n = kNaN;
  ExpectInvalid([&] { ForceTrendReward(p, kZero, kZero, kZero, kZero); }, "equal_tolerance_n");
  p.max_steps = 1;
  p.equal_tolerance_n = 0.0;
  EXPECT_NO_THROW(p.Validate());
}

TEST(Reward, RejectsNonFiniteForces) {
  const RewardParams p;
  const Eigen::Vector3d bad(0, kNaN, 0);
  ExpectInvalid([&] { ForceTrendReward(p, bad, kZero, kZero, kZero); }, "normal_n");
  ExpectInvalid([&] { ForceTrendReward(p, kZero, bad, kZero, kZero); }, "friction_n");
  ExpectInvalid([&] { ForceTrendReward(p, kZero, kZero, bad, kZero); }, "previous_normal_n");
  ExpectInvalid([&] { StepReward(p, kZero, kZero, kZero, bad, true); }, "previous_friction_n");
}

}  // namespace
}  // namespace hapticsim
