// One environment of the 6-DOF pipe-insertion task (hapticsim/PipeInsertion6D-v0): the tilting
// rigid pipe of dynamics/pipe_body_6dof.hpp, driven in its kWrench mode, advanced
// `decision_period_ticks` haptic ticks per policy action, with the 3-DOF task's reward (Eq. 11
// plus the task terms), success and truncation. Beside PipeInsertionTask, which it leaves untouched.
//
// Action: 6 numbers in [-1, 1] (finite values outside are clipped): the force on the handle at the
// grip's compliance centre (× max_action_force_n per axis, world) and the torque on it
// (× max_action_torque_n_m per axis, world), held over the step's ticks.
//
// Observation (float64), by obs_mode:
//   kForce    (14): F_normal (3, N), F_friction (3, N), depth (m), distance (m), then the contact
//                   torque about the pipe's centre of mass (3, N·m), the tilt (rad) of the pipe's
//                   axis from the bore axis, and the axis' y, z components in the outer pipe's frame O
//                   (the tilt's direction: sin tilt is their norm)
//   kVisual   (261): the 3-DOF task's 64x4 visual sensor rows flattened row-major
//                   (RayCaster::SenseVisual with `visual`), cast from the tilted pipe's frame I (tip
//                   centre, axis +x: the rays turn with the pipe), then depth, distance, tilt, axis y,
//                   axis z
//   kPosition (5):  depth, distance, tilt, axis y, axis z
// depth and distance are the 3-DOF task's (the tip centre in frame O). With distance_obs = kLateral
// the distance is replaced by the tip centre's y and z in frame O, as in the 3-DOF task (each layout
// grows by one: force 15, visual 262, position 6). F_normal, F_friction and the
// torque are the step's means over its ticks (the sum over the ticks in contact divided by the
// ticks run) of the contact points' Eq. 9 normal and friction parts summed over the points, and of
// the net contact torque (ContactWrench's per-point split, world frame): one tick alone would read
// the tick-by-tick alternation of Eq. 2's release, as in the 3-DOF task. tilt = atan2(√(a_y² + a_z²),
// a_x) for the axis a in frame O (accurate near 0, where acos is not).
//
// Reward per step: Eq. 11 on the step's F_normal/F_friction against the previous step's, + 1 on
// success, − 1/MaxStep on every other step (MaxStep = max_episode_steps). Success (terminated): the
// pipe touches the pad at a tick of the step (the step ends at that tick). Truncated:
// max_episode_steps reached without success.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <string>

#include "hapticsim/collision/contact_query.hpp"
#include "hapticsim/collision/ray_caster.hpp"
#include "hapticsim/dynamics/pipe_body_6dof.hpp"
#include "hapticsim/env/pipe_insertion.hpp"
#include "hapticsim/geometry/pipe.hpp"

namespace hapticsim {

inline constexpr int kForceObsDim6D = 14;
inline constexpr int kPositionObsDim6D = 5;
inline constexpr int kVisualObsDim6D = kVisualRays * 4 + kPositionObsDim6D;  // 261
inline constexpr int kActionDim6D = 6;
// Observation length of `mode` and `distance` in the 6-DOF task (std::invalid_argument for an unknown
// mode or layout).
int ObservationDim6D(ObsMode mode, DistanceObs distance = DistanceObs::kScalar);

struct PipeInsertion6DParams {
  PipeBody6DofParams body;             // the pipe, its grip and its contact (validated against the scene)
  ObsMode obs_mode = ObsMode::kForce;  // kForce, kVisual or kPosition
  DistanceObs distance_obs = DistanceObs::kScalar;
  VisualSensorParams visual;           // the kVisual rays (as the 3-DOF task's)
  int decision_period_ticks = 20;      // haptic ticks per policy step, >= 1
  int max_episode_steps = 1000;        // >= 1; also the reward's MaxStep
  double max_action_force_n = 50.0;    // per axis, > 0
  double max_action_torque_n_m = 5.0;  // per axis, > 0
  double reward_equal_tolerance_n = 1e-9;

  // Throws std::invalid_argument naming the first bad field and its value (body.* for the body's).
  void Validate(const PipeScene& scene) const;
};

// Where an episode starts: the outer pipe's pose and the inner pipe's frame I (tip centre, axis +x),
// world; the pipe starts at rest with the handle on it (grip undeflected).
struct StartState6D {
  Eigen::Isometry3d T_world_outer = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_world_inner = [] {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(-0.2, 0.05, 0.0);
    return T;
  }();
};

// The contact of an episode's last tick (for rendering and inspection; the physics does not read it).
struct LastTick6D {
  bool in_collision = false;
  bool pad_contact = false;
  int num_contacts = 0;  // <= kMaxContactPoints; contact_points_world_m[0, num_contacts) used
  std::array<Eigen::Vector3d, kMaxContactPoints> contact_points_world_m;

