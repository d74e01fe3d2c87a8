// The pipe-insertion environment (issue 3, section 2, C++ side): observation layouts, reward,
// success/truncation, clipping, bad input, Reset's start check, determinism.
#include <gtest/gtest.h>

#include "test_util.hpp"

#include <array>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "hapticsim/env/pipe_insertion.hpp"
#include "hapticsim/impedance/contact_force.hpp"

namespace hapticsim {
namespace {

using hapticsim::testing::ExpectInvalid;
using hapticsim::testing::Translation;

StartState Start(const Eigen::Isometry3d& T_world_outer, double x, double y, double z) {
  StartState s;
  s.T_world_outer = T_world_outer;
  s.inner_tip_position_m = T_world_outer * Eigen::Vector3d(x, y, z);  // (x, y, z) in frame O
  return s;
}

PipeInsertionParams WithMode(ObsMode mode) {
  PipeInsertionParams p;
  p.obs_mode = mode;
  return p;
}

class PipeInsertionTest : public ::testing::Test {
 protected:
  PipeScene scene_;
};

TEST_F(PipeInsertionTest, ObservationDims) {
  EXPECT_EQ(ObservationDim(ObsMode::kForce), 8);
  EXPECT_EQ(ObservationDim(ObsMode::kVisual), 258);
  EXPECT_EQ(ObservationDim(ObsMode::kPosition), 2);
  EXPECT_EQ(kVisualObsDim, 258);
  EXPECT_THROW(ObservationDim(static_cast<ObsMode>(7)), std::invalid_argument);
  for (ObsMode m : {ObsMode::kForce, ObsMode::kVisual, ObsMode::kPosition}) {
    EXPECT_EQ(PipeInsertionTask(scene_, WithMode(m)).obs_dim(), ObservationDim(m));
  }
}

TEST_F(PipeInsertionTest, ParamsValidateNamesFieldAndValue) {
  auto message = [](const PipeInsertionParams& p) {
    try {
      p.Validate();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  PipeInsertionParams p;
  EXPECT_EQ(message(p), "");
  p.decision_period_ticks = 0;
  EXPECT_NE(message(p).find("decision_period_ticks"), std::string::npos);
  EXPECT_NE(message(p).find("0"), std::string::npos);
  p = PipeInsertionParams();
  p.max_episode_steps = -3;
  EXPECT_NE(message(p).find("max_episode_steps: must be >= 1, got -3"), std::string::npos) << message(p);
  p = PipeInsertionParams();
  p.max_action_force_n = 0.0;
  EXPECT_NE(message(p).find("max_action_force_n"), std::string::npos);
  p = PipeInsertionParams();
  p.reward_equal_tolerance_n = -1.0;
  EXPECT_NE(message(p).find("reward_equal_tolerance_n"), std::string::npos);
  p = PipeInsertionParams();
  p.dynamics.mass_kg = -2.0;
  EXPECT_NE(message(p).find("dynamics.mass_kg"), std::string::npos) << message(p);
  p = PipeInsertionParams();
  p.normal_estimator.num_rays = 1;
  EXPECT_NE(message(p).find("normal_estimator.num_rays"), std::string::npos) << message(p);
  p = PipeInsertionParams();
  p.visual.max_range_m = 0.0;
  EXPECT_NE(message(p).find("visual.max_range_m"), std::string::npos) << message(p);
  p = PipeInsertionParams();
  p.obs_mode = static_cast<ObsMode>(5);
  EXPECT_NE(message(p).find("obs_mode"), std::string::npos);
  EXPECT_THROW(PipeInsertionTask(scene_, p), std::invalid_argument);
}

// The task refuses an action scale whose top speed would cross the thinnest wall (5 mm) in one tick.
TEST_F(PipeInsertionTest, TunnellingTopSpeedIsRefused) {
  PipeInsertionParams p;
  EXPECT_NO_THROW(PipeInsertionTask(scene_, p));  // 0.43 mm per tick
  p.max_action_force_n = 600.0;                   // sqrt(3)·600/200 = 5.2 m/s: 5.2 mm per tick
  ExpectInvalid([&] { PipeInsertionTask task(scene_, p); }, "max_action_force_n, dynamics.damping_n_s_per_m");
  ExpectInvalid([&] { PipeInsertionTask task(scene_, p); }, "thinnest pipe wall (0.0050000000000000001 m)");
  p.max_action_force_n = 570.0;  // 4.94 mm per tick
  EXPECT_NO_THROW(PipeInsertionTask(scene_, p));
  p = PipeInsertionParams();
  p.dynamics.damping_n_s_per_m = 10.0;  // 8.7 m/s
  ExpectInvalid([&] { PipeInsertionTask task(scene_, p); }, "m per tick, not below the thinnest pipe wall");
}

// Depth = tip x in frame O, distance = tip distance from O's axis, for a translated outer pipe.
TEST_F(PipeInsertionTest, ObservationLayoutsAtKnownPose) {
  const Eigen::Isometry3d T_outer = Translation(0.3, 0.1, -0.05);
  const StartState start = Start(T_outer, -0.1, 0.003, 0.004);
  {
    const PipeInsertionTask task(scene_, WithMode(ObsMode::kForce));
    TaskState st;
    std::array<double, 8> obs;
    task.Reset(st, start, obs.data());
    for (int i = 0; i < 6; ++i) EXPECT_EQ(obs[i], 0.0);
    EXPECT_NEAR(obs[6], -0.1, 1e-12);
    EXPECT_NEAR(obs[7], 0.005, 1e-12);
    EXPECT_FALSE(st.done);
    EXPECT_EQ(st.steps, 0);
    EXPECT_EQ(st.handle.velocity_m_per_s, Eigen::Vector3d::Zero());
  }
  {
    const PipeInsertionTask task(scene_, WithMode(ObsMode::kPosition));
    TaskState st;
    std::array<double, 2> obs;
    task.Reset(st, start, obs.data());
    EXPECT_NEAR(obs[0], -0.1, 1e-12);
    EXPECT_NEAR(obs[1], 0.005, 1e-12);
  }
  {
    // Coaxial sensor 0.1 m in front of the mouth: ring 0 sees the pad through the bore.
    const PipeInsertionTask task(scene_, WithMode(ObsMode::kVisual));
    TaskState st;
    std::vector<double> obs(258);
    const StartState coaxial = Start(T_outer, -0.1, 0.0, 0.0);
    task.Reset(st, coaxial, obs.data());
    const VisualObservation expected =
        task.ray_caster().SenseVisual(T_outer, st.handle.T_world_inner(), task.params().visual);
    for (int r = 0; r < kVisualRays; ++r) {
      double one_hot = 0.0;
      for (int c = 0; c < 3; ++c) {
        const double v = obs[4 * r + c];
        EXPECT_TRUE(v == 0.0 || v == 1.0) << "row " << r;
        one_hot += v;
      }
      EXPECT_EQ(one_hot, 1.0) << "row " << r;
      for (int c = 0; c < 4; ++c) EXPECT_EQ(obs[4 * r + c], expected(r, c)) << "row " << r << " col " << c;
    }
    for (int k = 0; k < kVisualAzimuths; ++k) {
      EXPECT_EQ(obs[4 * k + static_cast<int>(RayHitType::kPad)], 1.0) << "ring 0 azimuth " << k;
      const double beta = 30.0 / 8.0 * M_PI / 180.0;
      EXPECT_NEAR(obs[4 * k + 3], 0.6 / std::cos(beta), 1e-3);
    }
    EXPECT_NEAR(obs[256], -0.1, 1e-12);
    EXPECT_NEAR(obs[257], 0.0, 1e-12);
  }
}

TEST_F(PipeInsertionTest, LateralDistanceLayoutReplacesTheScalarByItsComponents) {
  for (ObsMode m : {ObsMode::kForce, ObsMode::kVisual, ObsMode::kPosition}) {
    EXPECT_EQ(ObservationDim(m, DistanceObs::kLateral), ObservationDim(m) + 1);
  }
  EXPECT_THROW(ObservationDim(ObsMode::kForce, static_cast<DistanceObs>(5)), std::invalid_argument);
  PipeInsertionParams bad;
  bad.distance_obs = static_cast<DistanceObs>(5);
  EXPECT_THROW(bad.Validate(), std::invalid_argument);

  // Rotated outer pipe: the components are in frame O, not the world's.
  Eigen::Isometry3d T_outer = Translation(0.3, 0.1, -0.05);
  T_outer.linear() = Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const StartState start = Start(T_outer, -0.1, 0.03, -0.04);
  const std::array<double, 3> action = {0.8, -0.3, 0.2};
  for (ObsMode m : {ObsMode::kForce, ObsMode::kVisual, ObsMode::kPosition}) {
    PipeInsertionParams p = WithMode(m);
    const PipeInsertionTask scalar(scene_, p);
    p.distance_obs = DistanceObs::kLateral;
    const PipeInsertionTask lateral(scene_, p);
    ASSERT_EQ(lateral.obs_dim(), scalar.obs_dim() + 1);
    TaskState a, b;
    std::vector<double> oa(scalar.obs_dim()), ob(lateral.obs_dim());
    scalar.Reset(a, start, oa.data());
    lateral.Reset(b, start, ob.data());
    const int n = scalar.obs_dim() - 1;  // the scalar distance's index; everything before it is shared
    for (int step = 0; step < 30; ++step) {
      for (int i = 0; i < n; ++i) ASSERT_EQ(oa[i], ob[i]) << "mode " << static_cast<int>(m) << " index " << i;
      if (step == 0) {
        EXPECT_NEAR(ob[n], 0.03, 1e-12);
        EXPECT_NEAR(ob[n + 1], -0.04, 1e-12);
      }
      EXPECT_NEAR(std::hypot(ob[n], ob[n + 1]), oa[n], 1e-15);
      StepResult ra, rb;
      scalar.Step(a, action.data(), oa.data(), &ra);
      lateral.Step(b, action.data(), ob.data(), &rb);
      ASSERT_EQ(ra.reward, rb.reward);  // the layout changes what is observed, not the physics
      if (a.done) break;
    }
    // ObserveAs gives either layout from either task.
    std::vector<double> got(lateral.obs_dim());
    scalar.ObserveAs(a, m, DistanceObs::kLateral, got.data());
    std::vector<double> expected(lateral.obs_dim());
    lateral.Observe(b, expected.data());
    EXPECT_EQ(got, expected);
  }
}

TEST_F(PipeInsertionTest, ResetRejectsStartsInContactOrNonFinite) {
  const PipeInsertionTask task(scene_);
  TaskState st;
  std::array<double, 8> obs;
  const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
  // Inside the bore wall: 6 mm off axis with 5 mm clearance.
  try {
    task.Reset(st, Start(I, 0.2, 0.006, 0.0), obs.data());
    FAIL() << "expected a throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("start: the inner pipe starts in contact with the outer pipe"),
              std::string::npos)
        << e.what();
  }
  EXPECT_TRUE(st.done);                                                                         // untouched
  EXPECT_THROW(task.Reset(st, Start(I, 0.001, 0.03, 0.0), obs.data()), std::invalid_argument);  // in the rim
  EXPECT_THROW(task.Reset(st, Start(I, 0.5005, 0.0, 0.0), obs.data()), std::invalid_argument);  // on the pad
  StartState nan_start = Start(I, 0.2, 0.0, 0.0);
  nan_start.inner_tip_position_m.y() = std::nan("");
  EXPECT_THROW(task.Reset(st, nan_start, obs.data()), std::invalid_argument);
  StartState bad_pose = Start(I, 0.2, 0.0, 0.0);
  bad_pose.T_world_outer.linear() *= 1.5;
  EXPECT_THROW(task.Reset(st, bad_pose, obs.data()), std::invalid_argument);
  EXPECT_NO_THROW(task.Reset(st, Start(I, 0.2, 0.004, 0.0), obs.data()));
}

TEST_F(PipeInsertionTest, StepRejectsNonFiniteActionsAndStepAfterDone) {
  PipeInsertionParams p;
  p.max_episode_steps = 3;
  const PipeInsertionTask task(scene_, p);
  TaskState st;
  std::array<double, 8> obs;
  StepResult r;
  const double zero[3] = {0.0, 0.0, 0.0};
  EXPECT_THROW(task.Step(st, zero, obs.data(), &r), std::logic_error);  // never reset
  task.Reset(st, StartState(), obs.data());
  const TaskState before = st;
  const double inf = std::numeric_limits<double>::infinity();
  for (double bad : {std::nan(""), inf, -inf}) {
    const double action[3] = {0.5, bad, 0.0};
    try {
      task.Step(st, action, obs.data(), &r);
      FAIL() << "expected a throw";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("action: non-finite value"), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(st.steps, before.steps);
  EXPECT_EQ(st.handle.position_m, before.handle.position_m);
  for (int i = 0; i < 3; ++i) task.Step(st, zero, obs.data(), &r);
  EXPECT_TRUE(r.truncated);
  EXPECT_FALSE(r.terminated);
  EXPECT_TRUE(st.done);
  EXPECT_THROW(task.Step(st, zero, obs.data(), &r), std::logic_error);
}

TEST_F(PipeInsertionTest, OutOfRangeActionsAreClipped) {
  const PipeInsertionTask task(scene_);
  TaskState a;
  TaskState b;
  std::array<double, 8> obs_a;
  std::array<double, 8> obs_b;
  const StartState start = Start(Eigen::Isometry3d::Identity(), 0.2, 0.0, 0.0);
  task.Reset(a, start, obs_a.data());
  task.Reset(b, start, obs_b.data());
  const double wild[3] = {3.0, -7.0, 0.5};
  const double clipped[3] = {1.0, -1.0, 0.5};
  for (int i = 0; i < 10; ++i) {
    StepResult ra;
    StepResult rb;
    task.Step(a, wild, obs_a.data(), &ra);
    task.Step(b, clipped, obs_b.data(), &rb);
    EXPECT_EQ(obs_a, obs_b);
    EXPECT_EQ(ra.reward, rb.reward);
    EXPECT_EQ(ra.applied_force_n, Eigen::Vector3d(50.0, -50.0, 25.0));
    EXPECT_EQ(ra.applied_force_n, rb.applied_force_n);
  }
}

// Aligned push from in front of the mouth: no contact at any tick, success (terminated) with
// reward 1 (Eq. 11 gives 0 for equal zero forces).
TEST_F(PipeInsertionTest, AlignedInsertionSucceedsWithoutContact) {
  const PipeInsertionTask task(scene_);
  TaskState st;
  std::array<double, 8> obs;
  task.Reset(st, Start(Eigen::Isometry3d::Identity(), -0.1, 0.0, 0.0), obs.data());
  const double push[3] = {1.0, 0.0, 0.0};
  StepResult r;
  int steps = 0;
  do {
    task.Step(st, push, obs.data(), &r);
    ++steps;
    ASSERT_EQ(r.contact_ticks, 0);
    ASSERT_EQ(r.max_depth_m, 0.0);
    for (int i = 0; i < 6; ++i) ASSERT_EQ(obs[i], 0.0);
    if (!r.terminated) {
      ASSERT_DOUBLE_EQ(r.reward, -1.0 / task.params().max_episode_steps);
    }
  } while (!st.done && steps < 1000);
  EXPECT_TRUE(r.terminated);
  EXPECT_TRUE(r.success);
  EXPECT_FALSE(r.truncated);
  EXPECT_EQ(r.reward, 1.0);
  EXPECT_GE(obs[6], 0.5 - 0.001);  // at the pad
  EXPECT_LT(obs[6], 0.5 + 0.001);
  EXPECT_TRUE(st.last_tick.pad_contact);
  EXPECT_EQ(st.steps, steps);
}

// Pressed sideways in the bore: the force observation is the Eq. 9 split of the step's mean contact
// force about the ray-cast normal at the step's last contact, and the reward is Eq. 11 + the step
// penalty. The ticks are replayed on a copy of the handle state to get the expected values.
TEST_F(PipeInsertionTest, ForceObservationIsRayCastSplitOfStepMeanForce) {
  const PipeInsertionTask task(scene_);
  TaskState st;
  std::array<double, 8> obs;
  task.Reset(st, Start(Eigen::Isometry3d::Identity(), 0.2, 0.0, 0.0), obs.data());
  const double press[3] = {0.3, 1.0, 0.0};
  const Eigen::Vector3d applied = Eigen::Vector3d(0.3, 1.0, 0.0) * task.params().max_action_force_n;
  Eigen::Vector3d prev_n = Eigen::Vector3d::Zero();
  Eigen::Vector3d prev_f = Eigen::Vector3d::Zero();
  int pressed_steps = 0;
  for (int i = 0; i < 30; ++i) {
    HandleState replay = st.handle;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    HandleTickOutput tick;
    HandleTickOutput last_contact;
    int contact_ticks = 0;
    for (int k = 0; k < task.params().decision_period_ticks; ++k) {
      task.dynamics().Tick(replay, st.T_world_outer, applied, &tick);
      sum += tick.contact_force_n;
      if (tick.in_collision) {
        last_contact = tick;
        ++contact_ticks;
      }
    }
    StepResult r;
    task.Step(st, press, obs.data(), &r);
    EXPECT_EQ(st.handle.position_m, replay.position_m);
    EXPECT_EQ(r.contact_ticks, contact_ticks);
    RewardParams rp;
    rp.max_steps = task.params().max_episode_steps;
    rp.equal_tolerance_n = task.params().reward_equal_tolerance_n;
    EXPECT_EQ(r.reward, ForceTrendReward(rp, r.normal_force_n, r.friction_force_n, prev_n, prev_f) +
                            TaskProgressReward(rp, false));
    prev_n = r.normal_force_n;
    prev_f = r.friction_force_n;
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(obs[k], r.normal_force_n[k]);
      EXPECT_EQ(obs[3 + k], r.friction_force_n[k]);
    }
    if (contact_ticks == 0) {
      EXPECT_TRUE(r.normal_force_n.isZero());
      EXPECT_TRUE(st.last_estimated_normal.isZero());
      continue;
    }
    const NormalEstimate est =
        task.ray_caster().EstimateNormal(st.T_world_outer, last_contact.contact_point_world_m,
                                         -last_contact.detection_normal_world, task.params().normal_estimator);
    EXPECT_EQ(st.last_estimated_normal, est.normal);
    EXPECT_GT(est.normal.dot(-Eigen::Vector3d::UnitY()), std::cos(3.0 * M_PI / 180.0));
    const ContactForceSplit split = SplitContactForce(sum / task.params().decision_period_ticks, est.normal);
    EXPECT_EQ(r.normal_force_n, split.normal_n);
    EXPECT_EQ(r.friction_force_n, split.friction_n);
    EXPECT_GT(r.max_depth_m, 0.0);
    EXPECT_LE(r.max_depth_m, 0.002);
    if (contact_ticks == task.params().decision_period_ticks && i > 10) {
      // Held against the +y wall: the wall pushes back with the applied 50 N, and static friction
      // holds the 15 N axial push (15 N = μ·50 N is at the cone's edge: it may creep).
      ++pressed_steps;
      EXPECT_NEAR(r.normal_force_n.norm(), 50.0, 2.0);
      EXPECT_LT(r.normal_force_n.y(), 0.0);
      EXPECT_LE(r.friction_force_n.norm(), 0.3 * r.normal_force_n.norm() + 1.0);
    }
  }
  EXPECT_GT(pressed_steps, 10);
  // Observe() reproduces the last observation without physics.
  std::array<double, 8> again;
  task.Observe(st, again.data());
  EXPECT_EQ(again, obs);
}

TEST_F(PipeInsertionTest, TruncatesAtMaxEpisodeSteps) {
  PipeInsertionParams p;
  p.max_episode_steps = 5;
  const PipeInsertionTask task(scene_, p);
  TaskState st;
  std::array<double, 8> obs;
  task.Reset(st, StartState(), obs.data());
  const double zero[3] = {0.0, 0.0, 0.0};
  for (int i = 1; i <= 5; ++i) {
    StepResult r;
    task.Step(st, zero, obs.data(), &r);
    EXPECT_EQ(r.reward, -1.0 / 5.0);
    EXPECT_EQ(r.truncated, i == 5);
    EXPECT_FALSE(r.terminated);
    EXPECT_EQ(st.done, i == 5);
    EXPECT_EQ(st.steps, i);
  }
}

// Same start + same actions -> bit-identical observations and rewards over a full episode.
TEST_F(PipeInsertionTest, DeterministicOverFullEpisode) {
  for (ObsMode mode : {ObsMode::kForce, ObsMode::kVisual, ObsMode::kPosition}) {
    PipeInsertionParams p = WithMode(mode);
    p.max_episode_steps = 150;
    const PipeInsertionTask task(scene_, p);
    auto run = [&](std::vector<double>* trace) {
      std::mt19937_64 rng(1234);
      std::uniform_real_distribution<double> u(-1.0, 1.0);
      TaskState st;
      std::vector<double> obs(static_cast<size_t>(task.obs_dim()));
      task.Reset(st, Start(Eigen::Isometry3d::Identity(), -0.05, 0.01, -0.002), obs.data());
      trace->insert(trace->end(), obs.begin(), obs.end());
      while (!st.done) {
        const double a[3] = {0.3 + u(rng), u(rng), u(rng)};
        StepResult r;
        task.Step(st, a, obs.data(), &r);
        trace->insert(trace->end(), obs.begin(), obs.end());
        trace->push_back(r.reward);
        trace->push_back(r.terminated);
        trace->push_back(r.max_depth_m);
      }
    };
    std::vector<double> first;
    std::vector<double> second;
    run(&first);
    run(&second);
    ASSERT_EQ(first.size(), second.size());
    for (size_t i = 0; i < first.size(); ++i) ASSERT_EQ(first[i], second[i]) << "mode " << int(mode) << " entry " << i;
  }
}

}  // namespace
}  // namespace hapticsim
