// Helpers shared by the GoogleTest files (test code only).
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <stdexcept>
#include <string>

namespace hapticsim::testing {

// Runs `fn` and expects std::invalid_argument whose what() contains `field`.
template <typename Fn>
void ExpectInvalid(Fn fn, const std::string& field) {
  try {
    fn();
    ADD_FAILURE() << "expected std::invalid_argument mentioning " << field;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

// A pure translation to (x, y, z).
inline Eigen::Isometry3d Translation(double x, double y, double z) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(x, y, z);
  return T;
}

}  // namespace hapticsim::testing
