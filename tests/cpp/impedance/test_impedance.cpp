// Eq. 1, Eq. 2 (/Eq. 10) and the x_0 anchor latch against hand-worked numbers (see the comments).
// Contact normal throughout: n = +z (the wall lies below, the pipe separates by moving +z), so
// pushing into the wall is motion along −z.
#include <gtest/gtest.h>

#include "test_util.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "hapticsim/impedance/impedance.hpp"

namespace hapticsim {
namespace {

constexpr double kTol = 1e-9;
const double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();
const Eigen::Vector3d kN(0.0, 0.0, 1.0);
const Eigen::Vector3d kZero = Eigen::Vector3d::Zero();

void ExpectVec(const Eigen::Vector3d& actual, double x, double y, double z, double tol = kTol) {
  EXPECT_NEAR(actual.x(), x, tol);
  EXPECT_NEAR(actual.y(), y, tol);
  EXPECT_NEAR(actual.z(), z, tol);
}

using hapticsim::testing::ExpectInvalid;

// K = 20000 N/m, B = 50 N·s/m, M = 0, g_c = (0, 0, 2) N.
ImpedanceParams TestParams() {
  ImpedanceParams p;
  p.gravity_compensation_n = Eigen::Vector3d(0.0, 0.0, 2.0);
  return p;
}

// ----- parameters ---------------------------------------------------------------------------------

TEST(Impedance, DefaultParams) {
  const ImpedanceParams p;
  EXPECT_DOUBLE_EQ(p.stiffness_n_per_m, 20000.0);
  EXPECT_DOUBLE_EQ(p.damping_n_s_per_m, 50.0);
  EXPECT_DOUBLE_EQ(p.inertia_kg, 0.0);
  ExpectVec(p.gravity_compensation_n, 0.0, 0.0, 0.0, 0.0);
  EXPECT_NO_THROW(p.Validate());
}

TEST(Impedance, ParamsValidateNamesField) {
  ImpedanceParams p;
  p.stiffness_n_per_m = 0.0;
  ExpectInvalid([&] { p.Validate(); }, "stiffness_n_per_m");
  p = ImpedanceParams();
  p.damping_n_s_per_m = -1.0;
  ExpectInvalid([&] { p.Validate(); }, "damping_n_s_per_m");
  p = ImpedanceParams();
  p.inertia_kg = kNaN;
  ExpectInvalid([&] { p.Validate(); }, "inertia_kg");
  p = ImpedanceParams();
  p.gravity_compensation_n.y() = kInf;
  ExpectInvalid([&] { p.Validate(); }, "gravity_compensation_n");
  // RenderImpedance and ImpedanceForce validate too.
  ImpedanceState s;
  ExpectInvalid([&] { RenderImpedance(p, s, kZero, true, kN, 0.001); }, "gravity_compensation_n");
  ExpectInvalid([&] { ImpedanceForce(p, 1, 1, kZero, kZero, kZero); }, "gravity_compensation_n");
  EXPECT_FALSE(s.has_previous);
}

// ----- Eq. 2 / Eq. 10 -----------------------------------------------------------------------------

TEST(Impedance, Eq2MovingDeeperKeepsResistance) {
  // x_0 = 0, x^{t−1} = (0, 0, −1 mm), x^t = (0, 0, −2 mm): m̂ = −z, ĉ = −z, s = 1 → 1.
  // (Eq. 10 read literally, Ind = (−2)(−1) mm² > 0 → 0; we implement Eq. 2, see the header.)
  EXPECT_EQ(MotionIndicator({0, 0, -0.001}, {0, 0, -0.002}, kZero, kN, false), 1);
  // Oblique push with a tangential component: m̂ ∝ (1, 0, −1), ĉ = −z, s = 0.707 → 1.
  EXPECT_EQ(MotionIndicator({0, 0, -0.001}, {0.001, 0, -0.002}, kZero, kN, false), 1);
}

TEST(Impedance, Eq2MovingAwayDropsResistance) {
  // x^{t−1} = (0, 0, −2 mm), x^t = (0, 0, −1 mm): m̂ = +z, ĉ = −z, s = −1 → 0.
  EXPECT_EQ(MotionIndicator({0, 0, -0.002}, {0, 0, -0.001}, kZero, kN, false), 0);
  // Oblique retreat: m ∝ (1, 0, 0.5), ĉ = −z, s = −0.447 → 0.
  EXPECT_EQ(MotionIndicator({0, 0, -0.001}, {0.001, 0, -0.0005}, kZero, kN, false), 0);
}

TEST(Impedance, Eq2TangentialMotionKeepsResistance) {
  // m̂ = +x ⊥ ĉ = −z: s = 0, u(0) = 1.
  EXPECT_EQ(MotionIndicator({0, 0, -0.001}, {0.001, 0, -0.001}, kZero, kN, false), 1);
}

TEST(Impedance, Eq2NoMotionKeepsResistance) {
  EXPECT_EQ(MotionIndicator({0, 0, -0.001}, {0, 0, -0.001}, kZero, kN, false), 1);
  EXPECT_EQ(MotionIndicator({0, 0, 0}, {0, 0, 0}, kZero, kN, true), 1);
  // Below the 1e-12 m threshold still counts as no motion, even if it points away.
  EXPECT_EQ(MotionIndicator({0, 0, -0.001}, {0, 0, -0.001 + 1e-13}, kZero, kN, false), 1);
}

TEST(Impedance, Eq2FirstFrameOfContactUsesMinusNormal) {
  // Onset: x^{t−1} = (0, 0, 1 mm) outside, x^t = x_0 = 0. ĉ = −n = −z, m̂ = −z → 1.
  EXPECT_EQ(MotionIndicator({0, 0, 0.001}, kZero, kZero, kN, true), 1);
  // Without the first-frame rule, ĉ = (x^{t−1} − x_0)/‖·‖ = +z would give 0: this is why it exists.
  EXPECT_EQ(MotionIndicator({0, 0, 0.001}, kZero, kZero, kN, false), 0);
  // Onset while moving +z (grazing contact from inside the clearance, moving away): 0.
  EXPECT_EQ(MotionIndicator({0, 0, -0.001}, kZero, kZero, kN, true), 0);
}

TEST(Impedance, Eq2PreviousAtAnchorUsesMinusNormal) {
  // Second frame of contact: x^{t−1} = x_0, so ĉ = −n.
  const Eigen::Vector3d x0(0.1, 0.2, 0.3);
  EXPECT_EQ(MotionIndicator(x0, x0 + Eigen::Vector3d(0, 0, -0.001), x0, kN, false), 1);
  EXPECT_EQ(MotionIndicator(x0, x0 + Eigen::Vector3d(0, 0, 0.001), x0, kN, false), 0);
  // With a different normal n = +x: pushing along −x is into the surface.
  const Eigen::Vector3d nx(1, 0, 0);
  EXPECT_EQ(MotionIndicator(x0, x0 + Eigen::Vector3d(-0.001, 0, 0), x0, nx, false), 1);
  EXPECT_EQ(MotionIndicator(x0, x0 + Eigen::Vector3d(0.001, 0, 0), x0, nx, false), 0);
}

TEST(Impedance, Eq2RejectsBadInputs) {
  ExpectInvalid([] { MotionIndicator(kZero, kZero, kZero, {0, 0, 0.9}, false); }, "contact_normal");
  ExpectInvalid([] { MotionIndicator(kZero, kZero, kZero, {kNaN, 0, 1}, false); }, "contact_normal");
  ExpectInvalid([] { MotionIndicator({kNaN, 0, 0}, kZero, kZero, kN, false); }, "previous_position_m");
  ExpectInvalid([] { MotionIndicator(kZero, {0, kInf, 0}, kZero, kN, false); }, "position_m");
  ExpectInvalid([] { MotionIndicator(kZero, kZero, {0, 0, -kInf}, kN, false); }, "anchor_m");
}

// ----- Eq. 1 --------------------------------------------------------------------------------------

TEST(Impedance, Eq1OpposesDisplacement) {
  // K = 20000, B = 50, M = 0.5, g = (0, 0, 1.5); x_dis = −1 mm z, ẋ = −0.5 m/s, ẍ = −500 m/s²:
  // Mẍ + Bẋ + Kx = −250 − 25 − 20 = −295 → F_z = +295 + 1.5 = 296.5 N (pushes back out, +n).
  ImpedanceParams p;
  p.inertia_kg = 0.5;
  p.gravity_compensation_n = Eigen::Vector3d(0, 0, 1.5);
  ExpectVec(ImpedanceForce(p, 1, 1, {0, 0, -0.001}, {0, 0, -0.5}, {0, 0, -500}), 0, 0, 296.5);
  // Tangential displacement 2 mm along +x, at rest, defaults (M = 0, g = 0): F = (−40, 0, 0) N.
  ExpectVec(ImpedanceForce(ImpedanceParams(), 1, 1, {0.002, 0, 0}, kZero, kZero), -40.0, 0, 0);
}

TEST(Impedance, Eq1IndicatorsGateToGravityCompensation) {
  ImpedanceParams p = TestParams();
  const Eigen::Vector3d x(0, 0, -0.01), v(0, 0, -1), a(0, 0, -100);
  ExpectVec(ImpedanceForce(p, 0, 1, x, v, a), 0, 0, 2.0);  // moving away
  ExpectVec(ImpedanceForce(p, 1, 0, x, v, a), 0, 0, 2.0);  // no collision
  ExpectVec(ImpedanceForce(p, 0, 0, x, v, a), 0, 0, 2.0);
  // Zero displacement and rates: g_c only.
  ExpectVec(ImpedanceForce(p, 1, 1, kZero, kZero, kZero), 0, 0, 2.0);
}

TEST(Impedance, Eq1RejectsBadInputs) {
  const ImpedanceParams p;
  ExpectInvalid([&] { ImpedanceForce(p, 2, 1, kZero, kZero, kZero); }, "delta_mov");
  ExpectInvalid([&] { ImpedanceForce(p, 1, -1, kZero, kZero, kZero); }, "delta_coll");
  ExpectInvalid([&] { ImpedanceForce(p, 1, 1, {kNaN, 0, 0}, kZero, kZero); }, "displacement_m");
  ExpectInvalid([&] { ImpedanceForce(p, 1, 1, kZero, {0, kInf, 0}, kZero); }, "displacement_rate_m_per_s");
  ExpectInvalid([&] { ImpedanceForce(p, 1, 1, kZero, kZero, {0, 0, kNaN}); }, "displacement_accel_m_per_s2");
}

// ----- the step function: latch / release sequences ----------------------------------------------

TEST(Impedance, LatchPushHoldRetreatSeparateRelatch) {
  const ImpedanceParams p = TestParams();  // K = 20000, B = 50, M = 0, g = (0, 0, 2)
  const double dt = 0.001;
  ImpedanceState s;

  // 0: free at z = +2 mm: g only, no anchor.
  ImpedanceOutput o = RenderImpedance(p, s, {0, 0, 0.002}, false, kN, dt);
  ExpectVec(o.force_n, 0, 0, 2.0);
  EXPECT_EQ(o.delta_coll, 0);
  EXPECT_EQ(o.delta_mov, 0);
  EXPECT_FALSE(s.in_contact);
  EXPECT_TRUE(s.has_previous);
  ExpectVec(s.previous_position_m, 0, 0, 0.002);

  // 1: onset at z = 0: x_0 latched = (0, 0, 0), x_dis = 0, ẋ = ẍ = 0; first frame, moving −z → δ_mov 1;
  //    F = g.
  o = RenderImpedance(p, s, {0, 0, 0}, true, kN, dt);
  EXPECT_TRUE(s.in_contact);
  ExpectVec(s.anchor_m, 0, 0, 0);
  ExpectVec(o.anchor_m, 0, 0, 0);
  ExpectVec(o.displacement_m, 0, 0, 0);
  EXPECT_EQ(o.delta_coll, 1);
  EXPECT_EQ(o.delta_mov, 1);
  ExpectVec(o.force_n, 0, 0, 2.0);

  // 2: deeper, z = −1 mm: x_dis = −0.001, ẋ = (−0.001 − 0)/0.001 = −1 m/s, ẍ = −1000 m/s²;
  //    F_z = −(50·(−1) + 20000·(−0.001)) + 2 = 50 + 20 + 2 = 72 N.
  o = RenderImpedance(p, s, {0, 0, -0.001}, true, kN, dt);
  EXPECT_EQ(o.delta_mov, 1);
  ExpectVec(o.displacement_m, 0, 0, -0.001);
  ExpectVec(o.displacement_rate_m_per_s, 0, 0, -1.0);
  ExpectVec(o.displacement_accel_m_per_s2, 0, 0, -1000.0, 1e-6);
  ExpectVec(o.force_n, 0, 0, 72.0);

  // 3: deeper, z = −1.5 mm: ẋ = −0.5 m/s; F_z = −(−25 − 30) + 2 = 57 N.
  o = RenderImpedance(p, s, {0, 0, -0.0015}, true, kN, dt);
  EXPECT_EQ(o.delta_mov, 1);
  ExpectVec(o.force_n, 0, 0, 57.0);

  // 4: hold still at −1.5 mm: ẋ = 0, no motion → δ_mov 1; F_z = 30 + 2 = 32 N.
  o = RenderImpedance(p, s, {0, 0, -0.0015}, true, kN, dt);
  EXPECT_EQ(o.delta_mov, 1);
  ExpectVec(o.displacement_rate_m_per_s, 0, 0, 0.0);
  ExpectVec(o.force_n, 0, 0, 32.0);

  // 5: retreat to −1.2 mm, still in collision: m̂ = +z, ĉ = −z → δ_mov 0 → F = g; anchor kept.
  o = RenderImpedance(p, s, {0, 0, -0.0012}, true, kN, dt);
  EXPECT_EQ(o.delta_mov, 0);
  EXPECT_EQ(o.delta_coll, 1);
  ExpectVec(o.force_n, 0, 0, 2.0);
  ExpectVec(o.displacement_m, 0, 0, -0.0012);
  ExpectVec(o.displacement_rate_m_per_s, 0, 0, 0.3);
  EXPECT_TRUE(s.in_contact);
  ExpectVec(s.anchor_m, 0, 0, 0);

  // 6: separation at +0.5 mm: anchor released, g only.
  o = RenderImpedance(p, s, {0, 0, 0.0005}, false, kN, dt);
  EXPECT_FALSE(s.in_contact);
  ExpectVec(s.anchor_m, 0, 0, 0, 0.0);
  ExpectVec(s.previous_displacement_m, 0, 0, 0, 0.0);
  ExpectVec(s.previous_displacement_rate_m_per_s, 0, 0, 0, 0.0);
  ExpectVec(o.force_n, 0, 0, 2.0);
  ExpectVec(s.previous_position_m, 0, 0, 0.0005);

  // 7: new contact at (10 mm, 0, 0): a NEW anchor, x_dis = 0, F = g.
  o = RenderImpedance(p, s, {0.01, 0, 0}, true, kN, dt);
  ExpectVec(s.anchor_m, 0.01, 0, 0);
  ExpectVec(o.displacement_m, 0, 0, 0);
  EXPECT_EQ(o.delta_mov, 1);  // m ∝ (0.01, 0, −0.0005), ĉ = −z: s > 0
  ExpectVec(o.force_n, 0, 0, 2.0);

  // 8: push to (10 mm, 0, −0.5 mm): x_dis = −0.0005 z, ẋ = −0.5 (rates restarted at the new onset);
  //    F_z = −(−25 − 10) + 2 = 37 N.
  o = RenderImpedance(p, s, {0.01, 0, -0.0005}, true, kN, dt);
  ExpectVec(o.displacement_m, 0, 0, -0.0005);
  ExpectVec(o.displacement_rate_m_per_s, 0, 0, -0.5);
  ExpectVec(o.force_n, 0, 0, 37.0);
}

TEST(Impedance, InertiaTermUsesSecondBackwardDifference) {
  ImpedanceParams p = TestParams();
  p.inertia_kg = 0.01;
  const double dt = 0.001;
  ImpedanceState s;
  RenderImpedance(p, s, {0, 0, 0.001}, false, kN, dt);
  RenderImpedance(p, s, {0, 0, 0}, true, kN, dt);  // onset, x_0 = 0
  // z = −1 mm: ẋ = −1, ẍ = (−1 − 0)/0.001 = −1000: F_z = −(0.01·(−1000) − 50 − 20) + 2 = 82 N.
  ImpedanceOutput o = RenderImpedance(p, s, {0, 0, -0.001}, true, kN, dt);
  ExpectVec(o.force_n, 0, 0, 82.0, 1e-6);
  // z = −1.5 mm: ẋ = −0.5, ẍ = (−0.5 + 1)/0.001 = +500: F_z = −(5 − 25 − 30) + 2 = 52 N.
  o = RenderImpedance(p, s, {0, 0, -0.0015}, true, kN, dt);
  ExpectVec(o.displacement_accel_m_per_s2, 0, 0, 500.0, 1e-6);
  ExpectVec(o.force_n, 0, 0, 52.0, 1e-6);
}

TEST(Impedance, TangentialSlidingKeepsResistance) {
  const ImpedanceParams p = TestParams();
  const double dt = 0.001;
  ImpedanceState s;
  RenderImpedance(p, s, {0, 0, 0}, true, kN, dt);  // onset (first frame ever), x_0 = 0
  RenderImpedance(p, s, {0, 0, -0.001}, true, kN, dt);
  // Slide 1 mm along +x: x_dis = (0.001, 0, −0.001), ẋ = (1, 0, 0), m̂ = +x ⊥ ĉ = −z → δ_mov 1.
  // F = −(50·(1, 0, 0) + 20000·(0.001, 0, −0.001)) + (0, 0, 2) = (−70, 0, 22) N.
  const ImpedanceOutput o = RenderImpedance(p, s, {0.001, 0, -0.001}, true, kN, dt);
  EXPECT_EQ(o.delta_mov, 1);
  ExpectVec(o.force_n, -70.0, 0, 22.0);
}

TEST(Impedance, FirstFrameEverInContactLatchesWithoutMotion) {
  const ImpedanceParams p = TestParams();
  ImpedanceState s;
  const ImpedanceOutput o = RenderImpedance(p, s, {1, 2, 3}, true, kN, 0.01);
  EXPECT_EQ(o.delta_mov, 1);  // no previous position: no motion
  ExpectVec(s.anchor_m, 1, 2, 3);
  ExpectVec(o.force_n, 0, 0, 2.0);
  ExpectVec(s.previous_position_m, 1, 2, 3);
}

TEST(Impedance, ThrowLeavesStateUnchangedAndResetClears) {
  const ImpedanceParams p = TestParams();
  const double dt = 0.001;
  ImpedanceState s;
  RenderImpedance(p, s, {0, 0, 0}, true, kN, dt);
  RenderImpedance(p, s, {0, 0, -0.001}, true, kN, dt);
  const ImpedanceState before = s;
  ExpectInvalid([&] { RenderImpedance(p, s, {kNaN, 0, 0}, true, kN, dt); }, "position_m");
  ExpectInvalid([&] { RenderImpedance(p, s, kZero, true, {0, 0, 0.5}, dt); }, "contact_normal");
  ExpectInvalid([&] { RenderImpedance(p, s, kZero, false, {kInf, 0, 0}, dt); }, "contact_normal");
  ExpectInvalid([&] { RenderImpedance(p, s, kZero, true, kN, 0.0); }, "dt_s");
  ExpectInvalid([&] { RenderImpedance(p, s, kZero, true, kN, kNaN); }, "dt_s");
  EXPECT_EQ(s.in_contact, before.in_contact);
  EXPECT_EQ(s.has_previous, before.has_previous);
  EXPECT_EQ(s.anchor_m, before.anchor_m);
  EXPECT_EQ(s.previous_position_m, before.previous_position_m);
  EXPECT_EQ(s.previous_displacement_m, before.previous_displacement_m);
  EXPECT_EQ(s.previous_displacement_rate_m_per_s, before.previous_displacement_rate_m_per_s);
  // The normal is unused (only finite-checked) without collision: a zero normal is fine then.
  EXPECT_NO_THROW(RenderImpedance(p, s, kZero, false, kZero, dt));
  s.Reset();
  EXPECT_FALSE(s.in_contact);
  EXPECT_FALSE(s.has_previous);
  ExpectVec(s.previous_position_m, 0, 0, 0, 0.0);
}

}  // namespace
}  // namespace hapticsim

