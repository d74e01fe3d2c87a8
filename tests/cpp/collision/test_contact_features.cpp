// One contact per touching feature (issue 13 §2, for the 6-DOF contact wrench), against the tilted
// analytic oracle of analytic_tubes.hpp: the tip rim on the bore and the mouth rim on the inner pipe.
#include <gtest/gtest.h>

#include "test_util.hpp"

#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include "analytic_tubes.hpp"
#include "hapticsim/collision/contact_features.hpp"

namespace hapticsim {
namespace {

using testing::AngleDeg;

class ContactFeaturesTest : public ::testing::Test {
 protected:
  PipeScene scene_;
  ContactQuery query_{scene_};
  const Eigen::Isometry3d I_ = Eigen::Isometry3d::Identity();
};

// The tilted pipe of ContactQueryTest.InsertedPressedOnTwoOppositeWallsWhenTilted: tip end on the +y
// wall, body on the −y mouth edge. The deepest four plank pairs all lie on the mouth edge, so the
// default query misses the tip; the features report both, once each.
TEST_F(ContactFeaturesTest, TwoPointContactGivesOneFeaturePerWall) {
  const double alpha = std::atan(0.0053 / 0.15);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(alpha, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.15, 0.0, 0.0) + 0.15 * T.linear().col(0);
  ContactFeatureResult r;
  QueryContactFeatures(query_, I_, T, ContactFeatureParams(), &r);
  ASSERT_TRUE(r.in_collision);
  ASSERT_EQ(r.features.size(), 2u);
  int plus = 0;
  int minus = 0;
  for (const ContactFeature& f : r.features) {
    if (f.normal_world.y() < -0.99 && f.position_world_m.x() > 0.2) ++plus;
    if (f.normal_world.y() > 0.99 && f.position_world_m.x() < 0.05) ++minus;
    EXPECT_GE(f.pairs, 1);
  }
  EXPECT_EQ(plus, 1);
  EXPECT_EQ(minus, 1);
  EXPECT_GE(r.features[0].depth_m, r.features[1].depth_m);
}

TEST_F(ContactFeaturesTest, NoContactNoFeatureAndValidation) {
  ContactFeatureResult r;
  QueryContactFeatures(query_, I_, testing::Translation(0.3, 0.0, 0.0), ContactFeatureParams(), &r);
  EXPECT_FALSE(r.in_collision);
  EXPECT_TRUE(r.features.empty());
  ContactFeatureParams p;
  p.max_features = 0;
  testing::ExpectInvalid([&] { p.Validate(); }, "max_features");
  p = ContactFeatureParams();
  p.merge_angle_rad = 0.0;
  testing::ExpectInvalid([&] { p.Validate(); }, "merge_angle_rad");
  p = ContactFeatureParams();
  p.plank_window = -1;
  testing::ExpectInvalid([&] { p.Validate(); }, "plank_window");
  Eigen::Isometry3d bad = Eigen::Isometry3d::Identity();
  bad.linear() *= 2.0;
  testing::ExpectInvalid([&] { QueryContactFeatures(query_, I_, bad, ContactFeatureParams(), &r); }, "T_world_inner");
  // A grouped result whose plank indices lie outside the given counts is refused, not misgrouped.
  ContactResult contacts;
  contacts.contacts.resize(2);
  contacts.contacts[0].outer_plank = 3;
  contacts.contacts[0].inner_plank = 5;
  contacts.contacts[1].outer_plank = 64;
  contacts.contacts[1].inner_plank = 5;
  testing::ExpectInvalid([&] { GroupContactFeatures(contacts, 64, 64, ContactFeatureParams(), &r); }, "plank indices");
  contacts.contacts[1].outer_plank = 4;
  GroupContactFeatures(contacts, 64, 64, ContactFeatureParams(), &r);
  EXPECT_EQ(r.features.size(), 1u);
}

// The oracle's random tilted poses (as ContactQueryTest.AgreesWithAnalyticTiltedTubesOverRandomPoses:
// tilts up to 5 deg, tip-rim and mouth-edge phases, random roll and world pose). Outside the
// tessellation band (0.2 mm): every feature the oracle has, deeper than the band, is reported once
// (depth within 0.1 mm, normal within 3 deg), an oracle feature clear of the band by the band is not
// reported, and every reported feature deeper than the band is one of the oracle's.
TEST_F(ContactFeaturesTest, OneFeaturePerAnalyticFeatureOverRandomTiltedPoses) {
  constexpr double kBand_m = 2e-4;
  constexpr double kDepthTol_m = 1e-4;
  constexpr double kNormalTolDeg = 3.0;
  constexpr double kMaxTiltRad = 5.0 * M_PI / 180.0;
  std::mt19937_64 rng(20261216);
  int compared = 0;
  int two_point = 0;
  int one_point = 0;
  double worst_depth = 0.0;
  double worst_normal = 0.0;
  ContactFeatureResult r;
  // 1000 poses under sanitizers (the same distribution, a third of the cost): test_util.hpp, SoakCount.
  constexpr int kPoses = testing::SoakCount(3000, 1000);
  for (int i = 0; i < kPoses; ++i) {
    const int phase = i % 2;
    const Eigen::Isometry3d T_O_I = testing::RandomTiltedPose(scene_, phase, kMaxTiltRad, rng);
    const testing::AnalyticFeature tip = testing::AnalyticTipRimOnBore(scene_, T_O_I);
    const testing::AnalyticFeature mouth = testing::AnalyticMouthRimOnInner(scene_, T_O_I);
    if (!tip.present || !mouth.present) continue;
    if (tip.depth_m > 0.003 || mouth.depth_m > 0.003) continue;
    // Both features on one wall (a small tilt) may be one feature; compare opposite walls only.
    if (tip.normal_O.dot(mouth.normal_O) > 0.0) continue;
    if (std::abs(tip.depth_m) <= kBand_m || std::abs(mouth.depth_m) <= kBand_m) continue;
    const Eigen::Isometry3d T_W_O = testing::RandomRigid(rng);
    QueryContactFeatures(query_, T_W_O, T_W_O * T_O_I, ContactFeatureParams(), &r);
    const Eigen::Matrix3d R_O_W = T_W_O.linear().transpose();
    const std::string where = "pose " + std::to_string(i) + " tip depth " + std::to_string(tip.depth_m) +
                              " mouth depth " + std::to_string(mouth.depth_m);
    ++compared;
    int expected = 0;
    for (const testing::AnalyticFeature* f : {&tip, &mouth}) {
      if (f->depth_m <= 0.0) continue;
      ++expected;
      int matched = 0;
      for (const ContactFeature& cf : r.features) {
        const double deg = AngleDeg(R_O_W * cf.normal_world, f->normal_O);
        if (deg > 3.0 * kNormalTolDeg) continue;  // another feature
        ++matched;
        worst_depth = std::max(worst_depth, std::abs(cf.depth_m - f->depth_m));
        worst_normal = std::max(worst_normal, deg);
        EXPECT_LE(std::abs(cf.depth_m - f->depth_m), kDepthTol_m) << where;
        EXPECT_LE(deg, kNormalTolDeg) << where;
      }
      EXPECT_EQ(matched, 1) << where << (f == &tip ? ": tip" : ": mouth");
    }
    EXPECT_EQ(static_cast<int>(r.features.size()), expected) << where;
    if (expected == 2) ++two_point;
    if (expected == 1) ++one_point;
  }
  EXPECT_GE(compared, testing::ScaledMinimum(400, kPoses, 3000));
  EXPECT_GE(two_point, testing::ScaledMinimum(100, kPoses, 3000));
  EXPECT_GE(one_point, testing::ScaledMinimum(100, kPoses, 3000));
  std::printf("[features] %d poses (%d two-point, %d one-point); worst depth error %.1f um, worst normal %.2f deg\n",
              compared, two_point, one_point, worst_depth * 1e6, worst_normal);
}

}  // namespace
}  // namespace hapticsim
