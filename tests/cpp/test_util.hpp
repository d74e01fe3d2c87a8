// Helpers shared by the GoogleTest files (test code only).
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <stdexcept>
#include <string>

namespace hapticsim::testing {

// A build with sanitizers (CMake's HAPTICSIM_SANITIZE defines HAPTICSIM_SANITIZER_BUILD for the tests).
#ifdef HAPTICSIM_SANITIZER_BUILD
inline constexpr bool kSanitizerBuild = true;
#else
inline constexpr bool kSanitizerBuild = false;
#endif

// The iteration count of a long loop (ticks, random poses): `full` normally, `sanitized` under
// sanitizers, where an iteration costs 10-50x more. Only for loops whose assertions stay the same and are
// still reached with `sanitized` iterations (the call's comment says why); the normal build runs `full`,
// as strict as before. Sanitizers look for memory and undefined-behaviour errors, which the first
// iterations of such a loop exercise as well as the rest.
constexpr int SoakCount(int full, int sanitized) { return kSanitizerBuild ? sanitized : full; }

// The minimum count that a loop of `n` of its `full` iterations must reach, given the full loop's `minimum`:
// `minimum` itself when n == full (the normal build); scaled to n under sanitizers, less 10 % for the
// larger spread of a smaller sample.
constexpr int ScaledMinimum(int minimum, int n, int full) {
  return n == full ? minimum : static_cast<int>(0.9 * minimum * n / full);
}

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