namespace hapticsim {
namespace {

// Proxy anchor (AnchorMode::kProxy): hand-worked cases with n = +z (surface below, pipe above).
TEST(ImpedanceProxy, ProjectsOntoTheSurfaceAndBoundsTheTangentialOffset) {
  const Eigen::Vector3d n(0.0, 0.0, 1.0);
  // x 1 mm into the surface (z = -1 mm), anchor 0.1 mm behind along x: inside the cone
  // (mu * depth = 0.3 mm), so the anchor keeps its tangential place and moves onto the surface.
  Eigen::Vector3d a =
      ProjectProxyAnchor(Eigen::Vector3d(-0.0001, 0.0, 0.005), Eigen::Vector3d(0.0, 0.0, -0.001), n, 0.001, 0.3);
  EXPECT_NEAR(a.x(), -0.0001, 1e-15);
  EXPECT_NEAR(a.y(), 0.0, 1e-15);
  EXPECT_NEAR(a.z(), 0.0, 1e-15);  // x + depth * n
  // Anchor 1 mm behind: outside the cone, it slips to 0.3 mm behind.
  a = ProjectProxyAnchor(Eigen::Vector3d(-0.001, 0.0, 0.0), Eigen::Vector3d(0.0, 0.0, -0.001), n, 0.001, 0.3);
  EXPECT_NEAR(a.x(), -0.0003, 1e-15);
  EXPECT_NEAR(a.z(), 0.0, 1e-15);
  // Zero depth: no friction can be held, the anchor sits right above x.
  a = ProjectProxyAnchor(Eigen::Vector3d(0.002, -0.003, 0.0), Eigen::Vector3d(0.0, 0.0, 0.0), n, 0.0, 0.3);
  EXPECT_NEAR((a - Eigen::Vector3d::Zero()).norm(), 0.0, 1e-15);
  EXPECT_THROW(ProjectProxyAnchor(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), n, -1e-3, 0.3),
               std::invalid_argument);
  EXPECT_THROW(
      ProjectProxyAnchor(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 2), 1e-3, 0.3),
      std::invalid_argument);
}

