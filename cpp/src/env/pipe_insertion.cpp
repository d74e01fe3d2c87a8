#include "hapticsim/env/pipe_insertion.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "hapticsim/common/checks.hpp"
#include "hapticsim/common/format.hpp"
#include "hapticsim/impedance/contact_force.hpp"

namespace hapticsim {
namespace {

void RequireAtLeastOne(const char* field, int value) {
  if (value < 1) throw std::invalid_argument(std::string(field) + ": must be >= 1, got " + std::to_string(value));
}

}  // namespace

int ObservationDim(ObsMode mode, DistanceObs distance) {
  if (distance != DistanceObs::kScalar && distance != DistanceObs::kLateral) {
    throw std::invalid_argument("distance_obs: must be kScalar (0) or kLateral (1), got " +
                                std::to_string(static_cast<int>(distance)));
  }
  const int extra = distance == DistanceObs::kLateral ? 1 : 0;
  switch (mode) {
    case ObsMode::kForce:
      return kForceObsDim + extra;
    case ObsMode::kVisual:
      return kVisualObsDim + extra;
    case ObsMode::kPosition:
      return kPositionObsDim + extra;
  }
  throw std::invalid_argument("obs_mode: must be kForce (0), kVisual (1) or kPosition (2), got " +
                              std::to_string(static_cast<int>(mode)));
}

void PipeInsertionParams::Validate() const {
  ValidateNested("dynamics", dynamics);
  ValidateNested("normal_estimator", normal_estimator);
  ValidateNested("visual", visual);
  ObservationDim(obs_mode, distance_obs);  // throws on an unknown mode or distance layout
  RequireAtLeastOne("decision_period_ticks", decision_period_ticks);
  RequireAtLeastOne("max_episode_steps", max_episode_steps);
  RequirePositive("max_action_force_n", max_action_force_n);
  RequireNonNegative("reward_equal_tolerance_n", reward_equal_tolerance_n);
}

PipeInsertionTask::PipeInsertionTask(const PipeScene& scene, const PipeInsertionParams& params)
    : params_(params), dynamics_(scene, params.dynamics), rays_(scene) {
  params_.Validate();
  // No tunnelling: the largest action (|F| = √3·max_action_force_n) drives the handle at most to
  // F/b_h against the viscous damping; per tick that must stay below the thinnest wall, or the pipe
  // could cross a wall between two contact checks.
  const double top_speed = std::sqrt(3.0) * params_.max_action_force_n / params_.dynamics.damping_n_s_per_m;
  const double per_tick = top_speed * params_.dynamics.dt_s;
  const PipeSceneParams& geometry = scene.params();
  const double wall = std::min(geometry.outer.wall_thickness_m, geometry.inner.wall_thickness_m);
  if (!(per_tick < wall)) {
    throw std::invalid_argument(
        "max_action_force_n, dynamics.damping_n_s_per_m, dynamics.dt_s: the top speed sqrt(3)·max_action_force_n / "
        "damping_n_s_per_m = " +
        Format(top_speed) + " m/s moves " + Format(per_tick) + " m per tick, not below the thinnest pipe wall (" +
        Format(wall) + " m): contacts could tunnel");
  }
}

void PipeInsertionTask::Reset(TaskState& state, const StartState& start, double* obs) const {
  if (obs == nullptr) throw std::invalid_argument("obs: must not be null");
  RequireRigid("start.T_world_outer", start.T_world_outer);
  RequireFinite("start.inner_tip_position_m", start.inner_tip_position_m);

  HandleState handle;
  handle.position_m = start.inner_tip_position_m;
  const ContactResult contacts =
      dynamics_.contact_query().Query(start.T_world_outer, handle.T_world_inner(), params_.dynamics.request);
  if (contacts.in_collision || contacts.pad_contact) {
    const Eigen::Vector3d p = start.inner_tip_position_m;
    throw std::invalid_argument("start: the inner pipe starts in contact with the outer pipe" +
                                std::string(contacts.in_collision ? "" : "'s success pad") + " (tip at [" +
                                std::to_string(p.x()) + ", " + std::to_string(p.y()) + ", " + std::to_string(p.z()) +
                                "] m, depth " + std::to_string(contacts.max_depth_m) +
                                " m); choose a start clear of it");
  }

  TaskState next;
  next.handle = handle;  // zero velocity, fresh impedance state
  next.T_world_outer = start.T_world_outer;
  next.steps = 0;
  next.done = false;
  state = next;
  Observe(state, obs);
}

void PipeInsertionTask::Step(TaskState& state, const double* action, double* obs, StepResult* result) const {
  Step(state, action, obs, result, TickHook());
}

void PipeInsertionTask::Step(TaskState& state, const double* action, double* obs, StepResult* result,
                             const TickHook& hook) const {
  if (action == nullptr) throw std::invalid_argument("action: must not be null");
  if (obs == nullptr) throw std::invalid_argument("obs: must not be null");
  if (state.done) {
    throw std::logic_error("step: the episode is done (terminated, truncated or never reset); call Reset first");
  }
  const Eigen::Vector3d raw(action[0], action[1], action[2]);
  RequireFinite("action", raw);

  // Clip to [-1, 1] and scale to the Cartesian force on the handle.
  const Eigen::Vector3d force = raw.cwiseMax(-1.0).cwiseMin(1.0) * params_.max_action_force_n;

  StepResult r;
  r.applied_force_n = force;
  HandleTickOutput tick;
  HandleTickOutput last_contact;  // the last tick of the step with δ_coll = 1
  Eigen::Vector3d force_sum = Eigen::Vector3d::Zero();
  int ticks = 0;
  for (int i = 0; i < params_.decision_period_ticks; ++i) {
    dynamics_.Tick(state.handle, state.T_world_outer, force, &tick);
    if (hook) hook(i, tick);
    ++ticks;
    force_sum += tick.contact_force_n;
    if (tick.in_collision) {
      ++r.contact_ticks;
      last_contact = tick;
    }
    r.max_depth_m = std::max(r.max_depth_m, tick.depth_m);
    if (tick.pad_contact) {
      r.success = true;
      break;
    }
  }

  // The step's contact force is its contact impulse over the step time (the mean over its ticks):
  // Eq. 2's release makes a pipe held against a wall alternate tick by tick between 2F and 0 (the
  // discrete form of the sliding mode at zero normal speed), so a single tick would read 0 or 2F by
  // parity. Eq. 9 splits it about the Eq. 4-6 ray-cast normal at the step's last contact (one ray
  // cast per step); zero when the step had no contact.
  Eigen::Vector3d estimated_normal = Eigen::Vector3d::Zero();
  if (r.contact_ticks > 0) {
    const NormalEstimate est = rays_.EstimateNormal(state.T_world_outer, last_contact.contact_point_world_m,
                                                    -last_contact.detection_normal_world, params_.normal_estimator);
    estimated_normal = est.normal;
    const ContactForceSplit split = SplitContactForce(force_sum / ticks, est.normal);
    r.normal_force_n = split.normal_n;
    r.friction_force_n = split.friction_n;
  }

  RewardParams reward;
  reward.max_steps = params_.max_episode_steps;
  reward.equal_tolerance_n = params_.reward_equal_tolerance_n;
  r.reward = ForceTrendReward(reward, r.normal_force_n, r.friction_force_n, state.previous_normal_force_n,
                              state.previous_friction_force_n) +
             TaskProgressReward(reward, r.success);

  state.steps += 1;
  r.terminated = r.success;
  r.truncated = !r.success && state.steps >= params_.max_episode_steps;
  state.done = r.terminated || r.truncated;
  state.previous_normal_force_n = r.normal_force_n;
  state.previous_friction_force_n = r.friction_force_n;
  state.last_tick = tick;
  state.last_estimated_normal = estimated_normal;

  Observe(state, obs);
  if (result != nullptr) *result = r;
}

void PipeInsertionTask::Observe(const TaskState& state, double* obs) const {
  ObserveAs(state, params_.obs_mode, params_.distance_obs, obs);
}

void PipeInsertionTask::ObserveAs(const TaskState& state, ObsMode mode, DistanceObs distance, double* obs) const {
  if (obs == nullptr) throw std::invalid_argument("obs: must not be null");
  ObservationDim(mode, distance);  // throws on an unknown mode or distance layout
  // Tip centre in frame O: depth along the axis, then the distance from the centre line (or its
  // lateral components) at `tail`.
  const Eigen::Vector3d tip_O = state.T_world_outer.inverse(Eigen::Isometry) * state.handle.position_m;
  double* tail = obs;
  switch (mode) {
    case ObsMode::kForce:
      for (int i = 0; i < 3; ++i) {
        obs[i] = state.previous_normal_force_n[i];
        obs[3 + i] = state.previous_friction_force_n[i];
      }
      tail = obs + 6;
      break;
    case ObsMode::kVisual: {
      Eigen::Map<VisualObservation> visual(obs);  // row-major 64 x 4, written in place
      rays_.SenseVisual(state.T_world_outer, state.handle.T_world_inner(), params_.visual, visual);
      tail = obs + kVisualRays * 4;
      break;
    }
    case ObsMode::kPosition:
      break;
  }
  tail[0] = tip_O.x();
  if (distance == DistanceObs::kLateral) {
    tail[1] = tip_O.y();
    tail[2] = tip_O.z();
  } else {
    tail[1] = std::hypot(tip_O.y(), tip_O.z());
  }
}

}  // namespace hapticsim
