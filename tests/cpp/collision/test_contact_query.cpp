#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>
#include <string>

#include <fcl/geometry/shape/box.h>
#include <fcl/narrowphase/collision.h>

#include "analytic_tubes.hpp"
#include "hapticsim/collision/contact_query.hpp"
#include "test_util.hpp"

namespace hapticsim {
namespace {

using testing::AngleDeg;
using testing::RandomRigid;
using testing::Translation;

// Issue 13's reproduction: outer pipe at identity, inner pipe Rz(2 deg)·Rx(0.5 deg), tip at
// (0.25, −0.007 + 0.25·tan 2 deg, 0): its surface crosses the mouth rim 2 mm deep on the −y side.
Eigen::Isometry3d Issue13Pose() {
  const double deg = M_PI / 180.0;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() =
      (Eigen::AngleAxisd(2.0 * deg, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(0.5 * deg, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.25, -0.007 + 0.25 * std::tan(2.0 * deg), 0.0);
  return T;
}

class ContactQueryTest : public ::testing::Test {
 protected:
  PipeScene scene_;
  ContactQuery query_{scene_};
  const Eigen::Isometry3d I_ = Eigen::Isometry3d::Identity();
};

TEST_F(ContactQueryTest, FreeApproachHasNoContact) {
  const ContactResult r = query_.Query(I_, Translation(-0.05, 0.03, 0.0));
  EXPECT_FALSE(r.in_collision);
  EXPECT_TRUE(r.contacts.empty());
  EXPECT_EQ(r.narrow_phase_pairs, 0);  // pruned by the whole-pipe broad phase
}

TEST_F(ContactQueryTest, TipOnRimFace) {
  // Tip 2 mm past the mouth, 30 mm lateral: the tip face sits on the rim face.
  const ContactResult r = query_.Query(I_, Translation(0.002, 0.03, 0.0));
  ASSERT_TRUE(r.in_collision);
  EXPECT_NEAR(r.max_depth_m, 0.002, 1e-9);
  EXPECT_NEAR(r.contacts[0].normal_world.x(), -1.0, 1e-9);  // push back out of the mouth
  EXPECT_NEAR(r.closest_point_world_m.x(), 0.001, 1e-9);    // midway between tip face and rim face
  const double radius = std::hypot(r.closest_point_world_m.y(), r.closest_point_world_m.z());
  EXPECT_GE(radius, 0.060 - 1e-9);
  EXPECT_LE(radius, 0.070 + 1e-9);
}

TEST_F(ContactQueryTest, TipAtBoreEdge) {
  // Tip 3 mm in, 0.3 mm radial overlap with the bore: the least push-out is radial (0.3 mm < 3 mm).
  const ContactResult r = query_.Query(I_, Translation(0.003, 0.0053, 0.0));
  ASSERT_TRUE(r.in_collision);
  EXPECT_NEAR(r.max_depth_m, 0.0003, 1e-6);
  EXPECT_NEAR(r.contacts[0].normal_world.y(), -1.0, 1e-6);
  // Tip 0.2 mm in, 1 mm radial overlap: the least push-out is axial.
  const ContactResult a = query_.Query(I_, Translation(0.0002, 0.006, 0.0));
  ASSERT_TRUE(a.in_collision);
  EXPECT_NEAR(a.max_depth_m, 0.0002, 1e-9);
  EXPECT_NEAR(a.contacts[0].normal_world.x(), -1.0, 1e-9);
}

TEST_F(ContactQueryTest, InsertedPressedOnOneWall) {
  // Tip 0.2 m in, pressed 0.2 mm into the bore wall towards +y.
  const ContactResult r = query_.Query(I_, Translation(0.2, 0.0052, 0.0));
  ASSERT_TRUE(r.in_collision);
  EXPECT_NEAR(r.max_depth_m, 0.0002, 1e-9);
  EXPECT_NEAR(r.contacts[0].normal_world.y(), -1.0, 1e-9);
  // The face-on-face patch spans the overlap x in [0, 0.2]; its middle is reported.
  EXPECT_NEAR(r.closest_point_world_m.x(), 0.1, 1e-6);
  EXPECT_LE(r.narrow_phase_pairs, 8);
  EXPECT_LE(static_cast<int>(r.contacts.size()), ContactRequest().max_contacts);
}

TEST_F(ContactQueryTest, InsertedPressedOnTwoOppositeWallsWhenTilted) {
  // Inner pipe tilted about z by alpha around the point 0.15 m inside the mouth: its tip end
  // presses the +y wall near x = 0.3 m and its body the -y bore edge at the mouth.
  const double alpha = std::atan((0.0053 + 0.0) / 0.15);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(alpha, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  // Tip centre: pivot + 0.15 m along the tilted axis.
  T.translation() = Eigen::Vector3d(0.15, 0.0, 0.0) + 0.15 * T.linear().col(0);
  ContactRequest req;
  req.max_contacts = 64;
  const ContactResult r = query_.Query(I_, T, req);
  ASSERT_TRUE(r.in_collision);
  bool plus_side = false;
  bool minus_side = false;
  for (const ContactPoint& c : r.contacts) {
    if (c.normal_world.y() < -0.99 && c.position_world_m.x() > 0.2) plus_side = true;
    if (c.normal_world.y() > 0.99 && c.position_world_m.x() < 0.05) minus_side = true;
    EXPECT_GT(c.depth_m, 0.0);
    EXPECT_LT(c.depth_m, 0.002);
  }
  EXPECT_TRUE(plus_side);
  EXPECT_TRUE(minus_side);
}

// Issue 13 §1: every plank pair's normal is a tube-surface normal, never a plank's side face (FCL's
// box-box returned the side face of a pair one pitch apart, 85-89 deg from the wall, as the deepest).
TEST_F(ContactQueryTest, TiltedMouthEdgeContactIsNotASideFace) {
  const Eigen::Isometry3d T = Issue13Pose();
  const testing::AnalyticFeature rim = testing::AnalyticMouthRimOnInner(scene_, T);
  ASSERT_TRUE(rim.present);
  ASSERT_GT(rim.depth_m, 0.0019);
  ContactRequest all;
  all.max_contacts = 64;
  for (const ContactRequest& req : {ContactRequest(), all}) {
    const ContactResult r = query_.Query(I_, T, req);
    ASSERT_TRUE(r.in_collision);
    EXPECT_NEAR(r.max_depth_m, rim.depth_m, 1e-4);
    EXPECT_LE(AngleDeg(r.closest_normal_world, rim.normal_O), 3.0);
    EXPECT_LE(testing::DistanceToOuterWall(scene_, r.closest_point_world_m), r.max_depth_m);
    EXPECT_LE(testing::DistanceToInnerWall(scene_, T, r.closest_point_world_m), r.max_depth_m);
    for (const ContactPoint& c : r.contacts) {
      // Local mouth-edge normal at the contact's azimuth: from the rim point towards the inner axis.
      const double phi = std::atan2(c.position_world_m.z(), c.position_world_m.y());
      const Eigen::Vector3d p(0.0, scene_.outer_bore_radius_m() * std::cos(phi),
                              scene_.outer_bore_radius_m() * std::sin(phi));
      const Eigen::Vector3d w = p - T.translation();
      const Eigen::Vector3d local = -(w - w.dot(T.linear().col(0)) * T.linear().col(0)).normalized();
      // A facet normal is within half a pitch of the radial direction at its plank's angle, and the
      // contact's azimuth within half a pitch of that angle: one pitch (5.6 deg) plus slack.
      EXPECT_LE(AngleDeg(c.normal_world, local), 360.0 / 64.0 + 0.4)
          << "plank pair " << c.outer_plank << "/" << c.inner_plank << " depth " << c.depth_m;
      EXPECT_LE(testing::DistanceToOuterWall(scene_, c.position_world_m), c.depth_m);
      EXPECT_LE(testing::DistanceToInnerWall(scene_, T, c.position_world_m), c.depth_m);
    }
  }
}

TEST_F(ContactQueryTest, InsertedAndFreeTestsNoPair) {
  const ContactResult r = query_.Query(I_, Translation(0.4, 0.002, -0.002));
  EXPECT_FALSE(r.in_collision);
  EXPECT_EQ(r.narrow_phase_pairs, 0);
}

TEST_F(ContactQueryTest, OuterWallInsideTheInnerPipesHollow) {
  // 65 mm off axis the outer wall enters the inner pipe's hollow; the tip is 1.5 mm past the mouth.
  const ContactResult r = query_.Query(I_, Translation(0.0015, 0.0, 0.065));
  ASSERT_TRUE(r.in_collision);
  EXPECT_NEAR(r.max_depth_m, 0.0015, 1e-9);
  EXPECT_NEAR(r.contacts[0].normal_world.x(), -1.0, 1e-9);
}

TEST_F(ContactQueryTest, PadContactReported) {
  EXPECT_FALSE(query_.Query(I_, Translation(0.499, 0.0, 0.0)).pad_contact);
  EXPECT_TRUE(query_.Query(I_, Translation(0.5005, 0.0, 0.0)).pad_contact);
  EXPECT_TRUE(query_.Query(I_, Translation(0.5005, 0.004, 0.0)).pad_contact);
  ContactRequest no_pad;
  no_pad.check_pad = false;
  EXPECT_FALSE(query_.Query(I_, Translation(0.5005, 0.0, 0.0), no_pad).pad_contact);
}

TEST_F(ContactQueryTest, ContactCapKeepsTheDeepest) {
  ContactRequest all;
  all.max_contacts = 1024;
  ContactRequest two;
  two.max_contacts = 2;
  const Eigen::Isometry3d T = Translation(0.0015, 0.03, 0.004);
  const ContactResult full = query_.Query(I_, T, all);
  const ContactResult capped = query_.Query(I_, T, two);
  ASSERT_GT(full.contacts.size(), 2u);
  ASSERT_EQ(capped.contacts.size(), 2u);
  EXPECT_DOUBLE_EQ(capped.max_depth_m, full.max_depth_m);
  EXPECT_GE(capped.contacts[1].depth_m, full.contacts[1].depth_m - 1e-12);
  EXPECT_LT(capped.narrow_phase_pairs, full.narrow_phase_pairs);
  for (size_t i = 1; i < full.contacts.size(); ++i) {
    EXPECT_LE(full.contacts[i].depth_m, full.contacts[i - 1].depth_m);
  }
}

// A request whose cap exceeds every candidate pair (ContactQueryFeatures asks for 1024) resolves the
// candidates without the branch and bound's heaps; the same contacts must come out as from the
// branch and bound asked for exactly that many, bit for bit, over random tilted and parallel poses
// of every phase (both paths see the same candidates, so a culling or ordering slip shows here).
TEST_F(ContactQueryTest, EveryPairPathEqualsTheBranchAndBound) {
  std::mt19937_64 rng(20261222);
  ContactRequest all;
  all.max_contacts = 1024;
  ContactResult every;
  ContactResult bounded;
  int compared = 0;
  int multi = 0;
  constexpr int kPoses = testing::SoakCount(4000, 1000);
  for (int i = 0; i < kPoses; ++i) {
    const int phase = i % 3;  // 0, 1: RandomTiltedPose's tip-rim and mouth-edge poses; 2: parallel, pressed
    Eigen::Isometry3d T_O_I;
    if (phase < 2) {
      T_O_I = testing::RandomTiltedPose(scene_, phase, 5.0 * M_PI / 180.0, rng);
    } else {
      std::uniform_real_distribution<double> x(-0.01, 0.4);
      std::uniform_real_distribution<double> angle(-M_PI, M_PI);
      std::uniform_real_distribution<double> press(-1e-4, 2e-3);
      const double r = scene_.outer_bore_radius_m() - scene_.inner_outer_radius_m() + press(rng);
      const double a = angle(rng);
      T_O_I = Translation(x(rng), r * std::cos(a), r * std::sin(a));
    }
    const Eigen::Isometry3d T_W_O = RandomRigid(rng);
    query_.Query(T_W_O, T_W_O * T_O_I, all, &every);
    if (!every.in_collision) continue;
    ContactRequest capped;
    capped.max_contacts = static_cast<int>(every.contacts.size());
    query_.Query(T_W_O, T_W_O * T_O_I, capped, &bounded);
    ++compared;
    multi += every.contacts.size() > 1;
    const std::string where = "pose " + std::to_string(i) + " phase " + std::to_string(phase);
    ASSERT_EQ(bounded.contacts.size(), every.contacts.size()) << where;
    for (size_t k = 0; k < every.contacts.size(); ++k) {
      const ContactPoint& a = every.contacts[k];
      const ContactPoint& b = bounded.contacts[k];
      ASSERT_EQ(a.outer_plank, b.outer_plank) << where << " contact " << k;
      ASSERT_EQ(a.inner_plank, b.inner_plank) << where << " contact " << k;
      ASSERT_EQ(a.depth_m, b.depth_m) << where << " contact " << k;
      for (int c = 0; c < 3; ++c) {
        ASSERT_EQ(a.position_world_m[c], b.position_world_m[c]) << where << " contact " << k;
        ASSERT_EQ(a.normal_world[c], b.normal_world[c]) << where << " contact " << k;
      }
    }
    EXPECT_EQ(bounded.closest_point_world_m, every.closest_point_world_m) << where;
    EXPECT_EQ(bounded.pad_contact, every.pad_contact) << where;
  }
  EXPECT_GE(compared, kPoses / 3);
  EXPECT_GE(multi, compared / 4);  // most poses touch along several plank pairs
  std::printf("every-pair path vs branch and bound: %d poses in contact compared, %d with several contacts\n", compared,
              multi);
}

TEST_F(ContactQueryTest, RejectsBadInput) {
  Eigen::Isometry3d bad = Translation(0.1, std::nan(""), 0.0);
  try {
    query_.Query(I_, bad);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("T_world_inner"), std::string::npos) << e.what();
  }
  Eigen::Isometry3d sheared = Eigen::Isometry3d::Identity();
  sheared.linear()(0, 1) = 0.5;
  EXPECT_THROW(query_.Query(sheared, I_), std::invalid_argument);
  ContactRequest req;
  req.max_contacts = 0;
  try {
    query_.Query(I_, I_, req);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("max_contacts"), std::string::npos);
  }
  EXPECT_THROW(query_.Query(I_, I_, ContactRequest(), nullptr), std::invalid_argument);
}

// The query's own pair resolution against FCL's box-box, which it replaced: wherever FCL's axis is the
// query's (FCL differs only where it picks a plank side face or prefers a face axis by its 1.05
// factor), depths agree to rounding, and so do contact points on the bore and outer surfaces.
// Parallel pipes pressed on the wall, the rim face or the bore edge, with random roll.
TEST_F(ContactQueryTest, PairContactsMatchFclBoxBoxWhereTheAxesAgree) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const TubePlanks& outer = scene_.outer_planks();
  const TubePlanks& inner = scene_.inner_planks();
  const auto outer_box = std::make_shared<fcl::Boxd>(2.0 * outer.half_extents_m);
  const auto inner_box = std::make_shared<fcl::Boxd>(2.0 * inner.half_extents_m);
  const fcl::CollisionRequestd request(4, true);
  ContactRequest all;
  all.max_contacts = 1024;
  int agreeing = 0;
  for (int i = 0; i < 300; ++i) {
    const double tip = i % 3 == 0 ? 0.002 * u01(rng) : 0.003 + 0.4 * u01(rng);
    const double d = i % 3 == 0 ? 0.03 * u01(rng) + 0.006 : scene_.radial_clearance_m() + 0.0015 * u01(rng);
    const double phi = 2.0 * M_PI * u01(rng);
    Eigen::Isometry3d T = Translation(tip, d * std::cos(phi), d * std::sin(phi));
    T.linear() = Eigen::AngleAxisd(2.0 * M_PI * u01(rng), Eigen::Vector3d::UnitX()).toRotationMatrix();
    const ContactResult r = query_.Query(I_, T, all);
    for (const ContactPoint& c : r.contacts) {
      fcl::CollisionResultd fr;
      fcl::collide(outer_box.get(), outer.T_pipe_plank[static_cast<size_t>(c.outer_plank)], inner_box.get(),
                   T * inner.T_pipe_plank[static_cast<size_t>(c.inner_plank)], request, fr);
      ASSERT_TRUE(fr.isCollision());
      std::vector<fcl::Contactd> fc;
      fr.getContacts(fc);
      if (fc.front().normal.normalized().dot(c.normal_world) < 1.0 - 1e-9) continue;
      double deepest = -1.0;
      for (const fcl::Contactd& k : fc) deepest = std::max(deepest, k.penetration_depth);
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      int tied = 0;
      for (const fcl::Contactd& k : fc) {
        if (k.penetration_depth >= deepest - 1e-6) {
          sum += k.pos;
          ++tied;
        }
      }
      ++agreeing;
      EXPECT_NEAR(c.depth_m, deepest, 1e-9);
      // A rolled tip face on the rim face clips to a polygon of up to eight vertices, which FCL culls
      // to four: the centroids then differ (both lie on the face); radial patches clip to four.
      if (std::abs(c.normal_world.x()) > 0.5) continue;
      EXPECT_LE((c.position_world_m - sum / tied).norm(), 1e-9)
          << "pose " << i << " pair " << c.outer_plank << "/" << c.inner_plank;
    }
  }
  EXPECT_GE(agreeing, 1000);
}

// The oracle comparison: >= 1000 random poses over all phases, inner axis parallel to the outer
// axis (with random roll about it and a random world pose of the outer pipe).
// Tessellation band: both tubes are 64-gons whose apothems are the true radii, so their surfaces
// lie up to R(1/cos(pi/64) - 1) <= 85 um outside the true circles; we allow 0.2 mm.
// Penetration depths up to 3 mm are covered: beyond that the pairwise plank depth is capped by the
// plank's in-plane overlap (never reached: the impedance model holds penetration under 2 mm).
TEST_F(ContactQueryTest, AgreesWithAnalyticTubesOverRandomPoses) {
  constexpr double kBand_m = 2e-4;
  constexpr double kDepthTol_m = 5e-4;
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const double c = scene_.radial_clearance_m();
  const double rb = scene_.outer_bore_radius_m();
  const double ro = scene_.outer_surface_radius_m();
  const double ao = scene_.inner_outer_radius_m();
  int phase_counts[6] = {0, 0, 0, 0, 0, 0};
  int compared = 0;
  int colliding = 0;
  double worst_depth_err = 0.0;
  double worst_normal_deg = 0.0;
  ContactResult r;
  for (int i = 0; i < 1800; ++i) {
    const int phase = i % 6;
    double tip = 0.0;
    double d = 0.0;
    switch (phase) {
      case 0:  // free approach, anywhere in front of the mouth
        tip = -0.3 * u01(rng);
        d = 0.15 * u01(rng);
        break;
      case 1:  // tip on the rim face
        tip = 0.003 * u01(rng);
        d = rb - ao + 0.001 + (ro + ao - rb - 0.002) * u01(rng);
        break;
      case 2:  // tip at the bore edge
        tip = 0.003 * u01(rng);
        d = c - 0.001 + 0.004 * u01(rng);
        break;
      case 3:  // inserted, near or pressed on the wall
        tip = 0.01 + 0.48 * u01(rng);
        d = c - 0.002 + 0.005 * u01(rng);
        break;
      case 4:  // inserted and free
        tip = 0.01 + 0.48 * u01(rng);
        d = (c - 1e-4) * u01(rng);
        break;
      default:  // beside the pipe or straddling its wall, tip near the mouth
        tip = -0.002 + 0.005 * u01(rng);
        d = rb + 0.1 * u01(rng);
        break;
    }
    const double phi = 2.0 * M_PI * u01(rng);
    const double roll = (i % 2 == 0) ? 0.0 : 2.0 * M_PI * u01(rng);
    const testing::AnalyticContact truth = testing::AnalyticTubeContact(scene_, tip, d);
    if (truth.signed_depth_m > 0.003) continue;  // outside the covered depth range (see above)
    ++phase_counts[phase];
    Eigen::Isometry3d T_O_I = Translation(tip, d * std::cos(phi), d * std::sin(phi));
    T_O_I.linear() = Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()).toRotationMatrix();
    const Eigen::Isometry3d T_W_O = RandomRigid(rng);
    query_.Query(T_W_O, T_W_O * T_O_I, ContactRequest(), &r);
    ++compared;
    if (std::abs(truth.signed_depth_m) <= kBand_m) continue;  // inside the tessellation band
    const bool expect = truth.signed_depth_m > 0.0;
    ASSERT_EQ(r.in_collision, expect) << "phase " << phase << " tip " << tip << " offset " << d << " analytic depth "
                                      << truth.signed_depth_m;
    if (!expect) continue;
    ++colliding;
    const double err = std::abs(r.max_depth_m - truth.signed_depth_m);
    worst_depth_err = std::max(worst_depth_err, err);
    EXPECT_LE(err, kDepthTol_m) << "phase " << phase << " tip " << tip << " offset " << d;
    // Normal of the deepest contact against the analytic push-out direction, where it is unique.
    if (std::abs(truth.axial_depth_m - truth.radial_depth_m) > 3e-4) {
      Eigen::Vector3d n_O = T_W_O.linear().transpose() * r.contacts[0].normal_world;
      Eigen::Vector3d expected_O;
      if (truth.axial) {
        expected_O = Eigen::Vector3d((truth.axial_depth_m == tip) ? -1.0 : 1.0, 0.0, 0.0);
      } else {
        const Eigen::Vector3d radial(0.0, std::cos(phi), std::sin(phi));
        expected_O = ((truth.radial_depth_m == d + ao - rb) ? -1.0 : 1.0) * radial;
      }
      const double deg = std::acos(std::clamp(n_O.dot(expected_O), -1.0, 1.0)) * 180.0 / M_PI;
      worst_normal_deg = std::max(worst_normal_deg, deg);
      // A plank face normal is within half a plank pitch (2.8 deg) of the radial direction.
      EXPECT_LE(deg, 180.0 / 64.0 + 0.1) << "phase " << phase << " tip " << tip << " offset " << d;
    }
  }
  EXPECT_GE(compared, 1000);
  EXPECT_GE(colliding, 300);
  for (int p = 0; p < 6; ++p) EXPECT_GE(phase_counts[p], 100) << "phase " << p;
  std::printf("[oracle] compared %d poses, %d colliding; worst depth error %.1f um, worst normal %.2f deg\n", compared,
              colliding, worst_depth_err * 1e6, worst_normal_deg);
}

// Tilted inner pipe (issue 13 §1): tilts up to 5 deg, random roll and world pose, against the two
// local features of analytic_tubes.hpp. Phase 0 leans the pipe towards the wall its tip presses
// (tip-rim contacts); phase 1 crosses the mouth leaning away from the wall its surface presses on
// the mouth rim (mouth-edge contacts, the tip often pressing the opposite wall: two-point contact;
// with a small tilt both features lie on one wall).
// The deepest contact must match the deeper feature in depth (0.1 mm) and, where one feature is
// deeper by 0.3 mm, in normal (3 deg); with a larger cap every feature deeper than the band must be
// matched by a contact; every contact point must lie between the two walls (within its depth plus
// the tessellation band of both).
TEST_F(ContactQueryTest, AgreesWithAnalyticTiltedTubesOverRandomPoses) {
  constexpr double kBand_m = 2e-4;
  constexpr double kDepthTol_m = 1e-4;
  constexpr double kNormalTolDeg = 3.0;
  constexpr double kMaxTiltRad = 5.0 * M_PI / 180.0;
  std::mt19937_64 rng(20261215);
  ContactRequest all;
  all.max_contacts = 1024;  // every touching plank pair
  int counts[2] = {0, 0};
  int colliding[2] = {0, 0};
  int two_point = 0;
  double worst_depth_err = 0.0;
  double worst_normal_deg = 0.0;
  double worst_point_m = 0.0;
  ContactResult r;
  ContactResult full;
  // 1000 poses under sanitizers (the same distribution, a third of the cost): test_util.hpp, SoakCount.
  constexpr int kPoses = testing::SoakCount(3000, 1000);
  for (int i = 0; i < kPoses; ++i) {
    const int phase = i % 2;  // 0: tip-rim poses, 1: mouth-edge poses (RandomTiltedPose)
    const Eigen::Isometry3d T_O_I = testing::RandomTiltedPose(scene_, phase, kMaxTiltRad, rng);
    const testing::AnalyticFeature tip = testing::AnalyticTipRimOnBore(scene_, T_O_I);
    const testing::AnalyticFeature mouth = testing::AnalyticMouthRimOnInner(scene_, T_O_I);
    if (!tip.present || !mouth.present) continue;
    if (tip.depth_m > 0.003 || mouth.depth_m > 0.003) continue;  // the covered depth range
    const testing::AnalyticFeature& deeper = tip.depth_m >= mouth.depth_m ? tip : mouth;
    const testing::AnalyticFeature& other = tip.depth_m >= mouth.depth_m ? mouth : tip;
    ++counts[phase];
    const Eigen::Isometry3d T_W_O = RandomRigid(rng);
    const Eigen::Isometry3d T_W_I = T_W_O * T_O_I;
    query_.Query(T_W_O, T_W_I, ContactRequest(), &r);
    const std::string where = "phase " + std::to_string(phase) + " pose " + std::to_string(i) + " tip depth " +
                              std::to_string(tip.depth_m) + " mouth depth " + std::to_string(mouth.depth_m);
    if (std::abs(deeper.depth_m) <= kBand_m) continue;  // inside the tessellation band
    const bool expect = deeper.depth_m > 0.0;
    ASSERT_EQ(r.in_collision, expect) << where;
    if (!expect) continue;
    ++colliding[phase];
    const double err = std::abs(r.max_depth_m - deeper.depth_m);
    worst_depth_err = std::max(worst_depth_err, err);
    EXPECT_LE(err, kDepthTol_m) << where;
    const Eigen::Matrix3d R_O_W = T_W_O.linear().transpose();
    if (deeper.depth_m - other.depth_m > 3e-4) {
      const double deg = AngleDeg(R_O_W * r.closest_normal_world, deeper.normal_O);
      worst_normal_deg = std::max(worst_normal_deg, deg);
      EXPECT_LE(deg, kNormalTolDeg) << where;
    }
    query_.Query(T_W_O, T_W_I, all, &full);
    for (const ContactPoint& cp : full.contacts) {
      const Eigen::Vector3d p_O = T_W_O.inverse(Eigen::Isometry) * cp.position_world_m;
      const double off =
          std::max(testing::DistanceToOuterWall(scene_, p_O), testing::DistanceToInnerWall(scene_, T_O_I, p_O)) -
          cp.depth_m;
      worst_point_m = std::max(worst_point_m, off);
      EXPECT_LE(off, kBand_m) << where << " plank pair " << cp.outer_plank << "/" << cp.inner_plank;
    }
    // Two-point contact: the features press opposite walls (on one wall the plank pairs along the
    // pipe report the deeper one).
    if (other.depth_m > kBand_m && tip.normal_O.dot(mouth.normal_O) < 0.0) {
      ++two_point;
      for (const testing::AnalyticFeature* f : {&tip, &mouth}) {
        bool matched = false;
        for (const ContactPoint& cp : full.contacts) {
          matched = matched || (AngleDeg(R_O_W * cp.normal_world, f->normal_O) <= kNormalTolDeg &&
                                std::abs(cp.depth_m - f->depth_m) <= kDepthTol_m);
        }
        EXPECT_TRUE(matched) << where << (f == &tip ? ": tip" : ": mouth") << " contact not reported";
      }
    }
  }
  for (int p = 0; p < 2; ++p) {
    EXPECT_GE(counts[p], testing::ScaledMinimum(1000, kPoses, 3000)) << "phase " << p;
    EXPECT_GE(colliding[p], testing::ScaledMinimum(500, kPoses, 3000)) << "phase " << p;
  }
  EXPECT_GE(two_point, testing::ScaledMinimum(50, kPoses, 3000));
  std::printf(
      "[oracle, tilted] %d tip + %d mouth-edge poses, %d + %d colliding, %d two-point; worst depth error "
      "%.1f um, worst normal %.2f deg, worst contact point %.1f um beyond its depth\n",
      counts[0], counts[1], colliding[0], colliding[1], two_point, worst_depth_err * 1e6, worst_normal_deg,
      worst_point_m * 1e6);
}

}  // namespace
}  // namespace hapticsim