TEST(ImpedanceProxy, SlidingFeelsCoulombFrictionAndPressingTheDepth) {
  ImpedanceParams p;
  p.anchor_mode = AnchorMode::kProxy;
  p.damping_n_s_per_m = 0.0;  // spring only, so the numbers are K * offsets
  p.tangential_motion_tolerance = 0.05;
  ImpedanceState s;
  const Eigen::Vector3d n(0.0, 0.0, 1.0);
  const double dt = 0.001;
  // Onset at 0.5 mm depth: F = K * depth along +n = 10 N at once (the latch would give 0).
  ImpedanceOutput o = RenderImpedance(p, s, Eigen::Vector3d(0.0, 0.0, -0.0005), true, n, dt, 0.0005);
  EXPECT_EQ(o.delta_mov, 1);
  EXPECT_NEAR(o.force_n.z(), 10.0, 1e-9);
  // Slide 2 mm along +x at the same depth: the tangential spring saturates at mu * depth = 0.15 mm,
  // friction = K * 0.15 mm = 3 N = mu * 10 N, against the motion.
  o = RenderImpedance(p, s, Eigen::Vector3d(0.002, 0.0, -0.0005), true, n, dt, 0.0005);
  EXPECT_EQ(o.delta_mov, 1);
  EXPECT_NEAR(o.force_n.x(), -3.0, 1e-9);
  EXPECT_NEAR(o.force_n.z(), 10.0, 1e-9);
  o = RenderImpedance(p, s, Eigen::Vector3d(0.004, 0.0, -0.0005), true, n, dt, 0.0005);
  EXPECT_NEAR(o.force_n.x(), -3.0, 1e-9);
  // Lifting off along +n (still touching): moving away, delta_mov = 0, no force.
  o = RenderImpedance(p, s, Eigen::Vector3d(0.004, 0.0, -0.0002), true, n, dt, 0.0002);
  EXPECT_EQ(o.delta_mov, 0);
  EXPECT_TRUE(o.force_n.isZero());
}

