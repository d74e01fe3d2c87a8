#include <gtest/gtest.h>

#include "test_util.hpp"

#include <cmath>
#include <stdexcept>
#include <vector>

#include "hapticsim/dynamics/haptic_step.hpp"

namespace hapticsim {
namespace {

using hapticsim::testing::Translation;

class HapticStepTest : public ::testing::Test {
 protected:
  PipeScene scene_;
  HapticStep step_{scene_};
  HapticStepState state_;
  const Eigen::Isometry3d I_ = Eigen::Isometry3d::Identity();
  const double c_ = 0.005;  // radial clearance of the default scene

  HapticStepOutput Tick(const Eigen::Isometry3d& T) {
    HapticStepOutput o;
    step_.Step(state_, I_, T, &o);
    return o;
  }
};

TEST_F(HapticStepTest, FreeMotionRendersOnlyGravityCompensation) {
  Tick(Translation(0.2, 0.0, 0.0));
  const HapticStepOutput o = Tick(Translation(0.201, 0.0, 0.0));
  EXPECT_FALSE(o.in_collision);
  EXPECT_EQ(o.delta_mov, 0);
  EXPECT_NEAR(o.velocity_m_per_s.x(), 1.0, 1e-9);  // 1 mm per 1 ms tick
  EXPECT_TRUE(o.rendered_force_n.isZero());
  EXPECT_TRUE(o.normal_force_n.isZero());
  EXPECT_TRUE(o.friction_force_n.isZero());
}

// The paper's literal latch (AnchorMode::kLatched): pressing into the +y bore wall 0.1 mm per tick,
// holding, backing off, leaving.
TEST_F(HapticStepTest, LatchedAnchorPressHoldAndRelease) {
  HapticStepParams params;
  params.impedance.anchor_mode = AnchorMode::kLatched;
  const HapticStep latched(scene_, params);
  auto tick = [&](double y) {
    HapticStepOutput o;
    latched.Step(state_, I_, Translation(0.2, y, 0.0), &o);
    return o;
  };
  tick(c_ - 0.0001);
  // Onset: x moves 0.2 mm in +y within 1 ms (v = 0.2 m/s). Eq. 3: 1 kg * 0.2 / 0.001 = 200 N;
  // Eq. 7: v̂ = +y reflected about n = -y gives -y; the rendered Eq. 1 force is 0 (x_dis = 0).
  HapticStepOutput o = tick(c_ + 0.0001);
  ASSERT_TRUE(o.in_collision);
  EXPECT_TRUE(o.onset);
  EXPECT_NEAR(o.depth_m, 0.0001, 1e-9);
  EXPECT_NEAR(o.contact_normal_world.y(), -1.0, 1e-3);  // within 2.6 deg
  EXPECT_NEAR(o.impulse_magnitude_n, 200.0, 1e-6);
  EXPECT_NEAR(o.impulse_n.y(), -200.0, 0.2);
  EXPECT_NEAR(o.normal_force_n.y(), -200.0, 0.2);  // F_on = impulse on the onset frame
  EXPECT_LT(o.friction_force_n.norm(), 200.0 * 0.05);
  EXPECT_TRUE(o.rendered_force_n.isZero());
  // Deeper by 0.1 mm: x_dis = 0.1 mm, xdot_dis = 0.1 m/s. Eq. 1 with K = 20000 N/m, B = 50 N s/m,
  // M = 0: F = -(50 * 0.1 + 20000 * 1e-4) = -7 N along y.
  o = tick(c_ + 0.0002);
  ASSERT_TRUE(o.in_collision);
  EXPECT_FALSE(o.onset);
  EXPECT_EQ(o.delta_mov, 1);
  EXPECT_NEAR(o.rendered_force_n.y(), -7.0, 1e-9);
  EXPECT_NEAR(o.rendered_force_n.x(), 0.0, 1e-12);
  EXPECT_NEAR(o.normal_force_n.y(), -7.0, 0.01);
  // Holding still: x_dis = 0.1 mm, xdot_dis = 0: F = -2 N (u(0) = 1 keeps the resistance).
  o = tick(c_ + 0.0002);
  EXPECT_EQ(o.delta_mov, 1);
  EXPECT_NEAR(o.rendered_force_n.y(), -2.0, 1e-9);
  // Backing off (still in contact): delta_mov = 0, no resistance.
  o = tick(c_ + 0.00015);
  ASSERT_TRUE(o.in_collision);
  EXPECT_EQ(o.delta_mov, 0);
  EXPECT_TRUE(o.rendered_force_n.isZero());
  EXPECT_TRUE(o.normal_force_n.isZero());
  // Leaving: the contact and its anchor are released.
  o = tick(c_ - 0.0002);
  EXPECT_FALSE(o.in_collision);
  EXPECT_FALSE(state_.impedance.in_contact);
}

// The default proxy anchor: the normal offset is the measured penetration from the first frame on.
TEST_F(HapticStepTest, ProxyAnchorPressHoldAndRelease) {
  Tick(Translation(0.2, c_ - 0.0001, 0.0));
  // Onset at 0.1 mm depth: x_dis = 0.1 mm into the wall, xdot_dis = 0.1 m/s (from 0):
  // F = -(20000 * 1e-4 + 50 * 0.1) = -7 N along y; F_on is still the 200 N impulse.
  HapticStepOutput o = Tick(Translation(0.2, c_ + 0.0001, 0.0));
  ASSERT_TRUE(o.onset);
  EXPECT_EQ(o.delta_mov, 1);
  EXPECT_NEAR(o.rendered_force_n.y(), -7.0, 0.01);
  EXPECT_NEAR(o.normal_force_n.y(), -200.0, 0.2);
  // 0.2 mm deep, 0.1 m/s: F = -(4 + 5) = -9 N; holding: -4 N.
  o = Tick(Translation(0.2, c_ + 0.0002, 0.0));
  EXPECT_NEAR(o.rendered_force_n.y(), -9.0, 0.01);
  EXPECT_NEAR(o.normal_force_n.y(), -9.0, 0.02);
  o = Tick(Translation(0.2, c_ + 0.0002, 0.0));
  EXPECT_NEAR(o.rendered_force_n.y(), -4.0, 0.01);
  // Backing off: delta_mov = 0 at once.
  o = Tick(Translation(0.2, c_ + 0.00015, 0.0));
  EXPECT_EQ(o.delta_mov, 0);
  EXPECT_TRUE(o.rendered_force_n.isZero());
  o = Tick(Translation(0.2, c_ - 0.0002, 0.0));
  EXPECT_FALSE(o.in_collision);
  EXPECT_FALSE(state_.impedance.in_contact);
}

TEST_F(HapticStepTest, DraggingAlongTheWallFeelsCoulombFriction) {
  Tick(Translation(0.2, c_ - 0.0001, 0.0));
  Tick(Translation(0.2, c_ + 0.0001, 0.0));  // onset
  Tick(Translation(0.2, c_ + 0.0002, 0.0));  // pressed 0.2 mm: F_n = K * 0.2 mm = 4 N once at rest
  Tick(Translation(0.2, c_ + 0.0002, 0.0));
  // Drag 0.5 mm along +x: the anchor spring would stretch 0.5 mm but the cone allows
  // mu * depth = 0.06 mm, so the anchor slips. This tick x_dis = (0.06 mm, 0.2 mm), xdot_dis = (0.06 m/s, 0):
  // F = (-(20000 * 6e-5 + 50 * 0.06), -4) = (-4.2, -4) N.
  HapticStepOutput o = Tick(Translation(0.2005, c_ + 0.0002, 0.0));
  ASSERT_TRUE(o.in_collision);
  EXPECT_EQ(o.delta_mov, 1);
  EXPECT_NEAR(o.rendered_force_n.x(), -4.2, 0.05);
  EXPECT_NEAR(o.rendered_force_n.y(), -4.0, 0.05);
  // Sliding on: the spring stays at the cone, xdot_dis = 0: friction = mu * |F_n| = 1.2 N against +x.
  o = Tick(Translation(0.2010, c_ + 0.0002, 0.0));
  EXPECT_NEAR(o.rendered_force_n.x(), -1.2, 0.05);
  EXPECT_NEAR(o.friction_force_n.x(), -1.2, 0.05);
  EXPECT_NEAR(o.normal_force_n.y(), -4.0, 0.05);
  EXPECT_NEAR(o.friction_force_n.norm() / o.normal_force_n.norm(), 0.3, 0.02);
}

TEST_F(HapticStepTest, RimContactNormalFromRays) {
  Tick(Translation(-0.0001, 0.03, 0.0));
  const HapticStepOutput o = Tick(Translation(0.0005, 0.03, 0.0));
  ASSERT_TRUE(o.in_collision);
  EXPECT_FALSE(o.normal_fallback);
  EXPECT_GT(-o.contact_normal_world.x(), std::cos(2.0 * M_PI / 180.0));
}

TEST_F(HapticStepTest, RunMatchesSingleSteps) {
  std::vector<Eigen::Isometry3d> path;
  for (int i = 0; i < 200; ++i) path.push_back(Translation(-0.01 + 0.0002 * i, 0.03 - 0.00015 * i, 0.0));
  HapticStepState batch_state;
  std::vector<HapticStepOutput> batch;
  std::vector<std::int64_t> ns;
  step_.Run(batch_state, I_, path, &batch, &ns);
  ASSERT_EQ(batch.size(), path.size());
  ASSERT_EQ(ns.size(), path.size());
  int contacts = 0;
  for (size_t i = 0; i < path.size(); ++i) {
    const HapticStepOutput single = Tick(path[i]);
    EXPECT_EQ(single.in_collision, batch[i].in_collision);
    EXPECT_EQ(single.rendered_force_n, batch[i].rendered_force_n);  // bit for bit
    EXPECT_EQ(single.normal_force_n, batch[i].normal_force_n);
    EXPECT_EQ(single.friction_force_n, batch[i].friction_force_n);
    EXPECT_GE(ns[i], 0);
    contacts += single.in_collision;
  }
  EXPECT_GT(contacts, 10);
}

TEST_F(HapticStepTest, RejectsBadInput) {
  HapticStepOutput o;
  EXPECT_THROW(step_.Step(state_, I_, Translation(0.1, std::numeric_limits<double>::infinity(), 0.0), &o),
               std::invalid_argument);
  EXPECT_THROW(step_.Step(state_, I_, Translation(0.1, 0.0, 0.0), nullptr), std::invalid_argument);
  HapticStepParams p;
  p.dt_s = 0.0;
  try {
    HapticStep bad(scene_, p);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("dt_s"), std::string::npos);
  }
}

}  // namespace
}  // namespace hapticsim
