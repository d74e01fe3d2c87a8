// Panda kinematics benchmark: the shipped Bullet model (PandaModel on btMultiBody) against the
// hand-written reference chain (tests/cpp/robot/panda_reference.hpp), median microseconds per call of
// FK (all 9 frames), the handle Jacobian, the gravity torques, one haptic tick's kinematics (Jacobian
// + gravity at one q, what SimulatedPandaDevice evaluates per 1 kHz tick) and one position-IK solve
// (the same DLS solver, robot/dls_ik.hpp, on either kinematics). Prints a table; the last line is
// one JSON object.
//
// Built only when asked:
//   cmake -S . -B build/bench -DCMAKE_BUILD_TYPE=Release -DHAPTICSIM_BUILD_TESTS=OFF -DHAPTICSIM_BUILD_BENCHMARKS=ON
//   cmake --build build/bench -j2 --target bench_robot && build/bench/bench_robot [--configs N]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "hapticsim/robot/dls_ik.hpp"
#include "hapticsim/robot/panda.hpp"
#include "robot/panda_reference.hpp"

namespace {

using hapticsim::PandaModel;
using hapticsim::testing::ReferencePanda;
using Vector7d = PandaModel::Vector7d;

volatile double g_sink = 0.0;  // keeps the timed results alive

// Median over batches of the per-call time (us). Batch b times `calls` calls on the configurations
// b, b+1, ... in turn, so consecutive calls never repeat a q (PandaModel skips Bullet's forward
// kinematics for a repeated q; within one call, e.g. the haptic tick's two evaluations, it may).
double MedianMicros(const std::vector<Vector7d>& qs, int calls, const std::function<double(const Vector7d&)>& fn) {
  const size_t n = qs.size();
  std::vector<double> per_call;
  per_call.reserve(n);
  double sink = 0.0;
  for (const Vector7d& q : qs) sink += fn(q);  // warm-up
  for (size_t b = 0; b < n; ++b) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int c = 0; c < calls; ++c) sink += fn(qs[(b + static_cast<size_t>(c)) % n]);
    const auto t1 = std::chrono::steady_clock::now();
    per_call.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count() / calls);
  }
  g_sink = g_sink + sink;
  std::nth_element(per_call.begin(), per_call.begin() + per_call.size() / 2, per_call.end());
  return per_call[per_call.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  int configs = 200;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--configs") == 0 && i + 1 < argc) {
      configs = std::atoi(argv[++i]);
    } else {
      std::fprintf(stderr, "usage: %s [--configs N]  (N >= 2 random joint configurations)\n", argv[0]);
      return 2;
    }
  }
  if (configs < 2) {
    std::fprintf(stderr, "--configs must be >= 2, got %d\n", configs);
    return 2;
  }

  const PandaModel bullet;
  const ReferencePanda hand;
  std::mt19937_64 rng(7);
  std::vector<Vector7d> qs;
  while (static_cast<int>(qs.size()) < configs) {
    Vector7d q;
    for (int i = 0; i < 7; ++i) {
      q[i] = std::uniform_real_distribution<double>(bullet.lower_limits_rad()[i], bullet.upper_limits_rad()[i])(rng);
    }
    qs.push_back(q);
  }
  // IK targets: handle positions of the sampled configurations, solved from the ready seed.
  auto ik_request = [&](const Vector7d& q) {
    PandaModel::IkRequest req;
    req.target_position_world_m = bullet.HandlePose(q).translation();
    return req;
  };

  struct Row {
    const char* name;
    int calls;
    std::function<double(const Vector7d&)> bullet_fn, hand_fn;
  };
  const std::vector<Row> rows = {
      {"fk_all_frames", 200, [&](const Vector7d& q) { return bullet.LinkPoses(q)[8](0, 3); },
       [&](const Vector7d& q) { return hand.LinkPoses(q)[8](0, 3); }},
      {"jacobian", 200, [&](const Vector7d& q) { return bullet.HandleJacobian(q)(0, 0); },
       [&](const Vector7d& q) { return hand.HandleJacobian(q)(0, 0); }},
      {"gravity", 200, [&](const Vector7d& q) { return bullet.GravityTorques(q)[1]; },
       [&](const Vector7d& q) { return hand.GravityTorques(q)[1]; }},
      {"haptic_tick", 200,
       [&](const Vector7d& q) { return bullet.HandleJacobian(q)(0, 0) + bullet.GravityTorques(q)[1]; },
       [&](const Vector7d& q) { return hand.HandleJacobian(q)(0, 0) + hand.GravityTorques(q)[1]; }},
      {"ik_position_solve", 3, [&](const Vector7d& q) { return bullet.SolveIk(ik_request(q)).position_error_m; },
       [&](const Vector7d& q) {
         return hapticsim::SolveDlsIk(
                    ik_request(q), bullet.lower_limits_rad(), bullet.upper_limits_rad(),
                    [&](const Vector7d& x) { return hand.HandlePose(x); },
                    [&](const Vector7d& x) { return hand.HandleJacobian(x); })
             .position_error_m;
       }},
  };

  std::printf("%-18s %12s %12s %8s\n", "median us/call", "bullet", "hand-written", "ratio");
  std::string json = "{\"benchmark\": \"robot\", \"configs\": " + std::to_string(configs);
  for (const Row& row : rows) {
    const double b = MedianMicros(qs, row.calls, row.bullet_fn);
    const double h = MedianMicros(qs, row.calls, row.hand_fn);
    std::printf("%-18s %12.3f %12.3f %8.2f\n", row.name, b, h, b / h);
    char buf[160];
    std::snprintf(buf, sizeof(buf), ", \"%s_us\": {\"bullet\": %.3f, \"hand_written\": %.3f}", row.name, b, h);
    json += buf;
  }
  json += "}";
  std::printf("%s\n", json.c_str());
  return 0;
}