  LastTick6D() {
    for (Eigen::Vector3d& p : contact_points_world_m) p.setZero();
  }
};

struct TaskState6D {
  PipeBody6DofState body;
  Eigen::Isometry3d T_world_outer = Eigen::Isometry3d::Identity();
  int steps = 0;     // policy steps taken this episode
  bool done = true;  // true until Reset, and after termination/truncation
  Eigen::Vector3d previous_normal_force_n = Eigen::Vector3d::Zero();
  Eigen::Vector3d previous_friction_force_n = Eigen::Vector3d::Zero();
  Eigen::Vector3d previous_contact_torque_n_m = Eigen::Vector3d::Zero();
  LastTick6D last_tick;
};

struct StepResult6D {
  double reward = 0.0;
  bool terminated = false;  // success
  bool truncated = false;
  bool success = false;
  int contact_ticks = 0;     // ticks of this step with a contact
  double max_depth_m = 0.0;  // deepest penetration during the step
  int num_contacts = 0;      // contact points at the step's last tick
  double tilt_rad = 0.0;     // the pipe's tilt from the bore axis after the step's last tick
  Eigen::Vector3d normal_force_n = Eigen::Vector3d::Zero();      // the step's mean (header)
  Eigen::Vector3d friction_force_n = Eigen::Vector3d::Zero();    // the step's mean
  Eigen::Vector3d contact_torque_n_m = Eigen::Vector3d::Zero();  // the step's mean, about the centre of mass
  Eigen::Vector3d applied_force_n = Eigen::Vector3d::Zero();     // the clipped, scaled action
  Eigen::Vector3d applied_torque_n_m = Eigen::Vector3d::Zero();  // the clipped, scaled action
  // StepOrTruncate only: a tick the body refused ended the episode (truncated, the state as before
  // the step); the forces, contacts and tilt above are then zero.
  bool tick_refused = false;
};

// Immutable task model (the 6-DOF body, a contact query for the start check); Reset/Step are
// const, thread-safe for distinct states. `obs` points at obs_dim() doubles.
class PipeInsertion6DTask {
 public:
  PipeInsertion6DTask(const PipeScene& scene, const PipeInsertion6DParams& params = PipeInsertion6DParams());

  const PipeInsertion6DParams& params() const { return params_; }
  const PipeScene& scene() const { return body_.scene(); }
  const PipeBody6Dof& body() const { return body_; }
  int obs_dim() const { return ObservationDim6D(params_.obs_mode, params_.distance_obs); }

  // Starts an episode; throws std::invalid_argument if a start pose is not rigid or the pipe starts
  // in contact with the outer pipe or its pad (ContactQuery's default request). Writes the first
  // observation.
  void Reset(TaskState6D& state, const StartState6D& start, double* obs) const;

  // One policy step with kActionDim6D action values. Throws std::invalid_argument on a non-finite
  // action (and the body's own refusals, e.g. its speed guard: the state is then left as it was
  // before the step), std::logic_error if the episode is done (call Reset). Writes the next
  // observation and the result.
  void Step(TaskState6D& state, const double* action, double* obs, StepResult6D* result) const;

  // Step, except that a tick the body refuses (its speed guard's std::invalid_argument, e.g. a pipe
  // spun far outside the outer pipe by a policy's torques) ends the episode instead of throwing: the
  // state stays as it was before the step but done, `obs` is its observation, the result is truncated
  // with tick_refused set, reward 0 and the applied wrench, and `refusal` (when not null) gets the
  // body's message ("" after a step that was not refused). What a batch of environments needs: one
  // exploring policy's refused tick must not stop the others. A bad action (non-finite) or a done
  // episode still throws, as in Step.
  void StepOrTruncate(TaskState6D& state, const double* action, double* obs, StepResult6D* result,
                      std::string* refusal) const;

  // The observation of `state` as it stands (no physics).
  void Observe(const TaskState6D& state, double* obs) const;

  // Frame I (tip centre, axis +x) of the pipe in `state`, world.
  Eigen::Isometry3d T_world_inner(const TaskState6D& state) const { return body_.T_world_inner(state.body); }

 private:
  void StepImpl(TaskState6D& state, const double* action, double* obs, StepResult6D* result, bool truncate_refused,
                std::string* refusal) const;

  PipeInsertion6DParams params_;
  PipeBody6Dof body_;
  ContactQuery query_;
  RayCaster rays_;
};

}  // namespace hapticsim