TEST(ImpedanceProxy, TangentialToleranceOfTheMotionIndicator) {
  const Eigen::Vector3d n(0.0, 0.0, 1.0);
  const Eigen::Vector3d anchor(0.0, 0.0, 0.0);
  const Eigen::Vector3d prev(0.0, 0.0, -0.001);  // 1 mm in: towards collision = -z
  // Motion 1 deg away from tangential (s = -sin 1 deg = -0.0175): literal u -> 0, with 0.05 -> 1.
  const double a = 1.0 * M_PI / 180.0;
  const Eigen::Vector3d next = prev + 1e-4 * Eigen::Vector3d(std::cos(a), 0.0, std::sin(a));
  EXPECT_EQ(MotionIndicator(prev, next, anchor, n, false), 0);
  EXPECT_EQ(MotionIndicator(prev, next, anchor, n, false, 0.05), 1);
  // 10 deg away is moving away under either rule.
  const double b = 10.0 * M_PI / 180.0;
  const Eigen::Vector3d away = prev + 1e-4 * Eigen::Vector3d(std::cos(b), 0.0, std::sin(b));
  EXPECT_EQ(MotionIndicator(prev, away, anchor, n, false, 0.05), 0);
  ImpedanceParams p;
  p.tangential_motion_tolerance = 1.0;
  EXPECT_THROW(p.Validate(), std::invalid_argument);
  p = ImpedanceParams();
  p.friction_coefficient = -0.1;
  try {
    p.Validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("friction_coefficient"), std::string::npos);
  }
}

}  // namespace
}  // namespace hapticsim

