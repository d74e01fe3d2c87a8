// State out and in of the 6-DOF pipe-insertion task, as state_io.hpp does for the 3-DOF one: a
// TaskState6D as a plain float64 array with a versioned layout (state_codec.hpp's encodings), so an
// episode can be checkpointed part-way, copied or sent elsewhere and continued bit for bit.
//
// Layout (version 1, kTaskState6DSize = 311 doubles):
//   [0] version (1)   [1] length (311)   then the fields of TaskState6DLayout() in order:
//   body.pipe.{position_m (3), orientation (4: w, x, y, z), velocity_m_per_s (3),
//   angular_velocity_rad_per_s (3)}, body.handle.{the same 13}, body.contact.count (1), for each of
//   the kMaxContactPoints (8) contact point slots body.contact.points[k].{tracked_m, point_world_m,
//   point_inner_m, normal_world, force_n (3 each), impedance.{in_contact (1), anchor_m (3),
//   has_previous (1), previous_position_m (3), previous_displacement_m (3),
//   previous_displacement_rate_m_per_s (3)}}, T_world_outer (12), steps (1), done (1),
//   previous_normal_force_n (3), previous_friction_force_n (3), previous_contact_torque_n_m (3),
//   last_tick.{in_collision (1), pad_contact (1), num_contacts (1)}, last_tick.contact_points_world_m[k] (3
//   each, 8 slots).
// Every slot is stored, used or not, so get, set and get again give the same array. The model (scene
// and parameters) is not in it: a state is set on a task built with the same parameters. A version's
// layout never changes: a new field gets a new version.
#pragma once

#include <cstddef>
#include <vector>

#include "hapticsim/env/pipe_insertion_6d.hpp"
#include "hapticsim/env/state_codec.hpp"

namespace hapticsim {

inline constexpr int kTaskState6DVersion = 1;
inline constexpr int kTaskState6DSize = 311;  // header (version, length) included

std::vector<StateField> TaskState6DLayout();

// Writes kTaskState6DSize doubles to `out`.
void GetTaskState(const TaskState6D& state, double* out);
std::vector<double> GetTaskState(const TaskState6D& state);

// Reads `size` doubles into `state`. Throws std::invalid_argument naming the field: a size other than
// kTaskState6DSize, an unknown version, a length entry that disagrees, a non-finite value, a flag not
// 0 or 1, a non-unit quaternion, a T_world_outer that is not rigid, steps not an integer >= 0, a
// contact count outside [0, kMaxContactPoints]. On a throw `state` is unchanged.
void SetTaskState(TaskState6D& state, const double* data, std::size_t size);

}  // namespace hapticsim
