#include "hapticsim/env/pipe_insertion_6d.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "hapticsim/common/checks.hpp"
#include "hapticsim/common/format.hpp"
#include "hapticsim/env/reward.hpp"

namespace hapticsim {
namespace {

void RequireAtLeastOne(const char* field, int value) {
  if (value < 1) throw std::invalid_argument(std::string(field) + ": must be >= 1, got " + std::to_string(value));
}

}  // namespace

int ObservationDim6D(ObsMode mode, DistanceObs distance) {
  // The 3-DOF layouts' checks and growth by one for kLateral; the 6-DOF extras on top of them.
  const int extra = ObservationDim(mode, distance) - ObservationDim(mode, DistanceObs::kScalar);
  switch (mode) {
    case ObsMode::kForce:
      return kForceObsDim6D + extra;
    case ObsMode::kVisual:
      return kVisualObsDim6D + extra;
    case ObsMode::kPosition:
      return kPositionObsDim6D + extra;
  }
  throw std::invalid_argument("obs_mode: must be kForce (0), kVisual (1) or kPosition (2), got " +
                              std::to_string(static_cast<int>(mode)));
}

void PipeInsertion6DParams::Validate(const PipeScene& scene) const {
  try {
    body.Validate(scene);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("body.") + e.what());
  }
  ObservationDim6D(obs_mode, distance_obs);  // throws on an unknown mode or distance layout
  ValidateNested("visual", visual);
  RequireAtLeastOne("decision_period_ticks", decision_period_ticks);
  RequireAtLeastOne("max_episode_steps", max_episode_steps);
  RequirePositive("max_action_force_n", max_action_force_n);
  RequirePositive("max_action_torque_n_m", max_action_torque_n_m);
  RequireNonNegative("reward_equal_tolerance_n", reward_equal_tolerance_n);
}

PipeInsertion6DTask::PipeInsertion6DTask(const PipeScene& scene, const PipeInsertion6DParams& params)
    : params_((params.Validate(scene), params)), body_(scene, params.body), query_(scene), rays_(scene) {}

void PipeInsertion6DTask::Reset(TaskState6D& state, const StartState6D& start, double* obs) const {
  if (obs == nullptr) throw std::invalid_argument("obs: must not be null");
  RequireRigid("start.T_world_outer", start.T_world_outer);
  RequireRigid("start.T_world_inner", start.T_world_inner);
  const ContactResult contacts = query_.Query(start.T_world_outer, start.T_world_inner);
  if (contacts.in_collision || contacts.pad_contact) {
    const Eigen::Vector3d p = start.T_world_inner.translation();
    throw std::invalid_argument("start: the inner pipe starts in contact with the outer pipe" +
                                std::string(contacts.in_collision ? "" : "'s success pad") + " (tip at [" +
                                Format(p.x()) + ", " + Format(p.y()) + ", " + Format(p.z()) + "] m, depth " +
                                Format(contacts.max_depth_m) + " m); choose a start clear of it");
  }
  TaskState6D next;
  next.body = body_.MakeState(start.T_world_inner);  // at rest, grip undeflected, no contact points
  next.T_world_outer = start.T_world_outer;
  next.steps = 0;
  next.done = false;
  state = next;
  Observe(state, obs);
}

void PipeInsertion6DTask::Step(TaskState6D& state, const double* action, double* obs, StepResult6D* result) const {
  StepImpl(state, action, obs, result, false, nullptr);
}

void PipeInsertion6DTask::StepOrTruncate(TaskState6D& state, const double* action, double* obs, StepResult6D* result,
                                         std::string* refusal) const {
  StepImpl(state, action, obs, result, true, refusal);
}

