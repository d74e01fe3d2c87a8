// The 6-DOF pipe-insertion task (env/pipe_insertion_6d.hpp), its state array (env/state_io_6d.hpp) and its
// batched stepper (BatchStepper6D): parameters, starts, observation layout, reward and episode end, the contact
// means of a tilted pipe pressed on the wall, state round trips that continue bit for bit, and N batched
// environments equal to N single ones over episodes with resets, for any thread count.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "hapticsim/env/batch.hpp"
#include "hapticsim/env/pipe_insertion_6d.hpp"
#include "hapticsim/env/state_io_6d.hpp"
#include "test_util.hpp"

namespace hapticsim {
namespace {

using testing::ExpectInvalid;

// Frame I with its tip at (x, y, z) of the outer frame O = T_world_outer, tilted by `tilt_rad` about O's z.
Eigen::Isometry3d InnerPose(const Eigen::Isometry3d& T_world_outer, double x, double y, double z, double tilt_rad) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(x, y, z);
  T.linear() = Eigen::AngleAxisd(tilt_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return T_world_outer * T;
}

StartState6D Start(double x, double y, double z, double tilt_rad, const Eigen::Vector3d& outer = {0, 0, 0}) {
  StartState6D s;
  s.T_world_outer = testing::Translation(outer.x(), outer.y(), outer.z());
  s.T_world_inner = InnerPose(s.T_world_outer, x, y, z, tilt_rad);
  return s;
}

PipeInsertion6DParams ShortEpisodes() {
  PipeInsertion6DParams p;
  p.max_episode_steps = 12;
  return p;
}

TEST(PipeInsertion6DTest, ParamsValidateNamingTheField) {
  const PipeScene scene;
  PipeInsertion6DParams p;
  p.obs_mode = static_cast<ObsMode>(7);
  ExpectInvalid([&] { p.Validate(scene); }, "obs_mode");
  p = PipeInsertion6DParams();
  p.distance_obs = static_cast<DistanceObs>(3);
  ExpectInvalid([&] { p.Validate(scene); }, "distance_obs");
  p = PipeInsertion6DParams();
  p.visual.max_range_m = 0.0;
  ExpectInvalid([&] { p.Validate(scene); }, "visual.max_range_m");
  p = PipeInsertion6DParams();
  p.decision_period_ticks = 0;
  ExpectInvalid([&] { p.Validate(scene); }, "decision_period_ticks");
  p = PipeInsertion6DParams();
  p.max_episode_steps = 0;
  ExpectInvalid([&] { p.Validate(scene); }, "max_episode_steps");
  p = PipeInsertion6DParams();
  p.max_action_torque_n_m = 0.0;
  ExpectInvalid([&] { PipeInsertion6DTask(scene, p); }, "max_action_torque_n_m");
  p = PipeInsertion6DParams();
  p.max_action_force_n = std::nan("");
  ExpectInvalid([&] { p.Validate(scene); }, "max_action_force_n");
  p = PipeInsertion6DParams();
  p.body.dt_s = -1.0;
  ExpectInvalid([&] { p.Validate(scene); }, "body.dt_s");
  EXPECT_EQ(ObservationDim6D(ObsMode::kForce), 14);
  EXPECT_EQ(ObservationDim6D(ObsMode::kVisual), 261);
  EXPECT_EQ(ObservationDim6D(ObsMode::kPosition), 5);
  EXPECT_EQ(ObservationDim6D(ObsMode::kForce, DistanceObs::kLateral), 15);
  EXPECT_EQ(ObservationDim6D(ObsMode::kVisual, DistanceObs::kLateral), 262);
  EXPECT_EQ(ObservationDim6D(ObsMode::kPosition, DistanceObs::kLateral), 6);
}

// The visual rays are the 3-DOF sensor's cast from the tilted pipe's frame I, the lateral layout splits the
// distance into the tip's y, z in frame O, and every layout carries the same tail (tilt, axis y, z).
TEST(PipeInsertion6DTest, VisualAndLateralLayouts) {
  const PipeScene scene;
  const StartState6D start = Start(-0.05, 0.01, -0.004, 0.04, {0.05, -0.02, 0.03});
  auto observe = [&](ObsMode mode, DistanceObs distance) {
    PipeInsertion6DParams p;
    p.obs_mode = mode;
    p.distance_obs = distance;
    p.visual.mount_offset_m = 0.01;
    const PipeInsertion6DTask task(scene, p);
    TaskState6D state;
    std::vector<double> obs(static_cast<size_t>(task.obs_dim()));
    task.Reset(state, start, obs.data());
    const double step[6] = {0.3, 0.2, 0.0, 0.0, 0.0, 0.1};
    task.Step(state, step, obs.data(), nullptr);  // a tilted pipe off its start pose
    std::vector<double> again(obs.size());
    task.Observe(state, again.data());
    EXPECT_EQ(obs, again);
    return std::make_pair(obs, task.T_world_inner(state));
  };
  const auto [force, T_world_inner] = observe(ObsMode::kForce, DistanceObs::kScalar);
  const auto [visual, T_visual] = observe(ObsMode::kVisual, DistanceObs::kScalar);
  const auto [position, T_position] = observe(ObsMode::kPosition, DistanceObs::kScalar);
  ASSERT_EQ(visual.size(), 261u);
  EXPECT_EQ(T_visual.matrix(), T_world_inner.matrix());
  EXPECT_EQ(T_position.matrix(), T_world_inner.matrix());
  VisualSensorParams rays;
  rays.mount_offset_m = 0.01;
  const VisualObservation expected = RayCaster(scene).SenseVisual(start.T_world_outer, T_world_inner, rays);
  for (int r = 0; r < kVisualRays; ++r) {
    for (int c = 0; c < 4; ++c) ASSERT_EQ(visual[static_cast<size_t>(4 * r + c)], expected(r, c)) << r << ", " << c;
  }
  bool hit = false;  // some ray sees the outer pipe
  for (int r = 0; r < kVisualRays; ++r) hit = hit || expected(r, 0) == 1.0;
  EXPECT_TRUE(hit);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(visual[256 + static_cast<size_t>(i)], position[static_cast<size_t>(i)]);

  const Eigen::Vector3d tip_O = start.T_world_outer.inverse(Eigen::Isometry) * T_world_inner.translation();
  const auto [lateral, T_lateral] = observe(ObsMode::kForce, DistanceObs::kLateral);
  ASSERT_EQ(lateral.size(), 15u);
  for (int i = 0; i < 7; ++i) EXPECT_EQ(lateral[static_cast<size_t>(i)], force[static_cast<size_t>(i)]);
  EXPECT_EQ(lateral[7], tip_O.y());
  EXPECT_EQ(lateral[8], tip_O.z());
  EXPECT_EQ(std::hypot(lateral[7], lateral[8]), force[7]);
  for (int i = 8; i < 14; ++i) EXPECT_EQ(lateral[static_cast<size_t>(i) + 1], force[static_cast<size_t>(i)]);
  const auto [visual_lateral, T_vl] = observe(ObsMode::kVisual, DistanceObs::kLateral);
  const auto [position_lateral, T_pl] = observe(ObsMode::kPosition, DistanceObs::kLateral);
  ASSERT_EQ(visual_lateral.size(), 262u);
  ASSERT_EQ(position_lateral.size(), 6u);
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(visual_lateral[256 + static_cast<size_t>(i)], position_lateral[static_cast<size_t>(i)]);
  }
  EXPECT_EQ(position_lateral[1], tip_O.y());
  EXPECT_EQ(position_lateral[2], tip_O.z());
}

// A constant torque about all three axes spins the pipe until the body's speed guard refuses a tick: Step
// throws, StepOrTruncate ends the episode where it stood (truncated, tick_refused, the message).
TEST(PipeInsertion6DTest, RefusedTickTruncatesInStepOrTruncate) {
  const PipeScene scene;
  const PipeInsertion6DTask task(scene);
  TaskState6D state;
  std::vector<double> obs(14), before_obs(14);
  task.Reset(state, StartState6D(), obs.data());  // in front of the rim face, 5 cm off the axis
  const double spin[6] = {1.0, 0.0, 0.0, 1.0, 1.0, 1.0};
  int steps = 0;
  std::string message;
  for (; steps < 1000; ++steps) {
    TaskState6D probe = state;
    try {
      task.Step(probe, spin, obs.data(), nullptr);
    } catch (const std::invalid_argument& e) {
      message = e.what();
      EXPECT_EQ(GetTaskState(probe), GetTaskState(state));  // unchanged by the refusal
      break;
    }
    StepResult6D r;
    std::string refusal = "stale";
    task.StepOrTruncate(state, spin, obs.data(), &r, &refusal);
    ASSERT_FALSE(r.tick_refused);
    EXPECT_EQ(refusal, "");
    ASSERT_FALSE(state.done);
  }
  ASSERT_LT(steps, 1000) << "the spin was never refused";
  EXPECT_NE(message.find("tunnelling bound"), std::string::npos) << message;
  const TaskState6D before = state;
  task.Observe(before, before_obs.data());
  StepResult6D r;
  r.reward = 5.0;
  std::string refusal;
  task.StepOrTruncate(state, spin, obs.data(), &r, &refusal);
  EXPECT_EQ(refusal, message);
  EXPECT_TRUE(r.tick_refused && r.truncated && !r.terminated && !r.success);
  EXPECT_EQ(r.reward, 0.0);
  EXPECT_EQ(r.contact_ticks, 0);
  EXPECT_EQ(r.applied_torque_n_m, Eigen::Vector3d::Constant(5.0));
  EXPECT_EQ(obs, before_obs);
  EXPECT_TRUE(state.done);
  EXPECT_EQ(state.steps, before.steps);
  TaskState6D expected = before;
  expected.done = true;
  EXPECT_EQ(GetTaskState(state), GetTaskState(expected));
  EXPECT_THROW(task.StepOrTruncate(state, spin, obs.data(), &r, &refusal), std::logic_error);
  const double nan_action[6] = {std::nan(""), 0, 0, 0, 0, 0};
  TaskState6D fresh = before;
  ExpectInvalid([&] { task.StepOrTruncate(fresh, nan_action, obs.data(), &r, &refusal); }, "action");
}

TEST(PipeInsertion6DTest, ResetObservesTheTiltedStartAndRefusesContact) {
  const PipeScene scene;
  const PipeInsertion6DTask task(scene);
  TaskState6D state;
  std::vector<double> obs(14);
  const double tilt = 0.03;
  task.Reset(state, Start(-0.1, 0.02, -0.01, tilt, {0.05, -0.02, 0.03}), obs.data());
  EXPECT_FALSE(state.done);
  EXPECT_EQ(state.steps, 0);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(obs[i], 0.0);
  for (int i = 8; i < 11; ++i) EXPECT_EQ(obs[i], 0.0);
  EXPECT_NEAR(obs[6], -0.1, 1e-12);
  EXPECT_NEAR(obs[7], std::hypot(0.02, 0.01), 1e-12);
  EXPECT_NEAR(obs[11], tilt, 1e-12);
  EXPECT_NEAR(obs[12], std::sin(tilt), 1e-12);  // the axis tilted towards +y of O
  EXPECT_NEAR(obs[13], 0.0, 1e-12);

  PipeInsertion6DParams position;
  position.obs_mode = ObsMode::kPosition;
  const PipeInsertion6DTask pos_task(scene, position);
  std::vector<double> pos(5);
  TaskState6D pos_state;
  pos_task.Reset(pos_state, Start(-0.1, 0.02, -0.01, tilt, {0.05, -0.02, 0.03}), pos.data());
  for (int i = 0; i < 2; ++i) EXPECT_EQ(pos[i], obs[6 + i]);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(pos[2 + i], obs[11 + i]);

  // 4 mm into the wall at 0.2 m depth, and a non-rigid pose: refused, the state unchanged.
  const TaskState6D before = state;
  ExpectInvalid([&] { task.Reset(state, Start(0.2, 0.009, 0.0, 0.0), obs.data()); }, "start");
  StartState6D skew = Start(-0.1, 0.0, 0.0, 0.0);
  skew.T_world_inner.matrix()(0, 1) = 0.2;
  ExpectInvalid([&] { task.Reset(state, skew, obs.data()); }, "start.T_world_inner");
  EXPECT_EQ(GetTaskState(state), GetTaskState(before));
}

TEST(PipeInsertion6DTest, FreeFlightRewardAndTruncation) {
  const PipeScene scene;
  const PipeInsertion6DTask task(scene, ShortEpisodes());
  TaskState6D state;
  std::vector<double> obs(14);
  task.Reset(state, Start(-0.3, 0.0, 0.0, 0.01), obs.data());
  const double a[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  StepResult6D r;
  for (int s = 1; s <= 12; ++s) {
    task.Step(state, a, obs.data(), &r);
    EXPECT_EQ(r.contact_ticks, 0);
    EXPECT_DOUBLE_EQ(r.reward, -1.0 / 12.0);  // Eq. 11: both forces equal (0); the step term
    EXPECT_EQ(r.truncated, s == 12);
    EXPECT_FALSE(r.terminated);
  }
  EXPECT_TRUE(state.done);
  EXPECT_THROW(task.Step(state, a, obs.data(), &r), std::logic_error);
  task.Reset(state, Start(-0.3, 0.0, 0.0, 0.0), obs.data());
  const double bad[6] = {0.0, 0.0, 0.0, std::nan(""), 0.0, 0.0};
  ExpectInvalid([&] { task.Step(state, bad, obs.data(), &r); }, "action");
  EXPECT_EQ(state.steps, 0);
  // Out-of-range actions are clipped and scaled.
  const double big[6] = {3.0, -2.0, 0.5, -7.0, 0.0, 1.0};
  task.Step(state, big, obs.data(), &r);
  EXPECT_EQ(r.applied_force_n, Eigen::Vector3d(50.0, -50.0, 25.0));
  EXPECT_EQ(r.applied_torque_n_m, Eigen::Vector3d(-5.0, 0.0, 5.0));
}

TEST(PipeInsertion6DTest, PushedToThePadSucceeds) {
  const PipeScene scene;
  const PipeInsertion6DTask task(scene, ShortEpisodes());
  TaskState6D state;
  std::vector<double> obs(14);
  task.Reset(state, Start(0.47, 0.0, 0.0, 0.002), obs.data());
  const double push[6] = {1.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  StepResult6D r;
  while (!state.done) task.Step(state, push, obs.data(), &r);
  EXPECT_TRUE(r.success);
  EXPECT_TRUE(r.terminated);
  EXPECT_FALSE(r.truncated);
  EXPECT_TRUE(state.last_tick.pad_contact);
  EXPECT_LT(state.steps, 12);
  EXPECT_GE(r.reward, 1.0 - 1.0 / 12.0);  // +1, Eq. 11 at most -1/MaxStep
  EXPECT_NEAR(obs[6], scene.params().pad_depth_m, 2e-3);
}

// A tilted pipe pushed sideways onto the wall: the step's forces and torque are the means of the per-point
// parts over the step, observed at the next step and split into normal (along the wall normal) and friction.
TEST(PipeInsertion6DTest, WallContactMeansAndTorque) {
  const PipeScene scene;
  const PipeInsertion6DTask task(scene);
  TaskState6D state;
  std::vector<double> obs(14);
  task.Reset(state, Start(0.2, 0.0, 0.0, 0.01), obs.data());
  const double press[6] = {0.1, 1.0, 0.0, 0.0, 0.0, 0.0};
  StepResult6D r;
  int contact_steps = 0;
  for (int s = 0; s < 15; ++s) {
    task.Step(state, press, obs.data(), &r);
    contact_steps += r.contact_ticks > 0;
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(obs[i], r.normal_force_n[i]);
      EXPECT_EQ(obs[3 + i], r.friction_force_n[i]);
      EXPECT_EQ(obs[8 + i], r.contact_torque_n_m[i]);
    }
  }
  EXPECT_GT(contact_steps, 5);
  EXPECT_EQ(r.contact_ticks, 20);
  EXPECT_GE(r.num_contacts, 1);
  EXPECT_EQ(state.last_tick.num_contacts, r.num_contacts);
  EXPECT_TRUE(state.last_tick.in_collision);
  // Held against the +y wall: the wall pushes back along -y with about the 50 N applied.
  EXPECT_LT(r.normal_force_n.y(), -25.0);
  EXPECT_LT(r.normal_force_n.y(), -5.0 * r.normal_force_n.norm() / 6.0);
  EXPECT_GT(r.contact_torque_n_m.norm(), 1.0);
  EXPECT_GT(r.max_depth_m, 0.0);
  EXPECT_LT(r.max_depth_m, 1e-3);
  for (int k = 0; k < r.num_contacts; ++k) {
    EXPECT_GT(state.last_tick.contact_points_world_m[static_cast<size_t>(k)].y(), 0.05);
  }
}

// ---- state out and in ----------------------------------------------------------------------------------------

TEST(TaskState6DTest, LayoutCoversTheArray) {
  const std::vector<StateField> layout = TaskState6DLayout();
  int offset = 0;
  for (const StateField& f : layout) {
    EXPECT_EQ(f.offset, offset) << f.name;
    offset += f.size;
  }
  EXPECT_EQ(offset, kTaskState6DSize);
  EXPECT_EQ(std::string(layout[2].name), "body.pipe.position_m");
  EXPECT_EQ(std::string(layout.back().name), "last_tick.contact_points_world_m[7]");
}

// A state taken mid-contact and set on another task continues bit for bit; get(set(get)) is the same array.
TEST(TaskState6DTest, RoundTripContinuesBitForBit) {
  const PipeScene scene;
  const PipeInsertion6DTask task(scene);
  TaskState6D state;
  std::vector<double> obs(14), obs2(14);
  task.Reset(state, Start(0.2, 0.0, 0.001, 0.015), obs.data());
  const double press[6] = {0.2, 0.8, -0.3, 0.1, -0.2, 0.3};
  StepResult6D r, r2;
  for (int s = 0; s < 8; ++s) task.Step(state, press, obs.data(), &r);
  ASSERT_GT(state.body.contact.count, 0);
  const std::vector<double> saved = GetTaskState(state);
  ASSERT_EQ(saved.size(), static_cast<size_t>(kTaskState6DSize));
  EXPECT_EQ(saved[0], 1.0);
  EXPECT_EQ(saved[1], 311.0);

  const PipeInsertion6DTask other(scene);
  TaskState6D restored;
  SetTaskState(restored, saved.data(), saved.size());
  EXPECT_EQ(GetTaskState(restored), saved);
  other.Observe(restored, obs2.data());
  EXPECT_EQ(obs2, obs);
  for (int s = 0; s < 8; ++s) {
    task.Step(state, press, obs.data(), &r);
    other.Step(restored, press, obs2.data(), &r2);
    ASSERT_EQ(obs, obs2) << "step " << s;
    ASSERT_EQ(r.reward, r2.reward);
  }
  EXPECT_EQ(GetTaskState(state), GetTaskState(restored));
}

TEST(TaskState6DTest, BadArraysNameTheFieldAndChangeNothing) {
  const PipeScene scene;
  const PipeInsertion6DTask task(scene);
  TaskState6D state;
  std::vector<double> obs(14);
  task.Reset(state, Start(-0.1, 0.0, 0.0, 0.02), obs.data());
  const std::vector<double> good = GetTaskState(state);
  auto offset_of = [](const std::string& name) {
    for (const StateField& f : TaskState6DLayout()) {
      if (name == f.name) return f.offset;
    }
    ADD_FAILURE() << name;
    return 0;
  };
  auto expect_refused = [&](std::vector<double> bad, const std::string& field) {
    ExpectInvalid([&] { SetTaskState(state, bad.data(), bad.size()); }, field);
    EXPECT_EQ(GetTaskState(state), good);
  };
  std::vector<double> bad = good;
  bad[0] = 2.0;
  expect_refused(bad, "version");
  expect_refused(std::vector<double>(good.begin(), good.end() - 1), "311");
  bad = good;
  bad[1] = 58.0;
  expect_refused(bad, "length");
  bad = good;
  bad[static_cast<size_t>(offset_of("body.pipe.orientation"))] = 0.5;
  expect_refused(bad, "body.pipe.orientation");
  bad = good;
  bad[static_cast<size_t>(offset_of("body.contact.count"))] = 9.0;
  expect_refused(bad, "body.contact.count");
  bad = good;
  bad[static_cast<size_t>(offset_of("body.contact.points[3].impedance.in_contact"))] = 0.5;
  expect_refused(bad, "body.contact.points[3].impedance.in_contact");
  bad = good;
  bad[static_cast<size_t>(offset_of("T_world_outer"))] = 2.0;
  expect_refused(bad, "T_world_outer");
  bad = good;
  bad[static_cast<size_t>(offset_of("steps"))] = -1.0;
  expect_refused(bad, "steps");
  bad = good;
  bad[static_cast<size_t>(offset_of("previous_contact_torque_n_m")) + 1] = std::nan("");
  expect_refused(bad, "previous_contact_torque_n_m");
  bad = good;
  bad[static_cast<size_t>(offset_of("last_tick.num_contacts"))] = -1.0;
  expect_refused(bad, "last_tick.num_contacts");
}

// ---- the batched stepper ---------------------------------------------------------------------------------------

constexpr int kEnvs = 5;
constexpr int kSteps = 36;

// Starts clear of contact: in front of the mouth tilted, inside the bore tilted less, near the pad (successes
// within the short episodes) and near a wall (contacts).
StartState6D StartFor6D(int env, int resets) {
  static const double xs[] = {-0.10, 0.46, 0.30, -0.05, 0.47, 0.20, 0.44};
  static const double ys[] = {0.02, 0.0, 0.003, -0.03, 0.001, -0.002, 0.0};
  static const double tilts[] = {0.04, 0.003, 0.004, -0.03, 0.002, 0.005, -0.003};
  const int k = (env + 3 * resets) % 7;
  return Start(xs[k], ys[k], 0.0003 * k, tilts[k], {0.01 * k, -0.02 * k, 0.005 * k});
}

std::vector<std::vector<double>> Actions6D() {
  std::mt19937_64 rng(7);
  // Mostly along the axis, lateral forces pressing on the walls now and then, small torques; some values
  // outside [-1, 1] (clipped).
  std::uniform_real_distribution<double> ux(0.3, 1.3), uf(-0.6, 0.6), ut(-0.3, 0.3);
  std::vector<std::vector<double>> a(kSteps, std::vector<double>(kEnvs * 6));
  for (auto& step : a) {
    for (int e = 0; e < kEnvs; ++e) {
      step[6 * e] = ux(rng);
      for (int j = 1; j < 3; ++j) step[6 * e + j] = uf(rng);
      for (int j = 3; j < 6; ++j) step[6 * e + j] = ut(rng);
    }
  }
  return a;
}

void Append(std::vector<double>* t, const double* obs, int dim, const StepResult6D& r) {
  t->insert(t->end(), obs, obs + dim);
  const double flags[] = {
      r.reward,      double(r.terminated),   double(r.truncated), double(r.success), double(r.contact_ticks),
      r.max_depth_m, double(r.num_contacts), r.tilt_rad};
  t->insert(t->end(), std::begin(flags), std::end(flags));
  for (const Eigen::Vector3d* v :
       {&r.normal_force_n, &r.friction_force_n, &r.contact_torque_n_m, &r.applied_force_n, &r.applied_torque_n_m}) {
    t->insert(t->end(), v->data(), v->data() + 3);
  }
}

TEST(BatchStepper6DTest, EqualsSingleEnvironmentsBitForBit) {
  const PipeScene scene;
  const PipeInsertion6DParams p = ShortEpisodes();
  const auto actions = Actions6D();
  const PipeInsertion6DTask task(scene, p);
  const int dim = task.obs_dim();
  std::vector<std::vector<double>> singles(kEnvs);
  int successes = 0, truncations = 0, contacts = 0;
  for (int e = 0; e < kEnvs; ++e) {
    TaskState6D st;
    std::vector<double> obs(static_cast<size_t>(dim));
    int resets = 0;
    task.Reset(st, StartFor6D(e, resets), obs.data());
    singles[e] = obs;
    for (int s = 0; s < kSteps; ++s) {
      StepResult6D r;
      task.Step(st, &actions[s][6 * e], obs.data(), &r);
      Append(&singles[e], obs.data(), dim, r);
      successes += r.success;
      truncations += r.truncated;
      contacts += r.contact_ticks > 0;
      if (st.done) {
        task.Reset(st, StartFor6D(e, ++resets), obs.data());
        singles[e].insert(singles[e].end(), obs.begin(), obs.end());
      }
    }
  }
  std::printf("%d successes, %d truncations, %d steps with contact\n", successes, truncations, contacts);
  EXPECT_GT(successes, 0);  // both kinds of reset, and contacts, are exercised
  EXPECT_GT(truncations, 0);
  EXPECT_GT(contacts, 0);

  for (int threads : {1, 3}) {
    BatchStepper6D batch(scene, p, kEnvs, threads);
    EXPECT_EQ(batch.obs_dim(), dim);
    std::vector<std::vector<double>> batched(kEnvs);
    std::vector<int> resets(kEnvs, 0);
    std::vector<double> row(static_cast<size_t>(dim)), obs(static_cast<size_t>(kEnvs * dim)), rew(kEnvs);
    std::vector<std::uint8_t> term(kEnvs), trunc(kEnvs), succ(kEnvs);
    std::vector<StepResult6D> results(kEnvs);
    for (int e = 0; e < kEnvs; ++e) {
      batch.Reset(e, StartFor6D(e, 0), row.data());
      batched[e] = row;
    }
    for (int s = 0; s < kSteps; ++s) {
      batch.Step(actions[s].data(), obs.data(), rew.data(), term.data(), trunc.data(), succ.data(), results.data());
      for (int e = 0; e < kEnvs; ++e) {
        Append(&batched[e], obs.data() + e * dim, dim, results[e]);
        EXPECT_EQ(rew[e], results[e].reward);
        EXPECT_EQ(bool(term[e]), results[e].terminated);
        if (batch.state(e).done) {
          batch.Reset(e, StartFor6D(e, ++resets[e]), row.data());
          batched[e].insert(batched[e].end(), row.begin(), row.end());
        }
      }
    }
    for (int e = 0; e < kEnvs; ++e) ASSERT_EQ(batched[e], singles[e]) << "env " << e << " threads " << threads;
  }
}

// One environment's refused tick truncates its episode only: the others step on as single environments.
TEST(BatchStepper6DTest, ARefusedTickTruncatesOneEnvironment) {
  const PipeScene scene;
  const PipeInsertion6DTask task(scene);
  for (int threads : {1, 2}) {
    BatchStepper6D batch(scene, PipeInsertion6DParams(), 2, threads);
    std::vector<double> row(14), obs(28), rew(2), single_obs(14);
    std::vector<std::uint8_t> term(2), trunc(2), succ(2);
    std::vector<StepResult6D> results(2);
    std::vector<std::string> refusals(2, "stale");
    const StartState6D spun, calm = Start(-0.2, 0.0, 0.0, 0.01);
    batch.Reset(0, spun, row.data());
    batch.Reset(1, calm, row.data());
    TaskState6D single;
    task.Reset(single, calm, single_obs.data());
    const std::vector<double> actions = {1.0, 0.0, 0.0, 1.0, 1.0, 1.0, 0.2, 0.0, 0.0, 0.0, 0.0, 0.0};
    int steps = 0;
    for (; steps < 1000 && !batch.state(0).done; ++steps) {
      const std::vector<double> before = batch.GetState(0);
      batch.Step(actions.data(), obs.data(), rew.data(), term.data(), trunc.data(), succ.data(), results.data(),
                 refusals.data());
      StepResult6D r;
      task.Step(single, actions.data() + 6, single_obs.data(), &r);
      ASSERT_EQ(std::vector<double>(obs.begin() + 14, obs.end()), single_obs) << "step " << steps;
      EXPECT_EQ(rew[1], r.reward);
      EXPECT_EQ(refusals[1], "");
      if (results[0].tick_refused) {
        EXPECT_NE(refusals[0].find("tunnelling bound"), std::string::npos) << refusals[0];
        EXPECT_TRUE(trunc[0] && !term[0] && !succ[0]);
        EXPECT_EQ(rew[0], 0.0);
        std::vector<double> expected(before);
        TaskState6D s;
        SetTaskState(s, expected.data(), expected.size());
        std::vector<double> expected_obs(14);
        task.Observe(s, expected_obs.data());
        EXPECT_EQ(std::vector<double>(obs.begin(), obs.begin() + 14), expected_obs);
        s.done = true;
        EXPECT_EQ(batch.GetState(0), GetTaskState(s));
      } else {
        EXPECT_EQ(refusals[0], "");
      }
    }
    ASSERT_LT(steps, 1000) << "the spin was never refused";
    EXPECT_TRUE(results[0].tick_refused);
    EXPECT_FALSE(batch.state(1).done);
  }
}

TEST(BatchStepper6DTest, StatesAndErrors) {
  const PipeScene scene;
  BatchStepper6D batch(scene, PipeInsertion6DParams(), 3, 2);
  std::vector<double> row(14), actions(18, 0.4), obs(42), rew(3);
  std::vector<std::uint8_t> term(3), trunc(3), succ(3);
  for (int e = 0; e < 2; ++e) batch.Reset(e, StartFor6D(e, 0), row.data());
  EXPECT_THROW(batch.Reset(3, StartFor6D(0, 0), row.data()), std::out_of_range);
  try {  // env 2 never reset
    batch.Step(actions.data(), obs.data(), rew.data(), term.data(), trunc.data(), succ.data());
    FAIL() << "expected a throw";
  } catch (const std::logic_error& e) {
    EXPECT_NE(std::string(e.what()).find("env 2"), std::string::npos) << e.what();
  }
  batch.Reset(2, StartFor6D(2, 0), row.data());
  actions[17] = std::nan("");
  ExpectInvalid([&] { batch.Step(actions.data(), obs.data(), rew.data(), term.data(), trunc.data(), succ.data()); },
                "(2, 5)");
  for (int e = 0; e < 3; ++e) EXPECT_EQ(batch.state(e).steps, 0);
  actions[17] = 0.4;
  for (int s = 0; s < 3; ++s)
    batch.Step(actions.data(), obs.data(), rew.data(), term.data(), trunc.data(), succ.data());

  const std::vector<double> all = batch.GetStates();
  ASSERT_EQ(all.size(), static_cast<size_t>(3 * kTaskState6DSize));
  BatchStepper6D copy(scene, PipeInsertion6DParams(), 3, 1);
  std::vector<double> bad = all;
  bad[static_cast<size_t>(2 * kTaskState6DSize)] = 9.0;  // env 2's version
  ExpectInvalid([&] { copy.SetStates(bad.data(), 3, kTaskState6DSize); }, "env 2");
  EXPECT_TRUE(copy.state(0).done);  // nothing changed
  copy.SetStates(all.data(), 3, kTaskState6DSize);
  EXPECT_EQ(copy.GetState(1), batch.GetState(1));
  std::vector<double> obs2(42), rew2(3);
  batch.Step(actions.data(), obs.data(), rew.data(), term.data(), trunc.data(), succ.data());
  copy.Step(actions.data(), obs2.data(), rew2.data(), term.data(), trunc.data(), succ.data());
  EXPECT_EQ(obs, obs2);
  EXPECT_EQ(rew, rew2);
}

}  // namespace
}  // namespace hapticsim
