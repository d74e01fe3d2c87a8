// Eq. 3, 7, 8, 9 and the velocity equation against hand-worked numbers (see the comments).
#include <gtest/gtest.h>

#include "test_util.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "hapticsim/impedance/contact_force.hpp"

namespace hapticsim {
namespace {

constexpr double kTol = 1e-12;
const double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();

void ExpectVec(const Eigen::Vector3d& actual, double x, double y, double z, double tol = kTol) {
  EXPECT_NEAR(actual.x(), x, tol);
  EXPECT_NEAR(actual.y(), y, tol);
  EXPECT_NEAR(actual.z(), z, tol);
}

using hapticsim::testing::ExpectInvalid;

// ----- velocity v^t = (x^t − x^{t−1}) / T ---------------------------------------------------------

TEST(ContactForce, VelocityIsBackwardDifference) {
  // (0.003 − 0.001, −0.004 − 0, 0.001 − 0.001) / 0.002 = (1, −2, 0) m/s
  ExpectVec(HandleVelocity({0.003, -0.004, 0.001}, {0.001, 0.0, 0.001}, 0.002), 1.0, -2.0, 0.0, 1e-9);
  // 0.5 m in 0.25 s along −z: −2 m/s
  ExpectVec(HandleVelocity({1.0, 1.0, -0.5}, {1.0, 1.0, 0.0}, 0.25), 0.0, 0.0, -2.0);
}

TEST(ContactForce, VelocityZeroWithoutMotion) {
  ExpectVec(HandleVelocity({0.2, 0.3, 0.4}, {0.2, 0.3, 0.4}, 0.01), 0.0, 0.0, 0.0);
}

TEST(ContactForce, VelocityRejectsBadInputs) {
  const Eigen::Vector3d p(0, 0, 0);
  ExpectInvalid([&] { HandleVelocity(p, p, 0.0); }, "dt_s");
  ExpectInvalid([&] { HandleVelocity(p, p, -0.01); }, "dt_s");
  ExpectInvalid([&] { HandleVelocity(p, p, kNaN); }, "dt_s");
  ExpectInvalid([&] { HandleVelocity({kNaN, 0, 0}, p, 0.01); }, "position_m");
  ExpectInvalid([&] { HandleVelocity(p, {0, kInf, 0}, 0.01); }, "previous_position_m");
}

// ----- Eq. 3 --------------------------------------------------------------------------------------

TEST(ContactForce, Eq3ImpulseMagnitude) {
  // m = 2 kg, |v| = |(3, 4, 0)| = 5 m/s, T = 0.01 s: 2·5/0.01 = 1000 N
  EXPECT_NEAR(PreCollisionImpulseMagnitude(2.0, {3.0, 4.0, 0.0}, 0.01), 1000.0, 1e-9);
  // m = 0.5 kg, |v| = 0.2 m/s, T = 0.02 s: 0.5·0.2/0.02 = 5 N
  EXPECT_NEAR(PreCollisionImpulseMagnitude(0.5, {0.0, 0.0, -0.2}, 0.02), 5.0, 1e-12);
}

TEST(ContactForce, Eq3ZeroVelocityGivesZero) {
  EXPECT_EQ(PreCollisionImpulseMagnitude(3.0, {0.0, 0.0, 0.0}, 0.001), 0.0);
}

TEST(ContactForce, Eq3RejectsBadInputs) {
  const Eigen::Vector3d v(1, 0, 0);
  ExpectInvalid([&] { PreCollisionImpulseMagnitude(0.0, v, 0.01); }, "mass_kg");
  ExpectInvalid([&] { PreCollisionImpulseMagnitude(-1.0, v, 0.01); }, "mass_kg");
  ExpectInvalid([&] { PreCollisionImpulseMagnitude(1.0, v, 0.0); }, "dt_s");
  ExpectInvalid([&] { PreCollisionImpulseMagnitude(1.0, {kNaN, 0, 0}, 0.01); }, "velocity_m_per_s");
  ExpectInvalid([&] { PreCollisionImpulseMagnitude(1.0, {0, 0, -kInf}, 0.01); }, "velocity_m_per_s");
}

// ----- Eq. 7 --------------------------------------------------------------------------------------

TEST(ContactForce, Eq7HeadOnIsReflectedAlongNormal) {
  // n = +z, v = (0, 0, −2): v̂ = (0, 0, −1), v̂·n = −1, d = v̂ + 2n = (0, 0, 1)
  ExpectVec(ImpulseDirection({0.0, 0.0, -2.0}, {0.0, 0.0, 1.0}), 0.0, 0.0, 1.0);
}

TEST(ContactForce, Eq7ObliqueReflectionKeepsTangentialPart) {
  // v = (3, 0, −4): v̂ = (0.6, 0, −0.8), v̂·n = −0.8, d = v̂ + 1.6 n = (0.6, 0, 0.8)
  const Eigen::Vector3d d = ImpulseDirection({3.0, 0.0, -4.0}, {0.0, 0.0, 1.0});
  ExpectVec(d, 0.6, 0.0, 0.8);
  EXPECT_NEAR(d.norm(), 1.0, 1e-12);
  // n = (0.6, 0.8, 0), v = (−1, 0, 0): v̂·n = −0.6, d = (−1, 0, 0) + 1.2 (0.6, 0.8, 0) = (−0.28, 0.96, 0)
  const Eigen::Vector3d d2 = ImpulseDirection({-1.0, 0.0, 0.0}, {0.6, 0.8, 0.0});
  ExpectVec(d2, -0.28, 0.96, 0.0);
}

TEST(ContactForce, Eq7TangentialMotionUnchanged) {
  // v ⊥ n: v̂·n = 0, d = v̂ = (0, 1, 0)
  ExpectVec(ImpulseDirection({0.0, 5.0, 0.0}, {0.0, 0.0, 1.0}), 0.0, 1.0, 0.0);
}

TEST(ContactForce, Eq7MovingAwayIsReflectedIntoSurface) {
  // v = +n: v̂·n = 1, d = n − 2n = −n (the literal reflection; Eq. 2's δ_mov handles moving away)
  ExpectVec(ImpulseDirection({0.0, 0.0, 0.3}, {0.0, 0.0, 1.0}), 0.0, 0.0, -1.0);
}

TEST(ContactForce, Eq7ZeroVelocityReturnsNormal) {
  ExpectVec(ImpulseDirection({0.0, 0.0, 0.0}, {0.6, 0.8, 0.0}), 0.6, 0.8, 0.0);
}

TEST(ContactForce, Eq7RejectsBadNormalAndVelocity) {
  ExpectInvalid([] { ImpulseDirection({1, 0, 0}, {0, 0, 2}); }, "normal");
  ExpectInvalid([] { ImpulseDirection({1, 0, 0}, {0, 0, 0}); }, "normal");
  ExpectInvalid([] { ImpulseDirection({1, 0, 0}, {0, 0, 1.0 + 2e-6}); }, "normal");
  ExpectInvalid([] { ImpulseDirection({1, 0, 0}, {0, kNaN, 1}); }, "normal");
  ExpectInvalid([] { ImpulseDirection({kInf, 0, 0}, {0, 0, 1}); }, "velocity_m_per_s");
  // Within the 1e-6 tolerance: accepted.
  EXPECT_NO_THROW(ImpulseDirection({1, 0, 0}, {0, 0, 1.0 + 5e-7}));
}

// ----- Eq. 8 --------------------------------------------------------------------------------------

TEST(ContactForce, Eq8ScalesDirection) {
  // 1000 N · (0.6, 0, 0.8) = (600, 0, 800) N
  ExpectVec(PreCollisionImpulse(1000.0, {0.6, 0.0, 0.8}), 600.0, 0.0, 800.0, 1e-9);
  // 5 N · (0, −1, 0)
  ExpectVec(PreCollisionImpulse(5.0, {0.0, -1.0, 0.0}), 0.0, -5.0, 0.0);
  // zero magnitude (v = 0): zero force
  ExpectVec(PreCollisionImpulse(0.0, {0.0, 0.0, 1.0}), 0.0, 0.0, 0.0);
}

TEST(ContactForce, Eq8RejectsBadInputs) {
  ExpectInvalid([] { PreCollisionImpulse(-1.0, {0, 0, 1}); }, "magnitude_n");
  ExpectInvalid([] { PreCollisionImpulse(kNaN, {0, 0, 1}); }, "magnitude_n");
  ExpectInvalid([] { PreCollisionImpulse(1.0, {0, 0, 0.5}); }, "direction");
}

TEST(ContactForce, Eq3To8ChainedFromMotion) {
  // m = 2 kg, x^{t−1} = (0, 0, 0.01), x^t = (0.003, 0, 0.006), T = 1 ms: v = (3, 0, −4) m/s, |v| = 5,
  // |F| = 2·5/0.001 = 10000 N, d = (0.6, 0, 0.8) (see Eq7Oblique), F = (6000, 0, 8000) N.
  ContactForceParams params;
  params.mass_kg = 2.0;
  ExpectVec(PreCollisionImpulseFromMotion(params, {0.003, 0.0, 0.006}, {0.0, 0.0, 0.01}, {0.0, 0.0, 1.0}, 0.001),
            6000.0, 0.0, 8000.0, 1e-6);
  // No motion: zero force (direction falls back to n, magnitude 0).
  ExpectVec(PreCollisionImpulseFromMotion(params, {0.1, 0.2, 0.3}, {0.1, 0.2, 0.3}, {0.0, 0.0, 1.0}, 0.001), 0.0, 0.0,
            0.0);
}

TEST(ContactForce, ParamsValidateNamesField) {
  ContactForceParams params;
  EXPECT_DOUBLE_EQ(params.mass_kg, 1.0);
  EXPECT_NO_THROW(params.Validate());
  for (double bad : {0.0, -2.0, kNaN, kInf}) {
    params.mass_kg = bad;
    ExpectInvalid([&] { params.Validate(); }, "mass_kg");
    ExpectInvalid([&] { PreCollisionImpulseFromMotion(params, {0, 0, 0}, {0, 0, 0}, {0, 0, 1}, 0.01); }, "mass_kg");
  }
}

// ----- Eq. 9 --------------------------------------------------------------------------------------

TEST(ContactForce, Eq9SplitAxisAlignedNormal) {
  // F = (3, 4, 12), n = +z: F·n = 12, normal (0, 0, 12), friction (3, 4, 0)
  const ContactForceSplit s = SplitContactForce({3.0, 4.0, 12.0}, {0.0, 0.0, 1.0});
  ExpectVec(s.normal_n, 0.0, 0.0, 12.0);
  ExpectVec(s.friction_n, 3.0, 4.0, 0.0);
}

TEST(ContactForce, Eq9SplitObliqueNormal) {
  // F = (2, 1, 0), n = (0.6, 0.8, 0): F·n = 1.2 + 0.8 = 2, normal = 2n = (1.2, 1.6, 0),
  // friction = (0.8, −0.6, 0) (orthogonal to n: 0.48 − 0.48 = 0)
  const ContactForceSplit s = SplitContactForce({2.0, 1.0, 0.0}, {0.6, 0.8, 0.0});
  ExpectVec(s.normal_n, 1.2, 1.6, 0.0);
  ExpectVec(s.friction_n, 0.8, -0.6, 0.0);
}

TEST(ContactForce, Eq9PureNormalAndZeroForce) {
  // A force along −n is all normal, no friction.
  const ContactForceSplit s = SplitContactForce({0.0, 0.0, -7.0}, {0.0, 0.0, 1.0});
  ExpectVec(s.normal_n, 0.0, 0.0, -7.0);
  ExpectVec(s.friction_n, 0.0, 0.0, 0.0);
  // A purely tangential force is all friction.
  const ContactForceSplit t = SplitContactForce({0.0, 2.5, 0.0}, {0.0, 0.0, 1.0});
  ExpectVec(t.normal_n, 0.0, 0.0, 0.0);
  ExpectVec(t.friction_n, 0.0, 2.5, 0.0);
  const ContactForceSplit z = SplitContactForce({0.0, 0.0, 0.0}, {1.0, 0.0, 0.0});
  ExpectVec(z.normal_n, 0.0, 0.0, 0.0);
  ExpectVec(z.friction_n, 0.0, 0.0, 0.0);
}

TEST(ContactForce, Eq9RejectsBadInputs) {
  ExpectInvalid([] { SplitContactForce({kNaN, 0, 0}, {0, 0, 1}); }, "force_n");
  ExpectInvalid([] { SplitContactForce({1, 0, 0}, {0, 1, 1}); }, "normal");
  ExpectInvalid([] { SplitContactForce({1, 0, 0}, {0, kInf, 0}); }, "normal");
}

}  // namespace
}  // namespace hapticsim