// truncate_refused false: Step (the body's refusal throws); true: StepOrTruncate (header).
void PipeInsertion6DTask::StepImpl(TaskState6D& state, const double* action, double* obs, StepResult6D* result,
                                   bool truncate_refused, std::string* refusal) const {
  if (refusal != nullptr) refusal->clear();
  if (action == nullptr) throw std::invalid_argument("action: must not be null");
  if (obs == nullptr) throw std::invalid_argument("obs: must not be null");
  if (state.done) {
    throw std::logic_error("step: the episode is done (terminated, truncated or never reset); call Reset first");
  }
  const Eigen::Vector3d raw_force(action[0], action[1], action[2]);
  const Eigen::Vector3d raw_torque(action[3], action[4], action[5]);
  RequireFinite("action", raw_force);
  RequireFinite("action", raw_torque);

  // Clip to [-1, 1] and scale to the wrench on the handle.
  HandleCommand command;
  command.mode = HandleCommandMode::kWrench;
  command.force_n = raw_force.cwiseMax(-1.0).cwiseMin(1.0) * params_.max_action_force_n;
  command.torque_n_m = raw_torque.cwiseMax(-1.0).cwiseMin(1.0) * params_.max_action_torque_n_m;

  StepResult6D r;
  r.applied_force_n = command.force_n;
  r.applied_torque_n_m = command.torque_n_m;
  PipeBody6DofState body = state.body;  // committed only when every tick of the step succeeded
  PipeStep6DofOutput tick;
  Eigen::Vector3d normal_sum = Eigen::Vector3d::Zero();
  Eigen::Vector3d friction_sum = Eigen::Vector3d::Zero();
  Eigen::Vector3d torque_sum = Eigen::Vector3d::Zero();
  int ticks = 0;
  for (int i = 0; i < params_.decision_period_ticks; ++i) {
    if (!truncate_refused) {
      body_.Step(body, state.T_world_outer, command, &tick);
    } else {
      try {
        body_.Step(body, state.T_world_outer, command, &tick);
      } catch (const std::invalid_argument& e) {
        // Nothing of the step is committed (`body` is a copy): the episode ends where it stood.
        if (refusal != nullptr) *refusal = e.what();
        StepResult6D refused;
        refused.truncated = true;
        refused.tick_refused = true;
        refused.applied_force_n = r.applied_force_n;
        refused.applied_torque_n_m = r.applied_torque_n_m;
        state.done = true;
        Observe(state, obs);
        if (result != nullptr) *result = refused;
        return;
      }
    }
    ++ticks;
    if (tick.in_collision) {
      ++r.contact_ticks;
      r.max_depth_m = std::max(r.max_depth_m, tick.max_depth_m);
      for (int k = 0; k < tick.num_contacts; ++k) {
        normal_sum += tick.contacts[static_cast<size_t>(k)].normal_force_n;
        friction_sum += tick.contacts[static_cast<size_t>(k)].friction_force_n;
      }
      torque_sum += tick.contact_torque_n_m;
    }
    if (tick.pad_contact) {
      r.success = true;
      break;
    }
  }
  // The step's means over the ticks run (header): its contact impulse over the step time.
  r.normal_force_n = normal_sum / ticks;
  r.friction_force_n = friction_sum / ticks;
  r.contact_torque_n_m = torque_sum / ticks;
  r.num_contacts = tick.num_contacts;
  r.tilt_rad = tick.tilt_rad;

  RewardParams reward;  // Eq. 11 and the task term, MaxStep = max_episode_steps
  reward.max_steps = params_.max_episode_steps;
  reward.equal_tolerance_n = params_.reward_equal_tolerance_n;
  r.reward = StepReward(reward, r.normal_force_n, r.friction_force_n, state.previous_normal_force_n,
                        state.previous_friction_force_n, r.success);

  state.body = body;
  state.steps += 1;
  r.terminated = r.success;
  r.truncated = !r.success && state.steps >= params_.max_episode_steps;
  state.done = r.terminated || r.truncated;
  state.previous_normal_force_n = r.normal_force_n;
  state.previous_friction_force_n = r.friction_force_n;
  state.previous_contact_torque_n_m = r.contact_torque_n_m;
  state.last_tick.in_collision = tick.in_collision;
  state.last_tick.pad_contact = tick.pad_contact;
  state.last_tick.num_contacts = tick.num_contacts;
  for (int k = 0; k < kMaxContactPoints; ++k) {
    state.last_tick.contact_points_world_m[static_cast<size_t>(k)] =
        k < tick.num_contacts ? tick.contacts[static_cast<size_t>(k)].position_world_m : Eigen::Vector3d::Zero();
  }

  Observe(state, obs);
  if (result != nullptr) *result = r;
}

void PipeInsertion6DTask::Observe(const TaskState6D& state, double* obs) const {
  if (obs == nullptr) throw std::invalid_argument("obs: must not be null");
  const Eigen::Isometry3d T_world_inner = body_.T_world_inner(state.body);
  const Eigen::Isometry3d T_outer_world = state.T_world_outer.inverse(Eigen::Isometry);
  const Eigen::Vector3d tip_O = T_outer_world * T_world_inner.translation();
  const Eigen::Vector3d axis_O = T_outer_world.linear() * T_world_inner.linear().col(0);
  const double lateral = std::hypot(axis_O.y(), axis_O.z());
  // The 3-DOF task's head (forces, or the rays), then depth and distance, then the 6-DOF extras.
  double* tail = obs;
  switch (params_.obs_mode) {
    case ObsMode::kForce:
      for (int i = 0; i < 3; ++i) {
        obs[i] = state.previous_normal_force_n[i];
        obs[3 + i] = state.previous_friction_force_n[i];
      }
      tail = obs + 6;
      break;
    case ObsMode::kVisual: {
      Eigen::Map<VisualObservation> visual(obs);  // row-major 64 x 4, written in place
      rays_.SenseVisual(state.T_world_outer, T_world_inner, params_.visual, visual);
      tail = obs + kVisualRays * 4;
      break;
    }
    case ObsMode::kPosition:
      break;
  }
  *tail++ = tip_O.x();
  if (params_.distance_obs == DistanceObs::kLateral) {
    *tail++ = tip_O.y();
    *tail++ = tip_O.z();
  } else {
    *tail++ = std::hypot(tip_O.y(), tip_O.z());
  }
  if (params_.obs_mode == ObsMode::kForce) {
    for (int i = 0; i < 3; ++i) *tail++ = state.previous_contact_torque_n_m[i];
  }
  tail[0] = std::atan2(lateral, axis_O.x());
  tail[1] = axis_O.y();
  tail[2] = axis_O.z();
}

}  // namespace hapticsim
