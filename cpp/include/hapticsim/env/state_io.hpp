// State out and in of the pipe-insertion task, as MuJoCo's mj_getState / mj_setState and PyBullet's
// saveState / restoreState: a TaskState as a plain float64 array with a versioned layout, so an
// episode can be checkpointed part-way, copied or sent elsewhere and continued bit for bit.
//
// Layout (version 1, kTaskStateSize = 58 doubles):
//   [0] version (1)   [1] length (58)   then the fields of TaskStateLayout() in order:
//   handle.position_m (3), handle.velocity_m_per_s (3), handle.impedance.{in_contact (1), anchor_m (3),
//   has_previous (1), previous_position_m (3), previous_displacement_m (3),
//   previous_displacement_rate_m_per_s (3)}, T_world_outer (12: the top three rows of the 4x4, row-major),
//   steps (1), done (1), previous_normal_force_n (3), previous_friction_force_n (3),
//   last_tick.{in_collision (1), delta_mov (1), pad_contact (1), depth_m (1), contact_point_world_m (3),
//   detection_normal_world (3), contact_force_n (3)}, last_estimated_normal (3).
// Flags are 0 or 1, integers exact doubles. This is everything that determines the next steps (and the
// last tick's contact, for rendering); the model (scene and parameters) is not in it: a state is set on
// a task built with the same parameters. A version's layout never changes: a new field gets a new
// version.
#pragma once

#include <cstddef>
#include <vector>

#include "hapticsim/env/pipe_insertion.hpp"
#include "hapticsim/env/state_codec.hpp"

namespace hapticsim {

inline constexpr int kTaskStateVersion = 1;
inline constexpr int kTaskStateSize = 58;  // header (version, length) included

std::vector<StateField> TaskStateLayout();

// Writes kTaskStateSize doubles to `out`.
void GetTaskState(const TaskState& state, double* out);
std::vector<double> GetTaskState(const TaskState& state);

// Reads `size` doubles into `state`. Throws std::invalid_argument naming the field: a size other than
// kTaskStateSize, an unknown version, a length entry that disagrees, a non-finite value, a flag not
// 0 or 1, steps not an integer >= 0, delta_mov not 0 or 1, a T_world_outer that is not rigid. On a
// throw `state` is unchanged.
void SetTaskState(TaskState& state, const double* data, std::size_t size);

}  // namespace hapticsim
