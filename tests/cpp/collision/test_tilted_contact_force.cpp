// Issue 13 §1 end to end: for a tilted inner pipe whose surface presses on the mouth rim, the
// contact query's normal, the Eq. 4-6 ray-cast normal started from it, and the force HapticStep
// renders all push the pipe away from the wall, not sideways along it.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "analytic_tubes.hpp"
#include "hapticsim/collision/contact_query.hpp"
#include "hapticsim/collision/ray_caster.hpp"
#include "hapticsim/dynamics/haptic_step.hpp"

namespace hapticsim {
namespace {

using testing::AngleDeg;

// Issue 13's reproduction: inner pipe Rz(2 deg)·Rx(0.5 deg), tip at (0.25, −0.007 + 0.25·tan 2 deg, 0)
// plus `dy` along y; outer pipe at identity.
Eigen::Isometry3d Issue13Pose(double dy = 0.0) {
  const double deg = M_PI / 180.0;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() =
      (Eigen::AngleAxisd(2.0 * deg, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(0.5 * deg, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.25, -0.007 + 0.25 * std::tan(2.0 * deg) + dy, 0.0);
  return T;
}

TEST(TiltedContactForce, RayCastNormalAndRenderedForceFaceAwayFromTheWall) {
  const PipeScene scene;
  const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
  const Eigen::Isometry3d T = Issue13Pose();
  const testing::AnalyticFeature rim = testing::AnalyticMouthRimOnInner(scene, T);
  ASSERT_TRUE(rim.present);
  ASSERT_GT(rim.depth_m, 0.0);

  // Eq. 4-6 from the query's contact, exactly as HapticStep calls it.
  const ContactQuery query(scene);
  const ContactResult contacts = query.Query(I, T);
  ASSERT_TRUE(contacts.in_collision);
  const RayCaster rays(scene);
  const NormalEstimate est = rays.EstimateNormal(I, contacts.closest_point_world_m, -contacts.closest_normal_world);
  std::printf("[tilted] query normal %.2f deg from the mouth-edge normal; ray-cast %.2f deg (%d hits%s)\n",
              AngleDeg(contacts.closest_normal_world, rim.normal_O), AngleDeg(est.normal, rim.normal_O), est.num_hits,
              est.used_fallback ? ", fallback" : "");
  EXPECT_LE(AngleDeg(contacts.closest_normal_world, rim.normal_O), 3.0);
  EXPECT_LE(AngleDeg(est.normal, rim.normal_O), 10.0);

  // HapticStep (default: proxy anchor, the force is K_c·depth along the rendered normal): from 0.3 mm
  // clear of the rim towards the wall (−y) in 8 ticks of 1 ms, ending at the reproduction pose.
  const HapticStep step(scene);
  HapticStepState state;
  HapticStepOutput o;
  const int n = 8;
  for (int i = 0; i <= n; ++i) {
    step.Step(state, I, Issue13Pose((rim.depth_m + 0.0003) * (n - i) / n), &o);
  }
  ASSERT_TRUE(o.in_collision);
  EXPECT_LE(AngleDeg(o.contact_normal_world, rim.normal_O), 10.0);
  const Eigen::Vector3d f = o.rendered_force_n - step.params().impedance.gravity_compensation_n;
  std::printf("[tilted] rendered force (%.2f, %.2f, %.2f) N, %.2f deg from the mouth-edge normal\n", f.x(), f.y(),
              f.z(), AngleDeg(f, rim.normal_O));
  ASSERT_GT(f.norm(), 0.0);
  EXPECT_LE(AngleDeg(f, rim.normal_O), 10.0);
  EXPECT_LE(AngleDeg(o.normal_force_n, rim.normal_O), 10.0);
}

}  // namespace
}  // namespace hapticsim
