// One environment of the pipe-insertion task (paper Sec. 3.4.2, 4, 5.2, 5.3): the handle dynamics
// advanced `decision_period_ticks` haptic ticks per policy action, the observation of the chosen
// mode, and the reward of Eq. 11 plus the task terms.
//
// Observation modes (Sec. 4), all in SI units, float64:
//   kForce    (8):   F_normal (3, N), F_friction (3, N), depth (m), distance (m)
//   kVisual   (258): the 64x4 visual sensor rows flattened row-major (RayCaster::SenseVisual),
//                    then depth, distance
//   kPosition (2):   depth, distance
// depth    = insertion depth: the inner pipe's tip centre's x coordinate in the outer pipe's frame O
//            (0 at the mouth plane, negative in front of it, 0.5 m at the pad).
// distance = distance of the tip centre from the outer pipe's centre line (the x axis of O), m.
//            With distance_obs = kLateral (an extension, not in the paper) the scalar is replaced by
//            the two numbers it is the norm of, the tip centre's y and z in frame O (m), so each layout
//            grows by one: force 9, visual 259, position 3. The paper's scalar tells a memoryless
//            policy how far it is from the axis but not in which direction, so from a start off the
//            axis only a search (or the rays of the visual group) finds the bore.
// F_normal, F_friction = Eq. 9 split of the step's contact force on the handle, i.e. its contact
//            impulse over the step time (the mean of HandleTickOutput::contact_force_n over the
//            step's ticks), about the Eq. 4-6 ray-cast normal at the deepest contact of the step's
//            last tick in contact (one ray cast per step; zero when no tick of the step touched).
//            Not the last tick alone: with Eq. 2's release a pipe held against a wall alternates
//            tick by tick between ~2F and 0 (see handle_dynamics.hpp), so one tick reads 0 or 2F.
//
// Time: one step = decision_period_ticks x dt_s = 20 ms by default (a 50 Hz policy, as Unity
// ML-Agents' default decision rate on a 50 Hz physics step; the haptic loop under it runs at
// 1 kHz). max_episode_steps defaults to 1000 (20 s of simulated time): the scripted expert needs
// 2-5 s; the paper's 10,000 is settable and is the MaxStep of its reward normalisation.
// Action: 3 numbers in [-1, 1] (finite values outside are clipped), times max_action_force_n per
// axis, the Cartesian force applied to the handle. Reward per step: Eq. 11 on the step's
// F_normal/F_friction against the previous step's, + 1 on success, − 1/MaxStep on every other step
// (RewardParams.max_steps = max_episode_steps). Success (terminated): the inner pipe touches the pad
// at any tick of the step. Truncated: max_episode_steps reached without success.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <functional>

#include "hapticsim/collision/ray_caster.hpp"
#include "hapticsim/dynamics/handle_dynamics.hpp"
#include "hapticsim/env/reward.hpp"
#include "hapticsim/geometry/pipe.hpp"

namespace hapticsim {

enum class ObsMode : int { kForce = 0, kVisual = 1, kPosition = 2 };
// How the tip's offset from the outer pipe's axis is observed: the paper's scalar distance, or its
// lateral (y, z) components in frame O.
enum class DistanceObs : int { kScalar = 0, kLateral = 1 };

inline constexpr int kForceObsDim = 8;                     // with DistanceObs::kScalar
inline constexpr int kVisualObsDim = kVisualRays * 4 + 2;  // 258
inline constexpr int kPositionObsDim = 2;
// Observation length of `mode` (throws std::invalid_argument on an unknown mode or distance layout).
int ObservationDim(ObsMode mode, DistanceObs distance = DistanceObs::kScalar);

struct PipeInsertionParams {
  HandleDynamicsParams dynamics;
  NormalEstimatorParams normal_estimator;
  VisualSensorParams visual;
  ObsMode obs_mode = ObsMode::kForce;
  DistanceObs distance_obs = DistanceObs::kScalar;
  int decision_period_ticks = 20;    // haptic ticks per policy step, >= 1
  int max_episode_steps = 1000;      // >= 1; also the reward's MaxStep
  double max_action_force_n = 50.0;  // per axis, > 0
  double reward_equal_tolerance_n = 1e-9;