namespace hapticsim {
namespace {

// δ_mov on the predicted motion (Eq. 10's x^t -> x^{t+1} form): the past motion says "away" (the wall
// pushed the handle back) but the command still pushes in, so the resistance stays; and vice versa.
TEST(ImpedanceProxy, PredictedMotionDecidesTheMotionIndicator) {
  ImpedanceParams p;
  p.anchor_mode = AnchorMode::kProxy;
  p.damping_n_s_per_m = 0.0;
  const Eigen::Vector3d n(0.0, 0.0, 1.0);
  const double dt = 0.001;
  ImpedanceState s;
  RenderImpedance(p, s, Eigen::Vector3d(0.0, 0.0, -0.0004), true, n, dt, 0.0004);
  // Pushed back out by 0.1 mm (past motion +z = away), but the prediction goes further in.
  const Eigen::Vector3d in(0.0, 0.0, -0.00035);
  ImpedanceOutput o = RenderImpedance(p, s, Eigen::Vector3d(0.0, 0.0, -0.0003), true, n, dt, 0.0003, &in);
  EXPECT_EQ(o.delta_mov, 1);
  EXPECT_NEAR(o.force_n.z(), 20000.0 * 0.0003, 1e-9);  // K * depth = 6 N
  // Still moving in (past motion -z), but the command now pulls out: released at once.
  ImpedanceState s2;
  RenderImpedance(p, s2, Eigen::Vector3d(0.0, 0.0, -0.0002), true, n, dt, 0.0002);
  const Eigen::Vector3d out(0.0, 0.0, -0.0002);
  o = RenderImpedance(p, s2, Eigen::Vector3d(0.0, 0.0, -0.0003), true, n, dt, 0.0003, &out);
  EXPECT_EQ(o.delta_mov, 0);
  EXPECT_TRUE(o.force_n.isZero());
  const Eigen::Vector3d nan_pos(0.0, std::nan(""), 0.0);
  EXPECT_THROW(RenderImpedance(p, s2, Eigen::Vector3d::Zero(), true, n, dt, 0.0, &nan_pos), std::invalid_argument);
}

}  // namespace
}  // namespace hapticsim
