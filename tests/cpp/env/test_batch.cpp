// The batched stepper (issue 3, section 3): N batched environments equal N single environments bit
// for bit over full episodes including resets, for any thread count; errors leave every state alone.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <cstdio>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "hapticsim/env/batch.hpp"

namespace hapticsim {
namespace {

constexpr int kEnvs = 8;

// A pool of starts clear of contact: in front of the mouth and inside the bore (some near the pad,
// so that random +x-biased actions reach it within the short episodes).
std::vector<StartState> Starts() {
  std::vector<StartState> s;
  const double xs[] = {-0.10, -0.03, 0.25, 0.42, 0.45, 0.47, -0.06, 0.46, 0.30, 0.44, 0.48};
  const double ys[] = {0.0, 0.02, 0.003, -0.002, 0.0, 0.001, -0.03, 0.0, -0.004, 0.002, 0.0};
  const double zs[] = {0.0, -0.01, 0.0, 0.002, -0.003, 0.0, 0.01, 0.001, 0.0, -0.001, 0.002};
  for (int i = 0; i < 11; ++i) {
    StartState st;
    st.T_world_outer.translation() = Eigen::Vector3d(0.01 * i, -0.02 * i, 0.005 * i);
    st.inner_tip_position_m = st.T_world_outer * Eigen::Vector3d(xs[i], ys[i], zs[i]);
    s.push_back(st);
  }
  return s;
}

struct Trace {
  std::vector<double> values;  // obs, rewards, flags and results in order
  int terminations = 0;
  int truncations = 0;
};

void Record(Trace* t, const double* obs, int dim, double reward, bool term, bool trunc, bool success,
            const StepResult& r) {
  t->values.insert(t->values.end(), obs, obs + dim);
  t->values.push_back(reward);
  t->values.push_back(term);
  t->values.push_back(trunc);
  t->values.push_back(success);
  t->values.push_back(r.contact_ticks);
  t->values.push_back(r.max_depth_m);
  for (int k = 0; k < 3; ++k) {
    t->values.push_back(r.normal_force_n[k]);
    t->values.push_back(r.friction_force_n[k]);
    t->values.push_back(r.applied_force_n[k]);
  }
  t->terminations += term;
  t->truncations += trunc;
}

// actions[step][env][3] from a seeded engine, +x biased, some outside [-1, 1] (clipped).
std::vector<std::vector<std::array<double, 3>>> Actions(int steps) {
  std::mt19937_64 rng(20240607);
  std::uniform_real_distribution<double> ux(-0.3, 1.3);
  std::uniform_real_distribution<double> uyz(-1.2, 1.2);
  std::vector<std::vector<std::array<double, 3>>> a(static_cast<size_t>(steps));
  for (auto& step : a) {
    step.resize(kEnvs);
    for (auto& e : step) e = {ux(rng), uyz(rng), uyz(rng)};
  }
  return a;
}

PipeInsertionParams Params(ObsMode mode) {
  PipeInsertionParams p;
  p.obs_mode = mode;
  p.max_episode_steps = 50;
  return p;
}

// Env e starts with Starts()[e % 11] and after its k-th termination/truncation uses Starts()[(e + 3k + 1) % 11].
StartState StartFor(int env, int resets) {
  const std::vector<StartState> s = Starts();
  return s[static_cast<size_t>((env + 3 * resets + (resets > 0 ? 1 : 0)) % 11)];
}

std::vector<Trace> RunSingles(const PipeScene& scene, const PipeInsertionParams& p, int steps) {
  const PipeInsertionTask task(scene, p);
  const auto actions = Actions(steps);
  std::vector<Trace> traces(kEnvs);
  const int dim = task.obs_dim();
  for (int e = 0; e < kEnvs; ++e) {
    TaskState st;
    std::vector<double> obs(static_cast<size_t>(dim));
    int resets = 0;
    task.Reset(st, StartFor(e, resets), obs.data());
    traces[e].values.insert(traces[e].values.end(), obs.begin(), obs.end());
    for (int s = 0; s < steps; ++s) {
      StepResult r;
      task.Step(st, actions[s][e].data(), obs.data(), &r);
      Record(&traces[e], obs.data(), dim, r.reward, r.terminated, r.truncated, r.success, r);
      if (st.done) {
        task.Reset(st, StartFor(e, ++resets), obs.data());
        traces[e].values.insert(traces[e].values.end(), obs.begin(), obs.end());
      }
    }
  }
  return traces;
}

std::vector<Trace> RunBatch(const PipeScene& scene, const PipeInsertionParams& p, int steps, int threads) {
  BatchStepper batch(scene, p, kEnvs, threads);
  const auto actions = Actions(steps);
  const int dim = batch.obs_dim();
  std::vector<Trace> traces(kEnvs);
  std::vector<int> resets(kEnvs, 0);
  std::vector<double> row(static_cast<size_t>(dim));
  for (int e = 0; e < kEnvs; ++e) {
    batch.Reset(e, StartFor(e, 0), row.data());
    traces[e].values.insert(traces[e].values.end(), row.begin(), row.end());
  }
  std::vector<double> flat(3 * kEnvs);
  std::vector<double> obs(static_cast<size_t>(kEnvs * dim));
  std::vector<double> rew(kEnvs);
  std::vector<std::uint8_t> term(kEnvs), trunc(kEnvs), succ(kEnvs);
  std::vector<StepResult> results(kEnvs);
  for (int s = 0; s < steps; ++s) {
    for (int e = 0; e < kEnvs; ++e) {
      for (int k = 0; k < 3; ++k) flat[3 * e + k] = actions[s][e][k];
    }
    batch.Step(flat.data(), obs.data(), rew.data(), term.data(), trunc.data(), succ.data(), results.data());
    for (int e = 0; e < kEnvs; ++e) {
      Record(&traces[e], obs.data() + e * dim, dim, rew[e], term[e], trunc[e], succ[e], results[e]);
      EXPECT_EQ(results[e].reward, rew[e]);
      if (batch.state(e).done) {
        batch.Reset(e, StartFor(e, ++resets[e]), row.data());
        traces[e].values.insert(traces[e].values.end(), row.begin(), row.end());
      }
    }
  }
  return traces;
}

TEST(BatchStepperTest, EqualsSingleEnvironmentsBitForBit) {
  const PipeScene scene;
  const int steps = 160;
  for (ObsMode mode : {ObsMode::kForce, ObsMode::kVisual}) {
    const PipeInsertionParams p = Params(mode);
    const std::vector<Trace> singles = RunSingles(scene, p, steps);
    int terminations = 0;
    int truncations = 0;
    for (const Trace& t : singles) {
      terminations += t.terminations;
      truncations += t.truncations;
    }
    // The episodes must exercise both kinds of reset.
    EXPECT_GT(terminations, 0);
    EXPECT_GT(truncations, 0);
    for (int threads : {1, 3}) {
      const std::vector<Trace> batched = RunBatch(scene, p, steps, threads);
      for (int e = 0; e < kEnvs; ++e) {
        ASSERT_EQ(batched[e].values.size(), singles[e].values.size()) << "env " << e << " threads " << threads;
        for (size_t i = 0; i < singles[e].values.size(); ++i) {
          ASSERT_EQ(batched[e].values[i], singles[e].values[i])
              << "mode " << int(mode) << " env " << e << " threads " << threads << " entry " << i;
        }
      }
    }
    std::printf("mode %d: %d terminations, %d truncations over %d x %d steps\n", int(mode), terminations, truncations,
                kEnvs, steps);
  }
}

TEST(BatchStepperTest, ConstructorValidates) {
  const PipeScene scene;
  EXPECT_THROW(BatchStepper(scene, PipeInsertionParams(), 0, 1), std::invalid_argument);
  EXPECT_THROW(BatchStepper(scene, PipeInsertionParams(), 4, 0), std::invalid_argument);
  PipeInsertionParams bad;
  bad.decision_period_ticks = 0;
  EXPECT_THROW(BatchStepper(scene, bad, 4, 1), std::invalid_argument);
  BatchStepper ok(scene, PipeInsertionParams(), 4, 8);  // more threads than envs is fine
  EXPECT_EQ(ok.num_envs(), 4);
  EXPECT_EQ(ok.num_threads(), 8);
  EXPECT_EQ(ok.obs_dim(), 8);
  // The thread count is capped (ThreadPool::MaxThreads) before any thread starts.
  const int cap = ThreadPool::MaxThreads();
  try {
    BatchStepper too_many(scene, PipeInsertionParams(), 2, cap + 1);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("num_threads"), std::string::npos) << what;
    EXPECT_NE(what.find(std::to_string(cap)), std::string::npos) << what;
    EXPECT_NE(what.find("got " + std::to_string(cap + 1)), std::string::npos) << what;
  }
}

TEST(BatchStepperTest, ErrorsLeaveEveryStateUntouched) {
  const PipeScene scene;
  BatchStepper batch(scene, PipeInsertionParams(), 4, 2);
  EXPECT_THROW(batch.state(4), std::out_of_range);
  EXPECT_THROW(batch.state(-1), std::out_of_range);
  std::vector<double> row(8);
  EXPECT_THROW(batch.Reset(4, StartState(), row.data()), std::out_of_range);
  std::vector<double> actions(12, 0.5), obs(32), rew(4);
  std::vector<std::uint8_t> term(4), trunc(4), succ(4);
  for (int e = 0; e < 3; ++e) batch.Reset(e, StartState(), row.data());
  // env 3 never reset: done.
  try {
    batch.Step(actions.data(), obs.data(), rew.data(), term.data(), trunc.data(), succ.data());
    FAIL() << "expected a throw";
  } catch (const std::logic_error& e) {
    EXPECT_NE(std::string(e.what()).find("env 3"), std::string::npos) << e.what();
  }
  for (int e = 0; e < 3; ++e) EXPECT_EQ(batch.state(e).steps, 0);
  batch.Reset(3, StartState(), row.data());
  actions[7] = std::nan("");
  EXPECT_THROW(batch.Step(actions.data(), obs.data(), rew.data(), term.data(), trunc.data(), succ.data()),
               std::invalid_argument);
  for (int e = 0; e < 4; ++e) {
    EXPECT_EQ(batch.state(e).steps, 0);
    EXPECT_EQ(batch.state(e).handle.position_m, StartState().inner_tip_position_m);
  }
  actions[7] = 0.5;
  batch.Step(actions.data(), obs.data(), rew.data(), term.data(), trunc.data(), succ.data());
  for (int e = 0; e < 4; ++e) EXPECT_EQ(batch.state(e).steps, 1);
}

}  // namespace
}  // namespace hapticsim