  void Validate() const;
};

// Where an episode starts: the outer pipe's pose and the inner pipe's tip position (world frame);
// the inner pipe is axis-aligned with the world x axis and at rest.
struct StartState {
  Eigen::Isometry3d T_world_outer = Eigen::Isometry3d::Identity();
  Eigen::Vector3d inner_tip_position_m = Eigen::Vector3d(-0.2, 0.05, 0.0);
};

struct TaskState {
  HandleState handle;
  Eigen::Isometry3d T_world_outer = Eigen::Isometry3d::Identity();
  int steps = 0;     // policy steps taken this episode
  bool done = true;  // true until Reset, and after termination/truncation
  Eigen::Vector3d previous_normal_force_n = Eigen::Vector3d::Zero();
  Eigen::Vector3d previous_friction_force_n = Eigen::Vector3d::Zero();
  HandleTickOutput last_tick;  // contact state of the last tick (for rendering and info)
  Eigen::Vector3d last_estimated_normal = Eigen::Vector3d::Zero();  // of the last step (0 without contact)
};

struct StepResult {
  double reward = 0.0;
  bool terminated = false;  // success
  bool truncated = false;
  bool success = false;
  int contact_ticks = 0;     // ticks of this step with δ_coll = 1
  double max_depth_m = 0.0;  // deepest penetration during the step
  Eigen::Vector3d normal_force_n = Eigen::Vector3d::Zero();
  Eigen::Vector3d friction_force_n = Eigen::Vector3d::Zero();
  Eigen::Vector3d applied_force_n = Eigen::Vector3d::Zero();  // the clipped, scaled action
};

// Immutable task model (scene, dynamics, ray caster); Reset/Step are const, thread-safe for
// distinct states. `obs` points at obs_dim() doubles.
class PipeInsertionTask {
 public:
  PipeInsertionTask(const PipeScene& scene, const PipeInsertionParams& params = PipeInsertionParams());

  const PipeInsertionParams& params() const { return params_; }
  const PipeScene& scene() const { return dynamics_.contact_query().scene(); }
  const HandleDynamics& dynamics() const { return dynamics_; }
  const RayCaster& ray_caster() const { return rays_; }
  int obs_dim() const { return ObservationDim(params_.obs_mode, params_.distance_obs); }

  // Starts an episode; throws std::invalid_argument if the start pose is non-finite or the inner
  // pipe starts in contact with the outer pipe. Writes the first observation.
  void Reset(TaskState& state, const StartState& start, double* obs) const;

  // One policy step. Throws std::invalid_argument on a non-finite action, std::logic_error if the
  // episode is done (call Reset). Writes the next observation and the result.
  void Step(TaskState& state, const double* action, double* obs, StepResult* result) const;

  // The same step with `hook(tick, tick_output)` called after every haptic tick (tick = 0, 1, ...
  // within the step, the last one being the pad-contact tick on success); an empty hook is the step
  // above. The hook sees the tick's output only; the physics and results are those of Step.
  using TickHook = std::function<void(int tick, const HandleTickOutput& tick_output)>;
  void Step(TaskState& state, const double* action, double* obs, StepResult* result, const TickHook& hook) const;

  // The observation of `state` as it stands (no physics), e.g. for rendering.
  void Observe(const TaskState& state, double* obs) const;
  // The observation of `state` in another layout (`obs` points at ObservationDim(mode, distance)
  // doubles); Observe(state, obs) is ObserveAs(state, params().obs_mode, params().distance_obs, obs).
  void ObserveAs(const TaskState& state, ObsMode mode, DistanceObs distance, double* obs) const;
  void ObserveAs(const TaskState& state, ObsMode mode, double* obs) const {
    ObserveAs(state, mode, params_.distance_obs, obs);
  }

 private:
  PipeInsertionParams params_;
  HandleDynamics dynamics_;
  RayCaster rays_;
};

}  // namespace hapticsim
