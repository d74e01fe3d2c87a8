// Physical requirements of the handle dynamics (issue 3, section 1): free coaxial insertion, bounded
// penetration into the rim face and the bore wall with a resisting normal force, Coulomb friction
// when dragged, immediate release when moving away, no tunnelling at the highest reachable speed.
#include <gtest/gtest.h>

#include "test_util.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include "hapticsim/dynamics/handle_dynamics.hpp"

namespace hapticsim {
namespace {

using hapticsim::testing::ExpectInvalid;

constexpr double kMaxForce = 50.0;         // the task's default max_action_force_n, per axis
constexpr double kPenetrationTol = 0.002;  // the bound (2 mm)

class HandleDynamicsTest : public ::testing::Test {
 protected:
  PipeScene scene_;
  HandleDynamics dyn_{scene_};
  const Eigen::Isometry3d I_ = Eigen::Isometry3d::Identity();

  HandleState At(double x, double y, double z) const {
    HandleState s;
    s.position_m = Eigen::Vector3d(x, y, z);
    return s;
  }
  HandleTickOutput Tick(HandleState& s, const Eigen::Vector3d& f) const {
    HandleTickOutput o;
    dyn_.Tick(s, I_, f, &o);
    return o;
  }
};

// Pressing with `force` from `start` for `ticks`: peak depth (impact included), the depth and the
// mean contact force over the last `window` ticks (an even window: see the limit-cycle note below).
struct PressSummary {
  double peak_depth_m = 0.0;
  double steady_depth_m = 0.0;
  Eigen::Vector3d mean_force_n = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  bool attractive = false;  // any tick whose contact force pulled towards the surface
  int contact_ticks = 0;
};

PressSummary Press(const HandleDynamics& dyn, HandleState& s, const Eigen::Vector3d& force, int ticks,
                   int window = 200) {
  PressSummary r;
  HandleTickOutput o;
  const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
  for (int t = 0; t < ticks; ++t) {
    dyn.Tick(s, I, force, &o);
    r.peak_depth_m = std::max(r.peak_depth_m, o.depth_m);
    if (o.in_collision) {
      ++r.contact_ticks;
      r.normal = o.detection_normal_world;
      if (o.contact_force_n.dot(o.detection_normal_world) < -1e-9) r.attractive = true;
    }
    if (t >= ticks - window) {
      r.steady_depth_m = std::max(r.steady_depth_m, o.depth_m);
      r.mean_force_n += o.contact_force_n / window;
    }
  }
  return r;
}

TEST_F(HandleDynamicsTest, ParamsValidateNamesFieldAndValue) {
  HandleDynamicsParams p;
  EXPECT_NO_THROW(p.Validate());
  p.mass_kg = 0.0;
  ExpectInvalid([&] { p.Validate(); }, "mass_kg");
  p = HandleDynamicsParams();
  p.damping_n_s_per_m = -1.0;
  EXPECT_THROW(p.Validate(), std::invalid_argument);
  p = HandleDynamicsParams();
  p.dt_s = std::nan("");
  EXPECT_THROW(p.Validate(), std::invalid_argument);
  p = HandleDynamicsParams();
  p.contact.stiffness_n_per_m = -5.0;
  ExpectInvalid([&] { p.Validate(); }, "contact.stiffness_n_per_m");
  p = HandleDynamicsParams();
  p.request.max_contacts = 0;
  EXPECT_THROW(p.Validate(), std::invalid_argument);
  EXPECT_THROW(HandleDynamics(scene_, p), std::invalid_argument);
}

TEST_F(HandleDynamicsTest, ValidateRefusesZeroDampingAndAnUnstableIntegrator) {
  HandleDynamicsParams p;
  p.damping_n_s_per_m = 0.0;  // unbounded top speed
  ExpectInvalid([&] { p.Validate(); }, "damping_n_s_per_m: must be > 0, got 0");
  // The defaults: K_c·dt²/m + 2·(b_h + B_c)·dt/m = 0.1 + 1.2, well inside the limit of 4.
  p = HandleDynamicsParams();
  EXPECT_NO_THROW(p.Validate());
  // omega·dt = sqrt(K_c/m)·dt past 2: a stiffer wall (or a lighter handle, a longer tick) diverges.
  p.contact.stiffness_n_per_m = 1e7;  // K dt²/m = 5
  ExpectInvalid([&] { p.Validate(); }, "contact.stiffness_n_per_m");
  ExpectInvalid([&] { p.Validate(); }, "omega·dt = 2.2360679774997");
  p = HandleDynamicsParams();
  p.dt_s = 0.01;  // 10 + 12
  ExpectInvalid([&] { p.Validate(); }, "dt_s: the integrator is unstable in contact");
  p = HandleDynamicsParams();
  p.contact.damping_n_s_per_m = 4000.0;  // 0.1 + 2·2.1 = 4.3: the damper overshoots
  ExpectInvalid([&] { p.Validate(); }, "contact.damping_n_s_per_m");
  ExpectInvalid([&] { p.Validate(); }, ", must be < 4 (omega·dt = 0.3162277");
  p.contact.damping_n_s_per_m = 3600.0;  // 0.1 + 2·1.9 = 3.9: stable
  EXPECT_NO_THROW(p.Validate());
  EXPECT_NO_THROW(HandleDynamics(scene_, p));
}

TEST_F(HandleDynamicsTest, NonFiniteInputsThrowAndLeaveStateUntouched) {
  HandleState s = At(0.2, 0.0, 0.0);
  s.velocity_m_per_s = Eigen::Vector3d(0.1, 0.0, 0.0);
  const HandleState before = s;
  HandleTickOutput o;
  EXPECT_THROW(dyn_.Tick(s, I_, Eigen::Vector3d(std::nan(""), 0, 0), &o), std::invalid_argument);
  EXPECT_THROW(dyn_.Tick(s, I_, Eigen::Vector3d(0, INFINITY, 0), &o), std::invalid_argument);
  Eigen::Isometry3d bad = I_;
  bad.linear() *= 2.0;
  EXPECT_THROW(dyn_.Tick(s, bad, Eigen::Vector3d::Zero(), &o), std::invalid_argument);
  EXPECT_EQ(s.position_m, before.position_m);
  EXPECT_EQ(s.velocity_m_per_s, before.velocity_m_per_s);
  EXPECT_FALSE(s.impedance.has_previous);
  HandleState nan_state = At(std::nan(""), 0, 0);
  EXPECT_THROW(dyn_.Tick(nan_state, I_, Eigen::Vector3d::Zero(), &o), std::invalid_argument);
}

TEST_F(HandleDynamicsTest, FreeMotionIsSemiImplicitEuler) {
  const HandleDynamicsParams& p = dyn_.params();
  HandleState s = At(-0.3, 0.0, 0.0);
  s.velocity_m_per_s = Eigen::Vector3d(0.1, 0.0, 0.0);
  const Eigen::Vector3d f(10.0, -4.0, 2.0);
  const HandleTickOutput o = Tick(s, f);
  EXPECT_FALSE(o.in_collision);
  EXPECT_TRUE(o.contact_force_n.isZero());
  const Eigen::Vector3d v =
      Eigen::Vector3d(0.1, 0, 0) + (f - p.damping_n_s_per_m * Eigen::Vector3d(0.1, 0, 0)) / p.mass_kg * p.dt_s;
  EXPECT_EQ(s.velocity_m_per_s, v);
  EXPECT_EQ(s.position_m, Eigen::Vector3d(-0.3, 0.0, 0.0) + v * p.dt_s);
  EXPECT_TRUE(s.T_world_inner().linear().isIdentity());
  EXPECT_EQ(s.T_world_inner().translation(), s.position_m);
}

// 1. A coaxial pipe pushed along +x with the maximum force slides from in front of the mouth to the
// pad without any contact force.
TEST_F(HandleDynamicsTest, AlignedPipeSlidesInWithZeroContactForce) {
  HandleState s = At(-0.1, 0.0, 0.0);
  bool reached = false;
  int t = 0;
  for (; t < 5000 && !reached; ++t) {
    const HandleTickOutput o = Tick(s, Eigen::Vector3d(kMaxForce, 0, 0));
    ASSERT_FALSE(o.in_collision) << "tick " << t;
    ASSERT_EQ(o.contact_force_n, Eigen::Vector3d::Zero()) << "tick " << t;
    reached = o.pad_contact;
  }
  EXPECT_TRUE(reached);
  std::printf("coaxial insertion: pad reached after %d ticks (%.3f s)\n", t, t * dyn_.params().dt_s);
  EXPECT_GT(s.position_m.x(), 0.49);
}

// 2a. Rim face: tip in front of the mouth 30 mm off axis, +x at the maximum force.
TEST_F(HandleDynamicsTest, RimFacePenetrationBoundedAndNormalForceResists) {
  HandleState s = At(-0.05, 0.03, 0.0);
  const Eigen::Vector3d push(kMaxForce, 0, 0);
  const PressSummary r = Press(dyn_, s, push, 1500);
  std::printf("rim face, %.0f N: peak penetration %.4f mm (impact), steady %.4f mm, mean force (%.3f, %.3f, %.3f) N\n",
              kMaxForce, r.peak_depth_m * 1e3, r.steady_depth_m * 1e3, r.mean_force_n.x(), r.mean_force_n.y(),
              r.mean_force_n.z());
  ASSERT_GT(r.contact_ticks, 1000);
  EXPECT_GT(r.peak_depth_m, 0.0);
  EXPECT_LE(r.peak_depth_m, kPenetrationTol);
  EXPECT_LE(r.steady_depth_m, kPenetrationTol);
  EXPECT_NEAR(r.normal.x(), -1.0, 1e-9);  // the rim face's normal faces the incoming pipe
  EXPECT_FALSE(r.attractive);
  // The normal part opposes the push and, at rest on average, balances it.
  EXPECT_LT(r.mean_force_n.dot(push), 0.0);
  EXPECT_NEAR(r.mean_force_n.x(), -kMaxForce, 0.5);
  EXPECT_LT(s.position_m.x(), kPenetrationTol);  // still in front of the rim
}

// 2b. Bore wall: inserted 0.2 m, pushed sideways with the maximum force.
TEST_F(HandleDynamicsTest, BoreWallPenetrationBoundedAndNormalForceResists) {
  HandleState s = At(0.2, 0.0, 0.0);
  const Eigen::Vector3d push(0, kMaxForce, 0);
  const PressSummary r = Press(dyn_, s, push, 1500);
  std::printf("bore wall, %.0f N: peak penetration %.4f mm (impact), steady %.4f mm, mean force (%.3f, %.3f, %.3f) N\n",
              kMaxForce, r.peak_depth_m * 1e3, r.steady_depth_m * 1e3, r.mean_force_n.x(), r.mean_force_n.y(),
              r.mean_force_n.z());
  ASSERT_GT(r.contact_ticks, 1000);
  EXPECT_LE(r.peak_depth_m, kPenetrationTol);
  EXPECT_LE(r.steady_depth_m, kPenetrationTol);
  EXPECT_NEAR(r.normal.y(), -1.0, 1e-6);
  EXPECT_FALSE(r.attractive);
  EXPECT_LT(r.mean_force_n.dot(push), 0.0);
  EXPECT_NEAR(r.mean_force_n.y(), -kMaxForce, 0.5);
  EXPECT_NEAR(r.mean_force_n.x(), 0.0, 1e-6);
  EXPECT_LT(s.position_m.y(), scene_.radial_clearance_m() + kPenetrationTol);
}

// 2c. Dragged along the wall: sideways press + an axial force above the friction limit slides, the
// friction part opposes the drag with |F_f| = μ|F_n|; below the limit the pipe sticks.
TEST_F(HandleDynamicsTest, DragAlongWallFeelsCoulombFriction) {
  const double mu = dyn_.params().contact.friction_coefficient;
  HandleState s = At(0.1, 0.0, 0.0);
  Press(dyn_, s, Eigen::Vector3d(0, kMaxForce, 0), 300);
  const Eigen::Vector3d drag(40.0, kMaxForce, 0.0);  // 40 N > μ·50 N = 15 N
  double worst_ratio_error = 0.0;
  int sliding_ticks = 0;
  HandleTickOutput o;
  for (int t = 0; t < 800; ++t) {
    o = Tick(s, drag);
    ASSERT_TRUE(o.in_collision) << "tick " << t;
    if (t < 200) continue;  // settle into steady sliding
    const Eigen::Vector3d n = o.detection_normal_world;
    const Eigen::Vector3d fn = o.contact_force_n.dot(n) * n;
    const Eigen::Vector3d ff = o.contact_force_n - fn;
    ASSERT_GT(s.velocity_m_per_s.x(), 0.05) << "not sliding at tick " << t;
    EXPECT_LT(ff.dot(s.velocity_m_per_s), 0.0) << "friction must oppose the drag, tick " << t;
    EXPECT_GT(fn.dot(n), 0.0);
    worst_ratio_error = std::max(worst_ratio_error, std::abs(ff.norm() / fn.norm() - mu));
    ++sliding_ticks;
  }
  std::printf("sliding friction: worst | |F_f|/|F_n| - mu | = %.3g over %d ticks (mu = %.2f), v = %.4f m/s\n",
              worst_ratio_error, sliding_ticks, mu, s.velocity_m_per_s.x());
  // In proxy mode the tangential anchor offset is exactly μ·depth while slipping and, at a constant
  // depth on a flat plank face, x_dis is constant (no damping term): the ratio is μ up to the decay
  // of the transient, so 1% of μ is generous after 200 ticks (20 time constants m/b_h).
  EXPECT_LT(worst_ratio_error, 0.01 * mu);

  // Below the friction limit it sticks: 10 N axial < μ·50 N.
  HandleState st = At(0.1, 0.0, 0.0);
  Press(dyn_, st, Eigen::Vector3d(0, kMaxForce, 0), 300);
  const Eigen::Vector3d hold(10.0, kMaxForce, 0.0);
  Press(dyn_, st, hold, 200);
  const double x0 = st.position_m.x();
  double max_drift = 0.0;
  for (int t = 0; t < 1000; ++t) {
    o = Tick(st, hold);
    ASSERT_TRUE(o.in_collision);
    max_drift = std::max(max_drift, std::abs(st.position_m.x() - x0));
  }
  std::printf("stick at 10 N axial (limit %.1f N): max axial drift %.3g m over 1000 ticks\n", mu * kMaxForce,
              max_drift);
  EXPECT_LT(max_drift, 1e-5);  // sliding at 40 N covers ~0.12 m in the same time
}

// 3. Moving away releases at once: the first tick whose motion is away from the wall has δ_mov = 0
// and zero contact force while the pipe still touches.
// A pipe held against the wall settles: δ_mov stays 1 and the contact force equals the push every
// tick (no 0 / 2F chatter), at the static depth F/K_c = 50 N / 200 kN/m = 0.25 mm.
TEST_F(HandleDynamicsTest, PressedPipeSettlesWithoutChatter) {
  HandleState s = At(0.2, 0.0, 0.0);
  const Eigen::Vector3d push(0.0, kMaxForce, 0.0);
  HandleTickOutput o;
  for (int t = 0; t < 600; ++t) o = Tick(s, push);
  for (int t = 0; t < 100; ++t) {
    o = Tick(s, push);
    ASSERT_TRUE(o.in_collision);
    EXPECT_EQ(o.delta_mov, 1) << "tick " << t;
    EXPECT_NEAR(o.contact_force_n.y(), -kMaxForce, 0.05) << "tick " << t;
    EXPECT_NEAR(o.depth_m, kMaxForce / 200000.0, 1e-6) << "tick " << t;
  }
}

TEST_F(HandleDynamicsTest, MovingAwayReleasesAtOnce) {
  HandleState s = At(0.2, 0.0, 0.0);
  Press(dyn_, s, Eigen::Vector3d(0, kMaxForce, 0), 500);
  const Eigen::Vector3d away(0, -kMaxForce, 0);
  // The command acts through the integration of its tick, so the first tick that moves away is the next one.
  HandleTickOutput o = Tick(s, away);
  ASSERT_TRUE(o.in_collision);
  int released_ticks = 0;
  for (int t = 0; t < 100; ++t) {
    o = Tick(s, away);
    if (!o.in_collision) break;
    EXPECT_EQ(o.delta_mov, 0) << "tick " << t;
    EXPECT_EQ(o.contact_force_n, Eigen::Vector3d::Zero()) << "tick " << t;
    ++released_ticks;
  }
  EXPECT_GE(released_ticks, 1);  // it still touched on the first moving-away tick
  EXPECT_FALSE(o.in_collision);
  EXPECT_LT(s.velocity_m_per_s.y(), 0.0);
}

// 4. No tunnelling at the highest speed reachable under the maximum action force (F_max / b_h per
// axis, up to |v| = 0.43 m/s), into the rim face and into the bore wall, over 2000 ticks (500 under
// sanitizers, test_util.hpp SoakCount: the impact comes within the first 100 ticks, the rest is pressing).
TEST_F(HandleDynamicsTest, NoTunnellingAtMaximumReachableSpeed) {
  const int kTicks = testing::SoakCount(2000, 500);
  const double b = dyn_.params().damping_n_s_per_m;
  const double rb = scene_.outer_bore_radius_m();
  const double ro = scene_.outer_surface_radius_m();
  const double ao = scene_.inner_outer_radius_m();
  double worst_depth = 0.0;
  int cases = 0;
  // Rim face: tip 20 mm in front of the mouth, 30 mm off axis, heading +x with any lateral part.
  for (int a = -1; a <= 1; ++a) {
    for (int c = -1; c <= 1; ++c) {
      const Eigen::Vector3d f = kMaxForce * Eigen::Vector3d(1, a, c);
      HandleState s = At(-0.02, 0.03, 0.0);
      s.velocity_m_per_s = f / b;
      bool touched = false;
      for (int t = 0; t < kTicks; ++t) {
        const HandleTickOutput o = Tick(s, f);
        touched |= o.in_collision;
        worst_depth = std::max(worst_depth, o.depth_m);
        ASSERT_LE(o.depth_m, kPenetrationTol) << "rim case (" << a << ", " << c << ") tick " << t;
        // While the inner pipe's wall ring overlaps the rim annulus radially (by more than the
        // penetration tolerance), its tip cannot be past the rim face.
        const double d = std::hypot(s.position_m.y(), s.position_m.z());
        const bool over_rim = d + ao > rb + kPenetrationTol && d - ao < ro - kPenetrationTol;
        if (over_rim) {
          ASSERT_LE(s.position_m.x(), kPenetrationTol) << "rim case (" << a << ", " << c << ") tick " << t;
        }
      }
      EXPECT_TRUE(touched);
      ++cases;
    }
  }
  // Bore wall: inserted 0.2 m, coaxial, heading sideways (with or without an axial part).
  for (int a = 0; a <= 1; ++a) {
    for (int b1 = -1; b1 <= 1; ++b1) {
      for (int c = -1; c <= 1; ++c) {
        if (b1 == 0 && c == 0) continue;
        const Eigen::Vector3d f = kMaxForce * Eigen::Vector3d(a, b1, c);
        HandleState s = At(0.2, 0.0, 0.0);
        s.velocity_m_per_s = f / b;
        bool touched = false;
        for (int t = 0; t < kTicks; ++t) {
          const HandleTickOutput o = Tick(s, f);
          touched |= o.in_collision;
          worst_depth = std::max(worst_depth, o.depth_m);
          ASSERT_LE(o.depth_m, kPenetrationTol) << "wall case (" << a << ", " << b1 << ", " << c << ") tick " << t;
          // Never beyond the bore wall: the pipe's axis stays within the clearance (+ tolerance).
          const double d = std::hypot(s.position_m.y(), s.position_m.z());
          ASSERT_LE(d, rb - ao + kPenetrationTol) << "wall case (" << a << ", " << b1 << ", " << c << ") tick " << t;
        }
        EXPECT_TRUE(touched);
        EXPECT_GT(s.position_m.x(), 0.0);  // still inside the outer pipe
        ++cases;
      }
    }
  }
  std::printf("no tunnelling: %d cases x %d ticks, worst penetration %.4f mm\n", cases, kTicks, worst_depth * 1e3);
}

// 5. The benchmark's sustained-wall-contact scene: inserted 0.2 m, 50 N sideways, 5 N axial, 1 kHz.
TEST_F(HandleDynamicsTest, SustainedWallContactSceneBelowHalfMillimetre) {
  HandleState s = At(0.2, 0.0, 0.0);
  const PressSummary r = Press(dyn_, s, Eigen::Vector3d(5.0, 50.0, 0.0), 2000, 1000);
  std::printf(
      "sustained wall contact (50 N sideways, 5 N axial): peak %.4f mm, after settling %.4f mm, "
      "mean force (%.3f, %.3f, %.3f) N\n",
      r.peak_depth_m * 1e3, r.steady_depth_m * 1e3, r.mean_force_n.x(), r.mean_force_n.y(), r.mean_force_n.z());
  EXPECT_LE(r.steady_depth_m, 0.0005);
  EXPECT_GT(r.steady_depth_m, 0.0);
  EXPECT_NEAR(r.mean_force_n.x(), -5.0, 0.05);  // 5 N < μ·50 N: static friction holds the axial push
  EXPECT_NEAR(r.mean_force_n.y(), -50.0, 0.5);
  EXPECT_LT(s.position_m.x(), 0.2 + 0.002);
}

}  // namespace
}  // namespace hapticsim
